# SPDX-License-Identifier: GPL-3.0-or-later
"""The shapes the lecture draws about one pick and one drag, as plain numpy points: an object's
bounding sphere and box as the ray meets them (in the object's space, so an ellipsoid and a
slanted box in the world), the near plane, the hit triangle split into its barycentric parts,
the arcball's rim and the arc dragged on it, the rotation axis.

Each function returns points and nothing else: world space (..., 3) unless it says otherwise,
for whoever draws them to project (the demo's figures with ``rays.project_to_screen``; the
viewport with its own view).  Matrices are Blender's, 4 × 4 for column vectors.
"""

import math

import numpy as np

from .. import arcball, rays

#: The box's 12 edges, as pairs of its corners; corner k takes max on axis a where bit a of k is set.
BOX_EDGES = ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7))


def sphere_outline(matrix_world, centre, radius, eye, samples=160):
    """The outline of an object's bounding sphere (``centre``, ``radius``: object space) seen from
    the world point ``eye``: (samples, 3) world points, a closed loop (the last is the first), or
    None when the eye is inside the sphere.  It is the circle where the rays from the eye touch
    the sphere, found in object space and taken to the world: an affine map keeps tangency, so it
    is the outline of the ellipsoid the sphere becomes under ``matrix_world``."""
    inv = rays.inverse_world(matrix_world)
    if inv is None:
        return None
    c = np.asarray(centre, dtype=float)
    to_eye = rays.transform_points(inv, eye) - c
    dist = float(np.linalg.norm(to_eye))
    if dist <= radius:
        return None
    n = to_eye / dist
    middle = c + n * radius * radius / dist                     # the circle's centre and radius
    rho = radius * math.sqrt(dist * dist - radius * radius) / dist
    return _circle_to_world(matrix_world, middle, rho, n, samples)


