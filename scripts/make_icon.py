# SPDX-License-Identifier: GPL-3.0-or-later
"""Make the Pickball tool's toolbar icon, ``operators/icons/pickball.tool.dat``, from geometry.

    python3 scripts/make_icon.py [--out FILE.dat] [--png PREVIEW.png] [--check]

Blender's toolbar icons are triangles with a colour at each corner, in the format Blender's own
``release/datafiles/blender_icons_geom.py`` writes and ``BKE_icon_geom_from_memory`` reads (no
byte order: all bytes):

- 8 bytes of header: ``VCO`` and 0 (the format's version), the icon's size in x and y (255, 255:
  the whole byte range) and its start x, y (0, 0; unused);
- then every triangle's three corners, 2 bytes each (x, y on a 0..255 grid, y up), then every
  triangle's three corner colours, 4 bytes each (R, G, B, A).  Triangles are drawn in file order
  and must turn counterclockwise (Blender's script drops the others, as this one does after
  rounding to the grid).

The drawing, in the icon's square [-1, 1]²: the arcball (its rim and a great circle seen
obliquely: a ball, not Rotate's two arrows), an orange hit point where the ray meets it (the
overlay's hit colour), and a mouse pointer on it: pick, then turn.  Pure Python (no Blender), so
the build needs nothing new; ``--check`` says whether the file in the add-on is what this script
makes (tests run it), ``--png`` writes a preview (256 × 256).
"""

import math
import runpy
import struct
import sys
import zlib
from pathlib import Path

cli = runpy.run_path(str(Path(__file__).with_name("cli.py")))["load"]("make_icon.py")

OUT = cli.ROOT / "operators" / "icons" / "pickball.tool.dat"
GRID = 255  # bytes 0..255 cover [-1, 1]

LIGHT = (229, 229, 229, 255)  # the grey of Blender's own tool icons
MID = (179, 179, 179, 255)
HIT = (255, 140, 26, 255)     # operators/overlay.py's HIT_COLOR (1.0, 0.55, 0.1)
DARK = (38, 38, 38, 255)      # the pointer's outline

BALL = (-0.12, 0.08, 0.70)    # centre x, y and radius of the ball
RIM = 0.085                   # the rim's width
HIT_AT = (0.10, 0.12)         # the hit point on the ball


# --- shapes, as counterclockwise triangles --------------------------------------------------------

def ring(cx, cy, rx, ry, width, segments=64, start=0.0, end=2 * math.pi):
    """An elliptic band from radii (rx, ry) outwards by ``width``, from angle start to end."""
    tris = []
    for k in range(segments):
        a0 = start + (end - start) * k / segments
        a1 = start + (end - start) * (k + 1) / segments
        p = [(cx + (rx + w) * math.cos(a), cy + (ry + w) * math.sin(a)) for a in (a0, a1) for w in (0.0, width)]
        inner0, outer0, inner1, outer1 = p
        tris += [(inner0, outer0, outer1), (inner0, outer1, inner1)]
    return tris


def disc(cx, cy, r, segments=32):
    c = (cx, cy)
    pts = [(cx + r * math.cos(2 * math.pi * k / segments), cy + r * math.sin(2 * math.pi * k / segments))
           for k in range(segments + 1)]
    return [(c, pts[k], pts[k + 1]) for k in range(segments)]


def polygon(points):
    """A convex polygon (counterclockwise) as a fan."""
    return [(points[0], points[k], points[k + 1]) for k in range(1, len(points) - 1)]


def pointer(tip, scale):
    """A mouse pointer with its tip at ``tip``, pointing up-left: a head and a tail, each convex."""
    x, y = tip

    def at(u, v):
        return (x + scale * u, y - scale * v)
    head = [at(0.0, 0.0), at(0.0, 1.0), at(0.27, 0.76), at(0.72, 0.72)]
    tail = [at(0.24, 0.62), at(0.46, 1.12), at(0.62, 1.05), at(0.40, 0.56)]
    return polygon(head), polygon(tail)


def outlined(shape_tris, grow):
    """The shape's triangles pushed out from each one's centre by ``grow``: a dark outline drawn
    first, under the shape."""
    out = []
    for tri in shape_tris:
        cx = sum(p[0] for p in tri) / 3
        cy = sum(p[1] for p in tri) / 3
        out.append(tuple((px + (px - cx) * grow, py + (py - cy) * grow) for px, py in tri))
    return out


def drawing():
    """(triangle, colour) in drawing order."""
    cx, cy, r = BALL
    items = [(t, LIGHT) for t in ring(cx, cy, r - RIM, r - RIM, RIM, 72)]
    # a great circle seen obliquely: the ellipse through the ball's top and bottom
    items += [(t, MID) for t in ring(cx, cy, 0.28 * r, r - RIM, 0.055, 72)]
    items += [(t, HIT) for t in disc(*HIT_AT, 0.13)]
    head, tail = pointer((HIT_AT[0] + 0.05, HIT_AT[1] - 0.05), 0.68)
    for part in (head, tail):
        items += [(t, DARK) for t in outlined(part, 0.22)]
    for part in (head, tail):
        items += [(t, LIGHT) for t in part]
    return items


