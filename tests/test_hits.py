# SPDX-License-Identifier: GPL-3.0-or-later
"""Hits on seeded random scenes against Blender's own ``Scene.ray_cast`` and ``Object.ray_cast``."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from scenes import SCENE_SIZE, build_random_scene, random_rays

TOL = 1e-4 * SCENE_SIZE
RAYS = 2000


@pytest.fixture
def random_scene(pb, rng):
    roles = build_random_scene(rng)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return roles, depsgraph


def blender_hit(scene, depsgraph, origin, direction):
    ok, loc, normal, index, obj, mat = scene.ray_cast(depsgraph, Vector(origin), Vector(direction))
    return (obj, np.array(loc), np.array(normal), index, mat) if ok else None


def world_triangle_normal(hit):
    """The unit normal of the hit triangle computed from its world-space vertices."""
    item = hit.item
    g = item.geometry
    m = item.matrix_world
    a, b, c = (m[:3, :3] @ x + m[:3, 3] for x in g.vertices_of(g.index_of_triangle(hit.triangle)))
    n = np.cross(b - a, c - a) * np.sign(np.linalg.det(m[:3, :3]))
    return n / np.linalg.norm(n)


def test_hits_agree_with_scene_ray_cast(pb, random_scene, rng):
    """2,000 seeded rays through a scene of 30-odd objects (non-uniform and negative scale,
    parents, subdivision and array modifiers, n-gons, curve/text/surface, collection instances,
    hidden, disabled, unselectable objects): hit or miss, object, location and polygon as Blender's.

    Pickball is compared with every object Blender's ray cast sees (``selectable_only=False``);
    what differs by design (unselectable objects) is ``test_differences_by_design``."""
    roles, depsgraph = random_scene
    scene = bpy.context.scene
    items = pb.addon.blender.pickables.pickables(depsgraph, selectable_only=False)
    origins, dirs = random_rays(rng, RAYS)
    hits = polygon_ties = object_ties = blender_normal_off = 0
    seen = set()
    for o, d in zip(origins, dirs, strict=True):
        ours, _ = pb.addon.picking.pick(items, o, d)
        theirs = blender_hit(scene, depsgraph, o, d)
        assert (ours is None) == (theirs is None), (o, d, ours and ours.name, theirs and theirs[0].name)
        if ours is None:
            continue
        hits += 1
        obj, loc, normal, index, mat = theirs
        assert np.linalg.norm(ours.location - loc) <= TOL, (o, d, ours.name, obj.name, ours.location, loc)
        if ours.object != obj:
            # two surfaces at the same distance (overlapping array copies, instances): a tie
            assert abs(ours.distance - np.linalg.norm(loc - o)) <= TOL, (ours.name, obj.name)
            object_ties += 1
            continue
        seen.add(obj.name)
        if ours.polygon != index:
            # on an edge shared by two polygons either answer is right
            assert min(ours.barycentric) < 1e-4, (ours.name, ours.polygon, index, ours.barycentric)
            polygon_ties += 1
            continue
        if ours.normal @ normal < 1 - 1e-4:
            # Blender 4.2's Scene.ray_cast turns the face normal into world space by the world
            # matrix itself, not its inverse transpose, so its normals lean on non-uniformly scaled
            # objects (5.x uses the inverse transpose, as we do): there the truth is the hit triangle's own normal,
            # built from its world-space vertices (its winding flips under a mirroring matrix, where
            # the normal keeps pointing out of the surface, as 5.x's does), and ours must be that.
            assert ours.normal @ world_triangle_normal(ours) > 1 - 1e-9, (ours.name, normal)
            blender_normal_off += 1
    if bpy.app.version >= (5, 0, 0):
        assert blender_normal_off == 0
    print(f"\n{RAYS} rays, {hits} hits, {len(seen)} objects hit; ties: {object_ties} object, "
          f"{polygon_ties} polygon; Blender {bpy.app.version_string} normal off on {blender_normal_off} "
          "hits")
    assert hits > RAYS / 5
    assert object_ties + polygon_ties <= 0.01 * hits
    # the scene's special cases were really exercised
    assert roles["zero_scale"].name not in seen
    for role in ("parented", "constrained", "curve", "text", "surface"):
        assert roles[role].name in seen, role
    assert {"inst_src_monkey", "inst_src_cube"} & seen
    assert {"vert_instanced_cone", "gn_instancer"} <= seen, seen


def test_object_space_hits_agree_with_object_ray_cast(pb, random_scene, rng):
    """Each object's hit, in its own space (step 3), against ``Object.ray_cast`` on the evaluated
    object with the same object-space ray: location (object space) and polygon."""
    roles, depsgraph = random_scene
    # (Object.ray_cast sees an object's own mesh, not the instances it makes)
    items = [i for i in pb.addon.blender.pickables.pickables(depsgraph, selectable_only=False) if not i.is_instance]
    origins, dirs = random_rays(rng, 800)
    checked = 0
    for o, d in zip(origins, dirs, strict=True):
        for hit in pb.addon.picking.hits_along(items, o, d)[0]:
            item = hit.item
            s, dd = pb.addon.rays.object_ray(o, d, item.inverse_world)
            ob_eval = hit.object.evaluated_get(depsgraph)
            ok, loc, normal, index = ob_eval.ray_cast(Vector(s), Vector(dd))
            assert ok, hit.name
            p_obj = item.inverse_world[:3, :3] @ hit.location + item.inverse_world[:3, 3]
            scale = max(1.0, float(np.abs(p_obj).max()))
            assert np.linalg.norm(p_obj - np.array(loc)) <= 1e-4 * scale * 10, hit.name
            assert index == hit.polygon or min(hit.barycentric) < 1e-4, (hit.name, index, hit.polygon)
            checked += 1
    assert checked > 200


def test_differences_by_design(pb, clean_scene):
    """What Pickball sees differs from ``Scene.ray_cast`` in one way, by design: an unselectable
    object (``hide_select``, its own or its collection's) is hit by Blender's ray cast but is not
    pickable, since picking is for selection.  Hidden (eye), disabled-in-viewports objects and
    excluded collections: neither sees them, nor a zero scale (a cube flattened to a square: its
    world matrix is not invertible, and the lecture's step 3 needs M_world⁻¹; skipped, no crash).
    One cube per case, a ray straight down at each."""
    scene = clean_scene
    cases = {}
    for i, case in enumerate(("visible", "unselectable", "hidden", "disabled", "excluded",
                              "unselectable_collection", "zero_scale")):
        bpy.ops.mesh.primitive_cube_add(location=(3.0 * i, 0, 0))
        cases[case] = obj = bpy.context.object
        obj.name = case
    cases["unselectable"].hide_select = True
    cases["hidden"].hide_set(True)
    cases["disabled"].hide_viewport = True
    cases["zero_scale"].scale = (1.0, 1.0, 0.0)
    for case, prop in (("excluded", "exclude"), ("unselectable_collection", None)):
        col = bpy.data.collections.new(case)
        scene.collection.children.link(col)
        scene.collection.objects.unlink(cases[case])
        col.objects.link(cases[case])
        if prop:
            bpy.context.view_layer.layer_collection.children[col.name].exclude = True
        else:
            col.hide_select = True
    depsgraph = bpy.context.evaluated_depsgraph_get()
    picked = pb.addon.blender.pickables.pickables(depsgraph)
    everything = pb.addon.blender.pickables.pickables(depsgraph, selectable_only=False)
    expect_blender = {"visible": True, "unselectable": True, "hidden": False, "disabled": False,
                      "excluded": False, "unselectable_collection": True, "zero_scale": False}
    expect_pickball = {"visible": True}
    for case, obj in cases.items():
        origin, d = np.array([3.0 * list(cases).index(case) + 0.1, 0.2, 10.0]), np.array([0, 0, -1.0])
        theirs = blender_hit(scene, depsgraph, origin, d)
        ours, _ = pb.addon.picking.pick(picked, origin, d)
        ours_all, _ = pb.addon.picking.pick(everything, origin, d)
        assert (theirs is not None and theirs[0] == obj) == expect_blender[case], case
        assert (ours is not None and ours.object == obj) == expect_pickball.get(case, False), case
        # with selectable_only=False Pickball sees exactly what Blender's ray cast sees
        assert (ours_all is not None and ours_all.object == obj) == expect_blender[case], case


def _whole_box(ob_eval):
    corners = np.array([c[:] for c in ob_eval.bound_box], dtype=float)
    return corners.min(axis=0), corners.max(axis=0)


def test_a_stand_ins_box_is_blenders_whole_box(pb, random_scene):
    """``pickables.stand_in_box`` reads Blender's box from two of its eight corners, and
    ``stand_in_boxes`` every object's in one read off the originals: on every evaluated object of
    the random scene (modifiers, parents, curves, a text, a surface), the smallest and largest of
    all eight, per coordinate, to the bit (``stand_in_boxes`` for the meshes shown as they are,
    whose boxes it stands in for)."""
    _, depsgraph = random_scene
    objects = bpy.context.view_layer.objects
    bulk_lo, bulk_hi = pb.addon.blender.pickables.stand_in_boxes(objects)
    checked = meshes = 0
    for k, obj in enumerate(objects):
        ob_eval = obj.evaluated_get(depsgraph)
        whole_lo, whole_hi = _whole_box(ob_eval)
        lo, hi = pb.addon.blender.pickables.stand_in_box(ob_eval)
        np.testing.assert_array_equal(lo, whole_lo)
        np.testing.assert_array_equal(hi, whole_hi)
        if obj.type == "MESH" and not len(obj.modifiers):  # (the meshes shown as they are)
            np.testing.assert_array_equal(bulk_lo[k], whole_lo, err_msg=obj.name)
            np.testing.assert_array_equal(bulk_hi[k], whole_hi, err_msg=obj.name)
            meshes += 1
        checked += bool((whole_hi > whole_lo).all())
    assert checked >= 20 and meshes >= 10


def test_a_stand_in_in_edit_mode_is_the_edit_meshs_box(pb, clean_scene):
    """A mesh in Edit Mode whose vertices moved 6 along x (bmesh, as a user's edit does): its
    stand-in is the evaluated box of the edit mesh (on Blender 4.2 the original's box is still the
    one before), and a ray through where the cube went hits where Blender's does.  The other
    meshes' boxes, one shown as it is (read off the originals) and one with an Array modifier
    (read off the evaluated object), are Blender's too."""
    import bmesh

    bpy.ops.mesh.primitive_cube_add(location=(0, 0, 0))
    edited = bpy.context.object
    bpy.ops.mesh.primitive_uv_sphere_add(location=(0, 6, 0))
    plain = bpy.context.object
    bpy.ops.mesh.primitive_uv_sphere_add(location=(0, -6, 0))
    arrayed = bpy.context.object
    arrayed.modifiers.new("Array", "ARRAY").count = 2
    bpy.context.view_layer.objects.active = edited
    bpy.ops.object.select_all(action="DESELECT")
    edited.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    bm = bmesh.from_edit_mesh(edited.data)
    for v in bm.verts:
        v.co.x += 6.0
    bmesh.update_edit_mesh(edited.data)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    table = pb.addon.blender.pickables.gather(depsgraph, cache=pb.addon.blender.cache.GeometryCache())
    boxes = {table.objects[o].name: table.slots[s].box for o, s in zip(table.owner, table.slot, strict=True)}
    for obj in (edited, plain, arrayed):
        lo, hi = _whole_box(obj.evaluated_get(depsgraph))
        np.testing.assert_array_equal(boxes[obj.name][0], lo, err_msg=obj.name)
        np.testing.assert_array_equal(boxes[obj.name][1], hi, err_msg=obj.name)
    assert boxes[edited.name][0][0] == 5.0
    origin, d = np.array([6.5, 0.3, 10.0]), np.array([0.0, 0.0, -1.0])  # where the cube went
    ok, location, *_ = bpy.context.scene.ray_cast(depsgraph, Vector(origin), Vector(d))
    hit, _ = pb.addon.picking.pick(table, origin, d)
    bpy.ops.object.mode_set(mode="OBJECT")
    assert ok and hit is not None and hit.object == edited
    np.testing.assert_allclose(hit.location, np.array(location), atol=1e-5)
