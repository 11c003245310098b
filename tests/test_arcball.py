# SPDX-License-Identifier: GPL-3.0-or-later
"""The arcball (issue #3): the lecture's formulas against mathutils, the drag on real objects
(every rotation mode, locks, parents, constraints, scale), cancel, the operator's state machine
driven by stand-in events, and scripts/arcball.py."""

import json
import math
from itertools import pairwise

import bpy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mathutils import Matrix, Quaternion, Vector

import commands
import oracle
import scenes
from scenes import make_object
from standins import drag_context, event

W, H = 640, 480


# --- the oracle: the slides' formulas, written again with mathutils ----------------------------

def slide_vector(x, y, w=W, h=H):
    return oracle.slide_vector(x, y, w, h)


def slide_rotation(points, view_matrix, constraint_world=None):
    return oracle.slide_rotation(points, W, H, view_matrix, constraint_world)


@pytest.fixture
def camera_view(pb, clean_scene):
    return scenes.camera_view(pb, clean_scene, W, H, render_size=True)


DRAG = [(300, 200), (330, 215), (370, 240), (420, 250), (470, 300), (600, 420)]


def drag_along(pb, obj, view, points=DRAG, **kw):
    """Drag ``obj`` through ``points`` (screen, y down); returns (world before, world after)."""
    before = world(obj)
    drag = pb.addon.blender.drag.ArcballDrag(obj, view, points[0], **kw)
    for p in points[1:]:
        drag.move(*p)
    return before, world(obj), drag


def world(obj):
    bpy.context.view_layer.update()
    return np.array(obj.matrix_world)


# --- pure math ---------------------------------------------------------------------------------

def test_slide_steps_against_mathutils(pb, rng):
    """normalize_to_square, project_to_sphere and rotation_between are the slides' formulas, and
    the rotation between two ball vectors is mathutils' rotation_difference."""
    ab = pb.addon.arcball
    assert ab.normalize_to_square(0, 0, W, H).tolist() == [-1, 1]        # top-left
    assert ab.normalize_to_square(W, H, W, H).tolist() == [1, -1]        # bottom-right
    assert ab.project_to_sphere([0, 0]).tolist() == [0, 0, 1]
    np.testing.assert_allclose(ab.project_to_sphere([3, 4]), [0.6, 0.8, 0])  # outside: the rim
    for _ in range(500):
        p, q = rng.uniform(-50, [W + 50, H + 50], (2, 2))
        _, _, v_i, v_j, axis, angle = ab.lecture_step(p, q, W, H)
        np.testing.assert_allclose(v_i, slide_vector(*p), atol=1e-6)  # mathutils is float32
        theirs = Vector(v_i).rotation_difference(Vector(v_j))  # float32: its axis is loose at small angles
        if angle > 1e-2:
            np.testing.assert_allclose(axis, np.array(theirs.axis.normalized()), atol=1e-4)
        np.testing.assert_allclose(np.array(theirs @ Vector(v_i)), v_j, atol=5e-4)
        assert angle == pytest.approx(theirs.angle, abs=1e-4)  # float32 acos near 1
        np.testing.assert_allclose(ab.rotate_vector(ab.quaternion(axis, angle), v_i), v_j, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-100, 740), st.floats(-100, 580)), min_size=2, max_size=8))
def test_property_shoemake_is_path_independent_and_twice_the_arc(pb, points):
    """Shoemake's quaternion depends on the start and end only and turns v_0 by twice the arc."""
    ab = pb.addon.arcball
    c, r = (320.0, 240.0), 150.0
    v0, v1 = ab.ball_point(*points[0], c, r), ab.ball_point(*points[-1], c, r)
    q = ab.shoemake_quaternion(v0, v1)
    axis, angle = ab.axis_angle(q)
    arc = math.acos(max(-1, min(1, float(v0 @ v1))))
    assert angle == pytest.approx(2 * arc, abs=1e-6) or angle == pytest.approx(2 * math.pi - 2 * arc, abs=1e-6)
    assert not np.isnan(q).any()


