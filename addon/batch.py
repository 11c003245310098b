# SPDX-License-Identifier: GPL-3.0-or-later
"""Many rays at once: one ray through every pixel centre of a view (a pick map).

The same lecture steps as ``picking`` for a single ray, and the same answer for every pixel,
bit for bit: the rays come from the same functions (steps 1–3 written out element by element,
so an image of rays rounds as one ray does), the same bounding-volume tests and the same Cramer
solve, and the nearest hit is chosen by the same rule (smallest t, then the lowest triangle
index; across objects the smallest world distance, then the first object).

What is shared between rays is the culling, done per packet: for each object, the leaf clusters'
boxes are projected onto the image, and the pixels inside a cluster's projected rectangle are the
packet that cluster is tested against (a ray that meets a box passes through the box's projection,
so no hit is lost).  Each (pixel, cluster) pair then takes the single ray's slab and sphere tests,
and each pixel visits its clusters front to back, in rounds, until no cluster left can hold a
closer hit.
"""

import numpy as np

from . import bounds, clusters, rays, triangles
from .picking import PickScene, barycentric_point, distance

PAIRS_PER_CHUNK = 2_000_000  # (pixel, cluster) pairs held at once


def pixel_rays(view):
    """World rays through every pixel centre, row by row from the top: (origins, directions),
    each (h·w, 3), and the pixel (x_s, y_s) of each."""
    w, h = int(view.width), int(view.height)
    ys, xs = np.mgrid[0:h, 0:w]
    x_s, y_s = xs.ravel() + 0.5, ys.ravel() + 0.5
    origin, direction = rays.screen_ray(x_s, y_s, view)
    return origin, direction, x_s, y_s


def _leaf_rectangles(view, item):
    """Each leaf cluster's box projected onto the image: pixel column and row ranges
    [x0, x1) × [y0, y1) of the pixel centres it may cover (the whole image for a box reaching
    behind a perspective camera)."""
    leaves = item.geometry.clusters
    lo, hi = leaves.lows[-1].astype(np.float64), leaves.highs[-1].astype(np.float64)
    corners = np.stack([np.where(np.array([i & 1, i & 2, i & 4], bool), hi, lo) for i in range(8)], axis=1)
    world = rays.transform_points(item.matrix_world, corners)  # (C, 8, 3)
    clip = np.concatenate([world, np.ones(world.shape[:-1] + (1,))], axis=-1) @ (view.projection @ view.view_matrix).T
    w, h = int(view.width), int(view.height)
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[..., :2] / clip[..., 3:4]
    sx = (ndc[..., 0] + 1.0) * view.width / 2.0
    sy = (1.0 - ndc[..., 1]) * view.height / 2.0
    behind = (clip[..., 3] <= 1e-9 * np.abs(clip).max()).any(axis=1) if view.is_perspective else np.zeros(len(lo), bool)
    slack = 1.0  # a pixel of slack for the rounding of the projection
    x0 = np.floor(np.nanmin(sx, axis=1) - 0.5 - slack)
    x1 = np.ceil(np.nanmax(sx, axis=1) - 0.5 + slack) + 1
    y0 = np.floor(np.nanmin(sy, axis=1) - 0.5 - slack)
    y1 = np.ceil(np.nanmax(sy, axis=1) - 0.5 + slack) + 1
    x0, x1 = np.where(behind, 0, x0), np.where(behind, w, x1)
    y0, y1 = np.where(behind, 0, y0), np.where(behind, h, y1)
    x0, x1 = np.clip(x0, 0, w).astype(np.int64), np.clip(x1, 0, w).astype(np.int64)
    y0, y1 = np.clip(y0, 0, h).astype(np.int64), np.clip(y1, 0, h).astype(np.int64)
    return x0, x1, y0, y1


def _pairs(x0, x1, y0, y1, width, leaves):
    """Every (pixel, leaf) with the pixel inside the leaf's rectangle, for the given leaves."""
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


