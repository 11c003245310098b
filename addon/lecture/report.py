# SPDX-License-Identifier: GPL-3.0-or-later
"""The step-by-step report: every number of the slides for one pick or one arcball drag.

Nothing here computes a step of its own: each number comes from the function the pipeline uses
(``rays``, ``PickScene``, ``bounds``, ``triangles``, ``picking.hits_along``; ``arcball`` and the
``ArcballDrag`` itself), so the report shows what Pickball did, and its hit is ``picking.pick``'s.
Reports are plain dicts of floats, ints, strings, bools, lists and None (``json.dumps(report,
allow_nan=False)`` works): a value that does not exist, such as the t of a missed volume or an
infinite slab bound, is None, with a flag saying why where it matters.

Two forms of the same numbers (``addon/conventions.py`` converts, nothing else does):

- ``"blender"`` (what ``pick_report`` and ``drag_report`` return): column vectors (``M v``), the
  camera looking down −Z (near plane z = −n, ray direction z = −1), NDC z in [−1, 1], region
  pixels with y up (the screen point is given as the lecture's (x_s, y_s), y down, all the same).
- ``"lecture"`` (``lecture_form(report)``): the slides' form: row vectors (``v M``: every matrix
  transposed), the camera looking down +z (camera-space z negated: near plane +n, direction z +1),
  depth in [0, 1], the viewport with y down.

World and object spaces are the same numbers in both (only their matrices are transposed), and
so are the object-space ray, the bounding volumes, the Cramer determinants and the hit.

``to_markdown(report, conventions="both")`` writes either report as a Markdown document, one
heading per step of the lecture (``PICK_HEADINGS``, ``DRAG_HEADINGS``), each with the slide's
formula and the numbers.
"""

import copy
import math

import numpy as np

from . import arcball, bounds, conventions as conv, picking, projection, rays, triangles

FORMS = ("blender", "lecture")
DIGITS = 6  # significant digits in the Markdown

PICK_HEADINGS = (
    "1. The screen point (x_s, y_s)",
    "2. m11 and m22 from fovy and aspect",
    "3. The projection and viewport matrices",
    "4. The camera-space ray: start (x_c, y_c, n) and direction",
    "5. The world-space ray: M_view⁻¹ = R⁻¹T⁻¹",
    "6. Each object: M_world⁻¹, the object-space ray, the bounding volumes",
    "7. The hit triangle: Cramer's rule",
    "8. The chosen hit",
)
DRAG_HEADINGS = (
    "1. The drag",
    "2. Each pair of successive points p_i, p_i+1",
    "3. The whole drag",
)

FORM_NOTES = {
    "lecture": "the slides' form: row vectors (v M), the camera looks down +z, depth in [0, 1], "
               "screen y down",
    "blender": "Blender's form: column vectors (M v), the camera looks down −Z, NDC z in [−1, 1], "
               "region y up",
}


# --- plain values ------------------------------------------------------------------------------

def _f(x):
    """A float, or None when it is not finite (JSON has no inf or NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _v(a):
    return [_f(x) for x in np.asarray(a, dtype=float).ravel()]


def _m(a):
    return [[_f(x) for x in row] for row in np.asarray(a, dtype=float)]


def _arr(x):
    """A report's vector or matrix back as a float array (None -> NaN)."""
    return np.array([[np.nan if y is None else y for y in row] for row in x] if x and isinstance(x[0], list)
                    else [np.nan if y is None else y for y in x], dtype=float)


# --- the pick ----------------------------------------------------------------------------------

