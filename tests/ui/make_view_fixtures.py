"""Record Blender's own screen->ray answers for live 3D viewport regions, for Pickball's tests.

Run with Blender's full UI (it refuses --background: there rv3d.window_matrix is not recomputed):

    scripts/xvfb_blender.sh --python tests/ui/make_view_fixtures.py -- OUT.blend [--screenshot OUT.png]

It builds a small scene (a perspective camera "CamPersp", lens 35, sensor fit AUTO, shift 0.1/-0.05,
and an orthographic camera "CamOrtho" with a shift too), splits the Layout workspace's 3D viewport and
turns the Outliner and Properties editors into 3D viewports, so that the screen holds six VIEW_3D
areas, each in another state (see VIEWS).  Once every region has been redrawn (so its
window/view/perspective matrices are Blender's own), it records for each region Blender's
``bpy_extras.view3d_utils`` answers on a grid of region points (corners and points outside the
region included) and saves:

    OUT.blend   the scene and the screen (the regions' matrices are stored in the file)
    OUT.json    the oracle, schema below (matrices as lists of rows: m[row][col], mathutils order)

    {"schema": 1, "blender_version": "4.3.2", "blend_file": "OUT.blend", "screen": "Layout",
     "window": {"width", "height"},
     "render": {"resolution_x", "resolution_y", "resolution_percentage", "pixel_aspect_x", "pixel_aspect_y"},
     "cameras": {NAME: {"type", "lens", "sensor_fit", "sensor_width", "sensor_height", "shift_x",
                        "shift_y", "ortho_scale", "clip_start", "clip_end", "matrix_world"}},
     "views": [{"name", "area_index", "region_index",      # bpy.data.screens[screen].areas[i].regions[j]
                "area": {"x", "y", "width", "height"}, "region": {"x", "y", "width", "height"},
                "view_perspective", "is_perspective", "is_orthographic_side_view",
                "camera",                                 # camera object name in CAMERA view, else null
                "lens", "clip_start", "clip_end",         # the SpaceView3D's
                "view_location", "view_rotation" (w, x, y, z), "view_distance",
                "view_camera_zoom", "view_camera_offset",
                "window_matrix", "view_matrix", "perspective_matrix",
                "points": [{"coord": [x, y],
                            "origin": region_2d_to_origin_3d(region, rv3d, coord),
                            "origin_clamp": {"0.0"|"1.0"|"-1.0": region_2d_to_origin_3d(..., clamp=c)},
                            "vector": region_2d_to_vector_3d(region, rv3d, coord)}],
                "projections": [{"point": [x, y, z],
                                 "region_2d": location_3d_to_region_2d(region, rv3d, point) or null}]}]}

The steps run from a ``bpy.app.timers`` timer (``tests/ui/uiloop.py``, shared with drive_tool.py).
Exit code 0 on success; on any failure (a Python traceback anywhere, an operator that does not
finish, a matrix that does not match its view's state, a watchdog timeout) it prints
"make_view_fixtures: [t] ERROR: ..." and exits 1 without writing OUT.json.
"""

import json
import math
import os
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import bpy
from bpy_extras import view3d_utils
from mathutils import Euler, Matrix, Vector

ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).with_name("uiloop.py"))))

WATCHDOG_SECONDS = 120
TICK = 0.05

# Any traceback Blender prints through Python (timers, operators, draw code) ends the run.
loop = ui.Loop("make_view_fixtures", watchdog=WATCHDOG_SECONDS)
fail = loop.fail


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    shot = None
    if "--screenshot" in argv:
        i = argv.index("--screenshot")
        if i + 1 >= len(argv):
            fail("--screenshot needs a path")
        shot = os.path.abspath(argv[i + 1])
        del argv[i:i + 2]
    if len(argv) != 1 or not argv[0].endswith(".blend"):
        fail("usage: scripts/xvfb_blender.sh --python tests/ui/make_view_fixtures.py -- OUT.blend"
             " [--screenshot OUT.png]")
    blend = os.path.abspath(argv[0])
    return blend, os.path.splitext(blend)[0] + ".json", shot


