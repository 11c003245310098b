# SPDX-License-Identifier: GPL-3.0-or-later
"""The words the lecture's pictures write beside what they draw: one function a label, so that
the demo's figures (``scripts/figures/``) and the lecture drawn in the viewport
(``operators/lecture_draw.py``) say the same thing in the same words, with the numbers written
by ``text`` to the same digits.

Numbers come from a report (``report.pick_report`` / ``drag_report``) in the form the reader
chose: world-space numbers and t are the same in both forms; the camera-space start point is
(x_c, y_c, n) in the slides' form (the camera looks down +z) and (x_c, y_c, −n) in Blender's
(``conventions``).
"""

from .text import fmt, vec

DIGITS = 4        # significant digits of a value in a picture (the Markdown has text.DIGITS)
VECTOR_DIGITS = 3  # of each coordinate of a vector in a picture

SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def sub(n):
    """n in subscript digits: p₁₀."""
    return str(n).translate(SUBSCRIPTS)


def step(k, text):
    """A label of lecture step k: "3. text" (the number of the panel's step)."""
    return f"{k}. {text}" if k else text


# --- the pick ----------------------------------------------------------------------------------

def screen_point(x_s, y_s):
    return f"(x_s, y_s) = {vec((x_s, y_s), DIGITS)}"


def screen_size(w, h):
    return f"w × h = {fmt(w)} × {fmt(h)} pixels"


def screen_origin():
    return "(0, 0)"


def ndc(x, y):
    return f"NDC (2x_s/w − 1, 1 − 2y_s/h) = {vec((x, y), DIGITS)}"


def ndc_corner(x, y):
    """A corner of the 2 × 2 square: "(−1, 1)"."""
    return vec((x, y))


def near_plane(n):
    return f"near plane z = n = {fmt(n, DIGITS)}"


def ray_start(start, form):
    """The camera-space ray's start on the near plane, as the form writes it."""
    name = "(x_c, y_c, n)" if form == "lecture" else "(x_c, y_c, −n)"
    return f"{name} = {vec(start, VECTOR_DIGITS)}"


def eye():
    return "EYE (the camera)"


def eye_at(eye):
    return f"EYE = {vec(eye, VECTOR_DIGITS)}"


def camera_axis(name):
    """One of the camera's axes u, v, n (the rows of R)."""
    return name


def world_ray(origin, direction):
    return f"world ray o + t·d: o = {vec(origin, VECTOR_DIGITS)}, d = {vec(direction, VECTOR_DIGITS)}"


def object_space(label, start):
    return f"{label}: M_world⁻¹, s = {vec(start, VECTOR_DIGITS)}"


def t_value(t):
    """A value of the ray's parameter: "t = 2.31"."""
    return f"t = {fmt(t, DIGITS)}"


def volume_t(name, t):
    """A bounding volume's entry on the ray: "sphere t = 2.31"."""
    return f"{name} {t_value(t)}"


def passed(label):
    return f"{label}: passed"


def culled(label, failed):
    """``failed``: the volumes whose test failed ("sphere", "box")."""
    return f"{label}: culled ({' and '.join(failed)} test failed)"


def vertex(name):
    return name


def barycentric(t, u, v, w):
    return f"{t_value(t)}, u = {fmt(u, 3)}, v = {fmt(v, 3)}, w = {fmt(w, 3)}"


def weight(name, value, part):
    """One weight as an area ratio: "u = area(p,b,c) / area(a,b,c) = 0.31"."""
    return f"{name} = area({part}) / area(a,b,c) = {fmt(value, 3)}"


def hit(label, t):
    return f"hit: {label}, {t_value(t)}"


def no_hit():
    return "nothing hit"


def no_triangle(mode):
    return f"no triangle: mode {mode}"


# --- a student's answers, beside Pickball's ----------------------------------------------------

def yours(text):
    """A label of the student's answer: "yours: text"."""
    return f"yours: {text}"


def yours_missed(name):
    return yours(f"{name} missed")


# --- the drag ----------------------------------------------------------------------------------

def angle(degrees):
    """The rotation axis and the drag's accumulated angle."""
    return f"rotation axis, angle = {fmt(degrees, 3)}°"


def drag_point(k):
    return f"p{sub(k)}"


def ball_point(k):
    return f"v{sub(k)}"


SQUARE_EDGES = (("x' = −1", (-1.0, 0.0)), ("x' = 1", (1.0, 0.0)), ("y' = 1", (0.0, 1.0)), ("y' = −1", (0.0, -1.0)))


# --- the panel's rows of one step --------------------------------------------------------------

def step_rows(r, k, digits=DIGITS):
    """The numbers of pick step k (``marks.PICK_STEPS``) of report ``r`` (in the form to show), as
    (name, value) rows: what the panel highlights while the viewport draws that step."""
    sc, pr, cam, vw, wr = r["screen"], r["projection"], r["camera"], r["view"], r["world_ray"]
    lecture = r["conventions"] == "lecture"
    rows = []
    if k == 1:
        rows += [("(x_s, y_s)", vec((sc["x_s"], sc["y_s"]), digits)),
                 ("w × h", f"{fmt(sc['w'], digits)} × {fmt(sc['h'], digits)}")]
    elif k == 2:
        rows += [("NDC", vec(cam["ndc"], digits)), ("m11", fmt(pr["m11"], digits)), ("m22", fmt(pr["m22"], digits))]
        if pr["is_perspective"]:
            rows += [("fovy", f"{fmt(pr['fovy_degrees'], digits)}°"), ("aspect", fmt(pr["aspect"], digits))]
    elif k == 3:
        rows += [("(x_c, y_c, n)" if lecture else "(x_c, y_c, −n)", vec(cam["start"], digits)),
                 ("direction", vec(cam["direction"], digits)), ("n", fmt(cam["near"], digits))]
    elif k == 4:
        rows += [("EYE", vec(vw["eye"], digits)), ("M_view⁻¹", vw["order"]),
                 ("origin", vec(wr["origin"], digits)), ("direction", vec(wr["direction"], digits))]
    elif k == 5:
        for obj in r["objects"]:
            rows += [(f"{obj['label']}: s", vec(obj["start"], digits)), ("d", vec(obj["direction"], digits))]
    elif k == 6:
        for obj in r["objects"]:
            for name in ("sphere", "box"):
                vol = obj[name]
                if vol["tested"]:
                    verdict = f"t = {fmt(vol['t'], digits)}" if vol["passed"] else "fail"
                    rows.append((f"{obj['label']}: {name}", verdict))
    elif k == 7:
        tri = r["triangle"]
        if tri is None:
            rows.append(("triangle", "none: " + ("nothing hit" if r["hit"] is None else f"mode {r['mode']}")))
        else:
            rows += [("|d A B|", fmt(tri["det"], digits)), ("t", fmt(tri["t"], digits)),
                     ("u", fmt(tri["u"], digits)), ("v", fmt(tri["v"], digits)), ("w", fmt(tri["w"], digits))]
    elif k == 8:
        h = r["hit"]
        if h is None:
            rows.append(("hit", "nothing"))
        else:
            rows += [("object", h["label"]), ("t", fmt(h["t"], digits)), ("location", vec(h["location"], digits)),
                     ("distance", fmt(h["distance"], digits))]
    else:
        raise ValueError(f"no pick step {k!r}")
    return rows
