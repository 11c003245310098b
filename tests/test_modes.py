# SPDX-License-Identifier: GPL-3.0-or-later
"""Files saved in Edit Mode (and every other mode that changes what an object evaluates to),
picked as Blender's ``Scene.ray_cast`` sees them: in this process through the pipeline and the
live pick scene, and by ``scripts/pick.py`` (single rays, the pick map, every ``--mode``) and
``scripts/arcball.py`` as a user runs them (#19).

An object in Edit Mode without modifiers evaluates to Blender's wrapper around its edit mesh,
whose ``vertices`` read as none until ``Object.to_mesh()`` makes it real: before #19 Pickball read
nothing and picked through the object."""

import json

import bmesh
import bpy
import numpy as np
import pytest
from mathutils import Vector
from mathutils.bvhtree import BVHTree

import commands

W, H = 32, 18  # the camera's image: every pixel centre is a ray


def camera(scene):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location = (0.2, -7.5, 0.6)
    cam.rotation_euler = (1.49, 0, 0.02)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = W, H, 100


def monkey(location=(-1.3, 0, 0)):
    bpy.ops.mesh.primitive_monkey_add(location=location, rotation=(0.2, 0.1, 0.4))
    return bpy.context.object


def ico(location=(1.5, 0.4, 0.2)):
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, location=location, radius=1.1)
    return bpy.context.object


def into(mode, *objects):
    """``objects`` selected, the first active, then ``mode`` (multi-object editing for several)."""
    bpy.ops.object.select_all(action="DESELECT")
    for obj in objects:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]
    bpy.ops.object.mode_set(mode=mode)
    assert objects[0].mode == mode


def edit_two():
    into("EDIT", monkey(), ico())


def edit_one_with_subdivision():
    monkey()
    sphere = ico()
    sphere.modifiers.new("Subdivision", "SUBSURF")
    into("EDIT", sphere)


def edit_modifier_hidden():
    """A modifier not shown in Edit Mode: Blender's ray cast sees the mesh without it."""
    head = monkey()
    sub = head.modifiers.new("Subdivision", "SUBSURF")
    sub.show_in_editmode = False
    head.modifiers.new("Displace", "DISPLACE").strength = 0.4
    head.modifiers["Displace"].show_in_editmode = False
    ico()
    into("EDIT", head)


def edit_modifier_on_cage():
    head = monkey()
    mod = head.modifiers.new("Simple deform", "SIMPLE_DEFORM")
    mod.angle = 0.9
    mod.show_in_editmode = mod.show_on_cage = True
    ico()
    into("EDIT", head)


def edit_deform_off_cage():
    """A deform modifier shown in Edit Mode, not on the cage."""
    head = monkey()
    mod = head.modifiers.new("Simple deform", "SIMPLE_DEFORM")
    mod.angle = 0.9
    mod.show_in_editmode, mod.show_on_cage = True, False
    ico()
    into("EDIT", head)


def edit_shape_key():
    """A shape key being edited: the edit mesh holds the active key's shape."""
    head = monkey()
    head.shape_key_add(name="Basis")
    key = head.shape_key_add(name="Tall", from_mix=False)
    co = np.empty(len(key.data) * 3, np.float32)
    key.data.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] *= 1.8
    co[:, 0] += 0.3
    key.data.foreach_set("co", co.ravel())
    key.value = 0.35
    head.active_shape_key_index = 1
    head.use_shape_key_edit_mode = True
    ico()
    into("EDIT", head)


def sculpt_multires():
    head = monkey()
    head.modifiers.new("Multires", "MULTIRES")
    bpy.context.view_layer.objects.active = head
    for _ in range(2):
        bpy.ops.object.multires_subdivide(modifier="Multires", mode="CATMULL_CLARK")
    head.modifiers["Multires"].levels = 1
    head.modifiers["Multires"].sculpt_levels = 2
    ico()
    into("SCULPT", head)


def sculpt():
    ico()
    into("SCULPT", monkey())