# --- the file ---------------------------------------------------------------------------------------

def to_grid(v):
    """-1..1 -> 0..255, as blender_icons_geom.py rounds (clamped to the grid)."""
    return min(max(int(round((v + 1.0) * 0.5 * GRID)), 0), GRID)


def signed_area2(a, b, c):
    """Twice the signed area, Blender's ``area_tri_signed_2x_v2``: positive counterclockwise."""
    return (a[0] - b[0]) * (b[1] - c[1]) + (a[1] - b[1]) * (c[0] - b[0])


def icon_bytes(items):
    coords, colours = [], []
    for tri, colour in items:
        g = [(to_grid(x), to_grid(y)) for x, y in tri]
        if signed_area2(*g) <= 0:  # clockwise or nothing left on the grid: Blender's script drops it
            continue
        coords.append(bytes(v for p in g for v in p))
        colours.append(bytes(colour) * 3)
    return b"VCO\x00" + bytes((GRID, GRID)) + bytes((0, 0)) + b"".join(coords) + b"".join(colours)


def read_icon(data):
    """A .dat icon back: (header (size x, size y, start x, start y), triangles as grid points,
    their corner colours)."""
    if data[:4] != b"VCO\x00" or len(data) < 8 or (len(data) - 8) % 18:
        raise ValueError("not a geometry icon (VCO, version 0)")
    n = (len(data) - 8) // 18
    body = data[8:]
    tris = [[tuple(body[6 * k + 2 * j:6 * k + 2 * j + 2]) for j in range(3)] for k in range(n)]
    colours = [[tuple(body[6 * n + 12 * k + 4 * j:6 * n + 12 * k + 4 * j + 4]) for j in range(3)] for k in range(n)]
    return tuple(data[4:8]), tris, colours


def rasterize(data, size=256, background=(40, 40, 40)):
    """The icon as size × size RGB rows (top row first), each triangle filled with its first
    corner's colour: a preview, and what the tests compare."""
    _, tris, colours = read_icon(data)
    img = [[list(background) for _ in range(size)] for _ in range(size)]
    scale = size / (GRID + 1)
    for tri, cols in zip(tris, colours, strict=True):
        pts = [(x * scale, y * scale) for x, y in tri]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        a = cols[0][3] / 255
        for py in range(max(0, int(min(ys))), min(size, int(max(ys)) + 1)):
            for px in range(max(0, int(min(xs))), min(size, int(max(xs)) + 1)):
                q = (px + 0.5, py + 0.5)
                if all(signed_area2(pts[i], pts[(i + 1) % 3], q) >= 0 for i in range(3)):  # counterclockwise
                    row = img[size - 1 - py]
                    row[px] = [round(row[px][c] * (1 - a) + cols[0][c] * a) for c in range(3)]
    return img


def png_bytes(rows):
    h, w = len(rows), len(rows[0])
    raw = b"".join(b"\x00" + bytes(v for px in row for v in px) for row in rows)

    def chunk(kind, payload):
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def parser():
    p = cli.ArgumentParser(prog="make_icon.py", description=__doc__.split("\n")[0])
    p.add_argument("--out", default=str(OUT), help=f"the icon to write (default {OUT.relative_to(cli.ROOT)})")
    p.add_argument("--png", metavar="PREVIEW.png", help="also write a 256 × 256 preview")
    p.add_argument("--check", action="store_true", help="write nothing: exit 1 if --out is not this icon")
    return p


def main(argv=None):
    """Bad options are one line and exit status 2 (``cli.fail``), a write that fails one line and
    exit status 1, the file as it was."""
    try:
        args = parser().parse_args(cli.arguments(argv))
        data = icon_bytes(drawing())
        if args.check:
            try:
                same = Path(args.out).is_file() and Path(args.out).read_bytes() == data
            except OSError as exc:
                raise cli.UsageError(f"cannot read {args.out}: {exc.strerror or exc}") from None
            print(f"{args.out}: {'up to date' if same else 'differs from what make_icon.py makes'}")
            return 0 if same else 1
        out = cli.check_output(args.out, "icon")
        png = cli.check_output(args.png, "preview") if args.png is not None else None
    except cli.UsageError as exc:
        cli.fail(exc)
    for path, make in ((out, lambda: data), (png, lambda: png_bytes(rasterize(data)))):
        if path is None:
            continue
        try:
            cli.write_atomic(path, lambda tmp, make=make: Path(tmp).write_bytes(make()))
        except OSError as exc:
            cli.fail(f"cannot write {path}: {exc.strerror or exc}", status=1)
    print(f"{out}: {(len(data) - 8) // 18} triangles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