# --- the drag on objects -----------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["XYZ", "ZXY", "YZX", "QUATERNION", "AXIS_ANGLE"])
def test_drag_turns_the_object_as_the_slides_say(pb, camera_view, mode):
    """For each rotation mode: the new world rotation is the slides' rotation after the old one,
    about the object's own origin: location and scale unchanged."""
    obj = make_object(mode=mode, scale=(1.5, 0.7, 1.1))
    before, after, drag = drag_along(pb, obj, camera_view)
    q = slide_rotation(DRAG, camera_view.view_matrix)
    expect = np.array(q.to_matrix()) @ before[:3, :3]
    np.testing.assert_allclose(after[:3, :3], expect, atol=2e-5)
    np.testing.assert_allclose(after[:3, 3], before[:3, 3], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(after[:3, :3], axis=0), [1.5, 0.7, 1.1], atol=1e-5)
    assert len(drag.steps) == len(DRAG) - 1
    # steps: each camera axis is v_i × v_j normalised; the object axis is it in object space
    for (p, r), (axis_c, axis_o, angle) in zip(pairwise(DRAG), drag.steps, strict=True):
        vi, vj = slide_vector(*p), slide_vector(*r)
        np.testing.assert_allclose(axis_c, np.array(vi.cross(vj).normalized()), atol=1e-6)
        assert angle == pytest.approx(vi.angle(vj), abs=1e-6)
        assert np.linalg.norm(axis_o) == pytest.approx(1.0)


def test_no_shear_under_non_uniform_scale_and_mirror(pb, camera_view):
    obj = make_object(scale=(2.0, -0.5, 0.8))
    m = drag_along(pb, obj, camera_view)[1][:3, :3]
    cols = m / np.linalg.norm(m, axis=0)
    np.testing.assert_allclose(cols.T @ cols, np.eye(3), atol=1e-6)  # still rotation · scale
    np.testing.assert_allclose(np.linalg.norm(m, axis=0), [2.0, 0.5, 0.8], atol=1e-5)
    assert tuple(obj.scale) == pytest.approx((2.0, -0.5, 0.8))


def test_parented_and_constrained(pb, camera_view):
    """Under a rotated, uniformly scaled parent and a Copy Location constraint, the object still
    turns by the slides' world rotation about its own origin."""
    parent = bpy.data.objects.new("Parent", None)
    bpy.context.scene.collection.objects.link(parent)
    parent.location = (1, 2, 0.5)
    parent.rotation_euler = (0.4, 0.2, -0.7)
    parent.scale = (1.7, 1.7, 1.7)
    target = bpy.data.objects.new("Target", None)
    bpy.context.scene.collection.objects.link(target)
    target.location = (-1, 0.5, 0.2)
    obj = make_object(scale=(1.0, 0.8, 1.2))
    obj.parent = parent
    con = obj.constraints.new("COPY_LOCATION")
    con.target, con.use_offset = target, True
    before, after, _ = drag_along(pb, obj, camera_view)
    q = slide_rotation(DRAG, camera_view.view_matrix)
    np.testing.assert_allclose(after[:3, :3], np.array(q.to_matrix()) @ before[:3, :3], atol=2e-5)
    np.testing.assert_allclose(after[:3, 3], before[:3, 3], atol=1e-5)


def test_cancel_restores_bit_for_bit(pb, camera_view):
    for mode in ("XYZ", "QUATERNION", "AXIS_ANGLE"):
        obj = make_object(name=f"c_{mode}", mode=mode)
        saved = (tuple(obj.rotation_euler), tuple(obj.rotation_quaternion), tuple(obj.rotation_axis_angle))
        matrix = [tuple(r) for r in obj.matrix_world]
        drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0])
        for p in DRAG[1:]:
            drag.move(*p)
        assert [tuple(r) for r in world_matrix_rows(obj)] != matrix
        drag.restore()
        assert (tuple(obj.rotation_euler), tuple(obj.rotation_quaternion), tuple(obj.rotation_axis_angle)) == saved
        assert [tuple(r) for r in world_matrix_rows(obj)] == matrix


def world_matrix_rows(obj):
    bpy.context.view_layer.update()
    return obj.matrix_world


def test_lock_rotation(pb, camera_view):
    obj = make_object()
    obj.lock_rotation = (True, False, True)
    start = tuple(obj.rotation_euler)
    drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0])
    for p in DRAG[1:]:
        drag.move(*p)
    assert obj.rotation_euler[0] == start[0] and obj.rotation_euler[2] == start[2]
    assert obj.rotation_euler[1] != start[1]


def test_euler_continuity_over_a_long_drag(pb, camera_view):
    """Many turns in one drag: the Euler angles stay continuous (no jumps of 2π between steps)."""
    obj = make_object()
    drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, (100, 240))
    last = np.array(obj.rotation_euler)
    for k in range(200):
        drag.move(100 + 440 * (0.5 - 0.5 * math.cos(k / 10)), 240 + 100 * math.sin(k / 7))
        now = np.array(obj.rotation_euler)
        assert np.abs(now - last).max() < 1.0, k
        last = now


