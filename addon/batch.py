# SPDX-License-Identifier: GPL-3.0-or-later
"""Many rays at once: one ray through every pixel centre of a view (a pick map).

The same lecture steps as ``picking`` for a single ray, and the same answer for every pixel,
bit for bit: the rays come from the same functions (steps 1–3 written out element by element,
so an image of rays rounds as one ray does), the same bounding-volume tests and the same Cramer
solve, and the nearest hit is chosen by the same rule (the smallest t, compared as
``triangles.depth_along``, then the lowest triangle index; across objects the smallest world
distance, then the first object).  In the bounding-volume modes a pixel's answer is its ray's
first point on the object's sphere or box, as the single ray's.

What is shared between rays is the culling, done per packet of rays.  Per object: its box is
projected onto the image, and only the pixels inside that rectangle go on; their rays, in the
object's space (step 3), take the object's sphere and box tests (step 4).  Then each triangle is
projected, and the rays it is tested against (step 5) are the packet of pixels whose centres lie
in its projected rectangle and, of those, whose centres lie in the projected triangle itself (its
three edge functions, with a slack far above their round-off): a ray through a pixel centre
meets a triangle only if the centre lies in the triangle's projection, so no hit is lost, and a
triangle meets a handful of rays instead of all of them.  The triangles come nearest first, and
a pixel with a hit no longer takes those wholly behind it (the back of a closed mesh is mostly
never solved).  The rays' own volume tests (step 4) are made for the rays that hit a triangle:
a ray its volumes stop has no hit, and each ray's test is its own.  (The single ray walks the
cluster hierarchy instead: ``clusters``.)  Across objects, the same rule: a small object that a
big one may hide is solved after the big one, and a pixel then takes none of its triangles wholly
behind the hit it has (nor the object at all, where every ray that may meet it has a nearer hit).
"""

import collections
import functools
import threading
from concurrent import futures
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import bounds, rays, triangles
from .picking import BIG_GEOMETRY, IEEE_SPECIALS_ARE_DATA, MODES, PickScene, distance, volume_point

#: pixels: the image is worked through in tiles of TILE × TILE (read and map of scene A, in one
#: process, against 128: at 1920 × 1080 0.849 -> 0.701 s on bpy 5.3, 0.776 -> 0.693 s on bpy 4.2;
#: 160 to 256 alike; at 640 × 360 and 3840 × 2160 no change beyond the noise)
TILE = 192
PAIRS_PER_CHUNK = 200_000  # (pixel, triangle) pairs solved at once
#: Memory a pick map holds per pixel: its answers (object, polygon, depth: 16 bytes) and, for
#: writing them, as much again; everything else is per tile (rays, pairs), bounded by TILE and
#: PAIRS_PER_CHUNK whatever the image size.
BYTES_PER_PIXEL = 32


def pixel_rays(view, tile):
    """World rays through the pixel centres of a tile (x + 0.5, y + 0.5; columns, rows from the
    top), in ``_tile_pixels``' order, the single ray's numbers (``rays.screen_ray_grid``):
    (origins, directions), each (n, 3)."""
    return tuple(np.stack(x, axis=-1) for x in pixel_ray_columns(view, tile))


def pixel_ray_columns(view, tile):
    """``pixel_rays`` as coordinate columns (``rays.screen_ray_grid_columns``)."""
    tx0, tx1, ty0, ty1 = tile
    return rays.screen_ray_grid_columns(np.arange(tx0, tx1) + 0.5, np.arange(ty0, ty1) + 0.5, view)


def _tiles(x0, x1, y0, y1):
    """The tiles of the rectangle [x0, x1) × [y0, y1): (tx0, tx1, ty0, ty1) in pixels, TILE × TILE
    from the rectangle's corner (x0, y0) on (the last of a row or column narrower), row by row.
    Tiled from its own corner, not on a grid of the image's: an object smaller than a tile is
    one tile, not up to four (a tile's work is some hundred numpy calls whatever its size).  A
    pixel's answer does not depend on the tile it is solved in."""
    for ty in range(y0, y1, TILE):
        for tx in range(x0, x1, TILE):
            yield (tx, min(x1, tx + TILE), ty, min(y1, ty + TILE))


def _tile_pixels(tile, width):
    """The flat image indices of a tile's pixels, row after row."""
    tx0, tx1, ty0, ty1 = tile
    return (np.arange(ty0, ty1)[:, None] * width + np.arange(tx0, tx1)).ravel()


def _world_corners(matrices, lo, hi):
    """The 8 corners of boxes (N, 3), each in the object space of its matrix (``matrices``
    (N, 4, 4)), in world space, as ``rays.transform_points`` computes them: (x, y, z), (N, 8) each."""
    corners = np.stack([np.where(np.array([i & 1, i & 2, i & 4], bool), hi[:, None], lo[:, None])[:, 0]
                        for i in range(8)], axis=1)  # (N, 8, 3)
    m = np.asarray(matrices, dtype=float)[:, None]  # (N, 1, 4, 4): row i of each, v_x m[i, 0] + ...
    cx, cy, cz = corners[..., 0], corners[..., 1], corners[..., 2]
    return tuple(cx * m[..., i, 0] + cy * m[..., i, 1] + cz * m[..., i, 2] + m[..., i, 3] for i in range(3))


