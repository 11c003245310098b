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
    drag_turns_cube       a drag turns the cube as the lecture's arcball formulas say (computed here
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

All events go through ``window.event_simulate``.  Screenshots of the X screen (xwd) are checked
where the overlays must be (hit point and triangle; the ball's rim, the arc and its end points,
the axis, at the positions the lecture's formulas give) and that the header and the status bar are
as before once a drag ends.  They go to $PICKBALL_TEST_OUT (default /tmp/pickball-ui), with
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
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from types import SimpleNamespace

import addon_utils
import bpy
import numpy as np
from bl_ui.space_toolsystem_toolbar import VIEW3D_PT_tools_active
from bpy_extras import view3d_utils
from mathutils import Euler, Matrix, Quaternion, Vector

ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).with_name("uiloop.py"))))

MODULE = "bl_ext.user_default.pickball"
TOOL_ID = "pickball.tool"
OUT = os.path.abspath(os.environ.get("PICKBALL_TEST_OUT") or "/tmp/pickball-ui")
WATCHDOG_SECONDS = 150
TICK = 0.03
TOL = 1e-4  # predicted vs actual rotation (matrix entries, quaternion components)


# --- the add-on and the objects, as exact values --------------------------------------------------

def rotate_module():
    return sys.modules[MODULE + ".operators.rotate"]


def overlay_module():
    return sys.modules[MODULE + ".operators.overlay"]


def overlay_handlers():
    return overlay_module().handlers()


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


def rgb255(colour):
    return tuple(round(c * 255) for c in colour[:3])


# --- the lecture's arcball, independently of the add-on -------------------------------------------

def ball_vector(x, y_region, w, h):
    """Region point -> the lecture's ball: x' = 2x/w − 1, y' = 1 − 2y/h with y from the top
    (y_top = h − y_region); v = (x', y', √(1 − x'² − y'²)), or normalised onto the rim."""
    y_top = h - y_region
    qx, qy = 2.0 * x / w - 1.0, 1.0 - 2.0 * y_top / h
    r2 = qx * qx + qy * qy
    if r2 > 1.0:
        r = math.sqrt(r2)
        return Vector((qx / r, qy / r, 0.0))
    return Vector((qx, qy, math.sqrt(1.0 - r2)))