def pick_report(view, items, x_s, y_s, mode="exact", *, read_all=True, max_objects=None,
                conventions="blender"):
    """Every number of the slides for a pick at the lecture's screen point (x_s, y_s) (origin
    top-left, y down, continuous pixels) through ``view`` (a ``rays.View``) against ``items``
    (Pickables, or a PickScene), in ``mode`` (``picking.MODES``).

    ``read_all`` reads every object's geometry first, so each object shows its own tight sphere
    and box; without it an object whose geometry the pipeline has not read shows the stand-in
    volumes the pipeline tested (Blender's bounding box), flagged ``volumes_read: False``.  The
    hit and the objects passed are the same either way.  ``max_objects`` keeps the report short
    in a big scene: every object whose volumes passed, then the others up to that many in all.
    Returns Blender's form; ``conventions="lecture"`` returns ``lecture_form`` of it.

    Keys: kind, conventions, mode, screen, projection, camera, view, world_ray, objects,
    objects_omitted, objects_skipped, triangle, hit, hits, bounds_passed, agrees.
    """
    if mode not in picking.MODES:
        raise ValueError(f"mode must be one of {', '.join(picking.MODES)}, not {mode!r}")
    if conventions not in FORMS:
        raise ValueError(f"conventions must be one of {', '.join(FORMS)}, not {conventions!r}")
    x_s, y_s = float(x_s), float(y_s)
    w, h = float(view.width), float(view.height)
    x_region, y_region = conv.region_from_screen(x_s, y_s, h)
    x_ndc, y_ndc = rays.normalized_device_xy(x_s, y_s, w, h)
    start_c, dir_c = rays.camera_ray(x_s, y_s, view)
    inv_view = rays.inverse_view(view.view_matrix)
    origin_w, direction_w = rays.world_ray(start_c, dir_c, view)

    if isinstance(items, picking.PickScene):
        scene, skipped = items, []
    else:
        items = list(items)
        scene = picking.PickScene(items)
        kept = {id(i) for i in scene.items}
        skipped = [{"label": i.label, "reason": "zero scale: M_world cannot be inverted"
                    if i.inverse_world is None else "no triangles"} for i in items if id(i) not in kept]
    if read_all:
        scene.load()
    found, passed = picking.hits_along(scene, origin_w, direction_w, mode)
    hit = found[0] if found else None

    report = {
        "kind": "pick",
        "conventions": "blender",
        "mode": mode,
        "screen": {"x_s": x_s, "y_s": y_s, "w": w, "h": h,
                   "x_region": float(x_region), "y_region": float(y_region)},
        "projection": _projection(view),
        "camera": _camera(view, x_ndc, y_ndc, start_c, dir_c),
        "view": _view(view, inv_view),
        "world_ray": {"origin": _v(origin_w), "direction": _v(direction_w)},
    }
    objects, rows, s_all, d_all = [], [], None, None
    if scene.items:
        s_all, d_all = scene.object_rays(origin_w, direction_w)
        t_sphere, t_box = scene.bounds_t(s_all, d_all, mode)
        passing = np.isfinite(t_sphere) & np.isfinite(t_box)
        rows = list(np.flatnonzero(passing)) + list(np.flatnonzero(~passing))
        if max_objects is not None:
            rows = rows[:max(int(max_objects), int(passing.sum()))]
        rows.sort()
        for k in rows:
            objects.append(_object(scene, k, s_all[k], d_all[k], mode, t_sphere[k], t_box[k], found))
    report["objects"] = objects
    report["objects_omitted"] = len(scene.items) - len(rows)
    report["objects_skipped"] = skipped
    report["triangle"] = _triangle(scene, hit, s_all, d_all) if hit is not None and hit.triangle is not None else None
    report["hit"] = _hit(hit)
    report["hits"] = [{"label": x.item.label, "object": x.name, "instance": x.instance_name,
                       "distance": _f(x.distance), "t": _f(x.t), "polygon": x.polygon,
                       "triangle": x.triangle} for x in found]
    report["bounds_passed"] = list(passed)
    report["agrees"] = _agrees(report, hit)
    return lecture_form(report) if conventions == "lecture" else report


def _projection(view):
    p = np.asarray(view.projection, dtype=float)
    out = {"is_perspective": bool(view.is_perspective), "m11": view.m11, "m22": view.m22,
           "near": view.near, "far": view.far, "shift": list(view.shift),
           "fovy": None, "fovy_degrees": None, "aspect": None,
           "matrix": _m(p), "viewport": _m(conv.blender_viewport(view.width, view.height))}
    if view.is_perspective:
        fovy, aspect = projection.fovy_aspect(view.m11, view.m22)
        out.update(fovy=fovy, fovy_degrees=math.degrees(fovy), aspect=aspect)
    return out


def _forward(start, projection_matrix, viewport, form):
    """The start point sent forwards through the form's projection and viewport matrices (the
    slides' check: it must land on (x_s, y_s), on the near plane: depth 0)."""
    point = np.append(np.asarray(start, dtype=float), 1.0)
    p, vp = np.asarray(projection_matrix, dtype=float), np.asarray(viewport, dtype=float)
    clip = point @ p if form == "lecture" else p @ point
    ndc = clip / clip[3]
    screen = ndc @ vp if form == "lecture" else vp @ ndc
    return {"clip": _v(clip), "ndc": _v(ndc), "screen": _v(screen)}


