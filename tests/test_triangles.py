# SPDX-License-Identifier: GPL-3.0-or-later
"""Step 5 (ray–triangle by Cramer's rule) against ``mathutils.geometry.intersect_ray_tri`` and
``mathutils.bvhtree.BVHTree``, edge cases, and extreme data."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from mathutils import Vector
from mathutils.bvhtree import BVHTree
from mathutils.geometry import intersect_ray_tri

from scenes import awkward_numbers


def ours(pb, s, d, a, b, c):
    t, u, v = pb.addon.triangles.ray_triangles(np.asarray(s, float), np.asarray(d, float),
                                               np.atleast_2d(a), np.atleast_2d(b), np.atleast_2d(c))
    return float(t[0]), float(u[0]), float(v[0])


def blender(s, d, a, b, c):
    hit = intersect_ray_tri(Vector(a), Vector(b), Vector(c), Vector(d), Vector(s), True)
    return None if hit is None else np.array(hit)


def margin(s, d, a, b, c):
    """How far (in barycentric units) the exact hit point is from the triangle's edges."""
    t, u, v = (np.linalg.solve(np.column_stack([d, c - a, c - b]), c - s))
    return min(u, v, 1 - u - v), t


def test_agrees_with_intersect_ray_tri(pb, rng):
    """2,000 seeded random ray–triangle pairs: hit or miss and location as Blender's; the only
    disagreements allowed are rays within 1e-5 (barycentric) of an edge, where float32 decides."""
    agree = near_edge = 0
    for _ in range(2000):
        a, b, c = rng.uniform(-1, 1, (3, 3))
        s = rng.uniform(-2, 2, 3)
        target = a + rng.uniform(-0.3, 1.3) * (b - a) + rng.uniform(-0.3, 1.3) * (c - a)
        d = target - s
        t, u, v = ours(pb, s, d, a, b, c)
        theirs = blender(s, d, a, b, c)
        m, _ = margin(s, d, a, b, c)
        if (theirs is not None) != np.isfinite(t):
            assert abs(m) < 1e-5, (a, b, c, s, d, t, theirs)
            near_edge += 1
            continue
        agree += 1
        if theirs is not None:
            # mathutils computes in float32: agreement to its precision
            np.testing.assert_allclose(s + t * d, theirs, atol=5e-5)
            np.testing.assert_allclose(u * a + v * b + (1 - u - v) * c, theirs, atol=5e-5)
    assert agree >= 1990, (agree, near_edge)


def test_nearest_agrees_with_bvhtree(pb, rng):
    """A soup of 300 triangles: the nearest hit (triangle, location, distance) as BVHTree's."""
    verts = rng.uniform(-3, 3, (900, 3))
    polys = np.arange(900).reshape(-1, 3)
    tree = BVHTree.FromPolygons([Vector(v) for v in verts], polys.tolist(), epsilon=0.0)
    a, b, c = verts[polys[:, 0]], verts[polys[:, 1]], verts[polys[:, 2]]
    hits = 0
    for _ in range(1000):
        s = rng.uniform(-6, 6, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        mine = pb.addon.triangles.nearest_triangle(s, d, a, b, c)
        loc, normal, index, dist = tree.ray_cast(Vector(s), Vector(d))
        assert (mine is None) == (loc is None), (s, d, mine, index)
        if mine is None:
            continue
        hits += 1
        k, t, u, v, p = mine
        assert k == index or abs(t - dist) < 1e-5, (k, index, t, dist)
        assert t == pytest.approx(dist, abs=1e-5)
        np.testing.assert_allclose(s + t * d, np.array(loc), atol=1e-5)
        np.testing.assert_allclose(p, np.array(loc), atol=1e-5)  # the point reported: Blender's
        n = pb.addon.triangles.triangle_normals(a[k:k + 1], b[k:k + 1], c[k:k + 1])[0]
        np.testing.assert_allclose(n, np.array(normal), atol=1e-5)
    assert hits > 150


TRI = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0]])


