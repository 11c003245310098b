# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's side of the exercise's cases: real cameras and scenes, and Blender's own answer for
each, handed to the pure grader (``addon/lecture/exercise``) as numbers.

- ``camera_ray``: a camera's own matrices (``calc_matrix_camera``: m11, m22; its clip start: n)
  give the inputs, ``bpy_extras.view3d_utils.region_2d_to_vector_3d`` (on the camera's view)
  the direction, taken into camera space by ``Matrix.inverted``;
- ``camera_to_world``: the camera's ``matrix_world`` applied by mathutils;
- ``world_to_object``: ``Matrix.inverted`` of an object's ``matrix_world``;
- ``ray_triangle``: ``mathutils.geometry.intersect_ray_tri``;
- ``pick``: ``Scene.ray_cast`` on a real scene of meshes (non-uniform and negative scales);
  and the whole pipeline: a pixel put on an object by ``world_to_camera_view``, the student's
  camera_ray, camera_to_world and pick from it, against ``Scene.ray_cast`` along view3d_utils'
  ray;
- ``axis_angle``: ``Vector.rotation_difference``; ``axis_to_object``: the camera's and the
  object's rotations in mathutils.

Blender computes in float32: where its answer and the reference's (float64) differ by more than
the grader's Blender tolerance the case keeps the reference's answer only, and is counted in
``BlenderCases.set_aside`` (near an edge, float32 can fall on the other side).
"""

from dataclasses import dataclass, field
from types import SimpleNamespace

import bpy
import numpy as np
from bpy_extras import object_utils, view3d_utils
from mathutils import Matrix, Vector, geometry

from ..lecture import exercise as ex

#: view3d_utils unprojects in float32 a point close to the eye: its direction carries ~2e-4 of
#: cancellation error (``tests/test_rays.py::test_viewport_rays_match_view3d_utils``).
VIEW3D_RTOL = 5e-4


@dataclass
class BlenderCases:
    """The cases made with Blender, by step ("pipeline" for the whole pipeline), and the labels of
    those whose Blender answer was set aside (it differs from the reference's by float32)."""
    cases: dict = field(default_factory=dict)
    set_aside: list = field(default_factory=list)

    def add(self, case):
        if case.blender is not None and case.step != "pipeline" and not ex.blender_agrees(case, case.expected):
            self.set_aside.append(f"{case.step}: {case.label}")
            case.blender = None
        self.cases.setdefault(case.step, []).append(case)


def _array(m):
    return np.array(m, dtype=float)


def _camera(scene, rng, w, h, collection):
    data = bpy.data.cameras.new("Exercise camera")
    data.lens = float(rng.uniform(18, 85))
    data.sensor_fit = ("AUTO", "HORIZONTAL", "VERTICAL")[int(rng.integers(3))]
    data.clip_start = float(rng.uniform(0.05, 0.8))
    data.clip_end = 200.0
    cam = bpy.data.objects.new("Exercise camera", data)
    collection.objects.link(cam)
    eye = Vector(rng.uniform(-3, 3, 3)) + Vector((0.0, -14.0, 4.0))
    target = Vector(rng.uniform(-1.5, 1.5, 3))
    cam.rotation_euler = (target - eye).to_track_quat("-Z", "Y").to_euler()
    cam.rotation_euler.rotate_axis("Z", float(rng.uniform(-0.4, 0.4)))  # a camera rolled a little
    cam.location = eye
    return cam


def _camera_numbers(cam, depsgraph, w, h):
    """What the student's functions get of a camera: (n, m11, m22) from its own projection
    (``calc_matrix_camera``) and (u, v, n_axis, eye) from its matrix_world."""
    p = cam.calc_matrix_camera(depsgraph, x=w, y=h, scale_x=1.0, scale_y=1.0)
    m = cam.matrix_world
    rot = m.to_3x3().normalized()
    u, v, back = (np.array(rot.col[k], dtype=float) for k in range(3))
    return (float(cam.data.clip_start), float(p[0][0]), float(p[1][1])), (u, v, -back, np.array(m.translation)), p


def _view(cam, p, w, h):
    """The camera's view as view3d_utils reads a region and its RegionView3D."""
    view_matrix = cam.matrix_world.inverted()
    rv3d = SimpleNamespace(view_matrix=view_matrix, perspective_matrix=p @ view_matrix, is_perspective=True)
    return SimpleNamespace(width=w, height=h), rv3d


def _blender_ray(cam, p, w, h, x_s, y_s):
    """view3d_utils' world ray through the screen point (x_s, y_s) (y down: the region's y is
    h - y_s): (origin, unit direction)."""
    region, rv3d = _view(cam, p, w, h)
    coord = (x_s, h - y_s)
    return (Vector(view3d_utils.region_2d_to_origin_3d(region, rv3d, coord)),
            Vector(view3d_utils.region_2d_to_vector_3d(region, rv3d, coord)))


def _mesh_object(name, triangles, world_row, collection):
    tris = np.asarray(triangles, dtype=float)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(p) for p in tris.reshape(-1, 3)], [], [(3 * k, 3 * k + 1, 3 * k + 2)
                                                                  for k in range(len(tris))])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    obj.matrix_world = Matrix(np.asarray(world_row, dtype=float).T.tolist())
    return obj


