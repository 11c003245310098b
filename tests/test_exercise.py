# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture as exercises (issue 17): ``scripts/exercise.py new`` and ``check``, the pure grader
(``addon/lecture/exercise``) and Blender's side of its cases (``addon/blender/exercise_cases``).

Student files are written here as a student would write them: a correct solution computed the
textbook way (not Pickball's way: it must pass all the same), Pickball's own functions wrapped in
the contract, the known mistakes as wrong versions of single steps, and files that hang, crash,
return NaN or do not compile.  Each is graded by the script as a user runs it; the grader's own
answers are checked against Blender's (``Scene.ray_cast``, ``intersect_ray_tri``, mathutils)."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector, geometry

import commands
from students import SOLUTION

PROG = "exercise.py"

#: The known mistakes, each a wrong version of one step (appended to SOLUTION, it replaces that
#: step), in three files: (step, the hint's start, the wrong function).
MISTAKES = [[
    ("camera_ray", "y not flipped", '''
def camera_ray(x_s, y_s, w, h, n, m11, m22):
    start = np.array([n / m11 * (2 * x_s / w - 1), n / m22 * (2 * y_s / h - 1), n])
    return start, start / n
'''),
    ("camera_to_world", "R where R^T belongs", '''
def camera_to_world(start_c, direction_c, u, v, n_axis, eye):
    r = np.array([u, v, n_axis])
    return r @ start_c + eye, r @ direction_c
'''),
    ("world_to_object", "a direction moved by the translation", '''
def world_to_object(start_w, direction_w, world):
    inv = np.linalg.inv(world)
    return (np.append(start_w, 1.0) @ inv)[:3], (np.append(direction_w, 1.0) @ inv)[:3]
'''),
    ("ray_sphere", "the far root of the sphere taken", '''
def ray_sphere(s, d, centre, radius):
    oc = s - centre
    a, b, c = d @ d, 2 * (d @ oc), oc @ oc - radius * radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    t = (-b + math.sqrt(disc)) / (2 * a)
    return t if t >= 0 else None
'''),
    ("ray_aabb", "t < 0 accepted", '''
def ray_aabb(s, d, box_min, box_max):
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (box_min - s) / d, (box_max - s) / d
    enter = np.where(d == 0, np.where((s >= box_min) & (s <= box_max), -np.inf, np.inf), np.minimum(t0, t1))
    leave = np.where(d == 0, np.where((s >= box_min) & (s <= box_max), np.inf, -np.inf), np.maximum(t0, t1))
    return float(enter.max()) if enter.max() <= leave.min() else None
'''),
    ("ray_triangle", "u and w swapped", '''
def ray_triangle(s, d, a, b, c):
    hit = _triangle(s, d, a, b, c)
    return None if hit is None else (hit[0], hit[3], hit[2], hit[1])
'''),
    ("pick", "the first hit taken instead of the nearest", '''
def pick(s_w, d_w, objects):
    for k, o in enumerate(objects):
        s, d = _to_object(s_w, d_w, o["world"])
        ts = [h[0] for h in (_triangle(s, d, *tri) for tri in o["triangles"]) if h is not None]
        if ts:
            return k, min(ts)
    return None
'''),
    ("ball_point", "y not flipped", '''
def ball_point(x_s, y_s, w, h):
    qx, qy = 2 * x_s / w - 1, 2 * y_s / h - 1
    r2 = qx * qx + qy * qy
    if r2 > 1:
        return np.array([qx, qy, 0.0]) / math.sqrt(r2)
    return np.array([qx, qy, math.sqrt(1 - r2)])
'''),
    ("axis_angle", "acos of a dot product just over 1", '''
def axis_angle(v0, v1):
    axis = np.cross(v0, v1)
    length = np.linalg.norm(axis)
    return (axis / length if length > 0 else np.zeros(3)), math.acos(float(np.dot(v0, v1)))
'''),
    ("axis_to_object", "R where R^T belongs", '''
def axis_to_object(axis_ball, u, v, n_axis, rotation):
    world = axis_ball[0] * u + axis_ball[1] * v - axis_ball[2] * n_axis
    a = world @ rotation
    return a / np.linalg.norm(a)
'''),
], [
    ("camera_ray", "w where h belongs", '''
def camera_ray(x_s, y_s, w, h, n, m11, m22):
    start = np.array([n / m11 * (2 * x_s / w - 1), n / m22 * (1 - 2 * y_s / w), n])
    return start, start / n
'''),
    ("camera_to_world", "a direction moved by the translation", '''
def camera_to_world(start_c, direction_c, u, v, n_axis, eye):
    m = np.array([[*u, 0.0], [*v, 0.0], [*n_axis, 0.0], [*eye, 1.0]])
    return (np.append(start_c, 1.0) @ m)[:3], (np.append(direction_c, 1.0) @ m)[:3]
'''),
    ("world_to_object", "t compared across objects after renormalising", '''
def world_to_object(start_w, direction_w, world):
    s, d = _to_object(start_w, direction_w, world)
    return s, d / np.linalg.norm(d)
'''),
    ("ray_sphere", "t < 0 accepted", '''
def ray_sphere(s, d, centre, radius):
    oc = s - centre
    a, b, c = d @ d, 2 * (d @ oc), oc @ oc - radius * radius
    disc = b * b - 4 * a * c
    return None if disc < 0 else (-b - math.sqrt(disc)) / (2 * a)
'''),
    ("ray_triangle", "t < 0 accepted", '''
def ray_triangle(s, d, a, b, c):
    A, B, S = c - a, c - b, c - s
    den = det(d, A, B)
    if abs(den) <= 1e-12 * np.linalg.norm(d) * np.linalg.norm(A) * np.linalg.norm(B):
        return None
    t, u, v = det(S, A, B) / den, det(d, S, B) / den, det(d, A, S) / den
    if u < 0 or v < 0 or u + v > 1:
        return None
    return t, u, v, 1 - u - v
'''),
    ("pick", "t compared across objects after renormalising", '''
def pick(s_w, d_w, objects):
    best = None
    for k, o in enumerate(objects):
        s, d = _to_object(s_w, d_w, o["world"])
        d = d / np.linalg.norm(d)
        for tri in o["triangles"]:
            hit = _triangle(s, d, *tri)
            if hit is not None and (best is None or hit[0] < best[1]):
                best = (k, hit[0])
    return best
'''),
    ("ball_point", "w where h belongs", '''
def ball_point(x_s, y_s, w, h):
    qx, qy = 2 * x_s / w - 1, 1 - 2 * y_s / w
    r2 = qx * qx + qy * qy
    if r2 > 1:
        return np.array([qx, qy, 0.0]) / math.sqrt(r2)
    return np.array([qx, qy, math.sqrt(1 - r2)])
'''),
    ("axis_to_object", "the ball's z taken into the screen", '''
def axis_to_object(axis_ball, u, v, n_axis, rotation):
    world = axis_ball[0] * u + axis_ball[1] * v + axis_ball[2] * n_axis
    a = world @ np.linalg.inv(rotation)
    return a / np.linalg.norm(a)
'''),
], [
    ("camera_ray", "the start put at z = 1 instead of n", '''
def camera_ray(x_s, y_s, w, h, n, m11, m22):
    x_c, y_c = n / m11 * (2 * x_s / w - 1), n / m22 * (1 - 2 * y_s / h)
    return np.array([x_c, y_c, 1.0]), np.array([x_c / n, y_c / n, 1.0])
'''),
    ("world_to_object", "R where R^T belongs", '''
def world_to_object(start_w, direction_w, world):
    r, t = world[:3, :3], world[3, :3]
    return (start_w - t) @ r.T, direction_w @ r.T
'''),
    ("pick", "t < 0 accepted", '''
def _any_t(s, d, a, b, c):
    A, B, S = c - a, c - b, c - s
    den = det(d, A, B)
    if den == 0:
        return None
    t, u, v = det(S, A, B) / den, det(d, S, B) / den, det(d, A, S) / den
    return t if u >= 0 and v >= 0 and u + v <= 1 else None


def pick(s_w, d_w, objects):
    best = None
    for k, o in enumerate(objects):
        s, d = _to_object(s_w, d_w, o["world"])
        for tri in o["triangles"]:
            t = _any_t(s, d, *tri)
            if t is not None and (best is None or t < best[1]):
                best = (k, t)
    return best
'''),
    ("axis_angle", "acos of a dot product just over 1", '''
def axis_angle(v0, v1):
    axis = np.cross(v0, v1)
    length = np.linalg.norm(axis)
    with np.errstate(invalid="ignore"):
        return (axis / length if length > 0 else np.zeros(3)), float(np.arccos(np.dot(v0, v1)))
'''),
]]

STEPS = ("camera_ray", "camera_to_world", "world_to_object", "ray_sphere", "ray_aabb", "ray_triangle", "pick",
         "ball_point", "axis_angle", "axis_to_object")


def check(file, *options, timeout=600):
    """``exercise.py check FILE --json OUT``: (exit status, stdout, stderr, results.json)."""
    out = Path(file).with_suffix(".results.json")
    code, stdout, stderr = commands.run(PROG, ["check", str(file), "--json", str(out), *options], timeout=timeout)
    results = json.loads(out.read_text()) if out.exists() else None
    return code, stdout, stderr, results


def by_step(results):
    """Gradescope's tests by the function each is named for ("pipeline" for the whole one)."""
    out = {}
    for test in results["tests"]:
        name = test["name"]
        step = "pipeline" if "whole pipeline" in name else name.split("(")[0]
        out[step] = test
    return out


def hints(test):
    return [line.strip()[len("hint: "):] for line in test["output"].splitlines() if line.strip().startswith("hint:")]


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def ex(pb):
    return pb.addon.lecture.exercise


# --- the exercise file -----------------------------------------------------------------------------

def test_new_writes_the_contracts_without_answers(pb, ex, tmp_path):
    """``new DIR`` writes pickball_exercise.py: the ten functions in the issue's order and with its
    signatures, each with its docstring and only ``raise NotImplementedError``; graded, it fails
    every step for that reason, and the grade is still written (exit 0)."""
    code, out, err = commands.run(PROG, ["new", str(tmp_path / "class")])
    assert code == 0, err
    path = tmp_path / "class" / "pickball_exercise.py"
    tree = ast.parse(path.read_text())
    functions = [node for node in tree.body if isinstance(node, ast.FunctionDef)]
    signatures = {
        "camera_ray": "x_s y_s w h n m11 m22", "camera_to_world": "start_c direction_c u v n_axis eye",
        "world_to_object": "start_w direction_w world", "ray_sphere": "s d centre radius",
        "ray_aabb": "s d box_min box_max", "ray_triangle": "s d a b c", "pick": "s_w d_w objects",
        "ball_point": "x_s y_s w h", "axis_angle": "v0 v1", "axis_to_object": "axis_ball u v n_axis rotation"}
    assert [f.name for f in functions] == list(STEPS) == list(ex.STEPS)
    for f in functions:
        assert " ".join(a.arg for a in f.args.args) == signatures[f.name]
        doc, *rest = f.body
        assert isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant) and len(doc.value.value) > 200
        assert len(rest) == 1 and isinstance(rest[0], ast.Raise) and ast.unparse(rest[0]) == "raise NotImplementedError"
    text = path.read_text()
    assert "1 - 2 y_s/h" in text and "|d A B|" in text and "- a_z n_axis" in text  # the errata applied
    # never over a student's work
    result = commands.run(PROG, ["new", str(tmp_path / "class")])
    commands.assert_usage_error(result, PROG, "exists already")
    code, out, err, results = check(path)
    assert code == 0, err
    assert results["score"] == 0 and len(results["tests"]) == 11
    for test in results["tests"]:
        assert test["score"] == 0 and "NotImplementedError" in test["output"], test
    assert "score: 0 / 100" in out


