# SPDX-License-Identifier: GPL-3.0-or-later
"""Step 4: the bounding sphere and AABB, their ray tests, and the bounds-only modes."""

import bpy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenes import awkward_numbers, build_random_scene, random_rays


def test_every_exact_hit_lies_inside_both_volumes(pb, rng):
    """On the random scene: every exact hit point, in its object's space, is inside that
    object's bounding sphere and box; and the sphere's tightness is reported."""
    build_random_scene(rng)
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get(), selectable_only=False)
    origins, dirs = random_rays(rng, 600)
    checked = 0
    for o, d in zip(origins, dirs, strict=True):
        for hit in pb.addon.picking.hits_along(items, o, d)[0]:
            item = hit.item
            g = item.geometry
            p = item.inverse_world[:3, :3] @ hit.location + item.inverse_world[:3, 3]
            size = max(1.0, float(np.abs(p).max()))
            assert np.linalg.norm(p - g.sphere_centre) <= g.sphere_radius + 1e-9 * size, hit.name
            assert (p >= g.box_min - 1e-9 * size).all() and (p <= g.box_max + 1e-9 * size).all(), hit.name
            checked += 1
    assert checked > 100
    print("\nbounding sphere tightness (r / half the diameter; r / AABB circumsphere):")
    ratios = []
    for item in {id(i.geometry): i for i in items if not i.geometry.empty}.values():
        g = item.geometry
        tight, vs_box = pb.addon.bounds.sphere_tightness(g.points(), g.sphere_centre, g.sphere_radius)
        ratios.append((tight, vs_box))
        print(f"  {item.name:24s} {tight:6.3f}  {vs_box:6.3f}")
        assert tight >= 1 - 1e-9  # no sphere can be smaller than half the diameter
        assert vs_box <= 1 + 1e-6  # never looser than the AABB's circumsphere
    tight = np.array(ratios)
    print(f"  median {np.median(tight[:, 0]):.3f}  {np.median(tight[:, 1]):.3f}")
    assert np.median(tight[:, 1]) < 0.95  # clearly tighter than the circumsphere on these shapes


def test_sphere_of_a_sphere_is_itself(pb, rng):
    """A tight sphere: for points on a sphere it is that sphere (the AABB's circumsphere would be
    √3 times larger)."""
    v = rng.normal(size=(5000, 3))
    v = v / np.linalg.norm(v, axis=1)[:, None] * 2.5 + [1, -2, 3]
    c, r = pb.addon.bounds.bounding_sphere(v)
    assert r == pytest.approx(2.5, rel=0.02)
    np.testing.assert_allclose(c, [1, -2, 3], atol=0.05)
    assert (np.linalg.norm(v - c, axis=1) <= r).all()


@pytest.mark.parametrize("s, d, t", [
    ((0, 0, 5), (0, 0, -1), 4.0),       # from outside: where it enters
    ((0, 0, 0), (0, 0, -1), 1.0),       # starts inside: where it leaves
    ((0, 0, 0.5), (0, 0, 2), 0.25),     # inside, unnormalised direction
    ((0, 0, 5), (0, 0, 1), np.inf),     # pointing away: behind the start
    ((2, 0, 5), (0, 0, -1), np.inf),    # misses: negative discriminant
    ((1, 0, 5), (0, 0, -1), 5.0),       # tangent: discriminant 0
])
def test_ray_sphere_smallest_positive_t(pb, s, d, t):
    got = pb.addon.bounds.ray_sphere(np.array(s, float), np.array(d, float), np.zeros(3), 1.0)
    assert got == pytest.approx(t)
    a, b, c, disc = pb.addon.bounds.ray_sphere_quadratic(np.array(s, float), np.array(d, float), np.zeros(3), 1.0)
    assert disc == pytest.approx(b * b - 4 * a * c)


@pytest.mark.parametrize("s, d, t", [
    ((0, 0, 5), (0, 0, -1), 4.0),
    ((0, 0, 0), (1, 0, 0), 1.0),        # inside: where it leaves
    ((5, 0.5, 0.5), (-1, 0, 0), 4.0),   # parallel to two slabs, between their planes
    ((5, 1.5, 0.5), (-1, 0, 0), np.inf),  # parallel to the y slab, outside it
    ((5, 1.0, 0.5), (-1, 0, 0), 4.0),   # along a face plane: touches
    ((5, 5, 5), (-1, -1, -1), 4.0),     # through the corner diagonal
    ((0, 0, 5), (0, 0, 1), np.inf),     # pointing away
])
def test_ray_aabb_slabs(pb, s, d, t):
    got = pb.addon.bounds.ray_aabb(np.array(s, float), np.array(d, float), -np.ones(3), np.ones(3))
    assert got == pytest.approx(t)


