# SPDX-License-Identifier: GPL-3.0-or-later
"""A drag that ends some other way than release or Esc (issue #9, part 7), driven as test_arcball
drives the operator's session, with stand-in events: undo keys swallowed, ``end_session``
restoring exactly and removing everything, the undo and load handlers, the object deleted,
the add-on disabled mid-drag; and auto-keying's mode and key type.  The real UI's versions
(a file load, a deletion, undo and disabling from timers, auto-keying and Esc) are scenarios of
``tests/ui/drive_tool.py``."""

import addon_utils
import bpy
import pytest

from scenes import camera_view, make_object, snapshot
from standins import Recorder, drag_context, event

MODULE = "bl_ext.user_default.pickball"
W, H = 640, 480


def fcurves(action):
    """An action's F-curves: its own (Blender 4.2, 4.3) or its layers' (layered actions, 4.4+)."""
    if hasattr(action, "fcurves"):
        return list(action.fcurves)
    return [fc for layer in action.layers for strip in layer.strips for bag in strip.channelbags
            for fc in bag.fcurves]


@pytest.fixture
def running(pb, clean_scene):
    """A drag in progress on a monkey, as the operator's running session."""
    view = camera_view(pb, clean_scene, W, H)
    obj = make_object()
    rotate = pb.operators.rotate
    context = drag_context(clean_scene)
    s = rotate.DragSession(context, obj, None, view, (300, 280), "lecture", 3)
    rotate.PICKBALL_OT_arcball_rotate._session = s
    saved = snapshot(obj)
    for x, y in [(310, 285), (340, 300), (380, 330)]:
        assert s.handle(context, event("MOUSEMOVE", x=x, y=y)) == {"RUNNING_MODAL"}
    assert s.dragging and snapshot(obj) != saved
    yield s, context, obj, saved
    rotate.end_session()


def test_undo_and_redo_keys_are_swallowed_never_a_constraint(running):
    s, context, obj, _ = running
    mid = snapshot(obj)
    for kind, mods in (("Z", {"ctrl": True}), ("Z", {"ctrl": True, "shift": True}), ("Y", {"ctrl": True}),
                       ("Z", {"oskey": True})):
        assert s.handle(context, event(kind, "PRESS", **mods)) == {"RUNNING_MODAL"}
        assert s.drag.constraint is None and snapshot(obj) == mid
    assert s.handle(context, event("Z", "PRESS")) == {"RUNNING_MODAL"}
    assert s.drag.constraint == (2, "GLOBAL")


def test_timer_events_pass_through(running):
    s, context, obj, _ = running
    mid = snapshot(obj)
    assert s.handle(context, event("TIMER")) == {"PASS_THROUGH"}
    assert snapshot(obj) == mid


def test_end_session_restores_exactly_and_removes_everything(pb, running):
    s, context, obj, saved = running
    rotate, overlay = pb.operators.rotate, pb.operators.overlay
    wm = Recorder()
    s.timer = (wm, "the timer")
    rotate.end_session()
    assert snapshot(obj) == saved
    assert context.area.calls[-1] is None and context.workspace.calls[-1] is None
    assert wm.calls == [("timer removed", "the timer")] and s.timer is None
    assert rotate.PICKBALL_OT_arcball_rotate._session is None and overlay.handlers() == []
    rotate.end_session()  # again: nothing to do
    assert wm.calls == [("timer removed", "the timer")]


@pytest.mark.parametrize("name", ["undo_pre", "redo_pre", "load_pre"])
def test_undo_redo_and_load_end_the_drag_first(pb, running, name):
    s, context, obj, saved = running
    handlers = [h for h in getattr(bpy.app.handlers, name) if h.__module__ == pb.operators.__name__]
    assert len(handlers) == 1
    handlers[0]()
    assert snapshot(obj) == saved
    assert pb.operators.rotate.PICKBALL_OT_arcball_rotate._session is None
    assert context.area.calls[-1] is None and context.workspace.calls[-1] is None


def test_object_deleted_mid_drag(pb, running):
    s, context, obj, _ = running
    overlay = pb.operators.overlay
    overlay._state["drag"] = {"drag": s.drag, "height": H, "where": (None, None)}
    bpy.data.objects.remove(obj)
    overlay._draw_drag_3d()  # draws nothing, raises nothing: the object is gone
    with pytest.raises(ReferenceError):
        s.handle(context, event("TIMER"))
    pb.operators.rotate.end_session()
    assert overlay.handlers() == [] and context.area.calls[-1] is None


def test_disabling_mid_drag_restores_the_object(pb, running):
    s, context, obj, saved = running
    rotate = pb.operators.rotate
    try:
        addon_utils.disable(MODULE, default_set=True)
        assert snapshot(obj) == saved
        assert rotate.PICKBALL_OT_arcball_rotate._session is None
        assert context.area.calls[-1] is None and context.workspace.calls[-1] is None
    finally:
        addon_utils.enable(MODULE, default_set=True)
    assert MODULE in bpy.context.preferences.addons


def test_auto_keying_replace_mode_and_key_type(running):
    s, context, obj, _ = running
    settings = context.scene.tool_settings
    settings.use_keyframe_insert_auto = True
    try:
        settings.auto_keying_mode = "REPLACE_KEYS"
        assert s.drag.keyframe_if_auto(context.scene)
        action = obj.animation_data.action if obj.animation_data else None
        assert action is None or fcurves(action) == []  # no key to replace: none inserted
        settings.auto_keying_mode = "ADD_REPLACE_KEYS"
        settings.keyframe_type = "BREAKDOWN"
        assert s.drag.keyframe_if_auto(context.scene)
        curves = [fc for fc in fcurves(obj.animation_data.action) if fc.data_path == "rotation_euler"]
        assert len(curves) == 3
        assert [k.type for fc in curves for k in fc.keyframe_points] == ["BREAKDOWN"] * 3
    finally:
        settings.use_keyframe_insert_auto = False
        settings.auto_keying_mode = "ADD_REPLACE_KEYS"
        settings.keyframe_type = "KEYFRAME"
