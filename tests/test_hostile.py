# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #9: hostile inputs and odd data.  Nothing is lost, a bad input is one clear line and exit
status 2 before any answer, and the answers stay right at the limits of float64 and float32.

The command lines run as a user runs them on each build (``commands``); the numbers at the limits
are checked in the process against exact rational arithmetic (``oracle``), with hypothesis."""

import math
import os
import resource
import runpy
import shutil
import signal
import subprocess
import sys
from fractions import Fraction
from itertools import pairwise

import bpy
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import commands
import oracle

W, H = 320, 180


@pytest.fixture(scope="module")
def scene_blend(tmp_path_factory, pb):
    """A camera looking at a cube and a sphere, rendering 320 × 180."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(location=(-1.2, 0, 0))
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.3, 0, 0))
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, -8.0, 1.0), (math.radians(83), 0.0, 0.0)
    scene = bpy.context.scene
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = W, H, 100
    path = tmp_path_factory.mktemp("hostile") / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def cli_module():
    return runpy.run_path(str(commands.REPO / "scripts" / "cli.py"))["load"]("test_hostile.py")


def pick_script():
    """scripts/pick.py as a module, for its input readers."""
    return script_module("pick.py")


def script_module(script):
    """``scripts/<script>`` as a module (its ``parser()``, its readers), not run."""
    return cli_module().import_path(f"pickball_{script.removesuffix('.py')}_script", commands.REPO / "scripts" / script)


#: Every command line a user runs (lecture_cost.py and bench_ui.py are run by these or by Blender's UI).
SCRIPTS = ("pick.py", "arcball.py", "demo.py", "make_icon.py", "bench.py")
DRAG = ["--object", "Cube", "--drag", "100", "90", "180", "60"]


