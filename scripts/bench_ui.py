# SPDX-License-Identifier: GPL-3.0-or-later
"""Clicks in Blender's real UI on scenes C and D of ``scripts/bench.py``: ``pickball.pick`` run in
the 3D viewport's region as the tool runs it (the operator, with its undo step), beside
``Scene.ray_cast`` through the same pixels and Blender's own click-select (``view3d.select``) in
the same process.  Not a test; run by

    python3 scripts/bench.py --ui [--only C,D] [--first N] [--clicks N]

which installs the built zip into a throw-away user folder and runs this file in Debian's
Blender (or $BLENDER) under Xvfb (``scripts/xvfb_blender.sh``), as

    blender ... --python scripts/bench_ui.py -- OUT PARTS FIRST CLICKS

For each scene: the first click after a file load, cold (the idle-time warm-up held back; also
``pick_at`` alone, without the undo step Blender adds to the operator) and after a second of
idle time (as a user's first click comes), against Blender's first ray_cast after a load; then
CLICKS clicks half a second apart (medians).  Prints its table and writes OUT/bench_ui.json.
The steps run from a timer (``tests/ui/uiloop.py``).
"""

import json
import os
import runpy
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import bpy
import numpy as np
from bpy_extras import view3d_utils

HERE = Path(__file__).resolve().parent
ui = SimpleNamespace(**runpy.run_path(str(HERE.parent / "tests" / "ui" / "uiloop.py")))
bench = runpy.run_path(str(HERE / "bench.py"))  # the scene builders (its main() does not run)

MODULE = "bl_ext.user_default.pickball"
OUT, PARTS, FIRST, CLICKS = sys.argv[sys.argv.index("--") + 1:][:4]
OUT, PARTS, FIRST, CLICKS = Path(OUT), PARTS.split(","), int(FIRST), int(CLICKS)
loop = ui.Loop("bench_ui", watchdog=1800)
TICK = 0.05


def wait(seconds):
    """Let Blender run its event loop (redraws, depsgraph updates, timers) for that long, at least
    twice (a redraw of 100,000 instances in software GL takes longer than a tick)."""
    end = time.monotonic() + seconds
    yield
    yield
    while time.monotonic() < end:
        yield


def ray_cast(where, x, y):
    """Blender's Scene.ray_cast through region pixel (x, y): (seconds, the object's name or None)."""
    region, rv3d = where["region"], where["area"].spaces.active.region_3d
    origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, (x, y))
    direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, (x, y))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    t0 = time.perf_counter()
    ok, _, _, _, ob, _ = bpy.context.scene.ray_cast(depsgraph, origin, direction)
    return time.perf_counter() - t0, (ob.name if ok else None)


def operator(where, op, **props):
    """Seconds an operator takes, run in the viewport's region, and the active object then."""
    with bpy.context.temp_override(**where):
        t0 = time.perf_counter()
        op("EXEC_DEFAULT", **props)
        took = time.perf_counter() - t0
    selected = [o.name for o in bpy.context.selected_objects]
    return took, selected[0] if len(selected) == 1 else None


def load(blend):
    bpy.ops.wm.open_mainfile(filepath=str(blend))


def scene_steps(name, results):
    """Scene name built and saved; its first clicks after a load; its clicks; its row of
    results[name] (medians), printed as a table."""
    rng = np.random.default_rng({"C": 3, "D": 4}[name])
    blend = yield from build_and_save(name, rng)
    where = ui.viewport()
    frame = ui.camera_frame(where)
    centre = [int((frame[0] + frame[2]) / 2), int((frame[1] + frame[3]) / 2)]
    pixels = ui.frame_pixels(frame, CLICKS, rng)
    first = yield from first_clicks(name, blend, centre)
    live = sys.modules[MODULE + ".addon.blender.live"].LIVE
    builds = live.builds
    where = ui.viewport()
    loop.log(f"scene {name}: {CLICKS} clicks")
    timed, agree = yield from clicks(where, pixels, ui.frame_pixels(frame, CLICKS, rng))
    rows = len(live.scene.table) if live.scene is not None else 0
    results[name] = {
        "rows": rows, "clicks": CLICKS, "first": FIRST,
        "first_click_cold_ms": ui.ms(first["cold"]),
        "first_pick_at_cold_ms": ui.ms(first["cold_work"]), "first_click_after_idle_ms": ui.ms(first["after_idle"]),
        "blender_first_ray_cast_ms": ui.ms(first["blender"]), "click_ms": ui.ms(timed["ours"]),
        "pick_at_ms": ui.ms(timed["work"]),
        "blender_warm_ray_cast_ms": ui.ms(timed["warm"]),
        "blender_view3d_select_ms": ui.ms(timed["select"]), "blender_undo_push_ms": ui.ms(timed["undo_push"]),
        "gathered_during_clicks": live.builds - builds, "same_object_as_ray_cast": agree,
    }
    log_table(name, results[name])


