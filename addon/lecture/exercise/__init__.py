# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture as exercises: the students write each step, this grades it (numpy and the standard
library only, never bpy; the student's code never runs here, only its answers come in as data).

==============  ===========================================================================
contracts       the ten functions a student writes: names, arguments, the slide's formula
                (errata applied); ``template()`` is the text of ``pickball_exercise.py``
reference       each step in the slides' conventions, by Pickball's own functions
cases           seeded random cases and the hard ones, each with every answer accepted
                (the reference's, and its answers a relative 1e-9 either side of a boundary)
answers         what a step returned, as plain data, checked for its shape and for NaN
mistakes        the known mistakes, as wrong variants of the reference, and their hints
grading         one step's cases and answers -> pass or fail, the first failing case, hints;
                the text report and Gradescope's results.json
viewport        ``load_student`` and ``call_step``: a student module's step, or why not (and
                Pickball's answer in its place)
==============  ===========================================================================

(One package, one module: ``tests/test_layout.py`` lists the folders it knows, and this one's
parts are the sections below.)

Conventions are the slides', as the exercise file states them: row vectors (p' = p M), camera
space looking down +z with the near plane at z = n, screen y down, numpy float64 arrays in and
out.  u, v, n_axis are the camera's right, up and forward (into the screen) unit vectors in world
space (the rows of the slides' R), eye its position.

Blender's own answers (``Scene.ray_cast``, ``intersect_ray_tri``, ``view3d_utils``, the camera's
matrices, ``Matrix.inverted``) are made on Blender's side (``addon/blender/exercise_cases``) and
handed in here as numbers (``blender_case``).
"""

import importlib.util
import json
import math
import os
import sys
import traceback
import types
from dataclasses import dataclass, field

import numpy as np

from ... import arcball, bounds, conventions, picking, rays, triangles
from ...geometry import Geometry

#: The exercise file's name (``scripts/exercise.py new DIR`` writes DIR/FILE_NAME).
FILE_NAME = "pickball_exercise.py"

#: How far apart two answers may be: RTOL times (the expected answer's size + the case's scale).
RTOL = 1e-6
#: Blender computes in float32: its answers are compared to this relative tolerance.
BLENDER_RTOL = 1e-4
#: A boundary is this close (relative): within it either answer is accepted.
BOUNDARY = 1e-9
#: Points for each step (ten steps: 100).
POINTS = 10.0


# =================================================================================================
# contracts
# =================================================================================================

@dataclass(frozen=True)
class Contract:
    name: str
    params: tuple
    doc: str

    @property
    def signature(self):
        return f"{self.name}({', '.join(self.params)})"


CONTRACTS = (
    Contract("camera_ray", ("x_s", "y_s", "w", "h", "n", "m11", "m22"), """\
Step 1, "Ray in the camera-space": the picking ray through the screen point (x_s, y_s).

The screen is w x h pixels, its origin top-left, y pointing down.  The camera looks down +z, its
near plane is z = n, and m11 = cot(fovy/2)/aspect, m22 = cot(fovy/2) are the projection's.
Inverting the viewport matrix (w/2 (x_c m11/n + 1), -h/2 (y_c m22/n - 1)) = (x_s, y_s) gives

    x_c = n/m11 (2 x_s/w - 1)
    y_c = n/m22 (1 - 2 y_s/h)        (the slide prints "2Y_s/w 1": it is h, and 1 - 2y_s/h)

Returns (start, direction): the start (x_c, y_c, n) on the near plane and the direction
"obtained by connecting the origin and the start point", divided by n:
(x_c/n, y_c/n, 1) = (1/m11 (2x_s/w - 1), 1/m22 (1 - 2y_s/h), 1).  Two float64 arrays of 3.
"""),
    Contract("camera_to_world", ("start_c", "direction_c", "u", "v", "n_axis", "eye"), """\
Step 2, "World-space Ray": camera space -> world space by M_view^-1 = R^-1 T^-1.

M_view = TR (T translates by -EYE, R turns the camera's axes u, v, n onto x, y, z), so its inverse is
R^-1 T^-1 with R^-1 = R^T ("the inverse of a rotation is simply its transpose") and T^-1 a
translation by +EYE.  In row-vector form (p' = p M):

                       | u_x    u_y    u_z    0 |
    M_view^-1 =        | v_x    v_y    v_z    0 |      (the slide prints this product wrongly:
                       | n_x    n_y    n_z    0 |       the rows are the axes, EYE goes below)
                       | EYE_x  EYE_y  EYE_z  1 |

A point (x, y, z, 1) M_view^-1 = EYE + x u + y v + z n_axis; a vector (x, y, z, 0) M_view^-1 =
x u + y v + z n_axis (no EYE).  u, v, n_axis: the camera's right, up and forward (into the screen)
unit vectors in world space; eye its position.  Returns (start_w, direction_w).
"""),
    Contract("world_to_object", ("start_w", "direction_w", "world"), """\
Step 3, "Object-space Ray": world space -> one object's space by M_world^-1.

world is the object's 4 x 4 world matrix in row-vector form: p_world = p_object world
(its last row holds the translation).  A point is (x, y, z, 1) world^-1, a direction
(x, y, z, 0) world^-1.  The direction is NOT renormalised, so t means the same point in every
space: s_w + t d_w = (s_o + t d_o) world.  Returns (start_o, direction_o).
"""),
    Contract("ray_sphere", ("s", "d", "centre", "radius"), """\
Step 4, "Ray-BV Intersection": the ray s + t d against the bounding sphere.

x(t) = s_x + t d_x, y(t) = s_y + t d_y, z(t) = s_z + t d_z put into
(x - C_x)^2 + (y - C_y)^2 + (z - C_z)^2 = r^2 gives a t^2 + b t + c = 0 with

    a = d.d,   b = 2 d.(s - C),   c = (s - C).(s - C) - r^2,
    t = (-b +- sqrt(b^2 - 4ac)) / 2a

and three cases by the discriminant b^2 - 4ac: < 0 no hit, = 0 it touches, > 0 two roots.
Returns the smallest t >= 0 on the sphere (a ray starting inside hits it where it leaves), or
None.  d need not be a unit vector.
"""),
    Contract("ray_aabb", ("s", "d", "box_min", "box_max"), """\
Step 4, "Ray-BV Intersection": the ray s + t d against the axis-aligned bounding box.

For each axis k the slab box_min_k <= s_k + t d_k <= box_max_k holds for t between
(box_min_k - s_k)/d_k and (box_max_k - s_k)/d_k; the box is where all three slabs hold: t from
the largest entry to the smallest exit.  A ray parallel to a slab (d_k = 0) is in it for every t
or for none.  Returns the smallest t >= 0 in the box (0 when s is inside it), or None.
"""),
    Contract("ray_triangle", ("s", "d", "a", "b", "c"), """\
Step 5, "Intersection test with barycentric coordinates": the ray s + t d against <a, b, c>.

s + t d = u a + v b + w c with w = 1 - u - v rearranges to t d + u (c - a) + v (c - b) = c - s,
t d + u A + v B = S with A = c - a, B = c - b, S = c - s.  By Cramer's rule (every denominator is
the one 3 x 3 determinant |d A B|: the slide prints a row twice)

    t = |S A B| / |d A B|,   u = |d S B| / |d A B|,   v = |d A S| / |d A B|

(columns d, A, B, S).  "In order for the intersection point to be confined to the triangle":
u >= 0, v >= 0, u + v <= 1, and it must lie on the ray: t >= 0.  No unique solution (|d A B| = 0:
the ray parallel to the triangle, or a degenerate triangle) is no hit.
Returns (t, u, v, w) with u the weight of a, v of b, w of c (p = u a + v b + w c), or None.
"""),
    Contract("pick", ("s_w", "d_w", "objects"), """\
Steps 3 to 5 over a scene: the object the world ray s_w + t d_w hits first.

objects is a list of dicts, one per object:
    "world"      its 4 x 4 world matrix, row-vector form (p_world = p_object world)
    "triangles"  (k, 3, 3): k triangles of 3 vertices, object space
    "centre", "radius"      its bounding sphere, object space
    "box_min", "box_max"    its AABB, object space
Take the ray into each object's space (world_to_object), cull by the bounding volumes, test the
triangles, and "choose the point with the smallest positive t": across objects too, which works
because t is the same in every space (never renormalise the direction).
Returns (index, t) of the nearest hit (index into objects, t along d_w as given), or None.
"""),
    Contract("ball_point", ("x_s", "y_s", "w", "h"), """\
"Arcball": a screen point (x_s, y_s) (origin top-left, y down, w x h pixels) on the ball.

"The 2D screen with dimensions w x h is normalized to the 2 x 2 square":
    q_x = 2 x_s/w - 1,   q_y = -2 y_s/h + 1
"then, q is orthographically projected along z onto the surface of the arcball":
    v = (q_x, q_y, +sqrt(1 - q_x^2 - q_y^2)),
and "if q_x^2 + q_y^2 > 1, v is normalized": v = (q_x, q_y, 0) / |(q_x, q_y)|.
The ball's frame: x right, y up, z toward the viewer.  Returns v, a unit vector (3 floats).
"""),
    Contract("axis_angle", ("v0", "v1"), """\
"Arcball": the rotation taking the ball point v0 to v1 (unit vectors).

"The rotation axis is obtained by taking the cross product of v_i and v_{i+1}" (normalised:
|v0 x v1| = sin theta), "the rotation angle ... from the dot product":
    v0 . v1 = |v0| |v1| cos theta = cos theta  ->  theta = arccos(v0 . v1)
Round-off can put v0 . v1 just past 1 (or -1).
Returns (axis, angle): the unit axis (a zero vector when v0 and v1 are parallel) and the angle
in radians.
"""),
    Contract("axis_to_object", ("axis_ball", "u", "v", "n_axis", "rotation"), """\
"Object-space Rotation Axis": the ball's axis into the object's space.

The ball's frame is x right, y up, z toward the viewer (what v_z = +sqrt(...) assumes: with the
camera looking down +z the viewer is at -z, correction 7).  So in the world the axis is

    a_x u + a_y v - a_z n_axis