OUT_BLEND, OUT_JSON, SCREENSHOT = parse_args()
if bpy.app.background:
    fail("needs Blender's UI (run it with scripts/xvfb_blender.sh, not --background)")
if os.path.exists(OUT_JSON):
    os.remove(OUT_JSON)  # never leave a stale oracle beside a new (or failed) .blend


# --- the scene -----------------------------------------------------------------------------------

def build_scene():
    scene = bpy.context.scene
    cam = scene.objects.get("Camera")
    if cam is None or cam.type != 'CAMERA':
        fail("factory startup has no 'Camera' object")
    cam.name = cam.data.name = "CamPersp"
    cam.data.type = 'PERSP'
    cam.data.lens = 35.0
    cam.data.sensor_fit = 'AUTO'
    cam.data.sensor_width = 36.0
    cam.data.shift_x = 0.1
    cam.data.shift_y = -0.05
    cam.data.clip_start = 0.1
    cam.data.clip_end = 100.0
    cam.location = (7.2, -6.5, 4.9)
    cam.rotation_euler = Euler((math.radians(63.0), 0.0, math.radians(47.0)), 'XYZ')

    data = bpy.data.cameras.new("CamOrtho")
    data.type = 'ORTHO'
    data.ortho_scale = 5.5
    data.sensor_fit = 'AUTO'
    data.shift_x = -0.06
    data.shift_y = 0.03
    data.clip_start = 0.5
    data.clip_end = 40.0
    ortho = bpy.data.objects.new("CamOrtho", data)
    scene.collection.objects.link(ortho)
    ortho.location = (-6.0, -4.0, 5.5)
    ortho.rotation_euler = Euler((math.radians(55.0), math.radians(8.0), math.radians(-56.0)), 'XYZ')

    scene.camera = cam
    bpy.context.view_layer.update()
    return cam, ortho


CAM_PERSP, CAM_ORTHO = build_scene()

# One entry per VIEW_3D area made below.  "where" says which area gets it.
VIEWS = [
    dict(name="persp", where="split_top_left", view_perspective='PERSP', lens=28.0,
         clip_start=0.05, clip_end=500.0, view_location=(0.4, -0.3, 0.2),
         view_rotation=Euler((math.radians(61.0), math.radians(-4.0), math.radians(38.0))),
         view_distance=11.5),
    dict(name="ortho", where="split_bottom_left", view_perspective='ORTHO', lens=50.0,
         clip_start=0.01, clip_end=300.0, view_location=(-0.5, 0.7, 0.1),
         view_rotation=Euler((math.radians(72.0), math.radians(3.0), math.radians(-129.0))),
         view_distance=8.25),
    dict(name="camera_persp", where="split_top_right", view_perspective='CAMERA', camera=CAM_PERSP,
         view_camera_zoom=7.0, view_camera_offset=(0.08, -0.04)),
    dict(name="camera_ortho", where="split_bottom_right", view_perspective='CAMERA', camera=CAM_ORTHO,
         view_camera_zoom=-3.0, view_camera_offset=(-0.05, 0.06)),
    dict(name="camera_persp_portrait", where="was_PROPERTIES", view_perspective='CAMERA',
         camera=CAM_PERSP, view_camera_zoom=12.0, view_camera_offset=(-0.03, 0.02)),
    dict(name="camera_persp_default", where="was_OUTLINER", view_perspective='CAMERA',
         camera=CAM_PERSP, view_camera_zoom=0.0, view_camera_offset=(0.0, 0.0)),
]


# --- helpers -------------------------------------------------------------------------------------

def window_region(area):
    for region in area.regions:
        if region.type == 'WINDOW':
            return region
    fail(f"area {area.type} has no WINDOW region")


def run_op(op, **kw):
    ret = op(**kw)
    if 'FINISHED' not in ret:
        fail(f"{op.idname_py()}({kw}) returned {ret}")


def mat(m):
    return [[float(v) for v in row] for row in m]


