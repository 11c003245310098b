# SPDX-License-Identifier: GPL-3.0-or-later
"""What the lecture in the viewport costs a click (issue #12), in Blender's real UI, on scene A
of ``scripts/bench.py`` (101 objects, 583,680 faces).  Not a test; run by

    python3 scripts/lecture_cost.py [--clicks N] [--out DIR]

which installs the built zip (``dist/pickball-*.zip``; run ``scripts/build.sh`` first) into a
throw-away user folder and runs this file in Debian's Blender (or $BLENDER) under Xvfb
(``scripts/xvfb_blender.sh``), as ``blender ... --python scripts/lecture_cost.py -- OUT CLICKS``.

A click is ``pickball.pick`` in the 3D viewport's region (the tool's press picks the same way),
the report the lecture makes right after it (its timer run at once: ``lecture.flush``) and the
window drawn once after it (``wm.redraw_timer``, DRAW_WIN_SWAP): what a user waits for
between the press and the picture.  Each of CLICKS seeded pixels inside the camera's frame is
clicked with the lecture off and then on; also the window drawn alone, off and on (the cost of a
redraw while orbiting).  In the camera view alone, then in quad view (the lecture drawn in all
four quadrants).  Prints medians and writes OUT/lecture_cost.json.  The steps run from a timer
(``tests/ui/uiloop.py``).
"""

import json
import runpy
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

HERE = Path(__file__).resolve().parent
MODULE = "bl_ext.user_default.pickball"
#: run by a Blender binary (``measure``), not by a plain Python (``launch``; nor by one with bpy as a
#: module: it has no UI)
IN_BLENDER = "bpy" in sys.modules and bool(sys.modules["bpy"].app.binary_path)


def launch():
    """Outside Blender: this file run in Blender's UI with the built zip installed
    (``cli.run_in_ui``), its lines printed as they come."""
    cli = runpy.run_path(str(HERE / "cli.py"))["load"]("lecture_cost.py")
    parser = cli.ArgumentParser(prog="lecture_cost.py", description=__doc__.split("\n")[0])
    parser.add_argument("--clicks", type=int, default=40, help="clicks per case (default %(default)s)")
    parser.add_argument("--out", help="where the results go (default: a new folder under /tmp)")
    try:
        args = parser.parse_args(cli.arguments())
        if not 1 <= args.clicks <= 10000:
            raise cli.UsageError(f"--clicks {args.clicks}: give 1 to 10000")
        cli.newest_zip()
        out = cli.check_folder(args.out, "--out") if args.out else None
    except cli.UsageError as exc:
        cli.fail(str(exc))
    if out is None:
        out = Path(tempfile.mkdtemp(prefix="pickball-lecture-cost-", dir="/tmp")).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for line in cli.run_in_ui(Path(__file__).resolve(), [out, args.clicks], "lecture_cost"):
        if line.startswith("lecture_cost:"):
            print(line.split("] ", 1)[-1], flush=True)


def measure():
    """Inside Blender's UI: the steps, run from uiloop's timer."""
    out, clicks = Path(sys.argv[-2]), int(sys.argv[-1])
    loop = UI.Loop("lecture_cost", watchdog=1600)
    loop.run(steps(loop, out, clicks), tick=0.02)


def steps(loop, out, clicks):
    """Scene A built, the camera view: its clicks; quad view: its clicks; the results written."""
    yield from UI.window_open_with(MODULE)
    where = UI.viewport()
    with bpy.context.temp_override(**where):
        BENCH["build_scene_a"](bpy, np.random.default_rng(1))
    yield from UI.ticks(3)
    where = UI.viewport()
    faces = sum(len(o.data.polygons) for o in bpy.context.scene.objects if o.type == "MESH")
    where["area"].spaces.active.region_3d.view_perspective = "CAMERA"
    with bpy.context.temp_override(**where):
        bpy.ops.view3d.view_center_camera()
    yield from UI.ticks(3)
    UI.draw_window(where["window"])
    pixels = frame_pixels(where, clicks, np.random.default_rng(12))
    loop.log(f"scene A: {len(bpy.context.scene.objects)} objects, {faces:,} faces; Blender "
             f"{bpy.app.version_string}, {clicks} clicks a case, region {where['region'].width} × "
             f"{where['region'].height}")
    results = {"blender": bpy.app.version_string, "faces": faces, "clicks": clicks}
    yield from case(loop, "camera view", where, pixels, results)
    with bpy.context.temp_override(**where):
        bpy.ops.screen.region_quadview()
    yield from UI.ticks(3)
    where = UI.viewport()
    UI.draw_window(where["window"])
    pixels = frame_pixels(where, clicks, np.random.default_rng(13))
    yield from case(loop, "quad view", where, pixels, results)
    out.mkdir(parents=True, exist_ok=True)
    (out / "lecture_cost.json").write_text(json.dumps(results, indent=1))
    loop.log(f"written {out / 'lecture_cost.json'}")