def _box_rectangles(view, matrices, lo, hi):
    """Boxes (N, 3), each in the object space of its matrix (``matrices`` (N, 4, 4)), projected
    onto the image: pixel column and row ranges [x0, x1) × [y0, y1) of the pixel centres they
    may cover (the whole image for a box reaching behind a perspective camera).  Each box's
    numbers are those of ``rays.transform_points`` on its own corners: every object's box at once,
    in some forty numpy calls, not as many for each object."""
    wx, wy, wz = _world_corners(matrices, lo, hi)
    pv = view.projection @ view.view_matrix
    clip = np.stack([wx * pv[k, 0] + wy * pv[k, 1] + wz * pv[k, 2] + pv[k, 3] for k in range(4)], axis=-1)
    w, h = int(view.width), int(view.height)
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[..., :2] / clip[..., 3:4]
    sx = (ndc[..., 0] + 1.0) * view.width / 2.0
    sy = (1.0 - ndc[..., 1]) * view.height / 2.0
    if view.is_perspective:
        behind = (clip[..., 3] <= 1e-9 * np.abs(clip).max(axis=(1, 2))[:, None]).any(axis=1)
    else:
        behind = np.zeros(len(lo), bool)
    slack = 1.0  # a pixel of slack for the rounding of the projection
    # fmin/fmax pass over NaN corners (0/0: a corner at the eye) and say nothing when all are
    x0 = np.floor(np.fmin.reduce(sx, axis=1) - 0.5 - slack)
    x1 = np.ceil(np.fmax.reduce(sx, axis=1) - 0.5 + slack) + 1
    y0 = np.floor(np.fmin.reduce(sy, axis=1) - 0.5 - slack)
    y1 = np.ceil(np.fmax.reduce(sy, axis=1) - 0.5 + slack) + 1
    behind = behind | np.isnan(x0) | np.isnan(x1) | np.isnan(y0) | np.isnan(y1)  # unknown: may cover any pixel
    x0, x1 = np.where(behind, 0, x0), np.where(behind, w, x1)
    y0, y1 = np.where(behind, 0, y0), np.where(behind, h, y1)
    x0, x1 = np.clip(x0, 0, w).astype(np.int64), np.clip(x1, 0, w).astype(np.int64)
    y0, y1 = np.clip(y0, 0, h).astype(np.int64), np.clip(y1, 0, h).astype(np.int64)
    return x0, x1, y0, y1


def _pairs(x0, x1, y0, y1, width, leaves):
    """Every (pixel, element) with the pixel inside the element's rectangle, for the given
    elements (rows of the rectangle arrays)."""
    nx, ny = x1[leaves] - x0[leaves], y1[leaves] - y0[leaves]
    count = np.maximum(nx, 0) * np.maximum(ny, 0)
    total = int(count.sum())
    leaf = np.repeat(leaves, count)
    start = np.repeat(np.cumsum(count) - count, count)
    k = np.arange(total) - start
    nxr = np.repeat(nx, count)
    px = x0[leaf] + k % nxr
    py = y0[leaf] + k // nxr
    return py * width + px, leaf


