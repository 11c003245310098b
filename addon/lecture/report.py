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

``markdown.to_markdown(report, conventions="both")`` writes either report as a Markdown document,
one section a step of the lecture.
"""

import copy
import math

import numpy as np

from .. import arcball, bounds, picking, projection, rays, triangles, vec3
from .. import conventions as conv

FORMS = ("blender", "lecture")
KINDS = ("pick", "drag")


# --- plain values ------------------------------------------------------------------------------

def _f(x):
    """A float, or None when it is not finite (JSON has no inf or NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _v(a):
    return [_f(x) for x in np.asarray(a, dtype=float).ravel()]


def _m(a):
    return [[_f(x) for x in row] for row in np.asarray(a, dtype=float)]


def array(x):
    """A report's vector or matrix back as a float array (None -> NaN: what ``_f`` wrote for a
    number that is not finite)."""
    return np.array([[np.nan if y is None else y for y in row] for row in x] if x and isinstance(x[0], list)
                    else [np.nan if y is None else y for y in x], dtype=float)


def kind_of(report):
    """A report's kind, "pick" or "drag"; ValueError for anything that is not a Pickball report."""
    kind = report.get("kind") if isinstance(report, dict) else None
    if kind not in KINDS:
        raise ValueError(f"not a Pickball report: kind {kind!r}")
    return kind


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
    with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
        report = _pick_report(view, items, float(x_s), float(y_s), mode, read_all, max_objects)
    return lecture_form(report) if conventions == "lecture" else report


def _pick_report(view, items, x_s, y_s, mode, read_all, max_objects):
    w, h = float(view.width), float(view.height)
    x_region, y_region = conv.region_from_screen(x_s, y_s, h)
    x_ndc, y_ndc = rays.normalized_device_xy(x_s, y_s, w, h)
    start_c, dir_c = rays.camera_ray(x_s, y_s, view)
    inv_view = rays.inverse_view(view.view_matrix)
    origin_w, direction_w = rays.world_ray(start_c, dir_c, view)

    scene = picking.PickScene.of(items)
    skipped = [{"label": label, "reason": reason} for label, reason in scene.skipped()]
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
    report["hit"] = _hit_record(hit)
    report["hits"] = [{"label": x.item.label, "object": x.name, "instance": x.instance_name,
                       "distance": _f(x.distance), "t": _f(x.t), "polygon": x.polygon,
                       "triangle": x.triangle} for x in found]
    report["bounds_passed"] = list(passed)
    report["agrees"] = _agrees(report, hit)
    return report


def _projection(view):
    p = np.asarray(view.projection, dtype=float)
    out = {"is_perspective": bool(view.is_perspective), "m11": view.m11, "m22": view.m22,
           "near": view.near, "far": _f(view.far), "shift": list(view.shift),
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
    j = scene.slot_of[k]  # its geometry's volumes
    centre, radius = scene.slot_centre[j], float(scene.slot_radius[j])
    lo, hi = scene.slot_lo[j], scene.slot_hi[j]
    a, b, c, disc = (float(x) for x in bounds.ray_sphere_quadratic(s, d, centre, radius))
    roots = None
    if disc >= 0.0 and a > 0.0:
        root = math.sqrt(disc)
        roots = [_f((-b - root) / (2.0 * a)), _f((-b + root) / (2.0 * a))]
    enter, leave = bounds.ray_aabb_slabs(s, d, lo, hi)
    t_in, t_out = float(vec3.max3(enter)), float(vec3.min3(leave))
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
        "volumes_read": bool(scene.slot_loaded[j]),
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
    k = hit.index
    geo = hit.item.geometry
    a, b, c = geo.vertices_of(geo.index_of_triangle(hit.triangle))
    s, d = s_all[k], d_all[k]
    det, det_t, det_u, det_v = (float(x[0]) for x in triangles.cramer_determinants(
        s, d, a[None], b[None], c[None]))
    t, u, v = det_t / det, det_u / det, det_v / det
    w = 1.0 - u - v
    p = triangles.barycentric_point(a, b, c, u, v)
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


def _hit_record(hit):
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
    """Every number of the arcball slides for ``drag`` (an ``addon.blender.drag.ArcballDrag`` after some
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
        v_i, v_j = drag.ball_vector(p_i), drag.ball_vector(p_j)  # the ball's vectors, constrained if set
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
    kind = kind_of(report)
    out = copy.deepcopy(report)
    if report.get("conventions") == "lecture":
        return out
    out["conventions"] = "lecture"
    (_lecture_pick if kind == "pick" else _lecture_drag)(out)
    return out


def _lecture_pick(out):
    pr, cam, view = out["projection"], out["camera"], out["view"]
    p_lec = conv.lecture_projection_from_blender(array(pr["matrix"]))
    pr["matrix"] = _m(p_lec)
    pr["viewport"] = _m(conv.lecture_viewport(out["screen"]["w"], out["screen"]["h"]))
    cam["start"] = _v(conv.lecture_from_blender_camera(array(cam["start"])))
    cam["direction"] = _v(conv.lecture_from_blender_camera(array(cam["direction"])))
    cam["forward"] = _forward(cam["start"], pr["matrix"], pr["viewport"], "lecture")
    r_inv = conv.lecture_camera_to_world(array(view["rotation_inverse"]))
    t_inv = conv.row_from_column(array(view["translation_inverse"]))
    view.update(matrix=_m(conv.lecture_world_to_camera(array(view["matrix"]))),
                R=_m(conv.lecture_world_to_camera(array(view["R"]))),
                axes={"u": _v(r_inv[0, :3]), "v": _v(r_inv[1, :3]), "n": _v(r_inv[2, :3])},
                rotation_inverse=_m(r_inv), translation_inverse=_m(t_inv),
                order="R⁻¹T⁻¹", product=_m(r_inv @ t_inv),
                inverse=_m(conv.lecture_camera_to_world(array(view["inverse"]))))
    for obj in out["objects"]:
        obj["matrix_world"] = _m(conv.row_from_column(array(obj["matrix_world"])))
        obj["inverse_world"] = _m(conv.row_from_column(array(obj["inverse_world"])))


def _lecture_drag(out):
    """The ball's own numbers (q, v, v_i × v_{i+1}) stay: the ball is its own space.  Rotation
    axes in camera space are cross products (``lecture_from_blender_axis``), and so is a
    quaternion's vector part; the constraint axis is a direction (``lecture_from_blender_camera``)."""
    out["view_rotation"] = _m(conv.lecture_world_to_camera(array(out["view_rotation"])))
    for pair in out["pairs"]:
        pair["axis_camera"] = _v(conv.lecture_from_blender_axis(array(pair["axis_camera"])))
    total = out["total"]
    total["axis_camera"] = _v(conv.lecture_from_blender_axis(array(total["axis_camera"])))
    q = array(total["quaternion_camera"])
    total["quaternion_camera"] = [q[0], *_v(conv.lecture_from_blender_axis(q[1:]))]
    if out["constraint"] is not None:
        c = out["constraint"]
        c["axis_camera"] = _v(conv.lecture_from_blender_camera(array(c["axis_camera"])))
