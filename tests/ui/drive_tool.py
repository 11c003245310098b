"""Drive the Pickball tool through Blender's real UI with simulated events (issue #3).

Run by ``tests/test_ui.py`` (``PICKBALL_UI=1``; ``scripts/test.sh`` does it once, its "ui" build):

    BLENDER_USER_RESOURCES=DIR scripts/xvfb_blender.sh --python tests/ui/drive_tool.py

where DIR is a user folder that Pickball's zip was installed into with
``blender --command extension install-file -r user_default -e ZIP``.  Blender runs with
``--factory-startup`` (which ignores that folder's userpref.blend), so this script enables the
installed extension itself, from that folder.

A generator driven by ``bpy.app.timers`` sets up a known scene (the startup cube, turned and
scaled, and a UV sphere) in the Layout workspace's 3D viewport at a fixed perspective view, makes
the Pickball tool active and sends ``window.event_simulate`` events through it: a click that picks
the sphere, a drag that turns the cube (checked against the lecture's arcball formulas, computed
here independently of the add-on), three moves in one event-loop pass, a drag cancelled with Esc
(bit-for-bit restore), a drag constrained to world X, a drag with Ctrl snapping, Ctrl+Z /
Ctrl+Shift+Z, and a drag from the spot of the previous press with an object behind.  Screenshots
of the X screen (xwd) are checked where the overlays must be (hit point and triangle; the ball's
rim, the arc and its end points, the axis, at the positions the lecture's formulas give) and that
the header and the status bar are as before once a drag ends.  They go to $PICKBALL_TEST_OUT
(default /tmp/pickball-ui), with report.json:

    {"ok": bool, "blender_version", "window": [w, h], "region": {...},
     "checks": [{"name", "ok", "detail"}], "screenshots": {name: path}, "seconds"}

Every check prints one line "drive_tool: PASS|FAIL NAME: DETAIL".  Exit status 0 only if every
check passed; 1 on a failed check, a Python exception anywhere (timers, the operator, draw
handlers), or the watchdog.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time
import traceback

import addon_utils
import bpy
import numpy as np
from bpy_extras import view3d_utils
from mathutils import Euler, Matrix, Quaternion, Vector

MODULE = "bl_ext.user_default.pickball"
TOOL_ID = "pickball.tool"
OUT = os.path.abspath(os.environ.get("PICKBALL_TEST_OUT") or "/tmp/pickball-ui")
WATCHDOG_SECONDS = 150
TICK = 0.03
TOL = 1e-4  # predicted vs actual rotation (matrix entries, quaternion components)
T0 = time.monotonic()

checks = []
screenshots = {}


def log(msg):
    print(f"drive_tool: [{time.monotonic() - T0:5.1f}s] {msg}", flush=True)


def _cleanup_tempdir():
    shutil.rmtree(bpy.app.tempdir, ignore_errors=True)  # Blender's own session temp folder


def write_report(ok):
    os.makedirs(OUT, exist_ok=True)
    win = bpy.context.window_manager.windows[0] if bpy.context.window_manager.windows else None
    doc = {"ok": ok, "blender_version": bpy.app.version_string,
           "window": [win.width, win.height] if win else None, "region": STATE.get("region"),
           "checks": checks, "screenshots": screenshots, "seconds": round(time.monotonic() - T0, 2)}
    with open(os.path.join(OUT, "report.json"), "w") as f:
        json.dump(doc, f, indent=1)


def exit_now(code):
    """Leave Blender at once with code: Python's and C's output flushed (os._exit skips both)."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        import ctypes
        ctypes.CDLL(None).fflush(None)
    except Exception:
        pass
    _cleanup_tempdir()
    os._exit(code)


def fatal(msg):
    log(f"ERROR: {msg}")
    try:
        checks.append({"name": "fatal", "ok": False, "detail": msg})
        write_report(False)
    finally:
        exit_now(1)


def check(name, ok, detail=""):
    ok = bool(ok)
    checks.append({"name": name, "ok": ok, "detail": detail})
    log(f"{'PASS' if ok else 'FAIL'} {name}: {detail}")
    return ok