def _object_tiles(view, item, box, occluded=None):
    """For one object, the work of each tile its box may cover (``box``: its rectangle on the
    image, ``_box_rectangles``), as functions of no arguments (independent of each other), each
    giving the pixels its triangles are hit at, their polygons and the hits' distances from the
    rays' starts, as the single ray finds them (step 3, step 4, step 5 from the start near the
    geometry), or None.  The setup shared by the tiles (the triangles' image rectangles, binned by
    tile, nearest first) is done here.

    ``occluded``: a function of flat pixel indices giving, per pixel, the distance of a hit of
    another object found already (inf: none).  A pixel then takes no triangle wholly behind that
    hit: such a triangle's hit would be farther than it, and lose to it (``_merge``), so the
    pixels the object wins are the same, with the same hits."""
    geo = item.geometry
    bx0, bx1, by0, by1 = box
    if bx1 <= bx0 or by1 <= by0:
        return []
    width = int(view.width)
    x0, x1, y0, y1, nearest, edges = _triangle_rectangles(view, item, box)
    tris = np.flatnonzero((x1 > x0) & (y1 > y0))
    # the edge test where the rectangles are big enough for it to pay (a rectangle of one pixel or
    # two costs as much to test as to solve)
    pairs = int(((x1[tris] - x0[tris]) * (y1[tris] - y0[tris])).sum())
    edges = edges() if pairs >= EDGE_TEST_FROM * len(tris) else None
    # nearest first (and so in every tile).  Only the work depends on this order, not the answer
    # (a pixel's hit is the least (depth, index) of the triangles not culled, and a culled one lies
    # wholly behind a hit): so numpy's quicker sort, which may put equal depths in any order
    # (always the same for the same input), not the stable one (32 ms against 5 for 327,680)
    tris = tris[np.argsort(nearest[tris])]
    # a pixel's view depth along its ray, z(t) = z_start + t z_rate, to compare hits with
    # triangles' nearest depths; and what rounding may move either by (far more than it does)
    forward = -np.asarray(view.view_matrix, dtype=float)[2]
    slack = 1e-9 * (np.abs(rays.transform_points(item.matrix_world, geo.sphere_centre)).max()
                    + abs(forward[3]) + abs(float(view.near))
                    + float(np.abs(item.matrix_world[:3, :3]).max()) * geo.sphere_radius)
    bins, starts = _bin_by_tile(tris, x0, x1, y0, y1, (bx0, bx1, by0, by1))
    terms = triangles.triangle_terms(geo.tri_a, geo.tri_b, geo.tri_c)  # (what no ray changes, once)
    corners = tuple(tuple(np.ascontiguousarray(x[:, k]) for k in range(3)) for x in (geo.tri_a, geo.tri_b, geo.tri_c))

    def tile_hits(tile, in_tile):
        # the tile's rays as coordinate columns (x, y, z), each (n,): the rays' numbers as the
        # single ray's functions make them on (n, 3) rows, several times quicker
        pixels = _tile_pixels(tile, width)
        origins, directions = pixel_ray_columns(view, tile)
        s = rays.transform_columns(item.inverse_world, origins)   # step 3, for the tile's rays
        d = rays.transform_columns(item.inverse_world, directions, translate=False)
        # step 5 from a start near the geometry, as clusters.nearest solves it for the single ray
        t_shift, s_near = rays.start_near_columns(s, d, geo.sphere_centre, geo.sphere_radius)  # (as ray_volumes)
        z_start = origins[0] * forward[0] + origins[1] * forward[1] + origins[2] * forward[2] + forward[3]
        z_rate = directions[0] * forward[0] + directions[1] * forward[1] + directions[2] * forward[2]
        deepest = None if occluded is None else _depths_of_hits(occluded(pixels), origins, directions,
                                                                z_start, z_rate, slack)
        found = _nearest_per_pixel(tile, in_tile, (x0, x1, y0, y1), edges, corners, terms, s_near, d, t_shift,
                                   (nearest, z_start, z_rate, slack), deepest)
        if found is None:
            return None
        local, k, t_near = found
        s_hit, d_hit = (np.stack([x[local] for x in cols], axis=-1) for cols in (s_near, d))  # (m, 3) rows
        # the object's own volumes (step 4), as PickScene.bounds_t tests them for the single ray,
        # for the rays that hit a triangle (a ray its volumes stop never reaches the triangles;
        # each ray's test is its own, so testing only these answers as testing them all)
        t_sphere, t_box = bounds.volumes_from_near(t_shift[local], s_hit, d_hit, geo.sphere_centre,
                                                   geo.sphere_radius, geo.box_min, geo.box_max)
        passed = np.isfinite(t_sphere) & np.isfinite(t_box)
        if not passed.all():
            local, k, t_near = local[passed], k[passed], t_near[passed]
            s_hit, d_hit = s_hit[passed], d_hit[passed]
        p = triangles.point_on_ray(s_hit, d_hit, t_near)  # (as clusters.nearest gives it)
        return pixels[local], geo.polygon[k], _distances(item, p, np.stack([x[local] for x in origins], axis=-1))

    jobs = []
    across = _tiles_across(bx1 - bx0)
    for tile in _tiles(bx0, bx1, by0, by1):
        tid = (tile[2] - by0) // TILE * across + (tile[0] - bx0) // TILE
        in_tile = bins[starts[tid]:starts[tid + 1]]
        if len(in_tile):
            jobs.append(functools.partial(tile_hits, tile, in_tile))
    return jobs


def _distances(item, p, origins):
    """The world distances from the rays' starts ``origins`` to hits ``p`` (object space)."""
    return distance(rays.transform_points(item.matrix_world, p), origins)


def _depths_of_hits(dd, origins, directions, z_start, z_rate, slack):
    """Per pixel of a tile, the view depth past which a triangle lies wholly behind a hit at
    world distance ``dd`` from the pixel's ray start (inf: no hit there): the hit's depth along
    the ray, z_start + (dd / |d|) z_rate, and a slack far above the rounding of either (the hit's
    own numbers came from another object's matrices: its distance's share too)."""
    length = np.sqrt(directions[0] * directions[0] + directions[1] * directions[1] + directions[2] * directions[2])
    hit = np.isfinite(dd)
    deepest = np.full(len(dd), np.inf)
    z = z_start[hit] + dd[hit] / length[hit] * z_rate[hit]
    deepest[hit] = z + (slack + 1e-9 * (np.abs(z) + np.abs(z_start[hit]) + dd[hit]))
    return deepest


def _world_boxes(matrices, lo, hi):
    """Boxes (N, 3, each in the object space of its matrix) as world boxes that hold them: the
    least and greatest of their corners' world coordinates (as ``_box_rectangles`` transforms
    them), padded far past the rounding: (lo, hi), (N, 3) each."""
    with np.errstate(invalid="ignore", over="ignore"):
        world = np.stack(_world_corners(matrices, lo, hi), axis=-1)  # (N, 8, 3)
        low, high = world.min(axis=1), world.max(axis=1)
        pad = 1e-9 * (np.abs(low) + np.abs(high)).max(axis=1, keepdims=True)
    return low - pad, high + pad


def _box_depths(view, lo, hi):
    """The least view depth of each world box (``_world_boxes``): no point of it lies nearer."""
    f = -np.asarray(view.view_matrix, dtype=float)[2]
    with np.errstate(invalid="ignore", over="ignore"):
        least = (np.where(f[:3] > 0, lo, hi) * f[:3]).sum(axis=1) + f[3]
        least -= 1e-9 * ((np.abs(lo) + np.abs(hi)) @ np.abs(f[:3]) + abs(f[3]))
    return np.where(np.isfinite(least), least, -np.inf)