def _scene_objects(rng, count, collection):
    """``count`` meshes of the exercise's kinds with random world matrices (non-uniform scales,
    some negative), placed about the origin: (Blender objects, the contract's object dicts, each
    with the world matrix as Blender holds it)."""
    objs, dicts = [], []
    for k in range(count):
        kind = ex.KINDS[int(rng.integers(len(ex.KINDS)))]
        world = ex._world(rng)
        world[3, :3] = rng.uniform(-3, 3, 3)
        d = ex.pick_object(kind, world)
        obj = _mesh_object(f"Exercise {k} {kind}", d["triangles"], world, collection)
        objs.append(obj)
        dicts.append(d)
    bpy.context.view_layer.update()
    for obj, d in zip(objs, dicts, strict=True):
        d["world"] = _array(obj.matrix_world).T  # as Blender keeps it (float32), in row form
    return objs, dicts


def _ray_cast(scene, depsgraph, objs, origin, direction):
    """``Scene.ray_cast``: (index into objs, location) or None."""
    hit, location, _normal, _index, obj, _matrix = scene.ray_cast(depsgraph, Vector(origin), Vector(direction))
    if not hit:
        return None
    names = [o.name for o in objs]
    original = getattr(obj, "original", obj)
    if original.name not in names:
        return None
    return names.index(original.name), np.array(location, dtype=float)


def make_cases(seed, cameras=4, scenes=4):
    """Every step's cases with Blender's own answer, made in the context's scene (objects added in
    a collection of their own and removed after; the render size restored): a ``BlenderCases``."""
    rng = np.random.default_rng(seed)
    scene = bpy.context.scene
    render = scene.render
    saved = (render.resolution_x, render.resolution_y, render.resolution_percentage, render.pixel_aspect_x,
             render.pixel_aspect_y, scene.camera)
    collection = bpy.data.collections.new("Pickball exercise")
    scene.collection.children.link(collection)
    out = BlenderCases()
    try:
        for k in range(max(cameras, scenes)):
            w, h = int(rng.integers(320, 1600)), int(rng.integers(240, 1200))
            render.resolution_x, render.resolution_y, render.resolution_percentage = w, h, 100
            render.pixel_aspect_x = render.pixel_aspect_y = 1.0
            cam = _camera(scene, rng, w, h, collection)
            scene.camera = cam
            objs, dicts = _scene_objects(rng, int(rng.integers(2, 5)), collection)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            (n, m11, m22), (u, v, n_axis, eye), p = _camera_numbers(cam, depsgraph, w, h)
            if k < cameras:
                _camera_cases(out, k, rng, cam, p, w, h, (n, m11, m22), (u, v, n_axis, eye))
            if k < scenes:
                _scene_cases(out, k, rng, scene, depsgraph, cam, p, w, h, (n, m11, m22), (u, v, n_axis, eye),
                             objs, dicts)
            for obj in [cam, *objs]:
                data = obj.data
                bpy.data.objects.remove(obj)
                (bpy.data.cameras if isinstance(data, bpy.types.Camera) else bpy.data.meshes).remove(data)
        _mathutils_cases(out, rng)
    finally:
        bpy.data.collections.remove(collection)
        (render.resolution_x, render.resolution_y, render.resolution_percentage, render.pixel_aspect_x,
         render.pixel_aspect_y, scene.camera) = saved
    return out


def _camera_cases(out, k, rng, cam, p, w, h, lens, frame):
    n, m11, m22 = lens
    u, v, n_axis, eye = frame
    to_camera = cam.matrix_world.to_3x3().normalized().inverted()  # (Matrix.inverted)
    pixels = [(0.0, 0.0), (float(w), float(h)), *((float(rng.uniform(0, w)), float(rng.uniform(0, h)))
                                                   for _ in range(3))]
    for x_s, y_s in pixels:
        label = f"camera {k + 1}, pixel ({x_s:.6g}, {y_s:.6g})"
        _, direction = _blender_ray(cam, p, w, h, x_s, y_s)
        d = to_camera @ direction
        lecture = np.array([d.x, d.y, -d.z]) / d.length  # Blender's camera space -> the slides' (+z)
        out.add(ex.blender_case("camera_ray", label, (x_s, y_s, w, h, n, m11, m22),
                                "view3d_utils.region_2d_to_vector_3d", lecture, VIEW3D_RTOL))
        start_c, direction_c = ex.reference_camera_ray(x_s, y_s, w, h, n, m11, m22)
        m = cam.matrix_world.normalized()
        flip = np.array([1.0, 1.0, -1.0])
        start_w = np.array(m @ Vector(start_c * flip))
        direction_w = np.array(m.to_3x3() @ Vector(direction_c * flip))
        out.add(ex.blender_case("camera_to_world", label, (start_c, direction_c, u, v, n_axis, eye),
                                "the camera's matrix_world", (start_w, direction_w)))


