# SPDX-License-Identifier: GPL-3.0-or-later
"""The one place where Blender's conventions meet the lecture's.

=====================  =====================================  =====================================
                       Blender (what Pickball computes in)    the lecture (how the slides write it)
=====================  =====================================  =====================================
vectors                column vectors, ``M @ v``              row vectors, ``v M``  (so M_lecture = M.T)
handedness             right-handed                           left-handed
camera looks down      −Z  (near plane at z = −n)             +z  (near plane at z = +n)
NDC depth              z in [−1, 1]                           z in [0, 1]
screen / region y      region: origin bottom-left, y up       screen: origin top-left, y down
=====================  =====================================  =====================================

Every step of the pipeline works in Blender's frame; these functions convert at the edges (the
screen point coming in, the numbers the teaching report shows) and nowhere else.

Pixel coordinates are continuous: pixel ``i`` covers ``[i, i + 1)`` and its centre is ``i + 0.5``,
for the lecture's screen (x_s, y_s) and Blender's region coordinates alike, so
``y_s = h - y_region`` exactly (no half-pixel shift).
"""

import numpy as np

#: Blender camera space -> lecture camera space: negate z (a reflection, which is why the two
#: frames differ in handedness).  Its own inverse.
FLIP_Z = np.diag([1.0, 1.0, -1.0])

#: FLIP_Z for homogeneous coordinates (x, y, z, w).
FLIP_Z4 = np.diag([1.0, 1.0, -1.0, 1.0])

#: Blender's clip coordinates (NDC z in [−1, 1]) -> the lecture's (z in [0, 1]): z' = (z + w) / 2,
#: so that after the division by w, z'/w = (z/w + 1) / 2.  For column vectors (``DEPTH_01 @ clip``).
DEPTH_01 = np.array([
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.5, 0.5],
    [0.0, 0.0, 0.0, 1.0],
])


def screen_from_region(x_region, y_region, height):
    """Blender region coordinates (origin bottom-left, y up) -> lecture screen (x_s, y_s), y down."""
    return np.asarray(x_region, dtype=float), height - np.asarray(y_region, dtype=float)


def region_from_screen(x_s, y_s, height):
    """Lecture screen (x_s, y_s), origin top-left, y down -> Blender region coordinates."""
    return np.asarray(x_s, dtype=float), height - np.asarray(y_s, dtype=float)


def lecture_from_blender_camera(v):
    """A point or vector in Blender camera space (looks down −Z) -> lecture camera space (+z)."""
    return np.asarray(v, dtype=float) @ FLIP_Z


def blender_from_lecture_camera(v):
    """A point or vector in lecture camera space (looks down +z) -> Blender camera space (−Z)."""
    return np.asarray(v, dtype=float) @ FLIP_Z


def row_from_column(matrix):
    """Blender's column-vector matrix (``M @ v``) -> the slides' row-vector form (``v M``)."""
    return np.asarray(matrix, dtype=float).T


def _flip(size):
    return FLIP_Z if size == 3 else FLIP_Z4


def lecture_from_blender_axis(axis):
    """A rotation axis (a cross product, a pseudo-vector) in Blender camera space -> the same
    rotation's axis in lecture camera space: (−a_x, −a_y, a_z), with the same angle.

    Under the reflection FLIP_Z a cross product picks up the reflection's determinant, −1:
    (F x) × (F y) = −F (x × y).  So the lecture's own formula, v_i × v_{i+1} on the ball vectors
    written in its camera space (F v), gives −F a, and the rotation matrix about −F a by θ is
    F R(a, θ) F, the same rotation seen in the lecture's frame.  Its own inverse."""
    return -(np.asarray(axis, dtype=float) @ FLIP_Z)


def lecture_world_to_camera(matrix):
    """A Blender matrix that ends in camera space (M_view, its rotation R; 3 × 3 or 4 × 4) -> the
    slides' row-vector matrix ending in the lecture's camera space: (F M)ᵀ."""
    m = np.asarray(matrix, dtype=float)
    return (_flip(len(m)) @ m).T


def lecture_camera_to_world(matrix):
    """A Blender matrix that starts in camera space (M_view⁻¹, R⁻¹ = Rᵀ; 3 × 3 or 4 × 4) -> the
    slides' row-vector matrix starting in the lecture's camera space: (M F)ᵀ.  Its rows are the
    camera's axes u, v, n in world space (n the direction it looks in: Blender's −Z axis) and,
    for M_view⁻¹, EYE: the slide's R⁻¹T⁻¹."""
    m = np.asarray(matrix, dtype=float)
    return (m @ _flip(len(m))).T


def lecture_projection_from_blender(projection):
    """Blender's OpenGL projection (column vectors, camera −Z, NDC z in [−1, 1]) -> the slides'
    form (row vectors, camera +z, z in [0, 1]): (DEPTH_01 · P · FLIP_Z4)ᵀ.

    For a symmetric perspective frustum this is ``lecture_projection(m11, m22, n, f)`` exactly.
    A lens shift / camera-view offset (Blender's P[0, 2], P[1, 2]) appears as −P[0, 2], −P[1, 2]
    in the third row (the camera's z row: in the lecture's frame z_c = −z_Blender); an
    orthographic projection keeps its offsets in the bottom row and has w = 1."""
    return (DEPTH_01 @ np.asarray(projection, dtype=float) @ FLIP_Z4).T


def lecture_clip_from_blender(clip):
    """Clip coordinates (x, y, z, w) of a point, Blender's -> the lecture's (z in [0, 1] after the
    division): ``DEPTH_01 @ clip``.  x, y and w are unchanged."""
    return np.asarray(clip, dtype=float) @ DEPTH_01.T


def blender_viewport(w, h):
    """The viewport transform in Blender's form, column vectors: NDC (x, y, z in [−1, 1]) ->
    region pixels (origin bottom-left, y up) and depth in [0, 1] (glViewport and glDepthRange's
    defaults).  The lecture's ``lecture_viewport`` sends the same point to (x, h − y)."""
    return np.array([
        [w / 2.0, 0.0, 0.0, w / 2.0],
        [0.0, h / 2.0, 0.0, h / 2.0],
        [0.0, 0.0, 0.5, 0.5],
        [0.0, 0.0, 0.0, 1.0],
    ])


def lecture_projection(m11, m22, n, f):
    """The slides' perspective projection matrix, row-vector form, camera +z, depth in [0, 1].

    "(x_c, y_c, n, 1) [[m11,0,0,0],[0,m22,0,0],[0,0,f/(f−n),1],[0,0,−fn/(f−n),0]]"
    """
    return np.array([
        [m11, 0.0, 0.0, 0.0],
        [0.0, m22, 0.0, 0.0],
        [0.0, 0.0, f / (f - n), 1.0],
        [0.0, 0.0, -f * n / (f - n), 0.0],
    ])


def lecture_viewport(w, h):
    """The slides' viewport matrix, row-vector form: NDC (x, y in [−1, 1], z in [0, 1]) -> screen
    with y down.  "[[w/2,0,0,0],[0,−h/2,0,0],[0,0,1/2,0],[w/2,h/2,0,1]]"  (the slide's z scale is
    kept as printed; it plays no part in picking, which only uses x and y)."""
    return np.array([
        [w / 2.0, 0.0, 0.0, 0.0],
        [0.0, -h / 2.0, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [w / 2.0, h / 2.0, 0.0, 1.0],
    ])
