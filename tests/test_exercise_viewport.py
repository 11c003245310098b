# SPDX-License-Identifier: GPL-3.0-or-later
"""The student's code in the viewport (issue 17): a student's exercise file loaded by its operator
(``pickball.student_load``), the pick operator then picking with the student's steps on a
viewport a live UI drew (``views``), the panel naming the step that failed (with its line) or
that differs first, the lecture's marks drawing the student's ray beside Pickball's, and a drag
turning by the student's arcball steps; a file that is missing or does not import is reported,
cancels and changes nothing; a step that never returns is stopped."""

import sys
import time
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from mathutils import Vector

from standins import Layout
from students import SOLUTION
from views import live_views, open_live_view, view_in

#: One wrong step: y not flipped (the slide's misprint taken as it is).
WRONG_CAMERA_RAY = '''

def camera_ray(x_s, y_s, w, h, n, m11, m22):
    start = np.array([n / m11 * (2 * x_s / w - 1), n / m22 * (2 * y_s / h - 1), n])
    return start, start / n
'''

#: One step that raises, on a line of its own.
RAISING_TRIANGLE = '''

def ray_triangle(s, d, a, b, c):
    return 1 / 0
'''


def write(tmp_path, text, name="pickball_exercise.py"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.fixture
def live(pb):
    """The fixtures' perspective view, no student file before or after."""
    pb.operators.student.forget()
    screen, area, region, rv3d = open_live_view("persp")
    yield pb, screen, area, region, rv3d
    pb.operators.student.forget()
    bpy.context.window_manager.pickball_show_lecture = False
    bpy.ops.wm.read_homefile(use_empty=True)


def region_xy(region, rv3d, point):
    from bpy_extras import view3d_utils
    x, y = view3d_utils.location_3d_to_region_2d(region, rv3d, Vector(point))
    return int(round(x)), int(round(y))


def click(screen, area, region, x, y):
    with bpy.context.temp_override(screen=screen, area=area, region=region):
        return bpy.ops.pickball.pick(x=x, y=y)


def panel_lines(pb, screen, area, region):
    log = []
    panel = pb.operators.lecture.PICKBALL_PT_lecture
    with bpy.context.temp_override(screen=screen, area=area, region=region):
        panel.draw(type("P", (), {"layout": Layout(log)})(), bpy.context)
    return [(text, alert) for kind, text, alert, _ in log if kind == "label"]


def test_a_wrong_step_picks_with_the_students_steps_and_is_named(live, tmp_path):
    pb, screen, area, region, rv3d = live
    student, lecture = pb.operators.student, pb.operators.lecture
    path = write(tmp_path, SOLUTION + WRONG_CAMERA_RAY)
    assert bpy.ops.pickball.student_load(filepath=path) == {"FINISHED"}
    loaded = student.active()
    assert loaded is not None and loaded.path == path and len(loaded.steps) == 10  # (every step: pick too)
    cube = bpy.data.objects["Cube"]
    x, y = region_xy(region, rv3d, cube.matrix_world.translation)
    # the student's ray goes through the point mirrored about the region's middle row: what
    # Pickball picks there is what the student's click selects
    mirrored = region.height - y
    bpy.context.window_manager.pickball_show_lecture = True
    click(screen, area, region, x, y)
    c = loaded.click
    assert c is not None and c.diverged is not None and c.diverged[0] == "camera_ray"
    assert not c.failures and "camera_ray" in c.used and "ray_triangle" in c.used
    view = pb.operators.pick.view_of(SimpleContext(region, rv3d, area))
    want = pb.operators.pick.ray_at(view, x, mirrored)
    np.testing.assert_allclose(c.ray[0], want[0], atol=1e-9)
    np.testing.assert_allclose(c.ray[1], want[1], atol=1e-9)
    assert c.ray_differs and np.linalg.norm(c.ray[1] - c.ref_ray[1]) > 1e-3
    assert c.ref_hit is not None and c.ref_hit[0] == "Cube"  # Pickball's own ray hits the cube
    picked = [o.name for o in bpy.context.selected_objects]
    student.forget()
    bpy.ops.object.select_all(action="DESELECT")
    click(screen, area, region, x, mirrored)  # Pickball's own pick at the mirrored point
    assert picked == [o.name for o in bpy.context.selected_objects]
    # loaded again: the panel names the step, the lecture draws the student's ray in its colour
    assert bpy.ops.pickball.student_load(filepath=path) == {"FINISHED"}
    click(screen, area, region, x, y)
    lecture.flush()
    lines = panel_lines(pb, screen, area, region)
    assert ("First step that differs: camera_ray", True) in lines, lines
    key, where, make = lecture._source()
    marks = make(pb.addon.lecture.marks.Eye.of_view(np.array(rv3d.view_matrix), rv3d.is_perspective))
    ray = [m for m in marks if m.part == "student ray"]
    assert len(ray) == 1 and ray[0].colour == pb.addon.lecture.style.STUDENT
    np.testing.assert_allclose(ray[0].points[0], loaded.click.ray[0], atol=1e-9)
    own = [m for m in marks if m.part == "ray"]
    assert own and own[0].colour != pb.addon.lecture.style.STUDENT


class SimpleContext:
    def __init__(self, region, rv3d, area):
        self.region, self.region_data, self.area = region, rv3d, area


def test_a_raising_step_falls_back_and_is_named_with_its_line(live, tmp_path):
    pb, screen, area, region, rv3d = live
    student = pb.operators.student
    text = SOLUTION + RAISING_TRIANGLE
    line = text.splitlines().index("    return 1 / 0") + 1
    assert bpy.ops.pickball.student_load(filepath=write(tmp_path, text)) == {"FINISHED"}
    cube = bpy.data.objects["Cube"]
    x, y = region_xy(region, rv3d, cube.matrix_world.translation)
    assert click(screen, area, region, x, y) == {"FINISHED"}
    assert [o.name for o in bpy.context.selected_objects] == ["Cube"]  # Pickball's ray_triangle, in its place
    c = student.active().click
    assert set(c.failures) == {"ray_triangle"}
    assert "ZeroDivisionError" in c.failures["ray_triangle"] and f"line {line}" in c.failures["ray_triangle"]
    assert c.diverged is None and not c.ray_differs and not c.hit_differs
    lines = panel_lines(pb, screen, area, region)
    assert (f"ray_triangle, line {line}: ZeroDivisionError: division by zero (Pickball's used)", True) in lines, \
        lines


def test_a_missing_or_broken_file_is_reported_cancels_and_changes_nothing(live, tmp_path):
    pb, screen, area, region, rv3d = live
    student = pb.operators.student
    with pytest.raises(RuntimeError, match="No such file"):
        bpy.ops.pickball.student_load(filepath=str(tmp_path / "nowhere.py"))
    assert student.active() is None
    good = write(tmp_path, SOLUTION)
    assert bpy.ops.pickball.student_load(filepath=good) == {"FINISHED"}
    before = student.active()
    broken = write(tmp_path, SOLUTION + "\ndef pick(s_w, d_w, objects)\n    return None\n", "broken.py")
    with pytest.raises(RuntimeError, match=r"does not load: .*broken\.py, line \d+: SyntaxError"):
        bpy.ops.pickball.student_load(filepath=broken)
    with pytest.raises(RuntimeError, match="No such file"):
        bpy.ops.pickball.student_load(filepath=str(tmp_path / "nowhere.py"))
    assert student.active() is before  # the file loaded before stays
    # a correct file agrees with Pickball on every step of a click
    cube = bpy.data.objects["Cube"]
    x, y = region_xy(region, rv3d, cube.matrix_world.translation)
    assert click(screen, area, region, x, y) == {"FINISHED"}
    c = student.active().click
    assert not c.failures and c.diverged is None and not c.ray_differs and not c.hit_differs
    assert [o.name for o in bpy.context.selected_objects] == ["Cube"]
    # the preferences show the file, Load/Reload and Clear, and the file loaded
    log = []
    prefs = bpy.context.preferences.addons[pb.operators.preferences.ADDON_PACKAGE].preferences
    type(prefs).draw(SimpleNamespace(layout=Layout(log), **{k: getattr(prefs, k) for k in ("pick_mode", "ball",
                                                                                          "student_file")}),
                     bpy.context)
    assert ("prop", "student_file", False, None) in log
    assert {"pickball.student_load", "pickball.student_clear"} <= {e[1] for e in log if e[0] == "op"}
    assert any(e[0] == "label" and e[1].startswith("Running pickball_exercise.py: 10 of 10 steps") for e in log), log
    assert bpy.ops.pickball.student_clear() == {"FINISHED"} and student.active() is None


@pytest.mark.parametrize("mode", ["exact", "sphere", "box"])
def test_a_correct_file_picks_as_pickball_in_every_mode_and_view(live, tmp_path, mode):
    """A correct file agrees with Pickball on every step it takes, in each pick mode (a volume
    mode asks only its volume), in a perspective view and an orthographic one (where the
    exercise's camera_ray, a centred perspective view's, is not asked: Pickball's, and said so)."""
    pb, screen, area, region, rv3d = live
    student = pb.operators.student
    assert bpy.ops.pickball.student_load(filepath=write(tmp_path, SOLUTION)) == {"FINISHED"}
    cube = bpy.data.objects["Cube"]
    for name in ("persp", "ortho"):
        if name == "ortho":
            _, data = live_views()
            area, region, rv3d = view_in(screen, next(v for v in data["views"] if v["name"] == "ortho"))
        x, y = region_xy(region, rv3d, cube.matrix_world.translation)
        bpy.ops.object.select_all(action="DESELECT")
        with bpy.context.temp_override(screen=screen, area=area, region=region):
            assert bpy.ops.pickball.pick(x=x, y=y, mode=mode) == {"FINISHED"}
        c = student.active().click
        assert [o.name for o in bpy.context.selected_objects] == ["Cube"], name
        assert not c.failures and c.diverged is None and not c.ray_differs and not c.hit_differs, (name, c)
        want = {"exact": {"ray_sphere", "ray_aabb", "ray_triangle"}, "sphere": {"ray_sphere"}, "box": {"ray_aabb"}}
        assert want[mode] <= set(c.used) and not ({"ray_sphere", "ray_aabb", "ray_triangle"} - want[mode]) & set(
            c.used), (mode, c.used)
        assert ("camera_ray" in c.skipped) == (name == "ortho") and ("camera_ray" in c.used) == (name == "persp")
        if name == "ortho":
            lines = pb.operators.student.status_lines(student.active())
            assert any(t.startswith("camera_ray: Pickball's (") and not alert for t, alert, _ in lines), lines


WRONG_AXIS_TO_OBJECT = '''

def axis_to_object(axis_ball, u, v, n_axis, rotation):
    world = axis_ball[0] * u + axis_ball[1] * v + axis_ball[2] * n_axis
    a = world @ np.linalg.inv(rotation)
    return a / np.linalg.norm(a)
'''


def test_a_drag_turns_by_the_students_arcball_steps(live, tmp_path):
    """A correct student's ball turns the object as Pickball's does; a wrong axis_to_object (the
    ball's z taken into the screen) turns it otherwise and is the first step that differs."""
    pb, screen, area, region, rv3d = live
    ex, steps = pb.addon.lecture.exercise, pb.addon.lecture.student
    view = pb.operators.pick.view_of(SimpleContext(region, rv3d, area))
    cube = bpy.data.objects["Cube"]
    w, h = view.width, view.height
    points = [(0.45 * w, 0.40 * h), (0.52 * w, 0.46 * h), (0.60 * w, 0.55 * h), (0.66 * w, 0.52 * h)]
    own, _ = _drag(pb, cube, view, None, points)
    good = steps.Student(ex.load_student(write(tmp_path, SOLUTION))[0], str(tmp_path / "pickball_exercise.py"))
    calls = []
    ball_point = good.module.ball_point
    good.module.ball_point = lambda *a: calls.append(a) or ball_point(*a)
    theirs, drag = _drag(pb, cube, view, good, points)
    # (matrix_world is float32: the two turns, equal in float64, may round a unit apart there)
    np.testing.assert_allclose(theirs, own, rtol=0, atol=1e-7)
    # the lecture's drawing of the drag asks for the points' vectors again (in a draw callback):
    # the student's code is not run again there
    asked = len(calls)
    assert asked == len(points) and [drag.ball_vector(p) for p in drag.points] and len(calls) == asked
    assert good.drag.diverged is None and not good.drag.failures
    assert {"ball_point", "axis_angle", "axis_to_object"} <= set(good.drag.used)
    path = write(tmp_path, SOLUTION + WRONG_AXIS_TO_OBJECT, "wrong.py")
    wrong = steps.Student(ex.load_student(path)[0], path)
    theirs, _ = _drag(pb, cube, view, wrong, points)
    assert wrong.drag.diverged[0] == "axis_to_object" and not np.allclose(theirs, own, atol=1e-4)


def _drag(pb, obj, view, student, points):
    """The object's world matrix after a lecture-ball drag through ``points`` (then restored)."""
    drag = pb.addon.blender.drag.ArcballDrag(obj, view, points[0], "lecture", None, student=student)
    for p in points[1:]:
        drag.move(*p)
    bpy.context.view_layer.update()
    out = np.array(obj.matrix_world)
    drag.restore()
    bpy.context.view_layer.update()
    return out, drag


# --- the live overlay's labels (issue 17, "Also, for the class") ----------------------------------

def overlaps(a, b):
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_labels_keep_out_of_an_overlapping_sidebar_and_toolbar(pb):
    """With region overlap, the toolbar, the sidebar and the header are drawn over the viewport: the
    labels' room is the part between them (each quadrant of a quad view its own); a hidden one, or none
    overlapping, takes nothing."""
    part = pb.operators.lecture_draw.visible_part
    R = SimpleNamespace
    region = R(type="WINDOW", x=0, y=0, width=1000, height=600)
    tools, ui = R(type="TOOLS", x=0, y=0, width=40, height=600), R(type="UI", x=760, y=0, width=240, height=600)
    assert part(region, [region, tools, ui]) == (40, 0, 760, 600)
    assert part(region, [region, tools, ui], overlap=False) == (0, 0, 1000, 600)
    header = R(type="HEADER", x=0, y=574, width=1000, height=26)
    assert part(region, [tools, header]) == (40, 0, 1000, 574)
    hidden = R(type="UI", x=999, y=0, width=1, height=600)
    assert part(region, [tools, hidden]) == (40, 0, 1000, 600)
    left, right = R(type="WINDOW", x=0, y=300, width=500, height=300), R(type="WINDOW", x=500, y=300, width=500,
                                                                          height=300)
    assert part(left, [tools, ui]) == (40, 0, 500, 300) and part(right, [tools, ui]) == (0, 0, 260, 300)
    # Adjust Last Operation's panel floats over a corner: labels keep off its box, hidden it takes none
    hud = R(type="HUD", x=10, y=10, width=250, height=180)
    boxes = pb.operators.lecture_draw.covering_boxes(region, [region, tools, ui, hud])
    assert boxes == [(10.0, 10.0, 260.0, 190.0)]
    assert pb.operators.lecture_draw.covering_boxes(right, [hud]) == []  # (another quadrant's corner)
    assert pb.operators.lecture_draw.covering_boxes(region, [R(type="HUD", x=10, y=10, width=1, height=1)]) == []
    got = pb.operators.lecture_draw.place_label(100.0, 100.0, 120.0, 14.0, 3.0, (40, 0, 760, 600), boxes)
    assert got is not None and not overlaps(got[2], boxes[0])
    # a label at the sidebar's edge moves in, whole
    x, y, box = pb.operators.lecture_draw.place_label(700.0, 100.0, 150.0, 14.0, 3.0, (40, 0, 760, 600), [])
    assert box[2] <= 760 and box[0] >= 40 and y == 100.0


def test_labels_that_collide_stack_and_never_cover_one_another(pb):
    """Many labels at one point (a zoomed-out view, five objects culled): each goes a line down or
    up, then to the other side, inside the region's visible part; where no room is left it is
    not drawn (None), never over another."""
    place = pb.operators.lecture_draw.place_label
    rect = (40.0, 0.0, 760.0, 600.0)
    placed = []
    for _ in range(30):
        got = place(400.0, 300.0, 120.0, 14.0, 3.0, rect, placed)
        if got is None:
            break
        placed.append(got[2])
    assert len(placed) >= 20
    for i, a in enumerate(placed):
        assert rect[0] <= a[0] and a[2] <= rect[2] and rect[1] <= a[1] and a[3] <= rect[3]
        assert not any(overlaps(a, b) for b in placed[i + 1:])
    tiny = (0.0, 0.0, 100.0, 20.0)
    first = place(10.0, 2.0, 90.0, 14.0, 3.0, tiny, [])
    assert first is not None and place(10.0, 2.0, 90.0, 14.0, 3.0, tiny, [first[2]]) is None


def test_a_label_wider_than_its_room_is_shortened_never_run_past_it(pb):
    """A quadrant's visible part narrower than a label (a small window, quad view, the sidebar
    open): the label is shortened with "…" to fit it (as Blender shortens a button's text), and
    a label that still does not fit is not drawn: none crosses the edge of its room."""
    draw = pb.operators.lecture_draw
    place, fit = draw.place_label, draw.fit_text
    rect = (40.0, 0.0, 240.0, 300.0)  # 200 pixels wide
    assert place(60.0, 100.0, 250.0, 14.0, 3.0, rect, []) is None  # wider than the room
    assert place(60.0, 100.0, 150.0, 14.0, 3.0, (40.0, 0.0, 240.0, 15.0), []) is None  # taller than it
    assert place(60.0, 100.0, 194.0, 14.0, 3.0, rect, []) is not None  # (exactly the room with its pad)

    def width(text):  # 7 pixels a character, as a fixed-width font
        return 7.0 * len(text)

    text = "Backdrop: culled (sphere and box test failed)"
    assert fit(text, 400.0, width) == text
    assert fit(text, 100.0, width) == "Backdrop: cul…"  # 14 characters, 98 pixels: the longest start that fits
    assert fit(text, 77.0, width) == "Backdrop:…"  # (a start ending in a space drops it)
    assert fit(text, 6.0, width) == ""  # not even "…"
    got = place(60.0, 100.0, width(fit(text, 194.0, width)), 14.0, 3.0, rect, [])
    assert got is not None and rect[0] <= got[2][0] and got[2][2] <= rect[2]


HANGING_TRIANGLE = '''

def ray_triangle(s, d, a, b, c):
    while True:
        pass
'''


def test_a_step_that_never_returns_is_stopped_and_named(live, tmp_path, monkeypatch):
    """A step that never returns costs its click that step (Pickball's used, the panel names it)
    after ``student.STEP_SECONDS``, instead of hanging Blender; a file whose own code never ends
    (stopped after ``LOAD_SECONDS``, here 1 s instead of 5: the limit, not its length, is tested)
    or exits does not load, and the file loaded before stays."""
    pb, screen, area, region, rv3d = live
    student, steps = pb.operators.student, pb.addon.lecture.student
    monkeypatch.setattr(steps, "LOAD_SECONDS", 1.0)
    assert bpy.ops.pickball.student_load(filepath=write(tmp_path, SOLUTION + HANGING_TRIANGLE)) == {"FINISHED"}
    cube = bpy.data.objects["Cube"]
    x, y = region_xy(region, rv3d, cube.matrix_world.translation)
    t0 = time.perf_counter()
    assert click(screen, area, region, x, y) == {"FINISHED"}
    took = time.perf_counter() - t0
    assert [o.name for o in bpy.context.selected_objects] == ["Cube"]  # Pickball's ray_triangle in its place
    c = student.active().click
    assert set(c.failures) == {"ray_triangle"} and "took longer than" in c.failures["ray_triangle"], c.failures
    assert steps.STEP_SECONDS <= took < steps.STEP_SECONDS + 10, took  # stopped once, not once per triangle
    before = student.active()
    for name, body in (("hangs.py", "while True:\n    pass\n"), ("exits.py", "import sys\nsys.exit(3)\n")):
        t0 = time.perf_counter()
        with pytest.raises(RuntimeError, match="does not load"):
            bpy.ops.pickball.student_load(filepath=write(tmp_path, SOLUTION + body, name))
        took = time.perf_counter() - t0
        assert student.active() is before
        if name == "hangs.py":
            assert steps.LOAD_SECONDS <= took < steps.LOAD_SECONDS + 10, took
    assert "pickball_exercise" not in sys.modules or sys.modules["pickball_exercise"] is before.module
