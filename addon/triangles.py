# SPDX-License-Identifier: GPL-3.0-or-later
"""Lecture step 5: ray–triangle intersection with barycentric coordinates, by Cramer's rule.

"s + td = ua + vb + wc", with w = 1 − u − v, rearranges to "td + u(c − a) + v(c − b) = c − s",
i.e. "td + uA + vB = S" with A = c − a, B = c − b, S = c − s: the 3×3 system
[d A B] (t, u, v)ᵀ = S.  Cramer's rule:

    t = |S A B| / |d A B|,   u = |d S B| / |d A B|,   v = |d A S| / |d A B|

(the slides print the denominator of t, and all three fractions on the "Cramer's rule" slide,
with a repeated d_y row: every denominator is the one 3×3 determinant |d A B|).  A 3×3
determinant of columns x, y, z is the triple product x · (y × z), which is how it is computed
here, for all triangles of an object at once.

"In order for the intersection point to be confined to the triangle ... u ≥ 0, v ≥ 0, and
u + v ≤ 1", and among the hits "choose the point with the smallest positive t".  Like Blender's
ray casts the test is two-sided: the sign of |d A B| (which side the ray comes from) is not used.
"""

from dataclasses import dataclass

import numpy as np

from .rays import start_near
from .vec3 import dot3

#: |d A B| below this fraction of |d|·|A|·|B| means the ray is parallel to the triangle's plane or
#: the triangle is degenerate (a line or a point): no unique solution, no hit.  Relative, so
#: triangles of 1e-6 and coordinates of 1e6 are treated alike.
PARALLEL_EPS = 1e-12


def _columns(x):
    """The x, y, z columns of (..., 3) values as three float64 arrays (a tuple of three columns
    is taken as it is)."""
    if isinstance(x, tuple):
        return x
    x = np.asarray(x)
    return tuple(np.asarray(x[..., k], dtype=np.float64) for k in range(3))


@dataclass(frozen=True)
class TriangleTerms:
    """What Cramer's rule needs of triangles that no ray changes, column by column (float64):
    A = c − a, B = c − b, A × B, c and |A|²|B|² (for the parallel test).  Made once for many rays
    (the pick map's), or for one ray's triangles; either way the same numbers."""
    A: tuple
    B: tuple
    n: tuple
    c: tuple
    ab2: np.ndarray

    def take(self, k):
        """The terms of triangles ``k`` (indices), in that order."""
        return TriangleTerms(*(tuple(x[k] for x in xs) for xs in (self.A, self.B, self.n, self.c)), self.ab2[k])


def triangle_terms(a, b, c):
    """``TriangleTerms`` of triangles <a, b, c> ((T, 3), float32 or float64)."""
    ax, ay, az = _columns(a)
    bx, by, bz = _columns(b)
    cx, cy, cz = _columns(c)
    Ax, Ay, Az = cx - ax, cy - ay, cz - az          # A = c − a
    Bx, By, Bz = cx - bx, cy - by, cz - bz          # B = c − b
    nx, ny, nz = Ay * Bz - Az * By, Az * Bx - Ax * Bz, Ax * By - Ay * Bx      # A × B
    ab2 = (Ax * Ax + Ay * Ay + Az * Az) * (Bx * Bx + By * By + Bz * Bz)
    return TriangleTerms((Ax, Ay, Az), (Bx, By, Bz), (nx, ny, nz), (cx, cy, cz), ab2)


def _cramer(s, d, terms):
    """The determinants, coordinate by coordinate (three arrays a vector: no (…, 3) temporaries,
    no strided access), and |A|²|B|²|d|² for the parallel test."""
    sx, sy, sz = _columns(s)
    dx, dy, dz = _columns(d)
    Ax, Ay, Az = terms.A
    Bx, By, Bz = terms.B
    nx, ny, nz = terms.n
    cx, cy, cz = terms.c
    Sx, Sy, Sz = cx - sx, cy - sy, cz - sz          # S = c − s
    det = nx * dx + ny * dy + nz * dz                                          # |d A B| = d · (A × B)
    det_t = Sx * nx + Sy * ny + Sz * nz                                        # |S A B| = S · (A × B)
    det_u = (Sy * Bz - Sz * By) * dx + (Sz * Bx - Sx * Bz) * dy + (Sx * By - Sy * Bx) * dz  # d · (S × B)
    det_v = (Ay * Sz - Az * Sy) * dx + (Az * Sx - Ax * Sz) * dy + (Ax * Sy - Ay * Sx) * dz  # d · (A × S)
    norms = terms.ab2 * (dx * dx + dy * dy + dz * dz)
    return det, det_t, det_u, det_v, norms