def floats(v):
    """A vector as a list of floats (for the JSON)."""
    return [float(x) for x in v]


def close(a, b, tol=1e-4):
    return all(abs(x - y) <= tol * max(1.0, abs(x), abs(y)) for x, y in zip(a, b, strict=True))


def mat_close(a, b, tol=1e-4):
    return all(close(ra, rb, tol) for ra, rb in zip(a, b, strict=True))


# --- the steps: a function a phase (generators where a bare `yield` lets Blender run its event loop)

def steps():
    yield from ui.ticks(4)
    win = bpy.context.window_manager.windows[0]
    # Factory startup opens the splash: send ESC to it (allowed by --enable-event-simulate).
    ui.close_splash(ui.Mouse(win))
    yield from ui.ticks(2)
    where = yield from six_areas(win)
    set_views(where)
    # Redraw every region so the stored matrices are recomputed from that state.
    yield from ui.redraw(win, 3)
    records = yield from record_views(win, where)
    if SCREENSHOT:
        loop.screenshot(SCREENSHOT)
    save(win.screen, where, records)
    write_json(win, records)
    loop.log(f"wrote {OUT_BLEND} and {OUT_JSON} ({len(records)} views)")
    return 0


def six_areas(win):
    """Split the one 3D viewport into four and turn the Outliner and the Properties into 3D
    viewports; returns the six areas by VIEWS' "where" (in a generator)."""
    screen = win.screen
    v3d = [a for a in screen.areas if a.type == 'VIEW_3D']
    if len(v3d) != 1:
        fail(f"expected one VIEW_3D area at startup, found {len(v3d)}")
    where = {}
    for a in screen.areas:
        if a.type in ('OUTLINER', 'PROPERTIES'):
            where["was_" + a.type] = a
    if set(where) != {"was_OUTLINER", "was_PROPERTIES"}:
        fail(f"unexpected startup layout: {[a.type for a in screen.areas]}")
    split(win, v3d[0], 'VERTICAL', 0.55)
    yield
    left, right = sorted((a for a in screen.areas if a.type == 'VIEW_3D'), key=lambda a: a.x)
    split(win, left, 'HORIZONTAL', 0.5)
    split(win, right, 'HORIZONTAL', 0.4)
    yield
    quads = [a for a in screen.areas if a.type == 'VIEW_3D']
    if len(quads) != 4:
        fail(f"expected four VIEW_3D areas after splitting, found {len(quads)}")
    xs = sorted(set(a.x for a in quads))
    for a in quads:
        side = "left" if a.x == xs[0] else "right"
        top = max(b.y for b in quads if (b.x == xs[0]) == (side == "left"))
        where[f"split_{'top' if a.y == top else 'bottom'}_{side}"] = a
    for key in ("was_OUTLINER", "was_PROPERTIES"):
        where[key].type = 'VIEW_3D'
    if len(set(a.as_pointer() for a in where.values())) != 6:
        fail(f"could not tell the six areas apart: {sorted(where)}")
    yield from ui.ticks(3)
    ui.draw_window(win)
    yield
    return where


def split(win, area, direction, factor):
    """area split in two (screen.area_split); returns the new area."""
    screen = win.screen
    before = set(a.as_pointer() for a in screen.areas)
    with bpy.context.temp_override(window=win, screen=screen, area=area, region=window_region(area)):
        run_op(bpy.ops.screen.area_split, direction=direction, factor=factor)
    new = [a for a in screen.areas if a.as_pointer() not in before]
    if len(new) != 1:
        fail(f"area_split made {len(new)} areas")
    return new[0]


