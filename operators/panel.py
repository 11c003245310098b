# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Pickball" tab of the 3D viewport's sidebar: the last pick's and the last drag's numbers,
step by step as the slides take them, in the slides' form or Blender's (a switch on the
WindowManager, per session); and the operators that copy the reports to the clipboard or save
them as Markdown.  The reports themselves are kept by ``reports``.

The tab's other panel is the lecture's (``lecture.PICKBALL_PT_lecture``: the lecture drawn live
in the viewport, above this one).  While it draws one step at a time,
the sections and rows of that step are highlighted here (``STEP_SECTIONS``: marked, and their
numbers in the alert colour).
"""

import os

import bpy
from bpy_extras.io_utils import ExportHelper

from ..addon.lecture import text as lecture_text
from . import display, lecture, reports

MAX_PAIRS = 12        # drag pairs shown in the panel (the last ones; the Markdown has them all)
DEFAULT_CLOSED = True  # the steps' sections start closed (the hit and the drag's total open)

#: The sections' titles in the panel (short: the sidebar is narrow); the Markdown has
#: markdown.PICK_HEADINGS and markdown.DRAG_HEADINGS.
PICK_TITLES = ("1. Screen point (x_s, y_s)", "2. m11, m22 from fovy, aspect", "3. Projection, viewport",
               "4. Camera-space ray", "5. World ray: M_view⁻¹", "6. Objects", "7. Hit triangle: Cramer",
               "8. The chosen hit")
DRAG_TITLES = ("1. The drag", "2. Pairs p_i, p_i+1", "3. The whole drag")
#: The lecture's steps in the viewport (``addon.lecture.marks.PICK_STEPS``) -> the sections above
#: (indices of PICK_TITLES) that hold their numbers: NDC is a row of section 4, object space and
#: the bounding volumes are rows of each object's section.
STEP_SECTIONS = {1: (0,), 2: (1, 2), 3: (3,), 4: (4,), 5: (5,), 6: (5,), 7: (6,), 8: (7,)}

CONVENTION_ITEMS = [
    ("both", "Both", "The slides' form, then Blender's, where they differ"),
    ("lecture", "Lecture", "The slides' form: row vectors, camera looking down +z, depth in [0, 1], y down"),
    ("blender", "Blender", "Blender's form: column vectors, camera looking down −Z, NDC z in [−1, 1]"),
]


def _text(x):
    return lecture_text.fmt(x, display.DIGITS)


def _vec(x):
    return lecture_text.vec(x, display.DIGITS)


def _verdict(volume):
    return lecture_text.verdict(volume, display.DIGITS)


LABEL_FACTOR = 0.26  # the labels' share of the sidebar's width


def _pair(layout, label, value):
    split = layout.split(factor=LABEL_FACTOR)
    split.label(text=label)
    split.label(text=value)


SHORT_VECTOR = 24  # characters: a longer vector goes on a line of its own, under its label


def _vector(layout, label, values):
    text = _vec(values)
    if len(text) <= SHORT_VECTOR:
        _pair(layout, label, text)
    else:
        col = layout.column(align=True)
        col.label(text=label)
        col.row().label(text="    " + text)


def _matrix(layout, label, rows):
    col = layout.column(align=True)
    col.label(text=label)
    box = col.box().column(align=True)
    for cells in lecture_text.matrix_cells(rows, display.DIGITS):
        row = box.row(align=True)
        for text in cells:
            row.label(text=text)


def _section(layout, idname, title, closed=None, icon="NONE"):
    """A collapsible section (``UILayout.panel``, Blender 4.1+): its body, or None when closed."""
    header, body = layout.panel(idname, default_closed=DEFAULT_CLOSED if closed is None else closed)
    header.label(text=title, icon=icon)
    return body


def _lit(layout, on):
    """A column of layout, its numbers in the alert colour when on (a highlighted step)."""
    col = layout.column(align=True)
    col.alert = bool(on)
    return col


def _draw_pick(layout, r, form, step=None):
    sc, pr, cam, vw = r["screen"], r["projection"], r["camera"], r["view"]
    lit = set(STEP_SECTIONS.get(step, ()))

    def section(parent, idname, index, title, closed=None):
        """A step's section, marked and in the alert colour when its step is drawn."""
        b = _section(parent, idname, title, closed, icon=display.MARK if index in lit else "NONE")
        return b if b is None else _lit(b, index in lit and step not in (5, 6))
    hit = r["hit"]
    title = f"Pick: {hit['label'] if hit else 'nothing hit'}"
    body = _section(layout, "pickball_report_pick", title, closed=False, icon="RESTRICT_SELECT_OFF")
    if body is None:
        return
    if b := section(body, "pickball_report_screen", 0, PICK_TITLES[0]):
        _vector(b, "(x_s, y_s)", [sc["x_s"], sc["y_s"]])
        _pair(b, "w × h", f"{_text(sc['w'])} × {_text(sc['h'])}")
        _vector(b, "region", [sc["x_region"], sc["y_region"]])
    if b := section(body, "pickball_report_m11", 1, PICK_TITLES[1]):
        if pr["is_perspective"]:
            _pair(b, "fovy", f"{_text(pr['fovy'])} rad = {_text(pr['fovy_degrees'])}°")
            _pair(b, "aspect", _text(pr["aspect"]))
        else:
            b.label(text="Orthographic: no fovy")
        _pair(b, "m11", _text(pr["m11"]))
        _pair(b, "m22", _text(pr["m22"]))
        _pair(b, "n, f", f"{_text(pr['near'])}, {_text(pr['far'])}")
        if any(pr["shift"]):
            _vector(b, "shift", pr["shift"])
    if b := section(body, "pickball_report_matrices", 2, PICK_TITLES[2]):
        _matrix(b, "Projection", pr["matrix"])
        _matrix(b, "Viewport", pr["viewport"])
    if b := section(body, "pickball_report_camera", 3 if step != 2 else -1, PICK_TITLES[3]):
        _vector(_lit(b, step == 2), "NDC", cam["ndc"])
        _vector(b, "start", cam["start"])
        _vector(b, "direction", cam["direction"])
        _vector(b, "clip", cam["forward"]["clip"])
        _vector(b, "screen" if form == "lecture" else "region", cam["forward"]["screen"])
    if b := section(body, "pickball_report_view", 4, PICK_TITLES[4]):
        _vector(b, "EYE", vw["eye"])
        for axis in ("u", "v", "n"):
            _vector(b, axis, vw["axes"][axis])
        _matrix(b, "R⁻¹ = R^T", vw["rotation_inverse"])  # (no ᵀ in Blender's UI font)
        _matrix(b, f"M_view⁻¹ = {vw['order']}", vw["product"])
        b.label(text="World-space ray")
        _vector(b, "origin", r["world_ray"]["origin"])
        _vector(b, "direction", r["world_ray"]["direction"])
    passed = sum(o["passed"] for o in r["objects"])
    total = len(r["objects"]) + r["objects_omitted"]
    if b := section(body, "pickball_report_objects", 5, f"{PICK_TITLES[5]}: {passed} of {total} passed"):
        for k, obj in enumerate(r["objects"]):
            _draw_object(b, k, obj, step)
        if r["objects_omitted"]:
            b.label(text=f"{r['objects_omitted']} more culled (see the Markdown report)")
        for skipped in r["objects_skipped"]:
            b.label(text=f"{skipped['label']}: {skipped['reason']}", icon="INFO")
    tri = r["triangle"]
    if tri is not None and (b := section(body, "pickball_report_triangle", 6, PICK_TITLES[6])):
        _pair(b, tri["label"], f"polygon {tri['polygon']}, triangle {tri['triangle']}")
        for key in ("a", "b", "c"):
            _vector(b, key, tri[key])
        _vector(b, "A = c − a", tri["A"])
        _vector(b, "B = c − b", tri["B"])
        _vector(b, "S = c − s", tri["S"])
        _pair(b, "|d A B|", _text(tri["det"]))
        _pair(b, "|S A B|", _text(tri["det_t"]))
        _pair(b, "|d S B|", _text(tri["det_u"]))
        _pair(b, "|d A S|", _text(tri["det_v"]))
        _vector(b, "(t, u, v)", [tri["t"], tri["u"], tri["v"]])
        _pair(b, "w = 1−u−v", _text(tri["w"]))
        b.label(text="p = ua + vb + wc")
        _vector(b, "object", tri["point"])
        _vector(b, "world", tri["point_world"])
    if b := section(body, "pickball_report_hit", 7, PICK_TITLES[7], closed=False):
        if hit is None:
            b.label(text="Nothing hit")
        else:
            _pair(b, "object", hit["label"])
            _pair(b, "polygon", _text(hit["polygon"]))
            _vector(b, "location", hit["location"])
            _vector(b, "normal", hit["normal"])
            _pair(b, "distance", _text(hit["distance"]))
        if len(r["hits"]) > 1:
            b.label(text="Behind: " + ", ".join(x["label"] for x in r["hits"][1:]))