def _camera(view, x_ndc, y_ndc, start, direction):
    out = {"ndc": [_f(x_ndc), _f(y_ndc)], "near": view.near,
           "start": _v(start), "direction": _v(direction)}
    out["forward"] = _forward(start, view.projection,
                              conv.blender_viewport(view.width, view.height), "blender")
    return out


def _view(view, inv_view):
    m = np.asarray(view.view_matrix, dtype=float)
    r = m[:3, :3]
    eye = inv_view[:3, 3]
    r_inv, t_inv = np.eye(4), np.eye(4)
    r_inv[:3, :3] = r.T          # "the inverse of a rotation is simply its transpose"
    t_inv[:3, 3] = eye           # T⁻¹: a translation by +EYE
    return {"matrix": _m(m), "R": _m(r), "eye": _v(eye),
            "axes": {"u": _v(r[0]), "v": _v(r[1]), "n": _v(r[2])},
            "rotation_inverse": _m(r_inv), "translation_inverse": _m(t_inv),
            "order": "T⁻¹R⁻¹", "product": _m(t_inv @ r_inv), "inverse": _m(inv_view)}


def _object(scene, k, s, d, mode, t_sphere, t_box, found):
    item = scene.items[k]
    centre, radius = scene.centres[k], float(scene.radii[k])
    lo, hi = scene.box_min[k], scene.box_max[k]
    a, b, c, disc = (float(x) for x in bounds.ray_sphere_quadratic(s, d, centre, radius))
    roots = None
    if disc >= 0.0 and a > 0.0:
        root = math.sqrt(disc)
        roots = [_f((-b - root) / (2.0 * a)), _f((-b + root) / (2.0 * a))]
    enter, leave = bounds.ray_aabb_slabs(s, d, lo, hi)
    t_in, t_out = float(bounds.max3(enter)), float(bounds.min3(leave))
    slabs = []
    for axis in range(3):
        parallel = bool(d[axis] == 0.0)
        slabs.append({"axis": "xyz"[axis], "enter": _f(enter[axis]), "exit": _f(leave[axis]),
                      "parallel": parallel,
                      "inside": bool(lo[axis] <= s[axis] <= hi[axis]) if parallel else None})
    sphere_tested, box_tested = mode != "box", mode != "sphere"
    sphere_pass, box_pass = bool(np.isfinite(t_sphere)), bool(np.isfinite(t_box))
    own = next((x for x in found if x.item is item), None)
    return {
        "label": item.label, "object": item.name, "instance": item.instance_name,
        "volumes_read": bool(scene.loaded[k]),
        "matrix_world": _m(item.matrix_world), "inverse_world": _m(scene.inverse[k]),
        "start": _v(s), "direction": _v(d),
        "sphere": {"tested": sphere_tested, "centre": _v(centre), "radius": radius,
                   "a": a, "b": b, "c": c, "discriminant": disc, "roots": roots,
                   "t": _f(bounds.ray_sphere(s, d, centre, radius)) if sphere_tested else None,
                   "passed": sphere_pass},
        "box": {"tested": box_tested, "min": _v(lo), "max": _v(hi), "slabs": slabs,
                "enter": _f(t_in), "exit": _f(t_out), "empty": not t_in <= t_out,
                "t": _f(bounds.ray_aabb(s, d, lo, hi)) if box_tested else None, "passed": box_pass},
        "passed": sphere_pass and box_pass,
        "hit": None if own is None else {"distance": _f(own.distance), "t": _f(own.t),
                                         "polygon": own.polygon, "triangle": own.triangle},
    }


def _triangle(scene, hit, s_all, d_all):
    k = next(i for i, item in enumerate(scene.items) if item is hit.item)
    geo = hit.item.geometry
    a, b, c = geo.vertices_of(geo.index_of_triangle(hit.triangle))
    s, d = s_all[k], d_all[k]
    det, det_t, det_u, det_v = (float(x[0]) for x in triangles.cramer_determinants(
        s, d, a[None], b[None], c[None]))
    t, u, v = det_t / det, det_u / det, det_v / det
    w = 1.0 - u - v
    p = picking.barycentric_point(a, b, c, u, v)
    m = hit.item.matrix_world
    return {
        "label": hit.item.label, "object": hit.name, "polygon": hit.polygon, "triangle": hit.triangle,
        "start": _v(s), "direction": _v(d),
        "a": _v(a), "b": _v(b), "c": _v(c),
        "a_world": _v(rays.transform_points(m, a)), "b_world": _v(rays.transform_points(m, b)),
        "c_world": _v(rays.transform_points(m, c)),
        "A": _v(c - a), "B": _v(c - b), "S": _v(c - s),
        "det": det, "det_t": det_t, "det_u": det_u, "det_v": det_v,
        "t": t, "u": u, "v": v, "w": w,
        "inside": bool(u >= 0.0 and v >= 0.0 and u + v <= 1.0 and t > 0.0),
        "point": _v(p), "point_ray": _v(s + t * d), "point_world": _v(rays.transform_points(m, p)),
    }


