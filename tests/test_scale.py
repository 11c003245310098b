# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #4's correctness and cache behaviour (its speed is scripts/bench.py's): the fast mesh
read against Blender's loop triangles, the cluster hierarchy against every triangle, the pick map
against the single-ray path pixel by pixel, the geometry cache against depsgraph updates, memory."""

import threading
import time

import bpy
import numpy as np
import pytest

from scenes import build_random_scene, map_pixels_are_single_rays, random_rays


def loop_triangles(mesh):
    tris = mesh.loop_triangles
    tri = np.empty(len(tris) * 3, dtype=np.int32)
    tris.foreach_get("vertices", tri)
    poly = np.empty(len(tris), dtype=np.int32)
    tris.foreach_get("polygon_index", poly)
    return tri.reshape(-1, 3), poly


MESHES = {
    "triangles": lambda: bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3),
    "quads": lambda: bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=9),
    "tris and quads": lambda: bpy.ops.mesh.primitive_uv_sphere_add(segments=14, ring_count=9),
    "n-gons": lambda: bpy.ops.mesh.primitive_cylinder_add(vertices=9, end_fill_type="NGON"),
    "monkey": lambda: bpy.ops.mesh.primitive_monkey_add(),
    # four corners a face on average, and not one quad: 1 triangle and 1 pentagon, 2 triangles
    # and 1 hexagon, quads with one of each (each n-gon read as Blender triangulates it)
    "faces of four corners on average": lambda: faces_object([3, 5, 3, 3, 6, 4, 4, 3, 5]),
}


def faces_object(sizes):
    """A new active object of flat regular polygons with these many corners, in a row (no shared
    vertices), made by ``Mesh.from_pydata``."""
    verts, faces = [], []
    for k, n in enumerate(sizes):
        angles = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        faces.append(list(range(len(verts), len(verts) + n)))
        verts += [(3.0 * k + np.cos(a), np.sin(a), 0.1 * np.sin(3 * a)) for a in angles]
    mesh = bpy.data.meshes.new("Corners")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    obj = bpy.data.objects.new("Corners", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


@pytest.mark.parametrize("kind", MESHES)
@pytest.mark.parametrize("jitter", [0.0, 0.6])
def test_fast_read_is_blenders_loop_triangles(pb, clean_scene, rng, kind, jitter):
    """Our triangulation of triangles and quads (and the fallback for n-gons) gives Blender's
    loop triangles exactly: same vertices, same order, same polygons; also for quads bent so
    that Blender's tessellation flips their diagonal."""
    MESHES[kind]()
    obj = bpy.context.object
    if jitter:
        co = np.empty(len(obj.data.vertices) * 3, np.float32)
        obj.data.vertices.foreach_get("co", co)
        co += rng.normal(scale=jitter * 0.3, size=co.shape).astype(np.float32)
        obj.data.vertices.foreach_set("co", co)
        obj.data.update()
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    _, tri, poly = pb.addon.blender.meshes.mesh_arrays(mesh)
    theirs_tri, theirs_poly = loop_triangles(mesh)
    np.testing.assert_array_equal(poly, theirs_poly)
    np.testing.assert_array_equal(tri, theirs_tri)


def test_hierarchy_finds_what_every_triangle_finds(pb, rng):
    """The cluster walk returns the triangle and t a test of every triangle returns (from the same
    start: the ray written from near the geometry's centre, as the walk solves it)."""
    v = rng.normal(size=(3000, 3)) * [3.0, 1.0, 2.0]
    tri = rng.integers(0, 3000, (6000, 3))
    g = pb.addon.geometry.Geometry.from_arrays(v, tri)
    hits = 0
    for _ in range(400):
        s = rng.normal(size=3) * 8
        d = rng.normal(size=3) * [3.0, 1.0, 2.0] - s  # toward the cloud
        brute = pb.addon.triangles.nearest_triangle(s, d, g.tri_a, g.tri_b, g.tri_c, centre=g.sphere_centre,
                                                    radius=g.sphere_radius)
        walked = pb.addon.clusters.nearest(s, d, g)
        assert (brute is None) == (walked is None)
        if brute is not None:
            hits += 1
            assert walked[:4] == brute[:4]
            assert np.array_equal(walked[4], brute[4])  # the same point, bit for bit
    assert hits > 100