def frame_pixels(where, n, rng):
    """n region pixels inside the camera's frame as the region shows it (2 pixels off its edges)."""
    return UI.frame_pixels(UI.camera_frame(where, margin=2), n, rng).tolist()


def click(where, x, y):
    """Seconds of the click's operator (with the report the lecture makes after it: the timer
    it leaves run at once) and of the window drawn after it."""
    lecture = sys.modules[MODULE + ".operators.lecture"]
    t0 = time.perf_counter()
    with bpy.context.temp_override(**where):
        bpy.ops.pickball.pick("EXEC_DEFAULT", x=x, y=y)
    lecture.flush()
    t1 = time.perf_counter()
    UI.draw_window(where["window"])
    return t1 - t0, time.perf_counter() - t1


def drawn_alone(where):
    """Seconds of the window drawn with nothing changed."""
    t0 = time.perf_counter()
    UI.draw_window(where["window"])
    return time.perf_counter() - t0


def ms(samples):
    return UI.ms(samples, digits=2)


def case(loop, name, where, pixels, results):
    """One case's clicks (warm first), its row of medians into results[name], and its line."""
    yield from warm_up(where, pixels)
    timings = yield from timed_clicks(where, pixels)
    row = case_row(*timings)
    results[name] = row
    loop.log(f"{name}: a click (the operator, then the window drawn) {row['click_off_ms']} ms off, "
             f"{row['click_on_ms']} ms on (medians of {len(pixels)}; 90th percentile {row['click_off_p90_ms']} "
             f"/ {row['click_on_p90_ms']} ms): the operator {row['operator_off_ms']} / {row['operator_on_ms']} "
             f"ms (its report made alone {row['report_ms']} ms), the window drawn after it "
             f"{row['redraw_after_off_ms']} / {row['redraw_after_on_ms']} ms; the window drawn with no change "
             f"{row['redraw_off_ms']} / {row['redraw_on_ms']} ms; the lecture drawn in {row['regions_drawn']} "
             "region(s)")


def warm_up(where, pixels):
    """Three clicks off, then three on: every cache the clicks need built, the shaders made."""
    wm = bpy.context.window_manager
    for on in (False, True):
        wm.pickball_show_lecture = on
        for x, y in pixels[:3]:
            click(where, x, y)
            yield


def timed_clicks(where, pixels):
    """The clicks off, then on (alternating, pixel by pixel: a change in the machine's load falls
    on both alike).  Returns (click times by on, the report made alone, the window drawn alone by
    on, the regions the lecture drew in)."""
    wm = bpy.context.window_manager
    lecture_draw = sys.modules[MODULE + ".operators.lecture_draw"]
    reports = sys.modules[MODULE + ".operators.reports"]
    times = {False: [], True: []}
    report = []
    alone = {False: [], True: []}
    for x, y in pixels:
        for on in (False, True):
            wm.pickball_show_lecture = on
            yield
            times[on].append(click(where, x + 6 * on, y))  # (6 pixels apart: no click cycles)
            if not on:  # the report the lecture makes with each click, made alone
                t0 = time.perf_counter()
                reports.last_pick()
                report.append(time.perf_counter() - t0)
            yield  # (the event loop runs between clicks, as between a user's)
            alone[on].append(drawn_alone(where))
        regions = len(lecture_draw.drawn)
    wm.pickball_show_lecture = False
    return times, report, alone, regions


def case_row(times, report, alone, regions):
    """A case's medians (ms; the clicks' 90th percentile too), off and on."""
    row = {"regions_drawn": regions, "report_ms": ms(report)}
    for on, key in ((False, "off"), (True, "on")):
        total = [a + b for a, b in times[on]]
        row[f"click_{key}_ms"] = ms(total)
        row[f"click_{key}_p90_ms"] = round(float(np.percentile(total, 90)) * 1e3, 2)
        row[f"operator_{key}_ms"] = ms([a for a, _ in times[on]])
        row[f"redraw_after_{key}_ms"] = ms([b for _, b in times[on]])
        row[f"redraw_{key}_ms"] = ms(alone[on])
    return row


if IN_BLENDER:  # what the steps use (uiloop and Blender's modules load only there)
    import bpy
    import numpy as np

    UI = SimpleNamespace(**runpy.run_path(str(HERE.parent / "tests" / "ui" / "uiloop.py")))
    BENCH = runpy.run_path(str(HERE / "bench.py"))  # its scene builders (its main() does not run)

if __name__ == "__main__":
    if IN_BLENDER:
        measure()
    else:
        launch()
