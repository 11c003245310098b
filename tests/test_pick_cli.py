# SPDX-License-Identifier: GPL-3.0-or-later
"""scripts/pick.py, run as a user runs it: under Blender as a Python module
(``python scripts/pick.py --blend ...``) on the bpy builds, and under a blender binary
(``blender --background SCENE.blend --python scripts/pick.py -- ...``) on the binary build."""

import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
from mathutils import Vector

import commands


def run(args, blend=None):
    """Run pick.py the way this build runs it; returns (returncode, stdout, stderr)."""
    return commands.run("pick.py", args, blend)


@pytest.fixture(scope="module")
def blend(tmp_path_factory, pb):
    """A saved scene: a camera looking at a subdivided sphere, a cube, an n-gon cylinder."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.5, 0, 0))
    bpy.context.object.modifiers.new("Subdivision", "SUBSURF")
    bpy.ops.mesh.primitive_cube_add(location=(-1.5, 0.5, 0), scale=(0.6, 1.2, 0.8))
    bpy.ops.mesh.primitive_cylinder_add(location=(0, 0, -1.6), rotation=(0.3, 0, 0), scale=(2, 2, 0.2))
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = (0.5, -9, 3)
    cam.rotation_euler = (1.25, 0, 0.05)
    cam.data.shift_x = 0.05
    bpy.context.scene.camera = cam
    empty = bpy.data.objects.new("NotACamera", None)
    bpy.context.scene.collection.objects.link(empty)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 320, 180, 50
    path = tmp_path_factory.mktemp("cli") / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def test_pixels_and_rays_agree_with_scene_ray_cast(pb, blend, tmp_path):
    """Stdout is JSON only, one object per query in order; each answer is Blender's."""
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    w, h = 160, 90  # 320 × 180 at 50 %
    rng = np.random.default_rng(7)
    xs, ys = rng.uniform(-10, w + 10, 40), rng.uniform(-10, h + 10, 40)
    pixels = [(float(x), float(y)) for x, y in zip(xs, ys, strict=True)]
    pixels_file = tmp_path / "pixels.txt"
    pixels_file.write_text("".join(f"{x} {y}\n" for x, y in pixels[20:]))
    rays = [(0.0, -10.0, 0.0, 0.1, 1.0, 0.0), (9.0, 0.0, 0.0, -1.0, 0.0, 0.0), (0, 0, 9, 0, 0, 1)]
    args = [a for x, y in pixels[:10] for a in ("--pixel", str(x), str(y))]
    args += [a for r in rays for a in ("--ray", *map(str, r))]
    args += [a for x, y in pixels[10:20] for a in ("--pixel", str(x), str(y))]
    args += ["--pixels-file", str(pixels_file)]
    code, out, err = run(args, blend)
    assert code == 0, err
    answers = commands.lines(out)
    queries = [("pixel", p) for p in pixels[:10]] + [("ray", r) for r in rays] + \
              [("pixel", p) for p in pixels[10:]]
    assert len(answers) == len(queries)
    view = pb.addon.blender.views.view_from_camera(scene, scene.camera, w, h)
    hits = 0
    for (kind, q), answer in zip(queries, answers, strict=True):
        assert answer[kind] == pytest.approx(list(q))
        for key in ("hit", "object", "polygon", "location", "normal", "distance", "instance",
                    "triangle", "barycentric", "bounds_passed"):
            assert key in answer
        if kind == "pixel":
            origin, direction = pb.addon.rays.screen_ray(*q, view)
        else:
            origin, direction = np.array(q[:3]), np.array(q[3:])
        ok, loc, normal, index, obj, _ = scene.ray_cast(depsgraph, Vector(origin), Vector(direction))
        assert answer["hit"] == ok, (kind, q)
        if ok:
            hits += 1
            assert answer["object"] == obj.name
            assert np.linalg.norm(np.array(answer["location"]) - np.array(loc)) < 1e-4 * 10
            assert answer["polygon"] == index or min(answer["barycentric"]) < 1e-4
            assert answer["distance"] == pytest.approx(np.linalg.norm(np.array(loc) - origin), abs=1e-3)
        else:
            assert answer["location"] is None and answer["distance"] is None
    assert hits >= 10


