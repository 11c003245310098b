# SPDX-License-Identifier: GPL-3.0-or-later
"""The projection matrices the lecture starts from: the slides' fovy/aspect form, and a Blender
camera's (lens, sensor fit, shift, ortho scale, clip, pixel aspect), in Blender's OpenGL form.

"m11 = cot(fovy/2) / aspect, m22 = cot(fovy/2)": a symmetric perspective frustum.  A Blender camera
is the same matrix plus lens shift (an off-centre frustum); ``camera_projection`` follows Blender's
own ``BKE_camera_params_compute_viewplane`` so that it equals ``Object.calc_matrix_camera``.
"""

import math
from dataclasses import dataclass

import numpy as np


def perspective(left, right, bottom, top, near, far):
    """A perspective frustum with its view plane [left, right] × [bottom, top] at z = −near."""
    return np.array([
        [2 * near / (right - left), 0.0, (right + left) / (right - left), 0.0],
        [0.0, 2 * near / (top - bottom), (top + bottom) / (top - bottom), 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0],
    ])


def orthographic(left, right, bottom, top, near, far):
    """An orthographic box [left, right] × [bottom, top] × [−far, −near]."""
    return np.array([
        [2 / (right - left), 0.0, 0.0, -(right + left) / (right - left)],
        [0.0, 2 / (top - bottom), 0.0, -(top + bottom) / (top - bottom)],
        [0.0, 0.0, -2 / (far - near), -(far + near) / (far - near)],
        [0.0, 0.0, 0.0, 1.0],
    ])


def perspective_fovy(fovy, aspect, near, far):
    """The slides' projection: m11 = cot(fovy/2)/aspect, m22 = cot(fovy/2), in Blender's form
    (column vectors, camera −Z, NDC z in [−1, 1]; ``conventions.lecture_projection`` is the
    slides' own row-vector, +z, [0, 1] form of the same frustum)."""
    top = near * math.tan(fovy / 2.0)
    return perspective(-top * aspect, top * aspect, -top, top, near, far)


def fovy_aspect(m11, m22):
    """Read fovy and aspect back off m11 and m22: m22 = cot(fovy/2), aspect = m22 / m11."""
    return 2.0 * math.atan(1.0 / m22), m22 / m11


@dataclass(frozen=True)
class CameraParams:
    """What a Blender camera's projection depends on (``bpy.types.Camera`` and the render size)."""

    is_ortho: bool
    lens: float              # mm
    ortho_scale: float
    sensor_width: float      # mm
    sensor_height: float
    sensor_fit: str          # 'AUTO', 'HORIZONTAL', 'VERTICAL'
    shift_x: float
    shift_y: float
    clip_start: float
    clip_end: float


def check_camera(cam, width, height, pixel_aspect_x=1.0, pixel_aspect_y=1.0):
    """ValueError, saying which, for a camera whose projection is not a frustum: a near plane at or
    behind the eye (perspective), a far plane not beyond the near one, a zero lens, sensor or
    orthographic scale, an empty image or pixel."""
    checks = [
        (math.isfinite(cam.clip_start) and math.isfinite(cam.clip_end), "its clip distances are not finite"),
        (cam.clip_end > cam.clip_start, f"its clip end ({cam.clip_end:g}) is not beyond its clip start "
                                        f"({cam.clip_start:g})"),
        (cam.is_ortho or cam.clip_start > 0, f"its clip start ({cam.clip_start:g}) is not in front of it"),
        (cam.is_ortho or cam.lens > 0, f"its focal length is {cam.lens:g} mm"),
        (cam.is_ortho or (cam.sensor_width > 0 and cam.sensor_height > 0), "its sensor has no size"),
        (not cam.is_ortho or cam.ortho_scale > 0, f"its orthographic scale is {cam.ortho_scale:g}"),
        (width > 0 and height > 0, f"the image is {width:g} × {height:g} pixels"),
        (pixel_aspect_x > 0 and pixel_aspect_y > 0, "the pixel aspect is not positive"),
    ]
    for ok, why in checks:
        if not ok:
            raise ValueError(f"the camera has no view: {why}")


def camera_projection(cam, width, height, pixel_aspect_x=1.0, pixel_aspect_y=1.0):
    """The projection matrix of camera ``cam`` for an image of width × height pixels.

    As Blender computes it: the view plane is the sensor (perspective: sensor × clip_start / lens
    at the near plane; orthographic: ortho_scale) fitted to the image width or height (sensor fit;
    AUTO fits the larger side, measured with the pixel aspect), shifted by shift × that side.
    """
    check_camera(cam, width, height, pixel_aspect_x, pixel_aspect_y)
    ycor = pixel_aspect_y / pixel_aspect_x
    fit = cam.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if pixel_aspect_x * width >= pixel_aspect_y * height else "VERTICAL"
    if cam.is_ortho:
        pixsize = cam.ortho_scale
    else:
        sensor = cam.sensor_height if cam.sensor_fit == "VERTICAL" else cam.sensor_width
        pixsize = sensor * cam.clip_start / cam.lens
    viewfac = width if fit == "HORIZONTAL" else ycor * height
    pixsize /= viewfac
    dx, dy = cam.shift_x * viewfac, cam.shift_y * viewfac
    left, right = (-0.5 * width + dx) * pixsize, (0.5 * width + dx) * pixsize
    bottom, top = (-0.5 * ycor * height + dy) * pixsize, (0.5 * ycor * height + dy) * pixsize
    make = orthographic if cam.is_ortho else perspective
    return make(left, right, bottom, top, cam.clip_start, cam.clip_end)