# Any traceback Blender prints through Python (this script's timers, the operator, draw handlers)
# ends the run at once.
_orig_excepthook = sys.excepthook


def _excepthook(tp, value, tb):
    _orig_excepthook(tp, value, tb)
    fatal(f"Python exception: {tp.__name__}: {value}")


sys.excepthook = _excepthook

if bpy.app.background:
    fatal("needs Blender's UI: run it with scripts/xvfb_blender.sh, not --background")

_watchdog = threading.Timer(WATCHDOG_SECONDS, fatal, args=(f"timed out after {WATCHDOG_SECONDS}s",))
_watchdog.daemon = True
_watchdog.start()

STATE = {}


# --- helpers -------------------------------------------------------------------------------------

def window_region(area):
    return next(r for r in area.regions if r.type == 'WINDOW')


def rotate_module():
    return sys.modules[MODULE + ".operators.rotate"]


def overlay_handlers():
    return sys.modules[MODULE + ".operators.overlay"].handlers()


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


def world_rotation(obj):
    return obj.matrix_world.to_quaternion()


def quat_diff(a, b):
    """Largest component difference of two unit quaternions, sign aligned."""
    if a.dot(b) < 0:
        b = -b
    return max(abs(x - y) for x, y in zip(a, b))


def screenshot(name):
    """The whole X screen (Blender's own screen.screenshot reads back black under Xvfb)."""
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, f"{len(screenshots) + 1:02d}-{name}.png")
    r = subprocess.run(["sh", "-c", 'xwd -root -silent | convert xwd:- "$1"', "sh", path],
                       capture_output=True, text=True)
    if r.returncode != 0 or not os.path.exists(path):
        fatal(f"screenshot {path} failed: {r.stderr.strip()}")
    screenshots[name] = path
    log(f"screenshot {path}")
    return path


_images = {}


def image(path):
    """A screenshot as an H × W × 3 uint8 array, row 0 at the top (X's order)."""
    if path not in _images:
        r = subprocess.run(["convert", path, "-depth", "8", "rgb:-"], capture_output=True)
        w, h = STATE["win_w"], STATE["win_h"]
        if r.returncode != 0 or len(r.stdout) != w * h * 3:
            fatal(f"reading {path} failed: {r.stderr.decode(errors='replace').strip()}")
        _images[path] = np.frombuffer(r.stdout, dtype=np.uint8).reshape(h, w, 3).astype(int)
    return _images[path]


def crop(path, box):
    """Box (x, y, w, h) in window coordinates (origin bottom-left, y up) of a screenshot."""
    x, y, w, h = (int(round(v)) for v in box)
    top = STATE["win_h"] - (y + h)
    return image(path)[top:top + h, x:x + w]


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
    for v0, v1 in zip(vs, vs[1:]):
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


def compare_rotation(name, obj, before, q_world, extra=""):
    """obj's world rotation now vs q_world ∘ (its rotation before); location and scale kept."""
    m_before = before["matrix_world"]
    m0 = Matrix(m_before)
    expected3 = q_world.to_matrix() @ m0.to_3x3()
    actual3 = obj.matrix_world.to_3x3()
    dm = max(abs(expected3[i][j] - actual3[i][j]) for i in range(3) for j in range(3))
    dq = quat_diff(world_rotation(obj), q_world @ m0.to_quaternion())
    axis, angle = q_world.to_axis_angle()
    check(f"{name}: rotation = prediction", dm < TOL and dq < TOL,
          f"predicted {math.degrees(angle):.4f}° about world ({axis.x:.4f}, {axis.y:.4f}, {axis.z:.4f});"
          f" max |matrix diff| {dm:.2e}, max |quaternion diff| {dq:.2e} (tolerance {TOL:g}){extra}")
    now = snapshot(obj)
    check(f"{name}: location and scale unchanged (exact)",
          now["location"] == before["location"] and now["scale"] == before["scale"]
          and tuple(r[3] for r in now["matrix_world"]) == tuple(r[3] for r in before["matrix_world"])
          and now["rotation_mode"] == before["rotation_mode"],
          f"location {now['location']}, scale {now['scale']}, mode {now['rotation_mode']}")
    return dm, dq