def _draw_object(layout, k, obj, step=None):
    """One object's section; the lecture's step 5 highlights its space (M_world⁻¹, s, d), step 6
    its bounding volumes."""
    icon = "CHECKMARK" if obj["passed"] else "X"
    b = _section(layout, f"pickball_report_object_{k}", obj["label"], icon=icon)
    if b is None:
        return
    space = _lit(b, step == 5)
    _matrix(space, "M_world⁻¹", obj["inverse_world"])
    _vector(space, "s", obj["start"])
    _vector(space, "d", obj["direction"])
    b = _lit(b, step == 6)
    if not obj["volumes_read"]:
        b.label(text="Stand-in volumes (geometry not read)", icon="INFO")
    sp, bx = obj["sphere"], obj["box"]
    col = b.column(align=True)
    col.label(text="Bounding sphere: at² + bt + c = 0")
    _vector(col, "a, b, c", [sp["a"], sp["b"], sp["c"]])
    _pair(col, "b² − 4ac", _text(sp["discriminant"]))
    _pair(col, "result", _verdict(sp))
    col = b.column(align=True)
    col.label(text="AABB slabs (enter, exit)")
    for slab in bx["slabs"]:
        if slab["parallel"]:
            _pair(col, slab["axis"], "parallel, " + ("inside" if slab["inside"] else "outside"))
        else:
            _vector(col, slab["axis"], [slab["enter"], slab["exit"]])
    _pair(col, "combined", "empty" if bx["empty"] else f"[{_text(bx['enter'])}, {_text(bx['exit'])}]")
    _pair(col, "result", _verdict(bx))


