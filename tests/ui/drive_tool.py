"""Drive the Pickball tool through Blender's real UI with simulated events (issue #3).

Run by ``tests/test_ui.py`` (``PICKBALL_UI=1``; ``scripts/test.sh`` does it once, its "ui" build):

    BLENDER_USER_RESOURCES=DIR scripts/xvfb_blender.sh --python tests/ui/drive_tool.py

where DIR is a user folder that Pickball's zip was installed into with
``blender --command extension install-file -r user_default -e ZIP``.  Blender runs with
``--factory-startup`` (which ignores that folder's userpref.blend), so this script enables the
installed extension itself, from that folder.

``Driver`` holds the run (the window, the viewport, the objects, the checks and screenshots so
far) and has one method per scenario, each a generator that ``uiloop.Loop`` runs from a
``bpy.app.timers`` timer (each bare ``yield``: one pass of Blender's event loop), in the order of
``Driver.SCENARIOS``:

    enable_extension      the splash closed, the installed extension enabled
    setup_scene           the startup cube (turned and scaled) and a UV sphere in the Layout
                          workspace's 3D viewport at a fixed perspective view, the Pickball tool active
    click_picks_sphere    a click picks the sphere (only it selected), the pick markers drawn
    drag_turns_cube       a drag turns the cube as the lecture's arcball formulas say (tests/oracle.py's,
                          independently of the add-on); the ball's rim, the arc and the axis drawn
    burst_of_moves        three moves in one event-loop pass all reach the operator
    esc_restores          a drag cancelled with Esc: everything bit for bit as before
    constraint_x          X pressed mid-drag: a rotation about world X only, as Shoemake's
                          constrained ball predicts
    ctrl_snaps            Ctrl held: the total angle a multiple of 5°
    nothing_left_behind   no overlays, no session; the header and the status bar as before
    undo_redo             Ctrl+Z, one step per drag; Ctrl+Shift+Z
    drag_from_same_spot   a drag from the spot of the previous press, an object behind: the one
                          under the mouse turns
    file_load_mid_drag    a file (a copy saved before the drag) opened from a timer mid-drag: no
                          session, no modal operator, no draw handler; header, tool header and
                          status bar as before; the file's objects bit for bit; a click works
    delete_mid_drag       the dragged object removed from a timer, the mouse at rest: the drag
                          ends by itself with a warning, the other objects bit for bit
    undo_mid_drag         Ctrl+Z mid-drag swallowed (no undo, no Z constraint) as Blender's Rotate
                          does: Esc restores bit for bit, a release is one undo step; an undo run
                          from a timer mid-drag: the object as after that one undo step
    disable_mid_drag      the extension disabled from a timer mid-drag: the object as before, every
                          draw handle already removed, no traceback; enabled again, it works
    autokey_esc           auto-keying: Esc keeps rotation and F-curves bit for bit (an animated
                          object; a key the last drag inserted; a first key's new action); one undo
                          takes a key and its rotation together; the key type and the Replace mode
    tool_icon             (issue #11 from here) the toolbar's buttons found in a screenshot: the
                          Pickball button has its own icon (the hit colour in it), not Rotate's
    select_rules          on each of five pixels (cube, sphere, a filled curve, a collection
                          instance, the backdrop), what pickball.pick selects is what view3d.select
                          selects, and it finishes (an undo step) when view3d.select does: as
                          drawn; meshes, curves, empties not selectable or hidden; the cube's
                          hide_select; local view; the clipping region (Alt+B) cutting the cube's
                          front half, the cube away, the sphere away
    redo_and_repeat       a drag, then Adjust Last Operation: the properties are the turn; 30 typed
                          into the panel's Angle re-applies from before the drag; Shift+R repeats it
                          exactly; each one undo step; execute() with the drag's properties gives
                          the drag's result bit for bit
    typed_angle           4 5, '-', Backspace, 0, Enter during a drag: the angle about the drag's axis,
                          the header as Blender's ([45|] = 45°), the status bar Pickball's drawing;
                          X 3 0 then Esc: 30° about world X, then bit for bit as before
    quad_view             Ctrl+Alt+Q: a click and a drag in the perspective quadrant: the hit point,
                          the ball and the arc there only, the hit triangle and the axis in all four
    lecture_quad_view     (issue #12) the lecture in the viewport: off, a click makes no report and
                          nothing draws; on, in quad view, a click in the perspective quadrant: in all
                          four the near plane, the ray from its start (view3d_utils' ray at the clip
                          start) to Blender's hit and dashed beyond, the sphere's bounding volumes as
                          its report has them, the hit triangle's u, v, w where Blender's triangle
                          projects, the hit point, the labels with t; each of the eight steps alone;
                          a drag: the ball in that quadrant only, v_i and v_i+1 on the hemisphere in
                          the other three, the axis and the angle the lecture predicts in all four;
                          off, a file load and disabling remove its draw handlers
    warmup_in_idle        (issue #10) after a file load with the Pickball tool active, the live pick
                          scene gathered in idle time without a click (with another tool active,
                          nothing); the click after it gathers nothing and picks what
                          Scene.ray_cast hits
    student_file          (issue #17) a student's exercise file with one wrong step (camera_ray, y
                          not flipped) loaded by its operator, the lecture on: the click picks with
                          the student's steps (its ray through the mirrored point hits the sphere),
                          the panel's lines name camera_ray, and seen from another side the
                          student's ray is drawn in its own colour beside Pickball's; then in quad
                          view, zoomed out with five more objects culled and the sidebar open, every
                          label inside each quadrant's visible part, none over another
    two_views_two_windows the viewport split in two 3D views, the same; then a second window, which
                          draws nothing of a drag in the first

``PICKBALL_UI_ONLY=name,name`` runs the set-up and only those scenarios (while writing one).

All events go through ``window.event_simulate``; what a script would do mid-drag (load a file,
delete, undo, disable) runs from a ``bpy.app.timers`` callback of its own.  Screenshots of the X
screen (xwd) are checked where the overlays must be (hit point and triangle; the ball's rim, the
arc and its end points, the axis, at the positions the lecture's formulas give) and that the
header, the tool header (where the header text shows) and the status bar are as before once a
drag ends.  They go to $PICKBALL_TEST_OUT (default /tmp/pickball-ui), with
report.json:

    {"ok": bool, "blender_version", "window": [w, h], "region": {...},
     "checks": [{"name", "ok", "detail"}], "screenshots": {name: path}, "seconds"}

Every check prints one line "drive_tool: [t] PASS|FAIL NAME: DETAIL".  Exit status 0 only if every
check passed; 1 on a failed check, a Python exception anywhere (timers, the operator, draw
handlers), or the watchdog (then report.json has a failed check "fatal").
"""

import json
import math
import os
import runpy
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import SimpleNamespace

import addon_utils
import bpy
import numpy as np
from bl_ui.space_toolsystem_toolbar import VIEW3D_PT_tools_active
from bpy_extras import view3d_utils
from mathutils import Euler, Matrix, Quaternion, Vector
from mathutils import geometry as mathutils_geometry

ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).with_name("uiloop.py"))))
# the slides' formulas written again (the arcball's), independently of the add-on
oracle = SimpleNamespace(**runpy.run_path(str(Path(__file__).resolve().parents[1] / "oracle.py")))

MODULE = "bl_ext.user_default.pickball"
TOOL_ID = "pickball.tool"
OUT = os.path.abspath(os.environ.get("PICKBALL_TEST_OUT") or "/tmp/pickball-ui")
WATCHDOG_SECONDS = 600  # a full run takes 200-290 s on this 2-core machine, loaded
TICK = 0.03
TOL = 1e-4  # predicted vs actual rotation (matrix entries, quaternion components)
RIM_ANGLES = (45, 135, 315, 290)  # degrees: where the views' rims are looked for (not the lower left,
#                                   where the Adjust Last Operation panel sits once it is open, nor
#                                   the top, under the viewport's header)


# --- the add-on and the objects, as exact values --------------------------------------------------

def rotate_module():
    return sys.modules[MODULE + ".operators.rotate"]


def overlay_module():
    return sys.modules[MODULE + ".operators.overlay"]


def hold_pick_markers(seconds=120.0):
    """The pick markers kept for ``seconds`` instead of the add-on's few (PICK_SECONDS): the
    checks look at where they are drawn, and under load (the other builds' tests on the same
    cores) a quad view's click, two redraws and a screenshot took 3.4 s, past the 3 s they stay.
    Set again before each scenario (disabling and enabling the add-on loads the module anew)."""
    overlay = sys.modules.get(MODULE + ".operators.overlay")
    if overlay is not None:
        overlay.PICK_SECONDS = seconds


def overlay_handlers():
    return overlay_module().handlers()


def lecture_module():
    return sys.modules[MODULE + ".operators.lecture"]


def lecture_draw_module():
    return sys.modules[MODULE + ".operators.lecture_draw"]


def reports_module():
    return sys.modules[MODULE + ".operators.reports"]


def live_module():
    return sys.modules[MODULE + ".addon.blender.live"]


def palette():
    """The lecture's colours (sRGB), as the figures and the viewport draw them."""
    return sys.modules[MODULE + ".addon.lecture.style"]


def session():
    return rotate_module().PICKBALL_OT_arcball_rotate._session


def snapshot(obj):
    """Everything a drag may touch, as exact tuples."""
    return {"rotation_mode": obj.rotation_mode,
            "rotation_euler": tuple(obj.rotation_euler),
            "rotation_quaternion": tuple(obj.rotation_quaternion),
            "rotation_axis_angle": tuple(obj.rotation_axis_angle),
            "location": tuple(obj.location), "scale": tuple(obj.scale),
            "matrix_world": tuple(tuple(row) for row in obj.matrix_world)}


def rotation_of(snap):
    """The part of a snapshot that undo must restore."""
    return {k: snap[k] for k in ("rotation_mode", "rotation_euler", "rotation_quaternion", "matrix_world")}


def selected():
    return sorted(ob.name for ob in bpy.context.view_layer.objects if ob.select_get())


def fcurves_of(obj):
    """The object's F-curves as exact tuples, (data path, index, keyframe points) sorted, or None
    when it has no action: each point's co, handles, interpolation, handle types, key type."""
    action = obj.animation_data.action if obj.animation_data else None
    if action is None:
        return None
    curves = getattr(action, "fcurves", None)
    if curves is None:  # layered actions (Blender 4.4 and newer)
        curves = [fc for layer in action.layers for strip in layer.strips
                  for bag in strip.channelbags for fc in bag.fcurves]
    return tuple(sorted((fc.data_path, fc.array_index,
                         tuple((tuple(k.co), tuple(k.handle_left), tuple(k.handle_right), k.interpolation,
                                k.handle_left_type, k.handle_right_type, k.type) for k in fc.keyframe_points))
                        for fc in curves))


def key_frames(curves):
    """The frames of each F-curve's keys (for the report)."""
    return [[k[0][0] for k in points] for _, _, points in curves] if curves else curves


def raise_error(ex):
    """addon_utils' handle_error that raises (a failure to enable ends the run)."""
    raise ex


def world_rotation(obj):
    return obj.matrix_world.to_quaternion()


def quat_diff(a, b):
    """Largest component difference of two unit quaternions, sign aligned."""
    if a.dot(b) < 0:
        b = -b
    return max(abs(x - y) for x, y in zip(a, b, strict=True))


# --- pixels -----------------------------------------------------------------------------------------

def pixels_differing(a, b):
    return int((a != b).any(axis=-1).sum())


def near_colour(pixels, rgb, tol):
    """How many pixels are within tol (each channel, 0..255) of rgb."""
    return int((np.abs(pixels - np.array(rgb)) <= tol).all(axis=-1).sum())


def near_colour_mask(pixels, rgb, tol):
    return (np.abs(pixels - np.array(rgb)) <= tol).all(axis=-1)


def world_rotation_of(snap):
    return Matrix(snap["matrix_world"]).to_quaternion()


def rgb255(colour):
    return tuple(round(c * 255) for c in colour[:3])


@dataclass
class Drag:
    """What a drag saw: the operator's points before the release (screen coordinates, y from the
    top), whether it was dragging then, and at its screenshot the overlay handlers and the path so
    far (region points)."""
    points: list | None
    dragging: bool
    handlers: list | None = None
    shot_path: list | None = None


# --- the driver ---------------------------------------------------------------------------------

