# SPDX-License-Identifier: GPL-3.0-or-later
"""A pick or drag report (``report``) as a Markdown document: one section a step of the lecture,
each with the slide's formula quoted and the step's numbers, in the slides' conventions, Blender's,
or both side by side where they differ.

``PICK_SECTIONS`` and ``DRAG_SECTIONS`` list the sections in order, each a heading and the
function that writes it; a writer gets a ``Document``, which knows the forms to show and how to
write numbers.  (The viewport draws the pick in steps of its own: ``marks.PICK_STEPS``.)
"""

from .report import FORMS, kind_of, lecture_form
from .text import DIGITS, fmt, matrix_block, vec, verdict

FORM_NOTES = {
    "lecture": "the slides' form: row vectors (v M), the camera looks down +z, depth in [0, 1], "
               "screen y down",
    "blender": "Blender's form: column vectors (M v), the camera looks down −Z, NDC z in [−1, 1], "
               "region y up",
}


def to_markdown(report, conventions="both", digits=DIGITS):
    """A readable step-by-step Markdown document of a pick or drag report (or a list of them, one
    after the other).  ``conventions``: "both" (the slides' form, then Blender's, where they
    differ), "lecture" or "blender".  The report is Blender's form (as ``pick_report`` and
    ``drag_report`` return it); one already in the lecture's form can only be written as such."""
    if conventions not in ("both", *FORMS):
        raise ValueError(f"conventions must be 'both', 'lecture' or 'blender', not {conventions!r}")
    if isinstance(report, (list, tuple)):
        return "\n\n".join(to_markdown(r, conventions, digits) for r in report if r is not None)
    kind = kind_of(report)
    if report.get("conventions") == "lecture":
        if conventions != "lecture":
            raise ValueError("this report is in the lecture's form: it can only be written with "
                             "conventions='lecture' (give Blender's form for the others)")
        forms = {"lecture": report}
    else:
        forms = {"blender": report, "lecture": lecture_form(report)}
    shown = FORMS[::-1] if conventions == "both" else (conventions,)
    doc = Document(report, forms, shown, digits)
    title, note_single, steps = DOCUMENTS[kind]
    doc.add(title(report))
    doc.conventions_note(note_single)
    for heading, write in steps:
        doc.heading(2, heading)
        write(doc, report)
    return "\n".join(doc.lines).rstrip() + "\n"


class Document:
    """The Markdown being written: its lines, and the forms of the report it shows."""

    def __init__(self, report, forms, shown, digits):
        self.report, self.forms, self.shown, self.digits, self.lines = report, forms, shown, digits, []

    def add(self, *lines):
        self.lines.extend(lines)

    def heading(self, level, text):
        self.add("", "#" * level + " " + text, "")

    def quote(self, *lines):
        """The slide's words or formula, as a block quote."""
        self.add(*("> " + line for line in lines), "")

    def f(self, x):
        return fmt(x, self.digits)

    def v(self, x):
        return vec(x, self.digits)

    def matrix(self, rows):
        self.add(*matrix_block(rows, self.digits), "")

    def conventions_note(self, single):
        """What the numbers are in: both forms, or (if ``single``) the one shown."""
        if len(self.shown) > 1:
            self.add("", "Where the conventions differ, each step shows " + FORM_NOTES["lecture"]
                     + "; then " + FORM_NOTES["blender"] + ".")
        elif single:
            self.add("", "Numbers in " + FORM_NOTES[self.shown[0]] + ".")

    def per_form(self, write):
        """``write(form_name, report)`` for each form shown, labelled when there are two."""
        for name in self.shown:
            if len(self.shown) > 1:
                self.add(f"*{FORM_NOTES[name][0].upper() + FORM_NOTES[name][1:]}:*", "")
            write(name, self.forms[name])
            if self.lines[-1] != "":
                self.add("")

    def same(self, what="the same numbers in both conventions"):
        if len(self.shown) > 1:
            self.add(f"*({what})*", "")


# --- the pick, a function a step --------------------------------------------------------------------