@pytest.mark.parametrize("space", ["GLOBAL", "LOCAL"])
def test_constraint_axis(pb, camera_view, space):
    """X pressed (once: world X, twice: the object's X): the object turns about that axis only."""
    obj = make_object(rotation=(0.5, 0.9, -0.4))
    before = world(obj)
    drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0])
    drag.set_constraint(0)
    if space == "LOCAL":
        drag.set_constraint(0)
    assert drag.constraint == (0, space)
    for p in DRAG[1:]:
        drag.move(*p)
    after = world(obj)
    turn = after[:3, :3] @ np.linalg.inv(before[:3, :3])
    axis_expected = np.array([1.0, 0, 0]) if space == "GLOBAL" else before[:3, 0] / np.linalg.norm(before[:3, 0])
    np.testing.assert_allclose(turn @ axis_expected, axis_expected, atol=1e-5)  # the axis is fixed
    assert abs(np.degrees(np.arccos((np.trace(turn) - 1) / 2))) > 5  # and it did turn
    constraint_w = [1, 0, 0] if space == "GLOBAL" else axis_expected
    q = slide_rotation(DRAG, camera_view.view_matrix, constraint_w)
    np.testing.assert_allclose(turn, np.array(q.to_matrix()), atol=2e-5)
    drag.set_constraint(0) if space == "LOCAL" else (drag.set_constraint(0), drag.set_constraint(0))
    assert drag.constraint is None


def test_snap_and_precision(pb, camera_view):
    obj = make_object()
    drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0])
    for p in DRAG[1:]:
        drag.move(*p)
    drag.set_snap(True)
    _, angle = drag.total_object()
    assert math.degrees(angle) / 5 == pytest.approx(round(math.degrees(angle) / 5), abs=1e-9)
    # precision: a tenth of the mouse motion
    obj2 = make_object(name="p")
    fine = pb.addon.blender.drag.ArcballDrag(obj2, camera_view, (300, 200))
    fine.precision = True
    fine.move(400, 300)
    np.testing.assert_allclose(fine.points[-1], [310, 210])


def test_shoemake_ball_on_the_object(pb, camera_view):
    """Shoemake's ball is centred on the object's projected origin; the rotation depends only on
    the drag's start and end."""
    obj = make_object()
    geo = pb.addon.blender.meshes.read_geometry(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    drag = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0], "shoemake", geo)
    from bpy_extras.object_utils import world_to_camera_view
    u, v, _ = world_to_camera_view(bpy.context.scene, bpy.context.scene.camera, obj.matrix_world.translation)
    np.testing.assert_allclose(drag.centre, [u * W, (1 - v) * H], atol=1e-3)
    assert 20 < drag.radius < 400
    for p in DRAG[1:]:
        drag.move(*p)
    end = world(obj)
    drag.restore()
    bpy.context.view_layer.update()  # (a new drag reads the evaluated world matrix)
    other = pb.addon.blender.drag.ArcballDrag(obj, camera_view, DRAG[0], "shoemake", geo)
    other.move(10, 470)
    other.move(*DRAG[-1])
    np.testing.assert_allclose(world(obj), end, atol=1e-6)


# --- the operator's state machine, with stand-in events ----------------------------------------

@pytest.fixture
def session(pb, camera_view):
    obj = make_object()
    context = drag_context(bpy.context.scene)
    s = pb.operators.rotate.DragSession(context, obj, None, camera_view, (300, 280), "lecture", 3)
    return s, context, obj


def test_press_release_without_motion_only_picks(pb, session):
    s, context, obj = session
    saved = tuple(obj.rotation_euler)
    assert s.handle(context, event("MOUSEMOVE", x=301, y=281)) == {"RUNNING_MODAL"}
    assert not s.dragging
    assert s.handle(context, event("MIDDLEMOUSE", "PRESS")) == {"PASS_THROUGH"}
    assert s.handle(context, event("LEFTMOUSE", "RELEASE", 301, 281)) == {"FINISHED"}
    assert tuple(obj.rotation_euler) == saved


def test_drag_confirm_header_autokey_and_cleanup(pb, session):
    s, context, obj = session
    context.scene.tool_settings.use_keyframe_insert_auto = True
    try:
        for x, y in [(310, 285), (340, 300), (380, 330)]:
            assert s.handle(context, event("MOUSEMOVE", x=x, y=y)) == {"RUNNING_MODAL"}
        assert s.dragging
        assert s.handle(context, event("MIDDLEMOUSE", "PRESS")) == {"RUNNING_MODAL"}  # no navigation mid-drag
        assert "Arcball (lecture)" in context.area.calls[-1] and "°" in context.area.calls[-1]
        assert s.handle(context, event("LEFTMOUSE", "RELEASE", 380, 330)) == {"FINISHED"}
        assert obj.animation_data and obj.animation_data.action
    finally:
        context.scene.tool_settings.use_keyframe_insert_auto = False
    s.end()
    assert context.area.calls[-1] is None and context.workspace.calls[-1] is None
    assert pb.operators.overlay.handlers() == []
    # the rotation is the slides' for the positions the drag used (region y up -> screen y down)
    used = [(x, H - y) for x, y in [(300, 280), (310, 285), (340, 300), (380, 330)]]
    np.testing.assert_allclose(np.array(s.drag.points), used)


