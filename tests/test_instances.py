# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #10's hierarchy over instances, against brute force: world boxes hold every corner of
the object-space boxes they stand for (by each of their three ways to be given), and the rows a
ray's candidates name are every row whose world box the ray passes, whether the hierarchy is made
yet or not (the first ray is answered by testing every box, the later ones by walking the tree)."""

import numpy as np
import pytest


def random_matrices(rng, n):
    """World matrices with rotations, shears, mirrors, non-uniform scales, far translations."""
    m = np.tile(np.eye(4), (n, 1, 1))
    m[:, :3, :3] = rng.normal(size=(n, 3, 3)) * rng.choice([1e-3, 1.0, 40.0], size=(n, 1, 1))
    m[:, :3, 3] = rng.normal(size=(n, 3)) * rng.choice([1.0, 1e3, 1e6], size=(n, 1))
    return m


def corners(lo, hi):
    """The 8 corners of each box (N, 8, 3)."""
    pick = np.array([[(k >> a) & 1 for a in range(3)] for k in range(8)], dtype=bool)
    return np.where(pick[None], hi[:, None, :], lo[:, None, :])


def random_boxes(clusters, rng, n, extent, smallest):
    """n boxes about centres in [-extent, extent]³, half-sizes from ``smallest`` to 3, stored as
    the world boxes are (float32, rounded outward): (centres, lo, hi)."""
    centre = rng.uniform(-extent, extent, (n, 3))
    size = rng.uniform(smallest, 3.0, (n, 3))
    return centre, clusters.outward(centre - size, -np.inf), clusters.outward(centre + size, np.inf)


def every_box_passed(clusters, o, d, lo, hi):
    """The brute force: the rows whose box (in float64, padded as the walks pad) the ray passes
    beyond its start, and every box's entry t."""
    with np.errstate(divide="ignore"):
        t_in, t_out = clusters.slab(o, 1.0 / d, np.stack([lo, hi]).astype(np.float64),
                                    clusters.rounding_pad(o))
    return np.flatnonzero((t_in <= t_out) & (t_out > 0.0)), t_in


@pytest.mark.parametrize("slots", [1, 3, "per row"])
def test_world_boxes_hold_every_corner(pb, rng, slots):
    instances, rays = pb.addon.instances, pb.addon.rays
    n = 2000
    m = random_matrices(rng, n)
    k = n if slots == "per row" else slots
    lo = rng.normal(size=(k, 3)) * 5.0
    hi = lo + rng.uniform(0.0, 3.0, size=(k, 3))
    index = np.arange(n) if slots == "per row" else rng.integers(0, k, n).astype(np.int32)
    given = instances.world_boxes(rays.entries(m), lo[index], hi[index])
    by_index = instances.world_boxes(rays.entries(m), lo, hi, index)
    for a, b in zip(given, by_index, strict=True):
        np.testing.assert_array_equal(a, b)  # the same numbers, whichever way the boxes come
    world = np.einsum("nij,nkj->nki", m[:, :3, :3], corners(lo[index], hi[index])) + m[:, None, :3, 3]
    w_lo, w_hi = (b.astype(np.float64) for b in given)
    assert (world >= w_lo[:, None, :]).all() and (world <= w_hi[:, None, :]).all()


def test_candidates_are_every_box_the_ray_passes(pb, rng):
    """Each ray's candidates against the slab test of every box (float64, the boxes as stored),
    first by the all-boxes test, then by the tree: the same rows at the same entries, nearest
    first; and nothing missed, the boxes padded as the walk pads them."""
    instances, clusters = pb.addon.instances, pb.addon.clusters
    centre, box_lo, box_hi = random_boxes(clusters, rng, 5000, 50, 0.01)
    tree = instances.InstanceTree.build(box_lo.copy(), box_hi.copy())
    reached = 0
    for k in range(200):
        o = rng.uniform(-80, 80, 3)
        d = rng.normal(size=3)
        if k % 20 == 0:
            d[rng.integers(0, 3)] = 0.0  # along a box face's plane
        d /= np.linalg.norm(d)
        rows, entry = tree.candidates(o, d)
        assert (tree.order is None) == (k == 0)  # the tree is made by the second ray
        want, t_in = every_box_passed(clusters, o, d, box_lo, box_hi)
        np.testing.assert_array_equal(np.sort(rows), want)
        np.testing.assert_array_equal(entry, np.sort(np.maximum(t_in[rows], 0.0)))
        again = tree.candidates(o, d)  # the same ray again (a click's report): the same answer
        assert again[0] is rows
        reached += len(rows)
    assert reached > 200  # the rays do reach boxes


