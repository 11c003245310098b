# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's speed against Blender's own, measured in one process on the same rays.

    python scripts/bench.py [--rays N] [--quick] [--out DIR]       (Blender as a Python module)

It builds its scenes itself:
  A  101 objects, 583,680 faces: a 327,680-face icosphere and 100 UV spheres of 2,560 faces,
     a camera at 640 × 360 (the scene issue #4 measures);
  B  one mesh of 1,310,720 triangles (an icosphere of 9 subdivisions, its vertices jittered);
and prints, for each: the first pick (every cache it needs built) against Blender's first
Scene.ray_cast (which builds its BVHs), warm picks against warm Scene.ray_cast and BVHTree on the
same rays (medians), the cache's bytes per triangle; for scene A also the whole process of
``pick.py --pick-map`` against the whole process of a Python loop of Scene.ray_cast over every
pixel.  Every figure with its ratio Pickball / Blender.  Not a test: the tests check correctness.
"""

import argparse
import runpy
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
cli = runpy.run_path(str(HERE / "cli.py"))["load"]("bench.py")

BLENDER_LOOP = r'''
import sys, time, numpy as np, bpy
from mathutils import Vector
blend, out = sys.argv[-2], sys.argv[-1]
bpy.ops.wm.open_mainfile(filepath=blend)
scene = bpy.context.scene
cam = scene.camera
w = scene.render.resolution_x * scene.render.resolution_percentage // 100
h = scene.render.resolution_y * scene.render.resolution_percentage // 100
dg = bpy.context.evaluated_depsgraph_get()
frame = [cam.matrix_world @ v for v in cam.data.view_frame(scene=scene)]
tr, br, bl, tl = frame
eye = cam.matrix_world.translation
obj = np.full((h, w), -1, np.int32); poly = np.full((h, w), -1, np.int32); depth = np.full((h, w), np.inf)
names = {}
for row in range(h):
    fy = (row + 0.5) / h
    left, right = tl.lerp(bl, fy), tr.lerp(br, fy)
    for col in range(w):
        target = left.lerp(right, (col + 0.5) / w)
        ok, loc, nor, index, ob, mat = scene.ray_cast(dg, eye, (target - eye).normalized())
        if ok:
            obj[row, col] = names.setdefault(ob.name, len(names)); poly[row, col] = index
            depth[row, col] = (loc - eye).length
np.savez(out, object=obj, polygon=poly, depth=depth, objects=np.array(list(names)))
'''


def median_ms(samples):
    return statistics.median(samples) * 1e3


def build_scene_a(bpy, rng):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=8, radius=2.5)
    for _ in range(100):
        bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=40, radius=rng.uniform(0.2, 0.6),
                                             location=rng.uniform([-9, -4, -5], [9, 9, 5]))
    return add_camera(bpy, (0.0, -16.0, 2.0))


def build_scene_b(bpy, rng):
    import numpy as np
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=9, radius=2.5)
    mesh = bpy.context.object.data
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    co *= (1 + 0.02 * rng.standard_normal(len(co) // 3)).repeat(3).astype(np.float32)
    mesh.vertices.foreach_set("co", co)
    mesh.update()
    return add_camera(bpy, (0.0, -9.0, 1.0))


def add_camera(bpy, location):
    scene = bpy.context.scene
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location = location
    direction = -__import__("mathutils").Vector(location)
    cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 640, 360, 100
    bpy.context.view_layer.update()
    return cam


def faces(bpy):
    return sum(len(o.data.polygons) for o in bpy.context.scene.objects if o.type == "MESH")


def bench_scene(name, build, args, rng_seed, report):
    import bpy
    import numpy as np
    from mathutils import Vector

    from pickball.addon import picking, rays
    from pickball.addon.blender import cache as geometry_cache
    from pickball.addon.blender import pickables, views


    rng = np.random.default_rng(rng_seed)
    cam = build(bpy, rng)
    scene = bpy.context.scene
    n_faces = faces(bpy)
    n_objects = len([o for o in scene.objects if o.type == "MESH"])
    view = views.view_from_camera(scene, cam, 640, 360)
    px = rng.uniform([0, 0], [640, 360], (args.rays, 2))
    px[0] = (320.5, 180.5)  # the first ray: through the image centre, onto the big mesh
    ray_list = [rays.screen_ray(x, y, view) for x, y in px]

    # first picks, each on the scene built anew: Blender's first Scene.ray_cast (no BVH yet), and
    # Pickball's first pick (no cache of ours; no BVH of Blender's either), median of a few
    o, d = ray_list[0]
    blender_first, ours_first = [], []
    for k in range(args.first):
        if k:
            cam = build(bpy, np.random.default_rng(rng_seed))
        scene = bpy.context.scene
        depsgraph = bpy.context.evaluated_depsgraph_get()
        t0 = time.perf_counter()
        scene.ray_cast(depsgraph, Vector(o), Vector(d))
        blender_first.append(time.perf_counter() - t0)
    blender_warm = []
    answers = []
    for o, d in ray_list:
        t0 = time.perf_counter()
        ok, _, _, _, ob, _ = scene.ray_cast(depsgraph, Vector(o), Vector(d))
        blender_warm.append(time.perf_counter() - t0)
        answers.append(ob.name if ok else None)
    o, d = ray_list[0]
    for _ in range(args.first):
        cam = build(bpy, np.random.default_rng(rng_seed))
        scene = bpy.context.scene
        cache = geometry_cache.GeometryCache()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        t0 = time.perf_counter()
        pscene = picking.PickScene(pickables.pickables(depsgraph, cache=cache))
        picking.pick(pscene, o, d)
        ours_first.append(time.perf_counter() - t0)
    built_first = cache.builds
    ours_warm, agree = [], 0
    for (o, d), theirs in zip(ray_list, answers, strict=True):
        t0 = time.perf_counter()
        hit, _ = picking.pick(pscene, o, d)
        ours_warm.append(time.perf_counter() - t0)
        agree += (hit.name if hit else None) == theirs
    built_warm = cache.builds
    # a pick as the viewport does it: the scene's items gathered again (from the cache), then the ray
    per_click = []
    for o, d in ray_list[:50]:
        t0 = time.perf_counter()
        picking.pick(pickables.pickables(depsgraph, cache=cache), o, d)
        per_click.append(time.perf_counter() - t0)
    pscene.load()
    tris = cache.triangles
    per_tri = cache.nbytes / max(tris, 1)

    # BVHTree on the largest object, object space = world space (it sits at the origin unscaled)
    from mathutils.bvhtree import BVHTree
    big = max((o for o in scene.objects if o.type == "MESH"), key=lambda o: len(o.data.polygons))
    t0 = time.perf_counter()
    tree = BVHTree.FromObject(big, depsgraph)
    bvh_build = time.perf_counter() - t0
    big_item = [i for i in pscene.items if i.object == big][0]
    bvh_warm, ours_big = [], []
    for o, d in ray_list:
        t0 = time.perf_counter()
        tree.ray_cast(Vector(o), Vector(d))
        bvh_warm.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        picking.pick([big_item], o, d)
        ours_big.append(time.perf_counter() - t0)

    rows = [
        ("first pick (builds what it needs), median", median_ms(ours_first),
         "first Scene.ray_cast (builds BVHs), median", median_ms(blender_first)),
        ("warm pick, median", median_ms(ours_warm), "warm Scene.ray_cast, median", median_ms(blender_warm)),
        ("warm pick with the items gathered again", median_ms(per_click),
         "warm Scene.ray_cast, median", median_ms(blender_warm)),
        (f"warm pick on {big.name} alone", median_ms(ours_big), "BVHTree.ray_cast, median", median_ms(bvh_warm)),
    ]
    report.append(f"\n## scene {name}: {n_objects} objects, {n_faces:,} faces, {tris:,} triangles, {args.rays} rays, "
                  f"first picks on {args.first} fresh builds")
    report.append(f"{'Pickball':46s} {'ms':>9s}   {'Blender':38s} {'ms':>9s}  ratio")
    for ours, ours_v, theirs, theirs_v in rows:
        report.append(f"{ours:46s} {ours_v:9.3f}   {theirs:38s} {theirs_v:9.3f}  {ours_v / theirs_v:6.1f}×")
    report.append(f"BVHTree.FromObject({big.name}): {bvh_build * 1e3:.1f} ms")
    report.append(f"geometries read by the first pick: {built_first}; read by {args.rays - 1} warm picks: "
                  f"{built_warm - built_first}; cache {per_tri:.1f} bytes per triangle; "
                  f"same object as Blender on {agree}/{args.rays} rays")
    return scene


def bench_pick_map(args, report):
    import bpy
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    blend = out / "bench_a.blend"
    with cli.captured_output():
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    loop = out / "blender_loop.py"
    loop.write_text(BLENDER_LOOP)
    runs = {"pickball": [], "blender": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, str(HERE / "pick.py"), "--blend", str(blend),
                            "--pick-map", str(out / "pickball.npz")], capture_output=True, text=True)
        runs["pickball"].append(time.perf_counter() - t0)
        if p.returncode:
            sys.exit(f"bench.py: pick.py failed: {p.stderr.strip().splitlines()[-1]}")
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, str(loop), str(blend), str(out / "blender.npz")],
                           capture_output=True, text=True)
        runs["blender"].append(time.perf_counter() - t0)
        if p.returncode:
            sys.exit(f"bench.py: the Blender loop failed: {p.stderr.strip().splitlines()[-1]}")
    import numpy as np
    ours, theirs = np.load(out / "pickball.npz"), np.load(out / "blender.npz")
    same = (ours["object"] >= 0) == (theirs["object"] >= 0)
    ours_s, theirs_s = statistics.median(runs["pickball"]), statistics.median(runs["blender"])
    report.append("\n## pick map of scene A, 640 × 360 (whole processes, median of "
                  f"{args.repeat}: load, build, one ray a pixel, write .npz)")
    report.append(f"pick.py --pick-map {ours_s:8.2f} s   Python loop of Scene.ray_cast {theirs_s:8.2f} s"
                  f"   ratio {ours_s / theirs_s:.2f}×   hit/miss as Blender on {same.mean() * 100:.2f} % of pixels")


def machine():
    import os
    import platform
    cpu = ""
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{platform.machine()} {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rays", type=int, default=300, help="rays per scene (default %(default)s)")
    parser.add_argument("--repeat", type=int, default=3, help="pick-map runs to take the median of")
    parser.add_argument("--first", type=int, default=3, help="fresh scene builds to time first picks on")
    parser.add_argument("--quick", action="store_true", help="scene A only, no pick map")
    parser.add_argument("--out", default=tempfile.mkdtemp(prefix="pickball-bench-"))
    args = parser.parse_args()
    import bpy
    import numpy as np
    cli.load_pickball()
    report = [f"# Pickball benchmark: Blender {bpy.app.version_string}, numpy {np.__version__}, {machine()}"]
    bench_scene("A", build_scene_a, args, 1, report)
    print("\n".join(report), flush=True)
    done = len(report)
    if not args.quick:
        bench_pick_map(args, report)
        bench_scene("B", build_scene_b, args, 2, report)
    print("\n".join(report[done:]))


if __name__ == "__main__":
    main()