def leftovers(folder):
    """Temporary files a write may have left (names starting with '.')."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# --- 1. outputs ---------------------------------------------------------------------------------------

def test_pick_map_output_checked_first_and_written_whole(pb, scene_blend, tmp_path):
    """A folder, a missing folder, an unwritable file system: refused before any work, nothing
    written, the folder untouched.  A name without .npz: written under exactly that name, and
    that is the name reported."""
    folder = tmp_path / "taken.npz"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine")
    for target, message in [(folder, "it is a folder"), (tmp_path / "no" / "map.npz", "no folder"),
                            ("/proc/map.npz", "cannot write the pick map")]:
        commands.assert_usage_error(commands.run("pick.py", ["--pick-map", str(target), "--pixel", "1", "1"],
                                                 scene_blend), "pick.py", message)
    assert folder.is_dir() and (folder / "keep.txt").read_text() == "mine" and not (tmp_path / "no").exists()
    target = tmp_path / "map.data"
    code, out, err = commands.run("pick.py", ["--pick-map", str(target), "--resolution", "40", "24"], scene_blend)
    assert code == 0 and "Warning" not in err, err
    (summary,) = commands.lines(out)
    assert summary["pick_map"] == str(target) and target.is_file()
    assert not (tmp_path / "map.data.npz").exists() and leftovers(tmp_path) == []
    m = np.load(target)
    assert m["object"].shape == (24, 40) and int((m["object"] >= 0).sum()) == summary["hits"] > 0


def test_save_never_moves_a_folder_and_keeps_a_version(pb, scene_blend, tmp_path):
    """arcball.py --save onto a folder is refused (the folder is not renamed to .blend1); onto a
    file it replaces it whole and keeps the old one as .blend1, as Blender saves."""
    drag = ["--object", "Cube", "--drag", "100", "90", "180", "60"]
    folder = tmp_path / "X.blend"
    folder.mkdir()
    for target, message in [(folder, "it is a folder"), ("/proc/x.blend", "cannot write"),
                            (tmp_path / "nope" / "x.blend", "no folder")]:
        commands.assert_usage_error(commands.run("arcball.py", drag + ["--save", str(target)], scene_blend),
                                    "arcball.py", message)
    assert folder.is_dir() and not (tmp_path / "X.blend1").exists()
    target = tmp_path / "out.blend"
    target.write_bytes(b"an older file")
    code, out, err = commands.run("arcball.py", drag + ["--save", str(target)], scene_blend)
    assert code == 0 and "Warning" not in err, err
    assert (tmp_path / "out.blend1").read_bytes() == b"an older file"
    assert leftovers(tmp_path) == []
    turned = commands.lines(out)[0]["matrix_world"]
    bpy.ops.wm.open_mainfile(filepath=str(target))
    np.testing.assert_allclose(np.array(bpy.data.objects["Cube"].matrix_world), turned, atol=1e-6)


@pytest.mark.parametrize("script", SCRIPTS)
def test_no_option_takes_an_empty_value(pb, script):
    """Every option of every script that takes a value refuses an empty one (a UsageError: one
    line, exit status 2): an empty name or path never reads as "not given" (``--camera ''`` as
    the scene's camera, ``--save ''`` as no save, ``--out ''`` as the current folder)."""
    module, cli = script_module(script), cli_module()
    options = [a for a in module.parser()._actions if a.option_strings and a.nargs != 0]
    assert options
    for action in options:
        values = [""] * (action.nargs if isinstance(action.nargs, int) else 1)
        with pytest.raises(cli.UsageError):
            module.parser().parse_args([action.option_strings[-1], *values])


def test_empty_values_are_refused_not_ignored(pb, scene_blend, tmp_path):
    """The empty values a user may type, run as a user runs them: one line, exit status 2,
    nothing written (not even into the current folder)."""
    for script, args, blend in [("arcball.py", DRAG + ["--save", ""], scene_blend),
                                ("pick.py", ["--pixel", "1", "1", "--pick-map", ""], scene_blend),
                                ("pick.py", ["--pixel", "1", "1", "--camera", ""], scene_blend),
                                ("pick.py", ["--blend", "", "--pixel", "1", "1"], None),
                                ("demo.py", ["--out", ""], None)]:
        commands.assert_usage_error(commands.run(script, args, blend, cwd=tmp_path), script, "must not be empty")
    assert list(tmp_path.iterdir()) == []


def test_a_trailing_slash_names_a_folder(pb, scene_blend, tmp_path):
    """An output that ends in a slash (or in "." or "..") names a folder: refused, not written as
    a file without it; an input .blend named so is no file either."""
    for script, args, blend, message in [
            ("pick.py", ["--pixel", "1", "1", "--pick-map", f"{tmp_path}/x.npz/"], scene_blend, "names a folder"),
            ("pick.py", ["--pixel", "1", "1", "--pick-map", f"{tmp_path}/new/."], scene_blend, "names a folder"),
            ("arcball.py", DRAG + ["--save", f"{tmp_path}/x.blend/"], scene_blend, "names a folder"),
            ("pick.py", ["--blend", f"{scene_blend}/", "--pixel", "1", "1"], None, "no such .blend file")]:
        commands.assert_usage_error(commands.run(script, args, blend), script, message)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("taken", ["report.md", "demo.blend", "demo.json", "figures/pick.png"])
def test_a_refused_demo_makes_nothing(pb, tmp_path, taken):
    """demo.py with one of its outputs a folder already: refused before anything is made (no
    figures/ folder beside it either)."""
    out = tmp_path / "demo"
    (out / taken).mkdir(parents=True)
    before = sorted(tmp_path.rglob("*"))
    commands.assert_usage_error(commands.run("demo.py", ["--out", str(out)]), "demo.py", "it is a folder")
    assert sorted(tmp_path.rglob("*")) == before


def small_files():
    """For a child process (preexec_fn): no file it writes may pass 1 KiB (RLIMIT_FSIZE: a write
    beyond fails with EFBIG, as on a full disk; SIGXFSZ ignored, as Python does)."""
    resource.setrlimit(resource.RLIMIT_FSIZE, (1024, 1024))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def test_make_icon_bad_options_and_a_failed_write(pb, tmp_path):
    """make_icon.py (plain Python): bad options are one line, exit status 2; a write that fails
    is one line, exit status 1, the icon as it was and nothing left beside it."""
    icon = commands.REPO / "scripts" / "make_icon.py"

    def run(args, **kwargs):
        return commands.run("make_icon.py", args, cmd=[commands.python(), str(icon), *args],
                            env={"PYTHONDONTWRITEBYTECODE": "1"}, **kwargs)
    for args, message in [(["--bogus"], "unrecognized arguments"), (["--out"], "expected one argument"),
                          (["--out", ""], "must not be empty"), (["--out", f"{tmp_path}/icon.dat/"], "names a folder"),
                          (["--out", str(tmp_path / "icon.dat"), "--png", str(tmp_path)], "it is a folder")]:
        commands.assert_usage_error(run(args), "make_icon.py", message)
    assert list(tmp_path.iterdir()) == []
    target = tmp_path / "icon.dat"
    target.write_bytes(b"as it was")
    commands.assert_usage_error(run(["--out", str(target)], preexec_fn=small_files), "make_icon.py",
                                "cannot write", status=1)
    assert target.read_bytes() == b"as it was" and leftovers(tmp_path) == []


def test_bench_checks_its_options_before_any_work(pb, tmp_path):
    """bench.py: an output folder it cannot write into, or nothing to run, is one line and exit
    status 2 before its first line of output (and before building a scene)."""
    taken = tmp_path / "file"
    taken.write_text("mine")
    for args, message in [(["--out", "/proc/bench"], "cannot write into"), (["--out", str(taken)], "is not a folder"),
                          (["--out", str(taken / "sub")], "is not a folder"), (["--only", ",,"], "nothing to run"),
                          (["--only", " , "], "nothing to run"), (["--out", ""], "must not be empty")]:
        commands.assert_usage_error(commands.run("bench.py", ["--only", "map", "--repeat", "1", *args]),
                                    "bench.py", message)
    assert list(tmp_path.iterdir()) == [taken] and taken.read_text() == "mine"


TERMINATED_WRITE = """
import os, runpy, signal
cli = runpy.run_path({cli!r})["load"]("term.py")
with cli.captured_output():
    import bpy  # noqa: F401 (so that Blender's session folder is there to be removed as well)
(target,) = cli.arguments()


def write(tmp):
    with open(tmp, "wb") as f:
        f.write(b"half of it")
        f.flush()
        os.kill(os.getpid(), signal.SIGTERM)
        f.write(b" and the rest")


cli.write_atomic(target, write)
print("written")
"""


def test_a_sigterm_during_a_write_leaves_nothing_behind(pb, tmp_path):
    """SIGTERM in the middle of an output's write (cli.write_atomic, every script's): the process
    still ends by the signal, the target is as it was, and neither the temporary file beside it
    nor Blender's session folder is left."""
    script = tmp_path / "term.py"
    script.write_text(TERMINATED_WRITE.format(cli=str(commands.REPO / "scripts" / "cli.py")))
    out, temp = tmp_path / "out", tmp_path / "temp"
    out.mkdir()
    temp.mkdir()
    target = out / "m.npz"
    target.write_bytes(b"as it was")
    code, stdout, err = commands.run(script, [target], env={"TMPDIR": str(temp)})
    assert code == -signal.SIGTERM and "written" not in stdout, (code, err)
    assert target.read_bytes() == b"as it was" and list(out.iterdir()) == [target]
    assert list(temp.iterdir()) == []


def test_refused_runs_leave_no_blender_temp_folder(pb, scene_blend, tmp_path):
    """A refusal after Blender has started (exit status 2) or a write that fails after the work
    (1) ends the process at once (cli.fail): Blender's session folder, blender_XXXXXX in $TMPDIR,
    is removed all the same, as Blender's own exit does."""
    temp, out = tmp_path / "temp", tmp_path / "out"
    temp.mkdir()
    out.mkdir()
    for script, args, status, message, limits in [
            ("pick.py", ["--camera", "Nope", "--pixel", "1", "1"], 2, "no object named", None),
            ("arcball.py", ["--object", "Nope", "--drag", "1", "2", "3", "4"], 2, "no object named", None),
            ("pick.py", ["--pick-map", out / "m.npz", "--resolution", "64", "36"], 1, "File too large", small_files)]:
        result = commands.run(script, args, scene_blend, env={"TMPDIR": str(temp)}, preexec_fn=limits)
        commands.assert_usage_error(result, script, message, status=status)
        assert list(temp.iterdir()) == [], (script, args)
    assert list(out.iterdir()) == []
    code, _, err = commands.run("pick.py", ["--pixel", "1", "1"], scene_blend, env={"TMPDIR": str(temp)})
    assert code == 0 and list(temp.iterdir()) == [], err


#: Runs a command with a folder made a 16 KiB tmpfs holding one file, "as it was", in a mount
#: namespace of its own (so the mount goes with it), and writes what the folder held after.
FULL_DISK = """
base=$1 folder=$2 keep=$3 report=$4
shift 4
mount --make-rprivate "$base" && mount -t tmpfs -o size=16k tmpfs "$folder" || exit 99
printf 'as it was' > "$folder/$keep"
"$@"
code=$?
{ ls -A "$folder"; cat "$folder/$keep"; } > "$report"
exit $code
"""


def on_a_full_disk(folder, keep, cmd):
    """``cmd`` run with ``folder`` a full disk (``FULL_DISK``): (code, stdout, stderr), and the
    folder's names and ``keep``'s text after.  Skipped where mounts cannot be made (not root)."""
    if not (shutil.which("unshare") and shutil.which("findmnt")):
        pytest.skip("no unshare or findmnt (util-linux)")
    base = subprocess.run(["findmnt", "-n", "-o", "TARGET", "-T", str(folder)], capture_output=True,
                          text=True).stdout.strip()
    report = folder.with_name(folder.name + ".after")
    result = commands.run(None, [], cmd=["unshare", "--mount", "--propagation", "unchanged", "sh", "-c", FULL_DISK,
                                         "sh", base, str(folder), keep, str(report), *cmd])
    if result[0] == 99 or result[2].startswith("unshare:"):
        pytest.skip(f"cannot mount a tmpfs here: {result[2].strip()}")
    return result, report.read_text().splitlines()


@pytest.mark.parametrize("script, keep, args", [
    ("arcball.py", "x.blend", DRAG + ["--save"]),
    ("pick.py", "m.npz", ["--resolution", "200", "200", "--pick-map"])])
def test_a_full_disk_is_named(pb, scene_blend, tmp_path, script, keep, args):
    """An output that does not fit on its disk: one line saying so (not Blender's "No such file
    or directory", which its errno says after a failed save), exit status 1, the old file as it
    was and nothing beside it."""
    folder = tmp_path / "full"
    folder.mkdir()
    result, after = on_a_full_disk(folder, keep, commands.command(script, [*args, folder / keep], scene_blend))
    commands.assert_usage_error(result, script, "No space left on device", status=1)
    assert after == [keep, "as it was"]


# --- 2. numbers at the edges ----------------------------------------------------------------------------

def test_every_ray_checked_before_the_first_answer(pb, scene_blend):
    """A pixel whose ray does not fit in float64, after good ones: no answer at all, one line."""
    result = commands.run("pick.py", ["--pixel", "160", "90", "--pixel", "1e308", "540"], scene_blend)
    commands.assert_usage_error(result, "pick.py", "--pixel 1e+308 540: too far outside")


def test_negative_numbers_in_scientific_notation(pb, scene_blend):
    """"-1e2" is a number, not an option: the same answer as "-100"."""
    answers = []
    for x in ("-1e2", "-100", "-1.0E+02"):
        code, out, err = commands.run("pick.py", ["--ray", "-2", "-9", x, "0.1", "1", "1"], scene_blend)
        assert code == 0, err
        (answer,) = commands.lines(out)
        answers.append({k: v for k, v in answer.items() if k != "ray"})
    assert answers[0] == answers[1] == answers[2]
    commands.assert_usage_error(commands.run("pick.py", ["--pixel", "-inf", "2"], scene_blend),
                                "pick.py", "not a finite number")


def camera_case(path, change):
    """The scene with its camera changed by ``change(camera_object)``, saved at ``path``."""
    bpy.ops.wm.open_mainfile(filepath=str(path.parent / "scene.blend"))
    change(bpy.data.objects["Camera"])
    out = path
    bpy.ops.wm.save_as_mainfile(filepath=str(out))
    return out


@pytest.mark.parametrize("name, change, message", [
    ("clip", lambda c: setattr(c.data, "clip_end", c.data.clip_start), "clip end"),
    ("scale", lambda c: setattr(c, "scale", (0.0, 0.0, 0.0)), "scale is zero"),
    ("ortho", lambda c: (setattr(c.data, "type", "ORTHO"), setattr(c.data, "clip_end", c.data.clip_start)),
     "clip end"),
])
def test_cameras_without_a_view(pb, scene_blend, tmp_path, name, change, message):
    (tmp_path / "scene.blend").write_bytes(scene_blend.read_bytes())
    blend = camera_case(tmp_path / f"{name}.blend", change)
    commands.assert_usage_error(commands.run("pick.py", ["--pixel", "10", "10"], blend), "pick.py", message)
    commands.assert_usage_error(commands.run("arcball.py", ["--object", "Cube", "--drag", "1", "2", "3", "4"],
                                             blend), "arcball.py", message)


def test_the_scenes_own_render_size_is_held_to_the_limit(pb, scene_blend, tmp_path):
    """65536 pixels a side is the limit whatever gives the size: a scene rendering 65536 × 4 at
    200 % (131072 × 8) is refused without --resolution, by pick.py and arcball.py alike."""
    bpy.ops.wm.open_mainfile(filepath=str(scene_blend))
    r = bpy.context.scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 65536, 4, 200
    wide = tmp_path / "wide.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(wide))
    target = tmp_path / "map.npz"
    commands.assert_usage_error(commands.run("pick.py", ["--pick-map", target], wide), "pick.py", "131072 × 8")
    commands.assert_usage_error(commands.run("arcball.py", ["--object", "Cube", "--drag", "1", "2", "3", "4"], wide),
                                "arcball.py", "passes 65536 pixels a side")
    assert not target.exists()
    code, out, err = commands.run("pick.py", ["--pick-map", target, "--resolution", "64", "4"], wide)
    assert code == 0 and commands.lines(out)[0]["width"] == 64, err


def test_error_lines_stay_one_line(pb, scene_blend, tmp_path):
    """A path with a line break in it is still one line of error."""
    bad = tmp_path / "two\nlines.txt"
    commands.assert_usage_error(commands.run("pick.py", ["--pixels-file", str(bad)], scene_blend),
                                "pick.py", "two\\nlines.txt")


def test_drags_to_the_edge_of_float64(pb, scene_blend):
    """Drag points past 1e155 (where x² overflows) and at 1e308: strict JSON, finite, and the
    turn the lecture gives: a point that far out lies on the ball's rim in its own direction."""
    w, h = W, H
    for far in ("1e155", "1e200", "1e308", "-1.7976931348623157e308"):
        points = [(100.0, 90.0), (float(far), float(far) / 3.0)]
        code, out, err = commands.run("arcball.py", ["--object", "Cube", "--drag", "100", "90", far,
                                                     str(float(far) / 3.0)], scene_blend)
        assert code == 0 and "Warning" not in err, err
        (result,) = commands.lines(out)
        (step,) = result["steps"]
        v0, v1 = (oracle.slide_vector_exact(x, y, w, h) for x, y in points)
        assert step["angle"] == pytest.approx(oracle.angle_between(v0, v1), abs=1e-9), far
        axis = np.cross(v0, v1)
        np.testing.assert_allclose(step["axis_camera"], axis / np.linalg.norm(axis), atol=1e-9)


@settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(allow_nan=False, allow_infinity=False),
                          st.floats(allow_nan=False, allow_infinity=False)), min_size=2, max_size=5),
       st.sampled_from(["lecture", "shoemake"]))