# --- right answers score 100 % -----------------------------------------------------------------------

def test_pickballs_own_functions_score_everything(pb, tmp_path):
    """Pickball's own functions, wrapped in the contract (the installed package's), pass every step,
    Blender's own answers included."""
    addon = Path(pb.__file__).parent / "addon"
    student = write(tmp_path, "pickball_exercise.py", f'''
import importlib
import importlib.util
import sys

spec = importlib.util.spec_from_file_location("own_addon", {str(addon / "__init__.py")!r},
                                              submodule_search_locations=[{str(addon)!r}])
module = importlib.util.module_from_spec(spec)
sys.modules["own_addon"] = module
spec.loader.exec_module(module)
globals().update(importlib.import_module("own_addon.lecture.exercise").REFERENCE)
''')
    code, out, err, results = check(student)
    assert code == 0, err
    assert results["score"] == 100, out
    tests = by_step(results)
    assert set(tests) == {*STEPS, "pipeline"}
    for step, test in tests.items():
        assert test["name"].startswith(step if step != "pipeline" else "pick"), test["name"]
        assert test["score"] == test["max_score"] and test["output"].startswith("pass"), test
    for step in ("camera_ray", "camera_to_world", "world_to_object", "ray_triangle", "pick", "axis_angle",
                 "axis_to_object", "pipeline"):
        assert "with Blender's own answer" in tests[step]["output"], (step, tests[step]["output"])
    assert "set aside" not in out
    assert out.rstrip().endswith("score: 100 / 100")


