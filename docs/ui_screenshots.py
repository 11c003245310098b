# SPDX-License-Identifier: GPL-3.0-or-later
"""Screenshots of the demo scene in Blender's real UI for docs/teaching.md: the Pickball tool, a
click on the teapot with the sidebar's Pickball tab filled, a drag.  Not a test (tests/ui/ has
those); run by hand when the UI changes:

    python3 scripts/demo.py --out /tmp/pickball-demo --no-figures
    user=$(mktemp -d) && bash scripts/build.sh
    scripts/chroot.sh env BLENDER_USER_RESOURCES=$user blender --command extension install-file \\
        -r user_default -e dist/pickball-0.3.0.zip
    BLENDER_USER_RESOURCES=$user scripts/xvfb_blender.sh /tmp/pickball-demo/demo.blend \\
        --python docs/ui_screenshots.py -- /tmp/pickball-demo/demo.json /tmp/pickball-shots

The click goes where Blender's viewport shows the demo's hit point (``location_3d_to_region_2d``),
the drag follows the demo's drag (its direction and length scaled to the viewport's camera frame).
Writes OUT/ui-demo-pick.png, ui-demo-drag.png, ui-demo-after.png (with Adjust Last Operation
open; xwd of the whole X screen); then the lecture in the viewport (issue #12), in quad view with
the camera's view in one quadrant, cropped to the 3D viewport and its sidebar:
ui-lecture-pick.png (the whole pick), ui-lecture-step-3.png, ui-lecture-step-6.png,
ui-lecture-step-7.png (the three orthographic quadrants closer to the hit), ui-lecture-drag.png.
The steps run from a ``bpy.app.timers`` timer (``tests/ui/uiloop.py``, loaded by its path): a
Python exception anywhere or the watchdog ends the run with exit code 1.
"""

import json
import os
import runpy
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import bpy
from bpy_extras import view3d_utils
from mathutils import Vector

ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).resolve().parents[1] / "tests/ui/uiloop.py")))

MODULE = "bl_ext.user_default.pickball"
args = sys.argv[sys.argv.index("--") + 1:]
DEMO = json.loads(open(args[0]).read())
OUT = args[1]
loop = ui.Loop("ui_screenshots", watchdog=300)


def shot(name):
    loop.screenshot(os.path.join(OUT, name))