def weight_paint():
    head = monkey()
    group = head.vertex_groups.new(name="Group")
    group.add(list(range(0, len(head.data.vertices), 2)), 0.7, "REPLACE")
    ico()
    into("WEIGHT_PAINT", head)


def pose():
    """An armature deforming a mesh, posed and saved in Pose Mode."""
    head = monkey((0, 0, 0))
    arm = bpy.data.objects.new("Armature", bpy.data.armatures.new("Armature"))
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    bone = arm.data.edit_bones.new("Bone")
    bone.head, bone.tail = (0, 0, -1), (0, 0, 1)
    bpy.ops.object.mode_set(mode="OBJECT")
    group = head.vertex_groups.new(name="Bone")
    group.add(list(range(len(head.data.vertices))), 1.0, "REPLACE")
    head.modifiers.new("Armature", "ARMATURE").object = arm
    into("POSE", arm)
    arm.pose.bones["Bone"].rotation_mode = "XYZ"
    arm.pose.bones["Bone"].rotation_euler = (0.5, 0.0, 0.9)
    arm.pose.bones["Bone"].location = (0.6, 0.2, 0.0)


CASES = {
    "edit, two objects, no modifiers": edit_two,
    "edit, one object with a subdivision modifier": edit_one_with_subdivision,
    "edit, modifiers hidden in edit mode": edit_modifier_hidden,
    "edit, a modifier shown on the cage": edit_modifier_on_cage,
    "edit, a deform modifier off the cage": edit_deform_off_cage,
    "edit, a shape key being edited": edit_shape_key,
    "sculpt, multires": sculpt_multires,
    "sculpt": sculpt,
    "weight paint": weight_paint,
    "pose, an armature deforming a mesh": pose,
}


def save_case(build, path):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    camera(scene)
    build()
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.fixture(scope="module")
def files(pb, tmp_path_factory):
    """Each case saved in its mode, once for the module."""
    folder = tmp_path_factory.mktemp("modes")
    return {name: save_case(build, folder / f"case{k}.blend") for k, (name, build) in enumerate(CASES.items())}


def pixel_rays(pb, scene):
    view = pb.addon.blender.views.view_from_camera(scene, scene.camera, W, H)
    for y in range(H):
        for x in range(W):
            yield (x, y), pb.addon.rays.screen_ray(x + 0.5, y + 0.5, view)


def blenders(scene, depsgraph, origin, direction):
    ok, loc, _normal, index, obj, _ = scene.ray_cast(depsgraph, Vector(origin), Vector(direction))
    return (obj.name, index, np.array(loc)) if ok else None


def blenders_image(pb):
    """{pixel: (object name, polygon, location) or None}: Scene.ray_cast through every pixel centre."""
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return {p: blenders(scene, depsgraph, o, d) for p, (o, d) in pixel_rays(pb, scene)}