def test_few_rows_stay_flat(pb, rng):
    """Up to FLAT_ROWS rows no hierarchy is made (the slab test of every box is the quicker), and
    the candidates are still every box the ray passes, nearest first."""
    instances, clusters = pb.addon.instances, pb.addon.clusters
    for n in (1, 101, instances.FLAT_ROWS):
        centre, box_lo, box_hi = random_boxes(clusters, rng, n, 20, 0.1)
        tree = instances.InstanceTree.build(box_lo.copy(), box_hi.copy())
        reached = 0
        for _ in range(50):
            o = rng.uniform(-30, 30, 3)
            d = centre[rng.integers(n)] + rng.normal(size=3) - o  # toward a box, or near it
            d /= np.linalg.norm(d)
            rows, entry = tree.candidates(o, d)
            want, _ = every_box_passed(clusters, o, d, box_lo, box_hi)
            np.testing.assert_array_equal(np.sort(rows), want)
            assert np.all(np.diff(entry) >= 0)
            reached += len(rows)
        assert tree.order is None
        assert reached >= 10  # the rays do reach boxes


@pytest.mark.parametrize("mode", ["exact", "sphere", "box"])
def test_the_world_boxes_leave_out_no_row_and_few_rows_answer_as_many(pb, rng, monkeypatch, mode):
    """Steps 3 and 4 run only for the rows whose world boxes the ray reaches, row by row on Python
    floats up to FEW_ROWS of them: on 150 overlapping objects (shared geometries, any invertible
    transform) and rays through them, the rows passed are every row whose volumes pass when every
    row is tested (numpy's step 3 and 4 of all rows, the lecture's "for each object"), and the
    hit is the same, bit for bit, with every candidate row taken one by one or all at once, and
    the nearest of hits_along, which solves every passed object."""
    picking, geometry = pb.addon.picking, pb.addon.geometry
    shapes = []
    for _ in range(3):
        v = rng.normal(size=(40, 3))
        shapes.append(geometry.Geometry.from_arrays(v, rng.integers(0, 40, (60, 3))))
    items = []
    for k, m in enumerate(random_matrices(rng, 150)):
        m[:3, 3] = rng.uniform(-8, 8, 3)
        items.append(picking.Pickable(f"o{k}", f"o{k}", None, None, m, shapes[k % 3]))
    one_by_one, at_once = picking.PickScene(items), picking.PickScene(items)
    hits = 0
    for _ in range(120):
        o = rng.normal(size=3) * 15
        d = rng.uniform(-8, 8, 3) - o
        with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
            s_all, d_all = at_once.object_rays(o, d)
            t_sphere, t_box = at_once.bounds_t(s_all, d_all, mode)
        every = sorted(at_once.label(k) for k in np.flatnonzero(np.isfinite(t_sphere) & np.isfinite(t_box)))
        monkeypatch.setattr(picking, "FEW_ROWS", len(items))
        a, passed_a = picking.pick(one_by_one, o, d, mode)
        found, _ = picking.hits_along(one_by_one, o, d, mode)
        monkeypatch.setattr(picking, "FEW_ROWS", -1)
        b, passed_b = picking.pick(at_once, o, d, mode)
        assert passed_a == passed_b
        assert sorted(passed_a) == every
        assert (a is None) == (b is None) == (not found)
        if a is not None:
            hits += 1
            assert (a.name, a.polygon, a.t, a.distance) == (b.name, b.polygon, b.t, b.distance)
            np.testing.assert_array_equal(a.location, b.location)
            assert a.distance == min(h.distance for h in found)
    assert hits > 20