def _hidden(view, box, dd, lo, hi, centre, radius):
    """Whether every pixel centre of an object's rectangle ``box`` whose ray may meet the object
    has a hit already (world distances ``dd`` from the rays' starts, the rectangle's pixels row
    by row) before the ray reaches it: then no ray through the rectangle meets the object before
    what it has, and the object is not solved.  A ray may meet the object where it meets both the
    object's world box (``lo``, ``hi``) and a world sphere that holds it (``centre``, ``radius``),
    no sooner than it enters both: the lecture's slab test and sphere quadratic (``bounds``), on
    the world rays."""
    o, d = pixel_rays(view, box)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        slab_in, slab_out = bounds.ray_aabb_slabs(o, d, lo, hi)
        enter, leave = np.fmax(slab_in.max(axis=1), 0.0), slab_out.min(axis=1)
        a, b, c, disc = bounds.ray_sphere_quadratic(o, d, centre, radius)
        q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))  # (``ray_sphere``'s stable pair)
        enter = np.fmax(enter, np.minimum(q / a, c / q))  # (where the ray enters the sphere)
        met = ~(leave < enter) & ~(disc < 0.0)  # (NaN: may meet it)
        before = dd[met] / np.sqrt(a[met]) < enter[met] * (1.0 - 1e-6)
    return bool(before.all())


def _world_sphere(item):
    """A world sphere that holds an item's bounding sphere: its centre by the world matrix, its
    radius by the matrix's largest stretch (its 2-norm), padded past the rounding."""
    m = np.asarray(item.matrix_world, dtype=float)
    geo = item.geometry
    centre = m[:3, :3] @ geo.sphere_centre + m[:3, 3]
    radius = float(np.linalg.norm(m[:3, :3], 2)) * geo.sphere_radius
    return centre, radius * (1.0 + 1e-7) + 1e-9 * float(np.abs(centre).max())


def _tiles_across(width):
    """How many tiles ``_tiles`` cuts a width of pixels into."""
    return (width - 1) // TILE + 1