def cramer_determinants(s, d, a, b, c):
    """The four determinants of the slide for rays (s, d) against triangles <a, b, c>.

    a, b, c are (T, 3) (float32 or float64: computed in float64); s and d (3,) or (T, 3).
    Returns (det, det_t, det_u, det_v), each (T,):
    det = |d A B|, det_t = |S A B|, det_u = |d S B|, det_v = |d A S|
    (each 3 × 3 determinant of columns x, y, z as the triple product x · (y × z)).
    """
    return _cramer(s, d, triangle_terms(a, b, c))[:4]


def ray_triangles(s, d, a, b, c, t_min=0.0):
    """Intersect one ray with every triangle: (t, u, v) per triangle, t = inf where it misses.

    s, d: (3,), the ray s + t d (d need not be unit length), or one ray per triangle.
    a, b, c: (T, 3) vertices.  A hit needs a unique solution (see PARALLEL_EPS), u ≥ 0, v ≥ 0,
    u + v ≤ 1 and t > ``t_min`` (0: "the smallest positive t"; −t_shift for ``rays.start_near``).
    Barycentric weights of the hit point p = u a + v b + w c are (u, v, 1 − u − v).
    """
    return ray_triangle_terms(s, d, triangle_terms(a, b, c), t_min)


def ray_triangle_terms(s, d, terms, t_min=0.0):
    """``ray_triangles`` against triangles given by their ``TriangleTerms`` (s and d may also be
    tuples of their three columns)."""
    return _solve(*_cramer(s, d, terms), t_min)


def ray_triangles_one(s, d, a, b, c, t_min=0.0):
    """``ray_triangles`` for one ray (s, d (3,)) against triangles given coordinate by coordinate,
    a, b, c (3, k) float64: the same numbers (every product and sum as ``triangle_terms`` and
    ``_cramer`` take them, in their order), in fewer numpy calls (whole (3, k) arrays where the
    three coordinates are treated alike, the ray's numbers as Python floats): a pick solves a few
    batches of 128 triangles."""
    dx, dy, dz = np.asarray(d, dtype=float).tolist()
    A, B = c - a, c - b                                     # A = c − a, B = c − b
    S = c - np.asarray(s, dtype=float)[:, None]             # S = c − s
    (Ax, Ay, Az), (Bx, By, Bz), (Sx, Sy, Sz) = A, B, S
    nx, ny, nz = Ay * Bz - Az * By, Az * Bx - Ax * Bz, Ax * By - Ay * Bx      # A × B
    AA, BB = A * A, B * B
    ab2 = (AA[0] + AA[1] + AA[2]) * (BB[0] + BB[1] + BB[2])
    det = nx * dx + ny * dy + nz * dz                                          # |d A B| = d · (A × B)
    det_t = Sx * nx + Sy * ny + Sz * nz                                        # |S A B| = S · (A × B)
    det_u = (Sy * Bz - Sz * By) * dx + (Sz * Bx - Sx * Bz) * dy + (Sx * By - Sy * Bx) * dz  # d · (S × B)
    det_v = (Ay * Sz - Az * Sy) * dx + (Az * Sx - Ax * Sz) * dy + (Ax * Sy - Ay * Sx) * dz  # d · (A × S)
    return _solve(det, det_t, det_u, det_v, ab2 * (dx * dx + dy * dy + dz * dz), t_min)


def _solve(det, det_t, det_u, det_v, norms, t_min):
    """Cramer's fractions and the inside test, from the determinants: (t, u, v), t = inf for a miss."""
    with np.errstate(divide="ignore", invalid="ignore"):
        solvable = np.abs(det) > PARALLEL_EPS * np.sqrt(norms)
        inv = np.where(solvable, 1.0 / np.where(solvable, det, 1.0), 0.0)
        t = det_t * inv
        u = det_u * inv
        v = det_v * inv
        inside = solvable & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t > t_min) & np.isfinite(t)
    return np.where(inside, t, np.inf), u, v


def barycentric_point(a, b, c, u, v):
    """"p = ua + vb + wc" with w = 1 − u − v (any shapes that broadcast; float32 vertices are
    taken exactly, in float64)."""
    u, v = np.asarray(u, dtype=float)[..., None], np.asarray(v, dtype=float)[..., None]
    return u * a + v * b + (1.0 - u - v) * c


