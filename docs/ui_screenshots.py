# SPDX-License-Identifier: GPL-3.0-or-later
"""Screenshots of the demo scene in Blender's real UI for docs/teaching.md: the Pickball tool, a
click on the teapot with the sidebar's Pickball tab filled, a drag.  Not a test (tests/ui/ has
those); run by hand when the UI changes:

    python3 scripts/demo.py --out /tmp/pickball-demo --no-figures
    user=$(mktemp -d) && bash scripts/build.sh
    scripts/chroot.sh env BLENDER_USER_RESOURCES=$user blender --command extension install-file \\
        -r user_default -e dist/pickball-0.1.0.zip
    BLENDER_USER_RESOURCES=$user scripts/xvfb_blender.sh /tmp/pickball-demo/demo.blend \\
        --python docs/ui_screenshots.py -- /tmp/pickball-demo/demo.json /tmp/pickball-shots

The click goes where Blender's viewport shows the demo's hit point (``location_3d_to_region_2d``),
the drag follows the demo's drag (its direction and length scaled to the viewport's camera frame).
Writes OUT/ui-demo-pick.png, ui-demo-drag.png, ui-demo-after.png (with Adjust Last Operation
open; xwd of the whole X screen).
The steps run from a ``bpy.app.timers`` timer (``tests/ui/uiloop.py``, loaded by its path): a
Python exception anywhere or the watchdog ends the run with exit code 1.
"""

import json
import os
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import addon_utils
import bpy
from bpy_extras import view3d_utils
from mathutils import Vector

ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).resolve().parents[1] / "tests/ui/uiloop.py")))

MODULE = "bl_ext.user_default.pickball"
args = sys.argv[sys.argv.index("--") + 1:]
DEMO = json.loads(open(args[0]).read())
OUT = args[1]
loop = ui.Loop("ui_screenshots", watchdog=120)


def shot(name):
    loop.screenshot(os.path.join(OUT, name))


def steps():
    yield from ui.ticks(4)
    win = bpy.context.window_manager.windows[0]
    mouse = ui.Mouse(win)
    event, move = mouse.send, mouse.move
    ui.close_splash(mouse)
    yield
    addon_utils.enable(MODULE, default_set=True)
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
    move(x, y)
    yield
    event("LEFTMOUSE", "PRESS")
    yield
    event("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(6)
    shot("ui-demo-pick.png")
    # the drag: the demo's, in the viewport's pixels (y up here)
    points = DEMO["drag"]["points"]
    (x0, y0), (x1, y1) = points[0], points[-1]
    frame = [view3d_utils.location_3d_to_region_2d(region, rv3d, bpy.context.scene.camera.matrix_world @ c)
             for c in bpy.context.scene.camera.data.view_frame(scene=bpy.context.scene)]
    scale = (frame[0].x - frame[3].x) / DEMO["resolution"][0]
    move(x, y)
    yield
    event("LEFTMOUSE", "PRESS")
    yield
    n = len(points) - 1
    for k in range(1, n + 1):
        move(x + (x1 - x0) * scale * k / n, y - (y1 - y0) * scale * k / n)
        yield from ui.ticks(2)
    yield from ui.ticks(3)
    shot("ui-demo-drag.png")
    event("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(6)
    # Adjust Last Operation, opened: the drag as one turn (world axis, angle)
    hud = next((r for r in area.regions if r.type == "HUD" and r.width > 1), None)
    if hud is None:
        loop.fail("no Adjust Last Operation panel after the drag")
    move(hud.x + 40, hud.y + hud.height - 12)
    yield
    event("LEFTMOUSE", "PRESS")
    yield
    event("LEFTMOUSE", "RELEASE")
    yield from ui.ticks(6)
    shot("ui-demo-after.png")


loop.run(steps(), tick=0.05, first_interval=0.5)
