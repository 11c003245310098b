# SPDX-License-Identifier: GPL-3.0-or-later
"""A viewport's clipping region (Alt+B) against the picking ray: the part of the ray inside it.

Blender keeps a clipping region as world-space planes (a, b, c, d), ``RegionView3D.clip_planes``,
and draws, and click-selects, only what lies where a·x + b·y + c·z + d ≥ 0 for every plane; a
plane that is all zeros (Blender leaves two of its six so) keeps everything.  The region is
convex, so a ray meets it in one segment: a hit counts only inside that segment, and a surface
the region cuts away lets the ray on to what lies behind it (the back of the same object too).
"""

import numpy as np

#: Relative slack for a point on a plane (a hit on the cut face itself): the planes' and the
#: points' rounding, a few float32 ulps of Blender's planes.
TOLERANCE = 1e-6


def as_planes(planes):
    """(N, 4) float64 planes, the all-zero ones left out."""
    p = np.asarray(planes, dtype=float).reshape(-1, 4)
    return p[np.abs(p[:, :3]).max(axis=1) > 0]


def ray_segment(origin, direction, planes):
    """The ray origin + t·direction, t ≥ 0, inside every plane's kept half-space: (t_enter,
    t_exit) (t_exit may be inf), or None when the ray misses the region."""
    origin, direction = np.asarray(origin, dtype=float), np.asarray(direction, dtype=float)
    t_enter, t_exit = 0.0, np.inf
    for plane in as_planes(planes):
        n, d = plane[:3], plane[3]
        side = float(n @ origin + d)   # ≥ 0: the origin is on the kept side
        rate = float(n @ direction)    # how fast the ray moves to the kept side
        if rate == 0.0:
            if side < 0.0:
                return None
            continue
        t = -side / rate
        if rate > 0.0:
            t_enter = max(t_enter, t)
        else:
            t_exit = min(t_exit, t)
    return (t_enter, t_exit) if t_enter <= t_exit else None


def inside(points, planes, tolerance=TOLERANCE):
    """Whether each point (…, 3) lies in the region (within ``tolerance`` of its size)."""
    points = np.asarray(points, dtype=float)
    planes = as_planes(planes)
    if not len(planes):
        return np.ones(points.shape[:-1], dtype=bool)
    n, d = planes[:, :3], planes[:, 3]
    side = points @ n.T + d
    scale = np.linalg.norm(n, axis=1) * (np.linalg.norm(points, axis=-1)[..., None] + 1.0) + np.abs(d)
    return (side >= -tolerance * scale).all(axis=-1)