def test_a_correct_solution_written_another_way_scores_everything(tmp_path):
    """The textbook solution (b^2 - 4ac as printed, Cramer's determinants by np.cross, acos of a
    clamped dot, np.linalg.inv) is not Pickball's arithmetic: it passes every step, the hard cases
    and the boundaries included."""
    code, out, err, results = check(write(tmp_path, "pickball_exercise.py", SOLUTION))
    assert code == 0, err
    assert results["score"] == 100, out
    assert all(t["output"].startswith("pass") for t in results["tests"]), out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pickball_exercise.py", "pickball_exercise.results.json"]


# --- the known mistakes ------------------------------------------------------------------------------

@pytest.mark.parametrize("group", range(len(MISTAKES)))
def test_each_known_mistake_fails_its_step_with_its_hint(ex, tmp_path, group):
    """Each mistake of the issue's list, put into one step of the correct solution, fails that step,
    with that hint and no other; the steps without a mistake pass."""
    mistakes = MISTAKES[group]
    text = SOLUTION + "".join("\n" + source for _, _, source in mistakes)
    code, out, err, results = check(write(tmp_path, "pickball_exercise.py", text))
    assert code == 0, err
    tests = by_step(results)
    wrong = {step for step, _, _ in mistakes}
    for step, hint, _ in mistakes:
        test = tests[step]
        assert test["score"] == 0 and test["output"].startswith("FAIL"), (step, test["output"])
        assert [h[:len(hint)] for h in hints(test)] == [hint], (step, hint, test["output"])
        assert "expected:" in test["output"] and "yours:" in test["output"] and "inputs:" in test["output"]
    for step in set(STEPS) - wrong:
        assert tests[step]["score"] == tests[step]["max_score"], (step, tests[step]["output"])
    assert results["score"] == 10 * (len(STEPS) - len(wrong))