def test_morton_order_sorts_by_interleaved_bits(pb, rng):
    """The Morton code of a point puts bit i of its x, y, z cells (10 bits an axis over the
    points' box) at bits 3 i + 2, 3 i + 1, 3 i: written out bit by bit here, sorting by it gives
    ``morton_order``'s order (codes distinct: 400 points on distinct cells)."""
    clusters = pb.addon.clusters
    assert clusters.SPREAD.tolist() == [sum(((v >> i) & 1) << (3 * i) for i in range(10)) for v in range(1024)]
    cells = rng.choice(1024 ** 3, 400, replace=False)
    xyz = np.stack([cells % 1024, cells // 1024 % 1024, cells // 1024 ** 2], axis=1)
    xyz[:2] = [[0, 0, 0], [1023, 1023, 1023]]  # (the box's corners: cell i spans [i, i + 1) exactly)
    code = [sum(((int(c) >> i) & 1) << (3 * i + 2 - axis) for axis, c in enumerate(p) for i in range(10))
            for p in xyz]
    assert clusters.morton_order(xyz.astype(float) + 0.25 * (xyz < 1023)).tolist() == np.argsort(code).tolist()


def test_geometry_keeps_the_mesh_order_and_the_hierarchy_the_morton_order(pb, rng):
    """The geometry's triangles are the mesh's loop triangles in their order (triangle k is
    vertices tri[k], polygon poly[k]); the hierarchy holds the Morton order of their centroids, a
    permutation of them, and each leaf's box and sphere hold the triangles ``triangles_of`` gives
    it, all of them once (checked here in float64 against the float32 boxes, rounded outward)."""
    clusters = pb.addon.clusters
    v = rng.normal(size=(2000, 3)) * [3.0, 1.0, 2.0]
    tri = rng.integers(0, 2000, (5000, 3))
    poly = rng.permutation(5000)
    g = pb.addon.geometry.Geometry.from_arrays(v, tri, poly)
    for k, corner in enumerate((g.tri_a, g.tri_b, g.tri_c)):
        np.testing.assert_array_equal(corner, v[tri[:, k]].astype(np.float32))
    np.testing.assert_array_equal(g.polygon, poly)
    np.testing.assert_array_equal(g.triangle, np.arange(len(tri)))
    h = g.clusters
    a, b, c = (x.astype(np.float64) for x in (g.tri_a, g.tri_b, g.tri_c))
    np.testing.assert_array_equal(h.order, clusters.morton_order((g.tri_a + g.tri_b + g.tri_c) / 3.0))
    leaves = np.arange(len(h.radii))
    assert sorted(h.triangles_of(leaves).tolist()) == list(range(len(tri)))
    low, high = h.levels[-1][0].astype(np.float64), h.levels[-1][1].astype(np.float64)  # the leaves
    for leaf in rng.choice(leaves, 40, replace=False):
        idx = h.triangles_of([leaf])
        assert 0 < len(idx) <= clusters.LEAF
        for corner in (a[idx], b[idx], c[idx]):
            assert (corner >= low[leaf]).all() and (corner <= high[leaf]).all()
            assert (np.linalg.norm(corner - h.centres[leaf], axis=1) <= h.radii[leaf]).all()


def test_a_small_geometrys_first_ray_tests_every_triangle(pb, rng, monkeypatch):
    """A small geometry's first ray tests every triangle and builds no hierarchy; the second
    builds it.  Either way the answer is the walk's, to the bit: 300 rays from near and far, each
    the first ray of a geometry read anew, against the same ray through a geometry walked before.
    A geometry of more than ``FIRST_RAY_TESTS_ALL`` triangles walks from its first ray."""
    geometry = pb.addon.geometry
    v = rng.normal(size=(3000, 3)) * [3.0, 1.0, 2.0]
    tri = rng.integers(0, 3000, (6000, 3))
    walked = geometry.Geometry.from_arrays(v, tri)
    _ = walked.clusters
    hits = 0
    for k in range(300):
        s = rng.normal(size=3) * 8 * 10.0 ** (k % 5)
        d = rng.normal(size=3) * [3.0, 1.0, 2.0] - s
        fresh = geometry.Geometry.from_arrays(v, tri)
        first = pb.addon.clusters.nearest(s, d, fresh)
        assert fresh._clusters is None
        again = pb.addon.clusters.nearest(s, d, walked)
        assert (first is None) == (again is None)
        if first is not None:
            hits += 1
            assert first[:4] == again[:4]
            assert np.array_equal(first[4], again[4])
    assert hits > 100
    second = pb.addon.clusters.nearest(s, d, fresh)  # (its second ray: walks)
    assert fresh._clusters is not None
    assert (second is None and first is None) or second[:4] == first[:4]
    monkeypatch.setattr(geometry, "FIRST_RAY_TESTS_ALL", len(tri) - 1)
    big = geometry.Geometry.from_arrays(v, tri)
    pb.addon.clusters.nearest(s, d, big)
    assert big._clusters is not None


def test_leaf_spheres_one_by_one_as_at_once(pb, rng, monkeypatch):
    """A walk's leaf spheres tested one by one on Python floats (up to FEW_LEAVES leaves) keep
    the leaves, and the entries, that numpy's test of all at once keeps: on 600 rays from near
    and far (1 to 1e6 away, some from inside the cloud), grazing and through, each written from
    its start near the geometry as the walk has it, with t_min cutting through the leaves."""
    clusters = pb.addon.clusters
    v = rng.normal(size=(3000, 3)) * [3.0, 1.0, 2.0]
    g = pb.addon.geometry.Geometry.from_arrays(v, rng.integers(0, 3000, (6000, 3)))
    kept = 0
    for k in range(600):
        s = rng.normal(size=3) * 8 * 10.0 ** (k % 7) * (k % 5 != 0)
        d = rng.normal(size=3) * [3.0, 1.0, 2.0] - s
        d = d if k % 3 else np.cross(d, rng.normal(size=3))  # (and rays passing by)
        t_shift, s = pb.addon.rays.start_near_one(s.tolist(), d.tolist(), g.sphere_centre.tolist(), g.sphere_radius)
        s = np.array(s)  # (from the start near the geometry, as clusters.nearest walks; t_min cuts through it)
        t_min = -t_shift + float(rng.uniform(-1, 1)) * g.sphere_radius / np.linalg.norm(d) * (k % 4 != 0)
        with np.errstate(divide="ignore"):
            nodes, _ = clusters.walk(s, 1.0 / d, g.clusters.levels, clusters.FANOUT, t_min)
        monkeypatch.setattr(clusters, "FEW_LEAVES", len(nodes))
        one = clusters.leaf_candidates(s, d, g.clusters, t_min)
        monkeypatch.setattr(clusters, "FEW_LEAVES", -1)
        many = clusters.leaf_candidates(s, d, g.clusters, t_min)
        for x, y in zip(one, many, strict=True):
            np.testing.assert_array_equal(x, y)
        kept += len(one[0])
    assert kept > 1000


def random_scene_through_a_camera(pb, rng, width, height):
    """The random scene and a camera looking over it: (its PickScene, the camera's view at
    width × height)."""
    build_random_scene(rng)
    scene = bpy.context.scene
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (3.0, -19.0, 6.0), (1.3, 0.0, 0.15)
    bpy.context.view_layer.update()
    view = pb.addon.blender.views.view_from_camera(scene, cam, width, height)
    return pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())), view


