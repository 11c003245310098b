# SPDX-License-Identifier: GPL-3.0-or-later
"""The arcball slides: a drag on the screen becomes a rotation of the picked object.

"The arcball is a virtual ball located behind the screen and encloses the object to rotate.
The sliding finger rotates the arcball and the same rotation applies to the object."

The ball's frame is Blender's view (camera) space: x right, y up, z toward the viewer, so the
ball's visible half has z > 0 and no convention changes on the way.  Screen points come in as the
lecture's (x, y) with y measured from the top.  Rotations are unit quaternions (w, x, y, z) in
numpy, composed as q2 ∘ q1 = "q1 then q2".

Two balls:
- ``lecture``: the slides exactly.  The w × h screen normalised to the 2 × 2 square, q projected
  orthographically onto the unit sphere, and for every pair of successive points
  "axis = v_i × v_{i+1}, angle = acos(v_i · v_{i+1})".
- ``shoemake``: Shoemake's ArcBall (Graphics Gems IV, 1994; SIGGRAPH '92 course): the ball is
  centred on the object's projected origin with the radius of its projected bounding sphere, and
  the rotation is the quaternion [v_0 · v_n, v_0 × v_n] from the drag's start to the current point:
  twice the arc's angle, independent of the path taken.
Constraints (Shoemake's constrained arcball): both points are projected onto the plane
perpendicular to the constraint axis before the rotation between them is taken, so every step
turns about that axis.
"""

import math

import numpy as np

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


# --- the lecture's ball ------------------------------------------------------------------------

#: A point this far out (in the square's units) only has a direction: beyond it a point is scaled
#: back to this distance along its own direction, so no coordinate overflows (it lands on the
#: rim either way).
FAR = 1e300


def _from_quarter(qx4, qy4):
    """q from q / 4 (computed without overflow by the callers), scaled back to ``FAR`` along its
    own direction if it lies farther out than that: a finite q for every finite screen point."""
    big = max(abs(qx4), abs(qy4))
    if big > FAR / 4.0:
        qx4, qy4 = qx4 / big * (FAR / 4.0), qy4 / big * (FAR / 4.0)
    return np.array([4.0 * qx4, 4.0 * qy4])


def normalize_to_square(x, y, w, h):
    """p -> q: "the 2D screen with dimensions w × h is normalized to the 2 × 2 square":
    x' = 2x/w − 1, y' = −2y/h + 1 (y measured from the top of the screen).

    Computed as 4 (x/2w − 1/4), the same number (scaling by 4 is exact), so that no finite screen
    point overflows (2x overflows for |x| > 9e307); a point beyond ``FAR`` keeps its direction."""
    return _from_quarter(float(x) / (2.0 * w) - 0.25, 0.25 - float(y) / (2.0 * h))


def project_to_sphere(q):
    """q -> v: "q is orthographically projected along z onto the surface of the arcball":
    v_x = q_x, v_y = q_y, v_z = √(1 − v_x² − v_y²); "if q_x² + q_y² > 1, v is normalized"
    (it lands on the rim, v_z = 0).

    |q| is ``math.hypot(q_x, q_y)``, which does not overflow where q_x² + q_y² would (past about
    1e154): a far point still lands on the rim in its own direction."""
    qx, qy = float(q[0]), float(q[1])
    r = math.hypot(qx, qy)
    if r > 1.0:
        return np.array([qx / r, qy / r, 0.0])
    return np.array([qx, qy, math.sqrt(max(0.0, (1.0 - r) * (1.0 + r)))])


