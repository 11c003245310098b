# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender adapter: reads views and evaluated geometry out of Blender into numpy.

This is the only module of ``addon/`` that imports bpy.  It reads; it never changes the scene.
Geometry comes from the evaluated mesh's loop triangles through ``foreach_get`` (no per-vertex
Python loops); views from a viewport region's own matrices or from a camera's parameters.
"""

import bpy
import numpy as np

from .geometry import Geometry
from .picking import Pickable
from .projection import CameraParams, camera_projection
from .rays import View

#: Object types whose evaluated geometry is a mesh that the viewport draws (and Blender's
#: ray casts hit): meshes with their modifiers, curves, text and surfaces, metaballs.
GEOMETRY_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}


def matrix(m):
    """A mathutils Matrix as a float64 numpy array (rows as Blender prints them)."""
    return np.array([list(row) for row in m], dtype=float)


# --- views ------------------------------------------------------------------------------------

def view_from_region(region, rv3d):
    """The View of a 3D viewport region: its own projection (perspective, orthographic, or camera
    view with zoom and offset: Blender has folded all of it into ``window_matrix``) and view
    matrix, and the region's size in pixels."""
    return View(matrix(rv3d.window_matrix), matrix(rv3d.view_matrix), region.width, region.height)


def render_size(scene):
    """The render resolution in pixels, percentage applied, as Blender rounds it."""
    r = scene.render
    return (max(1, int(r.resolution_x * r.resolution_percentage / 100)),
            max(1, int(r.resolution_y * r.resolution_percentage / 100)))


def camera_params(camera_data):
    """The parameters ``projection.camera_projection`` needs, read off a ``bpy.types.Camera``."""
    if camera_data.type not in {"PERSP", "ORTHO"}:
        raise ValueError(f"camera '{camera_data.name}' is {camera_data.type.lower()}: "
                         "only perspective and orthographic cameras can be picked through")
    return CameraParams(camera_data.type == "ORTHO", camera_data.lens, camera_data.ortho_scale,
                        camera_data.sensor_width, camera_data.sensor_height, camera_data.sensor_fit,
                        camera_data.shift_x, camera_data.shift_y, camera_data.clip_start,
                        camera_data.clip_end)


def camera_view_matrix(camera_world):
    """M_view for a camera object: TR, with EYE its location and R the rows u, v, n of its
    normalised axes (Blender, too, ignores the camera object's scale)."""
    m = np.asarray(camera_world, dtype=float)
    axes = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0)
    eye = m[:3, 3]
    view = np.eye(4)
    view[:3, :3] = axes.T
    view[:3, 3] = -axes.T @ eye
    return view


def view_from_camera(scene, camera, width=None, height=None):
    """The View of ``camera`` (a camera object) rendering an image of width × height pixels
    (default: the scene's render size); the pixel aspect comes from the render settings."""
    if camera is None or camera.type != "CAMERA":
        raise ValueError("a camera object is needed")
    if width is None or height is None:
        width, height = render_size(scene)
    r = scene.render
    proj = camera_projection(camera_params(camera.data), width, height, r.pixel_aspect_x, r.pixel_aspect_y)
    return View(proj, camera_view_matrix(matrix(camera.matrix_world)), width, height)


# --- geometry ---------------------------------------------------------------------------------

def mesh_arrays(mesh):
    """(vertices (V, 3), loop triangles (T, 3), polygon index (T,)) of a mesh, by foreach_get."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    tris = mesh.loop_triangles
    if len(tris) == 0 and len(mesh.polygons):
        mesh.calc_loop_triangles()
        tris = mesh.loop_triangles
    tri = np.empty(len(tris) * 3, dtype=np.int32)
    tris.foreach_get("vertices", tri)
    poly = np.empty(len(tris), dtype=np.int32)
    tris.foreach_get("polygon_index", poly)
    return co.reshape(-1, 3).astype(float), tri.reshape(-1, 3), poly


def read_geometry(obj_eval):
    """The evaluated geometry of an evaluated object (modifiers, curves, text, surfaces) as a
    Geometry in its object space."""
    if obj_eval.type == "MESH":
        return Geometry.from_arrays(*mesh_arrays(obj_eval.data))
    mesh = obj_eval.to_mesh()
    try:
        return Geometry.from_arrays(*mesh_arrays(mesh)) if mesh is not None else Geometry.from_arrays([], [])
    finally:
        obj_eval.to_mesh_clear()


def is_pickable(obj, view_layer, selectable_only=True):
    """Hidden (eye), disabled in viewports, in an excluded or hidden collection: not pickable.
    With ``selectable_only``, neither is an unselectable object (``hide_select``, its own or a
    collection's it is in)."""
    if not obj.visible_get(view_layer=view_layer):
        return False
    if selectable_only and (obj.hide_select or any(c.hide_select for c in obj.users_collection)):
        return False
    return True


def pickables(depsgraph, view_layer=None, selectable_only=True):
    """Everything the depsgraph draws as geometry, as Pickable items: one per instance.

    A hit reports the original object (not the evaluated copy) and, for an instance, the original
    instancer (the collection-instance empty, the vertex or geometry-nodes instancer).  Visibility
    is the instancer's for instances (the instanced objects may live in an excluded collection).
    Instances of one geometry share one Geometry.
    """
    view_layer = view_layer or depsgraph.view_layer
    shared = {}
    items = []
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in GEOMETRY_TYPES:
            continue
        owner = inst.parent.original if inst.is_instance and inst.parent else ob.original
        if not is_pickable(owner, view_layer, selectable_only):
            continue
        key = ob.data.as_pointer() if ob.type == "MESH" and ob.data else ("object", ob.original.name)
        geo = shared.get(key)
        if geo is None:
            geo = shared[key] = read_geometry(ob)
        original = ob.original
        # (an object's own geometry-set instances, e.g. a curve's mesh or geometry-nodes output,
        # have the object itself as instancer: those are not instances of another object)
        instancer = owner if inst.is_instance and owner != original else None
        items.append(Pickable(original, original.name, instancer,
                              instancer.name if instancer else None,
                              matrix(inst.matrix_world), geo, inst.is_instance))
    return items