def test_modes_and_camera_options(pb, blend):
    code, out, err = run(["--mode", "sphere", "--pixel", "80", "45", "--camera", "Camera",
                          "--resolution", "640", "360"], blend)
    assert code == 0, err
    (answer,) = commands.lines(out)
    assert answer["hit"] and answer["polygon"] is None and answer["bounds_passed"]


@pytest.mark.parametrize("args, message", [
    (["--pixel", "1"], "expected 2 arguments"),
    (["--pixel", "1", "x"], "not a number"),
    (["--pixel", "nan", "1"], "not a finite number"),
    (["--ray", "0", "0", "0", "inf", "0", "0"], "not a finite number"),
    (["--ray", "0", "0", "0", "0", "0", "0"], "direction"),
    (["--bogus"], "unrecognized arguments"),
    (["--mode", "fast", "--pixel", "1", "1"], "invalid choice"),
    (["--resolution", "0", "10", "--pixel", "1", "1"], "must be positive"),
    (["--camera", "Nope", "--pixel", "1", "1"], "no object named 'Nope'"),
    (["--camera", "NotACamera", "--pixel", "1", "1"], "not a camera"),
    (["--pixels-file", "/nonexistent/pixels.txt"], "cannot read pixels file"),
    ([], "nothing to pick"),
])
def test_bad_input_is_one_line_exit_2(pb, blend, args, message):
    commands.assert_usage_error(run(args, blend), "pick.py", message)


def test_no_camera_and_bad_files(pb, blend, tmp_path):
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    no_cam = tmp_path / "nocam.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(no_cam))
    truncated = tmp_path / "truncated.blend"
    truncated.write_bytes(Path(blend).read_bytes()[:20000])
    cases = [(no_cam, ["--pixel", "1", "1"], "has no camera")]
    if not commands.BINARY:
        # (under a blender binary a .blend given to blender is read by blender itself before
        # the script starts: it reports an unreadable file on its own and exits 1)
        cases += [(tmp_path / "missing.blend", ["--pixel", "1", "1"], "no such .blend file"),
                  (truncated, ["--pixel", "1", "1"], "cannot read")]
    for path, args, message in cases:
        code, out, err = run(args, path)
        assert code == 2 and out == "" and "Traceback" not in err, (path, code, err)
        assert message in err, err
    # world rays need no camera
    code, out, err = run(["--ray", "1.5", "-10", "0.1", "0", "1", "0"], no_cam)
    assert code == 0, err
    assert commands.lines(out)[0]["hit"]