def test_property_any_finite_drag_turns_by_a_finite_rotation(pb, points, ball):
    """Any finite screen points: every step's axis and angle finite, the object's rotation a unit
    quaternion; for the lecture's ball each step is the exact oracle's (no overflow anywhere)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    view = pb.addon.rays.View(pb.addon.projection.perspective_fovy(0.8, W / H, 0.1, 100.0),
                              np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, -10], [0, 0, 0, 1]]), W, H)
    drag = pb.addon.blender.drag.ArcballDrag(obj, view, points[0], ball)
    for p in points[1:]:
        drag.move(*p)
    for (p, q), (axis_c, axis_o, angle) in zip(pairwise(points), drag.steps, strict=True):
        assert np.isfinite(axis_c).all() and np.isfinite(axis_o).all() and math.isfinite(angle)
        if ball == "lecture":
            v0, v1 = oracle.slide_vector_exact(*p, W, H), oracle.slide_vector_exact(*q, W, H)
            assert angle == pytest.approx(oracle.angle_between(v0, v1), abs=1e-9)
    quat = np.array(obj.rotation_euler.to_quaternion())
    assert np.isfinite(quat).all() and abs(np.linalg.norm(quat) - 1) < 1e-6


@settings(max_examples=300)
@given(st.floats(allow_nan=False, allow_infinity=False), st.floats(allow_nan=False, allow_infinity=False))
def test_property_ball_vectors_for_any_finite_point(pb, x, y):
    """``normalize_to_square`` and ``project_to_sphere`` give the exact oracle's unit vector for any
    finite point, and ``ball_point`` a unit vector."""
    ab = pb.addon.arcball
    v = ab.project_to_sphere(ab.normalize_to_square(x, y, W, H))
    np.testing.assert_allclose(v, oracle.slide_vector_exact(x, y, W, H), atol=1e-12)
    u = ab.ball_point(x, y, (160.0, -90.0), 55.0)
    assert abs(np.linalg.norm(u) - 1) < 1e-12


@pytest.fixture
def small_and_large(pb):
    """A tiny icosphere and a large cube, as pickable items."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=1e-3)
    bpy.ops.mesh.primitive_cube_add(size=1e4, location=(3e4, 0, 0))
    return pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))


