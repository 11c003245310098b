# SPDX-License-Identifier: GPL-3.0-or-later
"""The slides' formulas written again with mathutils, independently of the add-on: what the
tests hold Pickball's answers against where Blender has no function of its own (the arcball);
and a report's numbers read back without the add-on's own reader."""

import math
from fractions import Fraction
from itertools import pairwise

import numpy as np
from mathutils import Matrix, Quaternion, Vector


def report_array(values):
    """A report's vector (a list) or matrix (a list of lists) back as a float64 array, None (what
    the report writes for a number that is not finite) as NaN; read here, not with the add-on's
    own reader (``lecture.report.array``), so that the tests do not trust what they test."""
    def number(v):
        return np.nan if v is None else v
    if values and isinstance(values[0], list):
        return np.array([[number(v) for v in row] for row in values], dtype=float)
    return np.array([number(v) for v in values], dtype=float)


def slide_vector(x, y, w, h):
    """The arcball's v for screen point (x, y) (y from the top) of a w × h screen: q in the 2 × 2
    square, x' = 2x/w − 1, y' = −2y/h + 1; v = (x', y', √(1 − x'² − y'²)), normalised onto the rim
    when q lies outside the unit circle."""
    qx, qy = 2 * x / w - 1, -2 * y / h + 1
    if qx * qx + qy * qy > 1:
        return Vector((qx, qy, 0)).normalized()
    return Vector((qx, qy, math.sqrt(1 - qx * qx - qy * qy)))


def slide_vector_exact(x, y, w, h):
    """``slide_vector`` for any finite x, y, in exact rational arithmetic (no overflow, whatever
    the size): q = (2x/w − 1, 1 − 2y/h) as fractions, inside or outside the unit circle decided
    exactly, the rim's direction scaled before it is rounded to floats.  A float64 numpy vector
    (mathutils' vectors are float32)."""
    qx = Fraction(2) * Fraction(x) / Fraction(w) - 1
    qy = 1 - Fraction(2) * Fraction(y) / Fraction(h)
    if qx * qx + qy * qy <= 1:
        return np.array([float(qx), float(qy), math.sqrt(float(1 - qx * qx - qy * qy))])
    big = max(abs(qx), abs(qy))
    v = np.array([float(qx / big), float(qy / big), 0.0])
    return v / np.linalg.norm(v)


def slide_vectors(points, w, h, view_matrix=None, constraint_world=None):
    """``slide_vector`` of each screen point (x, y), y from the top, of a w × h screen.  With
    constraint_world (an axis in world space, and the view's matrix): Shoemake's constrained ball,
    each v projected on the plane ⊥ that axis in view space, a = R_view · axis, v − (v · a) a,
    normalised."""
    vs = [slide_vector(x, y, w, h) for x, y in points]
    if constraint_world is None:
        return vs
    a = (Matrix(view_matrix).to_3x3() @ Vector(constraint_world)).normalized()
    return [(v - v.dot(a) * a).normalized() for v in vs]


def slide_rotation(points, w, h, view_matrix, constraint_world=None, snap_deg=None):
    """The world rotation the slides' arcball gives for screen points p_0..p_n (y from the top) of
    a w × h screen seen with view_matrix: per pair axis = v_i × v_{i+1}, angle = acos(v_i · v_{i+1}),
    the axis taken from view space into world by the inverse of the view's rotation, composed in
    order (Q = Q_n ∘ … ∘ Q_1; a pair with no axis adds nothing).  constraint_world: Shoemake's
    constrained ball (``slide_vectors``).  snap_deg: the total angle rounded to a multiple of it,
    about the same axis.  A mathutils Quaternion."""
    to_world = Matrix(view_matrix).to_3x3().transposed()
    q = Quaternion()
    for v0, v1 in pairwise(slide_vectors(points, w, h, view_matrix, constraint_world)):
        axis = v0.cross(v1)
        if axis.length < 1e-12:
            continue
        angle = math.acos(max(-1.0, min(1.0, v0.dot(v1))))
        q = Quaternion((to_world @ axis).normalized(), angle) @ q
    if snap_deg:
        axis, angle = q.to_axis_angle()
        step = math.radians(snap_deg)
        q = Quaternion(axis, round(angle / step) * step)
    return q


def angle_between(u, v):
    """The angle between two vectors, in float64 (mathutils' vectors are float32)."""
    return math.atan2(np.linalg.norm(np.cross(u, v)), float(np.dot(u, v)))


def ray_triangle_exact(s, d, a, b, c):
    """The lecture's ray–triangle system in exact rational arithmetic on the floats given:
    (t, u, v) as Fractions (Cramer's rule on td + u(c − a) + v(c − b) = c − s), or None when the
    ray is parallel to the triangle's plane.  A hit is u, v ≥ 0, u + v ≤ 1, t > 0 (``inside``)."""
    s, d, a, b, c = ([Fraction(float(x)) for x in p] for p in (s, d, a, b, c))
    A = [ci - ai for ci, ai in zip(c, a, strict=True)]
    B = [ci - bi for ci, bi in zip(c, b, strict=True)]
    S = [ci - si for ci, si in zip(c, s, strict=True)]

    def det(x, y, z):
        return (x[0] * (y[1] * z[2] - y[2] * z[1]) - y[0] * (x[1] * z[2] - x[2] * z[1])
                + z[0] * (x[1] * y[2] - x[2] * y[1]))
    den = det(d, A, B)
    if den == 0:
        return None
    return det(S, A, B) / den, det(d, S, B) / den, det(d, A, S) / den


def inside(tuv, slack=0):
    """Whether exact (t, u, v) is a hit: u, v ≥ −slack, u + v ≤ 1 + slack, t > 0."""
    if tuv is None:
        return False
    t, u, v = tuv
    return u >= -slack and v >= -slack and u + v <= 1 + slack and t > 0


def nearest_exact(s, d, a, b, c):
    """The exact nearest hit of the ray over all triangles: (t, the indices hit at that t), or
    None.  Several indices: the ray meets an edge or a vertex they share."""
    hits = {}
    for k in range(len(a)):
        tuv = ray_triangle_exact(s, d, a[k], b[k], c[k])
        if inside(tuv):
            hits[k] = tuv[0]
    if not hits:
        return None
    t = min(hits.values())
    return t, sorted(k for k, tk in hits.items() if tk == t)