def map_from_any_number_of_workers(pb, items, view, mode="exact"):
    """The 1-worker pick map, asserted the same to the bit (arrays and items) from 2 and 3."""
    one = pb.addon.batch.pick_map(items, view, mode=mode)
    for workers in (2, 3):
        other = pb.addon.batch.pick_map(items, view, mode=mode, workers=workers)
        assert all(a.tobytes() == b.tobytes() for a, b in zip(one[:3], other[:3], strict=True)), workers
        assert [i is j for i, j in zip(one[3], other[3], strict=True)] == [True] * len(one[3])
    return one


@pytest.mark.parametrize("mode", ["exact", "sphere", "box"])
def test_pick_map_is_the_single_ray_path_pixel_by_pixel(pb, rng, mode):
    """Every pixel of a 96 × 54 pick map of the random scene: object, polygon and depth as
    ``picking.pick`` answers that pixel's ray, exactly, in every mode (issue #9: the volume modes
    once answered with triangles); and the same map, to the bit, from 1, 2 and 3 threads."""
    items, view = random_scene_through_a_camera(pb, rng, 96, 54)
    one = map_from_any_number_of_workers(pb, items, view, mode)
    every = [(row, col) for row in range(54) for col in range(96)]
    assert map_pixels_are_single_rays(pb, items, view, one, every, mode) > 500