def set_views(where):
    """Put each area in its state (VIEWS), to be drawn."""
    for view in VIEWS:
        area = where[view["where"]]
        space = area.spaces.active
        rv3d = space.region_3d
        if rv3d.view_perspective == 'CAMERA':
            rv3d.view_perspective = 'PERSP'
        space.lock_camera = False
        if "camera" in view:
            space.use_local_camera = True
            space.camera = view["camera"]
            rv3d.view_perspective = 'CAMERA'
            rv3d.view_camera_zoom = view["view_camera_zoom"]
            rv3d.view_camera_offset = view["view_camera_offset"]
        else:
            space.use_local_camera = False
            space.lens = view["lens"]
            space.clip_start = view["clip_start"]
            space.clip_end = view["clip_end"]
            rv3d.view_location = view["view_location"]
            rv3d.view_rotation = view["view_rotation"].to_quaternion()
            rv3d.view_distance = view["view_distance"]
            rv3d.view_perspective = view["view_perspective"]
        area.tag_redraw()


def record_views(win, where):
    """Each view's record; a further redraw must not change anything: the matrices were up to
    date (in a generator)."""
    screen = win.screen
    records = [record(screen, where[v["where"]], v) for v in VIEWS]
    ui.draw_window(win)
    yield
    for rec, v in zip(records, VIEWS, strict=True):
        again = record(screen, where[v["where"]], v)
        for key in ("window_matrix", "view_matrix", "perspective_matrix"):
            if not mat_close(rec[key], again[key], 1e-6):
                fail(f"{v['name']}: {key} changed on a second redraw")
    return records


def save(screen, where, records):
    """OUT.blend, saved without a thumbnail (its offscreen draw must not touch the regions'
    matrices), and every region as recorded after it."""
    bpy.context.preferences.filepaths.file_preview_type = 'NONE'
    os.makedirs(os.path.dirname(OUT_BLEND), exist_ok=True)
    run_op(bpy.ops.wm.save_as_mainfile, filepath=OUT_BLEND, check_existing=False)
    for rec, v in zip(records, VIEWS, strict=True):
        after = record(screen, where[v["where"]], v, points=False)
        for key in ("window_matrix", "view_matrix", "perspective_matrix", "region"):
            if after[key] != rec[key]:
                fail(f"{v['name']}: {key} changed while saving")


def write_json(win, records):
    """OUT.json, the oracle (written whole or not at all)."""
    render = bpy.context.scene.render
    doc = {
        "schema": 1,
        "blender_version": bpy.app.version_string,
        "blend_file": os.path.basename(OUT_BLEND),
        "screen": win.screen.name,
        "window": {"width": win.width, "height": win.height},
        "render": {k: getattr(render, k) for k in (
            "resolution_x", "resolution_y", "resolution_percentage", "pixel_aspect_x", "pixel_aspect_y")},
        "cameras": {ob.name: {
            "type": ob.data.type, "lens": ob.data.lens, "sensor_fit": ob.data.sensor_fit,
            "sensor_width": ob.data.sensor_width, "sensor_height": ob.data.sensor_height,
            "shift_x": ob.data.shift_x, "shift_y": ob.data.shift_y, "ortho_scale": ob.data.ortho_scale,
            "clip_start": ob.data.clip_start, "clip_end": ob.data.clip_end,
            "matrix_world": mat(ob.matrix_world)} for ob in (CAM_PERSP, CAM_ORTHO)},
        "views": records,
    }
    tmp = OUT_JSON + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, OUT_JSON)


def grid(width, height):
    xs = [-40.0, 0.0, 0.31 * width, 0.5 * width, float(width), width + 55.5]
    ys = [-25.0, 0.0, 0.27 * height, 0.5 * height, float(height), height + 33.25]
    return [(x, y) for y in ys for x in xs]


PROBE_POINTS = [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (-1.0, 0.5, -1.0), (3.0, -2.0, 0.5), (7.2, -6.5, 4.9)]


