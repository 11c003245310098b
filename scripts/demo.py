# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's main command: the lecture's scene, one pick and one arcball drag, step by step.

    python3 scripts/demo.py [--out DIR] [--conventions both|lecture|blender] [--no-figures]
    blender --background --factory-startup --python scripts/demo.py -- [the same options]

It builds the lecture's scene: the Utah teapot (Newell's Bézier patches, ``addon/lecture/teapot.py``)
and a sphere, each with its own world transform (the sphere non-uniformly scaled), a camera, a sun
and an area light; saves DIR/demo.blend (default ./pickball-demo).  Then, headless, through the
code paths the viewport tool uses: ONE pick at a pixel on the teapot (where Blender's own
``world_to_camera_view`` puts the centre of the triangle under a point of its body) and ONE arcball
drag of the teapot from there (``addon.blender.drag.ArcballDrag``, the lecture's ball).  It prints
every step of the slides with the actual numbers (``addon.lecture``: the report, in the slides' and
Blender's conventions) on stdout and saves it as DIR/report.md, writes DIR/demo.json (the numbers a
program wants) and the figures, DIR/figures/click.png, pick.png, arcball.png (``scripts/figures/``,
with the lecture's shapes and colours: ``addon.lecture.shapes``, ``addon.lecture.style``).

With no Blender in the Python that runs it (``import bpy`` fails), it first runs
``scripts/setup.sh --module`` (Blender as a Python module, bpy 4.2 LTS, in a venv under
$PICKBALL_CACHE, default ~/.cache/pickball) and runs itself again with that venv's Python: 4.2 LTS
because a .blend saved by 5.x does not open in 4.x, and this demo.blend opens in every supported
Blender.  Stdout carries the report only; Blender's own messages and progress go to stderr.
"""

import argparse
import json
import math
import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


cli = runpy.run_path(str(HERE / "cli.py"))["load"]("demo.py")

# --- the scene ---------------------------------------------------------------------------------

RESOLUTION = (800, 450)          # the picking camera's image: the lecture's w × h
TEAPOT_SEGMENTS = 10             # each Bézier patch on a 10 × 10 grid: 3,200 faces
TEAPOT = {"location": (-0.9, 0.7, 0.0), "rotation": (0.0, 0.0, math.radians(-28.0)), "scale": (0.62,) * 3}
SPHERE = {"location": (1.0, -2.0, 0.9), "rotation": (math.radians(25.0), math.radians(-15.0), math.radians(40.0)),
          "scale": (0.62, 0.45, 0.78)}
CAMERA = {"location": (1.05, -6.45, 2.67), "target": (0.45, 0.0, 0.95), "lens": 35.0, "clip": (2.0, 100.0)}
#: The point clicked: a point of the teapot's body (patch 4, at these (u, v)), in object space.
CLICK_PATCH, CLICK_UV = 4, (0.7, 0.15)
#: The drag: from the clicked pixel, this far (pixels, y down) in this many moves.
DRAG_BY, DRAG_MOVES = (300.0, -80.0), 10
TEAPOT_COLOR = (0.86, 0.50, 0.30)   # sRGB: terracotta
SPHERE_COLOR = (0.30, 0.52, 0.80)   # sRGB: blue
WORLD_COLOR = (0.93, 0.93, 0.94)


def parse(argv):
    return parser().parse_args(argv)


def parser():
    p = cli.ArgumentParser(prog="demo.py", description=__doc__.split("\n")[0],
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="pickball-demo", metavar="DIR",
                   help="folder for demo.blend, report.md, demo.json, figures/ (default: %(default)s)")
    p.add_argument("--conventions", choices=("both", "lecture", "blender"), default="both",
                   help="the report's numbers in the slides' form, Blender's, or both (default)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    return p


def look_at(location, target):
    """The rotation (Euler) that points a camera at ``target`` with world z up."""
    from mathutils import Vector
    return (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()


def material(bpy, name, srgb):
    from pickball.addon.lecture.style import srgb_to_linear
    mat = bpy.data.materials.new(name)
    linear = (*srgb_to_linear(srgb), 1.0)
    mat.diffuse_color = linear  # the viewport's Solid mode
    tree = getattr(mat, "node_tree", None)
    if tree is None and hasattr(mat, "use_nodes") and bpy.app.version < (5, 0, 0):
        mat.use_nodes = True
        tree = mat.node_tree
    bsdf = tree.nodes.get("Principled BSDF") if tree is not None else None
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = linear
        bsdf.inputs["Roughness"].default_value = 0.35
    return mat


def teapot_mesh(bpy, teapot, segments=TEAPOT_SEGMENTS):
    """The tessellated teapot as a Blender mesh, by foreach_set (quads, and triangles at the poles)."""
    import numpy as np

    from pickball.addon.blender import meshes
    tess = teapot.tessellate(segments)
    start, _total, corners = tess.loops()
    mesh, _ = meshes.new_mesh("Teapot", tess.vertices, start, corners)
    if hasattr(mesh, "shade_smooth"):
        mesh.shade_smooth()
    else:
        mesh.polygons.foreach_set("use_smooth", np.ones(len(start), dtype=bool))
    return mesh


def build_scene(bpy, teapot):
    """The lecture's scene in a fresh file; returns (scene, teapot object, sphere object, camera)."""
    from pickball.addon.lecture.style import srgb_to_linear
    with quiet():
        bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.name = "Lecture"
    pot = bpy.data.objects.new("Teapot", teapot_mesh(bpy, teapot))
    scene.collection.objects.link(pot)
    with quiet():
        bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=1.0)
    ball = bpy.context.object
    ball.name = ball.data.name = "Sphere"
    if hasattr(ball.data, "shade_smooth"):
        ball.data.shade_smooth()
    for obj, spec, colour in ((pot, TEAPOT, TEAPOT_COLOR), (ball, SPHERE, SPHERE_COLOR)):
        obj.location, obj.rotation_euler, obj.scale = spec["location"], spec["rotation"], spec["scale"]
        obj.data.materials.append(material(bpy, obj.name, colour))
        obj.color = (*srgb_to_linear(colour), 1.0)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location = CAMERA["location"]
    cam.rotation_euler = look_at(CAMERA["location"], CAMERA["target"])
    cam.data.lens = CAMERA["lens"]
    cam.data.clip_start, cam.data.clip_end = CAMERA["clip"]
    scene.camera = cam
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(40.0), math.radians(10.0), math.radians(30.0))
    area = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
    area.data.energy, area.data.size = 600.0, 4.0
    area.location = (-4.0, -5.0, 6.0)
    area.rotation_euler = look_at(area.location, (0.3, 0.0, 0.8))
    for light in (sun, area):
        scene.collection.objects.link(light)
    world = bpy.data.worlds.new("World")
    world.color = srgb_to_linear(WORLD_COLOR)
    scene.world = world
    r = scene.render
    r.resolution_x, r.resolution_y = RESOLUTION
    r.resolution_percentage = 100
    for screen in bpy.data.screens:  # open the file looking through the camera, sidebar shown
        for area_ in screen.areas:
            if area_.type == "VIEW_3D":
                space = area_.spaces[0]
                space.region_3d.view_perspective = "CAMERA"
                space.show_region_ui = True
                space.shading.color_type = "MATERIAL"
    bpy.context.view_layer.update()
    return scene, pot, ball, cam