def _hit(hit):
    if hit is None:
        return None
    return {"label": hit.item.label, "object": hit.name, "instance": hit.instance_name,
            "polygon": hit.polygon, "triangle": hit.triangle, "location": _v(hit.location),
            "normal": _v(hit.normal), "distance": _f(hit.distance), "t": _f(hit.t),
            "barycentric": None if hit.barycentric is None else [_f(x) for x in hit.barycentric]}


def _agrees(report, hit):
    """Whether the report's own numbers say what the pipeline said (they are the same functions:
    these only catch a report that reads the wrong object or triangle)."""
    # every object that passed is listed (max_objects never leaves one out), in the scene's order
    out = {"passed": [o["label"] for o in report["objects"] if o["passed"]] == report["bounds_passed"]}
    tri = report["triangle"]
    if tri is not None:
        scale = max(1.0, abs(hit.t))
        out["triangle"] = bool(abs(tri["t"] - hit.t) <= 1e-9 * scale
                               and np.allclose([tri["u"], tri["v"], tri["w"]], hit.barycentric, atol=1e-9)
                               and np.allclose(tri["point_world"], hit.location, rtol=1e-9, atol=1e-9))
    return out


# --- the drag ----------------------------------------------------------------------------------

def _ball_q(drag, p):
    """p -> q, the point in the ball's square: the lecture's normalised 2 × 2 square, or for
    Shoemake's ball the offset from its centre in radii (as ``arcball.ball_point`` takes it)."""
    if drag.ball == "lecture":
        return arcball.normalize_to_square(p[0], p[1], drag.view.width, drag.view.height)
    return np.array([(p[0] - drag.centre[0]) / drag.radius, (drag.centre[1] - p[1]) / drag.radius])


def _quaternions_agree(axis_a, angle_a, axis_b, angle_b, tol=1e-9):
    qa = arcball.quaternion(axis_a, angle_a) if np.any(axis_a) else arcball.IDENTITY
    qb = arcball.quaternion(axis_b, angle_b) if np.any(axis_b) else arcball.IDENTITY
    return bool(abs(float(np.dot(qa, qb))) >= 1.0 - tol)


