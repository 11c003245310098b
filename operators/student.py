# SPDX-License-Identifier: GPL-3.0-or-later
"""A student's exercise file in the viewport (issue #17): the file chosen (the preferences'
``student_file``, shown in the Lecture panel too), loaded by the user's own act
(``pickball.student_load``: Load, Reload; it runs that Python file in Blender) and forgotten
(``pickball.student_clear``).  While one is loaded the pick and the drag consult it
(``active``; the steps themselves are ``addon/lecture/student``'s), and ``draw`` puts up what
its steps did last: each step that failed with its message and line, the steps the file has
not, the first step whose answer differs from Pickball's.  Every call into Pickball's own code
on the student's answers is guarded too (``world_ray``, ``hits``): a click never fails for it."""

import os
import re
import sys
import traceback

import bpy

from ..addon.lecture import exercise
from ..addon.lecture import student as student_steps
from . import preferences, viewports

_state = {"student": None}
MODULE_NAME = "pickball_exercise"  # the student's module, as ``exercise.load_student`` names it
MAX_TEXT = 90  # characters of a message on one line of the panel


def active():
    """The loaded ``student_steps.Student``, or None."""
    return _state["student"]


def forget():
    """No student file (Clear, unregister).  Safe to call any number of times."""
    if _state["student"] is not None and sys.modules.get(MODULE_NAME) is _state["student"].module:
        del sys.modules[MODULE_NAME]
    _state["student"] = None
    viewports.tag_redraw()


def world_ray(student, view, x_s, y_s, mode, fallback):
    """The click's world ray by the student's steps 1 and 2, or ``fallback()`` (Pickball's) if
    Pickball's own code fails on their answers (recorded in the click)."""
    try:
        return student.world_ray(view, x_s, y_s, mode)
    except Exception:  # see the module's docstring
        traceback.print_exc()
        if student.click is not None:
            student.click.error = "Pickball could not use the student's ray: Pickball's"
        return fallback()


def hits(student, scene, origin, direction, mode):
    """Every object's nearest hit by the student's steps 3 to 5, or None (then Pickball's pick
    runs) if Pickball's own code fails on their answers."""
    try:
        return student.hits(scene, origin, direction, mode)
    except Exception:  # see the module's docstring
        traceback.print_exc()
        if student.click is not None:
            student.click.error = "Pickball could not use the student's hits: Pickball's"
        return None


def note_pick(stamp):
    """The pick just reported (its ``reports`` stamp) is the student's last click."""
    student = active()
    if student is not None and student.click is not None:
        student.click.report_stamp = stamp


def click_of(stamp):
    """The student's click behind the pick report with this stamp, or None."""
    student = active()
    click = student.click if student is not None else None
    return click if click is not None and getattr(click, "report_stamp", None) == stamp else None


def _path(context):
    addon = context.preferences.addons.get(preferences.ADDON_PACKAGE)
    return getattr(addon.preferences, "student_file", "") if addon else ""


class PICKBALL_OT_student_load(bpy.types.Operator):
    """Load (or reload) the student's exercise file: the Pickball tool then picks and turns with its
    steps.  This runs that Python file inside Blender"""

    bl_idname = "pickball.student_load"
    bl_label = "Load Student File"
    bl_options = {"INTERNAL"}

    filepath: bpy.props.StringProperty(name="File", description="The student's exercise file (a .py file); "
                                       "empty: the preferences' Student File", subtype="FILE_PATH",
                                       options={"SKIP_SAVE"})
    filter_glob: bpy.props.StringProperty(default="*.py", options={"HIDDEN", "SKIP_SAVE"})

    def invoke(self, context, event):
        if self.filepath or _path(context):
            return self.execute(context)
        context.window_manager.fileselect_add(self)  # no file chosen yet: the file browser
        return {"RUNNING_MODAL"}

    def execute(self, context):
        chosen = self.filepath or _path(context)
        if not chosen:
            self.report({"ERROR"}, "Choose a student file first (Student File)")
            return {"CANCELLED"}
        path = os.path.abspath(bpy.path.abspath(chosen))
        if not os.path.isfile(path):
            self.report({"ERROR"}, f"No such file: {path}")
            return {"CANCELLED"}
        try:  # (the file's own code runs here: one that never ends, or exits, must not take Blender)
            with student_steps.time_limit(student_steps.LOAD_SECONDS):
                module, error = exercise.load_student(path, MODULE_NAME)
        except (student_steps.StepTookTooLong, SystemExit) as exc:
            module, error = None, f"{path}: {exc or 'it called sys.exit()'}"
        if module is None:  # nothing changed: the file loaded before (if any) stays
            self.report({"ERROR"}, f"The student file does not load: {error}")
            return {"CANCELLED"}
        student = _state["student"] = student_steps.Student(module, path)
        addon = context.preferences.addons.get(preferences.ADDON_PACKAGE)
        if self.filepath and addon is not None:
            addon.preferences.student_file = self.filepath
        have = student.steps
        self.report({"INFO"}, f"Loaded {os.path.basename(path)}: {len(have)} of {len(exercise.STEPS)} steps "
                              "(Pickball's for the others)")
        viewports.tag_redraw()
        return {"FINISHED"}


