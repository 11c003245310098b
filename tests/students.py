# SPDX-License-Identifier: GPL-3.0-or-later
"""A student's exercise file, as text, for the tests that grade one (test_exercise) and run one in
the viewport (test_exercise_viewport)."""

#: A correct solution, written from the slides (naive float64, no Pickball code).  Its pick uses
#: private copies of the steps, so a mistake put into one step below stays in that step.
SOLUTION = '''
import math

import numpy as np


def camera_ray(x_s, y_s, w, h, n, m11, m22):
    x_c = n / m11 * (2 * x_s / w - 1)
    y_c = n / m22 * (1 - 2 * y_s / h)
    start = np.array([x_c, y_c, n])
    return start, start / n


def camera_to_world(start_c, direction_c, u, v, n_axis, eye):
    m = np.array([[*u, 0.0], [*v, 0.0], [*n_axis, 0.0], [*eye, 1.0]])
    return (np.append(start_c, 1.0) @ m)[:3], (np.append(direction_c, 0.0) @ m)[:3]


def world_to_object(start_w, direction_w, world):
    inv = np.linalg.inv(world)
    return (np.append(start_w, 1.0) @ inv)[:3], (np.append(direction_w, 0.0) @ inv)[:3]


def ray_sphere(s, d, centre, radius):
    oc = s - centre
    a, b, c = d @ d, 2 * (d @ oc), oc @ oc - radius * radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    r = math.sqrt(disc)
    for t in sorted(((-b - r) / (2 * a), (-b + r) / (2 * a))):
        if t >= 0:
            return t
    return None


def ray_aabb(s, d, box_min, box_max):
    enter, leave = -math.inf, math.inf
    for k in range(3):
        if d[k] == 0:
            if not box_min[k] <= s[k] <= box_max[k]:
                return None
            continue
        t0, t1 = (box_min[k] - s[k]) / d[k], (box_max[k] - s[k]) / d[k]
        enter, leave = max(enter, min(t0, t1)), min(leave, max(t0, t1))
    if enter > leave or leave < 0:
        return None
    return max(enter, 0.0)


def det(x, y, z):  # the 3 x 3 determinant of columns x, y, z
    return float(np.dot(x, np.cross(y, z)))


def ray_triangle(s, d, a, b, c):
    A, B, S = c - a, c - b, c - s
    den = det(d, A, B)
    if abs(den) <= 1e-12 * np.linalg.norm(d) * np.linalg.norm(A) * np.linalg.norm(B):
        return None
    t, u, v = det(S, A, B) / den, det(d, S, B) / den, det(d, A, S) / den
    if t < 0 or u < 0 or v < 0 or u + v > 1:
        return None
    return t, u, v, 1 - u - v


_to_object, _sphere, _triangle = world_to_object, ray_sphere, ray_triangle


def pick(s_w, d_w, objects):
    best = None
    for k, o in enumerate(objects):
        s, d = _to_object(s_w, d_w, o["world"])
        if _sphere(s, d, o["centre"], o["radius"]) is None:
            continue
        for a, b, c in o["triangles"]:
            hit = _triangle(s, d, a, b, c)
            if hit is not None and (best is None or hit[0] < best[1]):
                best = (k, hit[0])
    return best


def ball_point(x_s, y_s, w, h):
    qx, qy = 2 * x_s / w - 1, 1 - 2 * y_s / h
    r2 = qx * qx + qy * qy
    if r2 > 1:
        r = math.sqrt(r2)
        return np.array([qx / r, qy / r, 0.0])
    return np.array([qx, qy, math.sqrt(1 - r2)])


def axis_angle(v0, v1):
    axis = np.cross(v0, v1)
    length = np.linalg.norm(axis)
    dot = min(1.0, max(-1.0, float(np.dot(v0, v1))))
    return (axis / length if length > 0 else np.zeros(3)), math.acos(dot)


def axis_to_object(axis_ball, u, v, n_axis, rotation):
    world = axis_ball[0] * u + axis_ball[1] * v - axis_ball[2] * n_axis
    a = world @ np.linalg.inv(rotation)
    return a / np.linalg.norm(a)
'''
