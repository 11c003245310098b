# SPDX-License-Identifier: GPL-3.0-or-later
"""``pickball.arcball_rotate``: press on an object to pick and grab it, drag to turn it with the
lecture's arcball, release to confirm; Esc or right-click restores it exactly.  Typed digits set
the angle (degrees) about the current or constrained axis, as in Blender's Rotate.

The turn is recorded as the operator's properties (the world axis and the angle, the constraint
and its orientation, the ball, the object and what the press did to the selection), and
``execute()`` applies them: so Adjust Last Operation (F9) shows and edits the turn, Repeat Last
(Shift+R) repeats it, and scripts call ``bpy.ops.pickball.arcball_rotate(axis=..., angle=...)`` as
they call ``transform.rotate``.  A confirmed drag ends with the same code that execute() runs, on
the recorded (float32) values: execute() with them gives the drag's result bit for bit.

A drag ends in one place, ``DragSession.end``, whatever ends it: release, Esc, an error, the
object deleted (a timer checks for that even while the mouse rests), Blender removing the modal
handler (``cancel``: a file load, the window closed), or ``end_session`` from outside (a file load,
an undo run by a script, unregister), which restores the object first.  Undo and redo keys
(Ctrl+Z, Ctrl+Shift+Z) are swallowed while the operator runs, as Blender's own Rotate does.

The operator is thin: ``DragSession`` turns events into calls on ``addon.drag.ArcballDrag`` (the
code path ``scripts/arcball.py`` shares) and on the overlay; it is a plain class, so the tests
drive it with stand-in events.
"""

import math
import traceback

import bpy
import numpy as np

from ..addon import conventions
from ..addon.blender import drag as dragging
from . import overlay, pick, preferences, reports, student

NAVIGATION = {"MIDDLEMOUSE", "WHEELUPMOUSE", "WHEELDOWNMOUSE", "WHEELINMOUSE", "WHEELOUTMOUSE",
              "TRACKPADPAN", "TRACKPADZOOM", "NDOF_MOTION", "NDOF_BUTTON_MENU"}
AXES = {"X": 0, "Y": 1, "Z": 2}
WATCH_SECONDS = 0.1  # the modal timer: a deleted object ends the drag even while the mouse rests
#: The status bar while dragging, as Blender's transforms draw it: (key icons, what they do).
STATUS_KEYS = (
    (("MOUSE_LMB", "EVENT_RETURN"), "Confirm"),
    (("EVENT_ESC", "MOUSE_RMB"), "Cancel"),
    (("EVENT_X", "EVENT_Y", "EVENT_Z"), "Axis (again: local, again: free)"),
    (("EVENT_CTRL",), "Snap 5°"),
    (("EVENT_SHIFT",), "Precision"),
    (("EVENT_ZEROKEY", "EVENT_NINEKEY", "EVENT_MINUS"), "Type the angle"),
    (("EVENT_BACKSPACE",), "Edit it"),
)
CONSTRAINT_ITEMS = [
    ("NONE", "None", "Turn about Axis"),
    ("X", "X", "Turn about the orientation's X axis (Axis is not used)"),
    ("Y", "Y", "Turn about the orientation's Y axis (Axis is not used)"),
    ("Z", "Z", "Turn about the orientation's Z axis (Axis is not used)"),
]
ORIENT_ITEMS = [
    ("GLOBAL", "Global", "The world's axes"),
    ("LOCAL", "Local", "The object's own axes, as they were before the turn"),
]