def image_pixel(scene, camera, point):
    """The pixel a world point lands in, by Blender's own projection (``world_to_camera_view``),
    as that pixel's centre (x_s, y_s): origin top-left, y down."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    u, v, _depth = world_to_camera_view(scene, camera, Vector(point))
    w, h = RESOLUTION
    return math.floor(u * w) + 0.5, math.floor((1.0 - v) * h) + 0.5


def click_pixel(scene, camera, obj, teapot, pick_at):
    """The pixel the demo clicks: where Blender projects the centre of the teapot's triangle
    under a point of its body (so that the hit lies well inside its triangle and the figure
    shows all three barycentric weights).  ``pick_at(x_s, y_s)`` is the pipeline's pick.
    Returns ((x_s, y_s), the body point in world space)."""
    import numpy as np
    point = np.array(obj.matrix_world) @ np.r_[teapot.evaluate(CLICK_PATCH, *CLICK_UV), 1.0]
    pixel = image_pixel(scene, camera, point[:3])
    hit = pick_at(*pixel)
    if hit is not None and hit.triangle is not None:
        geo = hit.item.geometry
        corners = geo.vertices_of(geo.index_of_triangle(hit.triangle))
        centre = np.mean(corners, axis=0)
        pixel = image_pixel(scene, camera, (np.array(obj.matrix_world) @ np.r_[centre, 1.0])[:3])
    return pixel, tuple(float(x) for x in point[:3])


# --- output ------------------------------------------------------------------------------------

def quiet():
    """Blender's own messages (C code's too) into a temporary file; shown on stderr only if the
    block fails."""
    return cli.captured_output(show_on_error=True)


def say(message):
    sys.stderr.write(f"demo: {message}\n")
    sys.stderr.flush()


def run(args):
    out = cli.json_stdout()  # the real stdout: the report only; fd 1 (Blender's C code) -> stderr
    import bpy
    cli.load_pickball()
    from pickball.addon import picking, rays
    from pickball.addon.blender import drag as dragging
    from pickball.addon.blender import meshes, pickables, views
    from pickball.addon.lecture import markdown, teapot
    from pickball.addon.lecture import report as lecture_report

    figures = cli.load_script("figures")

    folder, outputs = check_outputs(args)
    blend = outputs["demo.blend"]

    scene, pot, ball, cam = build_scene(bpy, teapot)

    write_output(blend, lambda: cli.save_blend(bpy, blend))  # (Blender's "Save Versions": demo.blend1)
    say(f"saved {blend}")

    # The pick: the pixel, its ray, the pipeline, the report.
    view = views.view_from_camera(scene, cam, *RESOLUTION)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    items = picking.PickScene(pickables.pickables(depsgraph))

    def pick_at(x, y):
        return picking.pick(items, *rays.screen_ray(x, y, view), "exact")[0]

    (x_s, y_s), target = click_pixel(scene, cam, pot, teapot, pick_at)
    origin, direction = rays.screen_ray(x_s, y_s, view)
    hit = pick_at(x_s, y_s)
    if hit is None or hit.name != pot.name:
        raise RuntimeError(f"the demo's pick at {(x_s, y_s)} should hit the teapot, got {hit and hit.name}")
    pick = lecture_report.pick_report(view, items, x_s, y_s, mode="exact")

    # The figures of the scene as it is (before the drag).
    maker = None
    if not args.no_figures:
        ok, why = figures.can_render(bpy)
        if ok:
            maker = figures.Figures(bpy, folder / "figures")
        else:
            say(f"no figures: {why} (--no-figures skips this check)")
    made = {}  # name -> figures.Figure: its path and its layout
    if maker is not None:
        say("rendering the figures (Workbench) ...")
        with quiet():
            made.update(maker.before_drag(scene, cam, view, pick))

    # The drag: from the clicked pixel, the lecture's ball, the operator's code path.
    geometry = meshes.read_geometry(pot.evaluated_get(depsgraph))
    drag = dragging.ArcballDrag(pot, view, (x_s, y_s), "lecture", geometry)
    for k in range(1, DRAG_MOVES + 1):
        drag.move(x_s + DRAG_BY[0] * k / DRAG_MOVES, y_s + DRAG_BY[1] * k / DRAG_MOVES)
    bpy.context.view_layer.update()
    turned = lecture_report.drag_report(drag)
    if maker is not None:
        with quiet():
            made.update(maker.after_drag(scene, cam, view, turned, drag))
    written = {name: figure.path for name, figure in made.items()}

    # The report: stdout and report.md.
    text = markdown.to_markdown([pick, turned], conventions=args.conventions)
    out.write(text)
    out.flush()
    files = ["demo.blend", "report.md", "demo.json"] + [str(Path(p).relative_to(folder)) for p in written.values()]
    header = ("# Pickball demo\n\n"
              f"`python3 scripts/demo.py --out {args.out}`: the lecture's scene (demo.blend), one pick at "
              f"(x_s, y_s) = ({x_s}, {y_s}) on the teapot and one arcball drag of it, every step with "
              "its numbers. Files: " + ", ".join(f"`{f}`" for f in files) + ".\n\n")
    pictures = "".join(f"![{name}]({Path(p).relative_to(folder)})\n\n" for name, p in written.items())
    write_output(outputs["report.md"], lambda: cli.write_text(outputs["report.md"], header + pictures + text))
    summary = {
        "blend": str(blend), "resolution": list(RESOLUTION), "camera": cam.name,
        "pixel": [x_s, y_s], "target": list(target), "ray": {"origin": list(map(float, origin)),
                                                              "direction": list(map(float, direction))},
        "hit": pick["hit"], "bounds_passed": pick["bounds_passed"],
        "objects": {o["label"]: {"sphere": o["sphere"]["passed"], "box": o["box"]["passed"]} for o in pick["objects"]},
        "drag": {"points": turned["points"], "total": turned["total"],
                 "matrix_world": [list(map(float, row)) for row in pot.matrix_world]},
        "figures": {name: str(p) for name, p in written.items()},
        "figure_layout": {name: figure.layout for name, figure in made.items()},
    }
    write_output(outputs["demo.json"], lambda: cli.write_text(outputs["demo.json"],
                                                              json.dumps(summary, indent=1, allow_nan=False) + "\n"))
    say(f"wrote {folder / 'report.md'}, {folder / 'demo.json'}"
        + (", " + ", ".join(str(p) for p in written.values()) if written else ""))
    return 0


#: What the demo writes in its folder (the figures only without --no-figures).
OUTPUTS = ("demo.blend", "report.md", "demo.json")
FIGURES = ("figures/click.png", "figures/pick.png", "figures/arcball.png")


def check_outputs(args):
    """The demo's folder and every file it will write, checked before any work and before
    anything is made (``cli.check_folder``, ``cli.check_output``: not a folder, in a folder that
    exists or can be made and takes new files); then the folders are made.  Returns (folder,
    {name: path})."""
    folder = cli.check_folder(args.out, "demo's folder")
    names = OUTPUTS + (() if args.no_figures else FIGURES)
    outputs = {name: cli.check_output(folder / name, name, new_folders=True) for name in names}
    try:
        for target in outputs.values():
            target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cli.UsageError(f"cannot make {args.out}: {exc.strerror or exc}") from None
    return folder, outputs


def write_output(path, write):
    """Write one output (checked before the work began); a failure now is one line, exit 1."""
    try:
        write()
    except (OSError, RuntimeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc).strip().splitlines()[-1]
        cli.fail(f"cannot write {path}: {reason}", status=1)


def main():
    argv = cli.arguments()
    try:
        args = parse(argv)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    cli.ensure_bpy("demo.py", __file__, argv, "PICKBALL_DEMO_SETUP")
    try:
        code = run(args)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    cli.quiet_exit()
    return code


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    if code:
        sys.exit(code)
