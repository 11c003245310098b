# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #9, class 4 and 6 again: objects and cameras whose numbers are far apart within one
matrix or one mesh, against Blender's own answers.

A long or thin object (one axis 1e6 or 1e-7 times another) is no zero scale: Blender's
``Scene.ray_cast`` hits it, and so must Pickball (``rays.invertible_many`` measures each axis by
its own size), and the arcball turns an object of any scale as it turns one of scale 1.  A camera
whose clip end is 1e14 times its clip start has a far plane float64 cannot tell from infinity; its
rays are the same as those of a camera clipped at 100.  A mesh with a vertex at float32's largest
value, or at infinity, is picked without a word on stderr (numpy's warnings are errors here)."""

import math

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

import scenes

SEED = 9


def cube(scale, location=(0.0, 0.0, 0.0), name="Bar"):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(location=location)
    obj = bpy.context.object
    obj.name, obj.scale = name, scale
    bpy.context.view_layer.update()
    return obj


def pick_scene(pb):
    """The scene as it is now, as a pick reads it."""
    return pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))


def rendered_by(pb, width, height, clip=(0.1, 100.0)):
    """The scene rendered width × height through ``camera_at(*clip)``: (camera, its View)."""
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = width, height, 100
    cam = camera_at(*clip)
    return cam, pb.addon.blender.views.view_from_camera(scene, cam)


def pixel_picks(pb, items, view):
    """Every pixel centre's ray and single-ray pick, row by row from the top: (row, col, origin,
    direction, hit)."""
    for row in range(int(view.height)):
        for col in range(int(view.width)):
            o, d = pb.addon.rays.screen_ray(col + 0.5, row + 0.5, view)
            yield row, col, o, d, pb.addon.picking.pick(items, o, d)[0]


def blender_hit(origin, direction):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    hit, location, _, polygon, obj, _ = bpy.context.scene.ray_cast(depsgraph, Vector(origin), Vector(direction))
    return (obj.name, polygon, np.array(location)) if hit else None


@pytest.mark.parametrize("scale", [(1e6, 1.0, 1.0), (1e7, 1.0, 1.0), (1.0, 1e-7, 1e-7), (1e-20, 1.0, 1e20),
                                   (1e-4, 1e-4, 1e-4), (1e-10, 1e-10, 1e-10)])
def test_long_thin_and_small_objects_are_picked_as_blender_picks_them(pb, scale):
    """Rays from 8 half-sizes away at seeded points of each face: each hits the point aimed at
    (within 1e-5 of the object's size along each axis), and where ``Scene.ray_cast`` hits, the
    same polygon at the same place.  (Blender misses some faces of the 1e-20 by 1e20 box: its
    float32 ray-triangle test; it hits the others.)"""
    obj = cube(scale)
    assert pb.addon.rays.invertible_many(np.array(obj.matrix_world))[0]
    items = pick_scene(pb)
    half = np.array(scale, dtype=float)
    rng = np.random.default_rng(SEED)
    compared = 0
    for axis in range(3):
        for sign in (-1.0, 1.0):
            for _ in range(4):
                target = rng.uniform(-0.9, 0.9, 3) * half
                target[axis] = sign * half[axis]
                origin = target.copy()
                origin[axis] = sign * 8.0 * half[axis]
                direction = target - origin
                ours, _ = pb.addon.picking.pick(items, origin, direction)
                case = (scale, origin, direction)
                assert ours is not None, case
                assert (np.abs(ours.location - target) <= 1e-5 * half).all(), (case, ours.location)
                theirs = blender_hit(origin, direction)
                if theirs is not None:
                    compared += 1
                    assert (ours.name, ours.polygon) == theirs[:2], case
                    assert (np.abs(ours.location - theirs[2]) <= 1e-5 * half).all(), (case, theirs)
    assert compared >= (8 if min(scale) < 1e-15 else 24)


def test_a_zero_axis_is_still_no_object(pb):
    """One axis at zero (or below float64's smallest normal number): not invertible, not picked."""
    for scale in ((0.0, 1.0, 1.0), (1.0, 1.0, 1e-310)):
        obj = cube(scale)
        assert not pb.addon.rays.invertible_many(np.array(obj.matrix_world))[0], scale
        items = pick_scene(pb)
        assert pb.addon.picking.pick(items, (0.0, -8.0, 0.3), (0.0, 1.0, 0.0))[0] is None, scale


