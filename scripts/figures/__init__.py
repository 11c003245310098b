# SPDX-License-Identifier: GPL-3.0-or-later
"""The demo's figures, PNG, made headlessly in Blender (any build whose Workbench engine renders:
Blender as a Python module, or a blender binary with a display or EGL).  ``scripts/demo.py``
loads this package with ``cli.load_script("figures")``, after ``cli.load_pickball()``.

Each figure is two Workbench renders composited: the scene (studio lighting, object colours)
through some camera, and a 2D drawing over it: a second scene of flat-coloured meshes and texts
under an orthographic camera whose units are the figure's pixels.  Points of the scene get onto
the drawing by the lecture's pipeline run forwards (``rays.project_to_screen``), so what is drawn
is exactly where the numbers say; the numbers are those of the reports the demo prints
(``pickball.addon.lecture.report``), written by the report's own ``lecture.text`` (to fewer digits).

==========  ===========================================================================
click       click.png: the picking camera's image, the clicked pixel and the screen's axes
pick        pick.png: the scene from the side: camera, near plane, ray, bounding volumes as
            the ray tests them, the hit; an inset with the barycentric weights as areas
arcball     arcball.png: the image after the drag over the one before, the lecture's ball,
            the drag's points and arc, the rotation axis; an inset with the ball itself
canvas      a figure's two layers: the scene through a camera, and the 2D drawing over it
render      Workbench renders, PNGs read and written, a figure composited from its layers
==========  ===========================================================================

What they draw comes from the add-on: the shapes from ``lecture.shapes``, the colours from
``lecture.style``.  Here: ``Figures``, the demo's entry point, and ``can_render`` and
``read_png``, which need nothing of the add-on.
"""

import tempfile
from pathlib import Path
from typing import NamedTuple

from .render import can_render, read_png

__all__ = ["Figure", "Figures", "can_render", "read_png"]


class Figure(NamedTuple):
    """A figure written: its file and its layout, what a program needs to find things in it (the
    size; the scale from the picking camera's image, or the side camera's matrices): demo.json's
    "figure_layout"."""
    path: Path
    layout: dict


class Figures:
    """The demo's figures of one scene into ``folder``, made in two steps around the drag:
    ``before_drag`` (click.png, pick.png) and ``after_drag`` (arcball.png, with the teapot before
    the drag as a ghost).  Each returns {name: Figure}."""

    def __init__(self, bpy, folder):
        self.bpy = bpy
        self.folder = Path(folder)
        self._temporary = tempfile.TemporaryDirectory(prefix="pickball-renders-")
        self._work = Path(self._temporary.name)  # the renders under the drawings
        self._before = None

    def before_drag(self, scene, camera, view, report):
        """click.png and pick.png, from the scene as it is before the drag, for ``report`` (the
        pick's) in ``view`` (``camera``'s)."""
        # The figures import the add-on as ``pickball`` (demo.py loads it first): imported here, not
        # at the top, so that read_png works without it (tests/test_demo.py has the installed add-on).
        from . import canvas, click, pick
        self.folder.mkdir(parents=True, exist_ok=True)
        self._before = canvas.scene_image(self.bpy, scene, camera, self._work / "camera-before.png")
        click_png, pick_png = self.folder / "click.png", self.folder / "pick.png"
        return {"click": Figure(click_png, click.draw(self.bpy, view, report, self._before, click_png)),
                "pick": Figure(pick_png, pick.draw(self.bpy, scene, view, report, self._work, pick_png))}

    def after_drag(self, scene, camera, view, turned, drag):
        """arcball.png, from the scene after ``drag`` (its report: ``turned``), with the camera's
        image before it as a ghost; the renders under the figures are deleted after it."""
        from . import arcball, canvas
        try:
            after = canvas.scene_image(self.bpy, scene, camera, self._work / "camera-after.png")
            out = self.folder / "arcball.png"
            return {"arcball": Figure(out, arcball.draw(self.bpy, view, turned, drag, after, self._before, out))}
        finally:
            self._temporary.cleanup()
