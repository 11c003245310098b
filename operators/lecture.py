# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture, live in the viewport (issue #12): the toggle ``pickball_show_lecture`` on the
WindowManager ("Show the lecture in the viewport"), its button in the sidebar's Pickball tab
(``PICKBALL_PT_lecture``, with the step buttons and the step's numbers) and in the tool's header.

While it is on, each 3D view of the window of the last pick draws that pick as the lecture
takes it (``addon/lecture/marks.py``, drawn by ``lecture_draw``; with a student's file loaded,
its ray, volumes and hit beside Pickball's where they differ, ``student``): the whole pick, or one step at
a time (``pickball_lecture_step``: 1 to 8, 0 for the whole), each step only what its slide adds,
the sidebar highlighting that step's numbers in the slides' form or Blender's (the report
panel's switch).  During a drag and after it (until the next pick) it draws the drag instead:
the ball in the dragged region, v_i and v_{i+1} on a hemisphere around the object in the other
views, the axis through the object's origin and the accumulated angle in all.

Cost: while it is off, nothing of this runs: no draw handler is in place, ``reports`` tells no
one of a pick, and a pick makes no report (the panel asks for it when drawn).  Turning it on adds
the two draw handlers and hears of each report (``reports.watch``): a pick's report is made right
after the pick (``make_report``, a timer: its numbers are what the viewport writes; never in a
draw callback), and ``overlay``'s own markers give way (the lecture draws the same things in the
figures' colours).  Turning it off, a file load and
unregister remove both (``stop``); after a file load the toggle is off.
"""

import math

import bpy
import numpy as np
from bpy.app.handlers import persistent
from mathutils import Vector

from ..addon import arcball
from ..addon.lecture import labels
from ..addon.lecture import marks as lecture_marks
from . import display, lecture_draw, overlay, reports, student, viewports

PROP = "pickball_show_lecture"   # on the WindowManager, per session
STEP_PROP = "pickball_lecture_step"
STEPS = len(lecture_marks.PICK_STEPS)
ROW_SPLIT = 0.42  # the names' share of a row of the step's numbers
#: where the last pick and drag happened ((window, region) pointers), the dragged object
_state = {"on": False, "pick_where": None, "drag_where": None, "drag_object": None}


def is_on():
    return _state["on"]


def step_drawn(context):
    """The lecture's step drawn in the viewport now (1 to 8), or None (the lecture is off, or
    draws the whole pick)."""
    wm = context.window_manager
    if not getattr(wm, PROP, False):
        return None
    return getattr(wm, STEP_PROP, 0) or None


def start(context=None):
    """Draw the lecture (the toggle turned on).  A pick or drag from before is drawn in the
    window the toggle was turned on in, with no region of its own (its 2D parts are not drawn)."""
    if _state["on"]:
        return
    window = getattr(context, "window", None) if context is not None else None
    before = (window.as_pointer() if window is not None else None, None)
    _state.update(on=True, pick_where=before, drag_where=before, drag_object=None)
    kind, _ = reports.latest()
    if kind == "drag" and reports.last_drag() is not None:
        _state["drag_object"] = bpy.data.objects.get(reports.last_drag()["object"] or "")
    reports.watch(_heard)
    overlay.give_way(True)
    lecture_draw.start(_source)
    if kind == "pick":  # a pick from before: its report made now (not in a draw callback)
        make_report()
    viewports.tag_redraw()


def stop():
    """Draw nothing and hear of nothing (the toggle turned off, a file load, unregister).  Safe
    to call any number of times."""
    _state.update(on=False, pick_where=None, drag_where=None, drag_object=None)
    if not bpy.app.background and bpy.app.timers.is_registered(make_report):
        bpy.app.timers.unregister(make_report)
    reports.watch(None)
    overlay.give_way(False)
    lecture_draw.stop()
    viewports.tag_redraw()


def turn_off():
    """``stop``, and the toggle off in every window manager (a file load: the file's may say on)."""
    stop()
    for wm in bpy.data.window_managers:
        if getattr(wm, PROP, False):
            setattr(wm, PROP, False)


def _toggled(wm, context):
    if getattr(wm, PROP):
        start(context)
    else:
        stop()


def _step_changed(wm, context):
    lecture_draw.changed()
    viewports.tag_redraw()


def _heard(kind):
    """A report was remembered while the lecture is on: where its action happened; a pick's
    report made as soon as the click's operator has returned (``make_report``, from a timer: its
    numbers are what the viewport writes; in background mode, where no timer runs, at once)."""
    if kind == "pick":
        _state["pick_where"] = overlay.where(bpy.context)
        if bpy.app.background:
            make_report()
        elif not bpy.app.timers.is_registered(make_report):
            bpy.app.timers.register(make_report, first_interval=0.0)
    else:
        live = overlay.live_drag()  # (the drag that ends: its overlay goes after its report)
        if live is not None:
            _state["drag_where"], _state["drag_object"] = live[1], live[0].obj
    lecture_draw.changed()


def make_report():
    """The last pick's report made, in the form the panel shows, and the viewport told (a timer
    callback: returns None, once).  Made out of the click's operator, as the panel makes it:
    evaluated data read there has been seen to be gone (an object 'removed') after a second
    window was closed."""
    if _state["on"] and reports.latest()[0] == "pick":
        bpy.context.evaluated_depsgraph_get()  # (the click changed the selection: evaluated first)
        reports.last_pick()
        reports.form("pick", display.form(bpy.context))
        lecture_draw.changed()
        viewports.tag_redraw()
    return None


def flush():
    """Make now what a timer would make after the click (for scripts that time a click)."""
    if bpy.app.timers.is_registered(make_report):
        bpy.app.timers.unregister(make_report)
        make_report()


def _source():
    """What the viewport draws now: (key, where, make) for ``lecture_draw``, or None."""
    live = overlay.live_drag()
    if live is not None:
        drag, where = live
        return None, where, lambda eye: _live_drag(drag)
    kind, stamp = reports.latest()
    context = bpy.context
    if kind == "drag":
        r, obj = reports.last_drag(), _state["drag_object"]
        return ("drag", stamp), _state["drag_where"], lambda eye: _reported_drag(r, obj)
    if kind == "pick":
        if not reports.made("pick"):
            return None  # made after the click (``make_report``): never in a draw callback
        form = display.form(context)
        step = int(getattr(context.window_manager, STEP_PROP, 0))
        r, numbers = reports.last_pick(), reports.form("pick", form)
        if r is None or numbers is None:
            return None
        click = student.click_of(stamp)  # a student's file's answers, drawn beside Pickball's
        return ("pick", stamp, step, form, click is not None), _state["pick_where"], \
            lambda eye: lecture_marks.pick_marks(r, numbers, step, eye) + lecture_marks.student_marks(click, step)
    return None


def ball_size(obj):
    """The hemisphere's radius around an object: its bounding box's farthest corner from its
    origin, in the world (the ball encloses the object), at least 0.25."""
    m = obj.matrix_world
    origin = m.translation
    return max([0.25] + [(m @ Vector(c) - origin).length for c in obj.bound_box])


def _live_drag(drag):
    try:
        origin, size = np.array(drag.obj.matrix_world.translation), ball_size(drag.obj)
    except ReferenceError:  # the object is gone: the drag ends at its next tick
        return []
    axis_c, angle = arcball.axis_angle(drag.total_camera())
    axis_w = drag.view_rotation.T @ axis_c if axis_c.any() else axis_c
    return lecture_marks.drag_marks(
        ball=drag.ball, width=drag.view.width, height=drag.view.height, centre=drag.centre, radius=drag.radius,
        points=drag.points, vectors=[drag.ball_vector(p) for p in drag.points], view_rotation=drag.view_rotation,
        origin=origin, size=size, axis_world=axis_w, angle_degrees=math.degrees(angle))


def _reported_drag(r, obj):
    """A drag that ended, from its report, around its object as it is now (nothing if gone)."""
    if r is None or obj is None:
        return []
    try:
        origin, size = np.array(obj.matrix_world.translation), ball_size(obj)
    except ReferenceError:
        return []
    pairs = r["pairs"]
    vectors = [pairs[0]["v_i"]] + [p["v_j"] for p in pairs] if pairs else []
    total = r["total"]
    return lecture_marks.drag_marks(
        ball=r["ball"], width=r["w"], height=r["h"], centre=r["centre"], radius=r["radius"] or 1.0,
        points=r["points"], vectors=vectors, view_rotation=np.array(r["view_rotation"], dtype=float),
        origin=origin, size=size, axis_world=[a or 0.0 for a in total["axis_world"]],
        angle_degrees=total["angle_degrees"] or 0.0)


@persistent
def _on_load(*_args):
    """A file is loading (its data replaces what the drawing shows), or was loaded (its window
    manager may say on): the lecture off."""
    turn_off()


LOAD_HANDLERS = ("load_pre", "load_post")


# --- the sidebar ---------------------------------------------------------------------------------

STEP_ACTIONS = [
    ("SET", "Set", "Draw this step (0: the whole pick)"),
    ("NEXT", "Next", "Draw the next step"),
    ("PREVIOUS", "Previous", "Draw the step before"),
]


class PICKBALL_OT_lecture_step(bpy.types.Operator):
    """Draw one step of the lecture in the viewport, or the whole pick"""

    bl_idname = "pickball.lecture_step"
    bl_label = "Lecture Step"
    bl_options = {"INTERNAL"}

    step: bpy.props.IntProperty(name="Step", description="The lecture's step to draw: 1 to 8, or 0 for the "
                                "whole pick", min=0, max=STEPS, default=0)
    action: bpy.props.EnumProperty(name="Action", description="Which step to go to", items=STEP_ACTIONS,
                                   default="SET")

    @classmethod
    def description(cls, context, properties):
        if properties.action == "SET":
            if properties.step == 0:
                return "Draw the whole pick at once"
            return f"Draw step {properties.step}: {lecture_marks.PICK_STEPS[properties.step - 1][1]}"
        return "Draw the next step" if properties.action == "NEXT" else "Draw the step before"

    def execute(self, context):
        wm = context.window_manager
        now = int(getattr(wm, STEP_PROP, 0))
        if self.action == "NEXT":
            new = now % STEPS + 1
        elif self.action == "PREVIOUS":
            new = (now - 2) % STEPS + 1 if now else STEPS
        else:
            new = self.step
        setattr(wm, STEP_PROP, new)
        return {"FINISHED"}


class PICKBALL_PT_lecture(bpy.types.Panel):
    """The lecture in the viewport: the toggle, its steps, the numbers of the step drawn"""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pickball"
    bl_label = "Pickball Lecture"
    bl_order = 0

    @classmethod
    def register(cls):
        for name in LOAD_HANDLERS:
            getattr(bpy.app.handlers, name).append(_on_load)
        setattr(bpy.types.WindowManager, PROP, bpy.props.BoolProperty(
            name="Show the lecture in the viewport",
            description="Draw the last pick in every 3D view as the lecture takes it (the near plane, the ray, "
                        "the bounding volumes, the hit triangle's u, v, w, the hit), and during a drag the ball, "
                        "v_i and v_i+1 on it and the axis.  Off: nothing of it runs",
            default=False, update=_toggled))
        setattr(bpy.types.WindowManager, STEP_PROP, bpy.props.IntProperty(
            name="Lecture Step", description="The lecture's step drawn in the viewport: 1 to 8, or 0 for the "
            "whole pick", min=0, max=STEPS, default=0, update=_step_changed))

    @classmethod
    def unregister(cls):
        stop()
        # the values stay with each window manager: forget them, or the toggle would come back
        # on (and draw nothing) when the add-on is enabled again
        try:
            managers = list(bpy.data.window_managers)
        except (AttributeError, TypeError):  # bpy.data restricted: nothing to forget
            managers = []
        for wm in managers:
            for name in (PROP, STEP_PROP):
                wm.property_unset(name)
        for name in LOAD_HANDLERS:
            if _on_load in getattr(bpy.app.handlers, name):
                getattr(bpy.app.handlers, name).remove(_on_load)
        for name in (PROP, STEP_PROP):
            if hasattr(bpy.types.WindowManager, name):
                delattr(bpy.types.WindowManager, name)

    def draw(self, context):
        layout = self.layout
        wm = context.window_manager
        on = bool(getattr(wm, PROP, False))
        layout.prop(wm, PROP, icon="HIDE_OFF" if on else "HIDE_ON")
        student.draw(layout.box(), context)  # the student's file: the tool runs its steps
        if not on:
            return
        step = int(getattr(wm, STEP_PROP, 0))
        row = layout.row(align=True)
        row.operator(PICKBALL_OT_lecture_step.bl_idname, text="", icon="TRIA_LEFT").action = "PREVIOUS"
        op = row.operator(PICKBALL_OT_lecture_step.bl_idname, text="Whole pick", depress=step == 0)
        op.action, op.step = "SET", 0
        row.operator(PICKBALL_OT_lecture_step.bl_idname, text="", icon="TRIA_RIGHT").action = "NEXT"
        col = layout.column(align=True)
        for k, (_, title) in enumerate(lecture_marks.PICK_STEPS, 1):
            op = col.operator(PICKBALL_OT_lecture_step.bl_idname, text=f"{k}. {title}", depress=step == k)
            op.action, op.step = "SET", k
        kind, _ = reports.latest()
        if overlay.live_drag() is not None or kind == "drag":
            layout.label(text="Drawing the drag; a click: the pick", icon="ORIENTATION_GIMBAL")
            return
        numbers = reports.form("pick", display.form(context)) if kind == "pick" else None
        if numbers is None:
            layout.label(text="Pick an object with the Pickball tool", icon="INFO")
            return
        if step:
            box = layout.box()
            box.label(text=f"Step {step}: {lecture_marks.PICK_STEPS[step - 1][1]}", icon=display.MARK)
            col = box.column(align=True)
            col.alert = True
            for name, value in labels.step_rows(numbers, step, display.DIGITS):
                split = col.split(factor=ROW_SPLIT)
                split.label(text=name)
                split.label(text=value)
            box.label(text="The slides' form" if numbers["conventions"] == "lecture" else "Blender's form")


classes = (PICKBALL_OT_lecture_step, PICKBALL_PT_lecture)