def test_pick_map_lanes_give_the_same_map(pb, rng, monkeypatch):
    """With more than one worker, the pick map solves its small objects on a thread of their own
    and its big ones tile by tile on the others (``batch.BIG_OBJECT``): the random scene with the
    line between them at its median object, so both kinds are there.  The map from 2 and 3
    workers is the 1-worker map to the bit, and its pixels are the single ray's answers."""
    items, view = random_scene_through_a_camera(pb, rng, 80, 45)
    items.load()
    sizes = [len(item.geometry.tri_a) for item in items.items]
    monkeypatch.setattr(pb.addon.batch, "BIG_OBJECT", int(np.median(sizes)))
    assert min(sizes) < pb.addon.batch.BIG_OBJECT <= max(sizes)
    one = map_from_any_number_of_workers(pb, items, view)
    sample = zip(rng.integers(0, 45, 400).tolist(), rng.integers(0, 80, 400).tolist(), strict=True)
    assert map_pixels_are_single_rays(pb, items, view, one, sample) > 50


def test_pick_map_solves_what_a_big_object_hides_after_it(pb, clean_scene, rng, monkeypatch):
    """The small objects a big one may hide (behind its nearest point, their rectangles meeting)
    are solved after the big one is merged, each pixel against the hit it has (``occluded``),
    and one wholly behind it not at all (``_hidden``); the small objects' thread takes big tiles
    no worker has started meanwhile (``help_big``: here the workers' big tiles are made slow, and
    small, so that it does).  A big sphere and a big tilted wall behind it, small spheres in
    front of the sphere, beside it, wholly behind it, half behind its rim and just in front of
    the wall, two at one place (equal distances): the map from 2 and 3 workers is the 1-worker
    map to the bit, its pixels are the single ray's answers, and every way was taken."""
    batch = pb.addon.batch
    bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=32, radius=2.0)
    # a tilted wall behind everything, big too (its nearest point nearer than the small ones near it)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=40, y_subdivisions=40, size=24.0, location=(0.0, 8.0, 0.0),
                                    rotation=(np.radians(70.0), 0.0, 0.0))
    # beside, in front, wholly behind the sphere (three), behind its rim with their centres hidden
    # and their own rims not (two: its silhouette at depth 17 is 2.43 from the axis), beside
    places = [(-3.5, -1.0, 0.3), (0.4, -4.0, 0.2), (0.0, 5.0, 0.0), (1.0, 6.0, -0.5), (-0.6, 4.0, 0.7),
              (2.2, 3.0, 0.0), (0.0, 3.0, 2.3), (3.8, 2.0, -1.0)]
    for k, place in enumerate(places):
        bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2 + k % 2, radius=0.35 + 0.05 * (k % 3), location=place)
    # (0.02 before the leaning wall: the wall's hits lie just behind its rim)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=0.3, location=(-4.5, 7.296, -1.0))
    twin = bpy.data.objects["Icosphere.007"].copy()  # (again, its mesh shared, at its place: equal distances)
    clean_scene.collection.objects.link(twin)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    clean_scene.collection.objects.link(cam)
    clean_scene.camera = cam
    cam.location, cam.rotation_euler = (0.0, -14.0, 0.5), (np.pi / 2, 0.0, 0.0)
    bpy.context.view_layer.update()
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam, 120, 80)
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))
    items.load()
    monkeypatch.setattr(batch, "BIG_OBJECT", 1500)  # (the sphere's 2,976 triangles, the wall's 3,200: big)
    monkeypatch.setattr(batch, "TILE", 16)
    seen = {"hidden": 0, "behind": 0, "helped": 0}
    hidden, tiles = batch._hidden, batch._object_tiles

    def counted_hidden(*args):
        out = hidden(*args)
        seen["hidden"] += out
        return out

    def counted_tiles(view, item, box, occluded=None):
        seen["behind"] += occluded is not None
        jobs = tiles(view, item, box, occluded)
        if len(item.geometry.tri_a) < batch.BIG_OBJECT:
            return jobs

        def marked(job):  # (a big tile, noting the thread that solves it; slow in a worker)
            def run():
                helper = "small" in threading.current_thread().name
                seen["helped"] += helper
                if not helper:
                    time.sleep(0.01)
                return job()
            return run
        return [marked(job) for job in jobs]
    monkeypatch.setattr(batch, "_hidden", counted_hidden)
    monkeypatch.setattr(batch, "_object_tiles", counted_tiles)
    one = map_from_any_number_of_workers(pb, items, view)
    monkeypatch.undo()
    every = [(row, col) for row in range(80) for col in range(120)]
    assert map_pixels_are_single_rays(pb, items, view, one, every) > 1500
    assert seen["hidden"] and seen["behind"] and seen["helped"], seen  # (in the runs of 2 and 3 workers)
    names = {one[3][k].name for k in np.unique(one[0][one[0] >= 0])}
    assert names == {"Sphere", "Grid", "Icosphere", "Icosphere.001", "Icosphere.005", "Icosphere.006",
                     "Icosphere.007", "Icosphere.008"}