def test_the_issues_hints_are_all_there(ex):
    """The issue's eleven hints each have a wrong variant in the grader, and each variant is wrong on
    some case of its step (so it can be recognised)."""
    named = ["y not flipped", "w where h belongs", "the start put at z = 1 instead of n", "R where R^T belongs",
             "a direction moved by the translation", "the far root of the sphere taken", "t < 0 accepted",
             "u and w swapped", "the first hit taken instead of the nearest",
             "t compared across objects after renormalising", "acos of a dot product just over 1"]
    for start in named:
        assert any(m.hint.startswith(start) for m in ex.MISTAKES), start
    cases = ex.seeded_cases(5, count=6)
    for mistake in ex.MISTAKES:
        for variant in mistake.variants:
            wrong = [c for c in cases[mistake.step] if ex._variant_answer(variant, c)[0] == "bad"
                     or not c.accepts(ex._variant_answer(variant, c)[1])]
            assert wrong, (mistake.key, mistake.step)


# --- students whose code misbehaves --------------------------------------------------------------------

def test_hanging_crashing_raising_nan_and_wrong_shapes_fail_their_step_alone(tmp_path):
    """A step that hangs is stopped at --timeout, one that kills its process, raises, returns NaN or a
    wrong shape, or asks for more memory than the child may take fails alone, with its reason; the
    steps after it are still graded (a new child process), the grade is written, exit status 0."""
    text = SOLUTION + '''

def axis_angle(v0, v1):
    while True:
        pass


def ball_point(x_s, y_s, w, h):
    import os
    import signal
    os.kill(os.getpid(), signal.SIGSEGV)


def ray_aabb(s, d, box_min, box_max):
    return float("nan")


def axis_to_object(axis_ball, u, v, n_axis, rotation):
    print("a student's print")
    raise RuntimeError("not finished")


def ray_triangle(s, d, a, b, c):
    return 1.0, 0.5, 0.5


def ray_sphere(s, d, centre, radius):
    memory = np.empty(5 << 27)  # 5 GiB (not touched: without the child's limit it would be granted)
    return None
'''
    code, out, err, results = check(write(tmp_path, "student.py", text), "--timeout", "3")
    assert code == 0, err
    tests = by_step(results)
    reasons = {"axis_angle": "longer than 3 s", "ball_point": "signal 11", "ray_aabb": "NaN",
               "axis_to_object": "RuntimeError: not finished (line ", "ray_triangle": "should be (t, u, v, w)",
               "ray_sphere": "MemoryError"}
    for step, reason in reasons.items():
        assert tests[step]["score"] == 0 and reason in tests[step]["output"], (step, tests[step]["output"])
    for step in set(STEPS) - set(reasons):
        assert tests[step]["score"] == tests[step]["max_score"], (step, tests[step]["output"])
    assert tests["pipeline"]["output"].startswith("pass")
    assert "a student's print" not in out
    assert results["score"] == 40


