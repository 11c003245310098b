# SPDX-License-Identifier: GPL-3.0-or-later
"""Lecture step 4: bounding volumes in object space and the ray's tests against them.

"There are two popular BVs: axis-aligned bounding box (AABB) and bounding sphere.  An AABB is
represented by the extents along the principal axes ... A bounding sphere is represented by its
center and radius."  Both are built once per geometry, in the object's own space, so moving the
object or the view never rebuilds them.

The hit is "the point with the smallest positive t": a ray starting inside a volume hits it where
it leaves.  Tests return t (``inf`` for a miss) so the callers can compare and cull.
"""

import math

import numpy as np

from . import rays
from .vec3 import cross3, dot3, max3, min3

#: Bounding volumes are padded by this fraction of their size, so a triangle hit on the very rim
#: (a vertex that defines the sphere, a face lying in a box side) is never culled by round-off.
PAD = 1e-9


def column_min(points):
    """The smallest value of each coordinate of (N, 3) points (one column at a time: numpy reduces
    a contiguous column far faster than across the rows of an (N, 3) array)."""
    return np.array([points[:, k].min() for k in range(points.shape[1])])


def column_max(points):
    return np.array([points[:, k].max() for k in range(points.shape[1])])


def aabb(points):
    """The axis-aligned bounding box of (N, 3) points: (min corner, max corner), padded by PAD."""
    lo, hi = column_min(points), column_max(points)
    pad = PAD * max(float(np.abs(hi - lo).max()), float(np.abs(points).max()), 1e-300)
    return lo - pad, hi + pad


#: points whose 13 projections ``extreme_points`` computes at a time (13 rows of 8,192 float64
#: are 852 KiB, made once a call: all of a 163,842-vertex mesh's at once, 17 MiB of fresh memory
#: the kernel must map, took 14 ms against 2 for the same work in one reused block)
EXTREME_CHUNK = 8192


def extreme_points(x, y, z):
    """Where the points (finite coordinates x, y, z, each (N,)) reach farthest both ways along the
    13 directions (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (1, 1, −1), (1, −1, 1), (−1, 1, 1),
    (1, 1, 0), (1, −1, 0), (1, 0, 1), (1, 0, −1), (0, 1, 1), (0, 1, −1): their indices, sorted,
    each once (of equal projections, the first point).  The projections p·u are written out
    with the components ±1 and 0 as they are (x + y, then + z): the same numbers as
    dx·x + dy·y + dz·z, a row each of one (13, n) block, so two reductions find them all, block
    after block of ``EXTREME_CHUNK`` points."""
    n = len(x)
    size = min(n, EXTREME_CHUNK)
    proj = np.empty((13, size))
    rows = np.arange(13)
    best = None
    for first in range(0, max(n, 1), size):
        cx, cy, cz = x[first:first + size], y[first:first + size], z[first:first + size]
        p = proj[:, :len(cx)]
        p[0], p[1], p[2] = cx, cy, cz
        xy, x_y = np.add(cx, cy, out=p[7]), np.subtract(cx, cy, out=p[8])
        np.add(xy, cz, out=p[3])
        np.subtract(xy, cz, out=p[4])
        np.add(x_y, cz, out=p[5])
        np.subtract(cz, x_y, out=p[6])  # (−x + y + z: z − (x − y), the same to the bit)
        np.add(cx, cz, out=p[9])
        np.subtract(cx, cz, out=p[10])
        np.add(cy, cz, out=p[11])
        np.subtract(cy, cz, out=p[12])
        lo, hi = p.argmin(axis=1), p.argmax(axis=1)
        found = (lo + first, p[rows, lo], hi + first, p[rows, hi])
        if best is None:
            best = found
            continue
        lower, higher = found[1] < best[1], found[3] > best[3]  # (strictly: ties keep the first)
        best = (np.where(lower, found[0], best[0]), np.where(lower, found[1], best[1]),
                np.where(higher, found[2], best[2]), np.where(higher, found[3], best[3]))
    return sorted(set(best[0].tolist() + best[2].tolist()))