@settings(max_examples=200, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(*[st.floats(-1e300, 1e300)] * 3), st.tuples(*[st.floats(-1e300, 1e300)] * 3))
def test_property_extreme_rays_pick_or_miss_quietly(pb, small_and_large, origin, direction):
    """Any finite world ray (numbers up to 1e300): a pick answers a hit with finite numbers or
    nothing, with no exception and no numpy warning (the tests turn warnings into errors)."""
    if not any(direction):
        return
    items = small_and_large
    try:
        o, d = pb.addon.picking.check_ray(origin, direction)
    except ValueError:
        return  # refused as a whole: the scripts say so in one line
    hit, _ = pb.addon.picking.pick(items, o, d)
    if hit is not None:
        assert np.isfinite(hit.location).all() and np.isfinite(hit.normal).all() and math.isfinite(hit.distance)


# --- 3. files ---------------------------------------------------------------------------------------

def test_pixels_files_in_any_unicode_form(pb, scene_blend, tmp_path):
    """UTF-8, UTF-8 with a byte-order mark, UTF-16 with its mark: the same answers."""
    text = "# x y\n160 90\n\n12.5, 170.25\n-1e2 40\n"
    forms = {"utf8": text.encode(), "bom": b"\xef\xbb\xbf" + text.encode(), "utf16": text.encode("utf-16"),
             "crlf": text.replace("\n", "\r\n").encode()}
    answers = {}
    for name, data in forms.items():
        f = tmp_path / f"{name}.txt"
        f.write_bytes(data)
        code, out, err = commands.run("pick.py", ["--pixels-file", str(f)], scene_blend)
        assert code == 0 and "Warning" not in err, (name, err)
        answers[name] = commands.lines(out)
    assert len(answers["utf8"]) == 3 and all(a == answers["utf8"] for a in answers.values())