class DragSession:
    """The modal state after a press on an object: waiting for motion, then dragging."""

    def __init__(self, context, obj, hit, view, press_xy, ball, threshold, held=True, cycle_mode=None):
        self.obj = obj
        self.view = view
        self.press = press_xy  # region coordinates
        self.threshold = threshold
        # held: started by a press (the tool), confirmed on release.  Otherwise (menu, F3 search)
        # the drag follows the mouse at once and a click or Enter confirms, as Blender's Rotate.
        self.held = held
        self.dragging = not held
        # a press at the spot of the last click keeps the active object (it may be dragged); if
        # it is released without a drag, the click cycles to the object behind (pick mode given)
        self.cycle_mode = cycle_mode
        self.cycled = None  # the release's pick.Pick, when it cycled
        self.recorded = None  # the confirmed turn, as the operator's properties (``confirm``)
        self.drag = dragging.ArcballDrag(obj, view, self.screen(*press_xy), ball,
                                         hit.item.geometry if hit is not None and hit.item else None,
                                         student=student.active())
        self.context_area = context.area
        self.workspace = context.workspace
        window = getattr(context, "window", None)
        self.window = window.as_pointer() if window is not None else None
        self.timer = None  # (window manager, timer) once the operator adds its modal timer

    def screen(self, x, y):
        return conventions.screen_from_region(x, y, self.view.height)

    def handle(self, context, event):
        """One event: returns the operator's result set."""
        self.obj.name  # noqa: B018 -- raises ReferenceError if the object is gone
        kind, value = event.type, event.value
        if kind == "TIMER":  # the operator's watch (the line above) or someone else's timer
            return {"PASS_THROUGH"}
        if kind in {"ESC", "RIGHTMOUSE"} and value == "PRESS":
            self.drag.restore()
            return {"CANCELLED"}
        if (kind == "LEFTMOUSE" and value == ("RELEASE" if self.held else "PRESS")) or \
                (kind in {"RET", "NUMPAD_ENTER"} and value == "PRESS"):
            if self.dragging:
                self.confirm(context)
            elif self.cycle_mode:
                self.cycled = pick.pick_at(context, *self.press, mode=self.cycle_mode, cycle="next")
            return {"FINISHED"}
        if kind in NAVIGATION and not self.dragging:
            return {"PASS_THROUGH"}
        if value == "PRESS" and self.drag.type_key(kind, getattr(event, "unicode", "") or "", event.ctrl,
                                                   event.shift):
            if not self.dragging:  # a number typed before any motion: the drag starts here
                self.start(context)
            self.update(context)
            return {"RUNNING_MODAL"}
        if kind in AXES and value == "PRESS":
            # Ctrl+Z, Ctrl+Shift+Z, Ctrl+Y (Cmd on a Mac): undo and redo, swallowed (below) as
            # Blender's Rotate does, never a constraint; only the bare key constrains
            if not (event.ctrl or getattr(event, "oskey", False)):
                self.drag.set_constraint(AXES[kind])
                self.update(context)
        elif kind in {"LEFT_CTRL", "RIGHT_CTRL", "OSKEY"} and value in {"PRESS", "RELEASE"}:
            self.drag.set_snap(value == "PRESS")
            self.update(context)
        elif kind in {"LEFT_SHIFT", "RIGHT_SHIFT"} and value in {"PRESS", "RELEASE"}:
            self.drag.precision = value == "PRESS"
            self.update(context)
        elif kind in {"MOUSEMOVE", "INBETWEEN_MOUSEMOVE"}:
            x, y = event.mouse_region_x, event.mouse_region_y
            if not self.dragging:
                if max(abs(x - self.press[0]), abs(y - self.press[1])) < self.threshold:
                    return {"RUNNING_MODAL"}
                self.start(context)
            self.drag.snap = bool(event.ctrl)
            self.drag.move(*self.screen(x, y))
            self.update(context)
        return {"RUNNING_MODAL"}

    def start(self, context):
        """The press becomes a drag: the ball, the arc and the axis drawn."""
        self.dragging = True
        overlay.show_pick(context, None)  # the press's markers would not turn with it
        overlay.show_drag(context, self.drag, self.view.height)

    def update(self, context):
        if self.dragging and self.context_area:
            self.context_area.header_text_set(self.drag.header())
            self.context_area.tag_redraw()

    def confirm(self, context):
        """A confirmed drag: the turn as the operator records it (``recorded``: its properties,
        float32 as Blender stores them), and the object turned by exactly those values from its
        state before the drag, as execute() turns it; then auto-keying."""
        axis, angle = self.drag.turn_world()
        constraint = self.drag.constraint
        self.recorded = {"axis": tuple(float(np.float32(a)) for a in axis), "angle": float(np.float32(angle)),
                         "constraint": "XYZ"[constraint[0]] if constraint else "NONE",
                         "orient_type": constraint[1] if constraint else "GLOBAL"}
        self.drag.restore()
        apply_turn(self.drag.turn, **self.recorded)
        self.drag.turn.keyframe_if_auto(context.scene)

    def end(self, restore=False, record=True):
        """Remove everything the session put up: header, status text, overlays, the modal timer;
        restore: put the object back as it was before the drag (if it is still there); record:
        keep the drag's report for the panel.  Every way a drag ends comes here, once."""
        try:
            self.obj.name  # noqa: B018 -- raises ReferenceError if the object is gone
            alive = True
        except ReferenceError:
            alive = False
        if restore and alive:
            self.drag.restore()
        if record and self.dragging:
            reports.record_drag(self.drag)  # the sidebar's report of the drag
        if self.timer is not None:
            wm, timer = self.timer
            self.timer = None
            try:
                wm.event_timer_remove(timer)
            except (ReferenceError, ValueError):
                pass
        if self.context_area:
            try:
                self.context_area.header_text_set(None)
            except ReferenceError:
                pass
        if self.workspace:
            try:
                self.workspace.status_text_set(None)
            except ReferenceError:
                pass
        if self.dragging:
            overlay.clear()  # the pick markers too: the object has turned away from them
        else:  # a click: the pick markers stay for their few seconds
            overlay.end_drag()


