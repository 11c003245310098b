# SPDX-License-Identifier: GPL-3.0-or-later
"""``pickball.arcball_rotate``: press on an object to pick and grab it, drag to turn it with the
lecture's arcball, release to confirm; Esc or right-click restores it exactly.

A drag ends in one place, ``DragSession.end``, whatever ends it: release, Esc, an error, the
object deleted (a timer checks for that even while the mouse rests), Blender removing the modal
handler (``cancel``: a file load, the window closed), or ``end_session`` from outside (a file load,
an undo run by a script, unregister), which restores the object first.  Undo and redo keys
(Ctrl+Z, Ctrl+Shift+Z) are swallowed while the operator runs, as Blender's own Rotate does.

The operator is thin: ``DragSession`` turns events into calls on ``addon.drag.ArcballDrag`` (the
code path ``scripts/arcball.py`` shares) and on the overlay; it is a plain class, so the tests
drive it with stand-in events.
"""

import traceback

import bpy

from ..addon import conventions
from ..addon.blender import drag as dragging
from . import overlay, pick, preferences, reports

NAVIGATION = {"MIDDLEMOUSE", "WHEELUPMOUSE", "WHEELDOWNMOUSE", "WHEELINMOUSE", "WHEELOUTMOUSE",
              "TRACKPADPAN", "TRACKPADZOOM", "NDOF_MOTION", "NDOF_BUTTON_MENU"}
AXES = {"X": 0, "Y": 1, "Z": 2}
WATCH_SECONDS = 0.1  # the modal timer: a deleted object ends the drag even while the mouse rests
STATUS = ("Release LMB: confirm   Esc / RMB: cancel   X Y Z: world axis, twice: local axis   "
          "Ctrl: snap 5°   Shift: precision")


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
        self.drag = dragging.ArcballDrag(obj, view, self.screen(*press_xy), ball,
                                         hit.item.geometry if hit is not None and hit.item else None)
        self.context_area = context.area
        self.workspace = context.workspace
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
                self.drag.keyframe_if_auto(context.scene)
            elif self.cycle_mode:
                pick.pick_at(context, *self.press, mode=self.cycle_mode, cycle="next")
            return {"FINISHED"}
        if kind in NAVIGATION and not self.dragging:
            return {"PASS_THROUGH"}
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
                self.dragging = True
                overlay.show_pick(context, None)  # the press's markers would not turn with it
                overlay.show_drag(self.drag, self.view.height)
            self.drag.snap = bool(event.ctrl)
            self.drag.move(*self.screen(x, y))
            self.update(context)
        return {"RUNNING_MODAL"}

    def update(self, context):
        if self.dragging and self.context_area:
            self.context_area.header_text_set(self.drag.header())
            self.context_area.tag_redraw()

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


class PICKBALL_OT_arcball_rotate(bpy.types.Operator):
    """Pick the object under the mouse and turn it with the lecture's arcball while dragging
    (X/Y/Z constrain, Ctrl snaps, Shift for precision; Esc restores)"""

    bl_idname = "pickball.arcball_rotate"
    bl_label = "Pickball Arcball Rotate"
    bl_options = {"REGISTER", "UNDO", "BLOCKING"}

    ball: bpy.props.EnumProperty(name="Arcball", items=preferences.BALL_ITEMS, default="lecture")
    mode: bpy.props.EnumProperty(name="Pick Mode", items=preferences.MODE_ITEMS, default="exact")

    _session = None  # the running session, if any (file load and unregister end it)

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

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
        if held:  # the tool: pick what is under the mouse, then grab it
            obj, hit = pick.pick_at(context, x, y, extend=event.shift, deselect=event.ctrl, mode=self.mode,
                                    cycle="keep")
            if obj is None or event.ctrl:
                return {"FINISHED"}  # a click on nothing, or a deselect: the pick was all
        else:  # the menu or F3 search: turn the active object
            obj, hit = context.active_object, None
            if obj is None or not obj.select_get():
                self.report({"ERROR"}, "Select an object to rotate (or use the Pickball tool)")
                return {"CANCELLED"}
        if obj.library is not None:
            self.report({"WARNING"}, f"'{obj.name}' is linked from a library: it cannot be rotated")
            return {"FINISHED"} if held else {"CANCELLED"}
        try:
            session = DragSession(context, obj, hit if hit and pick.selection_target(hit) == obj else None,
                                  pick.view_of(context), (x, y), self.ball,
                                  context.preferences.inputs.drag_threshold_mouse, held,
                                  self.mode if held and pick.PickState.same_spot else None)
        except ValueError as exc:
            self.report({"WARNING"}, str(exc))
            return {"FINISHED"} if held else {"CANCELLED"}
        if not held:
            overlay.show_drag(session.drag, session.view.height)
        self._session = session
        PICKBALL_OT_arcball_rotate._session = session
        context.workspace.status_text_set(STATUS)
        wm = context.window_manager
        session.timer = (wm, wm.event_timer_add(WATCH_SECONDS, window=context.window))
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        session = self._session
        if session is None or PICKBALL_OT_arcball_rotate._session is not session:
            return {"CANCELLED"}  # ended from outside (file load, unregister)
        try:
            result = session.handle(context, event)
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