def _circle_to_world(matrix_world, centre, radius, normal, samples):
    """The object-space circle of ``radius`` about ``centre`` at right angles to the unit
    ``normal``, as (samples, 3) world points (a closed loop)."""
    e1 = np.cross(normal, [0.0, 0.0, 1.0] if abs(normal[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    t = np.linspace(0.0, 2.0 * math.pi, samples)
    circle = centre + radius * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    return rays.transform_points(np.asarray(matrix_world, dtype=float), circle)


def sphere_outline_along(matrix_world, centre, radius, towards, samples=160):
    """The outline of an object's bounding sphere seen from infinitely far along the world
    direction ``towards`` (an orthographic view: rays parallel to it): the great circle of the
    sphere in object space at right angles to the rays' object-space direction, taken to the
    world (again an affine map keeps tangency).  (samples, 3) world points, a closed loop, or None
    for an object with no inverse."""
    inv = rays.inverse_world(matrix_world)
    if inv is None:
        return None
    n = rays.transform_vectors(inv, towards)
    length = float(np.linalg.norm(n))
    if not length > 0.0:
        return None
    n = n / length
    c = np.asarray(centre, dtype=float)
    return _circle_to_world(matrix_world, c, radius, n, samples)


def box_edges(matrix_world, lo, hi, eye, towards=None):
    """The 12 edges of an object's bounding box (``lo``, ``hi``: its AABB in object space) in the
    world, and which of them the world point ``eye`` sees: (edges (12, 2, 3), seen (12,) bool),
    in ``BOX_EDGES``' order.  An edge is hidden when both faces it joins face away from the eye.
    For a view from infinitely far (orthographic) give ``towards`` instead of an eye: the world
    direction from the scene to the viewer; a face is turned to it when moving along it leaves
    the box through that face."""
    m = np.asarray(matrix_world, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    corners = np.array([[(hi if (k >> a) & 1 else lo)[a] for a in range(3)] for k in range(8)])
    inv = rays.inverse_world(m)
    if towards is not None:
        t_o = rays.transform_vectors(inv, towards) if inv is not None else np.full(3, np.nan)
        facing = {(a, s): bool(t_o[a] > 0 if s else t_o[a] < 0) for a in range(3) for s in (0, 1)}
    else:
        eye_o = rays.transform_points(inv, eye) if inv is not None else np.full(3, np.nan)
        facing = {(a, s): bool(eye_o[a] > hi[a] if s else eye_o[a] < lo[a]) for a in range(3) for s in (0, 1)}
    seen = []
    for i, j in BOX_EDGES:
        along = int(np.flatnonzero(corners[i] != corners[j])[0]) if (corners[i] != corners[j]).any() else 0
        seen.append(any(facing[a, (i >> a) & 1] for a in range(3) if a != along))
    edges = rays.transform_points(m, corners[np.array(BOX_EDGES)])
    return edges, np.array(seen)


def near_plane(view):
    """The near-plane rectangle of ``view`` (a ``rays.View``): its four corners (4, 3) in the
    world, where the rays through the screen's corners start (top-left, top-right,
    bottom-right, bottom-left as the screen shows them)."""
    w, h = view.width, view.height
    start, _ = rays.camera_ray(np.array([0.0, w, w, 0.0]), np.array([0.0, 0.0, h, h]), view)
    return rays.transform_points(rays.inverse_view(view.view_matrix), start)


def barycentric_triangles(a, b, c, p):
    """The triangle (a, b, c) split at the point p in it: (3, 3, 3), the triangles (p, b, c),
    (p, c, a) and (p, a, b), whose areas over the whole are p's barycentric weights u, v, w
    (p = ua + vb + wc).  Any space: the points come back in the space they were given in."""
    a, b, c, p = (np.asarray(x, dtype=float) for x in (a, b, c, p))
    return np.array([[p, b, c], [p, c, a], [p, a, b]])


def ball_rim(samples=240):
    """The lecture's arcball's rim: the unit ball's circle z = 0, where the screen's plane cuts
    it, as (samples, 3) points in the ball's space (the view's: x right, y up, z towards the
    eye), a closed loop (the last is the first)."""
    t = np.linspace(0.0, 2.0 * math.pi, samples)
    return np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]


def ball_arc(pairs, samples=12):
    """The arc a drag draws on the unit ball: for each pair (v_i, v_i+1) of successive ball
    points, ``samples`` points of the great circle from v_i to v_i+1 (the rotation by
    ``arcball.rotation_between``'s axis and angle), in the ball's space: (pairs × samples, 3)."""
    out = []
    for v_i, v_j in pairs:
        v_i, v_j = np.asarray(v_i, dtype=float), np.asarray(v_j, dtype=float)
        axis, angle = arcball.rotation_between(v_i, v_j)
        out += [arcball.rotate_vector(arcball.quaternion(axis, a), v_i) for a in np.linspace(0.0, angle, samples)]
    return np.array(out).reshape(-1, 3)


def ball_to_screen(v, width, height):
    """Ball points v (..., 3) on a w × h screen (x_s, y_s), y down: the lecture's ball seen as it
    is made, orthographically along z (q = (v_x, v_y)), with the 2 × 2 square stretched back over
    the screen (``arcball.normalize_to_square`` undone)."""
    v = np.asarray(v, dtype=float)
    return np.stack([(v[..., 0] + 1.0) * width / 2.0, (1.0 - v[..., 1]) * height / 2.0], axis=-1)


def axis_segment(origin, axis, forward=1.6, back=0.5):
    """A rotation axis as a segment through the object's origin: (2, 3) world points, from
    ``back`` behind the origin to ``forward`` ahead of it along the unit world ``axis``."""
    origin, axis = np.asarray(origin, dtype=float), np.asarray(axis, dtype=float)
    return np.array([origin - axis * back, origin + axis * forward])


def shoemake_to_screen(v, centre, radius):
    """Ball points v (..., 3) of Shoemake's ball on the screen (x_s, y_s), y down: seen along z,
    the unit ball scaled to the ball's circle (``centre``: screen pixels, ``radius``: pixels)."""
    v = np.asarray(v, dtype=float)
    return np.stack([centre[0] + radius * v[..., 0], centre[1] - radius * v[..., 1]], axis=-1)


def shoemake_rim(centre, radius, samples=240):
    """Shoemake's ball's rim on the screen: the circle of its centre and radius (pixels), closed."""
    return shoemake_to_screen(ball_rim(samples), centre, radius)


def hemisphere(meridians=4, parallels=(30.0, 60.0), samples=49):
    """The ball's front half (z ≥ 0: towards the eye of the view that drags) as a wire, in the
    ball's space: its rim (z = 0, where the screen's plane cuts it), the ``parallels`` (latitudes,
    degrees) and ``meridians`` half circles from the rim over the pole (0, 0, 1), evenly turned.
    A list of polylines, each (samples, 3) points on the unit sphere."""
    t = np.linspace(0.0, 2.0 * math.pi, samples)
    lines = [ball_rim(samples)]
    for lat in np.radians(parallels):
        lines.append(np.c_[math.cos(lat) * np.cos(t), math.cos(lat) * np.sin(t), np.full_like(t, math.sin(lat))])
    half = np.linspace(0.0, math.pi, samples)
    for phi in np.arange(meridians) * (math.pi / meridians):
        lines.append(np.c_[np.cos(half) * math.cos(phi), np.cos(half) * math.sin(phi), np.sin(half)])
    return lines


def ball_to_world(v, view_rotation, origin, radius):
    """Ball points v (..., 3), in the ball's space (the dragging view's: x right, y up, z towards
    its eye), on a ball of ``radius`` around the world point ``origin``: origin + radius · Rᵀ v,
    where R (``view_rotation``, world -> view, rows u, v, n) is a rotation, so Rᵀ is its inverse
    ("the inverse of a rotation is simply its transpose")."""
    v = np.asarray(v, dtype=float)
    r = np.asarray(view_rotation, dtype=float)
    return np.asarray(origin, dtype=float) + radius * (v @ r)