(u, v, n_axis the camera's right, up and forward unit vectors), and it goes into the object by
the inverse of rotation, the object's 3 x 3 rotation in row-vector form
(p_world = p_object rotation): a_object = a_world rotation^-1 (= rotation^T for a rotation).
Returns the unit axis in the object's space: turning the object by +angle about it
(counterclockwise, looking down the axis) turns it as the drag does.
"""),
)

STEPS = tuple(c.name for c in CONTRACTS)
CONTRACT = {c.name: c for c in CONTRACTS}
#: The checks made of several steps at once: the whole pipeline through a real camera, against
#: Blender's ``Scene.ray_cast``.  Graded, not scored (its steps are scored one by one).
PIPELINE = "pick"  # its test's name begins with the function whose answer it checks
PIPELINE_TEST = "pick (the whole pipeline: your camera_ray, camera_to_world and pick) against Scene.ray_cast"

TEMPLATE_HEAD = '''\
"""Object picking and the arcball, step by step: the exercise.

Write each function below as its docstring says, in the slides' conventions:
- row vectors, p' = p M;
- camera space looking down +z, the near plane at z = n;
- screen y pointing down (the origin at the top-left corner);
- numpy float64 arrays in and out.
In every function u, v and n_axis are the camera's right, up and forward (into the screen) unit
vectors in world space (the rows of the slides' R), and eye is the camera's position.

Check your work with

    python3 scripts/exercise.py check {file_name}            (every step)
    python3 scripts/exercise.py check {file_name} --step ray_sphere

It grades each function on its own, on random cases and on the cases that are easy to get wrong,
against Pickball's answer and, where Blender has one, Blender's.  You may use numpy and the
standard library, and call your own functions from one another.
"""

import math  # noqa: F401 -- for you to use

import numpy as np  # noqa: F401 -- for you to use
'''


def template():
    """The text of ``pickball_exercise.py``: one function per step, its docstring the contract,
    its body ``raise NotImplementedError``.  No answers."""
    parts = [TEMPLATE_HEAD.format(file_name=FILE_NAME)]
    for c in CONTRACTS:
        doc = "\n".join(("    " + line) if line else "" for line in c.doc.rstrip("\n").split("\n"))
        parts.append(f'\n\ndef {c.signature}:\n    """{doc.lstrip()}\n    """\n    raise NotImplementedError\n')
    return "".join(parts)


# =================================================================================================
# reference: each step in the slides' conventions, by Pickball's own functions
# =================================================================================================

def _vec(x):
    return np.asarray(x, dtype=float).reshape(3)


def _blender_view(u, v, n_axis, eye):
    """Blender's M_view (column vectors) of a camera with axes u, v, n_axis (forward) at eye: its
    rows are the camera's Blender axes x = u, y = v, z = -n_axis."""
    r = np.array([_vec(u), _vec(v), -_vec(n_axis)])
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = -r @ _vec(eye)
    return m


def reference_camera_ray(x_s, y_s, w, h, n, m11, m22):
    x, y = rays.normalized_device_xy(x_s, y_s, w, h)
    direction = conventions.lecture_from_blender_camera([float(x) / m11, float(y) / m22, -1.0])
    return direction * float(n), direction


def reference_camera_to_world(start_c, direction_c, u, v, n_axis, eye):
    # the slide's R^-1 T^-1 in row-vector form: rows u, v, n and EYE (correction 5)
    m = conventions.lecture_camera_to_world(rays.inverse_view(_blender_view(u, v, n_axis, eye)))
    return np.append(_vec(start_c), 1.0) @ m[:, :3], np.append(_vec(direction_c), 0.0) @ m[:, :3]


def reference_world_to_object(start_w, direction_w, world):
    inverse = rays.inverse_world(conventions.row_from_column(world))  # (column form: world^T)
    if inverse is None:
        raise ValueError("the world matrix cannot be inverted")
    return rays.object_ray(_vec(start_w), _vec(direction_w), inverse)


def reference_ray_sphere(s, d, centre, radius):
    t = float(bounds.ray_sphere(_vec(s), _vec(d), _vec(centre), float(radius)))
    return t if math.isfinite(t) else None


def reference_ray_aabb(s, d, box_min, box_max):
    enter, leave = bounds.ray_aabb_slabs(_vec(s), _vec(d), _vec(box_min), _vec(box_max))
    t_in, t_out = float(enter.max()), float(leave.min())
    if t_in <= t_out and t_out >= 0.0:
        return max(t_in, 0.0)
    return None


def reference_ray_triangle(s, d, a, b, c):
    t, u, v = triangles.ray_triangles(_vec(s), _vec(d), _vec(a)[None], _vec(b)[None], _vec(c)[None])
    if not np.isfinite(t[0]):
        return None
    return float(t[0]), float(u[0]), float(v[0]), float(1.0 - u[0] - v[0])


def pick_scene(objects):
    """Pickball's ``picking.PickScene`` of the contract's objects (their triangles as Blender keeps
    them, float32: the cases' vertices are float32 numbers)."""
    items = []
    for k, o in enumerate(objects):
        tris = np.asarray(o["triangles"], dtype=float).reshape(-1, 3)
        geometry = Geometry.from_arrays(tris, np.arange(len(tris)).reshape(-1, 3))
        items.append(picking.Pickable(k, f"object {k}", None, None,
                                      conventions.row_from_column(o["world"]), geometry))
    return picking.PickScene(items)


def reference_pick(s_w, d_w, objects, scene=None):
    hit, _ = picking.pick(pick_scene(objects) if scene is None else scene, _vec(s_w), _vec(d_w), "exact")
    return None if hit is None else (int(hit.object), float(hit.t))


def reference_ball_point(x_s, y_s, w, h):
    return arcball.project_to_sphere(arcball.normalize_to_square(x_s, y_s, w, h))


def reference_axis_angle(v0, v1):
    v0, v1 = _vec(v0), _vec(v1)
    axis, angle = arcball.rotation_between(v0, v1)
    if not np.cross(v0, v1).any():  # parallel: the contract's zero axis (Pickball picks one for pi)
        axis = np.zeros(3)
    return np.asarray(axis, dtype=float), float(angle)


def reference_axis_to_object(axis_ball, u, v, n_axis, rotation):
    # the ball's frame is Blender's camera space (z toward the viewer): M_view^-1 takes it to the
    # world, the object's M_world^-1 (here its rotation alone) into the object
    world = rays.transform_vectors(rays.inverse_view(_blender_view(u, v, n_axis, np.zeros(3))), _vec(axis_ball))
    m = np.eye(4)
    m[:3, :3] = conventions.row_from_column(np.asarray(rotation, dtype=float).reshape(3, 3))
    inverse = rays.inverse_world(m)
    if inverse is None:
        raise ValueError("the rotation cannot be inverted")
    a = rays.transform_vectors(inverse, world)
    return a / np.linalg.norm(a)


REFERENCE = {
    "camera_ray": reference_camera_ray,
    "camera_to_world": reference_camera_to_world,
    "world_to_object": reference_world_to_object,
    "ray_sphere": reference_ray_sphere,
    "ray_aabb": reference_ray_aabb,
    "ray_triangle": reference_ray_triangle,
    "pick": reference_pick,
    "ball_point": reference_ball_point,
    "axis_angle": reference_axis_angle,
    "axis_to_object": reference_axis_to_object,
}


def reference_pipeline(x_s, y_s, w, h, n, m11, m22, u, v, n_axis, eye, objects):
    """The whole pick through a camera, by the reference steps: (index, t) or None, and the world
    ray."""
    s_w, d_w = reference_camera_to_world(*reference_camera_ray(x_s, y_s, w, h, n, m11, m22), u, v, n_axis, eye)
    return reference_pick(s_w, d_w, objects), (s_w, d_w)


# =================================================================================================
# answers: what a step returned, as plain data (the child process sends it), checked
# =================================================================================================

def to_plain(value, depth=0):
    """An answer as JSON-able data: numbers as floats, arrays and sequences as lists, None as
    None; anything else as {"type": its type's name} (the check says what it should have been)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return {"type": "bool"}
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if depth < 4 and isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.size <= 64:
        return value.astype(float).tolist() if value.ndim else float(value)
    if depth < 4 and isinstance(value, (tuple, list)) and len(value) <= 64:
        return [to_plain(x, depth + 1) for x in value]
    return {"type": type(value).__name__}


def _describe(plain):
    if plain is None:
        return "None"
    if isinstance(plain, dict):
        return f"a {plain.get('type', 'thing')}"
    if isinstance(plain, float):
        return "a number"
    return f"a sequence of {len(plain)}"


def _vector3(plain, what):
    if not (isinstance(plain, list) and len(plain) == 3 and all(isinstance(x, float) for x in plain)):
        raise _Bad(f"{what} should be 3 numbers, got {_describe(plain)}")
    v = np.array(plain)
    if np.isnan(v).any():
        raise _Bad(f"{what} has NaN")
    if not np.isfinite(v).all():
        raise _Bad(f"{what} is not finite")
    return v


def _number(plain, what):
    if isinstance(plain, list) and len(plain) == 1 and isinstance(plain[0], float):
        plain = plain[0]
    if not isinstance(plain, float):
        raise _Bad(f"{what} should be a number, got {_describe(plain)}")
    if math.isnan(plain):
        raise _Bad(f"{what} is NaN")
    if not math.isfinite(plain):
        raise _Bad(f"{what} is {plain} (a miss is None)")
    return plain


def _pair(plain, what):
    if not (isinstance(plain, list) and len(plain) == 2):
        raise _Bad(f"the answer should be a pair {what}, got {_describe(plain)}")
    return plain


class _Bad(Exception):
    """An answer that is not the contract's shape (or holds NaN): the reason."""


def check_answer(step, plain):
    """A step's answer (plain data) in the contract's shape: (answer, None), or (None, the reason
    it is not: a wrong shape, NaN, infinity)."""
    try:
        return _check(step, plain), None
    except _Bad as exc:
        return None, str(exc)


def _check(step, plain):
    if step in ("camera_ray", "camera_to_world", "world_to_object"):
        first, second = _pair(plain, "(start, direction)")
        return _vector3(first, "start"), _vector3(second, "direction")
    if step in ("ray_sphere", "ray_aabb"):
        if plain is None:
            return None
        return _number(plain, "t")
    if step == "ray_triangle":
        if plain is None:
            return None
        if not (isinstance(plain, list) and len(plain) == 4):
            raise _Bad(f"the answer should be (t, u, v, w) or None, got {_describe(plain)}")
        return tuple(_number(x, name) for x, name in zip(plain, "tuvw", strict=True))
    if step == "pick":
        if plain is None:
            return None
        index, t = _pair(plain, "(index, t) or None")
        index = _number(index, "index")
        if index != int(index):
            raise _Bad(f"index = {index!r} is not a whole number")
        return int(index), _number(t, "t")
    if step in ("ball_point", "axis_to_object"):
        return _vector3(plain, "v" if step == "ball_point" else "the axis")
    if step == "axis_angle":
        axis, angle = _pair(plain, "(axis, angle)")
        return _vector3(axis, "the axis"), _number(angle, "the angle")
    raise ValueError(f"no step {step!r}")


# =================================================================================================
# comparing answers
# =================================================================================================

def _near(x, y, scale, rtol):
    """x and y within rtol times (|y| + scale), as vectors (norm) or numbers."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return bool(np.linalg.norm(x - y) <= rtol * (np.linalg.norm(y) + scale))


def same_answer(step, mine, expected, scale, rtol=RTOL, case=None):
    """Whether two answers of ``step`` agree within ``rtol`` (scaled to their size and to the
    case's ``scale``: the size of the numbers it was computed from)."""
    if mine is None or expected is None:
        return mine is None and expected is None
    if step in ("camera_ray", "camera_to_world", "world_to_object"):
        first, second = case.scales if case is not None and case.scales else (scale, scale)
        return _near(mine[0], expected[0], first, rtol) and _near(mine[1], expected[1], second, rtol)
    if step in ("ray_sphere", "ray_aabb"):
        return _near(mine, expected, scale, rtol)
    if step == "ray_triangle":
        return _near(mine[0], expected[0], scale, rtol) and _near(mine[1:], expected[1:], 1.0, rtol)
    if step == "pick":
        return mine[0] == expected[0] and _near(mine[1], expected[1], scale, rtol)
    if step in ("ball_point", "axis_to_object"):
        return _near(mine, expected, 1.0, rtol)
    if step == "axis_angle":
        if not _near(mine[1], expected[1], 1.0, max(rtol, 1e-7)):  # (acos near 1: 1.5e-8 off)
            return False
        if not expected[0].any() and case is not None:
            v0 = np.asarray(case.args[0], dtype=float)
            if float(np.dot(v0, case.args[1])) < 0:  # opposite: no axis or any perpendicular one
                a = mine[0]
                return not a.any() or (abs(np.linalg.norm(a) - 1) < 1e-6 and abs(a @ v0) < 1e-6)
        return _near(mine[0], expected[0], 1.0, rtol)
    raise ValueError(f"no step {step!r}")


# =================================================================================================
# cases
# =================================================================================================

@dataclass
class Case:
    """One call of a step: its arguments, the answers accepted, and Blender's answer if it has
    one.  ``scale``: the size of the numbers the answer is computed from (tolerances scale with
    it).  ``blender``: (what, answer, how to compare) from ``addon/blender/exercise_cases``."""
    step: str
    label: str
    args: tuple
    scale: float = 1.0
    expected: object = None
    accepted: list = field(default_factory=list)
    blender: tuple | None = None
    boundary: bool = False
    scales: tuple | None = None  # (start, direction): the steps that answer a ray, each its own scale

    def accepts(self, answer):
        return any(same_answer(self.step, answer, ok, self.scale, case=self) for ok in [self.expected, *self.accepted])


def _nudges(step, args, scale):
    """The case's arguments moved by a relative BOUNDARY each way (the reference's answers there
    are accepted too: either side of an edge, a tangent, a slab face, the ball's rim)."""
    e = 2.0 * BOUNDARY
    out = []
    if step == "ray_sphere":
        s, d, c, r = args
        out += [(s, d, c, r * (1 + e)), (s, d, c, r * (1 - e))]
        out += [(s + k * e * scale * d, d, c, r) for k in (-1, 1)]
    elif step == "ray_aabb":
        s, d, lo, hi = args
        grow = e * max(float(np.abs(hi - lo).max()), float(np.abs(lo).max()), float(np.abs(hi).max()))
        out += [(s, d, lo - grow, hi + grow), (s, d, lo + grow, hi - grow)]
        out += [(s + k * e * scale * d, d, lo, hi) for k in (-1, 1)]
    elif step == "ray_triangle":
        s, d, a, b, c = args
        m = (a + b + c) / 3.0
        for k in (-1, 1):
            f = 1 + k * e
            out.append((s, d, m + (a - m) * f, m + (b - m) * f, m + (c - m) * f))
            out.append((s + k * e * scale * d, d, a, b, c))
    elif step == "pick":
        s, d, objects = args
        for axis in range(3):
            for k in (-1, 1):
                shift = np.zeros(3)
                shift[axis] = k * e * scale * float(np.linalg.norm(d))
                out.append((s + shift, d, objects))
        out += [(s + k * e * scale * d, d, objects) for k in (-1, 1)]
    elif step == "ball_point":
        x, y, w, h = args
        out += [(x + k * e * w, y, w, h) for k in (-1, 1)] + [(x, y + k * e * h, w, h) for k in (-1, 1)]
    return out


def _touching(case):
    """A ray within a relative BOUNDARY of touching the sphere: the point where it touches is an
    answer too (no nudge of the case lands there: a sphere nudged larger is crossed, not touched,
    its two roots split by sqrt(BOUNDARY))."""
    if case.step != "ray_sphere":
        return []
    s, d, centre, radius = case.args
    t = float(-np.dot(s - centre, d) / np.dot(d, d))
    gap = float(np.linalg.norm(s + t * d - centre)) - radius
    return [t] if t >= 0 and abs(gap) <= 2 * BOUNDARY * (radius + float(np.linalg.norm(s - centre))) else []


def finish(case):
    """The reference's answer and the answers a relative BOUNDARY away (accepted as well)."""
    if case.step == "pick":
        scene = pick_scene(case.args[2])
        case.expected = reference_pick(*case.args, scene=scene)
        answers = [reference_pick(s, d, o, scene=scene) for s, d, o in _nudges("pick", case.args, case.scale)]
    else:
        ref = REFERENCE[case.step]
        case.expected = ref(*case.args)
        answers = [ref(*args) for args in _nudges(case.step, case.args, case.scale)]
    answers += _touching(case)
    case.accepted = [a for a in answers if not same_answer(case.step, a, case.expected, case.scale, case=case)]
    case.boundary = bool(case.accepted)
    return case


def _unit(rng, k=3):
    x = rng.normal(size=k)
    return x / np.linalg.norm(x)


def _rotation(rng):
    """A random rotation (3 x 3, det +1)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _camera_axes(rng):
    """(u, v, n_axis) of a random camera: right, up, forward; u x v = -n_axis (Blender's camera
    is right-handed with z backward)."""
    q = _rotation(rng)
    return q[:, 0].copy(), q[:, 1].copy(), -q[:, 2]


def _world(rng, scale=None):
    """A random world matrix, row-vector form: a scale (non-uniform, sometimes negative), a
    rotation and a translation."""
    if scale is None:
        scale = rng.uniform(0.2, 3.0, 3) * np.where(rng.random(3) < 0.2, -1.0, 1.0)
    m = np.eye(4)
    m[:3, :3] = np.diag(scale) @ _rotation(rng).T  # (row form: scale first, then turn)
    m[3, :3] = rng.uniform(-5, 5, 3)
    return m


def _size(*xs):
    return float(sum(np.linalg.norm(np.asarray(x, dtype=float)) for x in xs))


def camera_ray_case(label, x_s, y_s, w, h, n, m11, m22):
    direction = 1 / abs(m11) + 1 / abs(m22) + 1
    return Case("camera_ray", label, (float(x_s), float(y_s), float(w), float(h), float(n), float(m11), float(m22)),
                scale=float(n) * direction, scales=(float(n) * direction, direction))


def _camera_numbers(rng):
    w, h = int(rng.integers(200, 2000)), int(rng.integers(150, 1500))
    if w == h:
        w += 1
    m22 = 1 / math.tan(math.radians(rng.uniform(20, 120)) / 2)
    n = float(rng.choice([rng.uniform(0.01, 0.9), rng.uniform(1.5, 20)]))
    return w, h, n, m22 / (w / h), m22


def seeded_cases(seed, count=24):
    """Every step's cases: ``count`` seeded random ones and the hard ones, finished (the answers
    accepted); a dict step -> list of Case."""
    rng = np.random.default_rng(seed)
    make = {
        "camera_ray": _camera_ray_cases, "camera_to_world": _camera_to_world_cases,
        "world_to_object": _world_to_object_cases, "ray_sphere": _ray_sphere_cases, "ray_aabb": _ray_aabb_cases,
        "ray_triangle": _ray_triangle_cases, "pick": _pick_cases, "ball_point": _ball_point_cases,
        "axis_angle": _axis_angle_cases, "axis_to_object": _axis_to_object_cases,
    }
    return {step: [finish(c) for c in make[step](rng, count)] for step in STEPS}


def _camera_ray_cases(rng, count):
    out = []
    for k in range(count):
        w, h, n, m11, m22 = _camera_numbers(rng)
        out.append(camera_ray_case(f"seeded {k + 1}", rng.uniform(0, w), rng.uniform(0, h), w, h, n, m11, m22))
    w, h, n, m11, m22 = 800, 450, 0.1, 1.7 / (800 / 450), 1.7
    for label, x, y in (("the top-left corner", 0, 0), ("the bottom-right corner", w, h),
                        ("a pixel centre near the top", 100.5, 0.5), ("a point off the screen", -40, h + 30)):
        out.append(camera_ray_case(label, x, y, w, h, n, m11, m22))
    out.append(camera_ray_case("a near plane far away (n = 250)", 611.25, 77.5, 1280, 720, 250.0, 1.2, 2.1))
    return out


def camera_to_world_case(label, start_c, direction_c, u, v, n_axis, eye):
    args = tuple(np.asarray(x, dtype=float) for x in (start_c, direction_c, u, v, n_axis, eye))
    return Case("camera_to_world", label, args, scale=_size(start_c, direction_c, eye),
                scales=(_size(start_c, eye), _size(direction_c)))


def _camera_to_world_cases(rng, count):
    out = []
    for k in range(count + 1):
        w, h, n, m11, m22 = _camera_numbers(rng)
        start, direction = reference_camera_ray(rng.uniform(0, w), rng.uniform(0, h), w, h, n, m11, m22)
        u, v, n_axis = _camera_axes(rng)
        eye = rng.uniform(-10, 10, 3) * (1e4 if k == count else 1)
        out.append(camera_to_world_case("a camera far from the origin" if k == count else f"seeded {k + 1}",
                                        start, direction, u, v, n_axis, eye))
    return out


def world_to_object_case(label, start_w, direction_w, world):
    world = np.asarray(world, dtype=float)
    inv = np.linalg.inv(world)
    size = float(np.abs(inv).max())
    scales = (size * (_size(start_w) + float(np.abs(world[3, :3]).sum())), size * _size(direction_w))
    return Case("world_to_object", label, (_vec(start_w), _vec(direction_w), world), scale=sum(scales),
                scales=scales)


def _world_to_object_cases(rng, count):
    out = [world_to_object_case(f"seeded {k + 1}", rng.uniform(-8, 8, 3), _unit(rng) * rng.uniform(0.2, 5),
                                _world(rng)) for k in range(count)]
    out.append(world_to_object_case("a negative scale (a mirror)", rng.uniform(-8, 8, 3), _unit(rng),
                                    _world(rng, np.array([-1.0, 2.0, 0.5]))))
    out.append(world_to_object_case("a non-uniform scale of 1e3 by 1e-3", rng.uniform(-8, 8, 3), _unit(rng),
                                    _world(rng, np.array([1e3, 1.0, 1e-3]))))
    return out


def ray_sphere_case(label, s, d, centre, radius):
    s, d, centre = _vec(s), _vec(d), _vec(centre)
    return Case("ray_sphere", label, (s, d, centre, float(radius)),
                scale=(float(np.linalg.norm(s - centre)) + abs(radius)) / float(np.linalg.norm(d)))


def _ray_sphere_cases(rng, count):
    out = []
    for k in range(count):
        c, r = rng.uniform(-5, 5, 3), rng.uniform(0.1, 3)
        s = rng.uniform(-10, 10, 3)
        d = (c + _unit(rng) * r * rng.uniform(0, 1.6) - s) * rng.uniform(0.05, 3)
        out.append(ray_sphere_case(f"seeded {k + 1}", s, d, c, r))
    c, r = np.array([1.0, 2.0, -0.5]), 1.5
    out.append(ray_sphere_case("a ray that grazes the sphere", c + np.array([0, r, 0]) - 4 * np.array([1.0, 0, 0]),
                               [2.0, 0, 0], c, r))
    out.append(ray_sphere_case("a start inside the sphere", c + [0.3, -0.2, 0.1], [0.2, 1.0, -0.4], c, r))
    out.append(ray_sphere_case("a start on the sphere, going in", c + [r, 0, 0], [-1.0, 0.1, 0], c, r))
    out.append(ray_sphere_case("a hit behind the eye (both roots negative)", c + [0, 0, 6.0], [0, 0.05, 1.0], c, r))
    out.append(ray_sphere_case("a small sphere far away", [0.0, 0, 0], [0.3, 0.2, 1.0],
                               np.array([300.0, 200.0, 1000.0]) + [0.2, -0.1, 0], 0.5))
    out.append(ray_sphere_case("a clear miss", [0.0, 0, 0], [1.0, 0, 0], [5.0, 5.0, 0], 1.0))
    return out


def ray_aabb_case(label, s, d, lo, hi):
    s, d, lo, hi = _vec(s), _vec(d), _vec(lo), _vec(hi)
    return Case("ray_aabb", label, (s, d, lo, hi),
                scale=(float(np.linalg.norm(s - (lo + hi) / 2)) + float(np.linalg.norm(hi - lo))) / float(
                    np.linalg.norm(d)))


def _ray_aabb_cases(rng, count):
    out = []
    for k in range(count):
        lo = rng.uniform(-5, 5, 3)
        hi = lo + rng.uniform(0.2, 4, 3)
        s = rng.uniform(-10, 10, 3)
        target = lo + (hi - lo) * rng.uniform(-0.4, 1.4, 3)
        out.append(ray_aabb_case(f"seeded {k + 1}", s, (target - s) * rng.uniform(0.05, 3), lo, hi))
    lo, hi = np.array([-1.0, -2.0, 0.5]), np.array([2.0, 1.0, 3.0])
    out.append(ray_aabb_case("a ray parallel to a slab, inside it", [-5.0, 0.0, 1.0], [1.0, 0.0, 0.25], lo, hi))
    out.append(ray_aabb_case("a ray parallel to a slab, outside it", [-5.0, 4.0, 1.0], [1.0, 0.0, 0.25], lo, hi))
    out.append(ray_aabb_case("a ray parallel to two slabs", [0.5, -0.5, -7.0], [0.0, 0.0, 2.0], lo, hi))
    out.append(ray_aabb_case("a ray along a face of the box", [-5.0, 1.0, 1.0], [1.0, 0.0, 0.0], lo, hi))
    out.append(ray_aabb_case("a start inside the box", [0.0, 0.0, 1.0], [1.0, 2.0, -0.5], lo, hi))
    out.append(ray_aabb_case("a box behind the start", [5.0, 0.0, 1.0], [1.0, 0.1, 0.0], lo, hi))
    out.append(ray_aabb_case("a ray through an edge of the box", [-1.0 - 3.0, -2.0 - 3.0, 1.0], [1.0, 1.0, 0.0],
                             lo, hi))
    return out


def ray_triangle_case(label, s, d, a, b, c):
    s, d, a, b, c = (_vec(x) for x in (s, d, a, b, c))
    size = float(max(np.linalg.norm(a - c), np.linalg.norm(b - c), np.linalg.norm(a - b)))
    return Case("ray_triangle", label, (s, d, a, b, c),
                scale=(float(np.linalg.norm(s - c)) + size) / float(np.linalg.norm(d)))


def _ray_triangle_cases(rng, count):
    out = []
    for k in range(count):
        a, b, c = (rng.uniform(-3, 3, 3) for _ in range(3))
        u, v = rng.uniform(-0.3, 1.0, 2)
        p = u * a + v * b + (1 - u - v) * c
        s = rng.uniform(-8, 8, 3)
        out.append(ray_triangle_case(f"seeded {k + 1}", s, (p - s) * rng.uniform(0.05, 3), a, b, c))
    a, b, c = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), np.array([0.0, 2.0, 0.0])
    s = np.array([0.3, 0.4, 3.0])
    out.append(ray_triangle_case("a hit on an edge", s, np.array([1.0, 1.0, 0.0]) - s, a, b, c))
    out.append(ray_triangle_case("a hit on a vertex", s, b - s, a, b, c))
    out.append(ray_triangle_case("a hit behind the start", s, s - np.array([0.5, 0.25, 0.0]), a, b, c))
    out.append(ray_triangle_case("a ray parallel to the triangle", s, [1.0, 0.5, 0.0], a, b, c))
    out.append(ray_triangle_case("a degenerate triangle (a line)", s, [0.0, 0.0, -1.0], a, b, (a + b) / 2))
    out.append(ray_triangle_case("a degenerate triangle (a point)", s, b - s, b, b, b))
    out.append(ray_triangle_case("a hit with u, v, w far apart", s, 0.7 * a + 0.2 * b + 0.1 * c - s, a, b, c))
    return out


# --- pick: small meshes with their world matrices ------------------------------------------------

def _mesh_triangles(kind):
    """(k, 3, 3) triangles of a small closed mesh about the origin, float32 numbers."""
    if kind == "tetrahedron":
        p = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
        f = [(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)]
    elif kind == "octahedron":
        p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
        f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    else:  # a cube
        p = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        f = [t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]
    return p[np.array(f)].astype(np.float32).astype(float)


KINDS = ("cube", "tetrahedron", "octahedron")
#: How a report names them (the triangles themselves are too many to print).
KIND_NAMES = {"cube": "the cube with corners (+-1, +-1, +-1)",
              "tetrahedron": "the tetrahedron (1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)",
              "octahedron": "the octahedron with corners +-1 on the axes"}


def pick_object(kind, world, offset=(0.0, 0.0, 0.0)):
    """One of the contract's objects: a small mesh (moved by ``offset`` in its own space) with its
    world matrix (row form) and its bounding volumes (Pickball's: Ritter's sphere, the AABB)."""
    tris = (_mesh_triangles(kind) + np.asarray(offset, dtype=float)).astype(np.float32).astype(float)
    pts = tris.reshape(-1, 3)
    centre, radius = bounds.bounding_sphere(pts)
    lo, hi = bounds.aabb(pts)
    return {"world": np.asarray(world, dtype=float), "triangles": tris, "centre": centre, "radius": float(radius),
            "box_min": lo, "box_max": hi}


def pick_case(label, s_w, d_w, objects):
    s_w, d_w = _vec(s_w), _vec(d_w)
    reach = max(float(np.linalg.norm(o["world"][3, :3] - s_w)) + 2 * float(np.abs(o["world"][:3, :3]).sum())
                for o in objects)
    return Case("pick", label, (s_w, d_w, objects), scale=reach / float(np.linalg.norm(d_w)))


def _point_on(obj, rng):
    """A world point on one of the object's triangles (where a ray aims)."""
    tri = obj["triangles"][rng.integers(len(obj["triangles"]))]
    w = rng.dirichlet([2.0, 2.0, 2.0])
    return (np.append(w @ tri, 1.0) @ obj["world"])[:3]


def _at(x, scale=1.0):
    """A world matrix (row form): a uniform ``scale``, moved to (x, 0, 0)."""
    m = np.diag([scale, scale, scale, 1.0])
    m[3, 0] = x
    return m


def _pick_cases(rng, count):
    out = []
    for k in range(count):
        objects = [pick_object(KINDS[rng.integers(3)], _world(rng)) for _ in range(rng.integers(2, 5))]
        s = rng.uniform(-12, 12, 3)
        target = _point_on(objects[rng.integers(len(objects))], rng) if k % 4 else rng.uniform(-6, 6, 3)
        out.append(pick_case(f"seeded {k + 1}", s, (target - s) * rng.uniform(0.1, 2), objects))
    far_first = [pick_object("cube", _at(8.0)), pick_object("cube", _at(3.0))]
    out.append(pick_case("two objects on the ray, the far one first in the list", [-5.0, 0.2, 0.1],
                         [1.0, 0.0, 0.0], far_first))
    scaled = [pick_object("cube", _at(9.0, 4.0)), pick_object("cube", _at(2.5, 0.5))]
    out.append(pick_case("objects of different scales (t compared in object space)", [-5.0, 0.1, 0.05],
                         [2.0, 0.0, 0.0], scaled))
    behind = [pick_object("cube", _at(-4.0)), pick_object("octahedron", _at(6.0))]
    out.append(pick_case("an object behind the start", [0.0, 0.1, 0.2], [1.0, 0.0, 0.0], behind))
    mirrored = [pick_object("tetrahedron", _world(rng, np.array([-1.5, 0.7, 2.0]))),
                pick_object("cube", _world(rng, np.array([0.5, -2.0, 1.0])))]
    s = rng.uniform(-12, 12, 3)
    out.append(pick_case("non-uniform and negative scales", s, _point_on(mirrored[0], rng) - s, mirrored))
    out.append(pick_case("a start inside an object", [3.1, 0.2, -0.1], [0.3, 1.0, 0.2], far_first))
    out.append(pick_case("a ray that misses everything", [-5.0, 3.0, 0.0], [1.0, 0.0, 0.0], far_first))
    return out


def ball_point_case(label, x_s, y_s, w, h):
    return Case("ball_point", label, (float(x_s), float(y_s), float(w), float(h)))


def _ball_point_cases(rng, count):
    out = []
    for k in range(count):
        w, h = float(rng.integers(200, 2000)), float(rng.integers(150, 1500))
        out.append(ball_point_case(f"seeded {k + 1}", rng.uniform(-0.1, 1.1) * w, rng.uniform(-0.1, 1.1) * h, w, h))
    out.append(ball_point_case("the centre of the screen", 400, 225, 800, 450))
    out.append(ball_point_case("a point on the ball's rim", 800, 225, 800, 450))
    out.append(ball_point_case("a corner of the screen (outside the ball)", 0, 450, 800, 450))
    out.append(ball_point_case("a point far outside the ball", 1e6, -3e5, 800, 450))
    return out


def axis_angle_case(label, v0, v1):
    return Case("axis_angle", label, (_vec(v0), _vec(v1)))


def dot_over_one(rng):
    """A unit vector v (as the ball makes them, v_z >= 0) whose v . v rounds to just over 1."""
    while True:
        v = _unit(rng)
        v[2] = abs(v[2])
        if float(np.dot(v, v)) > 1.0:
            return v


def _axis_angle_cases(rng, count):
    out = []
    for k in range(count):
        w, h = 800.0, 600.0
        v0 = reference_ball_point(rng.uniform(0, w), rng.uniform(0, h), w, h)
        v1 = reference_ball_point(rng.uniform(0, w), rng.uniform(0, h), w, h)
        out.append(axis_angle_case(f"seeded {k + 1}", v0, v1))
    v = reference_ball_point(300.0, 200.0, 800.0, 600.0)
    out.append(axis_angle_case("v0 = v1", v, v))
    u = dot_over_one(rng)
    out.append(axis_angle_case("v0 = v1, with v0 . v1 just over 1", u, u))
    out.append(axis_angle_case("opposite points on the rim", [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]))
    out.append(axis_angle_case("a tiny step", v, reference_ball_point(300.001, 200.0, 800.0, 600.0)))
    return out


def axis_to_object_case(label, axis_ball, u, v, n_axis, rotation):
    return Case("axis_to_object", label, tuple(np.asarray(x, dtype=float) for x in (axis_ball, u, v, n_axis, rotation)))


def _axis_to_object_cases(rng, count):
    out = []
    for k in range(count):
        out.append(axis_to_object_case(f"seeded {k + 1}", _unit(rng), *_camera_axes(rng), _rotation(rng).T))
    u, v, n_axis = np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), np.array([0, 1.0, 0])  # looking along +y
    out.append(axis_to_object_case("the axis toward the viewer", [0.0, 0.0, 1.0], u, v, n_axis, np.eye(3)))
    out.append(axis_to_object_case("an axis in the screen's plane", [0.6, 0.8, 0.0], u, v, n_axis,
                                   _rotation(rng).T))
    return out


def pipeline_case(label, x_s, y_s, w, h, n, m11, m22, u, v, n_axis, eye, objects):
    """The whole pipeline through a camera (graded against Blender's ``Scene.ray_cast``)."""
    args = (float(x_s), float(y_s), float(w), float(h), float(n), float(m11), float(m22), _vec(u), _vec(v),
            _vec(n_axis), _vec(eye), objects)
    case = Case("pipeline", label, args)
    (case.expected, (s_w, d_w)) = reference_pipeline(*args)
    case.scale = pick_case(label, s_w, d_w, objects).scale
    return case


def blender_case(step, label, args, what, answer, rtol=BLENDER_RTOL):
    """A case whose arguments and answer come from Blender (``addon/blender/exercise_cases``):
    the reference's answer is expected, and Blender's (``what`` says whose: "Scene.ray_cast",
    "intersect_ray_tri"...) is compared too, to ``rtol`` (Blender computes in float32)."""
    make = {"camera_ray": camera_ray_case, "camera_to_world": camera_to_world_case,
            "world_to_object": world_to_object_case, "ray_triangle": ray_triangle_case, "pick": pick_case,
            "axis_angle": axis_angle_case, "axis_to_object": axis_to_object_case, "pipeline": pipeline_case}[step]
    case = make(f"Blender: {label}", *args)
    if step != "pipeline":
        finish(case)
    case.blender = (what, answer, rtol)
    return case


def blender_agrees(case, answer, ray=None):
    """Whether ``answer`` (a step's, in the contract's form) agrees with Blender's own answer of the
    case (True when Blender has none); how depends on what Blender's answer is.  ``ray``: the
    pipeline's world ray (s_w, d_w), the student's own, along which its t counts."""
    if case.blender is None:
        return True
    what, theirs, rtol = case.blender
    step = case.step
    if step == "camera_ray":  # view3d_utils' unit direction, in the slides' camera space
        d = answer[1] / np.linalg.norm(answer[1])
        return _near(d, theirs, 0.0, rtol) and abs(answer[0][2] - case.args[4]) <= RTOL * case.args[4]
    if step in ("ray_triangle", "pick", "pipeline"):  # a location (or None); pick: (index, location)
        if theirs is None or answer is None:
            return theirs is None and answer is None
        if step == "ray_triangle":
            s, d = case.args[0], case.args[1]
            return _near(s + answer[0] * d, theirs, case.scale * np.linalg.norm(d), rtol)
        index, location = theirs
        s, d = (case.args[0], case.args[1]) if ray is None else ray
        return answer[0] == index and _near(s + answer[1] * d, location, case.scale * np.linalg.norm(d), rtol)
    if step == "axis_angle":
        return same_answer(step, answer, (np.asarray(theirs[0]), float(theirs[1])), case.scale, max(rtol, 1e-5),
                           case)
    if step == "axis_to_object":
        return same_answer(step, answer, np.asarray(theirs, dtype=float), case.scale, rtol, case)
    return same_answer(step, answer, tuple(np.asarray(x, dtype=float) for x in theirs), case.scale, rtol, case)


# =================================================================================================
# mistakes: wrong variants of the reference, and the hints that name them
# =================================================================================================

HINTS = {
    "y not flipped": "y not flipped: the screen's y points down and camera space's up, so "
                     "y = 1 - 2 y_s/h (the slide lost the minus sign: correction 1 of docs/lecture-notes.md)",
    "w where h belongs": "w where h belongs: y is divided by the screen's height, 2 y_s/h (the slide prints "
                         "2Y_s/w: correction 1)",
    "start at z = 1": "the start put at z = 1 instead of n: the ray starts on the near plane, (x_c, y_c, n); "
                      "it is the direction that has z = 1",
    "R where R^T belongs": "R where R^T belongs: going back from the camera (or the object) takes the inverse "
                           "rotation, R^-1 = R^T; in row form the camera's axes u, v, n are the ROWS of "
                           "M_view^-1 (x u + y v + z n), and an object's axis goes in by rotation^-1",
    "direction translated": "a direction moved by the translation: a direction is (x, y, z, 0), so EYE (or "
                            "the world matrix's translation row) never reaches it; only the start point "
                            "(x, y, z, 1) moves",
    "far root": "the far root of the sphere taken: the ray meets the sphere first at the smaller root, "
                "(-b - sqrt(b^2 - 4ac)) / 2a when it is >= 0",
    "t < 0": "t < 0 accepted: a hit behind the start (t < 0) is not on the ray; take the smallest t >= 0 "
             "(a ray starting inside a volume: where it leaves the sphere, t = 0 for the box)",
    "u and w swapped": "u and w swapped: u is the weight of a (the area of <p, b, c>), w = 1 - u - v the "
                       "weight of c; with A = c - a, B = c - b, S = c - s Cramer's rule gives u = |d S B| / "
                       "|d A B|",
    "first hit": "the first hit taken instead of the nearest: test every object and keep the smallest t "
                 "(\"choose the point with the smallest positive t\")",
    "renormalised": "t compared across objects after renormalising: world_to_object must not renormalise "
                    "the direction; then t is the same in world and object space and can be compared across "
                    "objects",
    "acos over 1": "acos of a dot product just over 1: round-off puts v0 . v1 at 1.0000000000000002 for "
                   "v0 = v1, and acos of it is NaN (or a math domain error): clamp it to [-1, 1] first",
    "ball z into the screen": "the ball's z taken into the screen: the ball's z points toward the viewer, "
                              "so it is -n_axis in the world (a_x u + a_y v - a_z n_axis; correction 7)",
}


def _wrong_camera_ray(flip=True, use_h=True, start_z_one=False, start_is_direction=False):
    def ray(x_s, y_s, w, h, n, m11, m22):
        x = 2 * x_s / w - 1
        y = (1 - 2 * y_s / (h if use_h else w)) * (1 if flip else -1)
        direction = np.array([x / m11, y / m22, 1.0])
        if start_is_direction:
            return direction.copy(), direction
        start = np.array([n * x / m11, n * y / m22, 1.0 if start_z_one else n])
        return start, direction
    return ray


def _rows(u, v, n_axis):
    return np.array([_vec(u), _vec(v), _vec(n_axis)])


def _wrong_camera_to_world_transposed(start_c, direction_c, u, v, n_axis, eye):
    r = _rows(u, v, n_axis).T
    return _vec(start_c) @ r + eye, _vec(direction_c) @ r


def _wrong_camera_to_world_translated(start_c, direction_c, u, v, n_axis, eye):
    r = _rows(u, v, n_axis)
    return _vec(start_c) @ r + eye, _vec(direction_c) @ r + eye


def _wrong_world_to_object_translated(start_w, direction_w, world):
    inv = np.linalg.inv(world)
    return (np.append(start_w, 1) @ inv)[:3], (np.append(direction_w, 1) @ inv)[:3]


def _wrong_world_to_object_renormalised(start_w, direction_w, world):
    s, d = reference_world_to_object(start_w, direction_w, world)
    return s, d / np.linalg.norm(d)


def _wrong_world_to_object_transposed(start_w, direction_w, world):
    lin = np.asarray(world, dtype=float)[:3, :3].T  # the transpose where the inverse belongs
    return (_vec(start_w) - world[3, :3]) @ lin, _vec(direction_w) @ lin


def _sphere_roots(s, d, centre, radius):
    oc = _vec(s) - _vec(centre)
    a, b, c = d @ d, 2 * d @ oc, oc @ oc - radius * radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    r = math.sqrt(disc)
    return (-b - r) / (2 * a), (-b + r) / (2 * a)


def _wrong_sphere_far(s, d, centre, radius):
    roots = _sphere_roots(s, d, centre, radius)
    return roots[1] if roots is not None and roots[1] >= 0 else None


def _wrong_sphere_negative(s, d, centre, radius):
    roots = _sphere_roots(s, d, centre, radius)
    return None if roots is None else roots[0]


def _wrong_aabb_negative(s, d, box_min, box_max):
    enter, leave = bounds.ray_aabb_slabs(_vec(s), _vec(d), _vec(box_min), _vec(box_max))
    t_in, t_out = float(enter.max()), float(leave.min())
    return t_in if t_in <= t_out else None


def _wrong_triangle_swapped(s, d, a, b, c):
    hit = reference_ray_triangle(s, d, a, b, c)
    return None if hit is None else (hit[0], hit[3], hit[2], hit[1])


def _wrong_triangle_negative(s, d, a, b, c):
    t, u, v = triangles.ray_triangles(_vec(s), _vec(d), _vec(a)[None], _vec(b)[None], _vec(c)[None],
                                      t_min=-np.inf)
    if not np.isfinite(t[0]):
        return None
    return float(t[0]), float(u[0]), float(v[0]), float(1.0 - u[0] - v[0])


def _object_hits(s_w, d_w, objects, renormalise=False, negative=None):
    """Each object's nearest triangle t (brute force over its triangles), in list order; with
    ``negative`` hits behind the start count too: the "min" t, or the one of least "abs" t."""
    out = []
    for k, o in enumerate(objects):
        s, d = reference_world_to_object(s_w, d_w, o["world"])
        if renormalise:
            d = d / np.linalg.norm(d)
        tris = np.asarray(o["triangles"], dtype=float)
        t, _, _ = triangles.ray_triangles(s, d, tris[:, 0], tris[:, 1], tris[:, 2],
                                          t_min=-np.inf if negative else 0.0)
        if negative == "abs":
            finite = t[np.isfinite(t)]
            t = finite[np.argmin(np.abs(finite))] if len(finite) else np.inf  # (the one nearest the start)
        if np.isfinite(np.min(t)):
            out.append((k, float(np.min(t))))
    return out


def _wrong_pick_first(s_w, d_w, objects):
    hits = _object_hits(s_w, d_w, objects)
    return hits[0] if hits else None


def _wrong_pick_renormalised(s_w, d_w, objects):
    hits = _object_hits(s_w, d_w, objects, renormalise=True)
    return min(hits, key=lambda h: h[1]) if hits else None


def _wrong_pick_negative_abs(s_w, d_w, objects):
    hits = _object_hits(s_w, d_w, objects, negative="abs")
    return min(hits, key=lambda h: abs(h[1])) if hits else None


def _wrong_pick_negative_min(s_w, d_w, objects):
    hits = _object_hits(s_w, d_w, objects, negative="min")
    return min(hits, key=lambda h: h[1]) if hits else None


def _wrong_ball(flip=True, use_h=True):
    def ball(x_s, y_s, w, h):
        qx = 2 * x_s / w - 1
        qy = (1 - 2 * y_s / (h if use_h else w)) * (1 if flip else -1)
        return arcball.project_to_sphere(np.array([qx, qy]))
    return ball


def _wrong_axis_angle_acos(v0, v1):
    axis = np.cross(v0, v1)
    length = np.linalg.norm(axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (axis / length if length > 0 else axis), float(np.arccos(np.dot(v0, v1)))


def _wrong_axis_transposed(axis_ball, u, v, n_axis, rotation):
    m = np.array([_vec(u), _vec(v), -_vec(n_axis)])  # the ball's frame -> the world, row form
    a = (_vec(axis_ball) @ m) @ np.asarray(rotation, dtype=float)  # rotation, not its inverse
    return a / np.linalg.norm(a)


def _wrong_axis_transposed_camera(axis_ball, u, v, n_axis, rotation):
    m = np.array([_vec(u), _vec(v), -_vec(n_axis)]).T
    a = (_vec(axis_ball) @ m) @ np.asarray(rotation, dtype=float).T
    return a / np.linalg.norm(a)


def _wrong_axis_z(axis_ball, u, v, n_axis, rotation):
    return reference_axis_to_object(_vec(axis_ball) * [1, 1, -1], u, v, n_axis, rotation)


@dataclass(frozen=True)
class Mistake:
    key: str          # its HINTS key
    step: str
    variants: tuple   # wrong versions of the step that make it

    @property
    def hint(self):
        return HINTS[self.key]


MISTAKES = (
    Mistake("y not flipped", "camera_ray", (_wrong_camera_ray(flip=False),)),
    Mistake("w where h belongs", "camera_ray", (_wrong_camera_ray(use_h=False),)),
    Mistake("start at z = 1", "camera_ray", (_wrong_camera_ray(start_z_one=True),
                                              _wrong_camera_ray(start_is_direction=True))),
    Mistake("R where R^T belongs", "camera_to_world", (_wrong_camera_to_world_transposed,)),
    Mistake("direction translated", "camera_to_world", (_wrong_camera_to_world_translated,)),
    Mistake("direction translated", "world_to_object", (_wrong_world_to_object_translated,)),
    Mistake("renormalised", "world_to_object", (_wrong_world_to_object_renormalised,)),
    Mistake("R where R^T belongs", "world_to_object", (_wrong_world_to_object_transposed,)),
    Mistake("far root", "ray_sphere", (_wrong_sphere_far,)),
    Mistake("t < 0", "ray_sphere", (_wrong_sphere_negative,)),
    Mistake("t < 0", "ray_aabb", (_wrong_aabb_negative,)),
    Mistake("u and w swapped", "ray_triangle", (_wrong_triangle_swapped,)),
    Mistake("t < 0", "ray_triangle", (_wrong_triangle_negative,)),
    Mistake("first hit", "pick", (_wrong_pick_first,)),
    Mistake("renormalised", "pick", (_wrong_pick_renormalised,)),
    Mistake("t < 0", "pick", (_wrong_pick_negative_min, _wrong_pick_negative_abs)),
    Mistake("y not flipped", "ball_point", (_wrong_ball(flip=False),)),
    Mistake("w where h belongs", "ball_point", (_wrong_ball(use_h=False),)),
    Mistake("acos over 1", "axis_angle", (_wrong_axis_angle_acos,)),
    Mistake("R where R^T belongs", "axis_to_object", (_wrong_axis_transposed, _wrong_axis_transposed_camera)),
    Mistake("ball z into the screen", "axis_to_object", (_wrong_axis_z,)),
)


def _variant_answer(variant, case):
    """A wrong variant's answer on a case, in the contract's form: ("ok", answer) or ("bad", why)
    (it raised, or gave NaN)."""
    try:
        with np.errstate(all="ignore"):
            raw = variant(*case.args)
    except (ValueError, ZeroDivisionError, FloatingPointError, np.linalg.LinAlgError) as exc:
        return "bad", f"{type(exc).__name__}: {exc}"
    answer, why = check_answer(case.step, to_plain(raw))
    return ("bad", why) if why else ("ok", answer)


def _matches(case, result, variant):
    """Whether the student's result on a case is what the wrong variant gives there (and that is
    not an accepted answer)."""
    kind, theirs = _variant_answer(variant, case)
    if kind == "ok":
        if case.accepts(theirs):
            return None  # the variant is right here: says nothing
        return result.answer is not None and same_answer(case.step, result.answer, theirs, case.scale, case=case)
    # the variant fails here (NaN, a domain error): the student's does the same
    return result.answer is None and result.why is not None and (
        "NaN" in result.why or "domain" in result.why or "ValueError" in result.why)


def known_mistakes(step, cases, results):
    """The hints for the mistakes the student's failing answers match: a mistake is named when its
    variant gives the student's answer on at least half the failing cases it says something about
    (the cases where the variant is wrong; at least one).  Half, not all: a student's mistake
    comes with the rest of the student's code (a pick that accepts t < 0 but culls by a sphere
    test that does not), which the variant cannot know."""
    found = []
    for mistake in MISTAKES:
        if mistake.step != step:
            continue
        for variant in mistake.variants:
            verdicts = [_matches(c, r, variant) for c, r in zip(cases, results, strict=True) if not r.passed]
            said = [v for v in verdicts if v is not None]
            if said and 2 * sum(said) >= len(said):
                if mistake.hint not in found:
                    found.append(mistake.hint)
                break
    return found


# =================================================================================================
# grading
# =================================================================================================

@dataclass
class CaseResult:
    passed: bool
    answer: object = None       # the student's answer in the contract's form (None: a miss, or none)
    why: str | None = None      # why it failed
    raw: object = None          # what came back (plain data)
    raised: bool = False


@dataclass
class StepGrade:
    step: str
    name: str                   # the test's name (begins with the function's name)
    passed: bool
    max_score: float
    cases: int = 0
    right: int = 0
    output: str = ""
    hints: list = field(default_factory=list)

    @property
    def score(self):
        return self.max_score if self.passed else 0.0


def judge_case(case, outcome):
    """One case: ``outcome`` is what the child process sent for it: {"ok": plain answer} or
    {"error": message} (it raised)."""
    if "error" in outcome:
        return CaseResult(False, why=f"it raised {outcome['error']}", raised=True)
    raw = outcome.get("ok")
    if case.step == "pipeline":
        ray, why = check_answer("camera_to_world", outcome.get("ray"))
        if why:
            return CaseResult(False, why=f"your camera_to_world: {why}", raw=raw)
        answer, why = check_answer("pick", raw)
        if why:
            return CaseResult(False, why=why, raw=raw)
        ok = blender_agrees(case, answer, ray)
        return CaseResult(ok, answer, None if ok else f"differs from Blender's answer ({case.blender[0]})", raw)
    answer, why = check_answer(case.step, raw)
    if why:
        return CaseResult(False, why=why, raw=raw)
    if not case.accepts(answer):
        return CaseResult(False, answer, "differs from the expected answer", raw)
    if not blender_agrees(case, answer):
        return CaseResult(False, answer, f"differs from Blender's answer ({case.blender[0]})", raw)
    return CaseResult(True, answer, raw=raw)


def _yours(case, result):
    if result.raised:
        return "(it raised)"
    if result.answer is not None or result.raw is None:
        return format_answer(case.step, result.answer)
    return format_raw(result.raw)


def grade_step(step, cases, outcome, points=POINTS):
    """One step's grade.  ``outcome``: {"results": [per case]} from the child process, or
    {"failed": reason} when the step could not run (it timed out, the file did not import...)."""
    name = PIPELINE_TEST if step == "pipeline" else CONTRACT[step].signature
    grade = StepGrade(step, name, False, points, cases=len(cases))
    answers = outcome.get("results")
    if "failed" not in outcome and not (isinstance(answers, list) and len(answers) == len(cases)
                                        and all(isinstance(o, dict) for o in answers)):
        outcome = {"failed": "its answers came back garbled (did the file change the grader's child process?)"}
    if "failed" in outcome:
        grade.output = f"FAIL: {outcome['failed']}"
        return grade
    results = [judge_case(c, o) for c, o in zip(cases, outcome["results"], strict=True)]
    grade.right = sum(r.passed for r in results)
    grade.passed = grade.right == len(cases)
    if grade.passed:
        blender = sum(c.blender is not None for c in cases)
        grade.output = f"pass: {len(cases)} cases" + (f" ({blender} with Blender's own answer)" if blender else "")
        return grade
    first = next(k for k, r in enumerate(results) if not r.passed)
    case, result = cases[first], results[first]
    grade.hints = [] if step == "pipeline" else known_mistakes(step, cases, results)
    lines = [f"FAIL: {grade.right} of {len(cases)} cases right; the first wrong one: {case.label}",
             f"  inputs:   {format_args(case)}",
             f"  expected: {format_answer(case.step, case.expected)}"
             + (f"   (or {', '.join(format_answer(case.step, a) for a in case.accepted)}: a boundary)"
                if case.accepted else "")]
    if case.blender is not None:
        lines.append(f"  Blender ({case.blender[0]}): {format_blender(case)}")
    lines.append(f"  yours:    {_yours(case, result)}")
    lines.append(f"  why:      {result.why}")
    lines += [f"  hint: {h}" for h in grade.hints]
    grade.output = "\n".join(lines)
    return grade


# --- writing numbers -------------------------------------------------------------------------------

def _num(x):
    x = float(x)
    return repr(int(x)) if x == int(x) and abs(x) < 1e15 else repr(x)


def _vecs(v):
    return "(" + ", ".join(_num(x) for x in np.asarray(v, dtype=float).ravel()) + ")"


def format_value(x):
    if isinstance(x, dict):  # one of pick's objects
        tris = np.asarray(x["triangles"])
        kind = next((f"{KIND_NAMES[k]} ({len(tris)} triangles)" for k in KINDS
                     if _mesh_triangles(k).shape == tris.shape and np.array_equal(_mesh_triangles(k), tris)),
                    f"{len(tris)} triangles")
        return (f"{{world: {_matrix(x['world'])}, {kind}, centre {_vecs(x['centre'])}, radius "
                f"{_num(x['radius'])}, box {_vecs(x['box_min'])} to {_vecs(x['box_max'])}}}")
    if isinstance(x, list):
        return "[" + ", ".join(format_value(o) for o in x) + "]"
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return _num(a)
    if a.ndim == 2:
        return _matrix(a)
    return _vecs(a)


def _matrix(m):
    return "[" + ", ".join(_vecs(row) for row in np.asarray(m, dtype=float)) + "]"


def format_args(case):
    params = (("x_s", "y_s", "w", "h", "n", "m11", "m22", "u", "v", "n_axis", "eye", "objects")
              if case.step == "pipeline" else CONTRACT[case.step].params)
    return ", ".join(f"{p} = {format_value(a)}" for p, a in zip(params, case.args, strict=True))


def format_answer(step, answer):
    if answer is None:
        return "None"
    if step in ("ray_sphere", "ray_aabb"):
        return _num(answer)
    if step in ("ball_point", "axis_to_object"):
        return _vecs(answer)
    if step in ("pick", "pipeline"):
        return f"(index {answer[0]}, t = {_num(answer[1])})"
    if step == "ray_triangle":
        return "(t, u, v, w) = " + _vecs(answer)
    return "(" + ", ".join(format_value(a) for a in answer) + ")"


def format_raw(raw):
    try:
        return json.dumps(raw)
    except (TypeError, ValueError):
        return repr(raw)


def format_blender(case):
    what, theirs, _ = case.blender
    if theirs is None:
        return "no hit"
    if case.step in ("pick", "pipeline"):
        return f"object {theirs[0]} at {_vecs(theirs[1])}"
    if case.step == "ray_triangle":
        return f"the hit point {_vecs(theirs)}"
    if case.step == "camera_ray":
        return f"the direction {_vecs(theirs)} (unit)"
    return format_value(theirs) if not isinstance(theirs, tuple) else "(" + ", ".join(map(format_value, theirs)) + ")"


# --- the whole grade -------------------------------------------------------------------------------

def grade_all(cases, outcomes):
    """Every step's grade, in the contract's order (the steps in ``cases``), ``cases`` a dict step ->
    list of Case and ``outcomes`` step -> the child's outcome."""
    return [grade_step(step, cases[step], outcomes[step], 0.0 if step == "pipeline" else POINTS)
            for step in [*STEPS, "pipeline"] if step in cases]


def report_text(grades, file):
    lines = [f"Pickball exercise: {file}", ""]
    width = max(len(g.step) for g in grades)
    for g in grades:
        head, _, rest = g.output.partition("\n")
        label = "pipeline" if g.step == "pipeline" else g.step
        lines.append(f"{label:<{width}}  {head}")
        if rest:
            lines += ["  " + line for line in rest.split("\n")]
    total = sum(g.score for g in grades)
    top = sum(g.max_score for g in grades)
    lines += ["", f"score: {_num(total)} / {_num(top)}"]
    return "\n".join(lines) + "\n"


def gradescope(grades):
    """Gradescope's autograder results (results.json): the score and one test per step."""
    return {
        "score": sum(g.score for g in grades),
        "tests": [{"name": g.name, "score": g.score, "max_score": g.max_score, "output": g.output}
                  for g in grades],
    }


# =================================================================================================
# encoding cases for the child process (plain JSON), and running a step on a loaded module
# =================================================================================================

def encode(value):
    """A case's arguments as JSON-able data (``decode`` is the child's; arrays are tagged)."""
    if isinstance(value, dict):
        return {"dict": {k: encode(v) for k, v in value.items()}}
    if isinstance(value, (list, tuple)):
        return {"list": [encode(v) for v in value]}
    if isinstance(value, np.ndarray):
        return {"array": value.tolist()}
    return float(value)


def decode(value):
    if isinstance(value, dict):
        if "array" in value:
            return np.array(value["array"], dtype=float)
        if "list" in value:
            return [decode(v) for v in value["list"]]
        return {k: decode(v) for k, v in value["dict"].items()}
    return value


def child_request(cases):
    """What the child process is sent: per step, its cases' arguments."""
    return {step: [encode(list(c.args)) for c in cs] for step, cs in cases.items()}


def run_case(module, step, args):
    """One case on the student's loaded module, in the child process: {"ok": plain} or {"error":
    its message and the line of the student's file it came from}."""
    try:
        if step == "pipeline":
            x_s, y_s, w, h, n, m11, m22, u, v, n_axis, eye, objects = args
            start_c, direction_c = module.camera_ray(x_s, y_s, w, h, n, m11, m22)
            s_w, d_w = module.camera_to_world(np.asarray(start_c, dtype=float), np.asarray(direction_c, dtype=float),
                                              u, v, n_axis, eye)
            value = module.pick(np.asarray(s_w, dtype=float), np.asarray(d_w, dtype=float), objects)
            return {"ok": to_plain(value), "ray": [to_plain(s_w), to_plain(d_w)]}
        return {"ok": to_plain(getattr(module, step)(*args))}
    except Exception as exc:  # (the student's code: anything it raises is its answer)
        return {"error": describe_exception(exc, getattr(module, "__file__", None))}


def describe_exception(exc, file=None):
    """"ValueError: math domain error (line 42)": the exception and the line of ``file`` (the
    student's) nearest to where it was raised."""
    line = None
    for frame in traceback.extract_tb(exc.__traceback__):
        if file is not None and frame.filename == file:
            line = frame.lineno
    text = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return text + (f" (line {line})" if line is not None else "")


# =================================================================================================
# viewport: a student's step called with a fallback
# =================================================================================================

def import_failure(exc, file):
    """Why the student's ``file`` did not import: (message, line of the file or None).  A syntax
    error names its own line; another exception the file's last line in its traceback."""
    if isinstance(exc, SyntaxError) and exc.filename and os.path.abspath(exc.filename) == os.path.abspath(file):
        return f"{type(exc).__name__}: {exc.msg}", exc.lineno
    line = None
    for frame in traceback.extract_tb(exc.__traceback__):
        if os.path.abspath(frame.filename) == os.path.abspath(file):
            line = frame.lineno
    return (f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__), line


def load_student(path, name="pickball_exercise"):
    """The student's file imported as module ``name`` (in this process: the viewport's, for
    ``call_step``; the grader imports it only in its child process): (module, None), or (None,
    "FILE, line N: the message") when it does not import.  Helper modules beside the file are
    not found here (the add-on leaves Python's module search path alone); the grader's child
    finds them."""
    path = os.path.abspath(path)
    module = types.ModuleType(name)
    module.__file__ = path
    old = sys.modules.get(name)
    sys.modules[name] = module  # (a dataclass in the file looks its module up there)
    try:
        with open(path, "rb") as f:  # (compiled here: no __pycache__ is written beside the file)
            code = compile(importlib.util.decode_source(f.read()), path, "exec")
        exec(code, module.__dict__)
    except BaseException as exc:  # (the student's code: whatever it raises is the reason)
        if old is None:
            sys.modules.pop(name, None)
        else:
            sys.modules[name] = old
        if not isinstance(exc, Exception):  # (SystemExit, a time limit, Ctrl-C: the caller's to say)
            raise
        message, line = import_failure(exc, path)
        return None, f"{path}{f', line {line}' if line else ''}: {message}"
    return module, None


@dataclass(frozen=True)
class StepCall:
    """What ``call_step`` gives: the answer to use, and whose it is; ``failure`` says why the
    student's was not used (None when it was)."""
    answer: object
    student: bool
    failure: str | None = None


def call_step(module, step, *args, fallback=True):
    """The student's ``step`` on ``args`` (in the contract's form), or why not: a missing step, one
    that raises, or returns a wrong shape or NaN.  With ``fallback`` the reference's answer is
    given in its place, so a click always has one.  (In-process: a viewport click cannot wait for a
    child process; a step that hangs hangs the click: the grader is where hangs are caught.)"""
    if step not in CONTRACT:
        raise ValueError(f"no step {step!r}")
    failure = None
    function = getattr(module, step, None) if module is not None else None
    if not callable(function):
        failure = f"{step} is missing"
    else:
        try:
            with np.errstate(all="ignore"):
                raw = function(*args)
        except Exception as exc:  # (the student's code: anything it raises costs this call only)
            failure = f"{step}: {describe_exception(exc, getattr(module, '__file__', None))}"
        else:
            answer, why = check_answer(step, to_plain(raw))
            if why is None:
                return StepCall(answer, True)
            failure = f"{step}: {why}"
    if not fallback:
        return StepCall(None, False, failure)
    return StepCall(REFERENCE[step](*args), False, failure)