def test_a_file_that_does_not_import_fails_every_step_with_its_line(tmp_path):
    """A syntax error, or an exception at import: every step fails naming the file, the line and the
    message; the grade is written, exit 0."""
    broken = write(tmp_path, "broken.py", SOLUTION + "\n\ndef pick(s_w, d_w, objects)\n    return None\n")
    line = SOLUTION.count("\n") + 3
    code, out, err, results = check(broken)
    assert code == 0, err
    assert results["score"] == 0 and len(results["tests"]) == 11
    for test in results["tests"]:
        assert f"{broken}, line {line}: SyntaxError" in test["output"], test["output"]
    raising = write(tmp_path, "raising.py", "import numpy as np\n\nx = 1\ny = x / 0\n")
    code, out, err, results = check(raising, "--step", "ray_sphere")
    assert code == 0, err
    assert [t["score"] for t in results["tests"]] == [0.0]
    assert f"{raising}, line 4: ZeroDivisionError" in results["tests"][0]["output"]


def test_one_step(tmp_path):
    """--step NAME grades that step only."""
    code, out, err, results = check(write(tmp_path, "pickball_exercise.py", SOLUTION), "--step", "ray_triangle")
    assert code == 0, err
    assert [t["name"].split("(")[0] for t in results["tests"]] == ["ray_triangle"]
    assert results["score"] == 10 and "score: 10 / 10" in out


def test_misuse_is_one_line_and_exit_2(tmp_path):
    student = write(tmp_path, "pickball_exercise.py", SOLUTION)
    for args, message in [
        (["check", str(tmp_path / "missing.py")], "no such file"),
        (["check", str(tmp_path)], "is a folder"),
        (["check", str(student), "--step", "ray_cone"], "invalid choice"),
        (["check", str(student), "--timeout", "-1"], "must be positive"),
        (["check", str(student), "--timeout", "nan"], "not a finite number"),
        (["check", str(student), "--json", str(tmp_path / "no" / "such" / "folder.json")], "no folder"),
        (["check", str(student), "--colour"], "unrecognized arguments"),
        (["grade", str(student)], "invalid choice"),
        ([], "required"),
    ]:
        commands.assert_usage_error(commands.run(PROG, args), PROG, message)


# --- the grader against Blender ------------------------------------------------------------------------