def test_escape_and_right_click_cancel_exactly(pb, session):
    s, context, obj = session
    saved = (tuple(obj.rotation_euler), [tuple(r) for r in obj.matrix_world])
    s.handle(context, event("MOUSEMOVE", x=350, y=300))
    s.handle(context, event("X", "PRESS"))
    s.handle(context, event("LEFT_CTRL", "PRESS"))
    s.handle(context, event("MOUSEMOVE", x=390, y=330, ctrl=True))
    assert s.drag.constraint == (0, "GLOBAL") and s.drag.snap
    assert tuple(obj.rotation_euler) != saved[0]
    assert s.handle(context, event("ESC", "PRESS")) == {"CANCELLED"}
    bpy.context.view_layer.update()
    assert (tuple(obj.rotation_euler), [tuple(r) for r in obj.matrix_world]) == saved
    s2 = pb.operators.rotate.DragSession(context, obj, None, s.view, (300, 280), "lecture", 3)
    s2.handle(context, event("MOUSEMOVE", x=350, y=300))
    assert s2.handle(context, event("RIGHTMOUSE", "PRESS")) == {"CANCELLED"}
    assert tuple(obj.rotation_euler) == saved[0]


def test_object_gone_mid_drag(pb, session):
    s, context, obj = session
    s.handle(context, event("MOUSEMOVE", x=350, y=300))
    bpy.data.objects.remove(obj)
    with pytest.raises(ReferenceError):
        s.handle(context, event("MOUSEMOVE", x=360, y=310))
    s.end()  # the operator ends the session: nothing left behind
    assert pb.operators.overlay.handlers() == []


# --- scripts/arcball.py ------------------------------------------------------------------------

def run_arcball(args, blend):
    return commands.run("arcball.py", args, blend)


def test_arcball_script(pb, camera_view, tmp_path):
    """The command line gives the same rotation as the slides and the operator's code path, and
    saves it; errors are one line, exit 2."""
    obj = make_object(scale=(1.2, 0.9, 1.0))
    before = world(obj)
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    out_blend = tmp_path / "turned.blend"
    args = ["--object", "Obj", "--drag", *[str(c) for p in DRAG for c in p], "--save", str(out_blend)]
    code, out, err = run_arcball(args, blend)
    assert code == 0, err
    (line,) = out.splitlines()
    result = json.loads(line)
    assert result["object"] == "Obj" and len(result["steps"]) == len(DRAG) - 1
    q = slide_rotation(DRAG, camera_view.view_matrix)
    m = np.array(result["matrix_world"])
    np.testing.assert_allclose(m[:3, :3], np.array(q.to_matrix()) @ before[:3, :3], atol=2e-5)
    expect_q = Quaternion(result["rotation_quaternion"])
    assert abs(expect_q.dot(Matrix(m.tolist()).to_quaternion())) == pytest.approx(1.0, abs=1e-6)
    for step, (p, r) in zip(result["steps"], pairwise(DRAG), strict=True):
        assert step["angle"] == pytest.approx(slide_vector(*p).angle(slide_vector(*r)), abs=1e-6)
        assert set(step) == {"axis_camera", "axis_object", "angle"}
    bpy.ops.wm.open_mainfile(filepath=str(out_blend))
    np.testing.assert_allclose(np.array(bpy.data.objects["Obj"].matrix_world), m, atol=1e-6)
    # the Shoemake ball through the command line
    code, out, err = run_arcball(["--object", "Obj", "--ball", "shoemake", "--drag", "300", "200", "400", "260"], blend)
    assert code == 0, err
    for args, message in [(["--object", "Nope", "--drag", "1", "2", "3", "4"], "no object named 'Nope'"),
                          (["--object", "Obj", "--drag", "1", "2", "3"], "pairs of numbers"),
                          (["--object", "Obj", "--drag", "1", "nan", "3", "4"], "not a finite number"),
                          (["--object", "Obj", "--ball", "round", "--drag", "1", "2", "3", "4"], "invalid choice"),
                          (["--object", "Obj", "--camera", "Obj", "--drag", "1", "2", "3", "4"], "not a camera")]:
        code, out, err = run_arcball(args, blend)
        assert code == 2 and out == "" and "Traceback" not in err, (args, err)
        assert message in err and "arcball.py: error:" in err, err
