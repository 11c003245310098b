# SPDX-License-Identifier: GPL-3.0-or-later
"""Pick from the command line: pixels of a camera's image, or world-space rays, one JSON line each.

    python scripts/pick.py --blend SCENE.blend [options]                 (Blender as a Python module)
    blender --background SCENE.blend --python scripts/pick.py -- [options]

Options: --camera NAME, --resolution W H, --mode exact|sphere|box, --pixel X Y (repeatable),
--ray OX OY OZ DX DY DZ (repeatable), --pixels-file F (one "X Y" per line).  Pixels are image
coordinates: origin top-left, x right, y down, continuous (the centre of pixel i is i + 0.5).
Output: stdout carries only JSON, one object per query, in the order the options give them.
Bad input: one line on stderr, exit status 2.
"""

import argparse
import re
import runpy
import sys
import time
from pathlib import Path

cli = runpy.run_path(str(Path(__file__).with_name("cli.py")))["load"]("pick.py")


def parse(argv):
    return parser().parse_args(argv)


def parser():
    p = cli.ArgumentParser(prog="pick.py", description=__doc__.split("\n")[0])
    cli.add_scene_options(p)
    p.add_argument("--mode", choices=("exact", "sphere", "box"), default="exact",
                   help="triangles after bounding-volume culling (default), or the bounding volumes only")
    p.add_argument("--pixel", nargs=2, type=cli.finite_float, action=Query, dest="queries", metavar=("X", "Y"))
    p.add_argument("--ray", nargs=6, type=cli.finite_float, action=Query, dest="queries",
                   metavar=("OX", "OY", "OZ", "DX", "DY", "DZ"))
    p.add_argument("--pixels-file", action=Query, dest="queries", metavar="F")
    p.add_argument("--pick-map", metavar="OUT.npz",
                   help="one ray through every pixel centre of the camera image: object, polygon, depth per pixel")
    p.add_argument("--timing", action="store_true", help="a last JSON line with times measured in this process")
    p.set_defaults(queries=[])
    return p


class Query(argparse.Action):
    """Keeps --pixel, --ray and --pixels-file in the order given: the output follows it."""

    def __call__(self, parser, namespace, values, option_string=None):
        kind = option_string.lstrip("-")
        if kind == "pixels-file":
            namespace.queries = namespace.queries + [("pixel", p) for p in read_pixels_file(values)]
        else:
            namespace.queries = namespace.queries + [(kind, tuple(values))]


MAX_PIXELS_FILE = 64 * 2 ** 20  # bytes: a pixels file larger than this is refused before it is read


class FilePixel(tuple):
    """A pixel (x, y) read from a --pixels-file, with ``where`` it was read ("F:N"), for an error
    about it to name."""

    where = ""