def _blender_objects(objects, collection):
    objs = []
    for k, o in enumerate(objects):
        tris = np.asarray(o["triangles"]).reshape(-1, 3)
        mesh = bpy.data.meshes.new(f"case {k}")
        mesh.from_pydata([tuple(p) for p in tris], [], [(3 * j, 3 * j + 1, 3 * j + 2) for j in range(len(tris) // 3)])
        obj = bpy.data.objects.new(f"case {k}", mesh)
        collection.objects.link(obj)
        obj.matrix_world = Matrix(np.asarray(o["world"]).T.tolist())
        objs.append(obj)
    bpy.context.view_layer.update()
    return objs


def test_reference_picks_are_scene_ray_casts(ex, clean_scene):
    """Every seeded pick case (the hard ones: far object first, different scales, behind the start,
    mirrors, a start inside, a miss), built as a Blender scene here: the reference's (index, t) is
    Scene.ray_cast's object and location (float32: to 1e-4)."""
    cases = ex.seeded_cases(23)["pick"]
    assert len(cases) > 20
    checked = 0
    for case in cases:
        s, d, objects = case.args
        collection = bpy.data.collections.new("case")
        clean_scene.collection.children.link(collection)
        objs = _blender_objects(objects, collection)
        try:
            # the world matrices as Blender keeps them (float32, recomposed from location, rotation, scale)
            held = [dict(o, world=np.array(b.matrix_world).T) for o, b in zip(objects, objs, strict=True)]
            expected = ex.reference_pick(s, d, held)
            hit, location, _, _, obj, _ = clean_scene.ray_cast(bpy.context.evaluated_depsgraph_get(), Vector(s),
                                                               Vector(d))
            if case.boundary:
                continue
            if not hit:
                assert expected is None, case.label
            else:
                assert expected is not None, case.label
                assert objs[expected[0]].name == obj.original.name, case.label
                np.testing.assert_allclose(s + expected[1] * d, np.array(location), rtol=1e-4,
                                           atol=1e-4 * case.scale * np.linalg.norm(d), err_msg=case.label)
            checked += 1
        finally:
            for o in objs:
                mesh = o.data
                bpy.data.objects.remove(o)
                bpy.data.meshes.remove(mesh)
            bpy.data.collections.remove(collection)
    assert checked >= len(cases) - 2


def test_reference_triangles_and_rotations_are_mathutils(ex, rng):
    """The seeded triangle cases away from a boundary: the reference's hit point is
    intersect_ray_tri's (or both miss); the axis-angle cases' rotation is rotation_difference's."""
    cases = ex.seeded_cases(int(rng.integers(1 << 30)))
    for case in cases["ray_triangle"]:
        if case.boundary:
            continue
        s, d, a, b, c = case.args
        theirs = geometry.intersect_ray_tri(Vector(a), Vector(b), Vector(c), Vector(d), Vector(s), True)
        area = np.linalg.norm(np.cross(b - a, c - a))
        if area < 1e-6:  # (Blender refuses tiny determinants: a degenerate triangle)
            assert case.expected is None, case.label
            continue
        if theirs is None:
            assert case.expected is None, case.label
        else:
            assert case.expected is not None, case.label
            np.testing.assert_allclose(s + case.expected[0] * d, np.array(theirs),
                                       atol=1e-4 * case.scale * np.linalg.norm(d), err_msg=case.label)
    for case in cases["axis_angle"]:
        v0, v1 = case.args
        axis, angle = case.expected
        q = Vector(v0).rotation_difference(Vector(v1))
        assert angle == pytest.approx(q.angle, abs=1e-5), case.label
        if np.linalg.norm(np.cross(v0, v1)) > 1e-3:
            np.testing.assert_allclose(axis, np.array(q.axis), atol=1e-4, err_msg=case.label)


def test_blender_cases_agree_with_the_reference(pb, ex, clean_scene):
    """Blender's side of the cases: none of its answers set aside (float32 against float64), and it
    leaves the scene as it found it."""
    before = (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.cameras), len(bpy.data.collections))
    made = pb.addon.blender.exercise_cases.make_cases(31)
    assert made.set_aside == []
    assert {"camera_ray", "camera_to_world", "world_to_object", "ray_triangle", "pick", "pipeline", "axis_angle",
            "axis_to_object"} <= set(made.cases)
    for step, cases in made.cases.items():
        for case in cases:
            assert case.blender is not None, (step, case.label)
            if step != "pipeline":
                assert ex.blender_agrees(case, case.expected), (step, case.label)
    pipeline = made.cases["pipeline"]
    assert sum(c.blender[1] is not None for c in pipeline) == len(pipeline)  # (the pixels are on objects)
    assert before == (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.cameras), len(bpy.data.collections))


# --- the pure package ------------------------------------------------------------------------------

def test_the_exercise_package_is_pure(pb):
    """addon/lecture/exercise imports numpy, the standard library and the pure add-on only (never
    bpy, never the Blender side); tests/test_layout.py checks addon/lecture's own modules."""
    folder = Path(pb.__file__).parent / "addon" / "lecture" / "exercise"
    files = sorted(folder.glob("*.py"))
    assert files
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                assert node.level == 3 and (node.module or "") in ("", "geometry"), ast.unparse(node)
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
                for name in names:
                    first = name.split(".")[0]
                    assert first == "numpy" or first in sys.stdlib_module_names, ast.unparse(node)


def test_call_step_falls_back_to_the_reference(ex, tmp_path):
    """The viewport's call: a student's file loaded (or why not, with its line), a student's right
    answer used; a missing step, one that raises, returns NaN or a wrong shape gives the
    reference's answer and says why."""
    from types import SimpleNamespace
    args = (np.array([0.0, 0.0, -5.0]), np.array([0.0, 0.0, 1.0]), np.zeros(3), 1.0)  # t = 4 by hand
    good, why = ex.load_student(write(tmp_path, "good.py", SOLUTION), name="pickball_test_student")
    assert why is None
    call = ex.call_step(good, "ray_sphere", *args)
    assert call.student and call.answer == 4.0 and call.failure is None
    broken = write(tmp_path, "broken.py", "import numpy\n\ndef ray_sphere(:\n    pass\n")
    module, why = ex.load_student(broken, name="pickball_test_broken")
    assert module is None and why.startswith(f"{broken}, line 3: SyntaxError"), why
    assert "pickball_test_broken" not in sys.modules
    assert not (tmp_path / "__pycache__").exists()  # (nothing written beside the student's file)

    def raising(*a):
        raise ValueError("oops")

    for module, why in [(SimpleNamespace(), "missing"), (SimpleNamespace(ray_sphere=raising), "ValueError: oops"),
                        (SimpleNamespace(ray_sphere=lambda *a: float("nan")), "NaN"),
                        (SimpleNamespace(ray_sphere=lambda *a: (1.0, 2.0)), "should be a number"), (None, "missing")]:
        call = ex.call_step(module, "ray_sphere", *args)
        assert not call.student and call.answer == 4.0 and why in call.failure, call
    assert ex.call_step(None, "ray_sphere", *args, fallback=False).answer is None


def test_boundaries_accept_either_answer(ex):
    """On a boundary (within a relative 1e-9) either answer passes: worked out by hand for the hard
    cases placed exactly on one."""
    cases = {c.label: c for cs in ex.seeded_cases(3).values() for c in cs}

    def accepts(label, *answers):
        case = cases[label]
        for answer in answers:
            assert case.accepts(answer), (label, answer, case.expected, case.accepted)
        assert not case.accepts(-1.0 if case.step in ("ray_sphere", "ray_aabb") else (1.0, 0.3, 0.3, 0.4)), label

    # s = C + (0, r, 0) - 4 (1, 0, 0), d = (2, 0, 0): it touches at t = 2
    accepts("a ray that grazes the sphere", None, 2.0)
    # s on the sphere, d = (-1, 0.1, 0): (r - t)^2 + (0.1 t)^2 = r^2, so t = 0 or 2r / 1.01
    accepts("a start on the sphere, going in", 0.0, 2 * 1.5 / 1.01)
    # s = (-5, 1, 1) along +x on the box's face y = 1: it enters at x = -1 (t = 4), or misses
    accepts("a ray along a face of the box", None, 4.0)
    # (1, 1, 0) is the middle of the edge bc (u = 0); b itself is the vertex (v = 1)
    accepts("a hit on an edge", None, (1.0, 0.0, 0.5, 0.5))
    accepts("a hit on a vertex", None, (1.0, 0.0, 1.0, 0.0))


def test_check_sets_up_blender_from_a_plain_python(tmp_path, pb):
    """The README's command on a Python without bpy: scripts/setup.sh --module (its venv made
    already: nothing to install), then check re-runs under that venv and grades as before."""
    plain, env = commands.plain_python()
    student = write(tmp_path, "pickball_exercise.py", SOLUTION)
    p = subprocess.run([plain, str(commands.REPO / "scripts" / PROG), "check", str(student), "--step", "ball_point"],
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    notes = [line for line in p.stderr.splitlines() if line.startswith("exercise.py: no Blender")]
    assert len(notes) == 1 and "setup.sh --module" in notes[0], p.stderr
    assert p.stdout.startswith("Pickball exercise:") and p.stdout.rstrip().endswith("score: 10 / 10"), p.stdout
