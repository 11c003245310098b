# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture's "multiple bounding volume test", carried a few levels down: a hierarchy of
bounding volumes over spatially coherent clusters of an object's triangles.

"Unfortunately, processing every triangle is costly.  A faster but less accurate method is to
approximate a polygon mesh with a bounding volume ... If accurate results are required, we may
resort to the ray-triangle intersection test or multiple bounding volume test."

Built once per geometry, in object space, vectorized: the triangles are put in the Morton order
of their centroids (so neighbours in the order are neighbours in space), cut into leaf clusters
of ``LEAF`` triangles consecutive in that order with an AABB and a bounding sphere each, and those
grouped ``FANOUT`` at a time into coarser AABBs, level over level, until a few remain.  Ranges
are implicit: node j of a level covers children j·FANOUT ... (j+1)·FANOUT − 1 of the level below,
leaf i the triangles ``order[i·LEAF ... (i+1)·LEAF − 1]``, so the hierarchy is boxes and that
order.  The geometry keeps its triangles in the mesh's order: a geometry no ray walks (a pick
map's, a small one's first ray) never sorts them.

A ray walks it top-down, keeping the nodes whose box its slab test passes; at the leaves the
sphere's quadratic culls too, the surviving clusters are visited by entry distance, and the walk
stops as soon as no cluster left can hold a closer hit than the best one found.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import bounds, rays, triangles
from .vec3 import max3, min3

LEAF = 16
FANOUT = 16
BATCH = 8  # leaf clusters tested together (one vectorized Cramer solve)
PAD_REL = 1e-6  # boxes and spheres padded by this much of the object's size: never cull a rim hit


@dataclass(frozen=True)
class Clusters:
    """The levels of boxes, top first; the last is the leaves, which also have spheres."""

    levels: tuple        # per level (2, N, 3) float32: the boxes' low and high corners, rounded outward
    centres: np.ndarray  # leaves (C, 3) float64 (a leaf's size squared can underflow float32)
    radii: np.ndarray    # leaves (C,) float64
    order: np.ndarray    # (T,) int32: the triangles in Morton order, LEAF of them a leaf

    lows = property(lambda self: tuple(level[0] for level in self.levels))
    highs = property(lambda self: tuple(level[1] for level in self.levels))

    @property
    def nbytes(self):
        return sum(a.nbytes for a in (*self.levels, self.centres, self.radii, self.order))

    def triangles_of(self, leaves):
        """The triangles (their places in the geometry) of the leaf clusters ``leaves``, leaf
        after leaf."""
        return members_of(leaves, self.order, LEAF)


def members_of(leaves, order, leaf_size):
    """What the leaves ``leaves`` of a hierarchy hold, leaf after leaf, where leaf i holds
    ``order[i·leaf_size ... (i+1)·leaf_size − 1]`` (the last leaf may hold fewer)."""
    idx = (np.asarray(leaves)[:, None] * leaf_size + np.arange(leaf_size)).ravel()
    return order[idx[idx < len(order)]]


def _spread_bits(v):
    """The 10 bits of v (< 1024) two places apart (bit i to bit 3 i): one axis of a Morton code."""
    v = (v | (v << 16)) & 0x030000FF
    v = (v | (v << 8)) & 0x0300F00F
    v = (v | (v << 4)) & 0x030C30C3
    return (v | (v << 2)) & 0x09249249


#: ``_spread_bits`` of every 10-bit number: a Morton code is three lookups, not 24 bit operations
SPREAD = _spread_bits(np.arange(1024, dtype=np.uint32))


def morton_order(centroids):
    """The order that sorts points along a 3D Morton (Z-order) curve: 10 bits an axis over the
    points' bounding box, the bits of x, y, z interleaved."""
    code = np.zeros(len(centroids), dtype=np.uint32)
    for axis in range(3):
        col = np.ascontiguousarray(centroids[:, axis], dtype=np.float64)
        lo, hi = col.min(), col.max()
        v = ((col - lo) * (1023.0 / (hi - lo) if hi > lo else 0.0)).astype(np.intp)
        code |= SPREAD.take(v) << np.uint32(2 - axis)
    return np.argsort(code)  # (not stable: ties in any order, but always the same for the same input)


def _tree_reduce(x, reduce):
    """``reduce`` (np.min or np.max) over the last axis by halving it pairwise: elementwise
    minimum/maximum of the two halves, which numpy does far faster than reducing a short axis."""
    pair = np.minimum if reduce is np.min else np.maximum
    while x.shape[-1] > 1 and x.shape[-1] % 2 == 0:
        half = x.shape[-1] // 2
        x = pair(x[..., :half], x[..., half:])
    return reduce(x, axis=-1) if x.shape[-1] > 1 else x[..., 0]


def chunk_reduce(columns, size, reduce):
    """``reduce`` over consecutive chunks of ``size`` values of each row of ``columns`` (3, N)
    (the last chunk shorter): (3, ceil(N / size))."""
    n = columns.shape[1]
    full = n // size * size
    head = _tree_reduce(columns[:, :full].reshape(columns.shape[0], -1, size), reduce)
    if full == n:
        return head
    return np.concatenate([head, reduce(columns[:, full:], axis=1)[:, None]], axis=1)