@pytest.mark.parametrize("scale", [(1e-4, 1e-4, 1e-4), (1e-10, 1e-10, 1e-10), (1e6, 1.0, 1.0), (1e-3, 1.0, 1e3)])
def test_the_arcball_turns_objects_of_any_scale(pb, scale):
    """A drag (the slides' ball, which is the screen's, whatever the object) turns an object of
    scale ``scale`` exactly as it turns the same object at scale 1."""
    points = [(160.0, 90.0), (190.0, 80.0), (230.0, 60.0)]
    rotations = []
    for s in ((1.0, 1.0, 1.0), scale):
        obj = cube(s)
        view = scenes.camera_view(pb, bpy.context.scene, 320, 180)
        drag = pb.addon.blender.drag.ArcballDrag(obj, view, points[0])
        for x, y in points[1:]:
            drag.move(x, y)
        bpy.context.view_layer.update()
        rotations.append(np.array(obj.rotation_euler))
    assert np.abs(rotations[0]).max() > 0.1  # it turned
    np.testing.assert_allclose(rotations[1], rotations[0], rtol=0, atol=1e-6)


def camera_at(clip_start, clip_end):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, -8.0, 1.0), (math.radians(83), 0.0, 0.0)
    cam.data.clip_start, cam.data.clip_end = clip_start, clip_end
    bpy.context.scene.camera = cam
    bpy.context.view_layer.update()
    return cam