def draw_status(header, context):
    """The status bar while dragging (``WorkSpace.status_text_set`` with a function, as Blender's
    transforms show it): each key's icon and what it does.  Other windows keep their own."""
    session = PICKBALL_OT_arcball_rotate._session
    window = getattr(context, "window", None)
    original = getattr(bpy.types.STATUSBAR_HT_header, "_draw_orig", None)
    if session is None or (window is not None and session.window not in (None, window.as_pointer())):
        if original is not None:
            original(header, context)
        return
    row = header.layout.row(align=True)
    for icons, text in STATUS_KEYS:
        for icon in icons[:-1]:
            row.label(text="", icon=icon)
        row.label(text=text, icon=icons[-1])
        row.separator(factor=2.0)


def fresh_matrices(context, obj):
    """The object's matrix_world as its own properties say now, before a turn reads its frame from
    it: the object tagged and the depsgraph evaluated.  (Blender 4.3 can leave an object's evaluated
    transform one step stale after an undo to a step a script pushed: the drag's frame would then
    carry a rotation that is not there; found by tests/ui/drive_tool.py.)"""
    obj.update_tag(refresh={"OBJECT"})
    context.evaluated_depsgraph_get()


def apply_turn(turn, axis, angle, constraint="NONE", orient_type="GLOBAL"):
    """Turn ``turn``'s object as the operator's properties say (``drag.turn_axis``); an angle of 0
    leaves the rotation as it is.  ValueError for an axis or angle that is no turn."""
    if not math.isfinite(angle):
        raise ValueError("the angle must be a finite number")
    axis_w = dragging.turn_axis(turn, axis, constraint, orient_type)
    if angle != 0.0:
        turn.apply_world(axis_w, angle)