def test_merge_keeps_the_first_object_of_equal_distances_in_any_order(pb):
    """``_merge``: the nearer hit, and of equal distances the first object's, whichever object is
    merged first."""
    batch = pb.addon.batch
    hits = {3: (np.array([0, 1, 2, 4]), np.array([30, 31, 32, 34], np.int32), np.array([1.0, 2.0, 3.0, 5.0])),
            7: (np.array([1, 2, 3, 4]), np.array([71, 72, 73, 74], np.int32), np.array([2.0, 2.5, 1.0, 5.0]))}
    images = []
    for order in ([3, 7], [7, 3]):
        obj, poly, dist = np.full(5, -1, np.int32), np.full(5, -1, np.int32), np.full(5, np.inf)
        for i in order:
            batch._merge(obj, poly, dist, i, *hits[i])
        images.append((obj.tolist(), poly.tolist(), dist.tolist()))
    assert images[0] == images[1] == ([3, 3, 7, 7, 3], [30, 31, 72, 73, 34], [1.0, 2.0, 2.5, 1.0, 5.0])


@pytest.mark.parametrize("mode", ["exact", "box", "sphere"])
def test_pick_map_reads_only_the_geometry_that_reaches_the_image(pb, clean_scene, mode):
    """A pick map reads the geometry of the objects whose boxes, read or not, reach the image, and
    no other (``PickScene.held_boxes``): three cubes in view, three beside it.  One of those is
    just past the image's right edge, where its bounding sphere reaches in and its box does not:
    the sphere mode reads it and hits it there, as the single ray does; the others do not read it.
    Every pixel is the single ray's answer."""
    picking = pb.addon.picking
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    clean_scene.collection.objects.link(cam)
    cam.data.type, cam.data.ortho_scale = "ORTHO", 8.0
    cam.location = (0.0, 0.0, 10.0)
    w, h = 64, 32  # (8 × 4 units: 8 pixels a unit)
    places = {"in 1": (-2.0, 0.5), "in 2": (0.0, -1.0), "in 3": (2.5, 0.0),
              "edge": (4.0 + 0.25 + 0.5, 0.0), "out 1": (9.0, 0.0), "out 2": (0.0, -7.0)}
    for name, (x, y) in places.items():
        bpy.ops.mesh.primitive_cube_add(size=1.0, location=(x, y, 0.0))
        bpy.context.object.name = name
    bpy.context.view_layer.update()
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam, w, h)
    scene = picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))
    assert not scene.loaded.any()
    result = pb.addon.batch.pick_map(scene, view, mode=mode)
    read = {item.name for item, loaded in zip(scene.items, scene.loaded, strict=True) if loaded}
    assert read == {"in 1", "in 2", "in 3"} | ({"edge"} if mode == "sphere" else set()), read
    obj, _, _, picked = result
    hit = {picked[k].name for k in np.unique(obj[obj >= 0]).tolist()}
    assert hit == {"in 1", "in 2", "in 3"} | ({"edge"} if mode == "sphere" else set()), hit
    every = [(row, col) for row in range(h) for col in range(w)]
    assert map_pixels_are_single_rays(pb, scene, view, result, every, mode) > 100