def _draw_drag(layout, r, form):
    title = f"Drag: {r['object'] or '(deleted)'}, {r['total']['angle_degrees'] or 0:.1f}°"
    body = _section(layout, "pickball_report_drag", title, closed=False, icon="ORIENTATION_GIMBAL")
    if body is None:
        return
    _pair(body, "ball", r["ball"] + (f", {r['constraint']['space'].lower()} {r['constraint']['axis']}"
                                      if r["constraint"] else ""))
    pairs = r["pairs"]
    first = max(0, len(pairs) - MAX_PAIRS)
    title = f"{DRAG_TITLES[1]}: {len(pairs)}" + (f" (the last {MAX_PAIRS})" if first else "")
    if b := _section(body, "pickball_report_pairs", title):
        for k in range(first, len(pairs)):
            p = pairs[k]
            sub = _section(b, f"pickball_report_pair_{k - first}", f"p_{k + 1} → p_{k + 2}: "
                           f"{_text(p['angle_degrees'])}°")
            if sub is None:
                continue
            _vector(sub, "q_i", p["q_i"])
            _vector(sub, "q_i+1", p["q_j"])
            _vector(sub, "v_i" + (" (rim)" if p["rim_i"] else ""), p["v_i"])
            _vector(sub, "v_i+1" + (" (rim)" if p["rim_j"] else ""), p["v_j"])
            _vector(sub, "v_i × v_i+1", p["cross"])
            _pair(sub, "θ", f"{_text(p['angle'])} rad = {_text(p['angle_degrees'])}°")
            _vector(sub, "axis: camera", p["axis_camera"])
            _vector(sub, "world", p["axis_world"])
            _vector(sub, "object", p["axis_object"])
    if b := _section(body, "pickball_report_total", DRAG_TITLES[2], closed=False):
        t = r["total"]
        _pair(b, "θ", f"{_text(t['angle'])} rad = {_text(t['angle_degrees'])}°")
        _vector(b, "axis: camera", t["axis_camera"])
        _vector(b, "world", t["axis_world"])
        _vector(b, "object", t["axis_object"])