class PICKBALL_OT_arcball_rotate(bpy.types.Operator):
    """Pick the object under the mouse and turn it with the lecture's arcball while dragging
    (X/Y/Z constrain, Ctrl snaps, Shift for precision, digits type the angle; Esc restores).
    With values (axis, angle), turn the object about its origin as Adjust Last Operation and
    Repeat Last do"""

    bl_idname = "pickball.arcball_rotate"
    bl_label = "Pickball Arcball Rotate"
    bl_options = {"REGISTER", "UNDO", "BLOCKING"}

    ball: bpy.props.EnumProperty(name="Arcball", description="Which arcball a drag turns with",
                                 items=preferences.BALL_ITEMS, default="lecture")
    mode: bpy.props.EnumProperty(name="Pick Mode", description="How the press's picking ray is tested "
                                 "against each object", items=preferences.MODE_ITEMS, default="exact")
    axis: bpy.props.FloatVectorProperty(
        name="Axis", description="The turn's axis in world space, through the object's origin (without a "
        "constraint)", size=3, subtype="XYZ", default=(0.0, 0.0, 1.0), options={"SKIP_SAVE"})
    angle: bpy.props.FloatProperty(
        name="Angle", description="The turn's angle about the axis (counterclockwise looking down the axis)",
        subtype="ANGLE", default=0.0, options={"SKIP_SAVE"})
    constraint: bpy.props.EnumProperty(
        name="Constraint", description="Turn about one axis of the orientation instead of Axis",
        items=CONSTRAINT_ITEMS, default="NONE", options={"SKIP_SAVE"})
    orient_type: bpy.props.EnumProperty(
        name="Orientation", description="The axes a constraint takes", items=ORIENT_ITEMS, default="GLOBAL",
        options={"SKIP_SAVE"})
    object: bpy.props.StringProperty(
        name="Object", description="The object to turn (empty: the active object)", options={"SKIP_SAVE"})
    selection: bpy.props.EnumProperty(
        name="Selection", description="What the press did to the selection, done again before the turn",
        items=pick.SELECTION_ITEMS, default="KEEP", options={"SKIP_SAVE"})

    _session = None  # the running session, if any (file load and unregister end it)

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def draw(self, context):
        """Adjust Last Operation: the turn (the ball and pick mode are the tool's settings)."""
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        col.prop(self, "angle")
        sub = col.column()
        sub.active = self.constraint == "NONE"
        sub.prop(self, "axis")
        col.prop(self, "constraint")
        sub = col.column()
        sub.active = self.constraint != "NONE"
        sub.prop(self, "orient_type")
        col.prop_search(self, "object", context.view_layer, "objects")
        col.prop(self, "selection")

    def execute(self, context):
        """The turn the properties describe: the selection as the press changed it, then the object
        (``object``, else the active one) turned by ``angle`` about its origin."""
        obj = context.view_layer.objects.get(self.object) if self.object else context.view_layer.objects.active
        if obj is None and (self.object or self.selection not in ("KEEP", "CLEAR")):
            self.report({"ERROR"}, f"No object '{self.object}' in the view layer" if self.object else
                        "No active object to rotate")
            return {"CANCELLED"}
        try:
            turn = None
            if obj is not None and self.angle != 0.0:
                if obj.library is not None:
                    raise ValueError(f"'{obj.name}' is linked from a library: it cannot be rotated")
                fresh_matrices(context, obj)
                turn = dragging.Turn(obj)
                dragging.turn_axis(turn, self.axis, self.constraint, self.orient_type)  # checked first
            if not math.isfinite(self.angle):
                raise ValueError("the angle must be a finite number")
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        pick.apply_selection(context, self.selection, obj)
        if turn is not None:
            apply_turn(turn, self.axis, self.angle, self.constraint, self.orient_type)
            turn.keyframe_if_auto(context.scene)
        return {"FINISHED"}

    def invoke(self, context, event):
        if pick.view_of(context) is None:
            self.report({"ERROR"}, "Pickball Arcball Rotate runs in a 3D viewport")
            return {"CANCELLED"}
        for name, pref in (("ball", "ball"), ("mode", "pick_mode")):
            if not self.properties.is_property_set(name):
                setattr(self, name, preferences.default(context, pref, getattr(self, name)))
        end_session()  # one drag at a time (one may run in another window)
        x, y = event.mouse_region_x, event.mouse_region_y
        held = event.type == "LEFTMOUSE" and event.value == "PRESS"
        self.angle = 0.0
        if held:  # the tool: pick what is under the mouse, then grab it
            picked = pick.pick_at(context, x, y, extend=event.shift, deselect=event.ctrl, mode=self.mode,
                                  cycle="keep")
            self.record_pick(picked)
            obj, hit = picked
            if obj is None or event.ctrl:  # a click on nothing, or a deselect: the pick was all
                return {"FINISHED"} if picked.done else {"CANCELLED"}  # (as pickball.pick)
        else:  # the menu or F3 search: turn the active object
            obj, hit = context.active_object, None
            if obj is None or not obj.select_get():
                self.report({"ERROR"}, "Select an object to rotate (or use the Pickball tool)")
                return {"CANCELLED"}
            self.object, self.selection = obj.name, "KEEP"
        if obj.library is not None:
            self.report({"WARNING"}, f"'{obj.name}' is linked from a library: it cannot be rotated")
            return {"FINISHED"} if held else {"CANCELLED"}
        fresh_matrices(context, obj)
        try:
            session = DragSession(context, obj, hit if hit and pick.selection_target(hit) == obj else None,
                                  pick.view_of(context), (x, y), self.ball,
                                  context.preferences.inputs.drag_threshold_mouse, held,
                                  self.mode if held and pick.PickState.same_spot else None)
        except ValueError as exc:
            self.report({"WARNING"}, str(exc))
            return {"FINISHED"} if held else {"CANCELLED"}
        if not held:
            overlay.show_drag(context, session.drag, session.view.height)
        self._session = session
        PICKBALL_OT_arcball_rotate._session = session
        context.workspace.status_text_set(draw_status)
        wm = context.window_manager
        session.timer = (wm, wm.event_timer_add(WATCH_SECONDS, window=context.window))
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def record_pick(self, picked):
        """What a press's (or a release's) pick did to the selection, for execute()."""
        self.object = picked.target.name if picked.target is not None else ""
        self.selection = picked.action

    def modal(self, context, event):
        session = self._session
        if session is None or PICKBALL_OT_arcball_rotate._session is not session:
            return {"CANCELLED"}  # ended from outside (file load, unregister)
        try:
            result = session.handle(context, event)
            if session.recorded is not None:
                for name, value in session.recorded.items():
                    setattr(self, name, value)
            elif session.cycled is not None:
                self.record_pick(session.cycled)
        except ReferenceError:
            self.report({"WARNING"}, "The object being rotated is gone: drag cancelled")
            result = {"CANCELLED"}
        except Exception as exc:  # never leave the UI stuck in a half-done drag
            traceback.print_exc()
            try:
                session.drag.restore()
            except ReferenceError:
                pass
            self.report({"ERROR"}, f"Arcball drag failed and was cancelled: {exc}")
            result = {"CANCELLED"}
        if result & {"FINISHED", "CANCELLED"}:
            self.finish()
        return result

    def cancel(self, context):
        """Blender removes the modal handler without an event (a file load, the window closed):
        the drag ends as if cancelled, the object restored."""
        self.finish(restore=True)

    def finish(self, restore=False):
        session, self._session = self._session, None
        if session is not None and PICKBALL_OT_arcball_rotate._session is session:
            PICKBALL_OT_arcball_rotate._session = None
            session.end(restore=restore)


def end_session():
    """End a running drag from outside (a file load, an undo, unregister): the object restored
    exactly, everything the session put up removed; the operator cancels at its next event (or
    Blender frees it: a file load, unregister).  Safe to call any number of times."""
    session = PICKBALL_OT_arcball_rotate._session
    PICKBALL_OT_arcball_rotate._session = None
    if session is not None:
        session.end(restore=True, record=False)


def end_running():
    """End any drag (``end_session``) and forget every overlay and report: a file load,
    unregister."""
    end_session()
    overlay.clear()
    reports.clear()


def menu(self, context):
    layout = self.layout
    layout.separator()
    layout.operator(pick.PICKBALL_OT_pick.bl_idname, text="Pickball Pick")
    layout.operator(PICKBALL_OT_arcball_rotate.bl_idname, text="Pickball Arcball Rotate")


classes = (PICKBALL_OT_arcball_rotate,)