def predict(points_region, w, h, view_matrix, constraint_world=None, snap_deg=None):
    """The world rotation the lecture's arcball gives for region points p_0..p_n: per pair
    axis = v_i × v_{i+1}, angle = acos(v_i · v_{i+1}), the axis taken from view space to world
    by the inverse view rotation, composed in order (Q = Q_n ∘ … ∘ Q_1).  constraint_world:
    Shoemake's constrained ball (the v's projected on the plane ⊥ the axis, in view space).
    snap_deg: the total angle rounded to a multiple of it, same axis."""
    to_world = view_matrix.to_3x3().transposed()  # the inverse of the view's rotation
    vs = [ball_vector(x, y, w, h) for x, y in points_region]
    if constraint_world is not None:
        a = (view_matrix.to_3x3() @ Vector(constraint_world)).normalized()
        vs = [(v - v.dot(a) * a).normalized() for v in vs]
    q = Quaternion()
    for v0, v1 in pairwise(vs):
        axis = v0.cross(v1)
        if axis.length < 1e-12:
            continue
        angle = math.acos(max(-1.0, min(1.0, v0.dot(v1))))
        q = Quaternion((to_world @ axis).normalized(), angle) @ q
    if snap_deg:
        axis, angle = q.to_axis_angle()
        step = math.radians(snap_deg)
        q = Quaternion(axis, round(angle / step) * step)
    return q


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

    SCENARIOS = ("enable_extension", "setup_scene", "click_picks_sphere", "drag_turns_cube",
                 "burst_of_moves", "esc_restores", "constraint_x", "ctrl_snaps", "nothing_left_behind",
                 "undo_redo", "drag_from_same_spot")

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
        for name in self.SCENARIOS:
            self.scenario = name
            self.log(f"scenario {name}")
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
        return predict(points_region, self.w, self.h, self.view_matrix, **kw)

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
        v0, v1 = ball_vector(*pts[0], w, h), ball_vector(*pts[-1], w, h)
        if constraint_world is not None:
            a = (self.view_matrix.to_3x3() @ Vector(constraint_world)).normalized()
            v0, v1 = ((v - v.dot(a) * a).normalized() for v in (v0, v1))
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

        def raise_(ex):
            raise ex
        addon_utils.enable(MODULE, default_set=True, handle_error=raise_)
        if not self.check("extension enabled from the installed zip",
                          MODULE in bpy.context.preferences.addons
                          and bpy.utils.resource_path("USER") == os.environ.get("BLENDER_USER_RESOURCES", "?")
                          and os.path.realpath(sys.modules[MODULE].__file__).startswith(
                              os.path.realpath(bpy.utils.user_resource("EXTENSIONS"))),
                          f"{sys.modules.get(MODULE) and sys.modules[MODULE].__file__}"):
            self.fail("the extension is not there: nothing to drive")

    def setup_scene(self):
        """The startup cube, turned and non-uniformly scaled, and a UV sphere beside it, at a fixed
        perspective view of the Layout workspace's one 3D viewport; the Pickball tool active."""
        win, screen = self.win, self.win.screen
        areas = [a for a in screen.areas if a.type == 'VIEW_3D']
        if len(areas) != 1:
            self.fail(f"expected the Layout workspace's one 3D viewport, found {len(areas)}")
        self.area = area = areas[0]
        self.region = region = next(r for r in area.regions if r.type == 'WINDOW')
        space = area.spaces.active
        self.rv3d = rv3d = space.region_3d
        override = dict(window=win, screen=screen, area=area, region=region)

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
        for _ in range(3):
            yield
            with bpy.context.temp_override(**override):
                bpy.ops.wm.redraw_timer(type='DRAW_WIN_SWAP', iterations=1)
        yield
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
                   handlers_after_click == ['pick'] and fill >= 30,
                   f"overlay handlers after the release: {handlers_after_click}; {fill} pixels of the "
                   f"triangle around the hit point")
        self.check("click: the sphere did not turn (a click is no drag)", snapshot(sphere) == sphere_before,
                   "" if snapshot(sphere) == sphere_before else f"{snapshot(sphere)} != {sphere_before}")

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
        header = next(r for r in self.area.regions if r.type == 'HEADER')
        boxes = {"3D viewport header": (header.x, header.y, header.width, header.height),
                 "status bar": (0, 0, self.win.width, max(1, min(a.y for a in self.win.screen.areas) - 1))}
        for label, box in boxes.items():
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

    def drag_from_same_spot(self):
        """A second press at the spot of the last one, with an object behind: it must grab what is
        under the mouse (click-select cycles through what lies behind; a drag is no click)."""
        o, cube = self.cube_px, self.cube
        direction = view3d_utils.region_2d_to_vector_3d(self.region, self.rv3d, o)
        mesh = bpy.data.meshes.new("Backdrop")
        mesh.from_pydata([(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], [], [(0, 1, 2, 3)])
        backdrop = bpy.data.objects.new("Backdrop", mesh)
        bpy.context.scene.collection.objects.link(backdrop)
        backdrop.location = cube.matrix_world.translation + direction.normalized() * 4.0
        backdrop.rotation_mode = 'QUATERNION'
        backdrop.rotation_quaternion = direction.to_track_quat('Z', 'Y')
        yield from ui.ticks(2)
        under, names = self.hit_at(o), [ob.name for ob in bpy.context.view_layer.objects if ob.select_get()]
        before = snapshot(cube), snapshot(backdrop)
        yield from self.drag("again", o, [o + Vector(d) for d in ((30, 5), (60, 10))])
        turned = [ob.name for ob, b in ((cube, before[0]), (backdrop, before[1])) if snapshot(ob) != b]
        self.check("again: a drag from the spot of the previous press turns the object under the mouse",
                   turned == ["Cube"],
                   f"under the mouse {under and under.name} (selected {names}), the Backdrop behind it; "
                   f"turned {turned}")


driver = Driver()
driver.loop.run(driver.steps(), tick=TICK)