def steps():
    yield from ui.window_open_with(MODULE)
    win = bpy.context.window_manager.windows[0]
    mouse = ui.Mouse(win)
    event = mouse.send
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    sidebar = next(r for r in area.regions if r.type == "UI")
    rv3d = area.spaces.active.region_3d
    override = dict(window=win, screen=win.screen, area=area, region=region)
    with bpy.context.temp_override(**override):
        bpy.ops.wm.tool_set_by_id(name="pickball.tool")
    yield from ui.ticks(3)
    sidebar.active_panel_category = "Pickball"
    area.tag_redraw()
    yield from ui.ticks(3)
    hit = view3d_utils.location_3d_to_region_2d(region, rv3d, Vector(DEMO["hit"]["location"]))
    x, y = region.x + hit.x, region.y + hit.y
    yield from click_at(mouse, x, y)
    shot("ui-demo-pick.png")
    # the drag: the demo's, in the viewport's pixels (y up here)
    yield from demo_drag(mouse, region, rv3d, x, y)
    shot("ui-demo-drag.png")
    event("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(6)
    # Adjust Last Operation, opened: the drag as one turn (world axis, angle)
    hud = next((r for r in area.regions if r.type == "HUD" and r.width > 1), None)
    if hud is None:
        loop.fail("no Adjust Last Operation panel after the drag")
    yield from click_at(mouse, hud.x + 40, hud.y + hud.height - 12)
    shot("ui-demo-after.png")
    yield from lecture(win, area, mouse)


def click_at(mouse, x, y):
    """A click at window point (x, y), and the window's next passes (what it shows settles)."""
    mouse.move(x, y)
    yield
    mouse.send("LEFTMOUSE", "PRESS")
    yield
    mouse.send("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(6)


def demo_drag(mouse, region, rv3d, x, y):
    """The demo's drag from window point (x, y), in the region's pixels (y up here), held at its
    end (the caller takes its screenshot, then releases)."""
    points = DEMO["drag"]["points"]
    (x0, y0), (x1, y1) = points[0], points[-1]
    frame = [view3d_utils.location_3d_to_region_2d(region, rv3d, bpy.context.scene.camera.matrix_world @ c)
             for c in bpy.context.scene.camera.data.view_frame(scene=bpy.context.scene)]
    scale = (frame[0].x - frame[3].x) / DEMO["resolution"][0]
    event, move = mouse.send, mouse.move
    move(x, y)
    yield
    event("LEFTMOUSE", "PRESS")
    yield
    n = len(points) - 1
    for k in range(1, n + 1):
        move(x + (x1 - x0) * scale * k / n, y - (y1 - y0) * scale * k / n)
        yield from ui.ticks(2)
    yield from ui.ticks(3)


def crop_to(area, name):
    """The last screenshot cropped to the 3D viewport area (its sidebar included)."""
    win = bpy.context.window_manager.windows[0]
    path = os.path.join(OUT, name)
    top = win.height - (area.y + area.height)
    subprocess.run(["convert", path, "-crop", f"{area.width}x{area.height}+{area.x}+{top}", "+repage", path],
                   check=True)


def lecture(win, area, mouse):
    """The lecture in the viewport: the drag undone, the toggle on, quad view, a click on the
    teapot at the demo's hit in the camera's quadrant, three of its steps, a drag."""
    event, move = mouse.send, mouse.move
    move(area.x + area.width // 2, area.y + area.height // 2)
    yield
    event("LEFT_CTRL", "PRESS", ctrl=True)
    event("Z", "PRESS", ctrl=True)
    event("Z", "RELEASE", ctrl=True)
    event("LEFT_CTRL", "RELEASE")
    yield from ui.ticks(4)
    wm = bpy.context.window_manager
    wm.pickball_show_lecture = True
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=win, screen=win.screen, area=area, region=region):
        bpy.ops.screen.region_quadview()
    yield from ui.ticks(4)
    area.spaces.active.show_region_hud = False  # (Adjust Last Operation: shown above)
    quads = [r for r in area.regions if r.type == "WINDOW"]
    camera = next(r for r in quads if r.data.view_perspective == "CAMERA")
    eye, hit = bpy.context.scene.camera.matrix_world.translation, Vector(DEMO["hit"]["location"])
    for r in quads:  # the orthographic ones: the camera and the teapot, both in view
        if r is not camera:
            r.data.view_location, r.data.view_distance = eye.lerp(hit, 0.62), 1.6 * (eye - hit).length
    with bpy.context.temp_override(window=win, screen=win.screen, area=area, region=camera):
        bpy.ops.view3d.view_center_camera()
    yield from ui.ticks(4)
    hit = view3d_utils.location_3d_to_region_2d(camera, camera.data, Vector(DEMO["hit"]["location"]))
    x, y = camera.x + hit.x, camera.y + hit.y
    yield from click_at(mouse, x, y)
    shot("ui-lecture-pick.png")
    crop_to(area, "ui-lecture-pick.png")
    for k in (3, 6):
        wm.pickball_lecture_step = k
        yield from ui.ticks(4)
        shot(f"ui-lecture-step-{k}.png")
        crop_to(area, f"ui-lecture-step-{k}.png")
    wm.pickball_lecture_step = 7
    saved = [(r, r.data.view_location.copy(), r.data.view_distance) for r in quads if r is not camera]
    for r, _, _ in saved:
        r.data.view_location, r.data.view_distance = Vector(DEMO["hit"]["location"]), 0.5
    yield from ui.ticks(4)
    shot("ui-lecture-step-7.png")
    crop_to(area, "ui-lecture-step-7.png")
    for r, location, distance in saved:
        r.data.view_location, r.data.view_distance = location, distance
    wm.pickball_lecture_step = 0
    yield from ui.ticks(2)
    # the drag: the demo's again, in the camera's quadrant
    yield from demo_drag(mouse, camera, camera.data, x, y)
    shot("ui-lecture-drag.png")
    crop_to(area, "ui-lecture-drag.png")
    event("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(4)


loop.run(steps(), tick=0.05, first_interval=0.5)