def test_pixels_files_that_are_not_text(pb, scene_blend, tmp_path):
    binary = tmp_path / "binary.bin"
    binary.write_bytes(bytes(np.random.default_rng(5).integers(0, 256, 4096, dtype=np.uint8)) + b"\0")
    latin = tmp_path / "latin1.txt"
    latin.write_bytes("12 34 # caf\xe9\n".encode("latin-1"))
    forms = {"utf32": "160 90\n".encode("utf-32"), "utf32be": b"\0\0\xfe\xff" + "160 90\n".encode("utf-32-be"),
             "nul16": "160 90\n\0\n".encode("utf-16")}
    for name, data in forms.items():
        (tmp_path / f"{name}.txt").write_bytes(data)
    for path, message in [(binary, "not a text file"), (latin, "is not UTF-8 text"),
                          ("/dev/zero", "larger than 64 MiB"), (tmp_path / "utf32.txt", "is UTF-32 text"),
                          (tmp_path / "utf32be.txt", "is UTF-32 text"), (tmp_path / "nul16.txt", "NUL characters")]:
        result = commands.run("pick.py", ["--pixels-file", str(path)], scene_blend)
        commands.assert_usage_error(result, "pick.py", message)
        assert "\\x00" not in result[2] and "\0" not in result[2], result[2]