class Driver:
    """One run: its state, its checks and screenshots, and the scenarios that steps() runs in order."""

    SCENARIOS = ("enable_extension", "setup_scene", "click_picks_sphere", "edit_mode_then_click", "drag_turns_cube",
                 "burst_of_moves", "esc_restores", "constraint_x", "ctrl_snaps", "nothing_left_behind",
                 "undo_redo", "drag_from_same_spot", "file_load_mid_drag", "delete_mid_drag", "undo_mid_drag",
                 "disable_mid_drag", "autokey_esc", "tool_icon", "select_rules", "redo_and_repeat", "typed_angle",
                 "quad_view", "lecture_quad_view", "warmup_in_idle", "student_file", "two_views_two_windows")

    def __init__(self):
        self.checks = []
        self.screenshots = {}
        self.region_info = None  # the report's "region", once the viewport is set up
        self.scenario = None     # the one running, for a failure's report
        self._images = {}        # screenshot path -> its pixels
        # set by the scenarios: win, win_w, win_h, mouse (enable_extension); area, region, rv3d,
        # w, h (the region's size), view_matrix, sphere_px, cube_px (setup_scene); the cube's
        # snapshots cube_after_click, cube_after_drag, cube_after_constraint_x (for undo_redo)
        self.loop = ui.Loop("drive_tool", watchdog=WATCHDOG_SECONDS, on_fail=self._on_fail)

    # --- the run and its report -------------------------------------------------------------------

    def steps(self):
        """Every scenario in turn, then the report; returns the exit code (uiloop exits with it)."""
        yield from ui.ticks(4)  # Blender's first passes: the window opens
        scenarios = self.SCENARIOS
        if os.environ.get("PICKBALL_UI_ONLY"):  # while writing a scenario: the set-up, then only these
            scenarios = ("enable_extension", "setup_scene", "click_picks_sphere",
                         *os.environ["PICKBALL_UI_ONLY"].split(","))
        for name in scenarios:
            self.scenario = name
            self.log(f"scenario {name}")
            hold_pick_markers()
            yield from getattr(self, name)()
        ok = all(c["ok"] for c in self.checks)
        self.write_report(ok)
        self.log(f"{sum(c['ok'] for c in self.checks)}/{len(self.checks)} checks passed in "
                 f"{self.loop.seconds():.1f}s; report {os.path.join(OUT, 'report.json')}")
        return 0 if ok else 1

    def log(self, msg):
        self.loop.log(msg)

    def fail(self, msg):
        self.loop.fail(msg)

    def _on_fail(self, msg):
        where = f" (scenario {self.scenario})" if self.scenario else ""
        self.checks.append({"name": "fatal", "ok": False, "detail": msg + where})
        self.write_report(False)

    def check(self, name, ok, detail=""):
        ok = bool(ok)
        self.checks.append({"name": name, "ok": ok, "detail": detail})
        self.log(f"{'PASS' if ok else 'FAIL'} {name}: {detail}")
        return ok

    def write_report(self, ok):
        os.makedirs(OUT, exist_ok=True)
        win = bpy.context.window_manager.windows[0] if bpy.context.window_manager.windows else None
        doc = {"ok": ok, "blender_version": bpy.app.version_string,
               "window": [win.width, win.height] if win else None, "region": self.region_info,
               "checks": self.checks, "screenshots": self.screenshots,
               "seconds": round(self.loop.seconds(), 2)}
        with open(os.path.join(OUT, "report.json"), "w") as f:
            json.dump(doc, f, indent=1)

    # --- events -----------------------------------------------------------------------------------

    def send(self, type, value, **mods):
        self.mouse.send(type, value, **mods)

    def move(self, x, y, **mods):
        self.mouse.move(x, y, **mods)

    def drag(self, name, press_px, path, *, keys=None, mods=None, shot=None, release=True):
        """Press at region point press_px, move through region points path (one MOUSEMOVE per
        event-loop pass); keys: {index: [(type, value, mods)]} sent before path[index]; mods:
        {index: modifiers} of the move to path[index]; shot: the index after whose move a
        screenshot (named name) is taken.  Returns a Drag."""
        keys = keys or {}
        mods = mods or {}
        self.move(*self.to_window(press_px))
        yield from ui.ticks(1)
        self.send('LEFTMOUSE', 'PRESS')
        yield from ui.ticks(1)
        if session() is None:
            self.fail(f"{name}: the press did not start the arcball operator")
        handlers = shot_path = None
        for i, p in enumerate(path):
            for type_, value, kmods in keys.get(i, []):
                self.send(type_, value, **kmods)
                yield from ui.ticks(1)
            self.move(*self.to_window(p), **mods.get(i, {}))
            yield from ui.ticks(1)
            if shot is not None and i == shot:
                yield from ui.ticks(2)
                handlers = overlay_handlers()
                shot_path = list(path[:i + 1])
                self.screenshot(name)
        s = session()
        points = [tuple(map(float, p)) for p in s.drag.points] if s else None
        result = Drag(points, bool(s and s.dragging), handlers, shot_path)
        if release:
            self.send('LEFTMOUSE', 'RELEASE', **mods.get(len(path) - 1, {}))
            yield from ui.ticks(2)
        return result

    def press_esc(self, hold=1):
        self.send('ESC', 'PRESS')
        yield from ui.ticks(hold)
        self.send('ESC', 'RELEASE')
        yield from ui.ticks(1)

    def undo(self, redo=False):
        """Ctrl+Z over the viewport (redo: Ctrl+Shift+Z)."""
        self.send('LEFT_CTRL', 'PRESS', ctrl=True)
        if redo:
            self.send('LEFT_SHIFT', 'PRESS', ctrl=True, shift=True)
        self.send('Z', 'PRESS', ctrl=True, shift=redo)
        self.send('Z', 'RELEASE', ctrl=True, shift=redo)
        if redo:
            self.send('LEFT_SHIFT', 'RELEASE', ctrl=True)
        self.send('LEFT_CTRL', 'RELEASE')
        yield from ui.ticks(2)

    # --- the viewport -----------------------------------------------------------------------------

    def find_viewport(self):
        """The window, the Layout workspace's one 3D viewport, its region and view (found again
        after a file load: the old ones are freed).  Returns a temp_override's keywords."""
        self.win = bpy.context.window_manager.windows[0]
        self.mouse.window = self.win
        areas = [a for a in self.win.screen.areas if a.type == 'VIEW_3D']
        if len(areas) != 1:
            self.fail(f"expected the Layout workspace's one 3D viewport, found {len(areas)}")
        self.area = areas[0]
        self.region = next(r for r in self.area.regions if r.type == 'WINDOW')
        self.rv3d = self.area.spaces.active.region_3d
        return dict(window=self.win, screen=self.win.screen, area=self.area, region=self.region)

    def redraw(self, n=2):
        """Draw the window n times (every draw handler runs: one that raises ends the run)."""
        yield from ui.redraw(self.win, n)

    def pickball_modal(self):
        """The Pickball operators running modal in the window, from Blender's own list."""
        return [op.bl_idname for op in self.win.modal_operators if op.bl_idname.startswith("PICKBALL_OT")]

    def from_timer(self, fn, wait=200):
        """Run fn from a bpy.app.timers callback of its own, as a script would, while the driver
        waits (an exception there is a traceback: it ends the run)."""
        done = []

        def callback():
            try:
                fn()
            finally:
                done.append(True)
            return None
        bpy.app.timers.register(callback, first_interval=0.0)
        for _ in range(wait):
            yield
            if done:
                return
        self.fail(f"the timer running {fn} did not run")

    @property
    def cube(self):
        return bpy.context.scene.objects["Cube"]  # looked up each time: undo makes new objects

    @property
    def sphere(self):
        return bpy.context.scene.objects["Sphere"]

    def to_region(self, p):
        r2d = view3d_utils.location_3d_to_region_2d(self.region, self.rv3d, Vector(p))
        if r2d is None:
            self.fail(f"{tuple(p)} does not project into the region")
        return r2d

    def to_window(self, r2d):
        return self.region.x + r2d[0], self.region.y + r2d[1]

    def hit_at(self, r2d):
        """What Blender's own ray cast finds at region point r2d (to check the setup)."""
        origin = view3d_utils.region_2d_to_origin_3d(self.region, self.rv3d, r2d)
        direction = view3d_utils.region_2d_to_vector_3d(self.region, self.rv3d, r2d)
        hit, _, _, _, ob, _ = bpy.context.scene.ray_cast(bpy.context.evaluated_depsgraph_get(), origin, direction)
        return ob if hit else None

    def ball_to_window(self, v):
        """A point on the lecture's ball back to the window: x = (v_x + 1) w / 2, y_top =
        (1 − v_y) h / 2 (the overlay's orthographic projection)."""
        return self.region.x + (v.x + 1) * self.w / 2, self.region.y + self.h - (1 - v.y) * self.h / 2

    def predict(self, points_region, **kw):
        """The world rotation the lecture's arcball gives for these region points (y up), as
        tests/oracle.py computes it (``slide_rotation``: constraint_world, snap_deg)."""
        return oracle.slide_rotation(self.screen_points(points_region), self.w, self.h, self.view_matrix, **kw)

    def ball_vectors(self, points_region, constraint_world=None):
        """The lecture's ball vectors v of these region points (tests/oracle.py's ``slide_vectors``)."""
        return oracle.slide_vectors(self.screen_points(points_region), self.w, self.h, self.view_matrix,
                                    constraint_world)

    def screen_points(self, points):
        """Region points (y up) <-> the lecture's screen points (y from the top)."""
        return [(x, self.h - y) for x, y in points]

    # --- screenshots --------------------------------------------------------------------------------

    def screenshot(self, name):
        """The whole X screen, as OUT/NN-name.png."""
        path = self.loop.screenshot(os.path.join(OUT, f"{len(self.screenshots) + 1:02d}-{name}.png"))
        self.screenshots[name] = path
        return path

    def image(self, path):
        """A screenshot as an H × W × 3 uint8 array, row 0 at the top (X's order)."""
        if path not in self._images:
            r = subprocess.run(["convert", path, "-depth", "8", "rgb:-"], capture_output=True)
            w, h = self.win_w, self.win_h
            if r.returncode != 0 or len(r.stdout) != w * h * 3:
                self.fail(f"reading {path} failed: {r.stderr.decode(errors='replace').strip()}")
            self._images[path] = np.frombuffer(r.stdout, dtype=np.uint8).reshape(h, w, 3).astype(int)
        return self._images[path]

    def crop(self, path, box):
        """Box (x, y, w, h) in window coordinates (origin bottom-left, y up) of a screenshot."""
        x, y, w, h = (int(round(v)) for v in box)
        top = self.win_h - (y + h)
        return self.image(path)[top:top + h, x:x + w]

    def block(self, name, centre, r=2):
        """The (2r + 1)² pixels around window point centre in screenshot name."""
        return self.crop(self.screenshots[name], (centre[0] - r, centre[1] - r, 2 * r + 1, 2 * r + 1))

    def pick_marker_pixels(self, name, centre):
        """(pixels of the hit-point colour in the 5 × 5 block at the hit point, warm pixels of
        the triangle and its edges around it that were not there before the pick)."""
        point = near_colour(self.block(name, centre), rgb255(overlay_module().HIT_COLOR), 16)
        now, base = self.block(name, centre, 40), self.block("before-pick", centre, 40)
        warm = (now[..., 0] - now[..., 2] > 50) & (now[..., 0] >= now[..., 1]) & \
               (np.abs(now - base).max(axis=-1) > 20)
        warm[35:46, 35:46] = False  # the point itself (and Blender's origin dot under it)
        return point, int(warm.sum())

    def check_pick_markers(self, name, centre):
        point, fill = self.pick_marker_pixels(name, centre)
        self.check(f"screenshot {name}: the hit point and the hit triangle are drawn at the click",
                   point == 25 and fill >= 30,
                   f"{point}/25 pixels of the hit colour {rgb255(overlay_module().HIT_COLOR)} at the click "
                   f"{tuple(centre)}, {fill} pixels of the triangle around it")

    def check_drag_overlay(self, name, press, shot_path, constraint_world, snap_deg=None):
        """Where the lecture says the ball's rim, the arc, its end points and the axis are, the
        screenshot taken mid-drag (after the moves of shot_path) has their colours."""
        region, w, h, ov = self.region, self.w, self.h, overlay_module()
        thr = bpy.context.preferences.inputs.drag_threshold_mouse
        pts = [press] + [p for k, p in enumerate(shot_path)
                         if any(max(abs(q.x - press.x), abs(q.y - press.y)) >= thr for q in shot_path[:k + 1])]
        found = {}
        # the rim: the ellipse inscribed in the region, at 45°, 135°, 225°, 315°
        rim = 0
        for t in (45, 135, 225, 315):
            c = (region.x + (math.cos(math.radians(t)) + 1) * w / 2,
                 region.y + (math.sin(math.radians(t)) + 1) * h / 2)
            lift = (self.block(name, c).sum(axis=-1) - self.block("before-pick", c).sum(axis=-1)).max()
            rim += lift > 150
        found["ball rim (4 points)"] = (rim == 4, f"{rim}/4")
        # the arc: the great circle from v_0 to v_n, at its middle
        v0, v1 = self.ball_vectors([pts[0], pts[-1]], constraint_world)
        mid = self.ball_to_window((v0 + v1).normalized())
        n = near_colour(self.block(name, mid), rgb255(ov.ARC_COLOR), 40)
        found[f"arc middle {tuple(round(c) for c in mid)}"] = (n >= 3, f"{n}/25")
        ends = [near_colour(self.block(name, (region.x + p[0], region.y + p[1])), rgb255(ov.ARC_COLOR), 16)
                for p in (pts[0], pts[-1])]
        found["arc end points"] = (ends == [25, 25], f"{ends}/25")
        # the axis through the object's origin, ± its largest dimension
        q = self.predict(pts, constraint_world=constraint_world, snap_deg=snap_deg)
        axis_w = q.to_axis_angle()[0]
        cube = self.cube
        origin = cube.matrix_world.translation
        size = max(max(cube.dimensions), 0.5)
        hits = 0
        for f in (-0.8, -0.45, 0.45, 0.8):
            c = self.to_window(self.to_region(origin + axis_w * (f * size)))
            hits += near_colour(self.block(name, c), rgb255(ov.AXIS_COLOR), 40) >= 2
        found["axis (4 points)"] = (hits >= 3, f"{hits}/4")
        self.check(f"screenshot {name}: the ball, the arc and the axis are drawn where the lecture puts them",
                   all(ok for ok, _ in found.values()),
                   ", ".join(f"{k}: {v}" for k, (_, v) in found.items()))

    # --- checks shared by the drags -----------------------------------------------------------------

    def expect_points(self, name, press_px, path, used):
        """The operator's drag points: the press, then every move past the threshold, in the
        lecture's screen coordinates (y from the top)."""
        h = self.h
        thr = bpy.context.preferences.inputs.drag_threshold_mouse
        want, started = [(press_px.x, h - press_px.y)], False
        for p in path:
            if not started and max(abs(p[0] - press_px.x), abs(p[1] - press_px.y)) < thr:
                continue
            started = True
            if (p[0], h - p[1]) != want[-1]:
                want.append((float(p[0]), float(h - p[1])))
        self.check(f"{name}: the operator used the press and every move past the {thr}px threshold",
                   used == want, f"{len(used or [])} points {used}" + ("" if used == want else f", wanted {want}"))
        return want

    def compare_rotation(self, name, obj, before, q_world, extra=""):
        """obj's world rotation now vs q_world ∘ (its rotation before); location and scale kept."""
        m0 = Matrix(before["matrix_world"])
        expected3 = q_world.to_matrix() @ m0.to_3x3()
        actual3 = obj.matrix_world.to_3x3()
        dm = max(abs(expected3[i][j] - actual3[i][j]) for i in range(3) for j in range(3))
        dq = quat_diff(world_rotation(obj), q_world @ m0.to_quaternion())
        axis, angle = q_world.to_axis_angle()
        self.check(f"{name}: rotation = prediction", dm < TOL and dq < TOL,
                   f"predicted {math.degrees(angle):.4f}° about world ({axis.x:.4f}, {axis.y:.4f}, {axis.z:.4f});"
                   f" max |matrix diff| {dm:.2e}, max |quaternion diff| {dq:.2e} (tolerance {TOL:g}){extra}")
        now = snapshot(obj)
        self.check(f"{name}: location and scale unchanged (exact)",
                   now["location"] == before["location"] and now["scale"] == before["scale"]
                   and tuple(r[3] for r in now["matrix_world"]) == tuple(r[3] for r in before["matrix_world"])
                   and now["rotation_mode"] == before["rotation_mode"],
                   f"location {now['location']}, scale {now['scale']}, mode {now['rotation_mode']}")
        return dm, dq

    def turned_since(self, before):
        """The cube's world rotation since snapshot before, as (axis, angle)."""
        dq = world_rotation(self.cube) @ Matrix(before["matrix_world"]).to_quaternion().inverted()
        return dq.to_axis_angle()

    # --- the scenarios, in the order of SCENARIOS ---------------------------------------------------

    def enable_extension(self):
        """The splash closed, then the add-on: installed into the user folder, enabled here (factory
        startup ignores the folder's preferences)."""
        self.win = bpy.context.window_manager.windows[0]
        self.win_w, self.win_h = self.win.width, self.win.height
        self.mouse = ui.Mouse(self.win)
        ui.close_splash(self.mouse)
        yield from ui.ticks(3)
        addon_utils.enable(MODULE, default_set=True, handle_error=raise_error)
        if not self.check("extension enabled from the installed zip",
                          MODULE in bpy.context.preferences.addons
                          and bpy.utils.resource_path("USER") == os.environ.get("BLENDER_USER_RESOURCES", "?")
                          and os.path.realpath(sys.modules[MODULE].__file__).startswith(
                              os.path.realpath(bpy.utils.user_resource("EXTENSIONS"))),
                          f"{sys.modules.get(MODULE) and sys.modules[MODULE].__file__}"):
            self.fail("the extension is not there: nothing to drive")
        manifest = os.path.join(os.path.dirname(sys.modules[MODULE].__file__), "blender_manifest.toml")
        with open(manifest, "rb") as f:
            permissions = tomllib.load(f).get("permissions", {})
        self.check("the installed extension declares files and clipboard, each with a reason (Blender installed it)",
                   set(permissions) == {"files", "clipboard"} and all(permissions.values()), f"{permissions}")

    def setup_scene(self):
        """The startup cube, turned and non-uniformly scaled, and a UV sphere beside it, at a fixed
        perspective view of the Layout workspace's one 3D viewport; the Pickball tool active."""
        override = self.find_viewport()
        win, area, region, rv3d = self.win, self.area, self.region, self.rv3d
        space = area.spaces.active

        scene = bpy.context.scene
        cube = scene.objects["Cube"]
        cube.location = (0.0, 0.0, 0.0)
        cube.rotation_mode = 'XYZ'
        cube.rotation_euler = (0.3, -0.2, 0.5)
        cube.scale = (1.0, 1.25, 0.8)
        with bpy.context.temp_override(**override):
            bpy.ops.mesh.primitive_uv_sphere_add(radius=0.9, location=(3.3, 0.6, 0.4))
        sphere = bpy.context.view_layer.objects.active
        sphere.name = "Sphere"
        for ob in scene.objects:
            ob.select_set(False)
        cube.select_set(True)
        bpy.context.view_layer.objects.active = cube

        # The view: a fixed perspective view, the viewport's own lens.
        space.lens = 50.0
        space.clip_start, space.clip_end = 0.1, 100.0
        rv3d.view_perspective = 'PERSP'
        rv3d.view_location = (1.5, 0.2, 0.2)
        rv3d.view_rotation = Euler((math.radians(64.0), 0.0, math.radians(31.0))).to_quaternion()
        rv3d.view_distance = 10.0

        # The tool.
        with bpy.context.temp_override(**override):
            result = bpy.ops.wm.tool_set_by_id(name=TOOL_ID)
        active_tool = win.workspace.tools.from_space_view3d_mode('OBJECT').idname

        def walk(items):
            for item in items:
                if getattr(item, "idname", None):
                    yield item.idname
                elif isinstance(item, tuple):
                    yield from walk(item)
        toolbar = list(walk(VIEW3D_PT_tools_active._tools['OBJECT']))
        self.check("the Pickball tool is in the toolbar and active",
                   result == {'FINISHED'} and active_tool == TOOL_ID and TOOL_ID in toolbar,
                   f"tool_set_by_id -> {result}, active tool {active_tool!r}, toolbar position "
                   f"{toolbar.index(TOOL_ID) if TOOL_ID in toolbar else None} (after "
                   f"{toolbar[toolbar.index(TOOL_ID) - 1] if TOOL_ID in toolbar else None})")

        area.tag_redraw()
        yield from self.redraw(3)
        self.w, self.h = w, h = region.width, region.height
        self.region_info = {"x": region.x, "y": region.y, "width": w, "height": h}
        self.log(f"window {win.width}x{win.height}, 3D viewport region at ({region.x}, {region.y}) {w}x{h}, "
                 f"drag threshold {bpy.context.preferences.inputs.drag_threshold_mouse}px")

        sphere_px = self.to_region(sphere.matrix_world.translation)
        cube_px = self.to_region(cube.matrix_world.translation)
        self.sphere_px = sphere_px = Vector((round(sphere_px.x), round(sphere_px.y)))
        self.cube_px = cube_px = Vector((round(cube_px.x), round(cube_px.y)))
        tools_w = next(r.width for r in area.regions if r.type == 'TOOLS')
        inside = all(tools_w + 40 < p.x < w - 120 and 60 < p.y < h - 120 for p in (sphere_px, cube_px))
        self.check("setup: sphere and cube project inside the viewport, each under its own pixel",
                   inside and self.hit_at(sphere_px) == sphere and self.hit_at(cube_px) == cube,
                   f"sphere at region {tuple(sphere_px)}, cube at {tuple(cube_px)} (Scene.ray_cast there: "
                   f"{getattr(self.hit_at(sphere_px), 'name', None)}, {getattr(self.hit_at(cube_px), 'name', None)})")
        self.view_matrix = rv3d.view_matrix.copy()

    def click_picks_sphere(self):
        """A click on the sphere: it alone is selected and active, the pick markers drawn."""
        sphere = self.sphere
        sphere_before = snapshot(sphere)
        click = self.to_window(self.sphere_px)
        self.move(*click)
        yield from ui.ticks(2)
        self.screenshot("before-pick")
        self.send('LEFTMOUSE', 'PRESS')
        yield from ui.ticks(2)
        s = session()
        self.check("click: the press picks the sphere and waits for motion (modal)",
                   s is not None and s.obj == sphere and not s.dragging,
                   f"session on {getattr(s and s.obj, 'name', None)}, dragging {getattr(s, 'dragging', None)},"
                   f" overlays {overlay_handlers()}")
        self.screenshot("pick-pressed")
        self.check_pick_markers("pick-pressed", click)
        self.send('LEFTMOUSE', 'RELEASE')
        yield from ui.ticks(2)
        names = selected()
        active = bpy.context.view_layer.objects.active
        self.check("click: only the sphere is selected, and it is active",
                   names == ["Sphere"] and active == sphere and session() is None,
                   f"selected {names}, active {active and active.name}, session {session()}")
        self.cube_after_click = snapshot(self.cube)
        handlers_after_click = overlay_handlers()
        self.screenshot("pick-released")
        _, fill = self.pick_marker_pixels("pick-released", click)
        self.check("click: the pick markers (hit point, triangle) stay after the release",
                   handlers_after_click == ['pick', 'pick_2d'] and fill >= 30,
                   f"overlay handlers after the release: {handlers_after_click}; {fill} pixels of the "
                   f"triangle around the hit point")
        self.check("click: the sphere did not turn (a click is no drag)", snapshot(sphere) == sphere_before,
                   "" if snapshot(sphere) == sphere_before else f"{snapshot(sphere)} != {sphere_before}")

    def key(self, type_, **mods):
        """A key pressed and released over the viewport (``unicode`` goes with the press only)."""
        self.send(type_, 'PRESS', **mods)
        yield from ui.ticks(1)
        mods.pop("unicode", None)
        self.send(type_, 'RELEASE', **mods)
        yield from ui.ticks(2)

    def sphere_top(self):
        return max(v.co.z for v in self.sphere.data.vertices)

    def edit_mode_then_click(self):
        """#19: Tab into Edit Mode on the sphere, move all its vertices up with G Z 2 Enter, Tab
        back, click: the pick sees the edited shape at once (where Blender's ray cast does, and
        nothing where the sphere was); undone to before the edit, the pick sees it there again."""
        sphere, old_px = self.sphere, self.sphere_px
        top = self.sphere_top()
        self.move(*self.to_window(old_px))
        yield from ui.ticks(1)
        yield from self.key('TAB')
        yield from self.key('A')
        mode_in = sphere.mode
        yield from self.key('G', unicode="g")
        yield from self.key('Z', unicode="z")
        yield from self.type_text("2")
        yield from self.key('RET')
        yield from self.key('TAB')
        moved = self.sphere_top() - top
        self.check("edit mode: Tab, G Z 2 Enter, Tab moved the sphere's vertices up by 2",
                   mode_in == 'EDIT' and sphere.mode == 'OBJECT' and abs(moved - 2) < 1e-4,
                   f"mode in edit {mode_in}, now {sphere.mode}, top moved by {moved:.4f}")
        new_px = self.to_region(sphere.matrix_world @ Vector((0, 0, 2)))
        new_px = Vector((round(new_px.x), round(new_px.y)))
        for name, px in (("the moved sphere", new_px), ("where the sphere was", old_px)):
            yield from self.click(px)
            theirs = self.hit_at(px)
            names = selected()
            self.check(f"edit mode: a click on {name} picks what Blender's ray cast hits there",
                       names == ([theirs.name] if theirs else []) and (name != "the moved sphere" or theirs == sphere),
                       f"selected {names}, Scene.ray_cast {getattr(theirs, 'name', None)} at region {tuple(px)}")
        for _ in range(12):  # undo the clicks and the edit, back to the sphere as it was
            if abs(self.sphere_top() - top) < 1e-6 and self.sphere.mode == 'OBJECT':
                break
            yield from self.undo()
        yield from self.click(old_px)
        names = selected()
        self.check("edit mode: after undoing the edit, a click where the sphere was picks it again",
                   abs(self.sphere_top() - top) < 1e-6 and names == ["Sphere"] and self.hit_at(old_px) == self.sphere,
                   f"top {self.sphere_top():.4f} (was {top:.4f}), mode {self.sphere.mode}, selected {names}")
        self.sphere_px = old_px

    def drag_turns_cube(self):
        """A drag on the cube (the cube becomes the selection): the rotation the lecture predicts,
        the overlays where it puts them."""
        o, cube = self.cube_px, self.cube
        path = [o + Vector(d) for d in ((1, 2), (2, -1), (40, 25), (95, 48), (150, 36), (185, -18), (205, -70))]
        before = snapshot(cube)
        d = yield from self.drag("drag", o, path, shot=4)
        self.check("drag: overlays while dragging (arcball circle, arc, axis; the press's pick markers hidden)",
                   d.handlers == ['drag_2d', 'drag_3d'] and d.dragging,
                   f"handlers {d.handlers}")
        want = self.expect_points("drag", o, path, d.points)
        self.check_drag_overlay("drag", o, d.shot_path, None)
        q = self.predict(self.screen_points(want))
        self.compare_rotation("drag", cube, before, q, f"; from the operator's own points: "
                              f"{quat_diff(self.predict(self.screen_points(d.points or [])), q):.1e} apart")
        names = selected()
        self.check("drag: the press selected the cube (only it), the drag confirmed, overlays removed",
                   names == ["Cube"] and bpy.context.view_layer.objects.active == cube and session() is None
                   and overlay_handlers() == [],
                   f"selected {names}, session {session()}, overlay handlers {overlay_handlers()}")
        self.cube_after_drag = snapshot(cube)
        self.screenshot("after-drag")

    def burst_of_moves(self):
        """Three moves in one pass of the event loop: are all delivered (no INBETWEEN folding)?"""
        o, h = self.cube_px, self.h
        before = snapshot(self.cube)
        self.move(*self.to_window(o))
        yield from ui.ticks(1)
        self.send('LEFTMOUSE', 'PRESS')
        yield from ui.ticks(1)
        burst = [o + Vector((30, 10)), o + Vector((60, 30)), o + Vector((90, 20))]
        for p in burst:
            self.move(*self.to_window(p))  # all three before Blender handles any
        yield from ui.ticks(1)
        s = session()
        used = [tuple(map(float, p)) for p in s.drag.points] if s else None
        yield from self.press_esc()
        self.check("burst: three MOUSEMOVEs sent in one event-loop pass all reach the operator",
                   used == [(o.x, h - o.y)] + [(p.x, h - p.y) for p in burst], f"points {used}")
        self.check("burst: Esc restores", snapshot(self.cube) == before, "")

    def esc_restores(self):
        """Esc mid-drag: everything bit for bit as before the drag."""
        o = self.cube_px
        before = snapshot(self.cube)
        path = [o + Vector(d) for d in ((-30, 20), (-80, 60), (-120, 90))]
        yield from self.drag("esc", o, path, release=False)
        moved = snapshot(self.cube) != before
        yield from self.press_esc(hold=2)
        after = snapshot(self.cube)
        self.check("esc: the cube had turned during the drag", moved, "")
        self.check("esc: rotation_euler, rotation_quaternion, rotation_axis_angle, matrix_world bit for bit",
                   after == before,
                   "" if after == before else f"before {before}, after {after}")
        self.check("esc: operator ended, overlays removed", session() is None and overlay_handlers() == [],
                   f"session {session()}, handlers {overlay_handlers()}")
        self.screenshot("after-esc")

    def constraint_x(self):
        """X pressed once mid-drag: a rotation about world X only, Shoemake's constrained ball."""
        o, cube = self.cube_px, self.cube
        before = snapshot(cube)
        path = [o + Vector(d) for d in ((20, 30), (50, 70), (70, 110), (60, 150))]
        d = yield from self.drag("constraint-x", o, path, keys={2: [('X', 'PRESS', {}), ('X', 'RELEASE', {})]},
                                 shot=3)
        self.expect_points("constraint-x", o, path, d.points)
        self.check_drag_overlay("constraint-x", o, d.shot_path, (1.0, 0.0, 0.0))
        axis, angle = self.turned_since(before)
        self.check("constraint-x: the cube turned about world X only",
                   abs(abs(axis.x) - 1) < 1e-5 and abs(axis.y) < 1e-5 and abs(axis.z) < 1e-5
                   and angle > math.radians(5),
                   f"turned {math.degrees(angle):.4f}° about ({axis.x:.7f}, {axis.y:.7f}, {axis.z:.7f})")
        q = self.predict([o] + list(path), constraint_world=(1.0, 0.0, 0.0))
        self.compare_rotation("constraint-x", cube, before, q)
        self.cube_after_constraint_x = snapshot(cube)

    def ctrl_snaps(self):
        """Ctrl held: the total angle is a multiple of 5°."""
        o, cube = self.cube_px, self.cube
        before = snapshot(cube)
        path = [o + Vector(d) for d in ((-25, -20), (-60, -45), (-100, -50), (-131, -77))]
        ctrl = {'ctrl': True}
        d = yield from self.drag("snap", o, path, keys={1: [('LEFT_CTRL', 'PRESS', ctrl)]},
                                 mods={1: ctrl, 2: ctrl, 3: ctrl}, shot=3)
        self.send('LEFT_CTRL', 'RELEASE')
        yield from ui.ticks(1)
        self.expect_points("snap", o, path, d.points)
        self.check_drag_overlay("snap", o, d.shot_path, None, snap_deg=5.0)
        _, angle = self.turned_since(before)
        deg = math.degrees(angle)
        unsnapped = self.predict([o] + list(path)).to_axis_angle()[1]
        self.check("snap: the total angle is a multiple of 5°", abs(deg - 5 * round(deg / 5)) < 1e-3 and deg > 4,
                   f"{deg:.5f}° (unsnapped, the drag is {math.degrees(unsnapped):.4f}°)")
        q = self.predict([o] + list(path), snap_deg=5.0)
        self.compare_rotation("snap", cube, before, q)
        self.screenshot("after-snap")

    def nothing_left_behind(self):
        """After confirm and cancel: no overlays, no session; header and status text as before, as
        pixels."""
        self.check("end: no overlay handlers, no running session", overlay_handlers() == [] and session() is None,
                   f"handlers {overlay_handlers()}")
        for label, box in self.ui_boxes(status_part=1.0).items():
            base = self.crop(self.screenshots["before-pick"], box)
            mid = pixels_differing(base, self.crop(self.screenshots["drag"], box))
            ends = {k: pixels_differing(base, self.crop(self.screenshots[k], box))
                    for k in ("after-drag", "after-esc", "after-snap")}
            self.check(f"end: the {label} shows its own text again after confirm and Esc (pixels as before the drag)",
                       mid > 0 and all(n == 0 for n in ends.values()),
                       f"box {box}: {mid} pixels differ mid-drag, after: {ends}")
        yield from ()  # a generator like the others, with nothing to wait for

    def undo_redo(self):
        """Ctrl+Z over the viewport: one step per drag (the cancelled ones made none); Ctrl+Shift+Z."""
        for label, want in (("undo 1 (the snapped drag)", self.cube_after_constraint_x),
                            ("undo 2 (the X drag)", self.cube_after_drag),
                            ("undo 3 (the first drag)", self.cube_after_click)):
            yield from self.undo()
            now = snapshot(self.cube)
            self.check(f"{label}: the rotation before that drag, bit for bit",
                       rotation_of(now) == rotation_of(want),
                       f"rotation_euler {now['rotation_euler']}")
        names = selected()
        self.check("undo 3: the selection before the first drag (the sphere)", names == ["Sphere"], f"{names}")
        yield from self.undo(redo=True)
        now = snapshot(self.cube)
        self.check("redo: the first drag again, bit for bit", rotation_of(now) == rotation_of(self.cube_after_drag),
                   f"rotation_euler {now['rotation_euler']}")
        self.screenshot("after-undo-redo")

    def make_backdrop(self):
        """A 4 × 4 square 4 units behind the cube, along the ray through the cube's pixel, facing it."""
        direction = view3d_utils.region_2d_to_vector_3d(self.region, self.rv3d, self.cube_px)
        mesh = bpy.data.meshes.new("Backdrop")
        mesh.from_pydata([(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], [], [(0, 1, 2, 3)])
        backdrop = bpy.data.objects.new("Backdrop", mesh)
        bpy.context.scene.collection.objects.link(backdrop)
        backdrop.location = self.cube.matrix_world.translation + direction.normalized() * 4.0
        backdrop.rotation_mode = 'QUATERNION'
        backdrop.rotation_quaternion = direction.to_track_quat('Z', 'Y')
        bpy.context.view_layer.update()
        return backdrop

    def drag_from_same_spot(self):
        """A second press at the spot of the last one, with an object behind: it must grab what is
        under the mouse (click-select cycles through what lies behind; a drag is no click)."""
        o, cube = self.cube_px, self.cube
        backdrop = self.make_backdrop()
        yield from ui.ticks(2)
        under, names = self.hit_at(o), [ob.name for ob in bpy.context.view_layer.objects if ob.select_get()]
        before = snapshot(cube), snapshot(backdrop)
        yield from self.drag("again", o, [o + Vector(d) for d in ((30, 5), (60, 10))])
        turned = [ob.name for ob, b in ((cube, before[0]), (backdrop, before[1])) if snapshot(ob) != b]
        self.check("again: a drag from the spot of the previous press turns the object under the mouse",
                   turned == ["Cube"],
                   f"under the mouse {under and under.name} (selected {names}), the Backdrop behind it; "
                   f"turned {turned}")

    # --- the drag ended from outside (issue #9, part 7) ---------------------------------------------

    def click(self, px):
        """A click (press, release) at region point px."""
        self.move(*self.to_window(px))
        yield from ui.ticks(1)
        self.send('LEFTMOUSE', 'PRESS')
        yield from ui.ticks(1)
        self.send('LEFTMOUSE', 'RELEASE')
        yield from ui.ticks(2)

    def check_nothing_running(self, name):
        """No session, no Pickball operator in the window's modal handlers, no overlay handler."""
        s, ops, hs = session(), self.pickball_modal(), overlay_handlers()
        return self.check(f"{name}: no session, no Pickball modal operator, no overlay draw handler",
                          s is None and ops == [] and hs == [],
                          f"session {s}, modal operators {ops}, overlay handlers {hs}")

    def ui_boxes(self, status_part=0.35):
        """Window boxes of the 3D viewport's header, its tool header (where a header text shows)
        and the status bar's left part (its keys, or a status text; reports show in the middle,
        and come and go)."""
        header, tool_header = (next(r for r in self.area.regions if r.type == kind)
                               for kind in ('HEADER', 'TOOL_HEADER'))
        status_h = max(1, min(a.y for a in self.win.screen.areas) - 1)
        return {"3D viewport header": (header.x, header.y, header.width, header.height),
                "tool header (the header text)": (tool_header.x, tool_header.y, tool_header.width,
                                                  tool_header.height),
                ("status bar" if status_part == 1.0 else "status bar's left part"):
                    (0, 0, round(self.win.width * status_part), status_h)}

    def check_ui_restored(self, name, mid, after):
        """Screenshot after shows the header and the status bar as before the first pick (their
        own text, no header text or status text left), where screenshot mid (mid-drag) did not."""
        base = self.screenshots["before-pick"]
        for label, box in self.ui_boxes().items():
            b = self.crop(base, box)
            n_mid = pixels_differing(b, self.crop(self.screenshots[mid], box))
            n_after = pixels_differing(b, self.crop(self.screenshots[after], box))
            self.check(f"{name}: the {label} as before the first pick (pixels)",
                       n_mid > 0 and n_after == 0,
                       f"box {box}: {n_mid} pixels differ mid-drag ({mid}), {n_after} after ({after})")

    def recent_reports(self):
        """Blender's reports (the Info editor's lines), newest last: the timeline turned into an
        Info editor for a moment, its reports copied to the clipboard."""
        area = next(a for a in self.win.screen.areas if a.ui_type == 'TIMELINE')
        area.type = 'INFO'
        try:
            region = next(r for r in area.regions if r.type == 'WINDOW')
            with bpy.context.temp_override(window=self.win, screen=self.win.screen, area=area, region=region):
                bpy.ops.info.select_all(action='SELECT')
                bpy.ops.info.report_copy()
                bpy.ops.info.select_all(action='DESELECT')
        finally:
            area.type = 'DOPESHEET_EDITOR'
            area.ui_type = 'TIMELINE'
        return bpy.context.window_manager.clipboard.splitlines()

    def file_load_mid_drag(self):
        """A drag in progress, then a file opened from a timer (a copy saved just before the
        drag): the drag ends with the old file; nothing left behind; the tool works in the new."""
        blend = os.path.join(bpy.app.tempdir, "before-drag.blend")
        with bpy.context.temp_override(window=self.win, area=self.area, region=self.region):
            bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, check_existing=False)
        before = {ob.name: snapshot(ob) for ob in bpy.context.scene.objects}
        o = self.cube_px
        path = [o + Vector(d) for d in ((25, 15), (60, 35), (95, 40))]
        d = yield from self.drag("load-mid", o, path, shot=len(path) - 1, release=False)
        self.check("load: mid-drag, the cube has turned", d.dragging and snapshot(self.cube) != before["Cube"],
                   f"dragging {d.dragging}, overlay handlers {d.handlers}")
        yield from self.from_timer(lambda: bpy.ops.wm.open_mainfile(filepath=blend))
        yield from ui.ticks(3)
        self.find_viewport()
        yield from self.redraw(2)
        self.check_nothing_running("load")
        now = {ob.name: snapshot(ob) for ob in bpy.context.scene.objects}
        self.check("load: every object is the saved file's, bit for bit (the cube as before the drag)",
                   now == before and bpy.data.filepath == blend,
                   f"objects {sorted(now)}, file {bpy.data.filepath}"
                   + ("" if now.get("Cube") == before["Cube"] else f"; cube {now.get('Cube')}"))
        same_view = (self.rv3d.view_matrix == self.view_matrix
                     and (self.region.width, self.region.height) == (self.w, self.h))
        if not self.check("load: the saved view and region again (the objects under the same pixels)",
                          same_view, f"region {self.region.width}x{self.region.height}"):
            self.fail("the loaded file's view is not the one saved: the positions do not hold")
        self.screenshot("after-load")
        self.check_ui_restored("load", "load-mid", "after-load")
        yield from self.click(self.sphere_px)
        names, active = selected(), bpy.context.view_layer.objects.active
        self.check("load: a click afterwards picks the sphere (the tool works in the loaded file)",
                   names == ["Sphere"] and active == self.sphere and session() is None,
                   f"selected {names}, active {active and active.name}, session {session()}")

    def delete_mid_drag(self):
        """A drag in progress, then the dragged object deleted from a timer
        (bpy.data.objects.remove), the mouse at rest: the drag ends by itself with a warning;
        nothing left behind; the other objects untouched."""
        scene = bpy.context.scene
        px = Vector((round((self.cube_px.x + self.sphere_px.x) / 2),
                     round(min(self.cube_px.y, self.sphere_px.y) - 110)))
        doomed = bpy.data.objects.new("Doomed", self.cube.data.copy())
        scene.collection.objects.link(doomed)
        doomed.location = view3d_utils.region_2d_to_location_3d(self.region, self.rv3d, px, self.rv3d.view_location)
        doomed.scale = (0.3, 0.3, 0.3)
        yield from ui.ticks(2)
        if not (60 < px.y and self.hit_at(px) == doomed):
            self.fail(f"the object to delete is not under region {tuple(px)}: {getattr(self.hit_at(px), 'name', None)}")
        others = {ob.name: snapshot(ob) for ob in scene.objects if ob != doomed}
        meshes = {ob.name: ob.data.name for ob in scene.objects if ob != doomed}
        path = [px + Vector(d) for d in ((-20, 20), (-50, 45), (-80, 60))]
        d = yield from self.drag("delete-mid", px, path, shot=len(path) - 1, release=False)
        self.check("delete: mid-drag on the object to delete",
                   d.dragging and session() is not None and session().obj.name == "Doomed", f"handlers {d.handlers}")
        yield from self.from_timer(lambda: bpy.data.objects.remove(bpy.data.objects["Doomed"]))
        for _ in range(40):  # no event: the operator's own timer must notice
            yield
            if session() is None and not self.pickball_modal():
                break
        yield from self.redraw(1)
        self.check_nothing_running("delete (the mouse at rest)")
        now = {ob.name: snapshot(ob) for ob in scene.objects}
        self.check("delete: the object is gone, every other object bit for bit as before",
                   "Doomed" not in bpy.data.objects and now == others
                   and {n: bpy.data.objects[n].data.name for n in now} == meshes,
                   f"objects {sorted(now)}")
        reports = self.recent_reports()
        self.check("delete: the operator said so (a warning), no error",
                   any("The object being rotated is gone" in line for line in reports[-3:])
                   and not any("Error" in line for line in reports[-3:]), f"last reports {reports[-3:]}")
        self.screenshot("after-delete")
        self.check_ui_restored("delete", "delete-mid", "after-delete")

    def undo_mid_drag(self):
        """Ctrl+Z mid-drag is swallowed, as Blender's Rotate does (no undo, no Z constraint): the
        drag goes on, Esc restores it exactly, a release confirms it as one undo step.  An undo
        run from a timer mid-drag ends the drag first: the object as after that one undo step."""
        o = self.cube_px
        s0 = snapshot(self.cube)
        yield from self.drag("undo-d1", o, [o + Vector(d) for d in ((20, -15), (50, -30))])
        s1 = snapshot(self.cube)
        # Ctrl+Z, then Esc
        yield from self.drag("undo-mid", o, [o + Vector(d) for d in ((-25, 10), (-60, 25))], shot=1, release=False)
        mid = snapshot(self.cube)
        yield from self.undo()
        s = session()
        after_keys = snapshot(self.cube)
        self.check("undo key mid-drag: swallowed (the drag goes on, no Z constraint, nothing undone)",
                   s is not None and s.dragging and s.drag.constraint is None and after_keys == mid
                   and mid != s1, f"session {s and s.dragging}, constraint {s and s.drag.constraint}, "
                   f"rotation {'as before the keys' if after_keys == mid else after_keys['rotation_euler']}")
        self.move(*self.to_window(o + Vector((-90, 40))))
        yield from ui.ticks(1)
        moved = snapshot(self.cube) != mid
        yield from self.press_esc()
        self.check("undo key mid-drag, then Esc: bit for bit as before the drag",
                   moved and snapshot(self.cube) == s1, f"moved after the keys: {moved}")
        self.check_nothing_running("undo key, Esc")
        # Ctrl+Z, then more motion and a release
        path = [o + Vector(d) for d in ((15, 25), (35, 60), (45, 95), (40, 130))]
        ctrl_z = [('LEFT_CTRL', 'PRESS', {'ctrl': True}), ('Z', 'PRESS', {'ctrl': True}),
                  ('Z', 'RELEASE', {'ctrl': True}), ('LEFT_CTRL', 'RELEASE', {})]
        d = yield from self.drag("undo-release", o, path, keys={2: ctrl_z})
        want = self.expect_points("undo key, release", o, path, d.points)
        self.compare_rotation("undo key, release", self.cube, s1, self.predict(self.screen_points(want)))
        s3 = snapshot(self.cube)
        yield from self.undo()
        after_1 = snapshot(self.cube)
        yield from self.undo()
        after_2 = snapshot(self.cube)
        self.check("undo key mid-drag: the confirmed drag is one undo step, the cancelled one none",
                   rotation_of(after_1) == rotation_of(s1) and rotation_of(after_2) == rotation_of(s0)
                   and s3 != s1,
                   f"undo 1 {'= before that drag' if after_1 == s1 else after_1['rotation_euler']}, "
                   f"undo 2 {'= before the first' if after_2 == s0 else after_2['rotation_euler']}")
        # an undo from a timer (a script) mid-drag
        yield from self.drag("undo-d5", o, [o + Vector(d) for d in ((-20, -25), (-45, -60))])
        s5 = snapshot(self.cube)

        def undo():
            with bpy.context.temp_override(window=self.win, screen=self.win.screen, area=self.area,
                                           region=self.region):
                return bpy.ops.ed.undo()
        yield from self.drag("undo-script", o, [o + Vector(d) for d in ((30, -10), (70, -20))], release=False)
        turned = snapshot(self.cube) != s5
        yield from self.from_timer(undo)
        for _ in range(20):
            yield
            if not self.pickball_modal():
                break
        yield from self.redraw(1)
        self.check_nothing_running("undo from a timer mid-drag")
        now = snapshot(self.cube)
        self.check("undo from a timer mid-drag: the cube as after one undo step (before the last confirmed drag)",
                   turned and rotation_of(now) == rotation_of(s0),
                   f"rotation_euler {now['rotation_euler']}, before the last drag {s0['rotation_euler']}")
        self.screenshot("after-undo-mid-drag")

    def disable_mid_drag(self):
        """The extension disabled from a timer mid-drag: the object back as before the drag, every
        draw handler gone (Blender's: removing each handle again fails), the header and the status
        bar their own, no traceback; enabled again, the tool works."""
        o = self.cube_px
        before = snapshot(self.cube)
        errors = []
        d = yield from self.drag("disable-mid", o, [o + Vector(d) for d in ((30, 30), (70, 55), (100, 60))],
                                 shot=2, release=False)
        handles = dict(overlay_module()._handlers._handles)  # name -> the handle draw_handler_add returned
        self.check("disable: mid-drag, the cube turned, its draw handlers in place",
                   d.dragging and snapshot(self.cube) != before and sorted(handles) == ['drag_2d', 'drag_3d'],
                   f"handlers {sorted(handles)}")
        ov, rot = overlay_module(), rotate_module()
        yield from self.from_timer(lambda: addon_utils.disable(MODULE, default_set=True, handle_error=errors.append))
        yield from self.redraw(2)
        left = []
        for name, handle in handles.items():
            try:
                bpy.types.SpaceView3D.draw_handler_remove(handle, 'WINDOW')
                left.append(name)  # it was still there
            except ValueError:
                pass  # "already removed"
        self.check("disable: no error, the extension off, no session, no Pickball modal operator",
                   not errors and MODULE not in bpy.context.preferences.addons
                   and rot.PICKBALL_OT_arcball_rotate._session is None and not self.pickball_modal(),
                   f"errors {errors}, modal operators {self.pickball_modal()}")
        self.check("disable: every draw handler removed (Blender's list, and the overlay's own)",
                   not left and ov.handlers() == [], f"handlers still drawing: {left}, the overlay's {ov.handlers()}")
        now = snapshot(self.cube)
        self.check("disable: the cube bit for bit as before the drag", now == before,
                   "" if now == before else f"{now['rotation_euler']} != {before['rotation_euler']}")
        self.screenshot("after-disable")
        addon_utils.enable(MODULE, default_set=True, handle_error=raise_error)
        with bpy.context.temp_override(**self.find_viewport()):
            tool = bpy.ops.wm.tool_set_by_id(name=TOOL_ID)
        yield from self.redraw(1)
        self.screenshot("after-enable")
        self.check_ui_restored("disable", "disable-mid", "after-enable")
        yield from self.click(self.sphere_px)
        names = selected()
        self.check("disable: enabled again, the tool is back and a click picks the sphere",
                   tool == {'FINISHED'} and names == ["Sphere"] and session() is None,
                   f"tool_set_by_id -> {tool}, selected {names}")
        path = [o + Vector(d) for d in ((-20, -30), (-45, -70))]
        yield from self.drag("enabled-again", o, path)
        self.check("disable: enabled again, a drag turns the cube and ends cleanly",
                   snapshot(self.cube) != before and overlay_handlers() == [] and session() is None, "")

    def autokey_esc(self):
        """Auto-keying on.  An animated cube: Esc leaves its rotation and its F-curves exactly as
        they were; a confirmed drag inserts a key; Esc on the next drag keeps that key exactly;
        one undo takes the key and the rotation back together, redo both again.  A sphere with no
        animation: its first key makes an action, Esc keeps it, undo removes it."""
        scene, o = bpy.context.scene, self.cube_px
        cube = self.cube
        for frame, rot in ((1, (0.3, -0.2, 0.5)), (40, (0.9, 0.4, -0.3))):
            cube.rotation_euler = rot
            cube.keyframe_insert("rotation_euler", frame=frame)
        scene.frame_set(20)
        scene.tool_settings.use_keyframe_insert_auto = True
        with bpy.context.temp_override(window=self.win, screen=self.win.screen, area=self.area, region=self.region):
            bpy.ops.ed.undo_push(message="Pickball test: the cube animated")
        yield from ui.ticks(2)
        s_a, f_a = snapshot(self.cube), fcurves_of(self.cube)
        # Esc on an animated object
        yield from self.drag("autokey-esc", o, [o + Vector(d) for d in ((25, 20), (60, 40))], release=False)
        moved = snapshot(self.cube) != s_a
        yield from self.press_esc()
        yield from ui.ticks(1)
        self.check("autokey: Esc on an animated cube: rotation and F-curves exactly as before",
                   moved and snapshot(self.cube) == s_a and fcurves_of(self.cube) == f_a,
                   f"keys {key_frames(f_a)}")
        # a confirmed drag keys frame 20
        yield from self.drag("autokey-confirm", o, [o + Vector(d) for d in ((-30, 20), (-70, 45))])
        yield from ui.ticks(1)
        s_b, f_b = snapshot(self.cube), fcurves_of(self.cube)
        keyed = bool(f_b) and all(any(k[0] == (20.0, self.cube.rotation_euler[i]) for k in points)
                                  for _, i, points in f_b)
        self.check("autokey: a confirmed drag inserts a key at frame 20 holding the new rotation",
                   s_b != s_a and len(f_b or ()) == 3 and keyed and key_frames(f_b) == [[1.0, 20.0, 40.0]] * 3,
                   f"keys {key_frames(f_b)}")
        # Esc on the next drag: the key stays as it is
        yield from self.drag("autokey-esc-2", o, [o + Vector(d) for d in ((20, -25), (45, -60))], release=False)
        moved = snapshot(self.cube) != s_b
        yield from self.press_esc()
        yield from ui.ticks(1)
        self.check("autokey: Esc after a drag inserted a key: rotation and F-curves exactly as after that drag",
                   moved and snapshot(self.cube) == s_b and fcurves_of(self.cube) == f_b, "")
        # one undo: the key and the rotation together; redo: both again
        yield from self.undo()
        yield from ui.ticks(1)
        u = snapshot(self.cube), fcurves_of(self.cube)
        self.check("autokey: one undo removes the key and the rotation together",
                   rotation_of(u[0]) == rotation_of(s_a) and u[1] == f_a, f"keys {key_frames(u[1])}")
        yield from self.undo(redo=True)
        yield from ui.ticks(1)
        r = snapshot(self.cube), fcurves_of(self.cube)
        self.check("autokey: redo brings both back", rotation_of(r[0]) == rotation_of(s_b) and r[1] == f_b,
                   f"keys {key_frames(r[1])}")
        yield from self.autokey_first_key()
        yield from self.autokey_replace()

    def autokey_first_key(self):
        """Auto-keying on, the sphere with no animation: its first key makes an action (of the
        scene's key type), Esc on the next drag keeps it, undo removes it."""
        p = self.sphere_px
        s_0 = snapshot(self.sphere)
        bpy.context.scene.tool_settings.keyframe_type = 'BREAKDOWN'
        yield from self.drag("autokey-first", p, [p + Vector(d) for d in ((25, 25), (55, 50))])
        bpy.context.scene.tool_settings.keyframe_type = 'KEYFRAME'
        s_1, f_1 = snapshot(self.sphere), fcurves_of(self.sphere)
        types = sorted({k[6] for _, _, points in f_1 or () for k in points})
        self.check("autokey: the key has the scene's keyframe type (Breakdown)", types == ['BREAKDOWN'], f"{types}")
        yield from self.drag("autokey-first-esc", p, [p + Vector(d) for d in ((-25, 20), (-50, 45))], release=False)
        yield from self.press_esc()
        yield from ui.ticks(1)
        self.check("autokey: the first key makes an action; Esc on the next drag keeps it exactly",
                   s_0 != s_1 and key_frames(f_1) == [[20.0]] * 3 and snapshot(self.sphere) == s_1
                   and fcurves_of(self.sphere) == f_1, f"keys {key_frames(f_1)}")
        yield from self.undo()
        yield from ui.ticks(1)
        now = snapshot(self.sphere)
        self.check("autokey: undo removes the first key's action and the rotation together",
                   rotation_of(now) == rotation_of(s_0) and fcurves_of(self.sphere) is None,
                   f"F-curves {key_frames(fcurves_of(self.sphere))}")

    def autokey_replace(self):
        """Auto-keying in the Replace mode: a drag at a frame with no key inserts none.  Then
        auto-keying off again."""
        o = self.cube_px
        settings = bpy.context.scene.tool_settings  # (undo made a new scene)
        settings.auto_keying_mode = 'REPLACE_KEYS'
        bpy.context.scene.frame_set(30)
        yield from ui.ticks(1)
        s_c, f_c = snapshot(self.cube), fcurves_of(self.cube)
        yield from self.drag("autokey-replace", o, [o + Vector(d) for d in ((30, 20), (65, 30))])
        self.check("autokey: in the Replace mode a drag at a frame with no key inserts none",
                   snapshot(self.cube) != s_c and fcurves_of(self.cube) == f_c,
                   f"keys {key_frames(fcurves_of(self.cube))}")
        settings.auto_keying_mode = 'ADD_REPLACE_KEYS'
        settings.use_keyframe_insert_auto = False
        self.screenshot("after-autokey")
        self.check_nothing_running("autokey")

    # --- a native tool (issue #11) --------------------------------------------------------------------

    def override(self, region=None, area=None):
        area = area or self.area
        return dict(window=self.win, screen=self.win.screen, area=area, region=region or self.region)

    def toolbar_bands(self, path):
        """The toolbar's buttons in screenshot path, top to bottom: per button (the rows its icon
        spans in the TOOLS region's crop, its light pixels (all channels > 170), its pixels of the
        hit colour)."""
        tools = next(r for r in self.area.regions if r.type == 'TOOLS')
        crop = self.crop(path, (tools.x, tools.y, tools.width, tools.height))
        light = (crop > 170).all(axis=-1)
        orange = near_colour_mask(crop, rgb255(overlay_module().HIT_COLOR), 40)
        bands = []
        for r in np.flatnonzero((crop.max(axis=-1) > 150).any(axis=1)):  # an icon's colours, or the active tool's
            if bands and r - bands[-1][1] <= 4:
                bands[-1][1] = r
            else:
                bands.append([r, r])
        return [(top, bottom, light[top:bottom + 1], orange[top:bottom + 1]) for top, bottom in bands
                if bottom - top >= 8]  # an icon, not a stray line

    def tool_icon(self):
        """The toolbar (the screenshot before the first pick, the tool active): Pickball's button
        shows its own icon, with the hit colour in it, and differs from Rotate's (the issue:
        Rotate's icon twice, one above the other).  Then a clean start for the scenarios of #11:
        the cube's animation (autokey_esc) removed, one undo step."""
        buttons = [it for it in VIEW3D_PT_tools_active._tools['OBJECT'] if it is not None]
        names = [it[0].idname if type(it) is tuple else it.idname for it in buttons]
        bands = self.toolbar_bands(self.screenshots["before-pick"])
        orange = [k for k, b in enumerate(bands) if b[3].sum() >= 6]
        ok = len(bands) == len(names) and orange == [names.index(TOOL_ID)]
        detail = (f"{len(bands)} buttons for {len(names)} tools (rows {[(int(b[0]), int(b[1])) for b in bands]}), "
                  f"the hit colour in button(s) {orange}")
        if ok:
            mine, rotate = bands[names.index(TOOL_ID)][2], bands[names.index("builtin.rotate")][2]
            h = min(len(mine), len(rotate))
            a, b = mine[:h], rotate[:h]
            differ = (a ^ b).sum() / max(1, (a | b).sum())
            same = [names[k] for k, band in enumerate(bands) if k != names.index(TOOL_ID)
                    and band[2].shape == mine.shape and (band[2] == mine).all()]
            ok = differ > 0.3 and not same
            detail += f"; Pickball's icon against Rotate's: {differ:.0%} of their light pixels differ; " \
                      f"identical to {same or 'no other'}"
        from bl_ui.space_toolsystem_common import ToolSelectPanelHelper
        item = next(it for it in buttons if type(it) is not tuple and it.idname == TOOL_ID)
        value = ToolSelectPanelHelper._icon_value_from_icon_handle(item.icon)
        fallback = ToolSelectPanelHelper._icon_value_from_icon_handle("none")
        rotate_value = ToolSelectPanelHelper._icon_value_from_icon_handle("ops.transform.rotate")
        self.check("icon: the tool's own icon in the toolbar (the hit colour), not Rotate's",
                   ok and value not in (0, fallback, rotate_value),
                   detail + f"; icon value {value} (none: {fallback}, Rotate's: {rotate_value}) from {item.icon}.dat")
        self.cube.animation_data_clear()
        bpy.context.scene.frame_set(1)
        with bpy.context.temp_override(**self.override()):
            bpy.ops.ed.undo_push(message="Pickball test: the cube not animated")
        yield from self.redraw(1)

    def compare_select(self, pixels):
        """At each region pixel: what Blender's view3d.select selects, and what pickball.pick does,
        each from nothing selected and no active object (no cycling), and whether each counts the
        click as done (FINISHED: an undo step; a click on nothing that deselects nothing is not)."""
        pick_state = sys.modules[MODULE + ".operators.pick"].PickState
        out = {}
        for name, px in pixels.items():
            answers = []
            for op in ("view3d", "pickball"):
                for ob in bpy.context.view_layer.objects:
                    ob.select_set(False)
                bpy.context.view_layer.objects.active = None
                pick_state.last = None
                with bpy.context.temp_override(**self.override()):
                    if op == "view3d":
                        result = bpy.ops.view3d.select(location=(int(px.x), int(px.y)))
                    else:
                        result = bpy.ops.pickball.pick(x=int(px.x), y=int(px.y))
                answers.append((selected(), "FINISHED" in result))
            out[name] = answers
        return out

    #: select_rules' viewport toggles: (the configuration, the SpaceView3D property it turns off)
    SELECT_TOGGLES = (("meshes not selectable", "show_object_select_mesh"),
                      ("meshes hidden", "show_object_viewport_mesh"),
                      ("curves not selectable", "show_object_select_curve"),
                      ("curves hidden", "show_object_viewport_curve"),
                      ("empties not selectable", "show_object_select_empty"),
                      ("empties hidden", "show_object_viewport_empty"))

    def select_rules(self):
        """What a click selects is what Blender's own click-select (view3d.select) selects on the same
        pixel, pixel by pixel, and it is an undo step when Blender's is (FINISHED): as drawn; with
        the Selectable or Visibility toggle of meshes, curves, empties off; an object's
        hide_select; local view; the clipping region (Alt+B) cutting the cube's front half, the
        cube away, and a side plane."""
        space, rv3d, cube = self.area.spaces.active, self.rv3d, self.cube
        pixels, made = self.select_targets()
        # the light and the camera off: Pickball picks surfaces only, Blender also their icons
        space.show_object_viewport_light = space.show_object_viewport_camera = False
        configurations = self.select_configurations(disc=made[0])
        nothing = set()  # the pixels where some configuration selects nothing
        yield from self.redraw(2)
        for name, switch in configurations:
            answers = yield from self.select_in(name, switch, pixels)
            nothing.update(k for k, v in answers.items() if not v[0][0])
        self.check("select: some clicks select nothing (each, from nothing selected: no undo step)",
                   len(nothing) >= 2, f"pixels that selected nothing somewhere: {sorted(nothing)}")
        self.check("select: the toggles, hide_select, local view and clipping are off again",
                   space.show_object_select_mesh and not rv3d.use_clip_planes and space.local_view is None
                   and not cube.hide_select, f"local view {space.local_view}, clipping {rv3d.use_clip_planes}")
        space.show_object_viewport_light = space.show_object_viewport_camera = True
        for ob in made:
            bpy.data.objects.remove(ob)
        overlay_module().clear()
        for ob in bpy.context.scene.objects:
            ob.select_set(ob == cube)
        bpy.context.view_layer.objects.active = cube
        with bpy.context.temp_override(**self.override()):
            bpy.ops.ed.undo_push(message="Pickball test: select rules done")
        yield from self.redraw(1)

    def select_targets(self):
        """select_rules' objects beside the cube and the sphere, both facing the viewer: a filled 2D
        curve (a disc) and a collection instance of a square; the backdrop behind the cube (made
        if drag_from_same_spot did not run).  Returns (the five region pixels by name, the disc and
        the instance)."""
        rv3d = self.rv3d
        tools_w = next(r.width for r in self.area.regions if r.type == 'TOOLS')
        disc_px = Vector((self.cube_px.x - 200, self.cube_px.y + 190))
        inst_px = Vector((self.sphere_px.x + 70, self.sphere_px.y - 230))
        if not all(tools_w + 40 < p.x < self.w - 120 and 60 < p.y < self.h - 120 for p in (disc_px, inst_px)):
            self.fail(f"the disc {tuple(disc_px)} or the instance {tuple(inst_px)} would be outside the viewport")
        facing = rv3d.view_rotation.copy()
        disc, inst = self.make_disc(), self.make_instance()
        for ob, px in ((disc, disc_px), (inst, inst_px)):
            bpy.context.scene.collection.objects.link(ob)
            ob.location = view3d_utils.region_2d_to_location_3d(self.region, rv3d, px, rv3d.view_location)
            ob.rotation_mode = 'QUATERNION'
            ob.rotation_quaternion = facing
        backdrop = bpy.context.scene.objects.get("Backdrop") or self.make_backdrop()
        bpy.context.view_layer.update()
        inst_px = Vector([round(v) for v in self.to_region(inst.matrix_world @ Vector((0.3, 0.25, 0.0)))])
        pixels = {"cube": self.cube_px, "sphere": self.sphere_px, "disc": disc_px, "instance": inst_px,
                  "backdrop": Vector([round(v) for v in self.to_region(backdrop.matrix_world @ Vector((1.7, 0, 0)))])}
        return pixels, (disc, inst)

    @staticmethod
    def make_disc():
        """A filled 2D curve, a circle of radius 0.55 (32 points), not linked to the scene."""
        curve = bpy.data.curves.new("Disc", 'CURVE')
        curve.dimensions, curve.fill_mode = '2D', 'BOTH'
        spline = curve.splines.new('POLY')
        spline.points.add(31)
        for k, point in enumerate(spline.points):
            a = 2 * math.pi * k / 32
            point.co = (0.55 * math.cos(a), 0.55 * math.sin(a), 0.0, 1.0)
        spline.use_cyclic_u = True
        return bpy.data.objects.new("Disc", curve)

    @staticmethod
    def make_instance():
        """An empty instancing a collection that holds a 1.2 × 1.2 square, not linked to the scene."""
        square = bpy.data.meshes.new("Square")
        square.from_pydata([(-0.6, -0.6, 0), (0.6, -0.6, 0), (0.6, 0.6, 0), (-0.6, 0.6, 0)], [], [(0, 1, 2, 3)])
        collection = bpy.data.collections.new("Instanced")
        collection.objects.link(bpy.data.objects.new("Square", square))
        inst = bpy.data.objects.new("Inst", None)
        inst.instance_type, inst.instance_collection, inst.empty_display_size = 'COLLECTION', collection, 0.01
        return inst

    def select_configurations(self, disc):
        """select_rules' configurations in order, each (name, switch): switch(True) sets it up,
        switch(False) puts the viewport back.  The clipping planes cut along the ray through the
        cube's pixel: at the cube's centre, 2.2 beyond it; and x < 1.5."""
        d = view3d_utils.region_2d_to_vector_3d(self.region, self.rv3d, self.cube_px).normalized()
        centre = Vector(self.cube.matrix_world.translation)
        far = centre + 2.2 * d
        return [("as drawn", lambda on: None),
                *((name, partial(self.toggle_off, prop)) for name, prop in self.SELECT_TOGGLES),
                ("the cube's hide_select", partial(setattr, self.cube, "hide_select")),
                ("local view of the sphere and the disc", partial(self.local_view, (self.sphere, disc))),
                ("clipped to the cube's back half", partial(self.clip_to, (*d, -d.dot(centre)))),
                ("clipped beyond the cube", partial(self.clip_to, (*d, -d.dot(far)))),
                ("clipped to x < 1.5", partial(self.clip_to, (-1.0, 0.0, 0.0, 1.5)))]

    def toggle_off(self, prop, on):
        """The viewport's toggle prop off (on), or on again."""
        setattr(self.area.spaces.active, prop, not on)

    def local_view(self, objects, on):
        """Local view of objects (on: they alone selected, view3d.localview), or back (the same
        operator again)."""
        if on:
            for ob in bpy.context.scene.objects:
                ob.select_set(ob in objects)
        with bpy.context.temp_override(**self.override()):
            bpy.ops.view3d.localview(frame_selected=False)

    def clip_to(self, plane, on):
        """The clipping region (Alt+B over the whole region) with plane its one plane (on), or
        Alt+B again: off."""
        with bpy.context.temp_override(**self.override()):
            bpy.ops.view3d.clip_border(xmin=5, xmax=self.w - 5, ymin=5, ymax=self.h - 5)
        if on:
            self.rv3d.clip_planes = [plane] + [(0.0, 0.0, 0.0, 0.0)] * 5
        else:
            self.rv3d.use_clip_planes = False

    def select_in(self, name, switch, pixels):
        """One configuration of select_rules: switched on and drawn (a screenshot when clipped),
        view3d.select against pickball.pick on every pixel (``compare_select``), switched off; its
        check.  Returns the answers (in a generator)."""
        switch(True)
        yield from self.redraw(2)
        if name.startswith("clipped"):
            self.screenshot("select-" + name.replace(" ", "-").replace("'", ""))
        answers = self.compare_select(pixels)
        switch(False)
        yield from self.redraw(1)
        wrong = {k: v for k, v in answers.items() if v[0] != v[1]}
        self.check(f"select: {name}: a click selects what view3d.select selects, on each pixel, and "
                   "finishes (an undo step) when it does",
                   not wrong and (name != "as drawn" or answers["cube"][0] == (["Cube"], True)),
                   "; ".join(f"{k}: Blender {v[0]}, Pickball {v[1]}" for k, v in answers.items()))
        return answers

    def last_operator(self):
        ops = bpy.context.window_manager.operators
        return ops[-1] if len(ops) else None

    def hud(self):
        """The 3D viewport's Adjust Last Operation region (HUD), or None."""
        return next((r for r in self.area.regions if r.type == 'HUD' and r.width > 1 and r.height > 1), None)

    def click_at_window(self, xy, double=False):
        self.move(*xy)
        yield from ui.ticks(1)
        for _ in range(2 if double else 1):
            self.send('LEFTMOUSE', 'PRESS')
            yield from ui.ticks(1)
            self.send('LEFTMOUSE', 'RELEASE')
            yield from ui.ticks(1)

    def type_text(self, text):
        names = {"-": "MINUS", ".": "PERIOD", "=": "EQUAL"}
        digits = ("ZERO", "ONE", "TWO", "THREE", "FOUR", "FIVE", "SIX", "SEVEN", "EIGHT", "NINE")
        for c in text:
            kind = digits[int(c)] if c.isdigit() else names[c]
            self.send(kind, 'PRESS', unicode=c)
            yield from ui.ticks(1)
            self.send(kind, 'RELEASE')
            yield from ui.ticks(1)

    def type_into_redo_panel(self, text):
        """Adjust Last Operation's panel (the HUD) opened if it is closed, text typed into Angle
        (its first field), Enter."""
        hud = self.hud()
        if hud is None:
            self.fail("no Adjust Last Operation panel after the drag")
        self.screenshot("redo-panel-closed")
        closed_h = hud.height
        yield from self.click_at_window((hud.x + 40, hud.y + hud.height - 12))
        yield from self.redraw(3)
        hud = self.hud()
        self.screenshot("redo-panel")
        unit = 20 * bpy.context.preferences.system.ui_scale
        field = (hud.x + hud.width * 0.72, hud.y + hud.height - round(1.3 * unit) - round(0.5 * unit) - 6)
        self.log(f"HUD {hud.x},{hud.y} {hud.width}x{hud.height} (closed {closed_h}); Angle field at {field}")
        yield from self.click_at_window(field, double=True)
        self.send('A', 'PRESS', ctrl=True)
        self.send('A', 'RELEASE', ctrl=True)
        yield from ui.ticks(1)
        yield from self.type_text(text)
        self.send('RET', 'PRESS')
        self.send('RET', 'RELEASE')
        yield from self.redraw(3)

    def redo_and_repeat(self):
        """A drag, then Adjust Last Operation: the operator's properties are the turn (the world
        axis and angle, the object, what the press selected); the angle typed into the HUD panel
        re-applies from the state before the drag; Shift+R repeats the turn exactly; each is one
        undo step; and execute() with the drag's properties gives the drag's result bit for bit."""
        o = self.cube_px
        before = snapshot(self.cube)
        r0 = Matrix(before["matrix_world"]).to_quaternion()
        path = [o + Vector(d) for d in ((25, 15), (70, 40), (120, 55))]
        yield from self.drag("redo-drag", o, path)
        yield from self.redraw(2)
        after = snapshot(self.cube)
        op = self.last_operator()
        props = {k: getattr(op.properties, k) for k in ("axis", "angle", "constraint", "orient_type", "object",
                                                        "selection", "ball", "mode")} if op else {}
        props["axis"] = tuple(props.get("axis", ()))
        q = Quaternion(props["axis"], props["angle"]) if op else Quaternion()
        dq = quat_diff(world_rotation(self.cube), q @ r0)
        self.check("redo: the drag is the last operator, its properties the turn",
                   op is not None and op.bl_idname == "PICKBALL_OT_arcball_rotate" and props["object"] == "Cube"
                   and props["selection"] == "SET" and abs(props["angle"]) > 0.05 and dq < 2e-6,
                   f"{op and op.bl_idname} {props}; the cube vs the turn they say: {dq:.1e}")
        yield from self.type_into_redo_panel("30")
        self.screenshot("redo-30")
        op = self.last_operator()
        angle = op.properties.angle if op else None
        q30 = Quaternion(props["axis"], math.radians(30.0))
        dq = quat_diff(world_rotation(self.cube), q30 @ r0)
        self.check("redo: Angle 30 in the panel turns the cube 30° about the drag's axis, from before the drag",
                   angle is not None and abs(angle - math.radians(30.0)) < 1e-6 and dq < 2e-6
                   and selected() == ["Cube"], f"angle {angle and math.degrees(angle):.5f}°, the cube vs 30° "
                   f"about {tuple(round(a, 4) for a in props['axis'])}: {dq:.1e}")
        # Shift+R: Repeat Last
        self.move(*self.to_window(o + Vector((0, -150))))
        yield from ui.ticks(1)
        self.send('LEFT_SHIFT', 'PRESS', shift=True)
        self.send('R', 'PRESS', shift=True)
        self.send('R', 'RELEASE', shift=True)
        self.send('LEFT_SHIFT', 'RELEASE')
        yield from self.redraw(2)
        q60 = Quaternion(props["axis"], math.radians(60.0))
        now_m = world_rotation(self.cube).to_matrix()
        dm = max(abs(a - b) for ra, rb in zip((q60 @ r0).to_matrix(), now_m, strict=True)
                 for a, b in zip(ra, rb, strict=True))
        self.check("repeat: Shift+R turns the cube by the same turn again (60° in all)", dm < 3e-6,
                   f"max |matrix - 60° about the axis| {dm:.1e} (the issue: 0.056)")
        self.screenshot("repeat")
        yield from self.undo()
        one = snapshot(self.cube)
        yield from self.undo()
        two = snapshot(self.cube)
        self.check("redo: Shift+R is one undo step, the adjusted drag another, back to before the drag",
                   quat_diff(world_rotation_of(one), q30 @ r0) < 2e-6 and rotation_of(two) == rotation_of(before),
                   f"after one undo {quat_diff(world_rotation_of(one), q30 @ r0):.1e} from 30°; after two "
                   f"{'as before' if rotation_of(two) == rotation_of(before) else two['rotation_euler']}")
        # execute() with the drag's own properties, from the state before it (what a redo runs)
        with bpy.context.temp_override(**self.override()):
            result = bpy.ops.pickball.arcball_rotate('EXEC_DEFAULT', **props)
        yield from self.redraw(1)
        now = snapshot(self.cube)
        self.check("redo: execute() with the drag's properties gives the drag's result bit for bit",
                   result == {'FINISHED'} and now == after,
                   f"{result}; rotation_euler {now['rotation_euler']} vs {after['rotation_euler']}")
        yield from self.undo()

    def typed_angle(self):
        """Digits and '.' during a drag set the angle in degrees about the drag's axis, '-' negates,
        Backspace deletes, Enter confirms (the angle recorded exactly), Esc restores bit for bit;
        X first: about world X.  The header shows the typed value, the status bar its keys."""
        o = self.cube_px
        before = snapshot(self.cube)
        yield from self.drag("typed", o, [], release=False)
        pressed = snapshot(self.cube)
        r0 = Matrix(pressed["matrix_world"]).to_quaternion()
        basis = self.cube.matrix_basis.to_quaternion()  # the cube has no parent: its world rotation
        self.check("typed: at the press the cube's matrix_world is what its rotation says (Pickball "
                   "re-evaluates what it turns: an undo to a scripted undo step can leave it stale)",
                   quat_diff(r0, basis) < 1e-6, f"{quat_diff(r0, basis):.1e} apart")
        for d in ((20, 12), (45, 25)):
            self.move(*self.to_window(o + Vector(d)))
            yield from ui.ticks(1)
        s = session()
        axis_at_start = Vector(s.drag.turn_world()[0]) if s else Vector((0, 0, 1))
        steps = [("45", 45.0, "[45|] = 45°"), ("-", -45.0, "[-(45|)] = -45°"), ("\b", -4.0, "[-(4|)] = -4°"),
                 ("0", -40.0, "[-(40|)] = -40°"), (".5", -40.5, "[-(40.5|)] = -40.5°")]
        seen = []
        for text, deg, _ in steps:
            if text == "\b":
                self.send('BACK_SPACE', 'PRESS')
                yield from ui.ticks(1)
                self.send('BACK_SPACE', 'RELEASE')
                yield from ui.ticks(1)
            else:
                yield from self.type_text(text)
            yield from self.redraw(1)
            s = session()
            got = s.drag.header() if s else None
            dq = quat_diff(world_rotation(self.cube), Quaternion(axis_at_start, math.radians(deg)) @ r0)
            seen.append((text, deg, got, dq))
            if deg == 45.0:
                yield from self.redraw(1)
                self.screenshot("typed-45")
                status_fn = bpy.types.STATUSBAR_HT_header.draw
        ok = all(got is not None and header in got and dq < 1e-6 for (_, _, got, dq), (_, _, header) in
                 zip(seen, steps, strict=True))
        self.check("typed: 4 5 then -, Backspace, 0 . 5: the angle about the drag's axis, the header as Blender's",
                   ok, "; ".join(f"{t!r}: {d:g}° {g!r} ({q:.1e})" for t, d, g, q in seen)
                   + f"; the press changed the cube: {rotation_of(pressed) != rotation_of(before)}")
        rotate = rotate_module()
        self.check("typed: the status bar is drawn by Pickball's function (key icons) mid-drag",
                   status_fn is rotate.draw_status, f"{getattr(status_fn, '__qualname__', status_fn)}")
        self.send('RET', 'PRESS')
        self.send('RET', 'RELEASE')
        yield from self.redraw(2)
        op = self.last_operator()
        dq = quat_diff(world_rotation(self.cube), Quaternion(axis_at_start, math.radians(-40.5)) @ r0)
        self.check("typed: Enter confirms -40.5°, recorded as the operator's angle; the status bar Blender's again",
                   session() is None and op is not None and op.properties.angle == np.float32(math.radians(-40.5))
                   and dq < 1e-6 and bpy.types.STATUSBAR_HT_header.draw is not rotate.draw_status,
                   f"angle {op and math.degrees(op.properties.angle):.6f}°, the cube {dq:.1e} from -40.5°")
        after_enter = snapshot(self.cube)
        # X, 3 0, then Esc: bit for bit as before
        yield from self.drag("typed-x", o, [o + Vector((-20, 15)), o + Vector((-40, 30))], release=False,
                             keys={1: [('X', 'PRESS', {}), ('X', 'RELEASE', {})]})
        yield from self.type_text("30")
        r1 = Matrix(after_enter["matrix_world"]).to_quaternion()
        dq = quat_diff(world_rotation(self.cube), Quaternion((1, 0, 0), math.radians(30.0)) @ r1)
        yield from self.redraw(1)
        self.screenshot("typed-x-30")
        yield from self.press_esc()
        self.check("typed: X then 3 0 turns 30° about world X; Esc puts it back bit for bit",
                   dq < 1e-6 and snapshot(self.cube) == after_enter, f"{dq:.1e} from 30° about X")
        self.check_nothing_running("typed")
        yield from self.undo()

    def quad_regions(self):
        return [r for r in self.area.regions if r.type == 'WINDOW']

    def rim_points(self, region, w=None, h=None):
        """The lecture's ball's rim in region (the ellipse inscribed in it) at ``RIM_ANGLES``, as
        window points."""
        return [(region.x + (math.cos(math.radians(t)) + 1) * region.width / 2,
                 region.y + (math.sin(math.radians(t)) + 1) * region.height / 2) for t in RIM_ANGLES]

    def lifted(self, name, base, points, threshold=150):
        """How many of the window points are brighter in screenshot name than in base (and the lifts)."""
        lifts = [int((self.block(name, c).sum(axis=-1) - self.block(base, c).sum(axis=-1)).max()) for c in points]
        self.log(f"rim lifts in {name} at {[tuple(round(v) for v in c) for c in points]}: {lifts}")
        return sum(lift > threshold for lift in lifts)

    def axis_seen(self, name, region, rv3d, axis_w, origin, size):
        """How many of four points of the drawn axis (through origin, ± size) show the axis colour in
        region's own view."""
        hits = 0
        for f in (-0.8, -0.45, 0.45, 0.8):
            r2d = view3d_utils.location_3d_to_region_2d(region, rv3d, origin + axis_w * (f * size))
            if r2d is None or not (3 < r2d.x < region.width - 3 and 3 < r2d.y < region.height - 3):
                continue
            c = (region.x + r2d.x, region.y + r2d.y)
            hits += near_colour(self.block(name, c), rgb255(overlay_module().AXIS_COLOR), 40) >= 2
        return hits

    def multi_view_drag(self, label, regions, drag_region, areas=None):
        """A click on the sphere and a drag on the cube in drag_region, with other 3D view regions
        of the window beside it: the hit point, the ball and the arc only in drag_region, at its own
        pixels; the hit triangle and the axis in every region, each in its own view."""
        ov = overlay_module()
        keep = (self.region, self.rv3d, self.w, self.h, self.view_matrix, self.cube_px, self.sphere_px)
        self.region, self.rv3d = drag_region, drag_region.data
        self.w, self.h, self.view_matrix = drag_region.width, drag_region.height, drag_region.data.view_matrix.copy()
        self.cube_px = Vector([round(v) for v in self.to_region(self.cube.matrix_world.translation)])
        self.sphere_px = Vector([round(v) for v in self.to_region(self.sphere.matrix_world.translation)])
        others = [r for r in regions if r != drag_region]
        key = ov.where(SimpleNamespace(window=self.win, region=drag_region))
        everywhere = {ov.where(SimpleNamespace(window=self.win, region=r)) for r in regions}
        try:
            yield from self.redraw(2)
            self.screenshot(f"{label}-before")
            yield from self.click(self.sphere_px)
            yield from self.redraw(2)
            self.screenshot(f"{label}-click")
            drawn = {k: set(v) for k, v in ov.drawn.items()}
            click = self.to_window(self.sphere_px)
            here = near_colour(self.block(f"{label}-click", click), rgb255(ov.HIT_COLOR), 16)
            there = [near_colour(self.block(f"{label}-click", (r.x + self.sphere_px.x, r.y + self.sphere_px.y)),
                                 rgb255(ov.HIT_COLOR), 16) for r in others
                     if self.sphere_px.x < r.width and self.sphere_px.y < r.height]
            self.check(f"{label}: the hit point only where clicked, the hit triangle in every view",
                       here == 25 and max(there, default=0) < 5 and drawn.get("hit point") == {key}
                       and drawn.get("hit triangle") == everywhere,
                       f"{here}/25 at the click, {there} at the same pixels of the other regions; hit point drawn "
                       f"in {len(drawn.get('hit point', ()))}, triangle in {len(drawn.get('hit triangle', ()))} "
                       f"of {len(regions)} regions")
            o = self.cube_px
            path = [o + Vector(d) for d in ((20, 15), (60, 35), (100, 45))]
            before = snapshot(self.cube)
            d = yield from self.drag(f"{label}-drag", o, path, shot=2, release=False)
            drawn = {k: set(v) for k, v in ov.drawn.items()}
            shot = f"{label}-drag"
            mine = self.lifted(shot, f"{label}-before", self.rim_points(drag_region))
            theirs = [self.lifted(shot, f"{label}-before", self.rim_points(r)) for r in others]
            s = session()
            axis_c, _ = (s.drag.turn_world() if s else (None, None))
            origin = Vector(self.cube.matrix_world.translation)
            size = max(max(self.cube.dimensions), 0.5)
            seen = [self.axis_seen(shot, r, r.data, Vector(axis_c), origin, size) for r in regions] if s else []
            self.check(f"{label}: the ball only in the region dragged in, the axis in every view",
                       d.dragging and mine == 4 and max(theirs, default=0) == 0 and drawn.get("ball") == {key}
                       and drawn.get("axis") == everywhere and sum(n >= 2 for n in seen) >= min(2, len(regions)),
                       f"rim {mine}/4 where dragged, {theirs} in the others' own rims; axis colour at {seen} of 4 "
                       f"points per region; ball drawn in {len(drawn.get('ball', ()))}, axis in "
                       f"{len(drawn.get('axis', ()))} of {len(regions)} regions")
            self.send('LEFTMOUSE', 'RELEASE')
            yield from self.redraw(2)
            self.check(f"{label}: the drag confirmed, the cube turned, nothing left drawing",
                       snapshot(self.cube) != before and session() is None and overlay_handlers() == [],
                       f"handlers {overlay_handlers()}")
            yield from self.undo()
        finally:
            self.region, self.rv3d, self.w, self.h, self.view_matrix, self.cube_px, self.sphere_px = keep

    def quad_view(self):
        """Quad view (Ctrl+Alt+Q): the drag's 2D parts in the quadrant dragged in only, the 3D parts
        in all four, each in its own view."""
        with bpy.context.temp_override(**self.override()):
            bpy.ops.screen.region_quadview()
        yield from self.redraw(3)
        regions = self.quad_regions()
        user = [r for r in regions if r.data and r.data.view_perspective == 'PERSP']
        if len(regions) != 4 or len(user) != 1:
            self.fail(f"quad view: {len(regions)} regions, {len(user)} in perspective")
        yield from self.multi_view_drag("quad", regions, user[0])
        with bpy.context.temp_override(**self.override(region=user[0])):
            bpy.ops.screen.region_quadview()
        yield from self.redraw(3)
        self.find_viewport()
        self.check("quad view: off again, one region with the view as before",
                   len(self.quad_regions()) == 1 and self.rv3d.view_matrix == self.view_matrix, "")

    def idle(self, seconds):
        """Let the event loop run for that long, as a user doing nothing does (timers fire)."""
        import time
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            yield

    def warmup_in_idle(self):
        """Issue #10: after a file load, with the Pickball tool active, the live pick scene is
        gathered in idle time (operators/warmup.py) without a click; with another tool active
        nothing is done; the click after the warm-up gathers nothing and answers as Blender's
        Scene.ray_cast does."""
        live = live_module().LIVE
        blend = os.path.join(bpy.app.tempdir, "before-warmup.blend")
        with bpy.context.temp_override(window=self.win, area=self.area, region=self.region):
            bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, check_existing=False)
        for tool, wanted in (("builtin.select_box", False), (TOOL_ID, True)):
            with bpy.context.temp_override(**self.override()):
                bpy.ops.wm.tool_set_by_id(name=tool)
            with bpy.context.temp_override(window=self.win, area=self.area, region=self.region):
                bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, check_existing=False)
            yield from self.from_timer(lambda: bpy.ops.wm.open_mainfile(filepath=blend))
            builds = live.builds
            stale_after_load = live.stale or live.scene is None
            yield from self.idle(1.5)
            self.find_viewport()
            warmed = live.builds > builds and not live.stale and live.scene is not None
            self.check(f"warm-up: after a file load with {tool} active, 1.5 s of idle time "
                       f"{'gathers the pick scene without a click' if wanted else 'gathers nothing'}",
                       stale_after_load and warmed == wanted,
                       f"stale after the load {stale_after_load}, builds {builds} -> {live.builds}, "
                       f"stale now {live.stale}")
        self.find_viewport()
        yield from self.redraw(1)
        builds = live.builds
        blender = self.blender_pick(self.region, self.sphere_px, 0.0)
        yield from self.click(self.sphere_px)
        picked = [o.name for o in bpy.context.selected_objects]
        self.check("warm-up: the click after it gathers nothing and picks what Scene.ray_cast hits",
                   live.builds == builds and blender.obj is not None and picked == [blender.obj.name],
                   f"builds {builds} -> {live.builds}, picked {picked}, Blender "
                   f"{blender.obj.name if blender.obj is not None else None}")

    #: A student's exercise file with one step wrong (y not flipped) and camera_to_world right; the
    #: other steps missing (Pickball's own in their place).
    STUDENT_FILE = (
        "import numpy as np\n\n\n"
        "def camera_ray(x_s, y_s, w, h, n, m11, m22):\n"
        "    start = np.array([n / m11 * (2 * x_s / w - 1), n / m22 * (2 * y_s / h - 1), n])\n"
        "    return start, start / n\n\n\n"
        "def camera_to_world(start_c, direction_c, u, v, n_axis, eye):\n"
        "    m = np.array([[*u, 0.0], [*v, 0.0], [*n_axis, 0.0], [*eye, 1.0]])\n"
        "    return (np.append(start_c, 1.0) @ m)[:3], (np.append(direction_c, 0.0) @ m)[:3]\n")

    def student_file(self):
        """Issue 17: a student's file with one wrong step, loaded, the lecture on: the click picks
        with its steps, the panel names the step, its ray is drawn in its own colour."""
        student = sys.modules[MODULE + ".operators.student"]
        style = palette()
        self.find_viewport()
        yield from self.redraw(1)
        path = os.path.join(bpy.app.tempdir, "pickball_exercise.py")
        with open(path, "w") as f:
            f.write(self.STUDENT_FILE)
        with bpy.context.temp_override(**self.override()):
            loaded = bpy.ops.pickball.student_load(filepath=path)
        st = student.active()
        self.check("student file: Load loads it", loaded == {"FINISHED"} and st is not None and st.path == path,
                   f"{loaded}, steps {st.steps if st else None}")
        wm = bpy.context.window_manager
        # the student's ray goes through the click mirrored about the region's middle row: a click
        # at the mirror of a point on the sphere's upper half (away from the middle row, and from
        # the clicks before: no cycling) picks the sphere there by the student's steps
        up = self.rv3d.view_matrix.inverted().to_3x3() @ Vector((0.0, 1.0, 0.0))
        target = self.to_region(self.sphere.matrix_world.translation + 0.55 * up)
        mirrored = Vector((round(target.x), self.region.height - round(target.y)))
        try:
            wm.pickball_show_lecture = True
            yield from self.click(mirrored)
            yield from self.redraw(3)
            c = st.click
            at = self.to_region(c.hit[2]) if c is not None and c.hit is not None else None
            off = (at - Vector((round(target.x), round(target.y)))).length if at is not None else math.inf
            self.check("student file: the click picks with the student's steps (its ray through the mirrored "
                       "point hits the sphere there), camera_ray the first step that differs",
                       c is not None and c.diverged is not None and c.diverged[0] == "camera_ray"
                       and c.hit is not None and c.hit[0] == "Sphere" and off < 2.0
                       and [o.name for o in bpy.context.selected_objects] == ["Sphere"],
                       f"diverged {c.diverged if c else None}, hit {c.hit[0] if c and c.hit else None} "
                       f"{off:.2f} pixels from the mirrored point, "
                       f"selected {[o.name for o in bpy.context.selected_objects]}")
            lines = [t for t, alert, _ in student.status_lines(st) if alert]
            self.check("student file: the panel names the step that differs",
                       "First step that differs: camera_ray" in lines, f"{lines}")
            # seen from another side (the view orbited about its centre): the student's ray a line
            rv3d = self.rv3d
            saved = rv3d.view_rotation.copy(), rv3d.view_distance
            rv3d.view_rotation = Quaternion((0.0, 0.0, 1.0), math.radians(50)) @ rv3d.view_rotation
            rv3d.view_distance = saved[1] * 1.6
            yield from self.redraw(3)
            shot = "student-ray"
            self.screenshot(shot)
            drawn = lecture_draw_module().drawn.get(overlay_module().where(
                SimpleNamespace(window=self.win, region=self.region)), {"parts": set(), "labels": {}})
            rec = SimpleNamespace(labels=drawn["labels"])
            names = {p for _, p, _ in drawn["parts"]}
            s, _ = c.ray
            ends = {"student": (Vector(s), Vector(c.hit[2]))}
            if c.ref_hit is not None:
                ends["pickball"] = (Vector(c.ref_ray[0]), Vector(c.ref_hit[2]))
            else:
                ends["pickball"] = (Vector(c.ref_ray[0]), Vector(c.ref_ray[0]) + 8.0 * Vector(c.ref_ray[1]))
            seen = {}
            for who, colour in (("student", style.STUDENT), ("pickball", style.RAY)):
                a, b = ends[who]
                pts = self.uncovered(rec, self.region, [self.project(self.region, a.lerp(b, f))
                                                        for f in (0.25, 0.4, 0.55, 0.7, 0.85)])
                seen[who] = (sum((self.colour_at(shot, q, colour, 40) or 0) >= 2 for q in pts), len(pts))
            self.check("student file: its ray drawn in its own colour, beside Pickball's in the ray's",
                       "student ray" in names and seen["student"][1] >= 3
                       and seen["student"][0] >= seen["student"][1] - 1 and seen["pickball"][0] >= 2,
                       f"points of the colour / looked at: {seen}; parts {sorted(names)}")
            # the sidebar open over the viewport (region overlap): every label in the part left
            # visible, none over another
            space = self.area.spaces.active
            sidebar = space.show_region_ui
            space.show_region_ui = True
            try:
                yield from self.redraw(4)
                self.screenshot("student-sidebar")
                draw = lecture_draw_module()
                drawn = draw.drawn.get(overlay_module().where(SimpleNamespace(window=self.win, region=self.region)),
                                       {"labels": {}})
                overlap = bpy.context.preferences.system.use_region_overlap
                x0, y0, x1, y1 = draw.visible_part(self.region, self.area.regions, overlap)
                boxes = [box for *_, box in drawn["labels"].values()]
                inside = [b for b in boxes if x0 - 0.5 <= b[0] and b[2] <= x1 + 0.5 and y0 - 0.5 <= b[1]
                          and b[3] <= y1 + 0.5]
                crossing = [(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:]
                            if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]]
                ui_region = next((r for r in self.area.regions if r.type == "UI"), None)
                self.check("student file: with the sidebar open, every label inside the viewport's visible part, "
                           "none over another",
                           len(boxes) >= 5 and len(inside) == len(boxes) and not crossing
                           and (not overlap or x1 < self.region.width - 50),
                           f"{len(inside)}/{len(boxes)} inside ({x0:.0f}, {x1:.0f}) of {self.region.width}, "
                           f"{len(crossing)} pairs crossing; overlap {overlap}, sidebar "
                           f"{ui_region.width if ui_region else None} wide")
            finally:
                space.show_region_ui = sidebar
            rv3d.view_rotation, rv3d.view_distance = saved
        finally:
            wm.pickball_show_lecture = False
            student.forget()
        yield from self.redraw(1)
        self.check("student file: Clear forgets it", student.active() is None, "")
        yield from self.labels_in_quad_view()

    def labels_in_quad_view(self):
        """The lecture's labels in quad view, zoomed out, five more objects culled, the sidebar open
        (issue 17's "Also, for the class"): in each quadrant every label inside the part no toolbar,
        sidebar or header covers, none over another."""
        draw, ov = lecture_draw_module(), overlay_module()
        wm, space = bpy.context.window_manager, self.area.spaces.active
        extra = []
        for k in range(5):  # off the ray, each culled
            obj = bpy.data.objects.new(f"Culled{k}", self.cube.data)
            obj.location = self.sphere.matrix_world.translation + Vector((2.5 * (k - 2), 6.0, 2.0 + 0.5 * k))
            obj.scale = (0.4, 0.4, 0.4)
            bpy.context.scene.collection.objects.link(obj)
            extra.append(obj)
        sidebar = space.show_region_ui
        space.show_region_ui = True
        with bpy.context.temp_override(**self.override()):
            bpy.ops.screen.region_quadview()
        yield from self.redraw(3)
        regions = self.lecture_regions()
        user = regions[0]
        keep = (self.region, self.rv3d)
        try:
            for r in regions:
                r.data.view_distance *= 2.5  # zoomed out: the labels close together
            yield from self.redraw(2)
            self.region, self.rv3d = user, user.data
            wm.pickball_show_lecture = True
            yield from self.click(Vector([round(v) for v in self.to_region(self.sphere.matrix_world.translation)]))
            yield from self.redraw(3)
            self.screenshot("labels-quad-zoomed-out")
            overlap = bpy.context.preferences.system.use_region_overlap
            seen = []
            for r in regions:
                rec = draw.drawn.get(ov.where(SimpleNamespace(window=self.win, region=r)),
                                     {"labels": {}, "dropped": []})
                x0, y0, x1, y1 = draw.visible_part(r, self.area.regions, overlap)
                boxes = [box for *_, box in rec["labels"].values()]
                outside = [b for b in boxes if not (x0 - 0.5 <= b[0] and b[2] <= x1 + 0.5 and y0 - 0.5 <= b[1]
                                                    and b[3] <= y1 + 0.5)]
                crossing = sum(a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]
                               for i, a in enumerate(boxes) for b in boxes[i + 1:])
                seen.append((len(boxes), len(outside), crossing, len(rec.get("dropped", []))))
            culled = [o["label"] for o in reports_module().last_pick()["objects"] if not o["passed"]]
            self.check("lecture labels: quad view zoomed out, five more objects culled, the sidebar open: in each "
                       "quadrant every label in its visible part, none over another",
                       len(regions) == 4 and len(culled) >= 5 and all(n >= 3 and not out and not cross
                                                                      for n, out, cross, _ in seen),
                       f"(labels, outside, pairs crossing, left out) per quadrant: {seen}; culled {culled}")
        finally:
            wm.pickball_show_lecture = False
            self.region, self.rv3d = keep
            with bpy.context.temp_override(**self.override(region=user)):
                bpy.ops.screen.region_quadview()
            space.show_region_ui = sidebar
            for obj in extra:
                bpy.data.objects.remove(obj)
            yield from self.redraw(2)
            self.find_viewport()

    def two_views_two_windows(self):
        """The 3D viewport split in two (two 3D views side by side), then a second window: a drag in
        one view draws its 2D parts there only and its 3D parts in both views of its window, never in
        the other window."""
        old = set(self.win.screen.areas)
        with bpy.context.temp_override(**self.override()):
            bpy.ops.screen.area_split(direction='VERTICAL', factor=0.5)
        yield from self.redraw(3)
        areas = [a for a in self.win.screen.areas if a.type == 'VIEW_3D']
        new = [a for a in areas if a not in old]
        if len(areas) != 2 or len(new) != 1:
            self.fail(f"split: {len(areas)} 3D views")
        regions = [next(r for r in a.regions if r.type == 'WINDOW') for a in areas]
        mine = next(r for r in regions if r.width > 200 and
                    view3d_utils.location_3d_to_region_2d(r, r.data, self.cube.matrix_world.translation) is not None
                    and 60 < view3d_utils.location_3d_to_region_2d(r, r.data, self.cube.matrix_world.translation).x
                    < r.width - 150)
        area_of = {r.as_pointer(): a for a in areas for r in a.regions}
        for r in regions:  # the other view looks from elsewhere: its pixels are not the first's
            if r != mine:
                r.data.view_rotation = Euler((math.radians(50.0), 0.0, math.radians(-20.0))).to_quaternion()
                r.data.view_distance = 14.0
        yield from self.redraw(2)
        keep_area = self.area
        self.area = area_of[mine.as_pointer()]
        try:
            yield from self.multi_view_drag("two-views", regions, mine)
            # a second window: the same screen's copy; a drag in the first draws nothing in it
            with bpy.context.temp_override(**self.override()):
                bpy.ops.wm.window_new()
            yield from self.redraw(3)
            windows = list(bpy.context.window_manager.windows)
            ov = overlay_module()
            o = Vector([round(v) for v in view3d_utils.location_3d_to_region_2d(
                mine, mine.data, self.cube.matrix_world.translation)])
            keep = (self.region, self.rv3d, self.w, self.h)
            self.region, self.rv3d, self.w, self.h = mine, mine.data, mine.width, mine.height
            d = yield from self.drag("two-windows", o, [o + Vector((30, 20)), o + Vector((70, 40))], shot=1,
                                     release=False)
            for _ in range(2):
                for w in windows:
                    ui.draw_window(w)
                yield
            drawn = {k: {w for w, _ in v} for k, v in ov.drawn.items()}
            self.send('LEFTMOUSE', 'RELEASE')
            yield from self.redraw(2)
            self.region, self.rv3d, self.w, self.h = keep
            self.check("two windows: the drag's ball and axis drawn in its own window only",
                       len(windows) == 2 and d.dragging and drawn.get("ball") == {self.win.as_pointer()}
                       and drawn.get("axis") == {self.win.as_pointer()},
                       f"{len(windows)} windows; ball drawn in windows {drawn.get('ball')}, axis in "
                       f"{drawn.get('axis')} (this one {self.win.as_pointer()})")
            for w in windows:
                if w != self.win:
                    with bpy.context.temp_override(window=w, screen=w.screen):
                        bpy.ops.wm.window_close()
            yield from self.redraw(2)
            yield from self.undo()
        finally:
            self.area = keep_area

    # --- issue #12: the lecture, live in the viewport -----------------------------------------------

    def project(self, region, p):
        """World point p in region's own view (view3d_utils), as window pixels, or None (outside)."""
        r2d = view3d_utils.location_3d_to_region_2d(region, region.data, Vector(p))
        if r2d is None or not (4 < r2d.x < region.width - 4 and 4 < r2d.y < region.height - 4):
            return None
        return (region.x + r2d.x, region.y + r2d.y)

    def blender_pick(self, region, px, clip_start):
        """Blender's own answers for a click at region point px of a perspective region: the eye and
        the unit ray (view3d_utils), the ray's start on the near plane (n = clip_start along the view
        axis), Scene.ray_cast's hit, the loop triangle of its polygon that the ray goes through (world
        corners), and t with hit = start + t·D, D the lecture's direction (camera z = −1: the unit ray
        over its depth along the view axis)."""
        rv3d = region.data
        eye = view3d_utils.region_2d_to_origin_3d(region, rv3d, px)
        v = view3d_utils.region_2d_to_vector_3d(region, rv3d, px)
        forward = -(rv3d.view_matrix.inverted().to_3x3() @ Vector((0.0, 0.0, 1.0)))
        depth = v.dot(forward)
        start = eye + v * (clip_start / depth)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        ok, loc, _, index, ob, _ = bpy.context.scene.ray_cast(depsgraph, eye, v)
        tri = None
        if ok:
            me = ob.evaluated_get(depsgraph).data
            m = ob.matrix_world
            for lt in me.loop_triangles:
                if lt.polygon_index == index:
                    corners = [m @ me.vertices[i].co for i in lt.vertices]
                    if mathutils_geometry.intersect_ray_tri(*corners, v, eye, True) is not None:
                        tri = corners
        return SimpleNamespace(eye=eye, v=v, depth=depth, start=start, hit=loc if ok else None,
                               obj=ob if ok else None, triangle=tri, t=(loc - start).length * depth if ok else None)

    def colour_at(self, name, window_xy, rgb, tol, r=2):
        """How many of the (2r + 1)² pixels around window_xy in screenshot name are rgb (within tol);
        None for a point outside the region (``project`` gave None)."""
        if window_xy is None:
            return None
        return near_colour(self.block(name, window_xy, r), rgb255(rgb), tol)

    def lecture_regions(self):
        """The quadrants, the perspective one (where the clicks go) first."""
        return sorted(self.quad_regions(), key=lambda r: r.data.view_perspective != 'PERSP')

    def lecture_record(self):
        """What each quadrant drew of the lecture: region -> its record (parts, dots, labels), and the
        parts' names alone."""
        drawn, ov = lecture_draw_module().drawn, overlay_module()
        out = {}
        for r in self.lecture_regions():
            rec = drawn.get(ov.where(SimpleNamespace(window=self.win, region=r)),
                            {"parts": set(), "dots": {}, "labels": {}})
            out[r] = SimpleNamespace(**rec, names={p for _, p, _ in rec["parts"]})
        return out

    @staticmethod
    def interior(tri, weights=((0.2, 0.4, 0.4), (0.34, 0.33, 0.33), (0.3, 0.5, 0.2), (0.3, 0.2, 0.5),
                               (0.15, 0.6, 0.25), (0.15, 0.25, 0.6), (0.25, 0.375, 0.375))):
        """Points inside triangle tri (world), away from its first corner (p, where dots sit)."""
        return [sum((w * Vector(c) for w, c in zip(ws, tri, strict=True)), Vector()) for ws in weights]

    def zoom(self, regions, at, distance):
        """Each region's view centred on world point at, from distance (the viewport's clip start
        nearer for a perspective one: what the pick drew stays as it is); returns what to restore."""
        space = self.area.spaces.active
        saved = [(r, r.data.view_location.copy(), r.data.view_distance) for r in regions], space.clip_start
        space.clip_start = min(space.clip_start, distance / 4)
        for r in regions:
            r.data.view_location, r.data.view_distance = at, distance
        return saved

    def unzoom(self, saved):
        views, self.area.spaces.active.clip_start = saved
        for r, location, distance in views:
            r.data.view_location, r.data.view_distance = location, distance

    def uncovered(self, rec, region, points):
        """The window points not under a label's panel (nor within 3 pixels of one) in region's record."""
        boxes = [box for *_, box in rec.labels.values()]
        return [q for q in points if q is not None and not any(
            box[0] - 3 <= q[0] - region.x <= box[2] + 3 and box[1] - 3 <= q[1] - region.y <= box[3] + 3
            for box in boxes)]

    @staticmethod
    def area_px(points):
        """The area (pixels²) of a triangle of window points, 0 if one is missing."""
        if any(q is None for q in points):
            return 0.0
        (ax, ay), (bx, by), (cx, cy) = points
        return abs((bx - ax) * (cy - ay) - (cx - ax) * (by - ay)) / 2

    def ring(self, shot, regions, centre, radius):
        """Per orthographic region, how many of 12 points of the circle of radius around centre (in
        the view's plane) show the passed volume's colour, and how many are in the region and under
        no label nor Adjust Last Operation's panel (both drawn over the volumes: nothing sound to look
        for there; that panel sits in the bottom left quadrant after a click)."""
        rec = self.lecture_record()
        huds = [h for h in self.area.regions if h.type == "HUD" and h.width > 1 and h.height > 1]
        out = []
        for r in regions:
            inv = r.data.view_matrix.inverted().to_3x3()
            right, up = inv @ Vector((1, 0, 0)), inv @ Vector((0, 1, 0))
            pts = self.uncovered(rec[r], r, [self.project(r, centre + radius * (math.cos(a) * right + math.sin(a) * up))
                                             for a in np.radians(np.arange(0, 360, 30) + 15)])
            pts = [q for q in pts if not any(h.x - 3 <= q[0] <= h.x + h.width + 3
                                             and h.y - 3 <= q[1] <= h.y + h.height + 3 for h in huds)]
            out.append((sum((self.colour_at(shot, q, palette().PASS, 40) or 0) >= 2 for q in pts), len(pts)))
        return out

    @staticmethod
    def ring_drawn(rings):
        """``ring``'s counts say the circle is drawn: in each region at least 4 points to look at,
        all but one of them in its colour; at least 18 looked at in all."""
        return all(c >= 4 and n >= c - 1 for n, c in rings) and sum(c for _, c in rings) >= 18

    def tints(self, shot, regions, parts):
        """Per part name (u, v, w), per region: the most pixels of its colour (of 9) at its interior
        points that no label covers; None where the part projects to less than 300 pixels² (seen
        edge on) or labels cover all but two of them: nothing sound to look for."""
        style = palette()
        rec = self.lecture_record()
        seen = {}
        for name, part in parts.items():
            colour = style.tint((style.U_COL, style.V_COL, style.W_COL)["uvw".index(name)])
            for r in regions:
                pts = self.uncovered(rec[r], r, [self.project(r, q) for q in self.interior(part)])
                if self.area_px([self.project(r, q) for q in part]) < 300 or len(pts) < 3:
                    seen.setdefault(name, []).append(None)
                    continue
                seen.setdefault(name, []).append(max(self.colour_at(shot, q, colour, 12, r=1) for q in pts))
        return seen

    def lecture_quad_view(self):
        """The lecture in the viewport (issue #12), in quad view: off it costs nothing; on, a click,
        each of its steps, and a drag, drawn where the lecture and Blender put them; its exits."""
        draw, reports = lecture_draw_module(), reports_module()
        blend = os.path.join(bpy.app.tempdir, "before-lecture.blend")
        with bpy.context.temp_override(window=self.win, area=self.area, region=self.region):
            bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, check_existing=False)
        # from the file as it is now, loaded: the live pick scene starts afresh, whatever the
        # scenarios before left in it (after two_views_two_windows' last undo a click's snapshot
        # was seen to hold a removed object: a report of it fails, with the lecture on or off)
        yield from self.from_timer(lambda: bpy.ops.wm.open_mainfile(filepath=blend))
        yield from ui.ticks(3)
        self.find_viewport()
        yield from self.redraw(2)
        wm, space = bpy.context.window_manager, self.area.spaces.active
        # off: no handler, a click makes no report, nothing is drawn of the lecture
        yield from self.click(self.sphere_px)
        yield from self.redraw(2)
        self.check("lecture off: no draw handler of it, a click makes no report and draws nothing of it",
                   not wm.pickball_show_lecture and draw.handlers() == [] and callable(reports._last["pick"])
                   and draw.drawn == {},
                   f"toggle {wm.pickball_show_lecture}, handlers {draw.handlers()}, report made: "
                   f"{not callable(reports._last['pick'])}")
        keep = (self.region, self.rv3d, self.w, self.h, self.view_matrix, self.cube_px, self.sphere_px)
        clip_before = space.clip_start
        space.clip_start = 2.0  # the near plane 2 from the eye: seen in the other quadrants
        with bpy.context.temp_override(**self.override()):
            bpy.ops.screen.region_quadview()
        yield from self.redraw(3)
        regions = self.lecture_regions()
        user = regions[0]
        if len(regions) != 4 or user.data.view_perspective != 'PERSP':
            self.fail(f"quad view: {len(regions)} regions")
        for r in regions[1:]:
            r.data.view_distance = 16.0  # far enough out to show the eye and the near plane
        self.region, self.rv3d = user, user.data
        self.w, self.h, self.view_matrix = user.width, user.height, user.data.view_matrix.copy()
        self.cube_px = Vector([round(v) for v in self.to_region(self.cube.matrix_world.translation)])
        self.sphere_px = Vector([round(v) for v in self.to_region(self.sphere.matrix_world.translation)])
        try:
            wm.pickball_show_lecture = True
            yield from self.redraw(2)
            self.check("lecture on: its two draw handlers in place, overlay's markers give way",
                       draw.handlers() == ["lecture_2d", "lecture_3d"] and overlay_module()._give_way["on"],
                       f"{draw.handlers()}")
            yield from self.lecture_pick(regions, user)
            yield from self.lecture_steps(regions, user)
            yield from self.lecture_drag(regions, user)
            # off again: both handlers gone, overlay's own markers back
            wm.pickball_show_lecture = False
            yield from self.click(self.sphere_px)
            yield from self.redraw(2)
            self.screenshot("lecture-off")
            ov = overlay_module()
            self.check("lecture off again: no handler of it, overlay's hit point drawn again",
                       draw.handlers() == [] and "hit point" in ov.drawn and draw.drawn == {}, f"{draw.handlers()}")
        finally:
            self.region, self.rv3d, self.w, self.h, self.view_matrix, self.cube_px, self.sphere_px = keep
        yield from self.lecture_exits(blend)
        self.area.spaces.active.clip_start = clip_before

    def lecture_exits(self, blend):
        """The lecture on, then a file load (blend): its draw handlers gone, the toggle off; on
        again, the extension disabled: the handlers gone with it; enabled again, off."""
        draw, wm = lecture_draw_module(), bpy.context.window_manager
        # a file load with it on: the handlers go, the toggle is off
        wm.pickball_show_lecture = True
        yield from self.redraw(1)
        yield from self.from_timer(lambda: bpy.ops.wm.open_mainfile(filepath=blend))
        yield from ui.ticks(3)
        self.find_viewport()
        yield from self.redraw(2)
        wm = bpy.context.window_manager
        self.check("lecture: a file load removes its draw handlers and turns it off",
                   draw.handlers() == [] and not wm.pickball_show_lecture, f"{draw.handlers()}")
        # disabling the extension with it on: the handlers go with it; enabled again, it is off
        wm.pickball_show_lecture = True
        yield from self.redraw(1)
        addon_utils.disable(MODULE, default_set=True)
        yield from self.redraw(1)
        gone = draw.handlers() == [] and not hasattr(bpy.types.WindowManager, "pickball_show_lecture")
        addon_utils.enable(MODULE, default_set=True)
        with bpy.context.temp_override(**self.override()):
            bpy.ops.wm.tool_set_by_id(name=TOOL_ID)  # (the tool went with the extension)
        yield from self.redraw(1)
        self.check("lecture: disabling the extension removes its draw handlers and its toggle; enabled again, off",
                   gone and not bpy.context.window_manager.pickball_show_lecture
                   and lecture_draw_module().handlers() == [],
                   f"gone {gone}, toggle {bpy.context.window_manager.pickball_show_lecture}")

    def lecture_pick(self, regions, user):
        """A click on the sphere in the perspective quadrant, the whole pick drawn in all four."""
        # the click: at the middle of the triangle Blender hits at the sphere's centre (u, v, w near
        # a third each: each part big enough to find)
        middle = sum(self.blender_pick(user, self.sphere_px, 2.0).triangle, Vector()) / 3
        click = Vector([round(v) for v in self.to_region(middle)])
        yield from self.click(click)
        yield from self.redraw(3)
        shot = "lecture-pick"
        self.screenshot(shot)
        rec = self.lecture_record()
        report = reports_module().last_pick()
        b = self.blender_pick(user, click, 2.0)
        self.lecture_b = b
        origin = Vector(report["world_ray"]["origin"])
        self.check("lecture: the report's ray starts where Blender's ray meets the near plane (clip start 2)",
                   (origin - b.start).length < 1e-4 and b.obj == self.sphere and report["hit"]["object"] == "Sphere",
                   f"{tuple(round(c, 5) for c in origin)} vs view3d_utils {tuple(round(c, 5) for c in b.start)}")
        self.check_lecture_pick_drawn(shot, rec, regions, user, b, click)
        yield from self.lecture_pick_sphere(regions, report, b)
        yield from self.lecture_pick_triangle(regions, report, b)

    def check_lecture_pick_drawn(self, shot, rec, regions, user, b, click):
        """In screenshot shot of the pick at region point click (user's), with rec what each quadrant
        drew and b Blender's answers: the ray start, the hit, the ray, the hit's label, the clicked
        pixel's cross, each where Blender puts it."""
        style = palette()
        # the drawn ray start and hit point: at Blender's points in each quadrant's own view
        found = []
        for r in regions:
            row = []
            for part, obj, want in (("ray start", None, b.start), ("hit point", "Sphere", b.hit)):
                at, got = self.project(r, want), rec[r].dots.get((part, obj))
                row.append(min((math.dist((r.x + x, r.y + y), at) for x, y in got), default=None)
                           if got and at else None)
            found.append(row)
        ok = all(row[1] is not None and row[1] < 1.5 for row in found) and \
            sum(row[0] is not None and row[0] < 1.5 for row in found) >= 3
        self.check("lecture: the drawn ray start and hit point are where view3d_utils projects Blender's "
                   "near-plane point and hit, in each quadrant", ok,
                   f"pixels off (start, hit) per quadrant: {[[d and round(d, 2) for d in row] for row in found]}")
        # the ray, in the orthographic quadrants, from the near plane to the hit
        along = []
        for r in regions[1:]:
            pts = self.uncovered(rec[r], r, [self.project(r, b.start.lerp(b.hit, f))
                                             for f in np.linspace(0.05, 0.95, 19)])
            along.append((sum((self.colour_at(shot, q, style.RAY, 40) or 0) >= 3 for q in pts), len(pts)))
        self.check("lecture: the ray drawn from the near plane to the hit in the orthographic quadrants",
                   all(n >= c - 1 and c >= 8 for n, c in along),
                   f"(found, not under a label) of 19 points along it: {along}")
        # labels: the hit's t (Blender's), at the hit's projection, on a panel, in each quadrant
        got = []
        for r in regions:
            text, anchor, at, _ = rec[r].labels.get(("hit label", "Sphere"), ("", None, None, None))
            if not text.startswith("8. hit: Sphere, t = "):
                continue
            want = self.project(r, b.hit)
            off = math.dist((r.x + anchor[0], r.y + anchor[1]), want) if want else math.inf
            paper = self.colour_at(shot, (r.x + at[0] + 30, r.y + at[1] - 1), style.PAPER, 10, r=1)
            got.append((float(text.rsplit("= ", 1)[1]), round(off, 2), paper))
        self.check("lecture: the hit's label says Blender's t, at the hit's projection, on its panel, in all four",
                   len(got) == 4 and all(abs(t - b.t) <= 5e-4 * b.t and off < 1.5 and paper >= 2
                                         for t, off, paper in got),
                   f"t = {b.t:.5f} (Blender's); labels (t, pixels off, panel pixels): {got}")
        action = [r for r in regions if "clicked pixel" in rec[r].names]
        cross = self.colour_at(shot, self.to_window(click + Vector((0, -11))), style.RAY, 30, r=1)
        ov = overlay_module()
        self.check("lecture: the clicked pixel's cross in the clicked quadrant only; overlay's own markers gave way",
                   action == [user] and cross >= 3 and "hit point" not in ov.drawn and "hit triangle" not in ov.drawn,
                   f"cross drawn in {len(action)} quadrant(s), {cross}/9 pixels of it; overlay drew {sorted(ov.drawn)}")

    def lecture_pick_sphere(self, regions, report, b):
        """Close up in the orthographic quadrants: the sphere's volumes (its report's, checked
        against the mesh and Blender's bound_box), and the hit point at Blender's hit b.hit."""
        style = palette()
        # close up: the sphere's volumes (its report's, checked against the mesh and Blender's bound_box)
        obj = next(o for o in report["objects"] if o["label"] == "Sphere")
        centre, radius = self.sphere.matrix_world @ Vector(obj["sphere"]["centre"]), obj["sphere"]["radius"]
        holds = max((v.co - Vector(obj["sphere"]["centre"])).length for v in self.sphere.data.vertices) \
            <= radius * (1 + 1e-6)
        bb = [Vector(c) for c in self.sphere.bound_box]
        box_ok = (Vector(obj["box"]["min"]) - bb[0]).length < 1e-5 and (Vector(obj["box"]["max"]) - bb[6]).length < 1e-5
        saved = self.zoom(regions[1:], centre, 4.0)
        yield from self.redraw(2)
        self.screenshot("lecture-pick-sphere")
        rings = self.ring("lecture-pick-sphere", regions[1:], centre, radius)
        hit_px = [self.colour_at("lecture-pick-sphere", self.project(r, b.hit), style.HIT, 20) for r in regions]
        self.unzoom(saved)
        self.check("lecture: the sphere's bounding sphere (holding every vertex; its box Blender's bound_box) drawn "
                   "as passed at its radius in the orthographic quadrants; the hit point's colour at Blender's hit",
                   holds and box_ok and self.ring_drawn(rings)
                   and all(n is not None and n >= 12 for n in hit_px),
                   f"(found, in view and under no label) of 12 points on each circle {rings}; hit colour {hit_px}/25")

    def lecture_pick_triangle(self, regions, report, b):
        """Closer, in all four: the hit triangle, Blender's, split at the hit into u's, v's and w's
        parts (kept as lecture_parts for lecture_steps)."""
        # closer: the triangle, Blender's, split at the hit into u's, v's and w's parts in all four
        tri = report["triangle"]
        corners = [Vector(tri[k]) for k in ("a_world", "b_world", "c_world")]
        same = b.triangle is not None and all(min((c - t).length for t in b.triangle) < 1e-5 for c in corners)
        p = b.hit
        self.lecture_parts = {"u": (p, corners[1], corners[2]), "v": (p, corners[2], corners[0]),
                              "w": (p, corners[0], corners[1])}
        saved = self.zoom(regions, p, 0.5)
        yield from self.redraw(2)
        self.screenshot("lecture-pick-triangle")
        seen = self.tints("lecture-pick-triangle", regions, self.lecture_parts)
        self.unzoom(saved)
        yield from self.redraw(1)
        looked = [n for ns in seen.values() for n in ns if n is not None]
        self.check("lecture: the hit triangle is Blender's (the loop triangle the ray goes through), its parts "
                   "(p,b,c), (p,c,a), (p,a,b) in u's, v's and w's colours where they project, in all four",
                   same and len(looked) >= 9 and all(n >= 5 for n in looked),
                   f"corners as Blender's: {same}; most pixels of each colour (/9) per quadrant: {seen} (None: "
                   "seen edge on)")

    def lecture_steps(self, regions, user):
        """Each of the eight steps alone (the sidebar's Next button's operator): only its marks."""
        b = self.lecture_b
        report = reports_module().last_pick()
        obj = next(o for o in report["objects"] if o["label"] == "Sphere")
        centre = self.sphere.matrix_world @ Vector(obj["sphere"]["centre"])
        radius = obj["sphere"]["radius"]
        wm = bpy.context.window_manager
        wm.pickball_lecture_step = 0
        for k in range(1, 9):
            with bpy.context.temp_override(**self.override(region=user)):
                bpy.ops.pickball.lecture_step(action='NEXT')
            yield from self.redraw(2)
            self.screenshot(f"lecture-step-{k}")
            rec = self.lecture_record()
            steps = {s for r in regions for s, _, _ in rec[r].parts}
            detail = ""
            ok = steps == {k} and wm.pickball_lecture_step == k
            if k in (6, 7):  # close up: the bounding sphere at step 6 only, u's part at step 7 only
                saved = self.zoom(regions[1:], centre, 4.0)
                yield from self.redraw(2)
                self.screenshot(f"lecture-step-{k}-sphere")
                rings = self.ring(f"lecture-step-{k}-sphere", regions[1:], centre, radius)
                self.unzoom(saved)
                saved = self.zoom(regions, b.hit, 0.5)
                yield from self.redraw(2)
                self.screenshot(f"lecture-step-{k}-triangle")
                u = self.tints(f"lecture-step-{k}-triangle", regions, {"u": self.lecture_parts["u"]})["u"]
                self.unzoom(saved)
                yield from self.redraw(1)
                ring_found = sum(n for n, _ in rings)
                u = [n for n in u if n is not None]
                ok = ok and (self.ring_drawn(rings) if k == 6 else ring_found <= 2) and len(u) >= 3 and \
                    (all(n >= 5 for n in u) if k == 7 else max(u) <= 1)
                detail = f"; close up: bounding-sphere points {rings}, u's colour {u}"
            self.check(f"lecture step {k} ({lecture_module().lecture_marks.PICK_STEPS[k - 1][1]}): only its own "
                       "marks drawn", ok, f"steps drawn {sorted(steps)}{detail}")
        # the near plane (steps 1 to 3 draw it): where the region's corner rays meet the clip start
        wm.pickball_lecture_step = 3
        rv3d = user.data
        forward = -(rv3d.view_matrix.inverted().to_3x3() @ Vector((0.0, 0.0, 1.0)))
        near = []
        for x, y in ((0, 0), (user.width, 0), (user.width, user.height), (0, user.height)):
            v = view3d_utils.region_2d_to_vector_3d(user, rv3d, (x, y))
            near.append(view3d_utils.region_2d_to_origin_3d(user, rv3d, (x, y)) + v * (2.0 / v.dot(forward)))
        saved = self.zoom(regions[1:], sum(near, Vector()) / 4, 3.0)
        yield from self.redraw(2)
        self.screenshot("lecture-near-plane")
        seen = []
        for r in regions[1:]:
            pts = [self.project(r, near[i].lerp(near[(i + 1) % 4], f)) for i in range(4) for f in (0.25, 0.5, 0.75)]
            seen.append((sum((self.colour_at("lecture-near-plane", q, palette().NEAR, 40) or 0) >= 2 for q in pts),
                         sum(q is not None for q in pts)))
        self.unzoom(saved)
        self.check("lecture step 3: the near plane drawn where the region's corner rays (view3d_utils) meet the "
                   "clip start", all(n >= c - 3 for n, c in seen) and sum(c for _, c in seen) >= 24,
                   f"(found, in view) of 12 points per orthographic quadrant: {seen}")
        wm.pickball_lecture_step = 0
        yield from self.redraw(1)

    def lecture_drag(self, regions, user):
        """A drag of the cube in the perspective quadrant: the ball there only, v_i and v_i+1 on the
        hemisphere in the three others, the axis and the angle (the lecture's, predicted here) in all."""
        style = palette()
        o = self.cube_px
        path = [o + Vector(d) for d in ((20, 15), (60, 35), (100, 45), (130, 40))]
        d = yield from self.drag("lecture-drag", o, path, shot=3, release=False)
        shot = "lecture-drag"
        rec = self.lecture_record()
        used = [(x, self.h - y) for x, y in (d.points or [])]  # the operator's points, region (y up)
        axis_w, angle = self.predict(used).to_axis_angle()
        cube = self.cube
        origin = cube.matrix_world.translation.copy()
        size = max([0.25] + [(cube.matrix_world @ Vector(c) - origin).length for c in cube.bound_box])
        to_world = self.view_matrix.to_3x3().transposed()
        on_ball = [origin + size * (to_world @ v) for v in self.ball_vectors(used[-2:])]
        dots = [[self.colour_at(shot, self.project(r, x), style.ARC, 30) for x in on_ball] for r in regions[1:]]
        self.check("lecture drag: v_i and v_i+1 on the hemisphere around the cube in the three other quadrants",
                   all(n is not None and n >= 12 for row in dots for n in row) and "v_i" not in rec[user].names,
                   f"pixels of the arc's colour at them (/25) per quadrant: {dots}")
        mine = self.lifted(shot, "lecture-pick", self.rim_points(user))
        theirs = [self.lifted(shot, "lecture-pick", self.rim_points(r)) for r in regions[1:]]
        ball_in = [r for r in regions if "ball rim" in rec[r].names]
        self.check("lecture drag: the lecture's ball (the ellipse of the 2 x 2 square) in the dragged quadrant only",
                   mine >= 3 and max(theirs) == 0 and ball_in == [user],
                   f"rim {mine}/4 where dragged, {theirs} in the others' own rims; drawn in {len(ball_in)}")
        axis_hits = []
        for r in regions:
            pts = [self.project(r, origin + axis_w * (f * size)) for f in (-0.35, 0.4, 0.9, 1.4)]
            axis_hits.append(sum((self.colour_at(shot, q, style.AXIS, 40) or 0) >= 2 for q in pts))
        angles = [float(rec[r].labels[("angle label", None)][0].split("= ")[1].rstrip("°")) for r in regions
                  if ("angle label", None) in rec[r].labels]
        self.check("lecture drag: the axis through the cube's origin, and the accumulated angle, in all four",
                   all(n >= 2 for n in axis_hits) and len(angles) == 4
                   and all(abs(a - math.degrees(angle)) < 0.06 for a in angles),
                   f"axis colour at {axis_hits} of 4 points per quadrant; angle labels {angles} vs "
                   f"{math.degrees(angle):.3f}° predicted")
        ov = overlay_module()
        self.check("lecture drag: overlay's own ball and axis gave way",
                   "ball" not in ov.drawn and "axis" not in ov.drawn, f"{sorted(ov.drawn)}")
        self.send('LEFTMOUSE', 'RELEASE')
        yield from self.redraw(2)
        self.screenshot("lecture-after-drag")
        rec = self.lecture_record()
        kept = [r for r in regions[1:] if "hemisphere" in rec[r].names]
        self.check("lecture drag: after the release the drag stays drawn until the next pick",
                   len(kept) == 3 and session() is None, f"hemisphere in {len(kept)} quadrants")
        yield from self.click(self.sphere_px)
        yield from self.redraw(2)
        rec = self.lecture_record()
        self.check("lecture: the next pick is drawn again, the drag no longer",
                   all("hit point" in rec[r].names and "hemisphere" not in rec[r].names for r in regions), "")
        yield from self.undo()

driver = Driver()
driver.loop.run(driver.steps(), tick=TICK)
