# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's speed against Blender's own, measured in one process on the same rays.

    python scripts/bench.py [--only A,C,D,map,B] [--quick] [--rays N] [--clicks N] [--out DIR]
    python3 scripts/bench.py --ui [--only C,D]     (Blender's real UI: scripts/bench_ui.py)

Run by Blender as a Python module (``bpy``); it builds its scenes itself:
  A  101 objects, 583,680 faces: a 327,680-face icosphere and 100 UV spheres of 2,560 faces,
     a camera at 640 × 360 (the scene issue #4 measures);
  B  one mesh of 1,310,720 triangles (an icosphere of 9 subdivisions, its vertices jittered);
  C  10,000 linked duplicates of a 224-face UV sphere (issue #10);
  D  99,856 geometry-nodes instances of a 120-face UV sphere (issue #10);
and prints, for A and B: the first pick (every cache it needs built) against Blender's first
Scene.ray_cast (which builds its BVHs), a first pick whose ray reaches one small sphere alone
(scene A), warm picks against warm Scene.ray_cast and BVHTree on the same rays, the cache's bytes
per triangle; for C and D: the first click after a file load and clicks as ``pickball.pick`` makes
them (``operators.pick.pick_at``, the add-on's update handlers on) against Blender's first and warm
Scene.ray_cast on the same pixels, and the bytes a row; for ``map``: the whole process of
``pick.py --pick-map`` against the whole process of a Cycles object-ID render of scene A, at
640 × 360, 1920 × 1080 and 3840 × 2160, against Cycles in each configuration that gives a
correct object-ID image (``CYCLES_CONFIGS``, the ratio against the fastest), with each process's
peak memory.  Every figure with its ratio
Pickball / Blender, and issue #10's targets where it sets one.  Not a test: the tests check
correctness.
"""

import argparse
import json
import os
import runpy
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
cli = runpy.run_path(str(HERE / "cli.py"))["load"]("bench.py")

#: Every figure measured in this process, for --json (and so for --against): dicts with part, row,
#: ours and blender (ms, or s for the pick map), blender_row.
FIGURES = []
#: The checkout whose add-on is measured (--code; this one by default).
CODE = HERE.parent

CYCLES_ID = r'''
# The object-ID image by Cycles (the IndexOB pass, every object's pass index, written as a
# multilayer EXR), CPU on every core, one sample, no bounces, no denoising, in one of the
# configurations that give a correct object-ID image (CONFIGS in bench.py says each).
import sys
import bpy
blend, out, config = sys.argv[-3], sys.argv[-2], sys.argv[-1]
bpy.ops.wm.open_mainfile(filepath=blend)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.render.threads_mode = "AUTO"
scene.cycles.samples = 1
scene.cycles.use_adaptive_sampling = False
scene.cycles.use_denoising = False
scene.cycles.max_bounces = 0
scene.cycles.pixel_filter_type = "BOX"
for i, ob in enumerate(scene.objects):
    ob.pass_index = i + 1
layer = scene.view_layers[0]
layer.use_pass_object_index = True


def emission(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    mat.node_tree.links.new(nodes.new("ShaderNodeEmission").outputs[0],
                            nodes.new("ShaderNodeOutputMaterial").inputs[0])
    return mat


if config == "override":  # one flat emission material for every object, by the view layer
    scene.cycles.filter_width = 1.0
    layer.material_override = emission("flat")
elif config == "emission":  # a flat emission material of its own on each object
    scene.cycles.filter_width = 1.0
    for ob in scene.objects:
        if ob.type == "MESH":
            ob.data.materials.clear()
            ob.data.materials.append(emission(f"flat {ob.name}"))
elif config == "plain":  # the scene as it is: the Object Index pass needs no material at all
    scene.cycles.filter_width = 1.0
elif config in ("fastest", "uncompressed"):  # plain, the one sample at each pixel's centre,
    scene.cycles.filter_width = 0.01              # nothing after the render
    scene.render.use_compositing = False
    scene.render.use_sequencer = False
else:
    sys.exit(f"cycles_id.py: no configuration {config!r}")
settings = scene.render.image_settings
if hasattr(settings, "media_type"):  # Blender 5: a multilayer EXR is a media type
    settings.media_type = "MULTI_LAYER_IMAGE"
else:
    settings.file_format = "OPEN_EXR_MULTILAYER"
if config == "uncompressed":  # the EXR written as it is (ZIP, the default, deflates it)
    settings.exr_codec = "NONE"
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
'''

#: The Cycles configurations the pick map is measured against (each gives a correct object-ID
#: image; the comparison is against the fastest of them in the same run): name -> what it is.
CYCLES_CONFIGS = {
    "override": "view_layer.material_override (one emission material), box filter 1 px",
    "emission": "an emission material on each object, box filter 1 px",
    "plain": "no material change (the IndexOB pass needs none), box filter 1 px",
    "fastest": "no material change, box filter 0.01 px (the sample at the pixel centre), "
               "compositing and sequencer off",
    "uncompressed": "fastest, the EXR written without compression (exr_codec NONE)",
}

#: The image sizes of the pick-map comparison.
MAP_SIZES = ((640, 360), (1920, 1080), (3840, 2160))

#: Runs a command and prints, as JSON, its wall time and its peak memory (the largest resident set
#: of the processes it ran: this wrapper's own children only).
MEASURED = r'''
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
run = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
print(json.dumps({"seconds": time.perf_counter() - t0, "rc": run.returncode, "stderr": run.stderr[-2000:],
                  "peak_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))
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


def build_scene_c(bpy, rng, side=100, new_file=True):
    """10,000 linked duplicates (one mesh) of a UV sphere of 224 faces, on a 100 × 100 grid (in a
    new empty file, or with ``new_file`` False in the file open)."""
    if new_file:
        bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=14, radius=0.4)
    src = bpy.context.object
    src.name = "Sphere"
    mesh, collection = src.data, bpy.context.scene.collection
    for i in range(side):
        for j in range(side):
            ob = src if i == j == 0 else bpy.data.objects.new(f"Sphere.{i}.{j}", mesh)
            if ob is not src:
                collection.objects.link(ob)
            ob.location = (i - side / 2, j - side / 2, rng.uniform(-0.3, 0.3))
    return add_camera(bpy, (0.0, -62.0, 40.0))


def build_scene_d(bpy, rng, side=316, new_file=True):
    """99,856 geometry-nodes instances (Instance on Points on a 316 × 316 grid) of a UV sphere of
    120 faces, the sphere's own object hidden (in a new empty file, or with ``new_file`` False in the
    file open)."""
    if new_file:
        bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=10, radius=0.4)
    ball = bpy.context.object
    ball.name = "Ball"
    ball.hide_set(True)
    bpy.ops.mesh.primitive_plane_add()
    host = bpy.context.object
    host.name = "Instancer"
    tree = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    tree.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    grid, info = tree.nodes.new("GeometryNodeMeshGrid"), tree.nodes.new("GeometryNodeObjectInfo")
    on_points, out = tree.nodes.new("GeometryNodeInstanceOnPoints"), tree.nodes.new("NodeGroupOutput")
    for axis in "XY":
        grid.inputs[f"Vertices {axis}"].default_value = side
        grid.inputs[f"Size {axis}"].default_value = float(side)
    info.inputs["Object"].default_value = ball
    tree.links.new(grid.outputs["Mesh"], on_points.inputs["Points"])
    tree.links.new(info.outputs["Geometry"], on_points.inputs["Instance"])
    tree.links.new(on_points.outputs["Instances"], out.inputs[0])
    host.modifiers.new("Scatter", "NODES").node_group = tree
    return add_camera(bpy, (0.0, -196.0, 126.0))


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
        vo, vd = Vector(o), Vector(d)  # (Blender's own vectors made before its clock starts)
        t0 = time.perf_counter()
        scene.ray_cast(depsgraph, vo, vd)
        blender_first.append(time.perf_counter() - t0)
    blender_warm = []
    answers = []
    vectors = [(Vector(o), Vector(d)) for o, d in ray_list]
    for vo, vd in vectors:
        t0 = time.perf_counter()
        ok, _, _, _, ob, _ = scene.ray_cast(depsgraph, vo, vd)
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
    for geo in {id(g): g for g in cache.entries.values()}.values():
        _ = geo.clusters  # (the memory of every geometry ready for a click: its clusters made)
    tris = cache.triangles
    per_tri = cache.nbytes / max(tris, 1)

    # BVHTree on the largest object, object space = world space (it sits at the origin unscaled)
    from mathutils.bvhtree import BVHTree
    big = max((o for o in scene.objects if o.type == "MESH"), key=lambda o: len(o.data.polygons))
    t0 = time.perf_counter()
    tree = BVHTree.FromObject(big, depsgraph)
    bvh_build = time.perf_counter() - t0
    big_item = [i for i in pscene.items if i.object == big][0]
    big_name = big.name
    one = picking.PickScene([big_item])  # (made once, as the BVHTree is: a script would keep both)
    bvh_warm, ours_big = [], []
    for (o, d), (vo, vd) in zip(ray_list, vectors, strict=True):
        t0 = time.perf_counter()
        tree.ray_cast(vo, vd)
        bvh_warm.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        picking.pick(one, o, d)
        ours_big.append(time.perf_counter() - t0)

    small = first_on_one_small_object(bpy, build, rng_seed, args) if name == "A" else None

    rows = [
        ("first pick (builds what it needs), median", median_ms(ours_first),
         "first Scene.ray_cast (builds BVHs), median", median_ms(blender_first)),
        *([("first pick passing one small sphere alone", median_ms(small[0]),
            "first Scene.ray_cast on that ray, median", median_ms(small[1]))] if small else []),
        ("warm pick, median", median_ms(ours_warm), "warm Scene.ray_cast, median", median_ms(blender_warm)),
        *[(f"warm pick, the {len(some)} rays {which}, median", median_ms([ours_warm[k] for k in some]),
           "warm Scene.ray_cast, those rays, median", median_ms([blender_warm[k] for k in some]))
          for which, some in (("that hit", [k for k, a in enumerate(answers) if a is not None]),
                              ("that miss", [k for k, a in enumerate(answers) if a is None])) if some],
        ("warm pick with the items gathered again", median_ms(per_click),
         "warm Scene.ray_cast, median", median_ms(blender_warm)),
        (f"warm pick on {big_name} alone", median_ms(ours_big), "BVHTree.ray_cast, median", median_ms(bvh_warm)),
    ]
    report.append(f"\n## scene {name}: {n_objects} objects, {n_faces:,} faces, {tris:,} triangles, {args.rays} rays, "
                  f"first picks on {args.first} fresh builds")
    report.append(f"{'Pickball':46s} {'ms':>9s}   {'Blender':38s} {'ms':>9s}  ratio")
    for ours, ours_v, theirs, theirs_v in rows:
        FIGURES.append({"part": name, "row": ours, "ours": ours_v, "blender_row": theirs, "blender": theirs_v})
        report.append(f"{ours:46s} {ours_v:9.3f}   {theirs:38s} {theirs_v:9.3f}  {ours_v / theirs_v:6.1f}×")
    if name == "A" and small is None:
        report.append("(no ray found whose volumes pass one small sphere alone: that row is missing)")
    report.append(f"BVHTree.FromObject({big_name}): {bvh_build * 1e3:.1f} ms")
    report.append(f"geometries read by the first pick: {built_first}; read by {args.rays - 1} warm picks: "
                  f"{built_warm - built_first}; cache {per_tri:.1f} bytes per triangle; "
                  f"same object as Blender on {agree}/{args.rays} rays")


def first_on_one_small_object(bpy, build, rng_seed, args):
    """First picks (and Blender's first ray_casts), each on the scene built anew, of a ray whose
    bounding volumes (as a scene just gathered has them: Blender's boxes, padded, stand in for the
    geometry not read yet) pass one object alone, one of the small ones (toward its centre or a
    point near it): what a pick costs that has little to do with the geometry.  (ours, Blender's)
    seconds, or None if no such ray is found."""
    import numpy as np
    from mathutils import Vector

    from pickball.addon import picking
    from pickball.addon.blender import cache as geometry_cache
    from pickball.addon.blender import pickables

    o = np.array(bpy.context.scene.camera.matrix_world.translation, dtype=float)  # the eye
    # the boxes of a scene just gathered (the stand-ins' volumes: what a first pick tests)
    fresh = picking.PickScene(pickables.gather(bpy.context.evaluated_depsgraph_get(),
                                               cache=geometry_cache.GeometryCache()))
    rng = np.random.default_rng(rng_seed)
    ray = None
    for k in range(len(fresh)):
        if fresh.label(k) == "Icosphere" or ray is not None:
            continue
        centre, radius = fresh.items[k].matrix_world[:3, 3], float(fresh.radii[k])
        for target in [centre, *(centre + rng.uniform(-0.5, 0.5, (24, 3)) * radius)]:
            d = (target - o) / np.linalg.norm(target - o)
            passed = fresh.passing(o, d, "exact")[0]  # (reads what passes: this sphere alone, if it is)
            if len(passed) == 1 and passed[0] == k:
                ray = (o, d)
                break
    if ray is None:
        return None
    ours, theirs = [], []
    for _ in range(args.first):
        build(bpy, np.random.default_rng(rng_seed))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        vo, vd = Vector(ray[0]), Vector(ray[1])
        t0 = time.perf_counter()
        bpy.context.scene.ray_cast(depsgraph, vo, vd)
        theirs.append(time.perf_counter() - t0)
        build(bpy, np.random.default_rng(rng_seed))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        t0 = time.perf_counter()
        picking.pick(picking.PickScene(pickables.gather(depsgraph, cache=geometry_cache.GeometryCache())), *ray)
        ours.append(time.perf_counter() - t0)
    return ours, theirs


def bench_clicks(name, build, args, rng_seed, report):
    """Scene C or D: clicks as ``pickball.pick`` makes them (``operators.pick.pick_at``: the live
    pick scene, the nearest selectable hit, the selection changed, the lab's record kept), with
    Blender's update handlers on as the add-on has them, against Scene.ray_cast on the same rays.
    The first click after a file load finds nothing built; Blender's first ray_cast neither."""
    import bpy
    import numpy as np
    from mathutils import Vector

    from pickball.addon.blender import cache as geometry_cache
    from pickball.addon.blender import live, views
    from pickball.operators import pick as pick_operator

    rng = np.random.default_rng(rng_seed)
    build(bpy, rng)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    blend = out / f"bench_{name.lower()}.blend"
    with cli.captured_output():
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    clicks = rng.uniform([0, 0], [640, 360], (args.clicks, 2)).astype(int)
    first_click = (320, 180)

    def load():
        with cli.captured_output():
            bpy.ops.wm.open_mainfile(filepath=str(blend))
        scene = bpy.context.scene
        view = views.view_from_camera(scene, scene.camera, 640, 360)
        return scene, view, bpy.context.evaluated_depsgraph_get()  # (evaluated, not timed: as for Blender)

    def blender_ray(scene, depsgraph, view, x, y):
        o, d = pick_operator.ray_at(view, x, y)
        vo, vd = Vector(o), Vector(d)  # (made before Blender's clock starts)
        t0 = time.perf_counter()
        ok, _, _, _, ob, _ = scene.ray_cast(depsgraph, vo, vd)
        return time.perf_counter() - t0, (ob.name if ok else None)

    def our_click(view, x, y):
        t0 = time.perf_counter()
        picked = pick_operator.pick_at(bpy.context, x, y, view=view)
        elapsed = time.perf_counter() - t0
        return elapsed, (pick_operator.selection_target(picked.hit).name if picked.hit else None)

    geometry_cache.track_updates(True)
    try:
        blender_first, ours_first = [], []
        for _ in range(args.first):
            scene, view, depsgraph = load()
            blender_first.append(blender_ray(scene, depsgraph, view, *first_click)[0])
            scene, view, depsgraph = load()
            ours_first.append(our_click(view, *first_click)[0])
        builds = live.LIVE.builds
        blender_warm, ours_warm, agree = [], [], 0
        for x, y in clicks:
            took, theirs = blender_ray(scene, bpy.context.evaluated_depsgraph_get(), view, x, y)
            blender_warm.append(took)
            took, ours = our_click(view, x, y)
            ours_warm.append(took)
            agree += ours == theirs
        gathered = live.LIVE.builds - builds
        pscene = live.LIVE.scene
        rows = len(pscene.table)
        per_row = pscene.nbytes / max(rows, 1)
    finally:
        geometry_cache.track_updates(False)
    n_instances = int(pscene.table.is_instance.sum())
    what = f"{n_instances:,} instances" if n_instances else f"{rows:,} objects"
    report.append(f"\n## scene {name}: {what} ({rows:,} rows), {args.clicks} clicks, first clicks after "
                  f"{args.first} file loads")
    report.append(f"{'Pickball':46s} {'ms':>9s}   {'Blender':38s} {'ms':>9s}  ratio  target")
    for ours, ours_v, theirs, theirs_v, target in (
            ("first click after a file load, median", median_ms(ours_first),
             "first Scene.ray_cast after it, median", median_ms(blender_first), 3.0),
            ("click as pickball.pick makes it, median", median_ms(ours_warm),
             "warm Scene.ray_cast, median", median_ms(blender_warm), 0.5)):
        ratio = ours_v / theirs_v
        FIGURES.append({"part": name, "row": ours, "ours": ours_v, "blender_row": theirs, "blender": theirs_v})
        report.append(f"{ours:46s} {ours_v:9.3f}   {theirs:38s} {theirs_v:9.3f}  {ratio:5.2f}×  "
                      f"≤ {target}× {'met' if ratio <= target else 'SHORT'}")
    report.append(f"{per_row:.0f} bytes a row beyond the shared geometry (target ≤ 200); the scene gathered "
                  f"{gathered} times in {args.clicks} clicks; same object as Blender on {agree}/{args.clicks}")


def measured(command):
    """(seconds, peak MB) of a whole process, measured by a wrapper process of its own."""
    p = subprocess.run([sys.executable, "-c", MEASURED, *map(str, command)], capture_output=True, text=True)
    result = json.loads(p.stdout)
    if result["rc"]:
        last = (result["stderr"].strip().splitlines() or ["(no message)"])[-1]
        sys.exit(f"bench.py: {Path(str(command[1])).name} failed: {last}")
    return result["seconds"], result["peak_mb"]


def bench_pick_map(args, report):
    """Scene A's object-ID image, whole process against whole process: ``pick.py --pick-map``
    (load, gather, one ray a pixel in tiles, write the .npz) and a Cycles render of the same image
    (load, sync, build its BVH, render one sample a pixel, write the EXR) in each configuration of
    ``CYCLES_CONFIGS``, at each of ``MAP_SIZES``, with each process's peak memory; the ratio is
    against the fastest configuration of that size (its peak memory beside it)."""
    import bpy
    import numpy as np
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "cycles_id.py").write_text(CYCLES_ID)
    build_scene_a(bpy, np.random.default_rng(1))
    scene = bpy.context.scene
    report.append(f"\n## object-ID image of scene A (whole processes, medians of {args.repeat}; peak memory "
                  "of each process)")
    report.append("Cycles configurations (CPU, every core, 1 sample, no bounces, no denoising, the IndexOB pass):")
    report += [f"  {name:12s} {what}" for name, what in CYCLES_CONFIGS.items()]
    report.append(f"{'size':>11s}  {'pick.py --pick-map':>22s}  {'Cycles: fastest':>34s}  {'time':>6s}  "
                  f"{'memory':>6s}  target ≤ 1.0× both   (each configuration: s, MB)")
    for w, h in MAP_SIZES:
        scene.render.resolution_x, scene.render.resolution_y = w, h
        blend = out / f"bench_a_{w}x{h}.blend"
        with cli.captured_output():
            bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        ours, theirs = [], {name: [] for name in CYCLES_CONFIGS}
        for _ in range(args.repeat):  # interleaved: each round measures every process once
            ours.append(measured([sys.executable, CODE / "scripts" / "pick.py", "--blend", blend,
                                  "--pick-map", out / f"pickball_{w}x{h}.npz"]))
            for name in CYCLES_CONFIGS:
                theirs[name].append(measured([sys.executable, out / "cycles_id.py", blend,
                                              out / f"cycles_{name}_{w}x{h}.exr", name]))
        o_s, o_mb = (statistics.median(v) for v in zip(*ours, strict=True))
        medians = {name: tuple(statistics.median(v) for v in zip(*runs, strict=True)) for name, runs in theirs.items()}
        best = min(medians, key=lambda name: medians[name][0])
        c_s, c_mb = medians[best]
        met = o_s <= c_s and o_mb <= c_mb
        FIGURES.append({"part": "map", "row": f"pick map {w} x {h}, s", "ours": o_s,
                        "blender_row": f"Cycles ({best}), s", "blender": c_s})
        report.append(f"{w:>5d} × {h:<4d}  {o_s:8.2f} s {o_mb:7.0f} MB  {best:>12s} {c_s:8.2f} s {c_mb:7.0f} MB  "
                      f"{o_s / c_s:5.2f}×  {o_mb / c_mb:5.2f}×  {'met' if met else 'SHORT':5s}   "
                      + ", ".join(f"{name} {t:.2f} s {mb:.0f} MB" for name, (t, mb) in medians.items()))


def machine():
    import os
    import platform
    cpu = ""
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{platform.machine()} {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


PARTS = ("A", "C", "D", "map", "B")


def run_ui(args, parts):
    """``--ui``: scripts/bench_ui.py in Blender's UI under Xvfb, the newest built zip installed
    (``cli.run_in_ui``); its table printed as it comes."""
    out = Path(args.out or tempfile.mkdtemp(prefix="pickball-bench-ui-", dir="/tmp")).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for line in cli.run_in_ui(HERE / "bench_ui.py", [out, ",".join(parts), args.first, args.clicks], "bench_ui"):
        if line.startswith("bench_ui:"):
            print(line.split("] ", 1)[-1], flush=True)
    print(f"(numbers also in {out / 'bench_ui.json'})")


def parser():
    parser = cli.ArgumentParser(prog="bench.py", description=__doc__.split("\n")[0])
    parser.add_argument("--rays", type=int, default=300, help="rays per scene (default %(default)s)")
    parser.add_argument("--repeat", type=int, default=3, help="pick-map runs to take the median of")
    parser.add_argument("--first", type=int, default=3, help="fresh scene builds to time first picks on")
    parser.add_argument("--clicks", type=int, default=30, help="clicks on scenes C and D (default %(default)s)")
    parser.add_argument("--only", default=",".join(PARTS),
                        help="what to run, of " + ", ".join(PARTS) + " (default: all)")
    parser.add_argument("--quick", action="store_true", help="scenes A, C and D only (no pick map, no scene B)")
    parser.add_argument("--ui", action="store_true",
                        help="scenes C and D clicked in Blender's real UI instead (Debian's Blender or $BLENDER, "
                             "under Xvfb: scripts/bench_ui.py), with the built zip installed")
    parser.add_argument("--out", help="where the scenes and images go (default: a new temporary folder)")
    parser.add_argument("--against", metavar="REV",
                        help="also measure the add-on of commit REV (git), on the same scenes, in processes "
                             "interleaved with this checkout's, and print both with their ratio, also with each "
                             "side first divided by the Blender figure of its own processes")
    parser.add_argument("--rounds", type=int, default=2,
                        help="with --against: how many processes of each code, alternating (default %(default)s)")
    parser.add_argument("--code", metavar="DIR", help=argparse.SUPPRESS)  # --against's children
    parser.add_argument("--json", metavar="FILE", help=argparse.SUPPRESS)  # --against's children
    return parser


def main():
    """Every option checked before any work (the output folder too: ``cli.check_folder``): a bad
    one is one line, exit status 2."""
    p = parser()
    try:
        args = p.parse_args(cli.arguments())
        parts = ["A", "C", "D"] if args.quick else [part.strip() for part in args.only.split(",") if part.strip()]
        unknown = [part for part in parts if part not in PARTS]
        if unknown or min(args.rays, args.repeat, args.first, args.clicks, args.rounds) < 1:
            p.error(f"unknown part {unknown[0]!r}" if unknown else "counts must be at least 1")
        if not parts:
            p.error(f"--only {args.only!r} names nothing to run: give some of {', '.join(PARTS)}")
        if args.ui:
            if args.only == ",".join(PARTS):
                parts = ["C", "D"]
            if set(parts) - {"C", "D"}:
                p.error("--ui runs scenes C and D (--only C, D or C,D)")
            cli.newest_zip()
        if args.against is not None and args.ui:
            p.error("--against measures the bpy parts (not --ui)")
        against = resolve_commit(args.against) if args.against is not None else None
        out = cli.check_folder(args.out, "bench's folder") if args.out is not None else None
    except cli.UsageError as exc:
        cli.fail(str(exc))
    if not args.ui:  # (a Python without bpy: run again in bpy 4.2's, set up if need be, as demo.py does)
        cli.ensure_bpy("bench.py", __file__, cli.arguments(), "PICKBALL_BENCH_SETUP")
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            cli.fail(f"cannot make {args.out}: {exc.strerror or exc}")
        args.out = str(out)
    if args.ui:
        return run_ui(args, parts)
    args.out = args.out or tempfile.mkdtemp(prefix="pickball-bench-")
    if against is not None:
        return run_against(args, parts, against)
    global CODE
    CODE = Path(args.code) if args.code else CODE
    byte_compile(CODE)
    import bpy
    import numpy as np
    cli.import_path("pickball", CODE)
    print(f"# Pickball benchmark: Blender {bpy.app.version_string}, numpy {np.__version__}, {machine()}", flush=True)
    run = {"A": lambda r: bench_scene("A", build_scene_a, args, 1, r),
           "C": lambda r: bench_clicks("C", build_scene_c, args, 3, r),
           "D": lambda r: bench_clicks("D", build_scene_d, args, 4, r),
           "map": lambda r: bench_pick_map(args, r),
           "B": lambda r: bench_scene("B", build_scene_b, args, 2, r)}
    for part in parts:
        report = []
        run[part](report)
        print("\n".join(report), flush=True)
    if args.json:
        cli.write_atomic(args.json, lambda tmp: Path(tmp).write_text(json.dumps(FIGURES, allow_nan=False)))


def byte_compile(code):
    """The add-on's and the scripts' bytecode in ``code``, written before anything is measured,
    as pip writes bpy's own at install and Python or Blender writes an add-on's at its first import.
    Without it, a tree with no bytecode (a fresh clone, an archived REV, or any checkout where
    PYTHONDONTWRITEBYTECODE is set, as on the machines these figures come from) compiles the
    modules it imports from source in every process: 0.14-0.6 s of each ``pick.py --pick-map``
    process at 640 x 360, which the whole-process rows count against Pickball alone."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", "-j", "0",
                    *(str(Path(code) / part) for part in ("__init__.py", "addon", "operators", "scripts"))],
                   check=True, capture_output=True)


def resolve_commit(rev):
    """The full hash of ``rev`` in this checkout's git history; UsageError if it names none."""
    p = subprocess.run(["git", "-C", str(HERE.parent), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
                       capture_output=True, text=True)
    if p.returncode != 0 or not p.stdout.strip():
        raise cli.UsageError(f"--against {rev!r}: no such commit in {HERE.parent}")
    return p.stdout.strip()


def run_against(args, parts, commit):
    """--against REV: REV's tree (``git archive``, into the bench folder) and this checkout each
    measured by this bench.py in processes of their own, ``--rounds`` of each, alternating (the
    order swapped each round), on the same scenes (the same seeds); then each figure's median over
    the rounds, REV's and this code's, with their ratio and Blender's figures beside (measured in
    the same processes)."""
    out = Path(args.out)
    theirs_dir = out / f"code-{commit[:12]}"
    if not (theirs_dir / "__init__.py").is_file():
        theirs_dir.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(HERE.parent), "archive", commit], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(theirs_dir)], input=archive.stdout, check=True)
    codes = {"REV": theirs_dir, "this": HERE.parent}
    for code in codes.values():  # (each child compiles its own again: a no-op then)
        byte_compile(code)
    runs = {name: [] for name in codes}
    passthrough = ["--rays", args.rays, "--repeat", args.repeat, "--first", args.first, "--clicks", args.clicks,
                   "--only", ",".join(parts), "--out", out]
    head = subprocess.run(["git", "-C", str(HERE.parent), "rev-parse", "--short=12", "HEAD"],
                          capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(HERE.parent), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip()
    print(f"# bench.py --against {commit[:12]}: REV = {commit[:12]}, this = {head}{' + changes' if dirty else ''}; "
          f"{args.rounds} rounds, each measuring both in processes of their own", flush=True)
    for k in range(args.rounds):
        for name in (("REV", "this") if k % 2 == 0 else ("this", "REV")):
            figures = out / f"figures-{name}-{k}.json"
            child = subprocess.run([sys.executable, __file__, *map(str, passthrough), "--code", str(codes[name]),
                                    "--json", str(figures)], stdout=subprocess.PIPE, text=True,
                                   env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
            if child.returncode != 0:
                sys.exit(f"bench.py: the run of {name} ({codes[name]}) failed with exit status {child.returncode}")
            runs[name].append(json.loads(figures.read_text()))
            print(f"round {k + 1}: {name} done", flush=True)
    # "by Blender's": this/REV with each side first divided by the Blender figure measured in its
    # own processes (the machine's speed can move between the halves of a run more than the code
    # does; the same Cycles has taken 0.75-1.10x in one half what it took in the other)
    print(f"\n{'part':4s} {'row':46s} {'REV':>9s} {'this':>9s} {'this/REV':>8s} {'by Blender':>10s}   "
          "Blender (REV's run, this run)")
    for i, row in enumerate(runs["this"][0]):
        med = {name: statistics.median(r[i]["ours"] for r in rs) for name, rs in runs.items()}
        blender = {name: statistics.median(r[i]["blender"] for r in rs) for name, rs in runs.items()}
        ratio = med["this"] / med["REV"]
        fair = (f"{ratio * blender['REV'] / blender['this']:9.2f}×" if min(blender.values()) > 0
                and med["REV"] > 0 else f"{'-':>10s}")
        print(f"{row['part']:4s} {row['row']:46s} {med['REV']:9.3f} {med['this']:9.3f} {ratio:7.2f}× {fair}   "
              f"{row['blender_row']}: {blender['REV']:.3f}, {blender['this']:.3f}")


if __name__ == "__main__":
    main()