def drag_report(drag, conventions="blender"):
    """Every number of the arcball slides for ``drag`` (an ``addon.drag.ArcballDrag`` after some
    moves): per pair of successive points p_i, p_{i+1}: q (the square), v (on the ball; ``rim``:
    normalised onto the rim), v_i × v_{i+1} and the axis, the angle acos(v_i · v_{i+1}); the axis
    in camera, world and object space, from ``drag.steps`` (what the drag applied; ``consistent``
    says the slide's formula gives the same rotation); and the whole drag's rotation.

    Keys: kind, conventions, object, ball, w, h, constraint, snap, precision, centre, radius,
    points, pairs, steps_consistent, total.
    """
    if conventions not in FORMS:
        raise ValueError(f"conventions must be one of {', '.join(FORMS)}, not {conventions!r}")
    try:
        name = drag.obj.name
    except ReferenceError:  # the object was deleted: the numbers are still the drag's
        name = None
    w, h = float(drag.view.width), float(drag.view.height)
    r_view = drag.view_rotation
    pairs = []
    for i in range(1, len(drag.points)):
        p_i, p_j = drag.points[i - 1], drag.points[i]
        q_i, q_j = _ball_q(drag, p_i), _ball_q(drag, p_j)
        ball_i, ball_j = arcball.project_to_sphere(q_i), arcball.project_to_sphere(q_j)
        v_i, v_j = drag._vector(p_i), drag._vector(p_j)  # the ball's vectors, constrained if set
        cross = np.cross(v_i, v_j)
        axis, angle = arcball.rotation_between(v_i, v_j)
        axis_c, axis_o, step_angle = drag.steps[i - 1]
        pair = {
            "p_i": _v(p_i), "p_j": _v(p_j), "q_i": _v(q_i), "q_j": _v(q_j),
            "rim_i": bool(q_i @ q_i > 1.0), "rim_j": bool(q_j @ q_j > 1.0),
            "v_i": _v(v_i), "v_j": _v(v_j),
            "cross": _v(cross), "dot": _f(np.dot(v_i, v_j)),
            "axis": _v(axis), "angle": _f(angle), "angle_degrees": _f(math.degrees(angle)),
            "axis_camera": _v(axis_c), "axis_world": _v(r_view.T @ axis_c), "axis_object": _v(axis_o),
            "step_angle": _f(step_angle), "step_angle_degrees": _f(math.degrees(step_angle)),
            # the lecture's ball applies the slide's rotation per pair; Shoemake's the change of
            # its start-to-here quaternion, which is not the pair's (twice the arc)
            "consistent": _quaternions_agree(axis, angle, axis_c, step_angle) if drag.ball == "lecture" else None,
        }
        if drag.constraint is not None:
            pair["v_i_ball"], pair["v_j_ball"] = _v(ball_i), _v(ball_j)
        pairs.append(pair)
    total_c = drag.total_camera()
    axis_c, angle = arcball.axis_angle(total_c)
    axis_o, angle_o = drag.total_object()
    constraint = None
    if drag.constraint is not None:
        constraint = {"axis": "XYZ"[drag.constraint[0]], "space": drag.constraint[1],
                      "axis_camera": _v(drag.constraint_axis_camera())}
    consistent = [p["consistent"] for p in pairs if p["consistent"] is not None]
    report = {
        "kind": "drag", "conventions": "blender", "object": name, "ball": drag.ball, "w": w, "h": h,
        "constraint": constraint, "snap": bool(drag.snap), "precision": bool(drag.precision),
        "centre": _v(drag.centre), "radius": _f(drag.radius),
        "view_rotation": _m(r_view),
        "points": [_v(p) for p in drag.points],
        "pairs": pairs,
        "steps_consistent": all(consistent) if consistent else None,
        "total": {"quaternion_camera": _v(total_c), "axis_camera": _v(axis_c),
                  "axis_world": _v(r_view.T @ axis_c) if axis_c.any() else _v(axis_c),
                  "angle": _f(angle), "angle_degrees": _f(math.degrees(angle)),
                  "axis_object": _v(axis_o), "angle_object": _f(angle_o),
                  "angle_object_degrees": _f(math.degrees(angle_o))},
    }
    return lecture_form(report) if conventions == "lecture" else report


# --- the lecture's form --------------------------------------------------------------------------

def lecture_form(report):
    """The same report in the slides' form (see the module's docstring), by ``conventions``:
    matrices transposed (``row_from_column``; into and out of camera space with the z flip:
    ``lecture_world_to_camera``, ``lecture_camera_to_world``), camera-space points and vectors
    with z negated (``lecture_from_blender_camera``), the projection with depth in [0, 1]
    (``lecture_projection_from_blender``), the slides' viewport (``lecture_viewport``), and a
    camera-space rotation axis as the pseudo-vector it is (``lecture_from_blender_axis``).
    Returns a new dict; a report in the lecture's form comes back as a copy."""
    out = copy.deepcopy(report)
    if report.get("conventions") == "lecture":
        return out
    out["conventions"] = "lecture"
    if report["kind"] == "pick":
        _lecture_pick(out)
    elif report["kind"] == "drag":
        _lecture_drag(out)
    else:
        raise ValueError(f"not a Pickball report: kind {report.get('kind')!r}")
    return out


def _lecture_pick(out):
    pr, cam, view = out["projection"], out["camera"], out["view"]
    p_lec = conv.lecture_projection_from_blender(_arr(pr["matrix"]))
    pr["matrix"] = _m(p_lec)
    pr["viewport"] = _m(conv.lecture_viewport(out["screen"]["w"], out["screen"]["h"]))
    cam["start"] = _v(conv.lecture_from_blender_camera(_arr(cam["start"])))
    cam["direction"] = _v(conv.lecture_from_blender_camera(_arr(cam["direction"])))
    cam["forward"] = _forward(cam["start"], pr["matrix"], pr["viewport"], "lecture")
    r_inv = conv.lecture_camera_to_world(_arr(view["rotation_inverse"]))
    t_inv = conv.row_from_column(_arr(view["translation_inverse"]))
    view.update(matrix=_m(conv.lecture_world_to_camera(_arr(view["matrix"]))),
                R=_m(conv.lecture_world_to_camera(_arr(view["R"]))),
                axes={"u": _v(r_inv[0, :3]), "v": _v(r_inv[1, :3]), "n": _v(r_inv[2, :3])},
                rotation_inverse=_m(r_inv), translation_inverse=_m(t_inv),
                order="R⁻¹T⁻¹", product=_m(r_inv @ t_inv),
                inverse=_m(conv.lecture_camera_to_world(_arr(view["inverse"]))))
    for obj in out["objects"]:
        obj["matrix_world"] = _m(conv.row_from_column(_arr(obj["matrix_world"])))
        obj["inverse_world"] = _m(conv.row_from_column(_arr(obj["inverse_world"])))