def test_geometry_built_alongside_is_the_geometry_built_in_turn(pb, rng, monkeypatch):
    """``PickScene.load(workers=N)`` reads every geometry in this thread and builds the big ones
    (``picking.BIG_GEOMETRY``, here the random scene's median) on N − 1 others: every slot gets
    the geometry one thread builds, to the bit (its triangles in their order, its sphere and box),
    the cache counts each build once, and the items' rows are the same.  An error in a build on
    another thread comes out of ``load``, with no reading thread left behind."""
    picking, cache = pb.addon.picking, pb.addon.blender.cache
    build_random_scene(rng)
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def loaded(workers):
        kept = cache.GeometryCache()
        scene = picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph, cache=kept))
        before = kept.builds  # (what the gather reads at once: a curve, a mesh without a finite box)
        read = scene.load(workers=workers)
        assert read > 8 and kept.builds == before + read
        return scene

    one = loaded(1)
    sizes = [len(slot.get().tri_a) for slot in one.table.slots if slot.loaded]
    monkeypatch.setattr(picking, "BIG_GEOMETRY", int(np.median(sizes)))
    assert min(sizes) < picking.BIG_GEOMETRY <= max(sizes)
    fields = ("tri_a", "tri_b", "tri_c", "polygon", "triangle", "sphere_centre", "box_min", "box_max")
    for workers in (2, 3):
        other = loaded(workers)
        assert np.array_equal(one.rows, other.rows) and np.array_equal(one.slot_of, other.slot_of)
        assert [a.loaded for a in one.table.slots] == [b.loaded for b in other.table.slots]
        for a, b in zip(one.table.slots, other.table.slots, strict=True):
            if not a.loaded:
                continue
            ga, gb = a.get(), b.get()
            assert all(getattr(ga, f).tobytes() == getattr(gb, f).tobytes() for f in fields), workers
            assert ga.sphere_radius == gb.sphere_radius
        for f in ("slot_centre", "slot_radius", "slot_lo", "slot_hi"):
            assert getattr(one, f).tobytes() == getattr(other, f).tobytes(), (workers, f)

    built = pb.addon.geometry.Geometry.from_arrays.__func__

    def big_fails(cls, vertices, triangles, polygons=None):
        if threading.current_thread().name.startswith("pickball-read"):
            raise MemoryError("a big build")
        return built(cls, vertices, triangles, polygons)

    monkeypatch.setattr(pb.addon.geometry.Geometry, "from_arrays", classmethod(big_fails))
    scene = picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph, cache=cache.GeometryCache()))
    with pytest.raises(MemoryError, match="a big build"):
        scene.load(workers=2)
    assert not [t for t in threading.enumerate() if t.name.startswith("pickball-read")]


def test_pick_map_through_triangles_behind_the_camera(pb, clean_scene, rng):
    """Triangles reaching behind a perspective camera project to no triangle on the image (their
    corners behind it come out mirrored): the pick map takes every pixel of the image for them, and
    no edge test.  A ground of two big triangles under the camera and a wall beside it, both
    reaching far behind it, and a box in front: every pixel of a 64 × 48 map is the single ray's
    answer, and the ground and the wall are hit."""
    scene = clean_scene
    ground = bpy.data.meshes.new("Ground")
    ground.from_pydata([(-50, -50, 0), (50, -50, 0), (50, 50, 0), (-50, 50, 0)], [], [(0, 1, 2), (0, 2, 3)])
    wall = bpy.data.meshes.new("Wall")
    wall.from_pydata([(3, -40, -1), (3, 40, -1), (3, 0, 9)], [], [(0, 1, 2)])
    box = bpy.data.meshes.new("Box")
    box.from_pydata([(x, y, z) for x in (-1, 1) for y in (9, 11) for z in (0, 2)], [],
                    [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)])
    for mesh in (ground, wall, box):
        mesh.validate()
        scene.collection.objects.link(bpy.data.objects.new(mesh.name, mesh))
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, 0.0, 2.0), (1.35, 0.0, rng.uniform(-0.1, 0.1))
    bpy.context.view_layer.update()
    view = pb.addon.blender.views.view_from_camera(scene, cam, 64, 48)
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))
    obj, poly, depth, picked = pb.addon.batch.pick_map(items, view)
    every = [(row, col) for row in range(48) for col in range(64)]
    assert map_pixels_are_single_rays(pb, items, view, (obj, poly, depth, picked), every) > 1000
    assert {picked[k].name for k in np.unique(obj[obj >= 0])} == {"Ground", "Wall", "Box"}


