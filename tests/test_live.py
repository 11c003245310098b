# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #10: the pick scene that lives between clicks (``addon/blender/live``) stays in step with
Blender.  After each kind of change, every ray's answer through the live scene is Blender's own
``Scene.ray_cast`` on the same depsgraph; and moves are patched in place, not gathered again."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from scenes import SCENE_SIZE, build_random_scene, random_rays

TOL = 1e-4 * SCENE_SIZE
RAYS = 300


def agree_with_blender(pb, rng, rays=RAYS):
    """Pick ``rays`` seeded rays through the live scene (every object Blender's ray cast sees:
    ``selectable_only=False``) and through ``Scene.ray_cast``: the same hit or miss, object (or a
    tie at the same distance) and location.  Returns the number of hits."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    scene = bpy.context.scene
    live = pb.addon.blender.live
    origins, dirs = random_rays(rng, rays)
    hits = 0
    for o, d in zip(origins, dirs, strict=True):
        pick_scene = live.pick_scene(depsgraph, bpy.context.view_layer, selectable_only=False)
        ours, _ = pb.addon.picking.pick(pick_scene, o, d)
        ok, loc, _, _, obj, _ = scene.ray_cast(depsgraph, Vector(o), Vector(d))
        assert (ours is None) == (not ok), (o, d, ours and ours.name, ok and obj.name)
        if ours is None:
            continue
        hits += 1
        assert np.linalg.norm(ours.location - np.array(loc)) <= TOL, (ours.name, obj.name)
        if ours.object != obj.original and (ours.instance is None or ours.object.name != obj.name):
            assert abs(ours.distance - np.linalg.norm(np.array(loc) - o)) <= TOL, (ours.name, obj.name)
    return hits


@pytest.fixture
def live_scene(pb, rng):
    roles = build_random_scene(rng)
    live = pb.addon.blender.live.LIVE
    assert pb.addon.blender.cache.tracking(), "the add-on tracks Blender's updates"
    agree_with_blender(pb, rng)
    return roles, live


def test_moves_are_patched_in_place(pb, rng, live_scene):
    """Moving objects (and a parent, which moves its child) patches their rows: no new gather,
    and every answer is Blender's."""
    roles, live = live_scene
    builds, patches = live.builds, live.patches
    for name in ("obj00_cube", "obj08_cube"):
        ob = bpy.data.objects[name]
        ob.location.x += 2.5
        ob.rotation_euler.z += 0.7
    bpy.data.objects["obj05_torus"].location.y -= 1.5  # the parent of obj04, of obj03
    assert agree_with_blender(pb, rng) > 30
    assert live.builds == builds and live.patches == patches + 1


@pytest.mark.parametrize("change", ["add", "delete", "hide", "unhide", "hide_select", "disable", "exclude",
                                    "include", "modifier", "mesh_edit", "instancer_moved", "frame"])