def _lecture_drag(out):
    """The ball's own numbers (q, v, v_i × v_{i+1}) stay: the ball is its own space.  Rotation
    axes in camera space are cross products (``lecture_from_blender_axis``), and so is a
    quaternion's vector part; the constraint axis is a direction (``lecture_from_blender_camera``)."""
    out["view_rotation"] = _m(conv.lecture_world_to_camera(_arr(out["view_rotation"])))
    for pair in out["pairs"]:
        pair["axis_camera"] = _v(conv.lecture_from_blender_axis(_arr(pair["axis_camera"])))
    total = out["total"]
    total["axis_camera"] = _v(conv.lecture_from_blender_axis(_arr(total["axis_camera"])))
    q = _arr(total["quaternion_camera"])
    total["quaternion_camera"] = [q[0], *_v(conv.lecture_from_blender_axis(q[1:]))]
    if out["constraint"] is not None:
        c = out["constraint"]
        c["axis_camera"] = _v(conv.lecture_from_blender_camera(_arr(c["axis_camera"])))


# --- Markdown ------------------------------------------------------------------------------------

def fmt(x, digits=DIGITS):
    """One value as text: numbers to ``digits`` significant digits (no "-0"), None as "—"."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    text = f"{x:.{digits}g}"
    return "0" if text in ("-0", "0") or float(text) == 0.0 else text


def vec(values, digits=DIGITS):
    return "(" + ", ".join(fmt(x, digits) for x in values) + ")"


def matrix_block(rows, digits=DIGITS):
    """A matrix as a fenced block, columns aligned."""
    cells = [[fmt(x, digits) for x in row] for row in rows]
    width = max(len(c) for row in cells for c in row)
    return ["```", *("  ".join(c.rjust(width) for c in row) for row in cells), "```"]


def to_markdown(report, conventions="both", digits=DIGITS):
    """A readable step-by-step Markdown document of a pick or drag report (or a list of them, one
    after the other).  ``conventions``: "both" (the slides' form, then Blender's, where they
    differ), "lecture" or "blender".  The report is Blender's form (as ``pick_report`` and
    ``drag_report`` return it); one already in the lecture's form can only be written as such."""
    if conventions not in ("both", *FORMS):
        raise ValueError(f"conventions must be 'both', 'lecture' or 'blender', not {conventions!r}")
    if isinstance(report, (list, tuple)):
        return "\n\n".join(to_markdown(r, conventions, digits) for r in report if r is not None)
    if report.get("conventions") == "lecture":
        if conventions != "lecture":
            raise ValueError("this report is in the lecture's form: it can only be written with "
                             "conventions='lecture' (give Blender's form for the others)")
        forms = {"lecture": report, "base": report}
    else:
        forms = {"blender": report, "lecture": lecture_form(report), "base": report}
    shown = FORMS[::-1] if conventions == "both" else (conventions,)
    md = _Markdown(forms, shown, digits)
    if report["kind"] == "pick":
        _pick_markdown(md)
    elif report["kind"] == "drag":
        _drag_markdown(md)
    else:
        raise ValueError(f"not a Pickball report: kind {report.get('kind')!r}")
    return "\n".join(md.lines).rstrip() + "\n"


class _Markdown:
    def __init__(self, forms, shown, digits):
        self.forms, self.shown, self.digits, self.lines = forms, shown, digits, []

    def add(self, *lines):
        self.lines.extend(lines)

    def heading(self, level, text):
        self.add("", "#" * level + " " + text, "")

    def quote(self, *lines):
        self.add(*("> " + line for line in lines), "")

    def f(self, x):
        return fmt(x, self.digits)

    def v(self, x):
        return vec(x, self.digits)

    def matrix(self, rows):
        self.add(*matrix_block(rows, self.digits), "")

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