def _bin_by_tile(tris, x0, x1, y0, y1, rect):
    """The triangles by the tiles their rectangles reach (the tiles ``_tiles`` cuts ``rect`` into,
    which holds the rectangles): (triangle indices grouped by tile, where each tile's group
    starts), tiles numbered row by row."""
    bx0, bx1, by0, by1 = rect
    across, rows = _tiles_across(bx1 - bx0), _tiles_across(by1 - by0)
    if across * rows == 1:  # (an object within one tile: every triangle in it, in order)
        return tris, np.array([0, len(tris)])
    tx0, tx1 = (x0[tris] - bx0) // TILE, (x1[tris] - 1 - bx0) // TILE
    ty0, ty1 = (y0[tris] - by0) // TILE, (y1[tris] - 1 - by0) // TILE
    nx, ny = tx1 - tx0 + 1, ty1 - ty0 + 1
    count = nx * ny
    tri = np.repeat(tris, count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    nxr = np.repeat(nx, count)
    tile = (np.repeat(ty0, count) + k // nxr) * across + np.repeat(tx0, count) + k % nxr
    tiles_total = across * rows
    if tiles_total <= np.iinfo(np.uint16).max:  # (numpy sorts 16-bit keys stably by radix: 3× quicker)
        tile = tile.astype(np.uint16)
    order = np.argsort(tile, kind="stable")  # (stable: nearest first in every tile too)
    starts = np.searchsorted(tile[order], np.arange(tiles_total + 1))
    return tri[order], starts


def _nearest_per_pixel(tile, tris, rects, edges, corners, terms, s_near, d, t_shift, depths, deepest=None):
    """The nearest triangle hit at each pixel of ``tile`` among triangles ``tris`` (their image
    rectangles ``rects``, their projections' ``edges`` or None), as ``triangles.nearest_hit``
    orders hits: (local pixels, triangle k, t' from the start near the geometry), or None.  ``corners``: the
    geometry's triangles' a, b, c as coordinate columns; ``terms``: their
    ``triangles.triangle_terms``.  s_near, d, t_shift: the tile's rays in the object's space, per
    local pixel (s_near and d as coordinate columns).

    ``tris`` come nearest first and are solved in chunks: ``depths`` = (each triangle's nearest
    view depth, each pixel's ray's view depth at t = 0 and its rate per t, a rounding slack).  A
    pixel that has a hit no longer takes the triangles wholly behind it (a triangle whose nearest
    point is deeper than the hit cannot be hit nearer), so the back of a closed mesh is mostly
    never solved; what the slack keeps is solved and loses.  ``deepest``: where each pixel's
    triangles start being left out (``_depths_of_hits``; default: nowhere)."""
    nearest, z_start, z_rate, slack = depths
    tx0, tx1, ty0, ty1 = tile
    tw = tx1 - tx0
    x0, x1, y0, y1 = (np.clip(r[tris], lo, hi) - lo for r, lo, hi in zip(rects, (tx0, tx0, ty0, ty0),
                                                                        (tx1, tx1, ty1, ty1), strict=True))
    n = len(t_shift)
    best_t, best_k, best_depth = np.full(n, np.inf), np.full(n, -1, dtype=np.int64), np.full(n, np.inf)
    best_near = np.zeros(n)  # t' (from the start near the geometry) of the best hit
    if deepest is None:  # per pixel: the view depth a triangle must reach to be solved
        deepest = np.full(n, np.inf)
    area = (x1 - x0) * (y1 - y0)
    total = np.cumsum(area)
    step = min(PAIRS_PER_CHUNK, max(2 * n, 4096))
    cuts = np.searchsorted(total, np.arange(step, total[-1] if len(total) else 0, step))
    for chunk in np.split(np.arange(len(tris)), cuts):
        if not len(chunk):
            continue
        pix, which = _pairs(x0, x1, y0, y1, tw, chunk)   # local pixel, index into tris
        tri = tris[which]
        keep = nearest[tri] <= deepest[pix]
        pix, tri = pix[keep], tri[keep]
        if edges is not None:
            keep = _inside_edges(tx0 + 0.5 + pix % tw, ty0 + 0.5 + pix // tw, edges, tri)
            pix, tri = pix[keep], tri[keep]
        t, u, v = triangles.ray_triangle_terms(tuple(x[pix] for x in s_near), tuple(x[pix] for x in d),
                                               terms.take(tri), -t_shift[pix])
        hit = np.isfinite(t)
        pix, tri, t, u, v = pix[hit], tri[hit], t[hit], u[hit], v[hit]
        if not len(pix):
            continue
        depth = triangles.depth_along_columns(tuple(x[pix] for x in d),
                                              *(tuple(x[tri] for x in cols) for cols in corners), u, v)
        # per pixel the smallest (depth, index), as triangles.nearest_hit orders them, merged
        # with what it had
        first = _smallest_per_pixel(n, pix, depth, tri)
        pix, tri, t, depth = pix[first], tri[first], t[first], depth[first]
        better = (depth < best_depth[pix]) | ((depth == best_depth[pix]) & (tri < best_k[pix]))
        pp = pix[better]
        best_t[pp], best_k[pp], best_near[pp] = t_shift[pp] + t[better], tri[better], t[better]
        best_depth[pp] = depth[better]
        z = z_start[pp] + best_t[pp] * z_rate[pp]
        deepest[pp] = z + (slack + 1e-9 * np.abs(z))
    found = np.flatnonzero(np.isfinite(best_t))
    if not len(found):
        return None
    return found, best_k[found], best_near[found]


def _smallest_per_pixel(n, pix, depth, tri):
    """Of (pixel, triangle) hits, the one each pixel keeps: the smallest depth, and of those the
    lowest triangle index (a mask; ``pix`` in [0, n), each (pixel, triangle) once).  Two
    per-pixel minima instead of a sort: linear in the hits."""
    least = np.full(n, np.inf)
    np.minimum.at(least, pix, depth)
    tied = np.flatnonzero(depth == least[pix])
    lowest = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(lowest, pix[tied], tri[tied])
    keep = np.zeros(len(pix), bool)
    keep[tied[tri[tied] == lowest[pix[tied]]]] = True
    return keep


def _triangle_rectangles(view, item, box=None):
    """Each triangle projected onto the image: the pixel columns and rows [x0, x1) × [y0, y1) whose
    centres its projection may contain (a ray through a pixel centre meets the triangle only if
    the centre lies in the triangle's projection), cut to ``box`` (x0, x1, y0, y1: the object's
    rectangle; default the whole image).  A triangle reaching behind the start plane of a
    perspective view gets the whole image (the box); one wholly nearer than the near plane, none.  Also
    each triangle's nearest view depth (the least of its corners') and, as a function of no
    arguments, its projection's edges (``_projected_edges``)."""
    geo = item.geometry
    # object space straight to clip space and to view depth: one 4 × 4 each, row by row on the
    # coordinate columns (the rectangles' slack and the depths' are far above its rounding)
    pvm = view.projection @ view.view_matrix @ item.matrix_world
    vm = -(view.view_matrix @ item.matrix_world)[2]
    w, h = int(view.width), int(view.height)
    # (each corner's image position written into rows of (3, T) blocks, which the edges keep: the
    # same operations, without stacking lists of rows after, 12 of the 63 ms a 327,680-triangle
    # object took; its w and depth only folded into the triangle's, one corner after another:
    # two (3, T) blocks fewer, and fresh memory can be slow to touch, 3 to 150 ms for 64 MB the
    # first time in a process on these machines)
    xs, ys = (np.empty((3, len(geo.tri_a))) for _ in range(2))
    behind = nearest = near = None
    with np.errstate(divide="ignore", invalid="ignore"):
        for c, tri in enumerate((geo.tri_a, geo.tri_b, geo.tri_c)):
            px, py, pz = (tri[:, k].astype(np.float64) for k in range(3))
            cx, cy = (px * r[0] + py * r[1] + pz * r[2] + r[3] for r in (pvm[0], pvm[1]))
            cw = px * pvm[3][0] + py * pvm[3][1] + pz * pvm[3][2] + pvm[3][3]
            np.multiply(cx / cw + 1.0, w / 2.0, out=xs[c])
            np.multiply(1.0 - cy / cw, h / 2.0, out=ys[c])
            depth = px * vm[0] + py * vm[1] + pz * vm[2] + vm[3]
            # (the least depth of the corners, as .min over them; every ray starts on the near
            # plane, forward: a triangle with every corner nearer is never hit)
            corner_near = depth < view.near * (1 - 1e-9)
            if c == 0:
                behind, nearest, near = cw <= 0, depth, corner_near
            else:
                behind |= cw <= 0
                np.minimum(nearest, depth, out=nearest)
                near &= corner_near
    eps = 1e-3  # pixels: far more than the projection's round-off
    x0 = np.ceil(xs.min(axis=0) - 0.5 - eps)
    x1 = np.floor(xs.max(axis=0) - 0.5 + eps) + 1
    y0 = np.ceil(ys.min(axis=0) - 0.5 - eps)
    y1 = np.floor(ys.max(axis=0) - 0.5 + eps) + 1
    if view.is_perspective:
        x0, x1 = np.where(behind, 0, x0), np.where(behind, w, x1)
        y0, y1 = np.where(behind, 0, y0), np.where(behind, h, y1)
    x1 = np.where(near, x0, x1)
    edges = functools.partial(_projected_edges, xs, ys, behind if view.is_perspective else None)
    # into the box, a NaN start to its start and a NaN end to its end (fmax and fmin pass over
    # NaN: what np.nan_to_num, then np.clip to the image, then to the box gave, in a tenth of the time)
    bx0, bx1, by0, by1 = (0, w, 0, h) if box is None else box
    return (np.fmin(np.fmax(x0, bx0), bx1).astype(np.int64), np.fmax(np.fmin(x1, bx1), bx0).astype(np.int64),
            np.fmin(np.fmax(y0, by0), by1).astype(np.int64), np.fmax(np.fmin(y1, by1), by0).astype(np.int64),
            nearest, edges)


#: pixel centres a triangle's rectangle holds on average from which its pairs also take the edge
#: test (scene A's icosphere at 640 × 360: 1.2, where the test costs more than it saves)
EDGE_TEST_FROM = 3

#: pixels: projected corners up to this far from the image's corner are tested edge by edge (the
#: edge functions' round-off is then some 1e-9 of a pixel, far below their slack); farther ones
#: (a triangle beside the eye) are kept for every pixel of their rectangles
EDGE_REACH = 1e7


def _projected_edges(xs, ys, behind):
    """The edges of each triangle's projection (corners xs, ys (3, T) in pixels), for
    ``_inside_edges``: per edge k (a→b, b→c, c→a) the terms (p_k, q_k, r_k) of
    F_k(x, y) = x p_k − y q_k − r_k, which is at least 0 at a pixel centre (x, y) that lies in the
    projection or within 1e-3 pixel of it (the rectangles' slack, far above the projection's
    round-off): the edge function σ E_k = σ ((x − x_i) dy − (y − y_i) dx), of one sign σ inside
    (the triangle's orientation on the image), plus that slack.  A ray through a pixel centre
    where some F_k < 0 does not meet the triangle.

    A triangle too thin for its orientation to be told beside the slack, one behind a
    perspective camera's start plane, or with corners past ``EDGE_REACH`` or not finite, gets
    terms that pass every pixel of its rectangle."""
    d = [(xs[j] - xs[i], ys[j] - ys[i], i) for i, j in ((0, 1), (1, 2), (2, 0))]
    slack = [1e-3 * (np.abs(dx) + np.abs(dy)) for dx, dy, _ in d]
    twice_area = d[0][0] * d[1][1] - d[0][1] * d[1][0]
    sign = np.where(twice_area > 0, -1.0, 1.0)  # (E_k < 0 inside a triangle turning counter-clockwise)
    with np.errstate(invalid="ignore"):
        known = ((np.abs(xs) <= EDGE_REACH) & (np.abs(ys) <= EDGE_REACH)).all(axis=0)
        known &= np.abs(twice_area) > 2.0 * (slack[0] + slack[1] + slack[2])  # (σ E_k sum to 2|area|)
    if behind is not None:
        known &= ~behind
    terms = []
    for (dx, dy, i), m in zip(d, slack, strict=True):
        p, q = sign * dy, sign * dx
        r = sign * (xs[i] * dy - ys[i] * dx) - m
        terms += [np.where(known, p, 0.0), np.where(known, q, 0.0), np.where(known, r, -np.inf)]
    return tuple(terms)


def _inside_edges(x, y, edges, tri):
    """Which pixel centres (x, y) may lie in the projections of triangles ``tri`` (one each; see
    ``_projected_edges``)."""
    inside = None
    for k in range(3):
        p, q, r = (e[tri] for e in edges[3 * k:3 * k + 3])
        fits = x * p - y * q - r >= 0.0
        inside = fits if inside is None else inside & fits
    return inside


def _volume_tiles(view, item, box, mode):
    """``_object_tiles`` in a bounding-volume mode ("sphere", "box"): per tile the pixels hit,
    -1 for their polygons and the distances to where their rays meet the volume, as the single
    ray's ``picking.item_hit`` finds them (``box``: the rectangle of the volume's box, of the
    sphere's in the sphere mode)."""
    geo = item.geometry
    bx0, bx1, by0, by1 = box
    if bx1 <= bx0 or by1 <= by0:
        return []

    def tile_hits(tile):
        pixels = _tile_pixels(tile, int(view.width))
        origins, directions = pixel_rays(view, tile)
        s = rays.transform_points(item.inverse_world, origins)   # step 3, for the tile's rays
        d = rays.transform_vectors(item.inverse_world, directions)
        t, p = volume_point(s, d, geo, mode)
        found = np.flatnonzero(np.isfinite(t))
        if not len(found):
            return None
        return pixels[found], np.full(len(found), -1, dtype=np.int32), _distances(item, p[found], origins[found])

    return [functools.partial(tile_hits, tile) for tile in _tiles(bx0, bx1, by0, by1)]


def pick_map(items, view, progress=None, mode="exact", workers=1):
    """One ray through every pixel centre of ``view``: per pixel (row by row from the top) the
    index of the item hit (−1: none), its polygon (−1) and the hit's distance from the ray's start
    (inf), as the single-ray ``picking.pick`` answers them in ``mode`` (``picking.MODES``: the
    triangles, or a bounding volume only); and the items, in index order.  The tiles are solved
    by ``workers`` threads (numpy lets go of the interpreter inside its calls); the answer is the
    same for any number."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    with np.errstate(**IEEE_SPECIALS_ARE_DATA):
        return _pick_map(PickScene.of(items), view, progress, mode, max(1, int(workers)))


#: Objects whose tiles may be under way at once, per worker: the tiles of the objects after the
#: oldest unmerged one start while it finishes, and what they hold (an object's triangles'
#: rectangles, their terms) stays bounded.
AHEAD = 2
#: Triangles from which an object is big (``picking.BIG_GEOMETRY``).  With more than one worker,
#: the objects below it are solved one after another, set-up and tiles together, on one thread of
#: their own, and the big ones tile by tile on the others: a small object's work is many short
#: numpy calls, which hold the interpreter, and two threads of them wait on each other (scene A's
#: 56 small spheres in view at 640 × 360: 103 ms on one thread, 156 ms on two; its map
#: 0.18–0.23 s, now 0.15–0.17 s).
BIG_OBJECT = BIG_GEOMETRY
#: Small objects solved and not merged yet (each holds its hits alone), beyond which the map waits.
SMALL_AHEAD = 256
#: Pixels of an object's rectangle up to which ``_hidden`` tests it whole (its rays at once); a
#: bigger one goes to its tiles, each tested pixel by pixel.
HIDDEN_TEST_PIXELS = 4 * TILE * TILE


def _in_errstate(work, *args):
    """work(*args) with IEEE specials as data (numpy's error state is each thread's own)."""
    with np.errstate(**IEEE_SPECIALS_ARE_DATA):
        return work(*args)


class _Solved:
    """A tile solved already, read as its future would be."""

    def __init__(self, found):
        self.found = found

    def result(self):
        return self.found


def _pick_map(scene, view, progress, mode, workers=1):
    # the rows whose geometry may be hit at a pixel centre: whose boxes, read or not, reach the
    # image (``PickScene.held_boxes``); the others' geometries are never read.  (Blender's data
    # read here, in this thread, the big geometries built alongside; the workers see only numpy
    # arrays.)
    reach = _box_rectangles(view, scene.table.matrices[scene.rows], *scene.held_boxes(mode))
    seen = np.flatnonzero((reach[1] > reach[0]) & (reach[3] > reach[2]))
    scene.load(seen, workers=workers)
    w, h = int(view.width), int(view.height)
    obj = np.full(w * h, -1, dtype=np.int32)
    poly = np.full(w * h, -1, dtype=np.int32)
    dist = np.full(w * h, np.inf)
    tiles = _object_tiles if mode == "exact" else functools.partial(_volume_tiles, mode=mode)
    rows = seen[~np.asarray(scene.empty, dtype=bool)[seen]].tolist()
    big = {i: len(scene.items[i].geometry.tri_a) >= BIG_OBJECT for i in rows}
    # every object's box on the image at once, read now (numpy's cost a call, not the arithmetic,
    # is the cost of one box)
    ks = np.asarray(rows, dtype=np.int64)
    boxes = _box_rectangles(view, scene.table.matrices[scene.rows[ks]], *scene.volume_boxes(ks, mode))
    box_of = dict(zip(rows, zip(*(x.tolist() for x in boxes), strict=True), strict=True))
    # a thread of its own for the small objects, beside the big ones' (small ones alone keep every
    # worker: their tiles are bigger in a big image, and there two threads are quicker than one)
    lanes = workers > 1 and any(big.values()) and not all(big.values())
    # the small objects that a big one may hide (their rectangles meet, and the small one's box
    # lies behind the big one's nearest point) are solved last, once the big ones are merged,
    # each pixel against the hit it has then (``_object_tiles``' ``occluded``): a small object
    # wholly behind is not solved at all (``_hidden``).  Scene A at 640 x 360: 21 of the 61 small
    # spheres in view are hidden behind the icosphere.  The objects are merged in any order, of
    # equal distances the first object's kept (``_merge``): the same image.
    behind, world_box = set(), {}
    if lanes and mode == "exact":
        world_lo, world_hi = _world_boxes(scene.table.matrices[scene.rows[ks]], *scene.volume_boxes(ks, mode))
        for k in np.flatnonzero(_behind_big(view, boxes, world_lo, world_hi, np.array([big[i] for i in rows]))):
            behind.add(rows[k])
            world_box[rows[k]] = (world_lo[k], world_hi[k], *_world_sphere(scene.items[rows[k]]))
    order = ([i for i in rows if big[i]] + [i for i in rows if not big[i] and i not in behind]
             + [i for i in rows if i in behind])
    big_merged = threading.Event()  # (set when the last big object is merged, and on every way out)
    big_left = [sum(big.values())]
    merging = threading.Lock()  # (the image is merged into in this thread and read in the small objects')

    def occluded(pixels):  # the distances the image has at these pixels now (they only shrink)
        with merging:
            return dist[pixels]

    def start(i):  # (in a worker) an object's set-up, then its tiles, each a task of its own
        jobs = [(pool.submit(_in_errstate, job), job) for job in tiles(view, scene.items[i], box_of[i])]
        if lanes:
            big_tiles.extend(jobs)
        return [future for future, _ in jobs]

    def solve(i):  # (in the small objects' thread) an object's set-up, then its tiles
        if i not in behind:
            return [_Solved(job()) for job in tiles(view, scene.items[i], box_of[i])]
        x0, x1, y0, y1 = box_of[i]
        if (x1 - x0) * (y1 - y0) <= HIDDEN_TEST_PIXELS and \
                _hidden(view, box_of[i], occluded(_tile_pixels(box_of[i], w)), *world_box[i]):
            return []
        return [_Solved(job()) for job in _object_tiles(view, scene.items[i], box_of[i], occluded)]

    def help_big():
        """(In the small objects' thread, its own objects done but those a big one may hide)
        the big objects' tiles no worker has started, the last first (the workers go from the
        first), until every big object is merged: both cores on them, not one idle."""
        while not big_merged.is_set():
            with stealing:
                while big_tiles:
                    future, work = big_tiles.pop()
                    if future.cancel():  # (not started: this thread's now)
                        taken = stolen[future] = futures.Future()
                        break
                else:
                    taken = None
            if taken is None:
                big_merged.wait(0.001)  # (a big object's set-up under way: its tiles to come)
                continue
            try:
                taken.set_result(_in_errstate(work))
            except BaseException as exc:  # (handed to the merge, which raises it)
                taken.set_exception(exc)

    def tile_result(job):
        try:
            return job.result()
        except futures.CancelledError:  # (taken by ``help_big``, after the merge began to wait)
            with stealing:
                taken = stolen.pop(job, None)
            if taken is None:
                raise
            return taken.result()

    def merge_oldest():  # one object's tiles, in order
        n, i, lane, started = pending.popleft()
        waiting[lane] -= 1
        jobs = started.result()
        for done, job in enumerate(jobs, 1):
            found = tile_result(job)
            if found is not None:
                with merging:
                    _merge(obj, poly, dist, i, *found)
            if progress:
                progress(n, len(order), done, len(jobs))
        if big[i]:
            big_left[0] -= 1
            if not big_left[0]:
                big_merged.set()

    pending = collections.deque()
    big_tiles = collections.deque()  # (future, work) of the big objects' tiles, as they are handed out
    stealing, stolen, helping = threading.Lock(), {}, []  # (``help_big``: the tiles it took, its task)
    waiting = {"big": 0, "small": 0}  # objects not merged yet, by lane
    limit = {"big": AHEAD * workers, "small": SMALL_AHEAD}
    pool = ThreadPoolExecutor(max_workers=workers - 1 if lanes else workers, thread_name_prefix="pickball-map")
    small = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pickball-map-small") if lanes else None
    try:
        if not big_left[0]:
            big_merged.set()
        for n, i in enumerate(order):
            lane = "small" if lanes and not big[i] else "big"
            while waiting[lane] >= limit[lane]:
                merge_oldest()
            if lane == "small" and i in behind and not helping:
                helping.append(small.submit(help_big))  # (before the objects that wait for the big ones)
            work = (small.submit(_in_errstate, solve, i) if lane == "small" else pool.submit(_in_errstate, start, i))
            pending.append((n, i, lane, work))
            waiting[lane] += 1
        if lanes and not helping:
            helping.append(small.submit(help_big))
        while pending:
            merge_oldest()
    finally:  # (an error, a signal: the tiles not yet started are not started, none left waiting)
        big_merged.set()
        for executor in (small, pool):
            if executor is not None:
                executor.shutdown(wait=True, cancel_futures=True)
    shape = (h, w)
    return obj.reshape(shape), poly.reshape(shape), dist.reshape(shape), scene.items


def _behind_big(view, boxes, world_lo, world_hi, is_big):
    """Which rows (a mask) are small ones whose rectangle on the image (``boxes``) meets a big
    row's and whose world box lies wholly behind that big row's nearest point (``_box_depths``)."""
    x0, x1, y0, y1 = (np.asarray(r) for r in boxes)
    depth = _box_depths(view, world_lo, world_hi)
    behind = np.zeros(len(is_big), dtype=bool)
    for b in np.flatnonzero(is_big).tolist():
        meets = (x0 < x1[b]) & (x1 > x0[b]) & (y0 < y1[b]) & (y1 > y0[b])
        behind |= meets & (depth > depth[b]) & ~is_big
    return behind


def _merge(obj, poly, dist, i, pixels, polygons, dd):
    """Object i's hits at ``pixels`` (their polygons, their distances ``dd``) into the image:
    where they are nearer than what the pixel has, or as near and i is the first of the two
    objects (as the single ray's ``hits_along`` orders them): the same image in any order of
    merging.  A pixel's distance never grows."""
    have = dist[pixels]
    closer = (dd < have) | ((dd == have) & (i < obj[pixels]))
    sel = pixels[closer]
    obj[sel], poly[sel], dist[sel] = i, polygons[closer], dd[closer]