def test_binary_form_with_blend_after_double_dash(pb, blend, tmp_path):
    """Under either form --blend also works (with a binary: ``--python pick.py -- --blend F``),
    and a missing file is one line, exit 2."""
    pick = str(commands.REPO / "scripts" / "pick.py")
    if commands.BINARY:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python", pick, "--"]
    else:
        cmd = [sys.executable, pick]
    p = subprocess.run(cmd + ["--blend", str(blend), "--pixel", "80", "45"], capture_output=True, text=True)
    assert p.returncode == 0 and len(commands.lines(p.stdout)) == 1, p.stderr
    p = subprocess.run(cmd + ["--blend", str(tmp_path / "missing.blend"), "--pixel", "1", "1"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stdout == "" and "no such .blend file" in p.stderr


def test_pick_map_and_timing(pb, blend, tmp_path):
    """--pick-map writes one answer per pixel centre (as --pixel gives them), the object table,
    and a progress bar on stderr; --timing adds a last line measured in the process."""
    out = tmp_path / "map.npz"
    code, stdout, err = run(["--pick-map", str(out), "--resolution", "32", "18", "--timing",
                             "--pixel", "16.5", "9.5", "--pixel", "3.5", "2.5"], blend)
    assert code == 0, err
    lines_ = commands.lines(stdout)
    assert [set(x) >= {"pixel", "hit"} for x in lines_[:2]] == [True, True]
    summary, timing = lines_[2], lines_[3]["timing"]
    assert summary["width"] == 32 and summary["height"] == 18
    assert set(timing) == {"load_s", "first_pick_ms", "pick_median_ms", "picks"} and timing["picks"] == 3
    assert timing["first_pick_ms"] > 0 and timing["pick_median_ms"] > 0 and timing["load_s"] > 0
    assert "pick map [" in err and "100%" in err
    m = np.load(out)
    assert m["object"].shape == (18, 32) == m["polygon"].shape == m["depth"].shape
    assert list(m["resolution"]) == [32, 18]
    for (x, y), answer in zip([(16.5, 9.5), (3.5, 2.5)], lines_[:2], strict=True):
        row, col = int(y), int(x)
        if answer["hit"]:
            assert m["objects"][m["object"][row, col]] == answer["object"]
            assert m["polygon"][row, col] == answer["polygon"]
            assert m["depth"][row, col] == answer["distance"]
        else:
            assert m["object"][row, col] == -1 and np.isinf(m["depth"][row, col])
    assert (m["object"] >= 0).sum() > 20


def test_a_forked_run_answers_as_a_process_of_its_own(pb, blend, tmp_path):
    """commands.run forks most runs from one Blender (tests/script_server.py): a forked run and a
    process of its own give the same exit status, the same JSON lines (but the time a map took),
    the same map to the byte and the same lines of ours on stderr, for answers, a pick map, a
    refusal, a failure after the work, and a .blend that does not open (which the fork hands to a
    process of its own)."""
    bad = tmp_path / "bad.blend"
    bad.write_bytes(b"BLENDER-v999" + bytes(64))
    taken = tmp_path / "taken"
    taken.mkdir()
    cases = [(["--pixel", "80", "45", "--ray", "0", "-10", "0", "0.1", "1", "0", "--mode", "sphere"], blend),
             (["--pick-map", "MAP", "--resolution", "16", "9"], blend),
             (["--camera", "NotACamera", "--pixel", "1", "1"], blend),
             (["--pick-map", str(taken), "--resolution", "16", "9"], blend),
             (["--pixel", "1", "1"], bad)]
    codes = []
    for args, scene in cases:
        results = []
        for fresh in (False, True):
            out = tmp_path / f"map-{fresh}.npz"
            code, stdout, stderr = commands.run("pick.py", [str(out) if a == "MAP" else a for a in args],
                                                scene, fresh=fresh)
            if scene == bad:  # (a binary's own refusal, on stdout: text, not JSON)
                answers = stdout
            else:
                answers = [{k: "MAP" if k == "pick_map" else v for k, v in a.items() if k != "seconds"}
                           for a in commands.lines(stdout)]
            written = {k: v.tobytes() for k, v in np.load(out).items()} if out.exists() else None
            results.append((code, answers, written, commands.error_lines(stderr, "pick.py")))
        assert results[0] == results[1], (args, results)
        codes.append(results[0][0])
    assert codes[:2] == [0, 0] and codes[2] == 2 and 0 not in codes[3:], codes  # the cases are what they say


def test_a_forked_run_past_its_deadline_runs_again_fresh(tmp_path, monkeypatch):
    """A forked run that has not ended by commands.FORK_DEADLINE (a child stuck in the fork) is
    killed and run again in a process of its own, with a warning: the answer is the fresh run's."""
    script = tmp_path / "slow.py"
    script.write_text("import os, sys, time\n"
                      "print('started', flush=True)\n"
                      "time.sleep(3)\n"
                      "print('done', sys.argv[-1], os.getcwd() == sys.argv[-2])\n"
                      "sys.exit(3)\n")
    monkeypatch.setattr(commands, "FORK_DEADLINE", 1)
    with pytest.warns(RuntimeWarning, match="slow.py had not ended after 1 s"):
        code, stdout, stderr = commands.run(str(script), [str(tmp_path), "answer"], cwd=tmp_path)
    lines = stdout.splitlines()  # (the fresh run's output alone; a binary's banner before it)
    assert code == 3 and lines.count("started") == 1 and "done answer True" in lines, (code, stdout, stderr)


def test_the_pick_maps_npz_is_numpys_on_any_number_of_threads(tmp_path, rng):
    """``cli.write_npz`` (the pick map's writer: each member deflated in pieces on threads) writes
    what ``np.load`` and ``zipfile`` read back whole, CRCs checked: members of several pieces,
    a Fortran-ordered, an empty, a text and a 0-d array; the same file, byte for byte, on 1, 2
    and 3 threads; and within a few percent of ``np.savez_compressed``'s size."""
    import runpy
    import time
    import zipfile

    cli = runpy.run_path(str(commands.REPO / "scripts" / "cli.py"))
    piece = cli["NPZ_PIECE"]
    arrays = {"object": rng.integers(-1, 50, (700, 1600)).astype(np.int32),  # (4.5 MB: two pieces)
              "depth": np.where(rng.random((640, 1700)) < 0.4, np.inf, rng.random((640, 1700))),
              "exact": np.zeros(piece // 8),  # (one piece to the byte)
              "fortran": np.asfortranarray(rng.random((30, 40))), "empty": np.zeros((0, 3), np.int32),
              "objects": np.array(["Icosphere", "Sphere.001", "Ünïcode"]), "scalar": np.array(3.5)}
    when = time.localtime(1_700_000_000)
    files = []
    for workers in (1, 2, 3):
        files.append(tmp_path / f"w{workers}.npz")
        cli["write_npz"](files[-1], arrays, workers, date_time=when)
    assert files[0].read_bytes() == files[1].read_bytes() == files[2].read_bytes()
    with zipfile.ZipFile(files[1]) as z:
        assert z.testzip() is None  # (every member read, its CRC checked)
        assert [i.filename for i in z.infolist()] == [f"{k}.npy" for k in arrays]
        assert z.infolist()[0].date_time == when[:5] + (when.tm_sec // 2 * 2,)
    with np.load(files[1]) as got:
        for name, a in arrays.items():
            assert got[name].dtype == a.dtype and got[name].shape == a.shape, name
            np.testing.assert_array_equal(got[name], a)
    np.savez_compressed(tmp_path / "numpy.npz", **arrays)
    assert files[1].stat().st_size < 1.2 * (tmp_path / "numpy.npz").stat().st_size


def test_modules_imported_alongside_raise_where_they_are_waited_for():
    """``cli.ImportAlongside`` (pick.py's numpy and lecture modules, imported while Blender reads
    the .blend): ``join`` waits for the imports, and an import that failed raises there, in the
    waiting thread, with no importing thread left behind."""
    import runpy
    import threading

    cli = runpy.run_path(str(commands.REPO / "scripts" / "cli.py"))
    names = ("json", "pickball_no_such_module", "tabnanny")
    importing = cli["ImportAlongside"](list(names))
    with pytest.raises(ModuleNotFoundError, match="pickball_no_such_module"):
        importing.join()
    assert "json" in sys.modules and "tabnanny" not in sys.modules  # (in order, up to the failure)
    cli["ImportAlongside"](["colorsys"]).join()
    assert "colorsys" in sys.modules
    assert not [t for t in threading.enumerate() if t.name == "pickball-import"]


def test_the_package_imports_its_user_interface_only_when_registered():
    """The add-on's package, imported as pick.py imports it (``cli.load_pickball``), with the
    modules pick.py uses, brings in none of ``operators/`` (the user interface, which
    ``register`` imports), in a process of its own."""
    probe = (
        "import runpy, sys\n"
        "import bpy\n"
        f"cli = runpy.run_path({str(commands.REPO / 'scripts' / 'cli.py')!r})['load']('probe.py')\n"
        "package = cli.load_pickball()\n"
        "import pickball.addon.batch, pickball.addon.blender.views, pickball.addon.blender.pickables\n"
        "print(sorted(m for m in sys.modules if m.startswith('pickball.operators')))\n"
        "package.register()\n"
        "print('pickball.operators.pick' in sys.modules)\n"
        "package.unregister()\n")
    if commands.BINARY:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python-expr", probe]
    else:
        cmd = [sys.executable, "-c", probe]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-2000:]
    lines = p.stdout.splitlines()  # (a binary's banner before them, its "Blender quit" after)
    at = lines.index("[]")
    assert lines[at + 1] == "True", p.stdout