def _screen_point(md, r):
    sc = r["screen"]
    md.quote("A screen touch or mouse click simply returns the 2D pixel coordinates (x_s, y_s).")
    md.same()
    md.add(f"- screen w × h = {md.f(sc['w'])} × {md.f(sc['h'])} pixels",
           f"- (x_s, y_s) = {md.v([sc['x_s'], sc['y_s']])}: origin top-left, y down (the slides)",
           f"- Blender region (x, y) = {md.v([sc['x_region'], sc['y_region']])}: origin bottom-left, "
           "y up; y = h − y_s", "")


def _m11_m22(md, r):
    pr = r["projection"]
    if pr["is_perspective"]:
        md.quote("m11 = cot(fovy/2) / aspect, m22 = cot(fovy/2)")
        md.same()
        md.add(f"- fovy = {md.f(pr['fovy'])} rad = {md.f(pr['fovy_degrees'])}°, "
               f"aspect = {md.f(pr['aspect'])}",
               f"- m11 = {md.f(pr['m11'])}, m22 = {md.f(pr['m22'])}",
               f"- n = {md.f(pr['near'])}, f = {md.f(pr['far'])}")
    else:
        md.same()
        md.add("An orthographic view: the slides' perspective formulas do not apply; m11 = 2/(r − l), "
               "m22 = 2/(t − b).", "",
               f"- m11 = {md.f(pr['m11'])}, m22 = {md.f(pr['m22'])}",
               f"- n = {md.f(pr['near'])}, f = {md.f(pr['far'])}")
    if any(pr["shift"]):
        md.add(f"- off-centre terms (lens shift / camera-view offset): {md.v(pr['shift'])}: Blender's "
               "projection has them in its third column, the slides' form (−1 times them) in its "
               "third row")
    md.add("")


def _matrices(md, r):
    md.quote("(x_c, y_c, n, 1) [[m11, 0, 0, 0], [0, m22, 0, 0], [0, 0, f/(f−n), 1], [0, 0, −fn/(f−n), 0]]"
             " = (x_c m11, y_c m22, 0, n)",
             "viewport: [[w/2, 0, 0, 0], [0, −h/2, 0, 0], [0, 0, 1/2, 0], [w/2, h/2, 0, 1]]")

    def matrices(name, f):
        p = f["projection"]
        md.add("Projection:", "")
        md.matrix(p["matrix"])
        md.add("Viewport:", "")
        md.matrix(p["viewport"])
    md.per_form(matrices)


def _camera_ray(md, r):
    if r["projection"]["is_perspective"]:
        md.quote("x_c = n/m11 (2x_s/w − 1),  y_c = n/m22 (1 − 2y_s/h)   (the slide prints "
                 "\"2Y_s/w 1\" for y_c: h belongs there, and the sign)",
                 "direction = (1/m11 (2x_s/w − 1), 1/m22 (1 − 2y_s/h), 1)")
    else:
        md.quote("orthographic: x_c = (2x_s/w − 1 − shift_x)/m11, y_c = (1 − 2y_s/h − shift_y)/m22; "
                 "every ray runs along the view axis")
    md.add(f"- NDC (2x_s/w − 1, 1 − 2y_s/h) = {md.v(r['camera']['ndc'])}", "")

    def camera(name, f):
        c = f["camera"]
        md.add(f"- start (x_c, y_c, z) = {md.v(c['start'])}",
               f"- direction = {md.v(c['direction'])}",
               "- back through the projection and viewport matrices:",
               f"  clip = {md.v(c['forward']['clip'])}, NDC = {md.v(c['forward']['ndc'])}, "
               f"{'screen' if name == 'lecture' else 'region (x, y, depth)'} = "
               f"{md.v(c['forward']['screen'])}", "")
    md.per_form(camera)