@pytest.mark.parametrize("case, s, d, expect", [
    ("inside", (0.25, 0.25, 1), (0, 0, -1), (0.25, 0.25, 0)),
    ("from below: two-sided", (0.25, 0.25, -1), (0, 0, 1), (0.25, 0.25, 0)),
    ("on an edge", (0.5, 0, 1), (0, 0, -1), (0.5, 0, 0)),
    ("on the hypotenuse", (0.5, 0.5, 1), (0, 0, -1), (0.5, 0.5, 0)),
    ("on a vertex", (1, 0, 1), (0, 0, -1), (1, 0, 0)),
    ("on the corner at the origin", (0, 0, 2), (0, 0, -1), (0, 0, 0)),
    ("outside", (0.6, 0.6, 1), (0, 0, -1), None),
    ("behind the start: t < 0", (0.25, 0.25, 1), (0, 0, 1), None),
    ("parallel, off the plane", (0.25, 0.25, 1), (1, 0, 0), None),
    ("parallel, in the plane", (-1, 0.25, 0), (1, 0, 0), None),
])
def test_edge_cases_as_blender(pb, case, s, d, expect):
    t, u, v = ours(pb, s, d, *TRI)
    theirs = blender(s, d, *TRI)
    if expect is None:
        assert not np.isfinite(t), case
        assert theirs is None, case
    else:
        assert np.isfinite(t), case
        np.testing.assert_allclose(np.add(s, np.multiply(t, d)), expect, atol=1e-12)
        np.testing.assert_allclose(u * TRI[0] + v * TRI[1] + (1 - u - v) * TRI[2], expect, atol=1e-12)
        assert theirs is not None and np.allclose(theirs, expect, atol=1e-6), case


def test_degenerate_triangles_are_never_hit(pb):
    line = np.array([[0.0, 0, 0], [1.0, 1, 0], [2.0, 2, 0]])
    point = np.array([[1.0, 1, 1]] * 3)
    for tri in (line, point):
        t, _, _ = ours(pb, (1, 1, 5), (0, 0, -1), *tri)
        assert not np.isfinite(t)
        assert blender((1, 1, 5), (0, 0, -1), *tri) is None


def test_tiny_triangles_are_hit_where_mathutils_absolute_epsilon_refuses(pb):
    """Triangles of 1e-6: Pickball's parallel test is relative to the triangle's size, so they are
    hit exactly.  Blender differs by design here: ``intersect_ray_tri`` refuses any determinant
    below an absolute 1e-6, so it returns None for such small triangles (this case pins that)."""
    tri = TRI * 1e-6
    s, d = (0.25e-6, 0.25e-6, 1.0), (0, 0, -1)
    t, u, v = ours(pb, s, d, *tri)
    assert t == pytest.approx(1.0, rel=1e-12)
    assert (u, v) == (pytest.approx(0.5), pytest.approx(0.25))
    assert blender(s, d, *tri) is None, "mathutils now hits 1e-6 triangles: compare the location instead"


def test_huge_coordinates_are_exact_in_float64(pb):
    """Coordinates of 1e6: the hit agrees with an exact float64 solve to 1e-9 relative, and with
    Blender's float32 intersect_ray_tri to its precision (≈ 0.1 at 1e6)."""
    tri = TRI * 3 + 1e6
    s, d = np.array([1e6 + 0.7, 1e6 + 1.9, 1e6 + 50]), np.array([0.01, -0.02, -1.0])
    t, u, v = ours(pb, s, d, *tri)
    exact = np.linalg.solve(np.column_stack([d, tri[2] - tri[0], tri[2] - tri[1]]), tri[2] - s)
    assert (t, u, v) == (pytest.approx(exact[0], rel=1e-9), pytest.approx(exact[1], abs=1e-9),
                         pytest.approx(exact[2], abs=1e-9))
    theirs = blender(s, d, *tri)
    assert theirs is not None
    np.testing.assert_allclose(s + t * d, theirs, atol=0.25)


def test_nan_vertices_never_reach_a_result(pb):
    g = pb.addon.geometry.Geometry.from_arrays(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0], [5, 5, np.inf]],
        [[0, 1, 2], [0, 3, 1], [4, 1, 2]], [7, 8, 9])
    assert len(g.a) == 1 and g.polygon.tolist() == [7]
    assert np.isfinite([*g.sphere_centre, g.sphere_radius, *g.box_min, *g.box_max]).all()
    empty = pb.addon.geometry.Geometry.from_arrays(np.zeros((0, 3)), np.zeros((0, 3), int))
    assert empty.empty
    item = pb.addon.picking.Pickable("nan", "nan", None, None, np.eye(4), g)
    hit, passed = pb.addon.picking.pick([item, pb.addon.picking.Pickable("e", "e", None, None, np.eye(4), empty)],
                                        (0.2, 0.2, 1), (0, 0, -1))
    assert hit.name == "nan" and passed == ["nan"]
    assert np.isfinite(hit.location).all() and np.isfinite(hit.normal).all() and np.isfinite(hit.distance)


finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)


@settings(max_examples=300, deadline=None)
@given(vec3, vec3, vec3, vec3, vec3)
def test_property_agrees_with_mathutils(pb, a, b, c, s, d):
    """Property: on well-conditioned cases (not within 1e-4 of an edge, not near-parallel, hit not
    at the start) hit or miss and the location agree with mathutils; no NaN ever."""
    a, b, c, s, d = map(np.array, (a, b, c, s, d))
    n = np.cross(b - a, c - a)
    assume(np.linalg.norm(n) > 1e-2 and np.linalg.norm(d) > 1e-2)
    cos = abs(n @ d) / (np.linalg.norm(n) * np.linalg.norm(d))
    assume(cos > 1e-2)
    m, t_exact = margin(s, d, a, b, c)
    assume(abs(m) > 1e-4 and abs(t_exact) > 1e-4)
    t, u, v = ours(pb, s, d, a, b, c)
    assert not np.isnan(t)
    theirs = blender(s, d, a, b, c)
    assert (theirs is not None) == np.isfinite(t)
    if theirs is not None:
        np.testing.assert_allclose(s + t * d, theirs, atol=1e-4 * (1 + np.abs(theirs).max()))


def test_one_ray_triangles_answer_as_the_columns_do_bit_for_bit(pb, rng):
    """``ray_triangles_one`` (one ray against triangles given as (3, k) rows: a pick's batches)
    gives ``ray_triangles``' numbers to the bit, and ``nearest_hit`` the hit ``depth_along``
    orders: on 400 rays of ordinary and awkward numbers (huge, tiny, zero, infinite, NaN) against
    128 triangles each, as awkward, and 400 plain rays through plain triangles."""
    triangles = pb.addon.triangles
    hits = 0
    for k in range(800):
        with np.errstate(all="ignore"):
            if k % 2:
                a, b, c = (awkward_numbers(rng, (128, 3)) for _ in range(3))
                s, d = awkward_numbers(rng, 3), awkward_numbers(rng, 3)
            else:
                a, b, c = (rng.normal(size=(128, 3)).astype(np.float32) for _ in range(3))
                s = rng.normal(size=3) * 5
                d = rng.normal(size=3) * 0.3 - s
            t, u, v = triangles.ray_triangles(s, d, a, b, c, -0.5)
            rows = [np.ascontiguousarray(x.T, dtype=np.float64) for x in (a, b, c)]
            t1, u1, v1 = triangles.ray_triangles_one(s, d, *rows, -0.5)
            found = triangles.nearest_hit(s, d, a, b, c, None, -0.5)
        for x, y in ((t1, t), (u1, u), (v1, v)):
            np.testing.assert_array_equal(x, y)
        hit = np.flatnonzero(np.isfinite(t))
        assert (found is None) == (not len(hit))
        if len(hit):
            hits += 1
            with np.errstate(all="ignore"):
                depth = triangles.depth_along(d, a[hit], b[hit], c[hit], u[hit], v[hit])
            assert found[0] == depth.min() and found[1] == hit[np.flatnonzero(depth == depth.min())[0]]
    assert hits > 200


def test_depth_along_by_coordinate_is_depth_along_bit_for_bit(pb, rng):
    """``depth_along_columns`` (a pick map's hits, coordinate by coordinate) gives
    ``depth_along``'s numbers to the bit (NaN for NaN): float32 corners and float64 weights and
    directions, ordinary and awkward (huge, tiny, zero, infinite, NaN)."""
    triangles = pb.addon.triangles
    for k in range(40):
        n = int(rng.integers(1, 5000))
        with np.errstate(all="ignore"):
            if k % 2:
                a, b, c = (awkward_numbers(rng, (n, 3)).astype(np.float32) for _ in range(3))
                d, u, v = awkward_numbers(rng, (n, 3)), awkward_numbers(rng, n), awkward_numbers(rng, n)
            else:
                a, b, c = (rng.normal(size=(n, 3)).astype(np.float32) for _ in range(3))
                d, u, v = rng.normal(size=(n, 3)), rng.random(n), rng.random(n) * 0.5
            rows = triangles.depth_along(d, a, b, c, u, v)
            columns = triangles.depth_along_columns(*(tuple(x[:, i] for i in range(3)) for x in (d, a, b, c)), u, v)
        np.testing.assert_array_equal(columns, rows)