def rotation_between(v_i, v_j):
    """"The rotation axis is obtained by taking the cross product of v_i and v_{i+1}"; "the
    rotation angle ... from the dot product": θ = acos(v_i · v_{i+1}) (computed with the cross
    product's length too, see below: no dot past 1 to clamp).  Returns (unit axis, θ); the axis
    is (0, 0, 0) with θ = 0 when the two points coincide, and any axis perpendicular to both when
    they are opposite (θ = π)."""
    axis = np.cross(v_i, v_j)
    length = float(np.linalg.norm(axis))
    # arccos(v_i · v_{i+1}) as atan2(|v_i × v_{i+1}|, v_i · v_{i+1}): the same angle for unit
    # vectors, and accurate where arccos is not (a step of 1e-9 rad would come out 1.5e-8)
    angle = math.atan2(length, float(np.dot(v_i, v_j)))
    if length < 1e-12:
        if angle < math.pi / 2:
            return np.zeros(3), 0.0
        return constrain(np.array([0.0, 0.0, 1.0]), np.asarray(v_i, dtype=float)), angle
    return axis / length, angle


def lecture_step(p_i, p_j, w, h):
    """One pair of successive positions p_i, p_{i+1} -> (q_i, q_j, v_i, v_j, axis, angle)."""
    q_i, q_j = normalize_to_square(*p_i, w, h), normalize_to_square(*p_j, w, h)
    v_i, v_j = project_to_sphere(q_i), project_to_sphere(q_j)
    axis, angle = rotation_between(v_i, v_j)
    return q_i, q_j, v_i, v_j, axis, angle


# --- Shoemake's ball ---------------------------------------------------------------------------

def ball_point(x, y, centre, radius):
    """A screen point (y from the top) on Shoemake's ball of ``radius`` pixels around ``centre``:
    ((x − c_x)/r, (c_y − y)/r) projected onto the unit sphere as in ``project_to_sphere``
    (computed by quarters, as ``normalize_to_square``, so that no finite point overflows)."""
    r4 = 4.0 * float(radius)
    return project_to_sphere(_from_quarter(float(x) / r4 - float(centre[0]) / r4,
                                           float(centre[1]) / r4 - float(y) / r4))


def shoemake_quaternion(v_0, v_1):
    """Shoemake's q = [v_0 · v_1, v_0 × v_1]: a rotation about v_0 × v_1 by twice the angle
    between them."""
    q = np.concatenate([[np.dot(v_0, v_1)], np.cross(v_0, v_1)])
    return q / np.linalg.norm(q)


# --- constraints -------------------------------------------------------------------------------

def constrain(v, axis):
    """Shoemake's constrained arcball: v projected onto the plane perpendicular to ``axis``
    (unit), renormalised.  When v is (nearly) the axis itself any perpendicular will do."""
    p = v - np.dot(v, axis) * axis
    n = float(np.linalg.norm(p))
    if n < 1e-9:
        p = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
        n = float(np.linalg.norm(p))
    return p / n


# --- quaternions -------------------------------------------------------------------------------

def quaternion(axis, angle):
    """The unit quaternion (w, x, y, z) of a rotation by ``angle`` about unit ``axis``."""
    s = math.sin(angle / 2.0)
    return np.array([math.cos(angle / 2.0), axis[0] * s, axis[1] * s, axis[2] * s])


def multiply(a, b):
    """Hamilton product a ∘ b: rotate by b, then by a."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def axis_angle(q):
    """(unit axis, angle in [0, π]) of a unit quaternion; axis (0, 0, 0) for the identity."""
    q = np.asarray(q, dtype=float)
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    angle = 2.0 * math.atan2(s, max(-1.0, min(1.0, float(q[0]))))
    return (q[1:] / s if s > 1e-15 else np.zeros(3)), angle


def snap(q, step):
    """The rotation q with its angle rounded to a multiple of ``step`` (radians), same axis."""
    axis, angle = axis_angle(q)
    if not axis.any():
        return IDENTITY.copy()
    return quaternion(axis, round(angle / step) * step)


def rotate_vector(q, v):
    """v turned by the unit quaternion q."""
    u = np.asarray(q[1:], dtype=float)
    w = float(q[0])
    v = np.asarray(v, dtype=float)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)