class PICKBALL_OT_student_clear(bpy.types.Operator):
    """Forget the student's file: the Pickball tool picks and turns with Pickball's own steps again"""

    bl_idname = "pickball.student_clear"
    bl_label = "Clear Student File"
    bl_options = {"INTERNAL"}

    def execute(self, context):
        forget()
        return {"FINISHED"}


def _clip(text):
    return text if len(text) <= MAX_TEXT else text[:MAX_TEXT - 3] + "..."


def draw(layout, context):
    """The student file's rows: the file, Load/Reload and Clear, and what its steps did last."""
    addon = context.preferences.addons.get(preferences.ADDON_PACKAGE)
    col = layout.column(align=True)
    if addon is not None:
        col.label(text="Student's exercise file")
        col.prop(addon.preferences, "student_file", text="")
    student = active()
    row = col.row(align=True)
    reload = student is not None and os.path.abspath(bpy.path.abspath(_path(context))) == student.path
    row.operator(PICKBALL_OT_student_load.bl_idname, text="Reload" if reload else "Load", icon="FILE_REFRESH")
    row.operator(PICKBALL_OT_student_clear.bl_idname, text="Clear", icon="X")
    if student is None:
        return
    col.label(text=f"Running {os.path.basename(student.path)}: {len(student.steps)} of {len(exercise.STEPS)} steps",
              icon="FILE_SCRIPT")
    for line, alert, icon in status_lines(student):
        sub = col.row()
        sub.alert = alert
        sub.label(text=_clip(line), icon=icon)


def _failure(step, text):
    """A failure as the panel writes it, the step and the line first (a long message is cut at its
    end): "ray_triangle, line 12: ZeroDivisionError: division by zero (Pickball's used)"."""
    message = text[len(step) + 2:] if text.startswith(step + ": ") else text
    found = re.search(r" \(line (\d+)\)$", message)
    where = f"{step}, line {found.group(1)}" if found else step
    if found:
        message = message[:found.start()]
    return f"{where}: {message} (Pickball's used)"


def status_lines(student):
    """What the student's steps did in the last click or drag: [(text, alert, icon)]."""
    record = student.click if student.latest == "click" else student.drag
    if record is None:
        return [("Click or drag with the Pickball tool", False, "INFO")]
    what = "click" if student.latest == "click" else "drag"
    out = []
    for step in record.order:
        if step in record.failures:
            out.append((_failure(step, record.failures[step]), True, "ERROR"))
    for step, why in record.skipped.items():
        out.append((f"{step}: Pickball's ({why})", False, "INFO"))
    if getattr(record, "error", None):
        out.append((record.error, True, "ERROR"))
    if record.missing:
        out.append((f"Not in the file (Pickball's): {', '.join(record.missing)}", False, "INFO"))
    diverged = record.diverged
    if diverged is not None:
        out.append((f"First step that differs: {diverged[0]}", True, "ERROR"))
        out.append((diverged[1], True, "BLANK1"))
    elif record.used:
        out.append((f"This {what}: your steps agree with Pickball's", False, "CHECKMARK"))
    return out


classes = (PICKBALL_OT_student_load, PICKBALL_OT_student_clear)