def _world_ray(md, r):
    md.quote("M_view = TR: T translates by −EYE, R rotates; M_view⁻¹ = R⁻¹T⁻¹, R⁻¹ = Rᵀ, "
             "T⁻¹ translates by +EYE")

    def view(name, f):
        vw = f["view"]
        md.add(f"- EYE = {md.v(vw['eye'])}",
               f"- camera axes in world space: u = {md.v(vw['axes']['u'])}, v = {md.v(vw['axes']['v'])}, "
               f"n = {md.v(vw['axes']['n'])}"
               + (" (n: the direction the camera looks)" if name == "lecture"
                  else " (Blender's camera Z: it looks down −Z)"), "")
        md.add("R:", "")
        md.matrix(vw["R"])
        md.add("R⁻¹ = Rᵀ:", "")
        md.matrix(vw["rotation_inverse"])
        md.add("T⁻¹:", "")
        md.matrix(vw["translation_inverse"])
        md.add(f"M_view⁻¹ = {vw['order']}"
               + (" (column vectors apply the right-hand factor first)" if name == "blender" else "") + ":", "")
        md.matrix(vw["product"])
    md.per_form(view)
    wr = r["world_ray"]
    md.add("World-space ray" + (" (the same numbers in both conventions)" if len(md.shown) > 1 else "")
           + f": origin = {md.v(wr['origin'])}, direction = {md.v(wr['direction'])}", "")


def _objects(md, r):
    md.quote("x(t) = s_x + t d_x, ... into (x − C_x)² + (y − C_y)² + (z − C_z)² = r²  ⇒  at² + bt + c = 0, "
             "t = (−b ± √(b² − 4ac)) / 2a",
             "AABB: the slabs' intervals of t, intersected: [max enter, min exit]")
    md.same("M_world⁻¹ is transposed in the slides' form; the object-space ray and the volumes are "
            "the same numbers in both conventions")
    if not r["objects"]:
        md.add("No pickable object.", "")
    for k, obj in enumerate(r["objects"]):
        _object(md, k, obj)
    if r["objects_omitted"]:
        md.add(f"({r['objects_omitted']} more objects culled, not listed.)", "")
    for sk in r["objects_skipped"]:
        md.add(f"- {sk['label']}: not tested ({sk['reason']})")
    if r["objects_skipped"]:
        md.add("")
    md.add(f"Bounds passed: {', '.join(r['bounds_passed']) or 'none'}", "")


def _object(md, k, obj):
    md.heading(3, f"{obj['label']}: {'passed' if obj['passed'] else 'culled'}")

    def world(name, f):
        md.add("M_world⁻¹:", "")
        md.matrix(f["objects"][k]["inverse_world"])
    md.per_form(world)
    sp, bx = obj["sphere"], obj["box"]
    md.add(f"- object-space ray: s = {md.v(obj['start'])}, d = {md.v(obj['direction'])}")
    if not obj["volumes_read"]:
        md.add("- (geometry not read: the volumes are the stand-ins the pipeline tests first, "
               "from Blender's bounding box)")
    md.add(f"- sphere: C = {md.v(sp['centre'])}, r = {md.f(sp['radius'])}; a = {md.f(sp['a'])}, "
           f"b = {md.f(sp['b'])}, c = {md.f(sp['c'])}, b² − 4ac = {md.f(sp['discriminant'])}")
    if sp["roots"]:
        md.add(f"  roots t = {md.v(sp['roots'])}")
    md.add(f"  {verdict(sp, md.digits)}")
    md.add(f"- box: min = {md.v(bx['min'])}, max = {md.v(bx['max'])}")
    for slab in bx["slabs"]:
        if slab["parallel"]:
            span = "(−∞, ∞): parallel, inside the slab" if slab["inside"] else "empty: parallel, outside the slab"
        else:
            span = f"[{md.f(slab['enter'])}, {md.f(slab['exit'])}]"
        md.add(f"  - {slab['axis']}: {span}")
    interval = "empty" if bx["empty"] else f"[{md.f(bx['enter'])}, {md.f(bx['exit'])}]"
    md.add(f"  combined: {interval}; {verdict(bx, md.digits)}")
    if obj["hit"]:
        md.add(f"- nearest triangle hit: t = {md.f(obj['hit']['t'])}, "
               f"world distance {md.f(obj['hit']['distance'])}")
    md.add("")