def _pick_markdown(md):
    r = md.forms["base"]  # for the numbers that are the same in both forms
    sc, pr = r["screen"], r["projection"]
    md.add(f"# Pickball: picking step by step (mode: {r['mode']})")
    if len(md.shown) > 1:
        md.add("", "Where the conventions differ, each step shows " + FORM_NOTES["lecture"]
               + "; then " + FORM_NOTES["blender"] + ".")
    else:
        md.add("", "Numbers in " + FORM_NOTES[md.shown[0]] + ".")

    md.heading(2, PICK_HEADINGS[0])
    md.quote("A screen touch or mouse click simply returns the 2D pixel coordinates (x_s, y_s).")
    md.same()
    md.add(f"- screen w × h = {md.f(sc['w'])} × {md.f(sc['h'])} pixels",
           f"- (x_s, y_s) = {md.v([sc['x_s'], sc['y_s']])}: origin top-left, y down (the slides)",
           f"- Blender region (x, y) = {md.v([sc['x_region'], sc['y_region']])}: origin bottom-left, "
           "y up; y = h − y_s", "")

    md.heading(2, PICK_HEADINGS[1])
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

    md.heading(2, PICK_HEADINGS[2])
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

    md.heading(2, PICK_HEADINGS[3])
    if pr["is_perspective"]:
        md.quote("x_c = n/m11 (2x_s/w − 1),  y_c = n/m22 (1 − 2y_s/h)   (the slide prints "
                 "\"2Y_s/w 1\" for y_c: h belongs there, and the sign)",
                 "direction = (1/m11 (2x_s/w − 1), 1/m22 (1 − 2y_s/h), 1)")
    else:
        md.quote("orthographic: x_c = (2x_s/w − 1 − shift_x)/m11, y_c = (1 − 2y_s/h − shift_y)/m22; "
                 "every ray runs along the view axis")
    cam = r["camera"]
    md.add(f"- NDC (2x_s/w − 1, 1 − 2y_s/h) = {md.v(cam['ndc'])}", "")

    def camera(name, f):
        c = f["camera"]
        md.add(f"- start (x_c, y_c, z) = {md.v(c['start'])}",
               f"- direction = {md.v(c['direction'])}",
               "- back through the projection and viewport matrices:",
               f"  clip = {md.v(c['forward']['clip'])}, NDC = {md.v(c['forward']['ndc'])}, "
               f"{'screen' if name == 'lecture' else 'region (x, y, depth)'} = "
               f"{md.v(c['forward']['screen'])}", "")
    md.per_form(camera)

    md.heading(2, PICK_HEADINGS[4])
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

    md.heading(2, PICK_HEADINGS[5])
    md.quote("x(t) = s_x + t d_x, ... into (x − C_x)² + (y − C_y)² + (z − C_z)² = r²  ⇒  at² + bt + c = 0, "
             "t = (−b ± √(b² − 4ac)) / 2a",
             "AABB: the slabs' intervals of t, intersected: [max enter, min exit]")
    md.same("M_world⁻¹ is transposed in the slides' form; the object-space ray and the volumes are "
            "the same numbers in both conventions")
    if not r["objects"]:
        md.add("No pickable object.", "")
    for k, obj in enumerate(r["objects"]):
        md.heading(3, f"{obj['label']}: {'passed' if obj['passed'] else 'culled'}")

        def world(name, f, k=k):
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
        md.add(f"  {_verdict(sp)}")
        md.add(f"- box: min = {md.v(bx['min'])}, max = {md.v(bx['max'])}")
        for slab in bx["slabs"]:
            if slab["parallel"]:
                span = "(−∞, ∞): parallel, inside the slab" if slab["inside"] else "empty: parallel, outside the slab"
            else:
                span = f"[{md.f(slab['enter'])}, {md.f(slab['exit'])}]"
            md.add(f"  - {slab['axis']}: {span}")
        interval = "empty" if bx["empty"] else f"[{md.f(bx['enter'])}, {md.f(bx['exit'])}]"
        md.add(f"  combined: {interval}; {_verdict(bx)}")
        if obj["hit"]:
            md.add(f"- nearest triangle hit: t = {md.f(obj['hit']['t'])}, "
                   f"world distance {md.f(obj['hit']['distance'])}")
        md.add("")
    if r["objects_omitted"]:
        md.add(f"({r['objects_omitted']} more objects culled, not listed.)", "")
    for sk in r["objects_skipped"]:
        md.add(f"- {sk['label']}: not tested ({sk['reason']})")
    if r["objects_skipped"]:
        md.add("")
    md.add(f"Bounds passed: {', '.join(r['bounds_passed']) or 'none'}", "")

    md.heading(2, PICK_HEADINGS[6])
    md.quote("s + td = ua + vb + wc  ⇒  td + u(c − a) + v(c − b) = c − s  ⇒  td + uA + vB = S",
             "t = |S A B| / |d A B|,  u = |d S B| / |d A B|,  v = |d A S| / |d A B|   (each "
             "denominator the one 3×3 |d A B|: the slides repeat the row d_y A_y B_y)",
             "u ≥ 0, v ≥ 0, u + v ≤ 1; the smallest positive t")
    md.same()
    tri = r["triangle"]
    if tri is None:
        md.add("No triangle hit." if r["mode"] == "exact" else
               f"Mode {r['mode']}: bounding volumes only, no triangles.", "")
    else:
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

    md.heading(2, PICK_HEADINGS[7])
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