def _scene_cases(out, k, rng, scene, depsgraph, cam, p, w, h, lens, frame, objs, dicts):
    n, m11, m22 = lens
    u, v, n_axis, eye = frame
    for j, (obj, d) in enumerate(zip(objs, dicts, strict=True)):
        s, dw = rng.uniform(-8, 8, 3), ex._unit(rng) * float(rng.uniform(0.3, 3))
        inv = obj.matrix_world.inverted()
        answer = (np.array(inv @ Vector(s)), np.array(inv.to_3x3() @ Vector(dw)))
        out.add(ex.blender_case("world_to_object", f"scene {k + 1}, object {j}", (s, dw, d["world"]),
                                "Matrix.inverted", answer))
    for r in range(4):  # rays aimed at a point of an object (or anywhere, one in four)
        s = rng.uniform(-9, 9, 3)
        target = ex._point_on(dicts[int(rng.integers(len(dicts)))], rng) if r else rng.uniform(-4, 4, 3)
        d_w = target - s
        out.add(ex.blender_case("pick", f"scene {k + 1}, ray {r + 1}", (s, d_w, dicts), "Scene.ray_cast",
                                _ray_cast(scene, depsgraph, objs, s, d_w)))
    for _ in range(3):  # the whole pipeline from a pixel on an object
        target = Vector(ex._point_on(dicts[int(rng.integers(len(dicts)))], rng))
        x, y, _ = object_utils.world_to_camera_view(scene, cam, target)
        x_s, y_s = float(x) * w, (1.0 - float(y)) * h
        origin, direction = _blender_ray(cam, p, w, h, x_s, y_s)
        out.add(ex.blender_case("pipeline", f"scene {k + 1}, pixel ({x_s:.6g}, {y_s:.6g})",
                                (x_s, y_s, w, h, n, m11, m22, u, v, n_axis, eye, dicts),
                                "Scene.ray_cast along view3d_utils' ray",
                                _ray_cast(scene, depsgraph, objs, origin, direction)))


def _mathutils_cases(out, rng, count=8):
    for k in range(count):  # triangles: hits well inside, misses well outside, and behind the start
        a, b, c = (rng.uniform(-3, 3, 3) for _ in range(3))
        inside = k % 3 != 2
        uv = rng.uniform(0.15, 0.4, 2) if inside else rng.uniform(-0.8, -0.2, 2)
        point = uv[0] * a + uv[1] * b + (1 - uv.sum()) * c
        s = rng.uniform(-8, 8, 3)
        d = (point - s) * (1 if k % 4 else -1)
        found = geometry.intersect_ray_tri(Vector(a), Vector(b), Vector(c), Vector(d), Vector(s), True)
        out.add(ex.blender_case("ray_triangle", f"triangle {k + 1}", (s, d, a, b, c),
                                "mathutils.geometry.intersect_ray_tri",
                                None if found is None else np.array(found, dtype=float)))
    for k in range(count):
        v0 = ex.reference_ball_point(*rng.uniform(0, 1, 2) * (640, 480), 640, 480)
        v1 = ex.reference_ball_point(*rng.uniform(0, 1, 2) * (640, 480), 640, 480)
        q = Vector(v0).rotation_difference(Vector(v1))
        out.add(ex.blender_case("axis_angle", f"ball points {k + 1}", (v0, v1), "Vector.rotation_difference",
                                (np.array(q.axis, dtype=float), float(q.angle))))
    for k in range(count):
        cam_rot = Matrix(ex._rotation(rng).tolist())
        obj_rot = Matrix(ex._rotation(rng).tolist())
        axis = ex._unit(rng)
        world = cam_rot @ Vector(axis)  # the ball's frame is the camera's (Blender's: z backward)
        theirs = (obj_rot.inverted() @ world).normalized()
        u, v, back = (np.array(cam_rot.col[j], dtype=float) for j in range(3))
        out.add(ex.blender_case("axis_to_object", f"rotations {k + 1}",
                                (axis, u, v, -back, np.array(obj_rot, dtype=float).T),
                                "mathutils: the camera's rotation, the object's inverted", np.array(theirs)))