def test_changes_against_scene_ray_cast(pb, rng, live_scene, change):
    """Each kind of change, then a live pick of 300 rays against Blender's: added, deleted,
    hidden and unhidden objects, selectability, collections excluded and included again, a
    modifier, a mesh edit, a moved collection instance, a frame change."""
    roles, live = live_scene
    builds = live.builds
    if change == "add":
        bpy.ops.mesh.primitive_torus_add(location=(1.0, 2.0, 0.5), major_radius=2.5)
    elif change == "delete":
        bpy.data.objects.remove(bpy.data.objects["obj05_torus"])
    elif change in ("hide", "unhide"):
        ob = bpy.data.objects["obj09_uv_sphere"]
        ob.hide_set(True)
        if change == "unhide":
            agree_with_blender(pb, rng, 50)
            ob.hide_set(False)
    elif change == "hide_select":  # Blender's ray cast still sees it; a click would not
        bpy.data.objects["obj06_monkey"].hide_select = True
    elif change == "disable":
        bpy.data.objects["obj07_grid"].hide_viewport = True
    elif change in ("exclude", "include"):
        layer = bpy.context.view_layer.layer_collection.children
        collection = bpy.data.collections.new("Moved")
        bpy.context.scene.collection.children.link(collection)
        for name in ("obj08_cube", "obj12_cone"):
            ob = bpy.data.objects[name]
            for c in ob.users_collection:
                c.objects.unlink(ob)
            collection.objects.link(ob)
        agree_with_blender(pb, rng, 50)
        layer["Moved"].exclude = True
        if change == "include":
            agree_with_blender(pb, rng, 50)
            layer["Moved"].exclude = False
    elif change == "modifier":
        bpy.data.objects["obj10_ico_sphere"].modifiers.new("Twist", "SIMPLE_DEFORM").angle = 1.2
    elif change == "mesh_edit":
        mesh = bpy.data.objects["obj14_monkey"].data
        co = np.empty(len(mesh.vertices) * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
        mesh.vertices.foreach_set("co", co * 1.7)
        mesh.update()
    elif change == "instancer_moved":
        roles["instancer0"].location.z += 3.0
    elif change == "frame":
        ob = bpy.data.objects["obj02_ico_sphere"]
        ob.keyframe_insert("location", frame=1)
        ob.location.x += 4.0
        ob.keyframe_insert("location", frame=20)
        bpy.context.scene.frame_set(20)
    assert agree_with_blender(pb, rng) > 30
    if change != "hide_select":  # (the live scene here is Blender's set: unselectable objects too)
        assert live.builds > builds, "gathered again"


def test_view_layers_and_file_loads(pb, rng, live_scene, tmp_path):
    """Another view layer gets a scene of its own, with its own visibility (a collection excluded
    there only), and it is Blender's; a file load drops the old scene and its objects."""
    _, live = live_scene
    collection = bpy.data.collections.new("OnlyHere")
    bpy.context.scene.collection.children.link(collection)
    for name in ("obj00_cube", "obj01_uv_sphere", "obj02_ico_sphere"):
        ob = bpy.data.objects[name]
        for c in ob.users_collection:
            c.objects.unlink(ob)
        collection.objects.link(ob)
    other = bpy.context.scene.view_layers.new("Other")
    other.layer_collection.children["OnlyHere"].exclude = True
    other.layer_collection.children["InstanceSource"].exclude = True
    with bpy.context.temp_override(view_layer=other):
        depsgraph = bpy.context.evaluated_depsgraph_get()
        assert depsgraph.view_layer == other
        scene = pb.addon.blender.live.pick_scene(depsgraph, other, selectable_only=False)
        assert live.key[1] == other.as_pointer()
        names = {item.name for item in scene.items}
        assert "obj00_cube" not in names and "obj03_cylinder_ngon" in names
        origins, dirs = random_rays(rng, 200)
        for o, d in zip(origins, dirs, strict=True):
            ours, _ = pb.addon.picking.pick(scene, o, d)
            ok, loc, _, _, obj, _ = bpy.context.scene.ray_cast(depsgraph, Vector(o), Vector(d))
            assert (ours is None) == (not ok), (ours and ours.name, ok and obj.name)
            if ok:
                assert np.linalg.norm(ours.location - np.array(loc)) <= TOL
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert live.scene is None, "a file load leaves nothing of the old scene"
    assert agree_with_blender(pb, rng) > 30


def test_bulk_instances_are_the_depsgraphs(pb):
    """The geometry-nodes instances read in bulk (Blender 5.0 and newer) are the rows
    ``depsgraph.object_instances`` gives: the same matrices, geometry and reported objects."""
    pickables = pb.addon.blender.pickables
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=8, radius=0.3)
    ball = bpy.context.object
    ball.hide_set(True)
    bpy.ops.mesh.primitive_cube_add()
    host = bpy.context.object
    mod = host.modifiers.new("GN", "NODES")
    ng = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    ng.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    out, inp = ng.nodes.new("NodeGroupOutput"), ng.nodes.new("NodeGroupInput")
    points = ng.nodes.new("GeometryNodeMeshGrid")
    points.inputs["Vertices X"].default_value, points.inputs["Vertices Y"].default_value = 7, 5
    rotate = ng.nodes.new("GeometryNodeInstanceOnPoints")
    info = ng.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = ball
    as_object = ng.nodes.new("GeometryNodeInstanceOnPoints")
    info2 = ng.nodes.new("GeometryNodeObjectInfo")
    info2.inputs["Object"].default_value = ball
    info2.inputs["As Instance"].default_value = True
    join = ng.nodes.new("GeometryNodeJoinGeometry")
    ng.links.new(points.outputs["Mesh"], rotate.inputs["Points"])
    ng.links.new(info.outputs["Geometry"], rotate.inputs["Instance"])
    ng.links.new(points.outputs["Mesh"], as_object.inputs["Points"])
    ng.links.new(info2.outputs["Geometry"], as_object.inputs["Instance"])
    rotate.inputs["Rotation"].default_value = (0.3, 0.2, 0.9)
    as_object.inputs["Scale"].default_value = (0.5, 0.7, 1.2)
    ng.links.new(rotate.outputs["Instances"], join.inputs[0])
    ng.links.new(as_object.outputs["Instances"], join.inputs[0])
    ng.links.new(inp.outputs[0], join.inputs[0])
    ng.links.new(join.outputs[0], out.inputs[0])
    mod.node_group = ng
    host.location, host.rotation_euler = (1.0, -2.0, 0.5), (0.4, 0.0, 0.3)
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def rows(table):
        out = []
        for k in range(len(table)):
            inst = table.instancer[k]
            out.append((table.names[table.owner[k]], table.names[inst] if inst >= 0 else None,
                        len(table.slots[table.slot[k]].get().tri_a), tuple(np.round(table.matrices[k], 5).ravel())))
        return sorted(out)
    fresh = pb.addon.blender.cache.GeometryCache
    bulk = pickables.gather(depsgraph, selectable_only=False, cache=fresh())
    loop = pickables.gather(depsgraph, selectable_only=False, cache=fresh(), bulk=False)
    assert len(bulk) == 1 + 2 * 35
    assert rows(bulk) == rows(loop)
    if pickables.BULK_INSTANCES:
        assert len(bulk.slots) == 3  # the host, the sphere as geometry, the sphere object
