# SPDX-License-Identifier: GPL-3.0-or-later
"""Clicks in Blender's real UI on scenes C and D of ``scripts/bench.py``: ``pickball.pick`` called
in the 3D viewport's region from a script, beside ``Scene.ray_cast`` through the same pixels and
Blender's own click-select (``view3d.select``) in the same process; then real clicks, sent to the
window as events, with the Pickball tool and with Blender's Tweak tool.  A ``bpy.ops`` call from a
script updates the view layer before and after the operator (Blender's ``bpy/ops.py``) and pushes
no undo step; a click in the viewport runs the tool's operator from the key map, and Blender pushes
its undo step after it.  Not a test; run by

    python3 scripts/bench.py --ui [--only C,D] [--first N] [--clicks N]

which installs the built zip into a throw-away user folder and runs this file in Debian's
Blender (or $BLENDER) under Xvfb (``scripts/xvfb_blender.sh``), as

    blender ... --python scripts/bench_ui.py -- OUT PARTS FIRST CLICKS

For each scene: the first click after a file load, cold (the idle-time warm-up held back; also
``pick_at`` alone, without the view-layer updates of ``bpy.ops``) and after a second of idle time
(as a user's first click comes), against Blender's first ray_cast after a load; then CLICKS clicks
half a second apart, and CLICKS real clicks with each tool, with Blender's Undo Steps preference
as it is and at 0 (medians).  Prints its table and writes OUT/bench_ui.json.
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
    real = {}
    for tool in (TOOL, TWEAK):
        for undo_steps in (bpy.context.preferences.edit.undo_steps, 0):
            loop.log(f"scene {name}: {CLICKS} real clicks with {tool}, undo steps {undo_steps}")
            real[f"{tool}, undo steps {undo_steps}"] = yield from real_clicks(ui.viewport(), pixels, tool, undo_steps)
    results[name] = {
        "rows": rows, "clicks": CLICKS, "first": FIRST,
        "first_click_cold_ms": ui.ms(first["cold"]),
        "first_pick_at_cold_ms": ui.ms(first["cold_work"]), "first_click_after_idle_ms": ui.ms(first["after_idle"]),
        "blender_first_ray_cast_ms": ui.ms(first["blender"]), "click_ms": ui.ms(timed["ours"]),
        "pick_at_ms": ui.ms(timed["work"]),
        "blender_warm_ray_cast_ms": ui.ms(timed["warm"]),
        "blender_view3d_select_ms": ui.ms(timed["select"]), "blender_undo_push_ms": ui.ms(timed["undo_push"]),
        "depsgraph_update_ms": ui.ms(timed["update"]), "viewport_aa": bpy.context.preferences.system.viewport_aa,
        "gathered_during_clicks": live.builds - builds, "same_object_as_ray_cast": agree,
        "real_clicks": {config: ({part: ui.ms(times) for part, times in r.items()
                                  if part not in ("clicks", "timeline", "viewport_draws", "same_object_as_ray_cast")}
                                 | {"viewport_draws": float(np.median(r["viewport_draws"]))} if r["clicks"] else {})
                        | {"clicks": r["clicks"], "same_object_as_ray_cast": r["same_object_as_ray_cast"],
                           "timeline": r["timeline"]} for config, r in real.items()},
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
    first click cold (the idle-time warm-up held back); the same, pick_at alone (without the
    view-layer updates of bpy.ops); the first click after 1 s idle.  Returns their seconds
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
    for _ in range(FIRST):  # the same, pick_at alone (without the view-layer updates of bpy.ops)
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
    """At each pixel, half a second apart: Blender's ray_cast and pickball.pick (from a script:
    view-layer update, operator, view-layer update, no undo step); pick_at at the other pixel, the
    view-layer update that evaluates its selection change, then an undo step (memfile undo, what
    Blender pushes after a click's operator); view3d.select from a script.  Returns their seconds
    by name (warm, ours, work, update, undo_push, select) and how often pickball.pick picked what
    ray_cast hit (in a generator)."""
    pick_at = sys.modules[MODULE + ".operators.pick"].pick_at
    timed = {"warm": [], "ours": [], "work": [], "update": [], "select": [], "undo_push": []}
    agree = 0
    for (x, y), (x2, y2) in zip(pixels.tolist(), other_pixels.tolist(), strict=True):
        took, theirs = ray_cast(where, x, y)
        timed["warm"].append(took)
        took, picked = operator(where, bpy.ops.pickball.pick, x=x, y=y)
        timed["ours"].append(took)
        agree += picked == theirs
        yield from wait(0.5)
        with bpy.context.temp_override(**where):  # the operator's work, the update, the undo step
            t0 = time.perf_counter()
            pick_at(bpy.context, x2, y2)
            timed["work"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            bpy.context.view_layer.update()
            timed["update"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()  # (its own view-layer updates find nothing left to do)
            bpy.ops.ed.undo_push(message="Pickball Pick")
            timed["undo_push"].append(time.perf_counter() - t0)
        yield from wait(0.5)
        with bpy.context.temp_override(**where):
            t0 = time.perf_counter()
            bpy.ops.view3d.select(location=(x, y))
            timed["select"].append(time.perf_counter() - t0)
        yield from wait(0.5)
    return timed, agree


TOOL, TWEAK = "pickball.tool", "builtin.select"


def quiet(timeline, seconds=1.0, limit=30.0):
    """Wait until no viewport draw has ended for that many seconds (at most limit): the draws of
    the last change are done (in a generator).  Python timers do not run during a draw."""
    end = time.monotonic() + limit
    yield
    while time.monotonic() < end:
        last = max((e[2] for e in timeline if e[0].startswith("draw") and e[2] is not None), default=None)
        if last is None or time.perf_counter() - last > seconds:
            return
        yield


def real_clicks(where, pixels, tool, undo_steps):
    """A click as a user makes it, at each pixel where Blender's ray_cast hits an object, with
    ``tool`` active (the Pickball tool, or Blender's Tweak tool) and Blender's Undo Steps
    preference at ``undo_steps`` (0: Blender pushes no undo step): the mouse moved there and the
    viewport left to finish drawing (after a change, Workbench's anti-aliasing draws it once per
    sample, 8 times by default: a click in the middle of that waits for the draw), then a left
    press and release sent to the window (``event_simulate``) at t0.  Blender's event loop then
    handles them (the tool's operator, and the undo step it pushes after an undoable operator run
    from a key map), updates the depsgraph (``depsgraph_update_post``) and draws; the click ends
    at the end of the viewport's first draw (its POST_PIXEL handlers) that finds an object
    selected and active (Blender's click-select takes the nearest object within a few pixels,
    not always the one ray_cast hits: how often the selected one is ray_cast's is counted).  Each
    click's timeline, from t0: every viewport draw (PRE_VIEW to POST_PIXEL), every depsgraph
    update and, with the Pickball tool, its ``pick_at``.  Returns, per click, the seconds in all,
    of the viewport's draws before the last one, of that last draw, of pick_at, from t0 to the
    last depsgraph update before the last draw, how many viewport draws it took, how many clicks
    ended so, and the first click's timeline (in a generator)."""
    win, region = where["window"], where["region"]
    edit = bpy.context.preferences.edit
    steps_before = edit.undo_steps
    with bpy.context.temp_override(**where):
        bpy.ops.wm.tool_set_by_id(name=tool)
    timeline = []
    wanted, selected = [None], [None]
    pick = sys.modules[MODULE + ".operators.pick"]
    pick_at = pick.pick_at

    def timed_pick_at(*args, **kwargs):
        t = time.perf_counter()
        try:
            return pick_at(*args, **kwargs)
        finally:
            timeline.append(("pick_at", t, time.perf_counter()))

    def pre():
        timeline.append(("draw", time.perf_counter(), None))

    def post():
        ob = bpy.context.view_layer.objects.active
        shown = wanted[0] is not None and ob is not None and ob.select_get()
        if shown:
            selected[0] = ob.name
        for k in range(len(timeline) - 1, -1, -1):
            if timeline[k][0] == "draw" and timeline[k][2] is None:
                timeline[k] = ("draw, selected" if shown else "draw", timeline[k][1], time.perf_counter())
                break

    def updated(scene, depsgraph):
        t = time.perf_counter()
        timeline.append(("depsgraph", t, t))

    handlers = [bpy.types.SpaceView3D.draw_handler_add(pre, (), "WINDOW", "PRE_VIEW"),
                bpy.types.SpaceView3D.draw_handler_add(post, (), "WINDOW", "POST_PIXEL")]
    bpy.app.handlers.depsgraph_update_post.append(updated)
    pick.pick_at = timed_pick_at
    mouse = ui.Mouse(win)
    result = {"total": [], "draws_before": [], "last_draw": [], "pick_at": [], "to_depsgraph": [],
              "viewport_draws": [], "clicks": 0, "same_object_as_ray_cast": 0, "timeline": None}
    try:
        edit.undo_steps = undo_steps
        for x, y in pixels.tolist():
            _, hit = ray_cast(where, x, y)
            if hit is None:
                continue
            with bpy.context.temp_override(**where):  # nothing selected before, as for every click
                bpy.ops.object.select_all(action="DESELECT")
            mouse.move(region.x + x, region.y + y)
            yield from quiet(timeline)
            wanted[0], selected[0] = hit, None
            timeline.clear()
            t0 = time.perf_counter()
            mouse.send("LEFTMOUSE", "PRESS")
            mouse.send("LEFTMOUSE", "RELEASE")
            end = time.monotonic() + 10.0
            while time.monotonic() < end and not any(e[0] == "draw, selected" for e in timeline):
                yield
            wanted[0] = None
            shown = [e for e in timeline if e[0] == "draw, selected"]
            if not shown:
                loop.log(f"  {tool}: the click at ({x}, {y}) selected nothing in 10 s")
                continue
            result["same_object_as_ray_cast"] += selected[0] == hit
            last = shown[0]
            draws = [e for e in timeline if e[0].startswith("draw") and e[2] is not None and e[1] <= last[1]]
            result["total"].append(last[2] - t0)
            result["last_draw"].append(last[2] - last[1])
            result["draws_before"].append(sum(e[2] - e[1] for e in draws[:-1]))
            result["pick_at"].append(sum(e[2] - e[1] for e in timeline if e[0] == "pick_at"))
            result["to_depsgraph"].append(max((e[1] for e in timeline if e[0] == "depsgraph" and e[1] <= last[1]),
                                              default=t0) - t0)
            result["viewport_draws"].append(len(draws))
            if result["timeline"] is None:
                result["timeline"] = [[e[0], round((e[1] - t0) * 1e3, 2), round((e[2] - t0) * 1e3, 2)]
                                      for e in timeline if e[2] is not None and e[1] <= last[2]]
            result["clicks"] += 1
    finally:
        pick.pick_at = pick_at
        edit.undo_steps = steps_before
        bpy.app.handlers.depsgraph_update_post.remove(updated)
        for h in handlers:
            bpy.types.SpaceView3D.draw_handler_remove(h, "WINDOW")
        with bpy.context.temp_override(**where):
            bpy.ops.wm.tool_set_by_id(name=TOOL)
    return result


def log_table(name, r):
    """A scene's row r as the table's lines: each of ours against Blender's, and its target."""
    loop.log(f"scene {name}: {r['rows']:,} rows, Blender {bpy.app.version_string}, {CLICKS} clicks, {FIRST} loads")
    for ours_name, ours_v, theirs_name, theirs_v, target in (
            ("first click after a load, cold", r["first_click_cold_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("first click, cold, pick_at alone", r["first_pick_at_cold_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("first click after 1 s idle", r["first_click_after_idle_ms"], "first Scene.ray_cast",
             r["blender_first_ray_cast_ms"], 3.0),
            ("pickball.pick from a script (bpy.ops)", r["click_ms"], "warm Scene.ray_cast",
             r["blender_warm_ray_cast_ms"], 0.5),
            ("click's pick alone (pick_at)", r["pick_at_ms"], "warm Scene.ray_cast",
             r["blender_warm_ray_cast_ms"], 0.5)):
        ratio = ours_v / theirs_v
        loop.log(f"  {ours_name:40s} {ours_v:9.2f} ms   {theirs_name:22s} {theirs_v:8.2f} ms  {ratio:6.2f}×  "
                 f"(target ≤ {target}×: {'met' if ratio <= target else 'SHORT'})")
    loop.log("  (bpy.ops from a script: a view-layer update before and after the operator, no undo step)")
    loop.log("  Blender's own click-select from a script (view3d.select, bpy.ops) "
             f"{r['blender_view3d_select_ms']:.2f} ms; "
             f"after pick_at's selection change, the view-layer update {r['depsgraph_update_ms']:.2f} ms and then "
             f"the undo step (ed.undo_push) {r['blender_undo_push_ms']:.2f} ms; same object as "
             f"ray_cast on "
             f"{r['same_object_as_ray_cast']}/{CLICKS}; the scene gathered {r['gathered_during_clicks']} times during "
             "the clicks")
    loop.log("  real clicks, from the mouse event to the selection drawn (medians, ms): in all; the viewport's "
             "draws before the last; the last draw; pick_at; t0 to the last depsgraph update; viewport draws "
             f"(viewport anti-aliasing: {r['viewport_aa']} samples, Preferences > Viewport > Quality)")
    for config, c in r["real_clicks"].items():
        if not c["clicks"]:
            loop.log(f"  {config:34s} no click selected what ray_cast hit")
            continue
        loop.log(f"  {config:34s} {c['total']:8.2f} ms: draws before {c['draws_before']:7.2f}, last draw "
                 f"{c['last_draw']:7.2f}, pick_at {c['pick_at']:6.2f}, depsgraph at {c['to_depsgraph']:7.2f}; "
                 f"{c['viewport_draws']:.0f} draws ({c['clicks']} clicks, {c['same_object_as_ray_cast']} selecting "
                 "ray_cast's object)")
        loop.log(f"    first click's timeline (ms from t0): {c['timeline']}")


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