def depth_along(d, a, b, c, u, v):
    """p · d for hit points p = ua + vb + wc: the order of "the smallest positive t" along the
    ray s + td (t = (p − s)·d / d·d, and s·d is the same for every triangle), without the rounding
    that s brings in.  Where a mesh is small beside its distance from the ray's start (a mesh
    1e-30 across seen from 1 away) the t of its near and far faces round to one float64 number;
    their p · d do not.  Hits are ordered by it (``nearest_triangle``, ``clusters.nearest``, the
    pick maps)."""
    return dot3(barycentric_point(a, b, c, u, v), np.asarray(d, dtype=float))


def depth_along_columns(d, a, b, c, u, v):
    """``depth_along`` on coordinate columns (d, a, b, c each (x, y, z)): the same numbers, without
    numpy's slow (n, 3) arithmetic against (n, 1) weights (``rays.BY_COORDINATE``)."""
    w = 1.0 - u - v
    p = [u * a[k] + v * b[k] + w * c[k] for k in range(3)]
    return p[0] * d[0] + p[1] * d[1] + p[2] * d[2]


#: hits of a batch up to which ``nearest_hit`` orders them on Python floats
FEW_HITS = 8


def nearest_hit(s, d, a, b, c, index=None, t_min=0.0):
    """The triangle hit first: (depth, index, t, u, v), or None when the ray hits none: of the
    triangles hit, the smallest ``depth_along`` (the smallest t), and of those at the same depth
    (an edge two share) the lowest number in ``index`` (default 0, 1, ...), so the answer does not
    depend on the order the triangles come in."""
    if len(a) == 0:
        return None
    at, bt, ct = (np.asarray(x).T.astype(np.float64, order="C") for x in (a, b, c))  # (3, k), exactly
    t, u, v = ray_triangles_one(s, d, at, bt, ct, t_min)
    hit = np.flatnonzero(np.isfinite(t))
    if not len(hit):
        return None
    if len(hit) <= FEW_HITS:  # (most batches: depth_along's numbers on Python floats)
        d0, d1, d2 = np.asarray(d, dtype=float).tolist()
        found = []
        for i, ui, vi, a_i, b_i, c_i in zip(hit.tolist(), u[hit].tolist(), v[hit].tolist(), at[:, hit].T.tolist(),
                                            bt[:, hit].T.tolist(), ct[:, hit].T.tolist(), strict=True):
            w = 1.0 - ui - vi
            p0, p1, p2 = (ui * x + vi * y + w * z for x, y, z in zip(a_i, b_i, c_i, strict=True))
            found.append((p0 * d0 + p1 * d1 + p2 * d2, i if index is None else int(index[i]), i, ui, vi))
        depth, number, i, ui, vi = min(found, key=lambda f: f[:2])
        return depth, number, float(t[i]), ui, vi
    depth = depth_along(d, *(np.asarray(x)[hit] for x in (a, b, c)), u[hit], v[hit])
    number = (np.arange(len(t)) if index is None else np.asarray(index))[hit]
    ties = np.flatnonzero(depth == depth.min())
    k = ties[np.argmin(number[ties])]
    i = hit[k]
    return float(depth[k]), int(number[k]), float(t[i]), float(u[i]), float(v[i])


def nearest_triangle(s, d, a, b, c, index=None, centre=None, radius=0.0):
    """"Choose the point with the smallest positive t": the triangle hit first, as (index, t, u, v,
    the hit point p), or None when the ray hits none (see ``nearest_hit`` for the order and its
    ties).  With ``centre`` (and ``radius``), solved from the ray's start near it
    (``rays.start_near``), as the cluster walk solves it (``clusters.nearest``, from the
    geometry's sphere): the same numbers."""
    t_shift = 0.0
    if centre is not None:
        t_shift, s = start_near(s, d, centre, radius)
        t_shift = float(t_shift)
    found = nearest_hit(s, d, a, b, c, index, -t_shift)
    if found is None:
        return None
    _, k, t, u, v = found
    return k, t_shift + t, u, v, point_on_ray(s, d, t)


def point_on_ray(s, d, t):
    """The hit point "s + td" (the left side of the slide's s + td = ua + vb + wc), from the start
    the triangles were solved from (``rays.start_near``'s, t counted from there): on the ray by
    construction, as Blender's ray casts report theirs.  The right side, ``barycentric_point``,
    is the same point, but where a triangle's vertices are far larger than the point (an object
    1e20 long and 1e-20 thin, hit near its middle) its sum cancels their digits away: 1e20 times
    the rounding of u is 1e4 off the ray."""
    t = np.asarray(t, dtype=float)[..., None]
    return np.asarray(s, dtype=float) + t * np.asarray(d, dtype=float)


def triangle_normals(a, b, c):
    """Unit face normals (b − a) × (c − a), the winding's side (as Blender's ray casts report)."""
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(length > 0, n / length, 0.0)