def read_pixels_file(path):
    """The pixels of a --pixels-file: one "X Y" per line ("X, Y" too), blank lines and ``#``
    comments skipped; UTF-8 (a byte-order mark is fine) or UTF-16 with its mark."""
    text = cli.read_text_file(path, "pixels file", MAX_PIXELS_FILE)
    pixels = []
    # lines end as a text file's do (LF, CRLF or CR), not at str.splitlines' form feeds and U+2028s
    for number, line in enumerate(re.split(r"\r\n|\r|\n", text), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = line.replace(",", " ").split()
        try:
            x, y = (cli.finite_float(v) for v in fields) if len(fields) == 2 else (None, None)
        except Exception:
            x = None
        if x is None:
            raise cli.UsageError(f"{path}:{number}: expected two finite numbers 'X Y', got {line.strip()[:80]!r}")
        pixel = FilePixel((x, y))
        pixel.where = f"{path}:{number}"
        pixels.append(pixel)
    return pixels


def hit_json(hit, passed, query):
    if hit is None:
        return {**query, "hit": False, "object": None, "instance": None, "polygon": None, "triangle": None,
                "location": None, "normal": None, "distance": None, "barycentric": None, "bounds_passed": passed}
    return {**query, "hit": True, "object": hit.name, "instance": hit.instance_name, "polygon": hit.polygon,
            "triangle": hit.triangle, "location": cli.floats(hit.location), "normal": cli.floats(hit.normal),
            "distance": hit.distance, "barycentric": cli.floats(hit.barycentric) if hit.barycentric else None,
            "bounds_passed": passed}


#: A ray's coordinates must stay within this, so that their squares (a ray's a = d·d, the
#: distances of the volume tests) stay finite in float64: (1e150)² · 3 < 1.8e308.
MAX_COORDINATE = 1e150


def query_rays(queries, view, rays):
    """Every query's world ray (origin, direction), computed before the first answer: a pixel by
    the lecture's steps 1 and 2, a --ray as given (its direction scaled to unit length: only its
    direction counts).  UsageError for a ray that does not fit in floating point."""
    import numpy as np
    out = []
    for kind, q in queries:
        with np.errstate(over="ignore", invalid="ignore"):
            if kind == "pixel":
                origin, direction = rays.screen_ray(q[0], q[1], view)
            else:
                origin, direction = np.array(q[:3]), np.array(q[3:])
                direction = direction / np.abs(direction).max()
                direction = direction / np.linalg.norm(direction)
        ok = all(np.isfinite(v).all() and np.abs(v).max() <= MAX_COORDINATE for v in (origin, direction))
        if not ok:
            if kind == "pixel":
                given = f"{q.where}: pixel" if isinstance(q, FilePixel) else "--pixel"
                where = f"{given} {q[0]:g} {q[1]:g}: too far outside the {view.width:g} × {view.height:g} image"
            else:
                where = f"--ray {' '.join(f'{x:g}' for x in q)}: too far out"
            raise cli.UsageError(f"{where}: its ray's coordinates pass ±{MAX_COORDINATE:g}")
        out.append((origin, direction))
    return out


def set_up(args, queries, pick_map):
    """Load the scene, make the camera's view, check the pick map's size and compute every
    query's ray: (scene, view or None, rays, seconds the load took).  UsageError for anything
    wrong, before the first answer."""
    import bpy
    cli.load_pickball()
    importing = cli.ImportAlongside(["numpy", "pickball.addon.batch"])  # (pure modules, while the file loads)
    started = time.perf_counter()
    try:
        scene = cli.load_scene(bpy, args.blend)
    finally:
        importing.join()
    load_s = time.perf_counter() - started
    from pickball.addon import batch, rays
    from pickball.addon.blender import views
    view = None
    if any(kind == "pixel" for kind, _ in queries) or pick_map:
        camera = cli.find_camera(bpy, scene, args.camera)
        w, h = cli.image_size(args.resolution, scene)
        try:
            view = views.view_from_camera(scene, camera, w, h)
        except ValueError as exc:
            raise cli.UsageError(str(exc)) from None
    if pick_map:
        cli.check_memory(view.width * view.height * batch.BYTES_PER_PIXEL,
                         f"a pick map of {view.width:g} × {view.height:g} pixels")
    return scene, view, query_rays(queries, view, rays), load_s


def main():
    out = cli.json_stdout()
    try:
        args = parse(cli.arguments())
        queries = args.queries
        if not queries and args.pick_map is None:
            raise cli.UsageError("nothing to pick: give --pixel X Y, --ray OX OY OZ DX DY DZ, --pixels-file F "
                                 "or --pick-map OUT.npz")
        pick_map = cli.check_output(args.pick_map, "pick map") if args.pick_map is not None else None
        for kind, q in queries:
            if kind == "ray" and not any(q[3:]):
                raise cli.UsageError("a --ray direction must not be zero")
        with cli.setup_messages():
            scene, view, world_rays, load_s = set_up(args, queries, pick_map)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    import bpy

    from pickball.addon import picking
    from pickball.addon.blender import pickables

    times = []
    started = time.perf_counter()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    items = picking.PickScene(pickables.pickables(depsgraph))
    setup = time.perf_counter() - started
    for (kind, q), (origin, direction) in zip(queries, world_rays, strict=True):
        started = time.perf_counter()
        hit, passed = picking.pick(items, origin, direction, args.mode)
        times.append(time.perf_counter() - started + (setup if not times else 0.0))
        out.write(cli.json_line(hit_json(hit, passed, {kind: list(q)})))
    if pick_map:
        times.append(write_pick_map(pick_map, items, view, args.mode, out, scene.render.threads)
                     + (setup if not times else 0.0))
    if args.timing:
        import statistics  # (only here: 4 ms of imports a run without --timing does not need)

        rest = sorted(times[1:])
        out.write(cli.json_line({"timing": {
            "load_s": load_s, "first_pick_ms": times[0] * 1e3 if times else None,
            "pick_median_ms": statistics.median(rest) * 1e3 if rest else None, "picks": len(times)}}))
    out.flush()


def write_pick_map(path, items, view, mode, out, workers=1):
    """--pick-map: every pixel centre's pick, as arrays (row 0 is the top of the image), written
    whole to ``path`` (checked before any work; exactly that name), and a progress bar on stderr;
    the tiles solved by ``workers`` threads (the scene's render threads, as Blender's renderers
    use: every core, or ``blender --threads N``, or Render Properties > Performance > Threads).
    Returns the seconds it took."""
    import numpy as np

    from pickball.addon import batch
    started = time.perf_counter()
    bar = Progress()
    try:
        obj, poly, depth, picked = batch.pick_map(items, view, bar, mode, workers)
    except MemoryError:  # (checked before any work, cli.check_memory: another process took it since)
        bar.stop()
        cli.fail(f"cannot make the pick map {path}: out of memory ({view.width:g} × {view.height:g} pixels "
                 f"need about {view.width * view.height * batch.BYTES_PER_PIXEL / 2 ** 30:.1f} GiB)", status=1)
    bar.done()

    arrays = {"object": obj, "polygon": poly, "depth": depth, "objects": np.array([i.name for i in picked]),
              "instances": np.array([i.instance_name or "" for i in picked]),
              "resolution": np.array([int(view.width), int(view.height)])}

    def write(tmp):
        # what np.savez_compressed writes (a zip of .npy members, np.load reads it), deflated at
        # level 1 instead of 6 (half the time, 4 % larger), on the render threads as the tiles
        # are (as a renderer's EXR codecs use them): 0.62 s against 0.32 s at 3840 x 2160 here
        cli.write_npz(tmp, arrays, workers)
    try:
        cli.write_atomic(path, write)
    except OSError as exc:
        cli.fail(f"cannot write the pick map {path}: {exc.strerror or exc}", status=1)
    except MemoryError:
        cli.fail(f"cannot write the pick map {path}: out of memory", status=1)
    elapsed = time.perf_counter() - started
    out.write(cli.json_line({"pick_map": str(path), "width": int(view.width), "height": int(view.height),
                             "hits": int((obj >= 0).sum()), "objects": len(picked), "seconds": elapsed}))
    return elapsed


class Progress:
    """A progress bar on stderr: objects done of all, redrawn in place."""

    def __init__(self):
        self.last = -1
        self.drawn = False

    def __call__(self, item, items, done, total):
        frac = (item + done / max(total, 1)) / max(items, 1)
        pct = int(frac * 100)
        if pct != self.last:
            self.last = pct
            bar = "#" * (pct // 4) + "." * (25 - pct // 4)
            sys.stderr.write(f"\rpick map [{bar}] {pct:3d}%  object {item + 1}/{items}")
            sys.stderr.flush()
            self.drawn = True

    def stop(self):
        """The bar's line ended where it is (before an error line)."""
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()

    def done(self):
        sys.stderr.write(f"\rpick map [{'#' * 25}] 100%\n")
        sys.stderr.flush()


if __name__ == "__main__":
    main()