@settings(max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300).map(lambda t: t.encode()),
                 st.lists(st.tuples(st.floats(), st.floats()), max_size=5).map(
                     lambda ps: "".join(f"{x} {y}\n" for x, y in ps).encode())))
def test_property_junk_pixels_files(pb, tmp_path_factory, data):
    """Random junk: either the pixels, all finite, or a UsageError with one line, never another
    exception."""
    pick, cli = pick_script(), cli_module()
    path = tmp_path_factory.getbasetemp() / "junk-pixels.txt"  # (one file, written anew each example)
    path.write_bytes(data)
    try:
        pixels = pick.read_pixels_file(str(path))
    except cli.UsageError as exc:
        assert "\n" not in cli.one_line(str(exc))
        return
    assert all(math.isfinite(x) and math.isfinite(y) for x, y in pixels)


def test_pick_map_sizes_refused_before_allocating(pb, scene_blend, tmp_path):
    target = str(tmp_path / "big.npz")
    commands.assert_usage_error(
        commands.run("pick.py", ["--pick-map", target, "--resolution", "100000", "100000"], scene_blend),
        "pick.py", "must be at most 65536")
    commands.assert_usage_error(
        commands.run("pick.py", ["--pick-map", target, "--resolution", "65536", "65536"], scene_blend),
        "pick.py", "needs about")


def limit(name, size):
    """For a child process (preexec_fn): the resource limit ``name`` (soft) set to ``size`` bytes."""
    def set_limit():
        resource.setrlimit(getattr(resource, name), (size, resource.getrlimit(getattr(resource, name))[1]))
    return set_limit


@pytest.mark.parametrize("name, ulimit", [("RLIMIT_AS", "ulimit -v"), ("RLIMIT_DATA", "ulimit -d")])
def test_pick_map_memory_within_the_process_limits(pb, scene_blend, tmp_path, name, ulimit):
    """The memory a pick map needs against what this process may take: the machine's free
    memory, and the process's own limits (its address space less what it maps already, its
    data): refused before anything is allocated, not a MemoryError."""
    target = tmp_path / "big.npz"
    result = commands.run("pick.py", ["--pick-map", target, "--resolution", "20000", "20000"], scene_blend,
                          preexec_fn=limit(name, 3 * 2 ** 30))
    commands.assert_usage_error(result, "pick.py", "needs about")
    if cli_module().memory_limits()[0][0] > 3 * 2 ** 30:  # (the machine has more free than the limit)
        assert ulimit in result[2], result[2]
    assert list(tmp_path.iterdir()) == []


OUT_OF_MEMORY = """
import resource, runpy
cli = runpy.run_path({cli!r})["load"]("pick.py")
with cli.captured_output():
    import bpy  # noqa: F401 (first: the limit below is on top of what Blender maps)
cli.check_memory = lambda needed, what: None  # as if the memory went elsewhere after the check
size = next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith("VmSize:"))
resource.setrlimit(resource.RLIMIT_AS, (size + 2 ** 30, resource.getrlimit(resource.RLIMIT_AS)[1]))
runpy.run_path({pick!r}, run_name="__main__")
"""


def test_pick_map_out_of_memory_anyway(pb, scene_blend, tmp_path):
    """Memory that runs out while the pick map is made, although the check found enough (another
    process took it since): one line, exit status 1 (the work had begun), nothing written."""
    script = tmp_path / "oom.py"
    script.write_text(OUT_OF_MEMORY.format(cli=str(commands.REPO / "scripts" / "cli.py"),
                                           pick=str(commands.REPO / "scripts" / "pick.py")))
    out = tmp_path / "out"
    out.mkdir()
    result = commands.run(script, ["--pick-map", out / "m.npz", "--resolution", "25000", "25000"], scene_blend)
    commands.assert_usage_error(result, "pick.py", "out of memory", status=1)
    assert list(out.iterdir()) == []


