# SPDX-License-Identifier: GPL-3.0-or-later
"""Turn an object with the arcball from the command line: the viewport operator's code path.

    python scripts/arcball.py --blend F --object NAME [--camera NAME] [--resolution W H]
        [--ball lecture|shoemake] --drag X0 Y0 X1 Y1 [X2 Y2 ...] [--save OUT.blend]
    blender --background F --python scripts/arcball.py -- --object NAME ... (the same options)

The drag's points are image coordinates of the camera's view at that resolution (origin
top-left, y down, as in pick.py), so w × h is the image size.  Output on stdout, JSON only: one
object with "object", "steps" (per pair of successive points "axis_camera", "axis_object",
"angle" in radians), "matrix_world" (4 rows of 4) and "rotation_quaternion" (w, x, y, z of the
world rotation).  Bad input: one line on stderr, exit status 2.
"""

import runpy
from pathlib import Path

cli = runpy.run_path(str(Path(__file__).with_name("cli.py")))["load"]("arcball.py")


def parser():
    p = cli.ArgumentParser(prog="arcball.py", description=__doc__.split("\n")[0])
    cli.add_scene_options(p)
    p.add_argument("--object", required=True, help="the object to turn")
    p.add_argument("--ball", choices=("lecture", "shoemake"), default="lecture")
    p.add_argument("--drag", nargs="+", type=cli.finite_float, required=True, metavar="X Y",
                   help="two or more points X0 Y0 X1 Y1 ...")
    p.add_argument("--save", metavar="OUT.blend", help="save the turned scene here")
    return p


def parse(argv):
    args = parser().parse_args(argv)
    if len(args.drag) < 4 or len(args.drag) % 2:
        raise cli.UsageError("--drag needs pairs of numbers, at least two points: X0 Y0 X1 Y1 ...")
    args.points = [tuple(args.drag[i:i + 2]) for i in range(0, len(args.drag), 2)]
    return args


def set_up(args):
    """Load the scene, find the camera and the object, make the view and the drag:
    (scene, obj, view, drag).  UsageError for anything wrong, before any turn."""
    import bpy
    cli.load_pickball()
    from pickball.addon.blender import drag as dragging
    from pickball.addon.blender import meshes, pickables, views

    scene = cli.load_scene(bpy, args.blend)
    camera = cli.find_camera(bpy, scene, args.camera)
    obj = bpy.data.objects.get(args.object)
    if obj is None:
        raise cli.UsageError(f"no object named {args.object!r}")
    if obj.library is not None:
        raise cli.UsageError(f"object {args.object!r} is linked from a library: it cannot be turned")
    w, h = cli.image_size(args.resolution, scene)
    try:
        view = views.view_from_camera(scene, camera, w, h)
    except ValueError as exc:
        raise cli.UsageError(str(exc)) from None
    depsgraph = bpy.context.evaluated_depsgraph_get()
    geometry = (meshes.read_geometry(obj.evaluated_get(depsgraph))
                if obj.type in pickables.GEOMETRY_TYPES else None)
    try:
        drag = dragging.ArcballDrag(obj, view, args.points[0], args.ball, geometry)
    except ValueError as exc:
        raise cli.UsageError(str(exc)) from None
    return scene, obj, view, drag


def main():
    out = cli.json_stdout()
    try:
        args = parse(cli.arguments())
        save = cli.check_output(args.save, ".blend to save") if args.save is not None else None
        with cli.setup_messages():
            scene, obj, view, drag = set_up(args)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    import bpy

    for x, y in args.points[1:]:
        drag.move(x, y)
    drag.keyframe_if_auto(scene)
    bpy.context.view_layer.update()
    result = {
        "object": obj.name,
        "ball": args.ball,
        "resolution": [int(view.width), int(view.height)],
        "steps": [{"axis_camera": cli.floats(a_c), "axis_object": cli.floats(a_o), "angle": float(angle)}
                  for a_c, a_o, angle in drag.steps],
        "matrix_world": [cli.floats(row) for row in obj.matrix_world],
        "rotation_quaternion": cli.floats(obj.matrix_world.to_quaternion()),
    }
    if save:
        save_blend(bpy, save)
    out.write(cli.json_line(result))
    out.flush()


def save_blend(bpy, path):
    """--save: the turned scene written whole to ``path`` (checked before any work), the file it
    replaces kept as ``path``1 when Blender's "Save Versions" asks for one, as Blender saves
    (``cli.save_blend``); a failure is one line, exit status 1."""
    try:
        cli.save_blend(bpy, path)
    except OSError as exc:
        cli.fail(f"cannot save {path}: {exc.strerror or exc}", status=1)


if __name__ == "__main__":
    main()