def bounding_sphere(points):
    """A tight bounding sphere of (N, 3) points: (centre C, radius r).

    Ritter's construction, vectorized: start from the sphere on the pair of points farthest apart
    among the extreme points along 13 directions, then while a point lies outside, grow the sphere
    just enough to take in the farthest one (the centre moves toward it).  A grown sphere contains
    the one before, so each pass looks only at the points the last pass found outside.  This is
    within a few percent of the smallest enclosing sphere, and far tighter than the AABB's
    circumsphere for rounded shapes.  ``sphere_tightness`` tells how tight.
    """
    pts = np.asarray(points, dtype=float)
    columns = tuple(np.ascontiguousarray(pts[:, k]) for k in range(3))  # (per coordinate: a few
    cand = pts[extreme_points(*columns)]                                   # ufuncs, no axis sums)
    dx, dy, dz = (x[:, None] - x[None, :] for x in cand.T)
    d2 = dx * dx + dy * dy + dz * dz
    i, j = np.unravel_index(np.argmax(d2), d2.shape)
    centre = (cand[i] + cand[j]) / 2.0
    radius = np.sqrt(d2[i, j]) / 2.0
    outside = columns
    for _ in range(64):  # a handful of passes usually; round-off must not keep it going
        if not len(outside[0]):
            break
        dist = np.sqrt(_distance2(outside, centre))
        beyond = dist > radius * (1.0 + 1e-12)
        if not beyond.any():
            break
        outside, dist = tuple(x[beyond] for x in outside), dist[beyond]
        k = int(np.argmax(dist))
        new_radius = (radius + dist[k]) / 2.0
        far = np.array([x[k] for x in outside])
        centre = centre + (far - centre) * ((new_radius - radius) / dist[k])
        radius = new_radius
    radius = max(radius, float(np.sqrt(_distance2(columns, centre).max())))
    radius += PAD * max(radius, float(np.abs(centre).max()), 1e-300)
    return centre, radius


def _distance2(columns, centre):
    """|p − C|² of the points given as their three coordinate columns."""
    dx, dy, dz = (x - c for x, c in zip(columns, centre.tolist(), strict=True))
    return dx * dx + dy * dy + dz * dz


def sphere_tightness(points, centre, radius):
    """How tight the sphere is: (r / r_lower, r / r_aabb).

    r_lower = half the largest distance between two of the points (no enclosing sphere can be
    smaller, so the first ratio is ≥ 1 and 1 means optimal); r_aabb is the radius of the AABB's
    circumsphere (the loose sphere the issue rules out; the second ratio is ≤ 1 when ours is
    tighter).  The diameter is measured exactly for up to 2,000 points, on a sample above that.
    """
    pts = np.asarray(points, dtype=float)
    sample = pts if len(pts) <= 2000 else pts[np.random.default_rng(0).choice(len(pts), 2000, replace=False)]
    d2 = ((sample[:, None, :] - sample[None, :, :]) ** 2).sum(-1)
    r_lower = np.sqrt(d2.max()) / 2.0
    r_aabb = np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)) / 2.0
    return radius / r_lower if r_lower > 0 else 1.0, radius / r_aabb if r_aabb > 0 else 1.0


def ray_sphere_quadratic(s, d, centre, radius):
    """The ray x(t) = s + t d put into "(x − C_x)² + (y − C_y)² + (z − C_z)² = r²":
    a t² + b t + c = 0 with a = d·d, b = 2 d·(s − C), c = (s − C)·(s − C) − r².
    Returns (a, b, c, discriminant b² − 4ac), each with the rays' leading shape.

    The discriminant is computed as 4(a r² − |(s − C) × d|²), the same number by Lagrange's
    identity (|x|²|y|² − (x·y)² = |x × y|²), without b² − 4ac's cancellation: from a ray start
    far from a small sphere b² and 4ac agree in every digit float64 has, and their difference
    (the sphere's own size) is lost; the cross product keeps it."""
    s = np.asarray(s, dtype=float)
    d = np.asarray(d, dtype=float)
    oc = s - centre
    with np.errstate(over="ignore", invalid="ignore"):
        a = dot3(d, d)
        b = 2.0 * dot3(d, oc)
        c = dot3(oc, oc) - radius * radius
        perp = cross3(oc, d)
        disc = 4.0 * (a * (radius * radius) - dot3(perp, perp))
    return a, b, c, disc