def assert_same_as_blender(theirs, ours, where, least=None):
    """``ours``: {pixel: (object name, polygon, distance along the unit ray) or None}."""
    hits = 0
    for p, t in theirs.items():
        o = ours[p]
        assert (o is None) == (t is None), (where, p, o, t)
        if t is None:
            continue
        hits += 1
        assert o[0] == t[0], (where, p, o, t)
        # a pixel on an edge two polygons share is either's
        assert o[1] == t[1] or o[3], (where, p, o, t)
        assert abs(o[2] - t[3]) < 1e-4, (where, p, o, t)
    assert hits > (len(theirs) // 8 if least is None else least), (where, hits)


def with_distance(theirs, pb):
    scene = bpy.context.scene
    rays = dict(pixel_rays(pb, scene))
    return {p: None if t is None else (*t[:2], t[2], float(np.linalg.norm(t[2] - rays[p][0])))
            for p, t in theirs.items()}


def ours_in_process(pb):
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    items = pb.addon.blender.pickables.pickables(depsgraph, selectable_only=False)
    out = {}
    for p, (o, d) in pixel_rays(pb, scene):
        hit, _ = pb.addon.picking.pick(items, o, d)
        out[p] = None if hit is None else (hit.name, hit.polygon, hit.distance, min(hit.barycentric) < 1e-4)
    return out


def final_meshes_image(pb):
    """{pixel: (object name, polygon, location) or None} by Blender's own BVH (mathutils'
    BVHTree) over Blender's own evaluated final meshes, each as ``Object.to_mesh()`` gives it
    (what the viewport draws; for an object in Edit Mode its edit mesh's final evaluation), in
    world space: the shapes Pickball must pick."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    verts, polys, owner = [], [], []
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type != "MESH":
            continue
        mesh = ob.to_mesh()
        m = inst.matrix_world.copy()
        base = len(verts)
        verts += [tuple(m @ v.co) for v in mesh.vertices]
        polys += [[base + i for i in t.vertices] for t in mesh.loop_triangles]  # Blender's own split
        owner += [(ob.original.name, t.polygon_index) for t in mesh.loop_triangles]
        ob.to_mesh_clear()
    tree = BVHTree.FromPolygons(verts, polys, epsilon=0.0)
    out = {}
    for p, (o, d) in pixel_rays(pb, bpy.context.scene):
        loc, _normal, index, _dist = tree.ray_cast(Vector(o), Vector(d))
        out[p] = None if loc is None else (*owner[index], np.array(loc))
    return out


def edit_cage(name):
    """The edit cage of an object in Edit Mode (the edit mesh's own coordinates, as
    bmesh.from_edit_mesh reads them) as a BVHTree in its object space, or None."""
    ob = bpy.data.objects[name]
    return BVHTree.FromBMesh(bmesh.from_edit_mesh(ob.data)) if ob.mode == "EDIT" else None


def cage_explains(theirs, final, ray):
    """Whether Scene.ray_cast's answer where it differs from the final meshes' is the edit
    cage's: its hit lies on an object's cage, or it misses where the final mesh of an object in
    Edit Mode is hit and that object's cage is not."""
    if theirs is not None:
        tree = edit_cage(theirs[0])
        local = bpy.data.objects[theirs[0]].matrix_world.inverted() @ Vector(theirs[2])
        return tree is not None and tree.find_nearest(local)[3] < 1e-5
    tree = edit_cage(final[0])
    if tree is None:
        return False
    inverse = bpy.data.objects[final[0]].matrix_world.inverted()
    return tree.ray_cast(inverse @ Vector(ray[0]), inverse.to_3x3() @ Vector(ray[1]))[0] is None


@pytest.mark.parametrize("case", CASES)
def test_saved_in_a_mode_picks_as_blender(pb, files, case, tmp_path):
    """Open the file as saved (its objects in their mode); every pixel centre of the camera's
    image: the pipeline in this process, and pick.py's single rays and pick map, against
    Blender's ray casts on the same rays.

    Pickball picks the shapes the viewport draws, Blender's evaluated final meshes: it must
    answer as Blender's BVHTree over them on every pixel, and as Scene.ray_cast wherever
    Scene.ray_cast hits those shapes.  Where Scene.ray_cast differs, its hit lies on the edit
    cage of an object in Edit Mode (5.x casts against the cage in Edit Mode; 4.2 too for an
    edited shape key until the final mesh is made real): docs/lecture-notes.md, "Edit Mode"."""
    bpy.ops.wm.open_mainfile(filepath=str(files[case]))
    modes = {o.mode for o in bpy.data.objects if o.type in ("MESH", "ARMATURE")}
    assert modes != {"OBJECT"}, (case, modes)  # the file opened in its mode
    scene_ray_cast = blenders_image(pb)  # first, as a user's script would see it
    final = final_meshes_image(pb)
    cage = 0
    rays = dict(pixel_rays(pb, bpy.context.scene))
    for p, t in scene_ray_cast.items():
        f = final[p]
        same = (t is None) == (f is None) and (t is None or (t[0] == f[0] and np.linalg.norm(t[2] - f[2]) < 1e-4))
        if not same:
            assert cage_explains(t, f, rays[p]), (case, p, t, f)
            cage += 1
    if "EDIT" not in modes:
        assert cage == 0, case
    print(f"\n{case}: Scene.ray_cast on the edit cage at {cage} of {W * H} pixels")
    theirs = with_distance(final, pb)
    assert_same_as_blender(theirs, ours_in_process(pb), (case, "in process"))

    out = tmp_path / "map.npz"
    pixels = [(x, y) for x, y in theirs if (x + y) % 7 == 0]
    args = ["--pick-map", out] + [a for x, y in pixels for a in ("--pixel", x + 0.5, y + 0.5)]
    code, stdout, err = commands.run("pick.py", args, files[case])
    assert code == 0, err
    answers = commands.lines(stdout)[:len(pixels)]
    singles = {p: None if not a["hit"] else (a["object"], a["polygon"], a["distance"], min(a["barycentric"]) < 1e-4)
               for p, a in zip(pixels, answers, strict=True)}
    assert_same_as_blender({p: theirs[p] for p in pixels}, singles, (case, "pick.py --pixel"))
    m = np.load(out)
    names = list(m["objects"])
    mapped = {(x, y): None if m["object"][y, x] < 0 else
              (names[m["object"][y, x]], int(m["polygon"][y, x]), float(m["depth"][y, x]),
               singles[(x, y)][3] if singles.get((x, y)) else True)
              for x, y in theirs}
    assert_same_as_blender(theirs, mapped, (case, "pick.py --pick-map"))
    for p in pixels:  # the map's pixel is the single ray's, bit for bit
        if singles[p] is not None:
            assert mapped[p][:3] == singles[p][:3], (case, p)


def object_mode_twin(path, folder):
    """The same file saved again with every object back in Object Mode."""
    bpy.ops.wm.open_mainfile(filepath=str(path))
    bpy.ops.object.mode_set(mode="OBJECT")
    twin = folder / "object-mode.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(twin))
    return twin


@pytest.mark.parametrize("mode", ["sphere", "box"])
def test_bounding_volume_modes_in_edit_mode(pb, files, tmp_path, mode):
    """pick.py --mode sphere and box on the file saved in Edit Mode (no modifiers: the wrapper)
    answer as on the same scene in Object Mode, where Pickball's volumes are those of the mesh
    (what Blender hits there, ``test_saved_in_a_mode_picks_as_blender``)."""
    edit = files["edit, two objects, no modifiers"]
    twin = object_mode_twin(edit, tmp_path)
    pixels = [a for x in range(0, W, 3) for y in range(1, H, 4) for a in ("--pixel", x + 0.5, y + 0.5)]
    results = []
    for path in (edit, twin):
        code, stdout, err = commands.run("pick.py", ["--mode", mode, *pixels], path)
        assert code == 0, err
        results.append([(a["hit"], a["object"], a["distance"]) for a in commands.lines(stdout)])
    assert results[0] == results[1]
    assert sum(hit for hit, _, _ in results[0]) > 10
    assert {name for hit, name, _ in results[0] if hit} == {"Suzanne", "Icosphere"}


def test_arcball_in_edit_mode(pb, files, tmp_path):
    """arcball.py turns an object in Edit Mode as in Object Mode: Shoemake's ball is sized by the
    object's bounding sphere, read from its geometry (the wrapper's before #19: none)."""
    edit = files["edit, two objects, no modifiers"]
    twin = object_mode_twin(edit, tmp_path)
    out = []
    for path in (edit, twin):
        code, stdout, err = commands.run("arcball.py", ["--object", "Suzanne", "--ball", "shoemake",
                                                        "--drag", 14, 12, 20, 15, 26, 10], path)
        assert code == 0, err
        out.append(json.loads(stdout))
    np.testing.assert_allclose(out[0]["matrix_world"], out[1]["matrix_world"], rtol=0, atol=1e-12)
    assert out[0]["steps"] == out[1]["steps"]
    assert abs(out[0]["steps"][-1]["angle"]) > 0.05


def test_live_scene_follows_edit_mode(pb, files):
    """The live pick scene and the geometry cache, as clicks use them: a file opened in Edit Mode
    is picked as Blender sees it; vertices moved in Edit Mode (through the edit mesh, as Blender's
    tools move them) are seen at the next pick, again after Tab back to Object Mode, and after the
    edit is undone (the undo step's mesh read anew)."""
    live = pb.addon.blender.live
    bpy.ops.wm.open_mainfile(filepath=str(files["edit, two objects, no modifiers"]))
    assert pb.addon.blender.cache.tracking()

    def both_agree(where):
        scene, depsgraph = bpy.context.scene, bpy.context.evaluated_depsgraph_get()
        picked = live.pick_scene(depsgraph, selectable_only=False)
        hits = 0
        for p, (o, d) in pixel_rays(pb, scene):
            if (p[0] + p[1]) % 3:
                continue
            ours, _ = pb.addon.picking.pick(picked, o, d)
            theirs = blenders(scene, depsgraph, o, d)
            assert (ours is None) == (theirs is None), (where, p)
            if ours is not None:
                hits += 1
                assert ours.name == theirs[0], (where, p, ours.name, theirs[0])
                assert np.linalg.norm(ours.location - theirs[2]) < 1e-4, (where, p)
        return hits

    both_agree("opened in edit mode")
    head = bpy.data.objects["Suzanne"]
    bm = bmesh.from_edit_mesh(head.data)
    for v in bm.verts:
        v.co.z += 1.2 if v.co.x > 0 else 0.0
    bmesh.update_edit_mesh(head.data)
    bpy.ops.ed.undo_push(message="move")
    moved = both_agree("moved in edit mode")
    bpy.ops.object.mode_set(mode="OBJECT")
    assert moved == both_agree("back in object mode")
    top = max(v.co.z for v in head.data.vertices)
    assert top > 1.5  # the edit reached the mesh
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.ed.undo()
    both_agree("after undo")


def test_missing_linked_library(pb, tmp_path):
    """A file whose linked library is gone: Blender keeps placeholders for the linked objects
    and their meshes, with no geometry; both Pickball and Scene.ray_cast then see the rest."""
    bpy.ops.wm.read_homefile(use_empty=True)
    monkey((0.4, 0.5, 0.2)).name = "LibHead"
    library = tmp_path / "library.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(library))
    bpy.ops.wm.read_homefile(use_empty=True)
    camera(bpy.context.scene)
    ico((1.5, 2.5, 0.2))
    with bpy.data.libraries.load(str(library), link=True) as (src, dst):
        dst.objects = ["LibHead"]
    bpy.context.scene.collection.objects.link(dst.objects[0])
    main = tmp_path / "main.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(main))
    theirs_before = with_distance(blenders_image(pb), pb)
    assert {t[0] for t in theirs_before.values() if t} == {"LibHead", "Icosphere"}
    library.unlink()
    bpy.ops.wm.open_mainfile(filepath=str(main))
    assert bpy.data.libraries[0].is_missing
    theirs = with_distance(blenders_image(pb), pb)
    assert {t[0] for t in theirs.values() if t} == {"Icosphere"}  # the placeholder has no mesh
    assert_same_as_blender(theirs, ours_in_process(pb), "missing library, in process", least=30)
    code, stdout, err = commands.run("pick.py", ["--pixel", 13.5, 9.5, "--pixel", 22.5, 9.5], main)
    assert code == 0, err
    # (a blender binary reads the file before pick.py starts, and prints its warnings about the
    # missing library on stdout then: pick.py's own lines are the JSON ones)
    answers = [commands.strict_json(line) for line in stdout.splitlines() if line.startswith("{")]
    for (x, y), answer in zip([(13, 9), (22, 9)], answers, strict=True):
        t = theirs[(x, y)]
        assert answer["hit"] == (t is not None) and (t is None or answer["object"] == t[0]), (x, y, answer, t)
