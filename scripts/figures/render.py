# SPDX-License-Identifier: GPL-3.0-or-later
"""Workbench renders and PNG files, for the figures: whether Workbench renders here at all, a
render of a scene in object colours with no colour transform, PNGs read and written as float RGBA,
and a figure composited from its layers.

bpy and numpy only, nothing of the add-on: ``tests/test_demo.py`` reads the figures with
``read_png`` in a process that has the installed add-on, not the checkout's.  Colours given here
are scene-linear (``pickball.addon.lecture.style.srgb_to_linear`` makes them).
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

PROBE = ("import bpy; s = bpy.context.scene; s.render.engine = 'BLENDER_WORKBENCH'; "
         "s.render.resolution_x = s.render.resolution_y = 4; bpy.ops.render.render()")


def can_render(bpy):
    """Whether Workbench renders here, found out in a child process (where it cannot, Blender may
    abort rather than raise: a blender binary in the background with no display and no EGL).
    Returns (ok, why not)."""
    if getattr(bpy.app, "is_module", False) or not bpy.app.binary_path:
        cmd = [sys.executable, "-c", PROBE]
    else:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python-expr", PROBE]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"cannot run {cmd[0]}: {exc}"
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or p.stdout.strip().splitlines() or ["?"])[-1]
        return False, f"Workbench cannot render here (exit {p.returncode}: {last})"
    return True, ""


def workbench_render(bpy, scene, size, path, *, light, transparent, outline, specular):
    """Render ``scene`` through its camera with Workbench in object colours, no colour transform,
    to the PNG ``path`` (RGBA).  ``light``: Workbench's lighting (STUDIO, FLAT); ``outline``: the
    objects' outline colour (linear RGB), or None for none."""
    r, shading = scene.render, scene.display.shading
    r.engine = "BLENDER_WORKBENCH"
    r.resolution_x, r.resolution_y = size
    r.resolution_percentage = 100
    r.film_transparent = transparent
    r.dither_intensity = 0.0
    r.image_settings.file_format = "PNG"
    r.image_settings.color_mode = "RGBA"
    r.filepath = str(path)
    scene.display.render_aa = "8"
    shading.light = light
    shading.color_type = "OBJECT"
    shading.show_object_outline = outline is not None
    if outline is not None:
        shading.object_outline_color = outline
    shading.show_specular_highlight = specular
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    bpy.ops.render.render(write_still=True, scene=scene.name)


def render_scene(bpy, scene, camera, size, path, outline):
    """The scene through ``camera`` by Workbench (studio light, object colours, the objects
    outlined in ``outline``, linear RGB), to ``path``; the scene's own camera is left as it was."""
    saved_camera = scene.camera
    scene.camera = camera
    try:
        workbench_render(bpy, scene, size, path, light="STUDIO", transparent=False, outline=outline, specular=True)
    finally:
        scene.camera = saved_camera


def read_png(bpy, path):
    """A PNG as float RGBA (H, W, 4), row 0 at the top, values as stored (no colour transform)."""
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        img.colorspace_settings.name = "Non-Color"
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, 4)[::-1].copy()


def write_png(bpy, path, rgba):
    """Float RGBA (H, W, 4), row 0 at the top, to an 8-bit PNG, values as given."""
    h, w = rgba.shape[:2]
    img = bpy.data.images.new("pickball-figure", w, h, alpha=True)
    try:
        img.colorspace_settings.name = "Non-Color"
        img.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel())
        # written whole or not at all: a temporary file beside it, renamed into place
        tmp = Path(path).with_name(f".{Path(path).name}.{os.getpid()}.tmp.png")
        img.filepath_raw = str(tmp)
        img.file_format = "PNG"
        img.save()
        os.replace(tmp, path)
    finally:
        bpy.data.images.remove(img)


def over(top, bottom):
    """``top`` (straight alpha) over an opaque ``bottom``."""
    a = top[..., 3:4]
    out = bottom.copy()
    out[..., :3] = top[..., :3] * a + bottom[..., :3] * (1.0 - a)
    out[..., 3] = 1.0
    return out


def compose(bpy, background_png, canvas, out_path, ghost_png=None, ghost=0.0):
    """A figure: the canvas (a ``canvas.Canvas``) rendered over the background render (and, if
    given, a ghost of another render mixed into the background at ``ghost``), written to
    ``out_path``, which is returned."""
    with tempfile.TemporaryDirectory(prefix="pickball-fig-") as tmp:
        overlay = Path(tmp) / "overlay.png"
        canvas.render(overlay)
        top = read_png(bpy, overlay)
    bottom = read_png(bpy, background_png)
    if ghost_png is not None and ghost > 0.0:
        g = read_png(bpy, ghost_png)
        bottom[..., :3] = bottom[..., :3] * (1.0 - ghost) + g[..., :3] * ghost
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_png(bpy, out_path, over(top, bottom))
    return out_path