def ray_sphere(s, d, centre, radius, t_min=0.0):
    """The smallest positive root t = (−b ± √(b² − 4ac)) / 2a, or inf (positive: beyond
    ``t_min``, 0 unless the ray is written from another start, ``rays.start_near``).

    "Three cases determined by the discriminant": < 0 the ray misses, = 0 it touches, > 0 it
    crosses.  A ray starting inside (c < 0) has one negative root: it hits where it leaves."""
    a, b, c, disc = ray_sphere_quadratic(s, d, centre, radius)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        # Numerically stable pair: q = −(b + sign(b)√disc)/2, t = q/a and c/q.
        q = -0.5 * (b + np.copysign(root, b))
        t1, t2 = q / a, c / q
        t_near, t_far = np.minimum(t1, t2), np.maximum(t1, t2)
        t = np.where(t_near > t_min, t_near, np.where(t_far > t_min, t_far, np.inf))
    return np.where((disc >= 0.0) & (a > 0.0) & np.isfinite(t), t, np.inf)


def ray_aabb_slabs(s, d, lo, hi):
    """The slab test: for each axis the interval of t inside the slab lo ≤ s + t d ≤ hi.

    Returns (t_enter, t_exit) per axis, shape (..., 3).  An axis the ray runs parallel to gives
    (−inf, inf) when the start lies between its planes and an empty interval (inf, −inf) otherwise.
    """
    s = np.asarray(s, dtype=float)
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (lo - s) / d
        t1 = (hi - s) / d
    enter, leave = np.minimum(t0, t1), np.maximum(t0, t1)
    parallel = d == 0.0
    inside = (s >= lo) & (s <= hi)
    enter = np.where(parallel, np.where(inside, -np.inf, np.inf), enter)
    leave = np.where(parallel, np.where(inside, np.inf, -np.inf), leave)
    return enter, leave


def ray_aabb(s, d, lo, hi, t_min=0.0):
    """The smallest positive t where the ray meets the box, or inf: the slabs' intervals
    intersected, [max enter, min exit]; if max enter ≤ 0 < min exit the ray starts inside and hits
    where it leaves.  (Positive: beyond ``t_min``, as in ``ray_sphere``.)"""
    enter, leave = ray_aabb_slabs(s, d, lo, hi)
    t_in, t_out = max3(enter), min3(leave)
    hit = (t_in <= t_out) & (t_out > t_min)
    return np.where(hit, np.where(t_in > t_min, t_in, t_out), np.inf)


def ray_volumes(s, d, centre, radius, lo, hi, mode="exact"):
    """Step 4 for rays (s, d) against bounding volumes (the sphere about ``centre``, the box
    [lo, hi]; any shapes that broadcast): each one's smallest positive t (inf: missed; 0 for the
    volume a mode does not test: "sphere" and "box" test one, "exact" both).  Solved from the
    rays' start near the sphere's centre (``rays.start_near``), so that a small volume seen from
    far keeps its digits; returns t along the rays as given."""
    t_shift, near = rays.start_near(s, d, centre, radius)
    return volumes_from_near(t_shift, near, d, centre, radius, lo, hi, mode)


def volumes_from_near(t_shift, near, d, centre, radius, lo, hi, mode="exact"):
    """``ray_volumes`` for rays already written from their start near ``centre``
    (``rays.start_near``'s (t_shift, near)): the same numbers."""
    zero = np.zeros(np.shape(t_shift))
    with np.errstate(over="ignore", invalid="ignore"):
        t_sphere = ray_sphere(near, d, centre, radius, -t_shift) + t_shift if mode != "box" else zero
        t_box = ray_aabb(near, d, lo, hi, -t_shift) + t_shift if mode != "sphere" else zero
    return t_sphere, t_box


def ray_volumes_one(s, d, centre, radius, lo, hi, mode="exact"):
    """``ray_volumes`` for one ray against one object's volumes, on Python floats (s, d, centre,
    lo, hi 3-sequences): the same numbers, operation for operation (see ``rays.start_near_one``).
    Returns (t_sphere, t_box)."""
    t_shift, near = rays.start_near_one(s, d, centre, radius)
    t_sphere = ray_sphere_one(near, d, centre, radius, -t_shift) + t_shift if mode != "box" else 0.0
    t_box = ray_aabb_one(near, d, lo, hi, -t_shift) + t_shift if mode != "sphere" else 0.0
    return t_sphere, t_box