@pytest.mark.parametrize("lens", ["PERSP", "ORTHO"])
def test_pick_map_nearest_first_answers_as_every_triangle(pb, clean_scene, monkeypatch, lens):
    """The pick map solves a tile's triangles nearest first and a pixel with a hit no longer
    takes those wholly behind it.  One mesh: a coarse plane steep to the view (its big triangles
    come first, by their nearest corners, and are hit far behind them), a fine plane 0.001 in front
    of it (small triangles that come later and must still win) and a closed sphere (its back is
    behind every hit on its front); a second object on that mesh at the same place (hits at equal
    distances, decided as the single ray decides them).  In an image of several tiles every pixel is the
    single ray's answer, and far fewer (pixel, triangle) pairs are solved than are made; through a
    perspective camera and an orthographic one (their rays' depths grow alike along t)."""
    from mathutils import Euler, Vector
    batch = pb.addon.batch
    turn = (0.15, 0.0, 0.2)  # nearly level, seen from just above it: steep to the view
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=1.5, location=(1.5, 0.0, 0.5))
    body = bpy.context.object
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, size=7.0, rotation=turn)
    coarse = bpy.context.object
    normal = Euler(turn).to_matrix() @ Vector((0.0, 0.0, 1.0))
    eye = Vector((0.5, -9.0, 1.5))
    front = normal if normal.dot(eye) > 0 else -normal  # toward the camera
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=60, y_subdivisions=60, size=7.0, rotation=turn,
                                    location=0.001 * front)
    body.select_set(True)
    coarse.select_set(True)
    bpy.context.view_layer.objects.active = body
    bpy.ops.object.join()
    assert len(bpy.context.scene.objects) == 1
    twin = bpy.data.objects.new("Twin", body.data)
    bpy.context.scene.collection.objects.link(twin)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = eye, (1.45, 0.0, 0.05)
    cam.data.type, cam.data.ortho_scale = lens, 9.0
    bpy.context.view_layer.update()
    w, h = batch.TILE + 40, 30
    view = pb.addon.blender.views.view_from_camera(bpy.context.scene, cam, w, h)
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get()))
    counts = {"made": 0, "solved": 0}
    pairs, solve = batch._pairs, batch.triangles.ray_triangle_terms

    def counted_pairs(*args):
        out = pairs(*args)
        counts["made"] += len(out[0])
        return out

    def counted_solve(s, *args):
        counts["solved"] += len(s[0])
        return solve(s, *args)
    monkeypatch.setattr(batch, "_pairs", counted_pairs)
    monkeypatch.setattr(batch.triangles, "ray_triangle_terms", counted_solve)
    obj, poly, depth, picked = batch.pick_map(items, view)
    monkeypatch.undo()
    seen = set()
    for row in range(h):
        for col in range(w):
            o, d = pb.addon.rays.screen_ray(col + 0.5, row + 0.5, view)
            hit, _ = pb.addon.picking.pick(items, o, d)
            if hit is None:
                assert obj[row, col] == -1 and poly[row, col] == -1 and depth[row, col] == np.inf
                continue
            seen.add(hit.item.name)
            assert picked[obj[row, col]] is hit.item, (row, col)
            assert poly[row, col] == hit.polygon and depth[row, col] == hit.distance, (row, col)
    assert body.name in seen
    assert counts["solved"] < 0.8 * counts["made"], counts  # (it is 0.725 here)