def _triangle(md, r):
    md.quote("s + td = ua + vb + wc  ⇒  td + u(c − a) + v(c − b) = c − s  ⇒  td + uA + vB = S",
             "t = |S A B| / |d A B|,  u = |d S B| / |d A B|,  v = |d A S| / |d A B|   (each "
             "denominator the one 3×3 |d A B|: the slides repeat the row d_y A_y B_y)",
             "u ≥ 0, v ≥ 0, u + v ≤ 1; the smallest positive t")
    md.same()
    tri = r["triangle"]
    if tri is None:
        md.add("No triangle hit." if r["mode"] == "exact" else
               f"Mode {r['mode']}: bounding volumes only, no triangles.", "")
        return
    md.add(f"Object {tri['label']}, polygon {tri['polygon']}, loop triangle {tri['triangle']} "
           "(object space):", "",
           f"- a = {md.v(tri['a'])}, b = {md.v(tri['b'])}, c = {md.v(tri['c'])}",
           f"- s = {md.v(tri['start'])}, d = {md.v(tri['direction'])}",
           f"- A = c − a = {md.v(tri['A'])}, B = c − b = {md.v(tri['B'])}, S = c − s = {md.v(tri['S'])}",
           f"- |d A B| = {md.f(tri['det'])}, |S A B| = {md.f(tri['det_t'])}, "
           f"|d S B| = {md.f(tri['det_u'])}, |d A S| = {md.f(tri['det_v'])}",
           f"- (t, u, v) = {md.v([tri['t'], tri['u'], tri['v']])}, w = 1 − u − v = {md.f(tri['w'])}; "
           f"inside: {md.f(tri['inside'])}",
           f"- p = ua + vb + wc = {md.v(tri['point'])} (s + td = {md.v(tri['point_ray'])})",
           f"- p in world space = {md.v(tri['point_world'])}", "")


def _chosen_hit(md, r):
    md.same()
    hit = r["hit"]
    if hit is None:
        md.add("Nothing hit.", "")
    else:
        md.add(f"- object: {hit['object']}" + (f" (instance of {hit['instance']})" if hit["instance"] else ""),
               f"- polygon {fmt(hit['polygon'])}, loop triangle {fmt(hit['triangle'])}",
               f"- location = {md.v(hit['location'])}, normal = {md.v(hit['normal'])}",
               f"- distance = {md.f(hit['distance'])}, t = {md.f(hit['t'])}"
               + (f", barycentric (u, v, w) = {md.v(hit['barycentric'])}" if hit["barycentric"] else ""), "")
    if len(r["hits"]) > 1:
        md.add("Along the ray, nearest first (clicking again cycles through them): "
               + ", ".join(f"{x['label']} ({md.f(x['distance'])})" for x in r["hits"]), "")


PICK_SECTIONS = (
    ("1. The screen point (x_s, y_s)", _screen_point),
    ("2. m11 and m22 from fovy and aspect", _m11_m22),
    ("3. The projection and viewport matrices", _matrices),
    ("4. The camera-space ray: start (x_c, y_c, n) and direction", _camera_ray),
    ("5. The world-space ray: M_view⁻¹ = R⁻¹T⁻¹", _world_ray),
    ("6. Each object: M_world⁻¹, the object-space ray, the bounding volumes", _objects),
    ("7. The hit triangle: Cramer's rule", _triangle),
    ("8. The chosen hit", _chosen_hit),
)


# --- the drag ---------------------------------------------------------------------------------------

def _the_drag(md, r):
    md.add(f"- object: {r['object'] or '(deleted)'}",
           f"- screen w × h = {md.f(r['w'])} × {md.f(r['h'])}; points p (origin top-left, y down): "
           + ", ".join(md.v(p) for p in r["points"]))
    if r["ball"] == "shoemake":
        md.add(f"- Shoemake's ball: centre {md.v(r['centre'])}, radius {md.f(r['radius'])} pixels; "
               "the rotation is [v_0 · v_n, v_0 × v_n] from the drag's start (twice the arc)")
    if r["constraint"]:
        c = r["constraint"]
        md.add(f"- constrained to the {c['space'].lower()} {c['axis']} axis: the ball vectors are "
               "projected onto the plane perpendicular to it")
    if r["snap"]:
        md.add("- snapping to 5°")
    if r["precision"]:
        md.add("- precision: a tenth of the mouse motion")
    md.add("")