#: ``passes_volumes_one`` takes a ray for missing a sphere when its line passes farther than this
#: share of the numbers' size (the start's distance from the centre, the radius, the start's and
#: the centre's coordinates) outside it: float64 finds that distance from the far start to a few
#: 1e-16 of the first, and the full test, from its start beside the sphere, to a few 1e-16 of
#: the last (a start 1e3 from the origin is 1e-13 off: much, beside a sphere 1e-9 across), so the
#: full test would find the ray outside too.
CLEAR_MISS = 1e-9


def passes_volumes_one(s, d, centre, radius, lo, hi, mode="exact"):
    """Whether one ray passes an object's volumes in ``mode`` (both of them in "exact"): whether
    ``ray_volumes_one`` gives two finite t, found sooner for a ray that clearly misses the sphere
    (most of the rows a pick's world boxes reach): its line's distance from the centre, computed
    from its own start, more than ``CLEAR_MISS`` outside.  Only where every number is well inside
    float64's range, so that the distance is that accurate; else, and near the rim, the full test."""
    if mode != "box":
        s0, s1, s2 = s
        m0, m1, m2 = centre
        r0, r1, r2 = s0 - m0, s1 - m1, s2 - m2
        d0, d1, d2 = d
        size = abs(r0) + abs(r1) + abs(r2) + abs(s0) + abs(s1) + abs(s2) + abs(m0) + abs(m1) + abs(m2) + radius
        dd = d0 * d0 + d1 * d1 + d2 * d2
        if 1e-75 < radius and size < 1e75 and 1e-150 < dd < 1e150:
            c0, c1, c2 = r1 * d2 - r2 * d1, r2 * d0 - r0 * d2, r0 * d1 - r1 * d0
            limit = radius + CLEAR_MISS * size
            if c0 * c0 + c1 * c1 + c2 * c2 > limit * limit * dd:
                return False
    t_sphere, t_box = ray_volumes_one(s, d, centre, radius, lo, hi, mode)
    return math.isfinite(t_sphere) and math.isfinite(t_box)


def ray_sphere_quadratic_one(s, d, centre, radius):
    """``ray_sphere_quadratic`` for one ray and one sphere, on Python floats (s, d, centre
    3-sequences): (a, b, c, discriminant), the same numbers."""
    d0, d1, d2 = d
    o0, o1, o2 = s[0] - centre[0], s[1] - centre[1], s[2] - centre[2]
    a = d0 * d0 + d1 * d1 + d2 * d2
    b = 2.0 * (d0 * o0 + d1 * o1 + d2 * o2)
    r2 = radius * radius
    c = (o0 * o0 + o1 * o1 + o2 * o2) - r2
    p0, p1, p2 = o1 * d2 - o2 * d1, o2 * d0 - o0 * d2, o0 * d1 - o1 * d0
    return a, b, c, 4.0 * (a * r2 - (p0 * p0 + p1 * p1 + p2 * p2))


def ray_sphere_one(s, d, centre, radius, t_min=0.0):
    """``ray_sphere`` for one ray, on Python floats: the quadratic and its stable pair of roots
    as there, written out."""
    a, b, c, disc = ray_sphere_quadratic_one(s, d, centre, radius)
    if not (disc >= 0.0 and a > 0.0):
        return math.inf
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    t1, t2 = rays.ieee_div(q, a), rays.ieee_div(c, q)
    t_near, t_far = rays.minimum(t1, t2), rays.maximum(t1, t2)
    t = t_near if t_near > t_min else (t_far if t_far > t_min else math.inf)
    return t if math.isfinite(t) else math.inf


def ray_aabb_one(s, d, lo, hi, t_min=0.0):
    """``ray_aabb`` for one ray, on Python floats: the slabs' intervals intersected, as there."""
    enter, leave = [], []
    for sk, dk, lk, hk in zip(s, d, lo, hi, strict=True):
        if dk == 0.0:  # parallel to the slab: inside it or not
            inside = sk >= lk and sk <= hk
            enter.append(-math.inf if inside else math.inf)
            leave.append(math.inf if inside else -math.inf)
        else:
            t0, t1 = (lk - sk) / dk, (hk - sk) / dk
            enter.append(rays.minimum(t0, t1))
            leave.append(rays.maximum(t0, t1))
    t_in = rays.maximum(rays.maximum(enter[0], enter[1]), enter[2])
    t_out = rays.minimum(rays.minimum(leave[0], leave[1]), leave[2])
    if t_in <= t_out and t_out > t_min:
        return t_in if t_in > t_min else t_out
    return math.inf