def test_blender_messages_survive_a_crash(pb, tmp_path):
    """What Blender says while a file loads is held back, but never lost: shown when the load
    fails, and still shown when Blender crashes during it (a holder process outlives the crash)."""
    script = tmp_path / "crash.py"
    script.write_text(
        "import os, runpy, signal, sys\n"
        f"cli = runpy.run_path({str(commands.REPO / 'scripts' / 'cli.py')!r})['load']('crash.py')\n"
        "how = sys.argv[1]\n"
        "try:\n"
        "    with cli.captured_output(show_on_error=True):\n"
        "        os.write(1, b'Blender says: reading\\n')\n"
        "        if how == 'crash':\n"
        "            os.kill(os.getpid(), signal.SIGSEGV)\n"
        "        if how == 'fail':\n"
        "            raise RuntimeError('cannot')\n"
        "except RuntimeError:\n"
        "    cli.fail('cannot read it')\n")
    python = sys.executable if not commands.BINARY else "python3"
    results = {how: subprocess.run([python, str(script), how], capture_output=True, text=True, timeout=60)
               for how in ("crash", "fail", "fine")}
    assert results["crash"].returncode == -signal.SIGSEGV
    assert "Blender says: reading" in results["crash"].stderr
    assert results["fail"].returncode == 2
    assert results["fail"].stderr.splitlines() == ["Blender says: reading", "crash.py: error: cannot read it"]
    assert results["fine"].returncode == 0 and results["fine"].stderr == ""


def test_a_corrupt_blend_shows_blenders_messages(pb, scene_blend, tmp_path):
    """A .blend cut short: Blender's own reason, then ours, exit 2 (a crash, which bpy 4.2 has on
    other corruptions, shows Blender's messages too: the test above)."""
    bad = tmp_path / "cut.blend"
    bad.write_bytes(scene_blend.read_bytes()[:30000])
    # (--blend, not the blender binary's own argument: pick.py reads it on every build)
    code, out, err = commands.run("pick.py", ["--blend", str(bad), "--pixel", "1", "1"])
    assert code == 2 and out == "" and "Traceback" not in err
    assert len(commands.error_lines(err, "pick.py")) == 1 and len(err.splitlines()) >= 2, err


# --- 4. geometry at extreme scales ------------------------------------------------------------------