def build(a, b, c, size):
    """The hierarchy over triangles a, b, c (each (T, 3), in any order: the hierarchy puts them in
    Morton order).  ``size`` is the object's extent, for the padding.  Worked column by column
    ((3, N) arrays: contiguous reductions)."""
    pad = PAD_REL * size  # relative to the object: the same at 1e-30 and at 1e30
    order = morton_order((a + b + c) / 3.0)
    at, bt, ct = (np.ascontiguousarray(np.take(v, order, axis=0).T) for v in (a, b, c))
    lo = chunk_reduce(np.minimum(np.minimum(at, bt), ct), LEAF, np.min)  # (3, C)
    hi = chunk_reduce(np.maximum(np.maximum(at, bt), ct), LEAF, np.max)
    centre = (lo.astype(np.float64) + hi) / 2.0
    # each leaf's sphere: centred on its box, just reaching its farthest vertex (in float64: the
    # squared distances of a 1e-30 mesh underflow float32, those of a 1e30 mesh overflow it)
    n, full = at.shape[1], at.shape[1] // LEAF
    far = np.zeros(lo.shape[1])
    for vt in (at, bt, ct):
        d = vt[:, :full * LEAF].reshape(3, full, LEAF) - centre[:, :full, None]
        far[:full] = np.maximum(far[:full], _tree_reduce(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], np.max))
        if full * LEAF < n:
            d = vt[:, full * LEAF:] - centre[:, full:full + 1]
            far[full] = max(far[full], float((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).max()))
    radii = np.sqrt(far) * (1 + 1e-6) + pad
    levels = box_levels(outward(lo.T - pad, -np.inf), outward(hi.T + pad, np.inf), FANOUT)
    return Clusters(levels, np.ascontiguousarray(centre.T), radii, order.astype(np.int32))


def box_levels(lo, hi, fanout):
    """Leaf boxes (C, 3) and the levels above them, ``fanout`` boxes to a box, until a level has
    at most ``fanout``: a tuple of (2, N, 3) arrays (each level's low corners and high corners,
    stacked: a walk gathers both in one call), top first."""
    levels = [np.stack([lo, hi])]
    while len(levels[0][0]) > fanout:
        top = levels[0]
        levels.insert(0, np.stack([chunk_reduce(np.ascontiguousarray(top[0].T), fanout, np.min).T,
                                   chunk_reduce(np.ascontiguousarray(top[1].T), fanout, np.max).T]))
    return tuple(levels)


def outward(values, direction):
    """float64 values stored as float32, one float32 step further away from the volume's inside
    (toward ``direction``): the stored volume still contains what it bounds, whichever way the
    conversion rounded."""
    return np.nextafter(values.astype(np.float32), np.float32(direction))


#: what a slab's NaN becomes (``slab``), for the low corners' t and the high corners'
_NAN_AS = np.array([-np.inf, np.inf])[:, None, None]


def slab(s, inv_d, boxes, pad=0.0):
    """The slab test of one ray against boxes given stacked, (2, N, 3) (the low corners, then the
    high ones, as ``box_levels`` keeps them): (t_enter, t_exit) per box (inv_d = 1/d, with ±inf
    for a zero component; a start on a slab plane of a parallel axis is inside).  ``pad`` widens
    every box by that much on every side (``rounding_pad``), moving the start instead of the
    boxes (three additions, not 3 N; s ± pad rounds by half a unit of s, far below the pad).  The
    planes are taken to float64 by their difference with that float64 start: float32 boxes minus
    a float64 scalar stay float32 under numpy 1.x (Blender 4.2's), where a pad would vanish."""
    start = np.asarray(s, dtype=float) + np.array([pad, -pad])[:, None]  # s + pad, s − pad
    with np.errstate(invalid="ignore"):
        t = (boxes - start[:, None, :]) * inv_d
    t = np.where(np.isnan(t), _NAN_AS, t)
    return max3(np.minimum(t[0], t[1])), min3(np.maximum(t[0], t[1]))


def rounding_pad(s):
    """How far a box plane may seem to move in a slab test from the start s: lo − s rounds by up
    to half a unit in the last place of |s| (a box 1e-17 across seen from 1 away is all
    round-off), so the walks widen their boxes by a few of those, and lose no hit to it."""
    return 8.0 * np.finfo(float).eps * float(np.abs(s).max())


#: A walk starts at the deepest level of at most this many boxes, all tested at once: a box
#: holds its children's boxes (their exact float32 minimum and maximum), and a slab test passes
#: a box whenever it passes one inside it (its arithmetic rounds monotonically), so the levels
#: above would keep every box this one keeps.  Testing 310 boxes takes less than walking 3 levels.
WALK_FROM = 512