def test_inverses_made_for_the_rows_asked_and_made_again_when_they_move(pb, rng):
    """A scene inverts the world matrices of the rows a ray asks for (a first pick in 100 objects
    inverts the few its ray reaches), keeps them, and inverts a moved row's again: each one is
    ``rays.inverse_world`` of the row's matrix at the time."""
    picking, rays = pb.addon.picking, pb.addon.rays
    shape = pb.addon.geometry.Geometry.from_arrays(rng.normal(size=(30, 3)), rng.integers(0, 30, (40, 3)))
    matrices = random_matrices(rng, 120)
    items = [picking.Pickable(f"o{k}", f"o{k}", None, None, m, shape) for k, m in enumerate(matrices)]
    scene = picking.PickScene(items)

    def check(ks, ms):
        got = scene.inverse_of(np.asarray(ks))
        for g, m in zip(got, ms, strict=True):
            np.testing.assert_allclose(g, rays.inverse_world(m), rtol=1e-12, atol=1e-12 * np.abs(g).max())

    check([7, 3], matrices[[7, 3]])
    assert scene._inverted.sum() == 2
    moved = matrices.copy()
    moved[[3, 50], :3, 3] += 5.0
    moved[3, :3, :3] *= 2.0
    assert scene.move_rows(np.array([3, 50]), moved[[3, 50]])
    check([3, 7, 50, 9], moved[[3, 7, 50, 9]])
    np.testing.assert_allclose(scene.inverse, [rays.inverse_world(m) for m in moved], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("rows", [40, 5000])
def test_world_boxes_of_geometry_not_read_hold_what_each_mode_tests(pb, rng, rows):
    """A geometry not read yet gives its rows world boxes of its box alone (what the exact and
    box modes test); a pick in the sphere mode reads every geometry and makes the world boxes
    hold the spheres first, past TIGHTEN_ROWS rows of one geometry too.  A cube's sphere reaches
    past its box: rays through the sphere beside the box are found in the sphere mode, and in
    every mode the rows passed are those whose volumes pass when every row is tested."""
    picking, geometry = pb.addon.picking, pb.addon.geometry
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    cube = geometry.Geometry.from_arrays(v, faces)
    side = int(np.ceil(rows ** 0.5))
    matrices = np.tile(np.eye(4), (rows, 1, 1))
    matrices[:, 0, 3] = np.arange(rows) % side * 5.0
    matrices[:, 1, 3] = np.arange(rows) // side * 5.0

    def scene():
        slot = picking.GeometrySlot(loader=lambda: cube, box=(v.min(axis=0), v.max(axis=0)))
        return picking.PickScene([picking.Pickable(f"o{k}", f"o{k}", None, None, m, slot)
                                  for k, m in enumerate(matrices)])
    beside = 0
    for mode in ("exact", "box", "sphere"):
        fresh, read = scene(), scene()
        read.load()
        for _ in range(60):
            k = int(rng.integers(rows))
            target = matrices[k, :3, 3] + rng.uniform(-1.7, 1.7, 3)
            o = target + rng.normal(size=3) * 30
            with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
                t_sphere, t_box = read.bounds_t(*read.object_rays(o, target - o), mode)
            every = sorted(read.label(j) for j in np.flatnonzero(np.isfinite(t_sphere) & np.isfinite(t_box)))
            hit, passed = picking.pick(fresh, o, target - o, mode)
            assert sorted(passed) == every, mode
            if mode == "sphere" and hit is not None:  # (a hit on the sphere outside the cube)
                beside += np.abs(hit.location - matrices[int(hit.name[1:]), :3, 3]).max() > 1.0 + 1e-6
    assert beside >= 5  # (sphere hits outside the cube: what a box-only world box would lose)