def icosphere(pb, size, location, object_scale=1.0):
    """An icosphere (320 triangles, convex) of radius ``size`` in its own space."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=1.0)
    obj = bpy.context.object
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    obj.data.vertices.foreach_get("co", co)
    obj.data.vertices.foreach_set("co", (co.astype(np.float64) * size).astype(np.float32))
    obj.data.update()
    obj.location, obj.scale = location, (object_scale,) * 3
    bpy.context.view_layer.update()
    return obj


@settings(max_examples=40, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(-30, 30), st.sampled_from(["mesh", "object"]), st.sampled_from(["near", "far"]),
       st.integers(0, 2 ** 31))
def test_property_meshes_from_1e_minus_30_to_1e30(pb, exponent, scaled, distance, seed):
    """An icosphere 10^k across (in its vertices, or by its object scale), rays from 3 radii away
    (or from 1 away, which for a tiny mesh is very far) aimed at the centres of triangles facing
    them.  Pickball's pick (its volumes, the cluster hierarchy, the order of hits) answers as exact
    rational arithmetic does for the same float ray over all 320 triangles: hit or miss, the same
    triangle (one of those an edge shares, or one within 1e-9 of its edge), t to 1e-9; and the
    triangle it hits faces the ray (on a convex mesh the far face never wins)."""
    size = 10.0 ** exponent
    rng = np.random.default_rng(seed)
    mesh_size, object_scale = (size, 1.0) if scaled == "mesh" else (1.0, size)
    centre = rng.uniform(-1, 1, 3) * size
    obj = icosphere(pb, mesh_size, tuple(centre), object_scale)
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))
    (item,) = items.items
    geo = item.geometry
    a, b, c = geo.a, geo.b, geo.c
    normals = np.cross(b - a, c - a)
    m = np.array(obj.matrix_world)
    reach = 3.0 * size if distance == "near" or size >= 1 else 1.0
    hits = 0
    for _ in range(6):
        eye = centre + reach * (lambda v: v / np.linalg.norm(v))(rng.standard_normal(3))
        eye_o = np.linalg.solve(m, np.r_[eye, 1.0])[:3]
        facing = np.flatnonzero(np.einsum("ij,ij->i", normals, (a + b + c) / 3.0 - eye_o) < 0)
        k = rng.choice(facing)
        target = (m @ np.r_[(a[k] + b[k] + c[k]) / 3.0, 1.0])[:3]
        hit, _ = pb.addon.picking.pick(items, eye, target - eye)
        s, d = pb.addon.rays.object_ray(eye, target - eye, item.inverse_world)
        exact = oracle.nearest_exact(s, d, a, b, c)
        case = (exponent, scaled, distance)
        if exact is None:
            assert hit is None, case
            continue
        hits += 1
        assert hit is not None, case
        k_hit = int(np.flatnonzero(geo.triangle == hit.triangle)[0])
        t_exact, tied = exact
        if k_hit not in tied:  # a neighbour across an edge, within rounding of it
            tuv = oracle.ray_triangle_exact(s, d, a[k_hit], b[k_hit], c[k_hit])
            assert oracle.inside(tuv, Fraction(1, 10 ** 9)), (case, k_hit, tied)
        assert abs(Fraction(hit.t) - t_exact) <= t_exact * Fraction(1, 10 ** 9), case
        assert normals[k_hit] @ d < 0, case
    if exponent >= -12 or distance == "near":  # aimed well enough to hit at all
        assert hits == 6


# --- 5./6. every mode, quietly: see test_scale.test_pick_map_is_the_single_ray_path_pixel_by_pixel --

def test_successful_runs_are_quiet(pb, scene_blend, tmp_path):
    """Pixels far outside the image, rays along the axes, every mode, a pick map: stderr has
    nothing of numpy's (no RuntimeWarning), nor of Blender's as it starts and ends."""
    args = ["--pixel", "-1e6", "1e6", "--pixel", "0", "0", "--ray", "0", "0", "0", "0", "0", "1",
            "--ray", "5", "5", "5", "-1", "0", "0", "--ray", "1e140", "0", "0", "-1", "1e-300", "0"]
    for mode in ("exact", "sphere", "box"):
        code, out, err = commands.run("pick.py", args + ["--mode", mode, "--pick-map", str(tmp_path / f"{mode}.npz"),
                                                         "--resolution", "48", "27"], scene_blend,
                                      fresh=True)  # (Blender's start and exit in it: a process of its own)
        assert code == 0, err
        assert "Warning" not in err and "warn" not in err.lower(), err
        assert len(commands.lines(out)) == 6


def test_a_name_too_long_for_the_temporary_file_is_refused_first(pb, scene_blend, tmp_path):
    """An output whose own name fits the file system but whose temporary file's would not (a
    write makes ".NAME.XXXXXXXX.tmp.EXT", and Blender's save one more "@"): refused before the
    first answer, not a failure after the work; a name with room for both is written."""
    long_map, long_blend = tmp_path / ("m" * 234 + ".npz"), tmp_path / ("b" * 230 + ".blend")
    for script, args in [("pick.py", ["--pixel", "1", "1", "--pick-map", long_map, "--resolution", "8", "6"]),
                         ("arcball.py", DRAG + ["--save", long_blend])]:
        commands.assert_usage_error(commands.run(script, args, scene_blend), script, "File name too long")
    assert list(tmp_path.iterdir()) == []
    fits = tmp_path / ("m" * 225 + ".npz")
    code, out, err = commands.run("pick.py", ["--pixel", "1", "1", "--pick-map", fits, "--resolution", "8", "6"],
                                  scene_blend)
    assert code == 0 and len(commands.lines(out)) == 2 and list(tmp_path.iterdir()) == [fits], err


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_in_the_middle_of_the_work_ends_it_quietly(pb, scene_blend, tmp_path, sig):
    """SIGTERM, or Ctrl-C's SIGINT, while a pick map is being made (before its write): the
    process ends by that signal, without a traceback, leaving neither the map, nor a temporary
    file, nor Blender's session folder.  (A blender binary takes the first Ctrl-C itself, as a
    break event: nothing half-written either way.)"""
    temp, out = tmp_path / "temp", tmp_path / "out"
    temp.mkdir()
    out.mkdir()
    cmd = commands.command("pick.py", ["--pick-map", out / "m.npz", "--resolution", "4000", "4000"], scene_blend)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "TMPDIR": str(temp)},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = b""
    while b"pick map [" not in seen:  # the map's work has begun
        chunk = os.read(p.stderr.fileno(), 4096)
        assert chunk, seen.decode(errors="replace")
        seen += chunk
    p.send_signal(sig)
    stdout, rest = p.communicate(timeout=120)
    err = (seen + rest).decode(errors="replace")
    assert "Traceback" not in err, err
    if commands.BINARY and sig == signal.SIGINT:
        # Blender's own handler: the first Ctrl-C is a break event, which stops the script (exit
        # status 1) or, if it comes in Blender's C code, nothing; either way no half-written map
        assert "Press ^C again to kill Blender" in err and p.returncode in (0, 1), (p.returncode, err)
        assert list(temp.iterdir()) == [], err
        written = list(out.iterdir())
        assert written in ([], [out / "m.npz"]), written
        if written:
            assert np.load(written[0])["object"].shape == (4000, 4000)
        return
    assert p.returncode == -sig and stdout == b"", (p.returncode, err)
    assert list(out.iterdir()) == [] and list(temp.iterdir()) == [], err


def test_pixels_files_count_lines_as_text_files_do(pb, scene_blend, tmp_path):
    """A pixels file's line numbers are its LF, CRLF and CR line ends', not str.splitlines' (a
    form feed or U+2028 inside a line is no line end), and a pixel of the file too far outside
    the image is named by its file and line."""
    for text, message in [("1 2\f bad\n3 4\n", ":1: expected two finite numbers"),
                          ("1 2\r\n3 4\u2028 bad\r\n", ":2: expected two finite numbers"),
                          ("1 2\r5 6\r1e200 1\r", ":3: pixel 1e+200 1: too far outside")]:
        path = tmp_path / "pixels.txt"
        path.write_text(text, encoding="utf-8", newline="")
        commands.assert_usage_error(commands.run("pick.py", ["--pixels-file", path], scene_blend), "pick.py",
                                    f"{path}{message}")