# --- the steps: one generator, each bare `yield` lets Blender run its event loop once ------------

class Mouse:
    x = y = 0


def steps():
    for _ in range(4):
        yield
    wm = bpy.context.window_manager
    win = wm.windows[0]
    screen = win.screen
    STATE["win_w"], STATE["win_h"] = win.width, win.height

    def send(type, value, **mods):
        """A key or button event at the mouse's position (event_simulate puts every event's
        position into the window's event state: x = y = 0 would move the mouse)."""
        win.event_simulate(type=type, value=value, x=Mouse.x, y=Mouse.y, **mods)

    def move(x, y, **mods):
        Mouse.x, Mouse.y = int(round(x)), int(round(y))
        win.event_simulate(type='MOUSEMOVE', value='NOTHING', x=Mouse.x, y=Mouse.y, **mods)

    def ticks(n=2):
        for _ in range(n):
            yield

    # 1. The splash: as make_view_fixtures.py does.
    move(win.width // 2, win.height // 2)
    send('ESC', 'PRESS')
    send('ESC', 'RELEASE')
    yield from ticks(3)

    # 2. The add-on: installed into the user folder, enabled here (factory startup ignores the
    # folder's preferences).
    def raise_(ex):
        raise ex
    addon_utils.enable(MODULE, default_set=True, handle_error=raise_)
    if not check("extension enabled from the installed zip",
                 MODULE in bpy.context.preferences.addons
                 and bpy.utils.resource_path("USER") == os.environ.get("BLENDER_USER_RESOURCES", "?")
                 and os.path.realpath(sys.modules[MODULE].__file__).startswith(
                     os.path.realpath(bpy.utils.user_resource("EXTENSIONS"))),
                 f"{sys.modules.get(MODULE) and sys.modules[MODULE].__file__}"):
        fatal("the extension is not there: nothing to drive")

    areas = [a for a in screen.areas if a.type == 'VIEW_3D']
    if len(areas) != 1:
        fatal(f"expected the Layout workspace's one 3D viewport, found {len(areas)}")
    area = areas[0]
    region = window_region(area)
    space = area.spaces.active
    rv3d = space.region_3d
    override = dict(window=win, screen=screen, area=area, region=region)

    # The scene: the startup cube, turned and non-uniformly scaled, and a UV sphere beside it.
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
    from bl_ui.space_toolsystem_toolbar import VIEW3D_PT_tools_active

    def walk(items):
        for item in items:
            if getattr(item, "idname", None):
                yield item.idname
            elif isinstance(item, tuple):
                yield from walk(item)
    toolbar = list(walk(VIEW3D_PT_tools_active._tools['OBJECT']))
    check("the Pickball tool is in the toolbar and active",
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
    w, h = region.width, region.height
    STATE["region"] = {"x": region.x, "y": region.y, "width": w, "height": h}
    log(f"window {win.width}x{win.height}, 3D viewport region at ({region.x}, {region.y}) {w}x{h}, "
        f"drag threshold {bpy.context.preferences.inputs.drag_threshold_mouse}px")

    def to_region(p):
        r2d = view3d_utils.location_3d_to_region_2d(region, rv3d, Vector(p))
        if r2d is None:
            fatal(f"{tuple(p)} does not project into the region")
        return r2d

    def to_window(r2d):
        return region.x + r2d[0], region.y + r2d[1]

    def hit_at(r2d):
        """What Blender's own ray cast finds at region point r2d (to check the setup)."""
        origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, r2d)
        direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, r2d)
        hit, _, _, _, ob, _ = bpy.context.scene.ray_cast(bpy.context.evaluated_depsgraph_get(), origin, direction)
        return ob if hit else None

    sphere_px = to_region(sphere.matrix_world.translation)
    cube_px = to_region(cube.matrix_world.translation)
    sphere_px = Vector((round(sphere_px.x), round(sphere_px.y)))
    cube_px = Vector((round(cube_px.x), round(cube_px.y)))
    tools_w = next(r.width for r in area.regions if r.type == 'TOOLS')
    inside = all(tools_w + 40 < p.x < w - 120 and 60 < p.y < h - 120 for p in (sphere_px, cube_px))
    check("setup: sphere and cube project inside the viewport, each under its own pixel",
          inside and hit_at(sphere_px) == sphere and hit_at(cube_px) == cube,
          f"sphere at region {tuple(sphere_px)}, cube at {tuple(cube_px)} (Scene.ray_cast there: "
          f"{getattr(hit_at(sphere_px), 'name', None)}, {getattr(hit_at(cube_px), 'name', None)})")
    view_matrix = rv3d.view_matrix.copy()

    ov = sys.modules[MODULE + ".operators.overlay"]

    def block(name, centre, r=2):
        return crop(screenshots[name], (centre[0] - r, centre[1] - r, 2 * r + 1, 2 * r + 1))

    def pick_marker_pixels(name, centre):
        """(pixels of the hit-point colour in the 5 × 5 block at the hit point, warm pixels of
        the triangle and its edges around it that were not there before the pick)."""
        point = near_colour(block(name, centre), rgb255(ov.HIT_COLOR), 16)
        now, base = block(name, centre, 40), block("before-pick", centre, 40)
        warm = (now[..., 0] - now[..., 2] > 50) & (now[..., 0] >= now[..., 1]) & \
               (np.abs(now - base).max(axis=-1) > 20)
        warm[35:46, 35:46] = False  # the point itself (and Blender's origin dot under it)
        return point, int(warm.sum())

    def check_pick_markers(name, centre):
        point, fill = pick_marker_pixels(name, centre)
        check(f"screenshot {name}: the hit point and the hit triangle are drawn at the click",
              point == 25 and fill >= 30,
              f"{point}/25 pixels of the hit colour {rgb255(ov.HIT_COLOR)} at the click "
              f"{tuple(centre)}, {fill} pixels of the triangle around it")

    def ball_to_window(v):
        """A point on the lecture's ball back to the window: x = (v_x + 1) w / 2, y_top =
        (1 − v_y) h / 2 (the overlay's orthographic projection)."""
        return region.x + (v.x + 1) * w / 2, region.y + h - (1 - v.y) * h / 2

    def check_drag_overlay(name, press, constraint_world, snap_deg=None):
        """Where the lecture says the ball's rim, the arc, its end points and the axis are,
        the screenshot taken mid-drag has their colours."""
        path = STATE[f"{name}_shot_path"]
        thr = bpy.context.preferences.inputs.drag_threshold_mouse
        pts = [press] + [p for k, p in enumerate(path)
                         if any(max(abs(q.x - press.x), abs(q.y - press.y)) >= thr for q in path[:k + 1])]
        found = {}
        # the rim: the ellipse inscribed in the region, at 45°, 135°, 225°, 315°
        rim = 0
        for t in (45, 135, 225, 315):
            c = (region.x + (math.cos(math.radians(t)) + 1) * w / 2,
                 region.y + (math.sin(math.radians(t)) + 1) * h / 2)
            lift = (block(name, c).sum(axis=-1) - block("before-pick", c).sum(axis=-1)).max()
            rim += lift > 150
        found["ball rim (4 points)"] = (rim == 4, f"{rim}/4")
        # the arc: the great circle from v_0 to v_n, at its middle
        v0, v1 = ball_vector(*pts[0], w, h), ball_vector(*pts[-1], w, h)
        if constraint_world is not None:
            a = (view_matrix.to_3x3() @ Vector(constraint_world)).normalized()
            v0, v1 = ((v - v.dot(a) * a).normalized() for v in (v0, v1))
        mid = ball_to_window((v0 + v1).normalized())
        n = near_colour(block(name, mid), rgb255(ov.ARC_COLOR), 40)
        found[f"arc middle {tuple(round(c) for c in mid)}"] = (n >= 3, f"{n}/25")
        ends = [near_colour(block(name, (region.x + p[0], region.y + p[1])), rgb255(ov.ARC_COLOR), 16)
                for p in (pts[0], pts[-1])]
        found["arc end points"] = (ends == [25, 25], f"{ends}/25")
        # the axis through the object's origin, ± its largest dimension
        q = predict(pts, w, h, view_matrix, constraint_world=constraint_world, snap_deg=snap_deg)
        axis_w = q.to_axis_angle()[0]
        origin = cube.matrix_world.translation
        size = max(max(cube.dimensions), 0.5)
        hits = 0
        for f in (-0.8, -0.45, 0.45, 0.8):
            c = to_window(to_region(origin + axis_w * (f * size)))
            hits += near_colour(block(name, c), rgb255(ov.AXIS_COLOR), 40) >= 2
        found["axis (4 points)"] = (hits >= 3, f"{hits}/4")
        check(f"screenshot {name}: the ball, the arc and the axis are drawn where the lecture puts them",
              all(ok for ok, _ in found.values()),
              ", ".join(f"{k}: {v}" for k, (_, v) in found.items()))

    # 3. Click on the sphere: it alone is selected and active.
    sphere_before = snapshot(sphere)
    move(*to_window(sphere_px))
    yield from ticks(2)
    screenshot("before-pick")
    send('LEFTMOUSE', 'PRESS')
    yield from ticks(2)
    s = session()
    check("click: the press picks the sphere and waits for motion (modal)",
          s is not None and s.obj == sphere and not s.dragging,
          f"session on {getattr(s and s.obj, 'name', None)}, dragging {getattr(s, 'dragging', None)},"
          f" overlays {overlay_handlers()}")
    screenshot("pick-pressed")
    click_w = to_window(sphere_px)
    check_pick_markers("pick-pressed", click_w)
    send('LEFTMOUSE', 'RELEASE')
    yield from ticks(2)
    selected = sorted(o.name for o in bpy.context.view_layer.objects if o.select_get())
    active = bpy.context.view_layer.objects.active
    check("click: only the sphere is selected, and it is active",
          selected == ["Sphere"] and active == sphere and session() is None,
          f"selected {selected}, active {active and active.name}, session {session()}")
    STATE["after_pick"] = snapshot(cube)
    handlers_after_click = overlay_handlers()
    screenshot("pick-released")
    _, fill = pick_marker_pixels("pick-released", click_w)
    check("click: the pick markers (hit point, triangle) stay after the release",
          handlers_after_click == ['pick'] and fill >= 30,
          f"overlay handlers after the release: {handlers_after_click}; {fill} pixels of the "
          f"triangle around the hit point")
    check("click: the sphere did not turn (a click is no drag)", snapshot(sphere) == sphere_before,
          "" if snapshot(sphere) == sphere_before else f"{snapshot(sphere)} != {sphere_before}")

    def drag(name, press_px, path, *, keys=None, mods=None, shot=None, release=True):
        """Press at region point press_px, move through region points path (one MOUSEMOVE per
        event-loop pass), keys: {index: [(type, value, mods)]} sent before path[index];
        returns (points the operator used, in screen coordinates, before release)."""
        keys = keys or {}
        mods = mods or {}
        move(*to_window(press_px))
        yield from ticks(1)
        send('LEFTMOUSE', 'PRESS')
        yield from ticks(1)
        s = session()
        if s is None:
            fatal(f"{name}: the press did not start the arcball operator")
        for i, p in enumerate(path):
            for type_, value, kmods in keys.get(i, []):
                send(type_, value, **kmods)
                yield from ticks(1)
            move(*to_window(p), **mods.get(i, {}))
            yield from ticks(1)
            if shot is not None and i == shot:
                yield from ticks(2)
                STATE[f"{name}_handlers"] = overlay_handlers()
                STATE[f"{name}_shot_path"] = list(path[:i + 1])
                screenshot(name)
        s = session()
        points = [tuple(map(float, p)) for p in s.drag.points] if s else None
        STATE[f"{name}_dragging"] = bool(s and s.dragging)
        if release:
            send('LEFTMOUSE', 'RELEASE', **mods.get(len(path) - 1, {}))
            yield from ticks(2)
        return points

    def expect_points(name, press_px, path, used):
        """The operator's drag points: the press, then every move past the threshold, in the
        lecture's screen coordinates (y from the top)."""
        thr = bpy.context.preferences.inputs.drag_threshold_mouse
        want, started = [(press_px.x, h - press_px.y)], False
        for p in path:
            if not started and max(abs(p[0] - press_px.x), abs(p[1] - press_px.y)) < thr:
                continue
            started = True
            if (p[0], h - p[1]) != want[-1]:
                want.append((float(p[0]), float(h - p[1])))
        check(f"{name}: the operator used the press and every move past the {thr}px threshold",
              used == want, f"{len(used or [])} points {used}" + ("" if used == want else f", wanted {want}"))
        return want

    # 4. A drag on the cube (the cube becomes the selection): rotation as the lecture predicts.
    o = cube_px
    path_a = [o + Vector(d) for d in ((1, 2), (2, -1), (40, 25), (95, 48), (150, 36), (185, -18), (205, -70))]
    before = snapshot(cube)
    used = yield from drag("drag", o, path_a, shot=4)
    check("drag: overlays while dragging (arcball circle, arc, axis; the press's pick markers hidden)",
          STATE["drag_handlers"] == ['drag_2d', 'drag_3d'] and STATE["drag_dragging"],
          f"handlers {STATE['drag_handlers']}")
    want = expect_points("drag", o, path_a, used)
    check_drag_overlay("drag", o, None)
    q = predict([(x, h - y) for x, y in want], w, h, view_matrix)
    compare_rotation("drag", cube, before, q, f"; from the operator's own points: "
                     f"{quat_diff(predict([(x, h - y) for x, y in used or []], w, h, view_matrix), q):.1e} apart")
    selected = sorted(ob.name for ob in bpy.context.view_layer.objects if ob.select_get())
    check("drag: the press selected the cube (only it), the drag confirmed, overlays removed",
          selected == ["Cube"] and bpy.context.view_layer.objects.active == cube and session() is None
          and overlay_handlers() == [],
          f"selected {selected}, session {session()}, overlay handlers {overlay_handlers()}")
    STATE["after_a"] = snapshot(cube)
    screenshot("after-drag")

    # Two moves in one pass of the event loop: are both delivered (no INBETWEEN folding)?
    before_burst = snapshot(cube)
    move(*to_window(o))
    yield from ticks(1)
    send('LEFTMOUSE', 'PRESS')
    yield from ticks(1)
    burst = [o + Vector((30, 10)), o + Vector((60, 30)), o + Vector((90, 20))]
    for p in burst:
        move(*to_window(p))  # all three before Blender handles any
    yield from ticks(1)
    s = session()
    used = [tuple(map(float, p)) for p in s.drag.points] if s else None
    send('ESC', 'PRESS')
    yield from ticks(1)
    send('ESC', 'RELEASE')
    yield from ticks(1)
    check("burst: three MOUSEMOVEs sent in one event-loop pass all reach the operator",
          used == [(o.x, h - o.y)] + [(p.x, h - p.y) for p in burst], f"points {used}")
    check("burst: Esc restores", snapshot(cube) == before_burst, "")

    # 6. Esc: everything bit for bit as before the drag.
    before = snapshot(cube)
    path_esc = [o + Vector(d) for d in ((-30, 20), (-80, 60), (-120, 90))]
    yield from drag("esc", o, path_esc, release=False)
    moved = snapshot(cube) != before
    send('ESC', 'PRESS')
    yield from ticks(2)
    send('ESC', 'RELEASE')
    yield from ticks(1)
    after = snapshot(cube)
    check("esc: the cube had turned during the drag", moved, "")
    check("esc: rotation_euler, rotation_quaternion, rotation_axis_angle, matrix_world bit for bit",
          after == before,
          "" if after == before else f"before {before}, after {after}")
    check("esc: operator ended, overlays removed", session() is None and overlay_handlers() == [],
          f"session {session()}, handlers {overlay_handlers()}")
    screenshot("after-esc")

    # 8a. Constraint: X pressed once mid-drag: a rotation about world X only.
    before = snapshot(cube)
    path_x = [o + Vector(d) for d in ((20, 30), (50, 70), (70, 110), (60, 150))]
    used = yield from drag("constraint-x", o, path_x, keys={2: [('X', 'PRESS', {}), ('X', 'RELEASE', {})]}, shot=3)
    want = expect_points("constraint-x", o, path_x, used)
    check_drag_overlay("constraint-x", o, (1.0, 0.0, 0.0))
    dq = world_rotation(cube) @ Matrix(before["matrix_world"]).to_quaternion().inverted()
    axis, angle = dq.to_axis_angle()
    check("constraint-x: the cube turned about world X only",
          abs(abs(axis.x) - 1) < 1e-5 and abs(axis.y) < 1e-5 and abs(axis.z) < 1e-5 and angle > math.radians(5),
          f"turned {math.degrees(angle):.4f}° about ({axis.x:.7f}, {axis.y:.7f}, {axis.z:.7f})")
    q = predict([o] + list(path_x), w, h, view_matrix, constraint_world=(1.0, 0.0, 0.0))
    compare_rotation("constraint-x", cube, before, q)
    STATE["after_b"] = snapshot(cube)

    # 8b. Ctrl held: the total angle is a multiple of 5°.
    before = snapshot(cube)
    path_c = [o + Vector(d) for d in ((-25, -20), (-60, -45), (-100, -50), (-131, -77))]
    ctrl = {'ctrl': True}
    used = yield from drag("snap", o, path_c, keys={1: [('LEFT_CTRL', 'PRESS', ctrl)]},
                           mods={1: ctrl, 2: ctrl, 3: ctrl}, shot=3)
    send('LEFT_CTRL', 'RELEASE')
    yield from ticks(1)
    expect_points("snap", o, path_c, used)
    check_drag_overlay("snap", o, None, snap_deg=5.0)
    dq = world_rotation(cube) @ Matrix(before["matrix_world"]).to_quaternion().inverted()
    axis, angle = dq.to_axis_angle()
    deg = math.degrees(angle)
    unsnapped = predict([o] + list(path_c), w, h, view_matrix).to_axis_angle()[1]
    check("snap: the total angle is a multiple of 5°", abs(deg - 5 * round(deg / 5)) < 1e-3 and deg > 4,
          f"{deg:.5f}° (unsnapped, the drag is {math.degrees(unsnapped):.4f}°)")
    q = predict([o] + list(path_c), w, h, view_matrix, snap_deg=5.0)
    compare_rotation("snap", cube, before, q)
    STATE["after_c"] = snapshot(cube)
    screenshot("after-snap")

    # 9. Nothing left behind after confirm and cancel: overlays; header and status text, as pixels.
    check("end: no overlay handlers, no running session", overlay_handlers() == [] and session() is None,
          f"handlers {overlay_handlers()}")
    header = next(r for r in area.regions if r.type == 'HEADER')
    boxes = {"3D viewport header": (header.x, header.y, header.width, header.height),
             "status bar": (0, 0, win.width, max(1, min(a.y for a in screen.areas) - 1))}
    for label, box in boxes.items():
        base = crop(screenshots["before-pick"], box)
        mid = pixels_differing(base, crop(screenshots["drag"], box))
        ends = {k: pixels_differing(base, crop(screenshots[k], box)) for k in ("after-drag", "after-esc", "after-snap")}
        check(f"end: the {label} shows its own text again after confirm and Esc (pixels as before the drag)",
              mid > 0 and all(n == 0 for n in ends.values()),
              f"box {box}: {mid} pixels differ mid-drag, after: {ends}")

    # 7. Undo (Ctrl+Z over the viewport): one step per drag; redo (Ctrl+Shift+Z).
    def undo(redo=False):
        send('LEFT_CTRL', 'PRESS', ctrl=True)
        if redo:
            send('LEFT_SHIFT', 'PRESS', ctrl=True, shift=True)
        send('Z', 'PRESS', ctrl=True, shift=redo)
        send('Z', 'RELEASE', ctrl=True, shift=redo)
        if redo:
            send('LEFT_SHIFT', 'RELEASE', ctrl=True)
        send('LEFT_CTRL', 'RELEASE')
        yield from ticks(2)

    def rotation_of(snap):
        return {k: snap[k] for k in ("rotation_mode", "rotation_euler", "rotation_quaternion", "matrix_world")}

    for label, want_state in (("undo 1 (the snapped drag)", "after_b"), ("undo 2 (the X drag)", "after_a"),
                              ("undo 3 (the first drag)", "after_pick")):
        yield from undo()
        now = snapshot(bpy.context.scene.objects["Cube"])
        check(f"{label}: the rotation before that drag, bit for bit",
              rotation_of(now) == rotation_of(STATE[want_state]),
              f"rotation_euler {now['rotation_euler']}")
    selected = sorted(ob.name for ob in bpy.context.view_layer.objects if ob.select_get())
    check("undo 3: the selection before the first drag (the sphere)", selected == ["Sphere"], f"{selected}")
    yield from undo(redo=True)
    now = snapshot(bpy.context.scene.objects["Cube"])
    check("redo: the first drag again, bit for bit", rotation_of(now) == rotation_of(STATE["after_a"]),
          f"rotation_euler {now['rotation_euler']}")
    screenshot("after-undo-redo")

    # A second press at the spot of the last one, with an object behind: it must grab what is
    # under the mouse (click-select cycles through what lies behind; a drag is no click).
    cube = bpy.context.scene.objects["Cube"]
    origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, o)
    direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, o)
    mesh = bpy.data.meshes.new("Backdrop")
    mesh.from_pydata([(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], [], [(0, 1, 2, 3)])
    backdrop = bpy.data.objects.new("Backdrop", mesh)
    bpy.context.scene.collection.objects.link(backdrop)
    backdrop.location = cube.matrix_world.translation + direction.normalized() * 4.0
    backdrop.rotation_mode = 'QUATERNION'
    backdrop.rotation_quaternion = direction.to_track_quat('Z', 'Y')
    yield from ticks(2)
    behind = hit_at(o), [ob.name for ob in bpy.context.view_layer.objects if ob.select_get()]
    before = snapshot(cube), snapshot(backdrop)
    yield from drag("again", o, [o + Vector(d) for d in ((30, 5), (60, 10))])
    turned = [ob.name for ob, b in ((cube, before[0]), (backdrop, before[1])) if snapshot(ob) != b]
    check("again: a drag from the spot of the previous press turns the object under the mouse",
          turned == ["Cube"],
          f"under the mouse {behind[0] and behind[0].name} (selected {behind[1]}), the Backdrop behind it; "
          f"turned {turned}")

    ok = all(c["ok"] for c in checks)
    write_report(ok)
    log(f"{sum(c['ok'] for c in checks)}/{len(checks)} checks passed in {time.monotonic() - T0:.1f}s; "
        f"report {os.path.join(OUT, 'report.json')}")
    _watchdog.cancel()
    # Not wm.quit_blender: it would write the undo memory to /tmp/quit.blend (the chroot's /tmp is
    # the host's), and it cannot say that a check failed.
    exit_now(0 if ok else 1)


_steps = steps()


def tick():
    try:
        next(_steps)
    except StopIteration:
        return None
    except BaseException:
        traceback.print_exc()
        fatal("exception while driving the tool")
    return TICK


bpy.app.timers.register(tick, first_interval=0.2)