def test_bounds_only_modes_report_the_volume_hit(pb):
    """``sphere`` and ``box`` modes report where the ray meets the volume, no polygon."""
    g = pb.addon.geometry.Geometry.from_arrays(
        [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]],
        [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4]])
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    m[:3, 3] = (0, 0, -10)
    item = pb.addon.picking.Pickable("box", "box", None, None, m, g)
    for mode, z in (("box", -9.0), ("sphere", -10 + np.sqrt(3))):
        hit, passed = pb.addon.picking.pick([item], (0, 0, 0), (0, 0, -1), mode)
        assert hit.polygon is None and hit.triangle is None and hit.barycentric is None
        np.testing.assert_allclose(hit.location, [0, 0, z], atol=1e-6)
        assert hit.distance == pytest.approx(-z, abs=1e-6)
        np.testing.assert_allclose(hit.normal, [0, 0, 1], atol=1e-6)
        assert passed == ["box"]
    hit, _ = pb.addon.picking.pick([item], (0, 0, 0), (0, 0, -1), "exact")
    np.testing.assert_allclose(hit.location, [0, 0, -9], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_property_culling_never_loses_a_hit(pb, seed):
    """Property: the bounding volumes never cull a ray that hits a triangle."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(30, 3)) * rng.uniform(0.1, 10, 3)
    tri = rng.integers(0, 30, (20, 3))
    g = pb.addon.geometry.Geometry.from_arrays(v, tri)
    s = rng.normal(size=3) * 20
    target = g.a[0] * 0.2 + g.b[0] * 0.3 + g.c[0] * 0.5
    d = target - s
    brute = pb.addon.triangles.nearest_triangle(s, d, g.a, g.b, g.c)
    item = pb.addon.picking.Pickable("x", "x", None, None, np.eye(4), g)
    hit, passed = pb.addon.picking.pick([item], s, d)
    assert (brute is None) == (hit is None)
    if brute is not None:
        assert passed == ["x"] and hit.t == pytest.approx(brute[1])


def test_one_ray_forms_answer_as_numpys_bit_for_bit(pb, rng):
    """Steps 3 and 4 for one ray on Python floats (``rays.object_ray_one``, ``start_near_one``,
    ``bounds.ray_volumes_one``: a pick's few rows) give numpy's numbers, to the bit (NaN for
    NaN), numpy's worked row by row and, for many rays, coordinate by coordinate
    (``rays.BY_COORDINATE``), on 20,000 rays of ordinary and awkward numbers (huge, tiny, zero, infinite, NaN; starts
    on a box's planes, directions along its axes) against volumes as awkward, in every mode."""
    rays, bounds = pb.addon.rays, pb.addon.bounds
    with np.errstate(all="ignore"):  # (the awkward numbers are made in numpy too)
        n = 20_000
        s, d, centre = (awkward_numbers(rng, (n, 3)) for _ in range(3))
        radius = np.abs(awkward_numbers(rng, n))
        lo = np.minimum(centre, s.round()) - np.abs(awkward_numbers(rng, (n, 3)))
        hi = np.maximum(centre, s.round()) + np.abs(awkward_numbers(rng, (n, 3)))
        plain = rng.random(n) < 0.3  # (and plain rays toward plain volumes, which they reach)
        m = int(plain.sum())
        centre[plain] = rng.normal(size=(m, 3)) * 3
        radius[plain] = rng.uniform(0.5, 3.0, m)
        s[plain] = centre[plain] + rng.normal(size=(m, 3)) * rng.choice([1.0, 10.0, 1e6], (m, 1))
        d[plain] = centre[plain] + rng.normal(size=(m, 3)) - s[plain]
        lo[plain] = centre[plain] - radius[plain, None] * rng.uniform(0.3, 1.2, (m, 3))
        hi[plain] = centre[plain] + radius[plain, None] * rng.uniform(0.3, 1.2, (m, 3))
        inv = np.tile(np.eye(4), (n, 1, 1))
        inv[:, :3, :] = awkward_numbers(rng, (n, 3, 4))
        t_shift, near = rays.start_near(s, d, centre, radius)
        s_obj = np.array([rays.transform_points(m, p) for m, p in zip(inv[:2000], s[:2000], strict=True)])
        d_obj = np.array([rays.transform_vectors(m, p) for m, p in zip(inv[:2000], d[:2000], strict=True)])
        s_all, d_all = rays.transform_points(inv[0], s), rays.transform_vectors(inv[0], d)  # (coordinate by coordinate)
        volumes = {mode: bounds.ray_volumes(s, d, centre, radius, lo, hi, mode) for mode in ("exact", "sphere", "box")}
    one = [rays.start_near_one(*(x.tolist() for x in (s[k], d[k], centre[k])), float(radius[k])) for k in range(n)]
    np.testing.assert_array_equal(np.array([t for t, _ in one]), t_shift)
    np.testing.assert_array_equal(np.array([p for _, p in one]), near)
    objects = [rays.object_ray_one(s[k].tolist(), d[k].tolist(), inv[k].tolist()) for k in range(2000)]
    np.testing.assert_array_equal(np.array([o for o, _ in objects]), s_obj)
    np.testing.assert_array_equal(np.array([v for _, v in objects]), d_obj)
    assert n >= 3 * rays.BY_COORDINATE
    objects = [rays.object_ray_one(s[k].tolist(), d[k].tolist(), inv[0].tolist()) for k in range(n)]
    np.testing.assert_array_equal(np.array([o for o, _ in objects]), s_all)
    np.testing.assert_array_equal(np.array([v for _, v in objects]), d_all)
    for mode, (t_sphere, t_box) in volumes.items():
        ones = np.array([bounds.ray_volumes_one(*(x[k].tolist() for x in (s, d, centre)), float(radius[k]),
                                                lo[k].tolist(), hi[k].tolist(), mode) for k in range(n)])
        np.testing.assert_array_equal(ones[:, 0], t_sphere, err_msg=mode)
        np.testing.assert_array_equal(ones[:, 1], t_box, err_msg=mode)
        assert np.isfinite(ones).all(axis=1).sum() > 1000, mode  # the rays do reach volumes


def test_a_clear_miss_is_only_a_miss(pb, rng):
    """``passes_volumes_one`` answers as the full test does (both t finite) on rays grazing a
    sphere from far off, their lines 1e-3 to 1e-16 of the radius inside and outside its rim, from
    starts 1 to 1e12 radii away, spheres 1e-9 to 1e9 across up to 1e3 from the origin (where the
    full test's own start is 1e-13 off), and on the awkward rays of the test above."""
    bounds = pb.addon.bounds
    n = 20_000
    centre = rng.normal(size=(n, 3)) * rng.choice([1.0, 1e3, 1e-6], (n, 1))
    radius = rng.uniform(0.1, 2.0, n) * rng.choice([1.0, 1e-9, 1e9], n)
    side = rng.normal(size=(n, 3))
    along = rng.normal(size=(n, 3))
    along /= np.linalg.norm(along, axis=1)[:, None]
    side -= (side * along).sum(1)[:, None] * along
    side /= np.linalg.norm(side, axis=1)[:, None]
    rim = 1.0 + rng.choice([-1, 1], n) * 10.0 ** -rng.uniform(3, 16, n)
    point = centre + side * (radius * rim)[:, None]  # on the line, that far from the centre
    s = point - along * (radius * 10.0 ** rng.uniform(0, 12, n))[:, None]
    d = along * rng.choice([1.0, 1e-5, 1e5], (n, 1))
    lo, hi = centre - radius[:, None], centre + radius[:, None]
    with np.errstate(all="ignore"):
        awkward = [awkward_numbers(rng, (n, 3)) for _ in range(3)]
        s, d, centre = (np.concatenate([x, y]) for x, y in zip((s, d, centre), awkward, strict=True))
        radius = np.concatenate([radius, np.abs(awkward_numbers(rng, n))])
        lo = np.concatenate([lo, np.minimum(awkward[2], awkward[0].round()) - np.abs(awkward_numbers(rng, (n, 3)))])
        hi = np.concatenate([hi, np.maximum(awkward[2], awkward[0].round()) + np.abs(awkward_numbers(rng, (n, 3)))])
    for mode in ("exact", "sphere"):
        with np.errstate(all="ignore"):
            t_sphere, t_box = bounds.ray_volumes(s, d, centre, radius, lo, hi, mode)
        full = np.isfinite(t_sphere) & np.isfinite(t_box)
        quick = np.array([bounds.passes_volumes_one(*(x[k].tolist() for x in (s, d, centre)), float(radius[k]),
                                                    lo[k].tolist(), hi[k].tolist(), mode) for k in range(2 * n)])
        np.testing.assert_array_equal(quick, full, err_msg=mode)
        assert 3000 < full[:n].sum() < n - 3000, mode  # (grazing: both sides of the rim)


def test_the_extreme_points_are_those_of_the_13_directions_products(pb, rng):
    """``bounds.extreme_points`` (13 projections written out as sums, two reductions) finds the
    same points as the projections' definition, dx·x + dy·y + dz·z one direction at a time, with
    numpy's argmin and argmax (of equal projections, the first point): on points of every size
    from 1e-30 to 1e30, with ties (points on a grid) and flat sets (a coordinate all zero), and
    sets of several ``EXTREME_CHUNK`` blocks, ties across blocks included."""
    directions = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (1, 1, -1), (1, -1, 1), (-1, 1, 1),
                  (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1)]
    for trial in range(300):
        n = int(rng.integers(1, 3000)) if trial % 5 else int(rng.integers(1, 4 * pb.addon.bounds.EXTREME_CHUNK))
        pts = rng.normal(size=(n, 3)) * 10.0 ** int(rng.integers(-30, 31))
        if trial % 3 == 1:
            pts = np.round(pts / np.abs(pts).max() * 4.0)
        elif trial % 3 == 2:
            pts[:, trial % 3] = 0.0
        x, y, z = (np.ascontiguousarray(pts[:, k]) for k in range(3))
        expect = set()
        for dx, dy, dz in directions:
            proj = float(dx) * x + float(dy) * y + float(dz) * z
            expect.update((int(proj.argmin()), int(proj.argmax())))
        assert pb.addon.bounds.extreme_points(x, y, z) == sorted(expect), trial