class PICKBALL_PT_report(bpy.types.Panel):
    """The last pick and drag, step by step as the slides take them"""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pickball"
    bl_label = "Pickball Report"
    bl_order = 1  # under the lecture's panel (``lecture.PICKBALL_PT_lecture``)

    @classmethod
    def register(cls):  # (bpy.utils.register_class calls this first)
        setattr(bpy.types.WindowManager, display.CONVENTIONS_PROP, bpy.props.BoolProperty(
            name="Lecture Conventions",
            description="Show the numbers in the slides' form (row vectors, camera looking down +z, "
                        "depth in [0, 1], y down) instead of Blender's (column vectors, camera "
                        "looking down −Z, NDC z in [−1, 1])",
            default=True))

    @classmethod
    def unregister(cls):  # (and bpy.utils.unregister_class this)
        reports.clear()
        if hasattr(bpy.types.WindowManager, display.CONVENTIONS_PROP):
            delattr(bpy.types.WindowManager, display.CONVENTIONS_PROP)

    def draw(self, context):
        layout = self.layout
        wm = context.window_manager
        form = display.form(context)
        layout.prop(wm, display.CONVENTIONS_PROP)
        layout.label(text="Row vectors, +z, depth [0, 1], y down" if form == "lecture"
                     else "Column vectors, −Z, NDC z [−1, 1], y up")
        row = layout.row(align=True)
        row.enabled = bool(reports.reports())
        row.operator(PICKBALL_OT_report_copy.bl_idname, text="Copy", icon="COPYDOWN")
        row.operator(PICKBALL_OT_report_save.bl_idname, text="Save…", icon="FILE_TICK")
        if not reports.reports():
            layout.label(text="Pick an object with the Pickball tool", icon="INFO")
            return
        if (pick := reports.form("pick", form)) is not None:
            _draw_pick(layout, pick, form, lecture.step_drawn(context) if reports.latest()[0] == "pick" else None)
        if (drag := reports.form("drag", form)) is not None:
            _draw_drag(layout, drag, form)


NO_REPORT = "No Pickball report yet: pick an object (or drag one) first"


class PICKBALL_OT_report_copy(bpy.types.Operator):
    """Copy the last Pickball report (pick and drag, step by step) to the clipboard as Markdown"""

    bl_idname = "pickball.report_copy"
    bl_label = "Copy Pickball Report"
    bl_options = {"REGISTER"}

    conventions: bpy.props.EnumProperty(name="Conventions", description="Which form the report's numbers take",
                                        items=CONVENTION_ITEMS, default="both")

    def execute(self, context):
        text = reports.report_markdown(self.conventions)
        if text is None:
            self.report({"WARNING"}, NO_REPORT)
            return {"CANCELLED"}
        wm = context.window_manager
        wm.clipboard = text
        # In background mode Blender has no clipboard: setting it does nothing (and it reads back
        # empty).  Say so rather than claim a copy.
        if wm.clipboard.replace("\r\n", "\n").rstrip() != text.rstrip():
            self.report({"WARNING"}, "The clipboard is not available (Blender in background mode?): "
                                     "nothing copied; save the report instead")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Copied the Pickball report ({len(text.splitlines())} lines of Markdown)")
        return {"FINISHED"}


class PICKBALL_OT_report_save(bpy.types.Operator, ExportHelper):
    """Save the last Pickball report (pick and drag, step by step) as a Markdown file"""

    bl_idname = "pickball.report_save"
    bl_label = "Save Pickball Report"
    bl_options = {"REGISTER"}

    filename_ext = ".md"
    filter_glob: bpy.props.StringProperty(default="*.md", options={"HIDDEN"},
                                          description="The files the file browser lists: Markdown")
    conventions: bpy.props.EnumProperty(name="Conventions", description="Which form the report's numbers take",
                                        items=CONVENTION_ITEMS, default="both")

    def invoke(self, context, event):
        if not reports.reports():
            self.report({"WARNING"}, NO_REPORT)
            return {"CANCELLED"}
        if not self.filepath:
            blend = bpy.data.filepath
            self.filepath = (os.path.splitext(blend)[0] + "-pickball.md" if blend
                             else os.path.join(os.getcwd(), "pickball-report.md"))
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        text = reports.report_markdown(self.conventions)
        if text is None:
            self.report({"WARNING"}, NO_REPORT)
            return {"CANCELLED"}
        if not self.filepath:
            self.report({"ERROR"}, "No file to save the report to")
            return {"CANCELLED"}
        path = bpy.path.abspath(self.filepath)
        try:
            with open(path, "w", encoding="utf-8", newline="\n") as f:
                f.write(text)
        except OSError as exc:
            self.report({"ERROR"}, f"Cannot save the report to {path}: {exc.strerror or exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Saved the Pickball report to {path}")
        return {"FINISHED"}


classes = (PICKBALL_PT_report, PICKBALL_OT_report_copy, PICKBALL_OT_report_save)
