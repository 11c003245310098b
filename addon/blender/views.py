# SPDX-License-Identifier: GPL-3.0-or-later
"""Views out of Blender: a viewport region's own matrices, or a camera's parameters and the render
size, as the lecture's ``rays.View``."""

import numpy as np

from ..projection import CameraParams, camera_projection
from ..rays import View


def matrix(m):
    """A mathutils Matrix as a float64 numpy array (rows as Blender prints them)."""
    return np.array(m, dtype=float)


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
    lengths = np.linalg.norm(m[:3, :3], axis=0)
    if not (np.isfinite(m).all() and (lengths > 0).all()):
        raise ValueError("the camera has no view: its scale is zero (or not finite)")
    axes = m[:3, :3] / lengths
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
    try:
        proj = camera_projection(camera_params(camera.data), width, height, r.pixel_aspect_x, r.pixel_aspect_y)
        return View(proj, camera_view_matrix(matrix(camera.matrix_world)), width, height)
    except ValueError as exc:
        raise ValueError(f"camera '{camera.name}': {exc}") from None