def build_and_save(name, rng):
    """Scene name built in an empty file, the Pickball tool active, the viewport looking through the
    camera, saved as OUT/bench_ui_NAME.blend; returns its path (in a generator)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    yield from wait(0.2)
    where = ui.viewport()
    with bpy.context.temp_override(**where):  # (operators that add objects want a 3D view)
        bench[f"build_scene_{name.lower()}"](bpy, rng, new_file=False)
    yield from wait(0.2)
    where = ui.viewport()
    with bpy.context.temp_override(**where):
        bpy.ops.wm.tool_set_by_id(name="pickball.tool")
    where["area"].spaces.active.region_3d.view_perspective = "CAMERA"
    blend = OUT / f"bench_ui_{name.lower()}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    yield from wait(0.5)
    return blend


def first_clicks(name, blend, centre):
    """FIRST times each, after a load of blend, at the centre pixel: Blender's first ray_cast; the
    first click cold (the idle-time warm-up held back); the same, pick_at alone (without the undo
    step Blender adds to the operator); the first click after 1 s idle.  Returns their seconds
    by name: blender, cold, cold_work, after_idle (in a generator)."""
    warmup = sys.modules[MODULE + ".operators.warmup"]
    pick_at = sys.modules[MODULE + ".operators.pick"].pick_at
    x, y = int(centre[0]), int(centre[1])
    first = {"blender": [], "cold": [], "cold_work": [], "after_idle": []}
    loop.log(f"scene {name}: built and saved; Blender's first ray_casts")
    for _ in range(FIRST):
        load(blend)
        yield from wait(0.3)
        first["blender"].append(ray_cast(ui.viewport(), *centre)[0])
    loop.log(f"scene {name}: first clicks, cold")
    delay = warmup.DELAY
    for _ in range(FIRST):
        warmup.DELAY = 1e9  # held back: the click finds nothing built
        load(blend)
        yield from wait(0.3)
        first["cold"].append(operator(ui.viewport(), bpy.ops.pickball.pick, x=x, y=y)[0])
        warmup.DELAY = delay
    for _ in range(FIRST):  # the same, without the operator's undo step (what Blender adds to it)
        warmup.DELAY = 1e9
        load(blend)
        yield from wait(0.3)
        with bpy.context.temp_override(**ui.viewport()):
            t0 = time.perf_counter()
            pick_at(bpy.context, x, y)
            first["cold_work"].append(time.perf_counter() - t0)
        warmup.DELAY = delay
    loop.log(f"scene {name}: first clicks after idle time")
    for _ in range(FIRST):
        load(blend)
        yield from wait(1.0)
        first["after_idle"].append(operator(ui.viewport(), bpy.ops.pickball.pick, x=x, y=y)[0])
    return first


def clicks(where, pixels, other_pixels):
    """At each pixel, half a second apart: Blender's ray_cast and pickball.pick; pick_at at the
    other pixel, then the undo step Blender adds to the operator; view3d.select.  Returns their
    seconds by name (warm, ours, work, undo_push, select) and how often pickball.pick picked what
    ray_cast hit (in a generator)."""
    pick_at = sys.modules[MODULE + ".operators.pick"].pick_at
    timed = {"warm": [], "ours": [], "work": [], "select": [], "undo_push": []}
    agree = 0
    for (x, y), (x2, y2) in zip(pixels.tolist(), other_pixels.tolist(), strict=True):
        took, theirs = ray_cast(where, x, y)
        timed["warm"].append(took)
        took, picked = operator(where, bpy.ops.pickball.pick, x=x, y=y)
        timed["ours"].append(took)
        agree += picked == theirs
        yield from wait(0.5)
        with bpy.context.temp_override(**where):  # what the operator does, then the undo step Blender adds
            t0 = time.perf_counter()
            pick_at(bpy.context, x2, y2)
            timed["work"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            bpy.ops.ed.undo_push(message="Pickball Pick")
            timed["undo_push"].append(time.perf_counter() - t0)
        yield from wait(0.5)
        with bpy.context.temp_override(**where):
            t0 = time.perf_counter()
            bpy.ops.view3d.select(location=(x, y))
            timed["select"].append(time.perf_counter() - t0)
        yield from wait(0.5)
    return timed, agree


def log_table(name, r):
    """A scene's row r as the table's lines: each of ours against Blender's, and its target."""
    loop.log(f"scene {name}: {r['rows']:,} rows, Blender {bpy.app.version_string}, {CLICKS} clicks, {FIRST} loads")
    for ours_name, ours_v, theirs_name, theirs_v, target in (
            ("first click after a load, cold", r["first_click_cold_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("first click, cold, without the undo step", r["first_pick_at_cold_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("first click after 1 s idle", r["first_click_after_idle_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("click (pickball.pick, its undo step too)", r["click_ms"], "warm Scene.ray_cast",
             r["blender_warm_ray_cast_ms"], 0.5),
            ("click without the undo step (pick_at)", r["pick_at_ms"], "warm Scene.ray_cast",
             r["blender_warm_ray_cast_ms"], 0.5)):
        ratio = ours_v / theirs_v
        loop.log(f"  {ours_name:40s} {ours_v:9.2f} ms   {theirs_name:22s} {theirs_v:8.2f} ms  {ratio:6.2f}×  "
                 f"(target ≤ {target}×: {'met' if ratio <= target else 'SHORT'})")
    loop.log(f"  Blender's own click-select (view3d.select, its undo step too) {r['blender_view3d_select_ms']:.2f} ms; "
             f"the undo step after a click's change alone {r['blender_undo_push_ms']:.2f} ms; same object as "
             f"ray_cast on "
             f"{r['same_object_as_ray_cast']}/{CLICKS}; the scene gathered {r['gathered_during_clicks']} times during "
             "the clicks")


def steps():
    yield from ui.window_open_with(MODULE)
    results = {}
    for name in PARTS:
        yield from scene_steps(name, results)
    tmp = OUT / ".bench_ui.json.tmp"
    tmp.write_text(json.dumps({"blender": bpy.app.version_string, "scenes": results}, indent=1))
    os.replace(tmp, OUT / "bench_ui.json")
    return 0


loop.run(steps(), tick=TICK)