def walk(s, inv_d, levels, fanout, t_min=0.0):
    """A ray's walk down levels of boxes (``box_levels``), keeping the boxes whose slab test it
    passes beyond ``t_min``: the leaf boxes it reaches (ascending) and its entry t of each."""
    last = len(levels) - 1
    first = 0
    while first < last and levels[first + 1].shape[1] <= WALK_FROM:
        first += 1
    nodes = np.arange(levels[first].shape[1])
    pad = rounding_pad(s)
    children = np.arange(fanout)
    for level in range(first, last + 1):
        t_in, t_out = slab(s, inv_d, levels[level] if level == first else levels[level][:, nodes], pad)
        keep = (t_in <= t_out) & (t_out > t_min)
        nodes, t_in = nodes[keep], t_in[keep]
        if level < last:
            size = levels[level + 1].shape[1]
            nodes = (nodes[:, None] * fanout + children).ravel()
            nodes = nodes[nodes < size]
    return nodes, t_in


def leaf_candidates(s, d, clusters, t_min=0.0):
    """The leaf clusters the ray may hit beyond ``t_min``, nearest entry first: (indices, entry t)."""
    with np.errstate(divide="ignore"):
        inv_d = 1.0 / d
    nodes, t_in = walk(s, inv_d, clusters.levels, FANOUT, t_min)
    # the leaves' spheres: the quadratic's discriminant and its far root must allow a hit
    if len(nodes) <= FEW_LEAVES:  # (on Python floats: the same numbers, without numpy's cost a call)
        sl, dl = np.asarray(s, dtype=float).tolist(), np.asarray(d, dtype=float).tolist()
        keep = [_far_root_beyond(sl, dl, c, r, t_min)
                for c, r in zip(clusters.centres[nodes].tolist(), clusters.radii[nodes].tolist(), strict=True)]
    else:
        a, b, _, disc = bounds.ray_sphere_quadratic(s, d, clusters.centres[nodes], clusters.radii[nodes])
        keep = (disc >= 0.0) & ((-b + np.sqrt(np.maximum(disc, 0.0))) > 2.0 * a * t_min)  # the far root > t_min
    nodes, t_in = nodes[keep], np.maximum(t_in[keep], t_min)
    order = np.argsort(t_in, kind="stable")
    return nodes[order], t_in[order]


#: leaves up to which ``leaf_candidates`` tests their spheres one by one on Python floats
FEW_LEAVES = 16


def _far_root_beyond(s, d, centre, radius, t_min):
    """Whether the ray meets a leaf's sphere and leaves it beyond ``t_min``: the quadratic's
    discriminant at least 0 and its far root past t_min, as ``leaf_candidates`` tests all at
    once (``bounds.ray_sphere_quadratic_one``: the same numbers, on Python floats)."""
    a, b, _, disc = bounds.ray_sphere_quadratic_one(s, d, centre, radius)
    return disc >= 0.0 and -b + math.sqrt(disc) > 2.0 * a * t_min


#: The walk stops at a cluster entered farther than the best hit's t by more than this share of
#: it: where t rounds alike for near and far faces (a tiny mesh far from the ray's start) the
#: entries round alike too, and a cluster at the "same" t may still hold the nearer face.
ENTRY_SLACK = 1e-9


def nearest(s, d, geometry):
    """The nearest triangle hit, as ``triangles.nearest_hit`` finds it over all of them, by way of
    the hierarchy (a small geometry's first ray tests them all: ``Geometry.clusters_for_a_ray``):
    (its index, t, u, v, the hit point) or None.  Solved from ``rays.start_near``
    the geometry's bounding-sphere centre, for t' = t − t_shift (t is returned; the point is
    ``triangles.point_on_ray`` from there)."""
    d = np.asarray(d, dtype=float)
    t_shift, s = rays.start_near_one(np.asarray(s, dtype=float).tolist(), d.tolist(),
                                     geometry.sphere_centre.tolist(), float(geometry.sphere_radius))
    s = np.array(s)
    hierarchy = geometry.clusters_for_a_ray()
    if hierarchy is None:  # (every triangle at once: a small geometry's first ray)
        best = triangles.nearest_hit(s, d, geometry.tri_a, geometry.tri_b, geometry.tri_c, None, -t_shift)
    else:
        best = _walk_nearest(s, d, geometry, hierarchy, t_shift)
    if best is None:
        return None
    _, k, t, u, v = best
    return k, t_shift + t, u, v, triangles.point_on_ray(s, d, t)


def _walk_nearest(s, d, geometry, hierarchy, t_shift):
    """``nearest``'s walk of the hierarchy, batch after batch of leaves by entry: the best
    ``triangles.nearest_hit`` of them, or None."""
    nodes, entry = leaf_candidates(s, d, hierarchy, -t_shift)
    best = None
    for start in range(0, len(nodes), BATCH):
        if best is not None and entry[start] > best[2] + ENTRY_SLACK * (abs(best[2]) + t_shift):
            break
        idx = hierarchy.triangles_of(nodes[start:start + BATCH])
        found = triangles.nearest_hit(s, d, geometry.tri_a[idx], geometry.tri_b[idx], geometry.tri_c[idx], idx,
                                      -t_shift)
        if found is not None and (best is None or found[:2] < best[:2]):
            best = found  # the smallest depth first; at the same depth (a shared edge) the lower index
    return best