def _verdict(volume):
    if not volume["tested"]:
        return "not tested in this mode"
    return f"t = {fmt(volume['t'])}: {'pass' if volume['passed'] else 'fail'}"


def _drag_markdown(md):
    r = md.forms["base"]  # for the numbers that are the same in both forms
    md.add(f"# Pickball: the arcball drag step by step ({r['ball']} ball)")
    if len(md.shown) > 1:
        md.add("", "Where the conventions differ, each step shows " + FORM_NOTES["lecture"]
               + "; then " + FORM_NOTES["blender"] + ".")
    md.heading(2, DRAG_HEADINGS[0])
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
    md.heading(2, DRAG_HEADINGS[1])
    md.quote("x' = 2x/w − 1, y' = −2y/h + 1 (q in the 2 × 2 square); v_x = q_x, v_y = q_y, "
             "v_z = √(1 − v_x² − v_y²), v normalised if q_x² + q_y² > 1",
             "axis = v_i × v_{i+1};  θ = arccos(v_i · v_{i+1})")
    if len(md.shown) > 1 or md.shown[0] == "lecture":
        md.add("q, v and v_i × v_{i+1} are in the ball's space (x right, y up, z toward the viewer), "
               "the same numbers in both conventions.  Taken \"as is\" that is Blender's camera space; "
               "in the slides' camera space (z into the screen) the ball's near half has z < 0 and the "
               "same rotation's axis is (−a_x, −a_y, a_z) (a cross product changes sign under the z "
               "reflection; the angle does not).", "")
    def rim(flag):
        return " (outside the ball: normalised onto the rim)" if flag else ""

    for k, pair in enumerate(r["pairs"]):
        md.heading(3, f"p_{k + 1} → p_{k + 2}")
        md.add(f"- p_i = {md.v(pair['p_i'])}, p_i+1 = {md.v(pair['p_j'])}",
               f"- q_i = {md.v(pair['q_i'])}, q_i+1 = {md.v(pair['q_j'])}",
               f"- v_i = {md.v(pair['v_i'])}{rim(pair['rim_i'])}",
               f"- v_i+1 = {md.v(pair['v_j'])}{rim(pair['rim_j'])}")
        if "v_i_ball" in pair:
            md.add(f"  (on the ball before the constraint: {md.v(pair['v_i_ball'])}, {md.v(pair['v_j_ball'])})")
        md.add(f"- v_i × v_i+1 = {md.v(pair['cross'])}, axis = {md.v(pair['axis'])}",
               f"- v_i · v_i+1 = {md.f(pair['dot'])}, θ = {md.f(pair['angle'])} rad = "
               f"{md.f(pair['angle_degrees'])}°")

        def axes(name, f, k=k):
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
    if not r["pairs"]:
        md.add("No motion yet.", "")
    md.heading(2, DRAG_HEADINGS[2])

    def total(name, f):
        t = f["total"]
        md.add(f"- camera space: axis {md.v(t['axis_camera'])}, θ = {md.f(t['angle'])} rad = "
               f"{md.f(t['angle_degrees'])}°", "")
    md.per_form(total)
    t = r["total"]
    md.add(f"- world space: axis {md.v(t['axis_world'])}",
           f"- the object's space (applied before its world transform): axis {md.v(t['axis_object'])}, "
           f"θ = {md.f(t['angle_object_degrees'])}°", "")