def _object_hits(view, item, origins, directions, progress=None):
    """For one object: per pixel the nearest (t, sorted triangle index, u, v); t = inf: no hit."""
    geo = item.geometry
    n_pix = len(origins)
    best_t = np.full(n_pix, np.inf)
    best_k = np.full(n_pix, -1, dtype=np.int64)
    best_u = np.zeros(n_pix)
    best_v = np.zeros(n_pix)
    s_all = rays.transform_points(item.inverse_world, origins)
    d_all = rays.transform_vectors(item.inverse_world, directions)
    # the object's own volumes first (step 4), for every ray
    ok = np.isfinite(bounds.ray_sphere(s_all, d_all, geo.sphere_centre, geo.sphere_radius)) & \
        np.isfinite(bounds.ray_aabb(s_all, d_all, geo.box_min, geo.box_max))
    if not ok.any():
        return best_t, best_k, best_u, best_v
    x0, x1, y0, y1 = _leaf_rectangles(view, item)
    width = int(view.width)
    n_leaves = len(x0)
    area = np.maximum(x1 - x0, 0) * np.maximum(y1 - y0, 0)
    leaves_all = np.flatnonzero(area > 0)
    # chunks of leaves, so that about PAIRS_PER_CHUNK pairs at most are held at once
    total = np.cumsum(area[leaves_all])
    cuts = np.searchsorted(total, np.arange(PAIRS_PER_CHUNK, total[-1] if len(total) else 0, PAIRS_PER_CHUNK))
    tree = geo.clusters
    for chunk in np.split(leaves_all, cuts):
        if not len(chunk):
            continue
        pix, leaf = _pairs(x0, x1, y0, y1, width, chunk)
        keep = ok[pix]
        pix, leaf = pix[keep], leaf[keep]
        s, d = s_all[pix], d_all[pix]
        with np.errstate(divide="ignore"):
            inv_d = 1.0 / d
        with np.errstate(invalid="ignore"):
            t0 = (tree.lows[-1][leaf] - s) * inv_d
            t1 = (tree.highs[-1][leaf] - s) * inv_d
        t0 = np.where(np.isnan(t0), -np.inf, t0)
        t1 = np.where(np.isnan(t1), np.inf, t1)
        t_in, t_out = np.minimum(t0, t1).max(-1), np.maximum(t0, t1).min(-1)
        keep = (t_in <= t_out) & (t_out > 0.0)
        # the leaves' spheres, exactly as clusters.leaf_candidates tests them
        oc = s[keep] - tree.centres[leaf[keep]]
        dk = d[keep]
        a = triangles.dot3(dk, dk)
        b = 2.0 * triangles.dot3(oc, dk)
        cc = (oc * oc).sum(-1) - tree.radii[leaf[keep]].astype(np.float64) ** 2
        disc = b * b - 4.0 * a * cc
        sphere = (disc >= 0.0) & ((-b + np.sqrt(np.maximum(disc, 0.0))) > 0.0)
        pix, leaf, entry = pix[keep][sphere], leaf[keep][sphere], np.maximum(t_in[keep][sphere], 0.0)
        # front to back: each pixel's clusters by entry distance (ties: lower leaf first)
        order = np.lexsort((leaf, entry, pix))
        pix, leaf, entry = pix[order], leaf[order], entry[order]
        rank = np.arange(len(pix)) - np.searchsorted(pix, pix)
        rnd = 0
        while True:
            sel = np.flatnonzero((rank == rnd) & (entry <= best_t[pix]))
            if not len(sel):
                break
            _test_leaves(geo, pix[sel], leaf[sel], s_all, d_all, best_t, best_k, best_u, best_v)
            rnd += 1
        if progress:
            progress(len(chunk), n_leaves)
    return best_t, best_k, best_u, best_v


def _test_leaves(geo, pix, leaf, s_all, d_all, best_t, best_k, best_u, best_v):
    """The Cramer solve for each (pixel, leaf): its LEAF triangles; keep each pixel's best."""
    n = len(geo.tri_a)
    idx = (leaf[:, None] * clusters.LEAF + np.arange(clusters.LEAF)).ravel()
    pp = np.repeat(pix, clusters.LEAF)
    valid = idx < n
    idx, pp = idx[valid], pp[valid]
    t, u, v = triangles.ray_triangles(s_all[pp], d_all[pp], geo.tri_a[idx], geo.tri_b[idx], geo.tri_c[idx])
    hit = np.isfinite(t)
    if not hit.any():
        return
    idx, pp, t, u, v = idx[hit], pp[hit], t[hit], u[hit], v[hit]
    # per pixel the smallest (t, index), merged with what it had
    order = np.lexsort((idx, t, pp))
    idx, pp, t, u, v = idx[order], pp[order], t[order], u[order], v[order]
    first = np.r_[True, pp[1:] != pp[:-1]]
    idx, pp, t, u, v = idx[first], pp[first], t[first], u[first], v[first]
    better = (t < best_t[pp]) | ((t == best_t[pp]) & (idx < best_k[pp]))
    pp, idx, t, u, v = pp[better], idx[better], t[better], u[better], v[better]
    best_t[pp], best_k[pp], best_u[pp], best_v[pp] = t, idx, u, v


def pick_map(items, view, progress=None):
    """One ray through every pixel centre of ``view``: per pixel (row by row from the top) the
    index of the item hit (−1: none), its polygon (−1) and the hit's distance from the ray's start
    (inf), as the single-ray ``picking.pick`` answers them; and the items, in index order."""
    scene = PickScene.of(items)
    scene.load()
    origins, directions, _, _ = pixel_rays(view)
    n = len(origins)
    obj = np.full(n, -1, dtype=np.int32)
    poly = np.full(n, -1, dtype=np.int32)
    dist = np.full(n, np.inf)
    for i, item in enumerate(scene.items):
        if scene.empty[i]:
            continue
        t, k, u, v = _object_hits(view, item, origins, directions,
                                  (lambda done, total, i=i: progress(i, len(scene.items), done, total))
                                  if progress else None)
        hit = np.flatnonzero(np.isfinite(t))
        if not len(hit):
            continue
        geo = item.geometry
        kk = k[hit]
        p = barycentric_point(geo.tri_a[kk].astype(np.float64), geo.tri_b[kk].astype(np.float64),
                              geo.tri_c[kk].astype(np.float64), u[hit], v[hit])
        dd = distance(rays.transform_points(item.matrix_world, p), origins[hit])
        closer = dd < dist[hit]
        sel = hit[closer]
        obj[sel], poly[sel], dist[sel] = i, geo.polygon[kk[closer]], dd[closer]
    shape = (int(view.height), int(view.width))
    return obj.reshape(shape), poly.reshape(shape), dist.reshape(shape), scene.items