def record(screen, area, view, points=True):
    space = area.spaces.active
    rv3d = space.region_3d
    region = window_region(area)
    check(view, space, rv3d, region)
    rec = {
        "name": view["name"],
        "area_index": list(screen.areas).index(area),
        "region_index": list(area.regions).index(region),
        "area": {"x": area.x, "y": area.y, "width": area.width, "height": area.height},
        "region": {"x": region.x, "y": region.y, "width": region.width, "height": region.height},
        "view_perspective": rv3d.view_perspective,
        "is_perspective": rv3d.is_perspective,
        "is_orthographic_side_view": rv3d.is_orthographic_side_view,
        "camera": space.camera.name if rv3d.view_perspective == 'CAMERA' else None,
        "lens": space.lens, "clip_start": space.clip_start, "clip_end": space.clip_end,
        "view_location": floats(rv3d.view_location), "view_rotation": floats(rv3d.view_rotation),
        "view_distance": rv3d.view_distance,
        "view_camera_zoom": rv3d.view_camera_zoom, "view_camera_offset": floats(rv3d.view_camera_offset),
        "window_matrix": mat(rv3d.window_matrix), "view_matrix": mat(rv3d.view_matrix),
        "perspective_matrix": mat(rv3d.perspective_matrix),
    }
    if points:
        rec["points"] = [{
            "coord": [x, y],
            "origin": floats(view3d_utils.region_2d_to_origin_3d(region, rv3d, (x, y))),
            "origin_clamp": {str(c): floats(view3d_utils.region_2d_to_origin_3d(region, rv3d, (x, y), clamp=c))
                             for c in (0.0, 1.0, -1.0)},
            "vector": floats(view3d_utils.region_2d_to_vector_3d(region, rv3d, (x, y))),
        } for x, y in grid(region.width, region.height)]
        rec["projections"] = []
        for p in PROBE_POINTS:
            r2d = view3d_utils.location_3d_to_region_2d(region, rv3d, Vector(p))
            rec["projections"].append({"point": list(p), "region_2d": None if r2d is None else floats(r2d)})
    return rec


def check(view, space, rv3d, region):
    """Fail unless the region's matrices were computed from the state set (i.e. it was redrawn)."""
    name = view["name"]
    if region.width < 100 or region.height < 100:
        fail(f"{name}: region too small: {region.width}x{region.height}")
    if rv3d.view_perspective != view["view_perspective"]:
        fail(f"{name}: view_perspective is {rv3d.view_perspective}")
    wm, vm, pm = rv3d.window_matrix, rv3d.view_matrix, rv3d.perspective_matrix
    if not mat_close(pm, wm @ vm, 1e-4):
        fail(f"{name}: perspective_matrix != window_matrix @ view_matrix")
    if "camera" in view:
        cam = view["camera"]
        if space.camera != cam:
            fail(f"{name}: looks through {space.camera and space.camera.name}, not {cam.name}")
        if not mat_close(vm, cam.matrix_world.normalized().inverted(), 1e-4):
            fail(f"{name}: view_matrix is not the camera's: the region was not redrawn")
        want_persp = cam.data.type == 'PERSP'
    else:
        # (an ORTHO view matrix is centred on view_location: Blender leaves view_distance out of it)
        dist = view["view_distance"] if view["view_perspective"] == 'PERSP' else 0.0
        viewinv = (Matrix.Translation(view["view_location"])
                   @ view["view_rotation"].to_matrix().to_4x4()
                   @ Matrix.Translation((0.0, 0.0, dist)))
        if not mat_close(vm, viewinv.inverted(), 1e-4):
            fail(f"{name}: view_matrix does not match view_location/rotation/distance: not redrawn")
        want_persp = view["view_perspective"] == 'PERSP'
        if want_persp:
            # Viewport lens over the 36 mm default sensor, CAMERA_PARAM_ZOOM_INIT_PERSP = 2, AUTO fit.
            fit = 1.0 if region.width >= region.height else region.height / region.width
            if abs(wm[0][0] - view["lens"] / 36.0 * fit) > 1e-4:
                fail(f"{name}: window_matrix[0][0] = {wm[0][0]} does not match lens {view['lens']}")
    if rv3d.is_perspective != want_persp:
        fail(f"{name}: is_perspective is {rv3d.is_perspective}")
    if want_persp != (abs(wm[3][3]) < 1e-6):
        fail(f"{name}: window_matrix is not {'perspective' if want_persp else 'orthographic'}: {mat(wm)}")


loop.run(steps(), tick=TICK)
