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