@pytest.mark.parametrize("clip", [(1e-3, 1e14), (1e-6, 1e11), (1e-6, 1e30)])
def test_cameras_with_a_far_plane_at_infinity(pb, clip):
    """Blender's own projection of the camera (``calc_matrix_camera``) is read as the lecture reads
    it: n the clip start, f beyond any finite depth; its rays through seeded pixels are those of
    the same camera clipped at 100 (directions to 1e-12), and a pick through them hits what
    ``Scene.ray_cast`` hits from the ray's start."""
    cube((1.0, 1.0, 1.0), location=(0.3, 0.0, 0.8), name="Cube")
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 320, 180, 100
    cam = camera_at(*clip)
    views = pb.addon.blender.views
    view = views.view_from_camera(scene, cam)
    blender_projection = np.array(cam.calc_matrix_camera(bpy.context.evaluated_depsgraph_get(), x=320, y=180))
    ours_from_blender = pb.addon.rays.View(blender_projection, view.view_matrix, 320, 180)
    for v in (view, ours_from_blender):
        assert v.near == pytest.approx(clip[0], rel=1e-6)
        assert v.far > 1e15 * v.near
    cam.data.clip_end = 100.0
    bpy.context.view_layer.update()
    plain = views.view_from_camera(scene, cam)
    items = pick_scene(pb)
    centre = np.array(world_to_camera_view(scene, cam, Vector((0.3, 0.0, 0.8))))[:2] * (320, 180)
    centre[1] = 180 - centre[1]  # (y from the top, as the lecture's screen)
    rng = np.random.default_rng(SEED)
    hits = 0
    for x, y in centre + rng.uniform(-25, 25, (12, 2)):
        (o1, d1), (o2, d2) = (pb.addon.rays.screen_ray(x, y, v) for v in (view, plain))
        np.testing.assert_allclose(o1, o2, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(d1 / np.linalg.norm(d1), d2 / np.linalg.norm(d2), rtol=0, atol=1e-12)
        ours, _ = pb.addon.picking.pick(items, o1, d1)
        theirs = blender_hit(o1, d1)
        assert (ours is None) == (theirs is None), (x, y)
        if ours is not None:
            hits += 1
            assert (ours.name, ours.polygon) == theirs[:2]
            np.testing.assert_allclose(ours.location, theirs[2], rtol=0, atol=1e-5)
    assert hits >= 10


@pytest.mark.parametrize("value", [3.4e38, math.inf])
def test_a_vertex_at_float32s_end_picks_quietly(pb, value):
    """One of a cube's vertices at float32's largest value (its squares overflow float32 and
    float64 boxes float32) or at infinity, a sphere beside it: picks through the sphere answer as
    ``Scene.ray_cast`` does, and nothing warns (numpy's RuntimeWarnings are errors in the tests),
    single rays and a pick map alike; the pick map is the single rays', spike and all."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(location=(-1.2, 0.0, 0.0))
    co = bpy.context.object.data.vertices[0].co  # (−1, −1, −1): its spike points away from the sphere
    co.x = -value
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.3, 0.0, 0.0))
    cam, view = rendered_by(pb, 64, 36)
    items = pick_scene(pb)
    rng = np.random.default_rng(SEED)
    sphere_hits = 0
    for _ in range(8):
        target = np.array([1.3, 0.0, 0.0]) + rng.uniform(-0.6, 0.6, 3)
        origin = np.array(cam.location)
        ours, _ = pb.addon.picking.pick(items, origin, target - origin)
        theirs = blender_hit(origin, target - origin)
        assert (ours is None) == (theirs is None), target
        if ours is not None:
            sphere_hits += 1
            assert ours.name == theirs[0] == "Sphere"
            np.testing.assert_allclose(ours.location, theirs[2], rtol=0, atol=1e-5)
    assert sphere_hits >= 4
    obj, poly, depth, picked = pb.addon.batch.pick_map(items, view)
    hits = 0
    for row, col, _, _, hit in pixel_picks(pb, items, view):  # the pick map answers as the single rays do
        if hit is None:
            assert obj[row, col] == -1, (row, col)
            continue
        hits += 1
        assert picked[obj[row, col]] is hit.item and poly[row, col] == hit.polygon, (row, col)
        assert depth[row, col] == hit.distance, (row, col)
    assert hits > 100


def test_a_triangle_with_corners_at_float32s_end(pb):
    """A triangle in the plane y = 0 with corners at (−1e37, −1e37), (3.4e38, −1e37) and
    (−1e37, 3.4e38) in x and z (its bounding sphere's centre 1e38 and more away), seen from 8 in
    front: every pixel's ray hits it where it meets y = 0 (to 1e-9 of the distance), the pick
    map's alike.  (Its edges are 1e37 from what the camera sees: Cramer's rule over vertices this
    large tells inside from outside to about 1e22, and no better.)  (Solved from a start moved along
    the ray to the sphere's centre, a hit at t = 8 drowned in the shift; a start within 4 radii
    is not moved.)  Blender's float32 test misses the plane."""
    bpy.ops.wm.read_homefile(use_empty=True)
    big = 3.4e38
    mesh = bpy.data.meshes.new("Huge")
    low = -1e37
    mesh.from_pydata([(low, 0, low), (big, 0, low), (low, 0, big)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("Huge", mesh)
    bpy.context.scene.collection.objects.link(obj)
    cam, view = rendered_by(pb, 32, 18)
    items = pick_scene(pb)
    _, _, depth, _ = pb.addon.batch.pick_map(items, view)
    for row, col, o, d, hit in pixel_picks(pb, items, view):
        t = -o[1] / d[1]  # where the ray meets y = 0 (it looks along +y)
        assert hit is not None and hit.name == "Huge", (row, col)
        np.testing.assert_allclose(hit.location, o + t * d, rtol=0, atol=1e-9 * np.linalg.norm(t * d))
        assert depth[row, col] == hit.distance, (row, col)


def test_a_pick_map_of_an_object_at_the_eye_is_quiet(pb):
    """A cube 1e-30 across 8e-30 in front of the camera (1 from the origin: its corners project
    to 0/0): the pick
    map says nothing on stderr and answers as the single rays do (nothing: it is inside the near
    plane)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    cam = camera_at(1e-6, 100.0)
    cam.location, cam.rotation_euler = (0.0, -8e-30, 1.0), (math.radians(90), 0.0, 0.0)
    bpy.ops.mesh.primitive_cube_add(location=(0.0, 0.0, 1.0))
    bpy.context.object.scale = (1e-30,) * 3
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 32, 18, 100
    bpy.context.view_layer.update()
    items = pick_scene(pb)
    view = pb.addon.blender.views.view_from_camera(scene, cam)
    obj, _, _, _ = pb.addon.batch.pick_map(items, view)
    for row, col, _, _, hit in pixel_picks(pb, items, view):
        assert (obj[row, col] == -1) == (hit is None), (row, col)


@pytest.mark.parametrize("scale", [(1e-20, 1.0, 1e20), (1e6, 1.0, 1.0), (1e-7, 1.0, 1.0)])
def test_a_turned_sheet_or_needle_answers_on_its_rays(pb, scale):
    """A cube scaled ``scale`` and turned (a sheet 2e20 long and 2e-20 thin, a needle) with a
    small cube behind it, through every pixel of a 64 × 36 camera: where a ray hits the cube's
    triangles, the point is where the same ray enters the cube's own box (box mode: the cube is
    its box), to 1e-8 of the point's size; the nearest object is the nearer of the two; and the
    pick map answers as the single rays do, pixel by pixel.  (The hit point is "s + td": the
    vertices' sum "ua + vb + wc" of a triangle 1e20 long is 1e4 off the ray.)  Blender's float32
    test misses the sheet."""
    obj = cube(scale, name="Obj")
    obj.rotation_euler = (0.3, 0.5, 0.7)
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(2.0, 3.0, 0.5))
    cam, view = rendered_by(pb, 64, 36)
    items = pick_scene(pb)
    objects, polygons, depths, picked = pb.addon.batch.pick_map(items, view)
    on_obj = 0
    for row, col, o, d, hit in pixel_picks(pb, items, view):
        if hit is None:
            assert objects[row, col] == -1, (row, col)
            continue
        assert hit.distance == min(h.distance for h in pb.addon.picking.hits_along(items, o, d)[0]), (row, col)
        assert picked[objects[row, col]] is hit.item and polygons[row, col] == hit.polygon, (row, col)
        assert depths[row, col] == hit.distance, (row, col)
        if hit.name == "Obj":
            on_obj += 1
            box, _ = pb.addon.picking.pick(items, o, d, "box")
            assert box is not None and box.name == "Obj", (row, col)
            np.testing.assert_allclose(hit.location, box.location, rtol=0,
                                       atol=1e-8 * (1.0 + np.abs(box.location).max()))
    assert on_obj >= 20