def _pairs(md, r):
    md.quote("x' = 2x/w − 1, y' = −2y/h + 1 (q in the 2 × 2 square); v_x = q_x, v_y = q_y, "
             "v_z = √(1 − v_x² − v_y²), v normalised if q_x² + q_y² > 1",
             "axis = v_i × v_{i+1};  θ = arccos(v_i · v_{i+1})")
    if len(md.shown) > 1 or md.shown[0] == "lecture":
        md.add("q, v and v_i × v_{i+1} are in the ball's space (x right, y up, z toward the viewer), "
               "the same numbers in both conventions.  Taken \"as is\" that is Blender's camera space; "
               "in the slides' camera space (z into the screen) the ball's near half has z < 0 and the "
               "same rotation's axis is (−a_x, −a_y, a_z) (a cross product changes sign under the z "
               "reflection; the angle does not).", "")
    for k, pair in enumerate(r["pairs"]):
        _pair(md, k, pair)
    if not r["pairs"]:
        md.add("No motion yet.", "")


def _rim(flag):
    return " (outside the ball: normalised onto the rim)" if flag else ""


def _pair(md, k, pair):
    md.heading(3, f"p_{k + 1} → p_{k + 2}")
    md.add(f"- p_i = {md.v(pair['p_i'])}, p_i+1 = {md.v(pair['p_j'])}",
           f"- q_i = {md.v(pair['q_i'])}, q_i+1 = {md.v(pair['q_j'])}",
           f"- v_i = {md.v(pair['v_i'])}{_rim(pair['rim_i'])}",
           f"- v_i+1 = {md.v(pair['v_j'])}{_rim(pair['rim_j'])}")
    if "v_i_ball" in pair:
        md.add(f"  (on the ball before the constraint: {md.v(pair['v_i_ball'])}, {md.v(pair['v_j_ball'])})")
    md.add(f"- v_i × v_i+1 = {md.v(pair['cross'])}, axis = {md.v(pair['axis'])}",
           f"- v_i · v_i+1 = {md.f(pair['dot'])}, θ = {md.f(pair['angle'])} rad = "
           f"{md.f(pair['angle_degrees'])}°")

    def axes(name, f):
        p = f["pairs"][k]
        md.add(f"- applied: axis in camera space {md.v(p['axis_camera'])}, θ = "
               f"{md.f(p['step_angle_degrees'])}°")
    if len(md.shown) > 1:
        md.add("")
    md.per_form(axes)
    md.add(f"- axis in world space {md.v(pair['axis_world'])}, in the object's space "
           f"{md.v(pair['axis_object'])}")
    if pair["consistent"] is not None:
        md.add(f"- the slide's rotation is the one applied: {md.f(pair['consistent'])}")
    md.add("")


def _whole_drag(md, r):
    def total(name, f):
        t = f["total"]
        md.add(f"- camera space: axis {md.v(t['axis_camera'])}, θ = {md.f(t['angle'])} rad = "
               f"{md.f(t['angle_degrees'])}°", "")
    md.per_form(total)
    t = r["total"]
    md.add(f"- world space: axis {md.v(t['axis_world'])}",
           f"- the object's space (applied before its world transform): axis {md.v(t['axis_object'])}, "
           f"θ = {md.f(t['angle_object_degrees'])}°", "")


DRAG_SECTIONS = (
    ("1. The drag", _the_drag),
    ("2. Each pair of successive points p_i, p_i+1", _pairs),
    ("3. The whole drag", _whole_drag),
)

PICK_HEADINGS = tuple(heading for heading, _ in PICK_SECTIONS)
DRAG_HEADINGS = tuple(heading for heading, _ in DRAG_SECTIONS)

#: per kind of report: its title, whether a one-form document says its form, and its steps
DOCUMENTS = {
    "pick": (lambda r: f"# Pickball: picking step by step (mode: {r['mode']})", True, PICK_SECTIONS),
    "drag": (lambda r: f"# Pickball: the arcball drag step by step ({r['ball']} ball)", False, DRAG_SECTIONS),
}