def test_cache_follows_the_depsgraph(pb, rng):
    """Moving an object or the view reuses the object-space caches; editing a mesh or its
    modifiers rebuilds only that object's; deleted objects and file loads free theirs."""
    cache = pb.addon.blender.cache.CACHE
    assert pb.addon.blender.cache._depsgraph_update_post in bpy.app.handlers.depsgraph_update_post  # the add-on's
    build_random_scene(rng)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    scene_items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph))
    scene_items.load()
    builds, entries = cache.builds, dict(cache.entries)
    assert entries
    # a pick, then all again: nothing read
    pb.addon.picking.pick(pb.addon.blender.pickables.pickables(depsgraph), (0, 0, 20), (0, 0, -1))
    assert cache.builds == builds
    # move objects and the camera's view: the same Geometry objects
    moved = bpy.data.objects["obj00_cube"]
    moved.location.x += 3
    moved.rotation_euler.z += 1
    bpy.context.view_layer.update()
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    moved_item = next(i for i in items if i.object == moved)
    np.testing.assert_allclose(moved_item.matrix_world, np.array(moved.matrix_world), atol=1e-6)  # new matrix,
    assert moved_item.slot.loaded and moved_item.geometry is entries[(moved.session_uid, 0)]   # same geometry
    assert cache.builds == builds
    assert all(cache.entries[k] is g for k, g in entries.items())
    # edit one mesh: that object alone loses its geometry, and is read again when needed
    edited = bpy.data.objects["obj08_cube"]
    edited.data.vertices[0].co.x += 0.5
    edited.data.update()
    bpy.context.view_layer.update()
    gone = {k for k in entries if k not in cache.entries}
    assert gone == {k for k in entries if k[0] == edited.session_uid}
    depsgraph = bpy.context.evaluated_depsgraph_get()
    scene_items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph))
    scene_items.load()
    assert cache.builds == builds + len(gone)
    # a modifier: the same
    mod_obj = bpy.data.objects["obj01_uv_sphere"]
    before = {k for k in cache.entries if k[0] == mod_obj.session_uid}
    mod_obj.modifiers[0].levels = 2
    bpy.context.view_layer.update()
    assert not before & set(cache.entries)
    # deleted: freed
    uid = bpy.data.objects["obj02_ico_sphere"].session_uid
    bpy.data.objects.remove(bpy.data.objects["obj02_ico_sphere"])
    bpy.context.view_layer.update()
    pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    assert not [k for k in cache.entries if k[0] == uid]
    # a file load: everything
    bpy.ops.wm.read_homefile(use_empty=True)
    assert not cache.entries


def test_memory_per_triangle(pb, clean_scene):
    """At most 64 bytes of cache per triangle."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=6)
    g = pb.addon.blender.meshes.read_geometry(bpy.context.object.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    per_triangle = g.nbytes / len(g.tri_a)
    print(f"\ncache: {per_triangle:.1f} bytes per triangle ({len(g.tri_a)} triangles)")
    assert per_triangle <= 64


def test_first_pick_reads_only_what_the_ray_needs(pb, rng):
    """The first pick reads the geometry of the objects whose (Blender) boxes the ray passes, not
    the whole scene; its answer is the one a scene read whole gives."""
    build_random_scene(rng)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    pb.addon.blender.cache.CACHE.clear()
    before = pb.addon.blender.cache.CACHE.builds
    items = pb.addon.blender.pickables.pickables(depsgraph)
    lazy = pb.addon.picking.PickScene(items)
    origins, dirs = random_rays(rng, 40)
    fresh = pb.addon.blender.cache.GeometryCache()
    whole = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph, cache=fresh))
    whole.load()
    pb.addon.picking.pick(lazy, origins[0], dirs[0])
    read_for_first = pb.addon.blender.cache.CACHE.builds - before
    assert read_for_first < len({id(i.slot) for i in items}) / 2, read_for_first
    for o, d in zip(origins, dirs, strict=True):
        a, pa = pb.addon.picking.pick(lazy, o, d)
        b, pb_ = pb.addon.picking.pick(whole, o, d)
        assert pa == pb_
        assert (a is None) == (b is None)
        if a is not None:
            assert (a.name, a.polygon, a.distance) == (b.name, b.polygon, b.distance)
