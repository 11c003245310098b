# SPDX-License-Identifier: GPL-3.0-or-later
"""The Utah teapot, from Martin Newell's Bézier patch data, tessellated with numpy (no bpy).

The data: 32 bicubic patches, each 16 indices into 306 control points, z up, the bottom at z = 0
and the knob's top at z = 3.15 (Jim Blinn's proportions, as everyone uses them).  The numbers are
those of the classic distribution (Steve Baker's ``teaset.tgz``, http://www.sjbaker.org/teapot/,
from Newell's 1975 data), as carried with 0-based indices by
``markkilgard/opengl4_examples: tessellation/teapot.cpp``; three.js's ``TeapotGeometry.js``
carries the same patches over a de-duplicated list of 290 points (and turns the result to y-up
at the end; these data are z-up, Blender's up, so the teapot stands as it is).  Four of the 306
points (0-based 204, 205, 215, 222: the knob's pole nudged by 0.002) are used by no patch: that
is the data as distributed.

``tessellate(n)`` evaluates each patch on an (n + 1) × (n + 1) grid of (u, v) by the Bernstein
basis, welds the points patches share (their common edges evaluate to the same points up to
rounding; a patch edge whose four control points coincide, at the lid's knob and the bottom's
centre, evaluates to one point), and returns the vertices and faces ready for
``Mesh.from_pydata`` or ``foreach_set``: a grid cell is a quad, or a triangle where welding
merged two of its corners (at the poles), or nothing where it collapsed further.
"""

from dataclasses import dataclass

import numpy as np

#: 32 patches × 16 control-point indices (0-based), row-major: index [4 i + j] is P_ij.
#: Rim 0–3, body 4–11, handle 12–15, spout 16–19, lid 20–27, bottom 28–31.
PATCHES = np.array([
    [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15],
    [3, 16, 17, 18, 7, 19, 20, 21, 11, 22, 23, 24, 15, 25, 26, 27],
    [18, 28, 29, 30, 21, 31, 32, 33, 24, 34, 35, 36, 27, 37, 38, 39],
    [30, 40, 41, 0, 33, 42, 43, 4, 36, 44, 45, 8, 39, 46, 47, 12],
    [12, 13, 14, 15, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59],
    [15, 25, 26, 27, 51, 60, 61, 62, 55, 63, 64, 65, 59, 66, 67, 68],
    [27, 37, 38, 39, 62, 69, 70, 71, 65, 72, 73, 74, 68, 75, 76, 77],
    [39, 46, 47, 12, 71, 78, 79, 48, 74, 80, 81, 52, 77, 82, 83, 56],
    [56, 57, 58, 59, 84, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95],
    [59, 66, 67, 68, 87, 96, 97, 98, 91, 99, 100, 101, 95, 102, 103, 104],
    [68, 75, 76, 77, 98, 105, 106, 107, 101, 108, 109, 110, 104, 111, 112, 113],
    [77, 82, 83, 56, 107, 114, 115, 84, 110, 116, 117, 88, 113, 118, 119, 92],
    [120, 121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135],
    [123, 136, 137, 120, 127, 138, 139, 124, 131, 140, 141, 128, 135, 142, 143, 132],
    [132, 133, 134, 135, 144, 145, 146, 147, 148, 149, 150, 151, 68, 152, 153, 154],
    [135, 142, 143, 132, 147, 155, 156, 144, 151, 157, 158, 148, 154, 159, 160, 68],
    [161, 162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176],
    [164, 177, 178, 161, 168, 179, 180, 165, 172, 181, 182, 169, 176, 183, 184, 173],
    [173, 174, 175, 176, 185, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196],
    [176, 183, 184, 173, 188, 197, 198, 185, 192, 199, 200, 189, 196, 201, 202, 193],
    [203, 203, 203, 203, 206, 207, 208, 209, 210, 210, 210, 210, 211, 212, 213, 214],
    [203, 203, 203, 203, 209, 216, 217, 218, 210, 210, 210, 210, 214, 219, 220, 221],
    [203, 203, 203, 203, 218, 223, 224, 225, 210, 210, 210, 210, 221, 226, 227, 228],
    [203, 203, 203, 203, 225, 229, 230, 206, 210, 210, 210, 210, 228, 231, 232, 211],
    [211, 212, 213, 214, 233, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244],
    [214, 219, 220, 221, 236, 245, 246, 247, 240, 248, 249, 250, 244, 251, 252, 253],
    [221, 226, 227, 228, 247, 254, 255, 256, 250, 257, 258, 259, 253, 260, 261, 262],
    [228, 231, 232, 211, 256, 263, 264, 233, 259, 265, 266, 237, 262, 267, 268, 241],
    [269, 269, 269, 269, 278, 279, 280, 281, 274, 275, 276, 277, 270, 271, 272, 273],
    [269, 269, 269, 269, 281, 288, 289, 290, 277, 285, 286, 287, 273, 282, 283, 284],
    [269, 269, 269, 269, 290, 297, 298, 299, 287, 294, 295, 296, 284, 291, 292, 293],
    [269, 269, 269, 269, 299, 304, 305, 278, 296, 302, 303, 274, 293, 300, 301, 270],
], dtype=np.int32)

#: The 306 control points (x, y, z), z up.
VERTICES = np.array([
    (1.4, 0.0, 2.4), (1.4, -0.784, 2.4), (0.784, -1.4, 2.4), (0.0, -1.4, 2.4),
    (1.3375, 0.0, 2.53125), (1.3375, -0.749, 2.53125), (0.749, -1.3375, 2.53125), (0.0, -1.3375, 2.53125),
    (1.4375, 0.0, 2.53125), (1.4375, -0.805, 2.53125), (0.805, -1.4375, 2.53125), (0.0, -1.4375, 2.53125),
    (1.5, 0.0, 2.4), (1.5, -0.84, 2.4), (0.84, -1.5, 2.4), (0.0, -1.5, 2.4),
    (-0.784, -1.4, 2.4), (-1.4, -0.784, 2.4), (-1.4, 0.0, 2.4),
    (-0.749, -1.3375, 2.53125), (-1.3375, -0.749, 2.53125), (-1.3375, 0.0, 2.53125),
    (-0.805, -1.4375, 2.53125), (-1.4375, -0.805, 2.53125), (-1.4375, 0.0, 2.53125),
    (-0.84, -1.5, 2.4), (-1.5, -0.84, 2.4), (-1.5, 0.0, 2.4),
    (-1.4, 0.784, 2.4), (-0.784, 1.4, 2.4), (0.0, 1.4, 2.4),
    (-1.3375, 0.749, 2.53125), (-0.749, 1.3375, 2.53125), (0.0, 1.3375, 2.53125),
    (-1.4375, 0.805, 2.53125), (-0.805, 1.4375, 2.53125), (0.0, 1.4375, 2.53125),
    (-1.5, 0.84, 2.4), (-0.84, 1.5, 2.4), (0.0, 1.5, 2.4),
    (0.784, 1.4, 2.4), (1.4, 0.784, 2.4),
    (0.749, 1.3375, 2.53125), (1.3375, 0.749, 2.53125),
    (0.805, 1.4375, 2.53125), (1.4375, 0.805, 2.53125),
    (0.84, 1.5, 2.4), (1.5, 0.84, 2.4),
    (1.75, 0.0, 1.875), (1.75, -0.98, 1.875), (0.98, -1.75, 1.875), (0.0, -1.75, 1.875),
    (2.0, 0.0, 1.35), (2.0, -1.12, 1.35), (1.12, -2.0, 1.35), (0.0, -2.0, 1.35),
    (2.0, 0.0, 0.9), (2.0, -1.12, 0.9), (1.12, -2.0, 0.9), (0.0, -2.0, 0.9),
    (-0.98, -1.75, 1.875), (-1.75, -0.98, 1.875), (-1.75, 0.0, 1.875),
    (-1.12, -2.0, 1.35), (-2.0, -1.12, 1.35), (-2.0, 0.0, 1.35),
    (-1.12, -2.0, 0.9), (-2.0, -1.12, 0.9), (-2.0, 0.0, 0.9),
    (-1.75, 0.98, 1.875), (-0.98, 1.75, 1.875), (0.0, 1.75, 1.875),
    (-2.0, 1.12, 1.35), (-1.12, 2.0, 1.35), (0.0, 2.0, 1.35),
    (-2.0, 1.12, 0.9), (-1.12, 2.0, 0.9), (0.0, 2.0, 0.9),
    (0.98, 1.75, 1.875), (1.75, 0.98, 1.875),
    (1.12, 2.0, 1.35), (2.0, 1.12, 1.35),
    (1.12, 2.0, 0.9), (2.0, 1.12, 0.9),
    (2.0, 0.0, 0.45), (2.0, -1.12, 0.45), (1.12, -2.0, 0.45), (0.0, -2.0, 0.45),
    (1.5, 0.0, 0.225), (1.5, -0.84, 0.225), (0.84, -1.5, 0.225), (0.0, -1.5, 0.225),
    (1.5, 0.0, 0.15), (1.5, -0.84, 0.15), (0.84, -1.5, 0.15), (0.0, -1.5, 0.15),
    (-1.12, -2.0, 0.45), (-2.0, -1.12, 0.45), (-2.0, 0.0, 0.45),
    (-0.84, -1.5, 0.225), (-1.5, -0.84, 0.225), (-1.5, 0.0, 0.225),
    (-0.84, -1.5, 0.15), (-1.5, -0.84, 0.15), (-1.5, 0.0, 0.15),
    (-2.0, 1.12, 0.45), (-1.12, 2.0, 0.45), (0.0, 2.0, 0.45),
    (-1.5, 0.84, 0.225), (-0.84, 1.5, 0.225), (0.0, 1.5, 0.225),
    (-1.5, 0.84, 0.15), (-0.84, 1.5, 0.15), (0.0, 1.5, 0.15),
    (1.12, 2.0, 0.45), (2.0, 1.12, 0.45),
    (0.84, 1.5, 0.225), (1.5, 0.84, 0.225),
    (0.84, 1.5, 0.15), (1.5, 0.84, 0.15),
    (-1.6, 0.0, 2.025), (-1.6, -0.3, 2.025), (-1.5, -0.3, 2.25), (-1.5, 0.0, 2.25),
    (-2.3, 0.0, 2.025), (-2.3, -0.3, 2.025), (-2.5, -0.3, 2.25), (-2.5, 0.0, 2.25),
    (-2.7, 0.0, 2.025), (-2.7, -0.3, 2.025), (-3.0, -0.3, 2.25), (-3.0, 0.0, 2.25),
    (-2.7, 0.0, 1.8), (-2.7, -0.3, 1.8), (-3.0, -0.3, 1.8), (-3.0, 0.0, 1.8),
    (-1.5, 0.3, 2.25), (-1.6, 0.3, 2.025), (-2.5, 0.3, 2.25), (-2.3, 0.3, 2.025),
    (-3.0, 0.3, 2.25), (-2.7, 0.3, 2.025), (-3.0, 0.3, 1.8), (-2.7, 0.3, 1.8),
    (-2.7, 0.0, 1.575), (-2.7, -0.3, 1.575), (-3.0, -0.3, 1.35), (-3.0, 0.0, 1.35),
    (-2.5, 0.0, 1.125), (-2.5, -0.3, 1.125), (-2.65, -0.3, 0.9375), (-2.65, 0.0, 0.9375),
    (-2.0, -0.3, 0.9), (-1.9, -0.3, 0.6), (-1.9, 0.0, 0.6),
    (-3.0, 0.3, 1.35), (-2.7, 0.3, 1.575), (-2.65, 0.3, 0.9375), (-2.5, 0.3, 1.125),
    (-1.9, 0.3, 0.6), (-2.0, 0.3, 0.9),
    (1.7, 0.0, 1.425), (1.7, -0.66, 1.425), (1.7, -0.66, 0.6), (1.7, 0.0, 0.6),
    (2.6, 0.0, 1.425), (2.6, -0.66, 1.425), (3.1, -0.66, 0.825), (3.1, 0.0, 0.825),
    (2.3, 0.0, 2.1), (2.3, -0.25, 2.1), (2.4, -0.25, 2.025), (2.4, 0.0, 2.025),
    (2.7, 0.0, 2.4), (2.7, -0.25, 2.4), (3.3, -0.25, 2.4), (3.3, 0.0, 2.4),
    (1.7, 0.66, 0.6), (1.7, 0.66, 1.425), (3.1, 0.66, 0.825), (2.6, 0.66, 1.425),
    (2.4, 0.25, 2.025), (2.3, 0.25, 2.1), (3.3, 0.25, 2.4), (2.7, 0.25, 2.4),
    (2.8, 0.0, 2.475), (2.8, -0.25, 2.475), (3.525, -0.25, 2.49375), (3.525, 0.0, 2.49375),
    (2.9, 0.0, 2.475), (2.9, -0.15, 2.475), (3.45, -0.15, 2.5125), (3.45, 0.0, 2.5125),
    (2.8, 0.0, 2.4), (2.8, -0.15, 2.4), (3.2, -0.15, 2.4), (3.2, 0.0, 2.4),
    (3.525, 0.25, 2.49375), (2.8, 0.25, 2.475), (3.45, 0.15, 2.5125), (2.9, 0.15, 2.475),
    (3.2, 0.15, 2.4), (2.8, 0.15, 2.4),
    (0.0, 0.0, 3.15), (0.0, -0.002, 3.15), (0.002, 0.0, 3.15),
    (0.8, 0.0, 3.15), (0.8, -0.45, 3.15), (0.45, -0.8, 3.15), (0.0, -0.8, 3.15),
    (0.0, 0.0, 2.85),
    (0.2, 0.0, 2.7), (0.2, -0.112, 2.7), (0.112, -0.2, 2.7), (0.0, -0.2, 2.7),
    (-0.002, 0.0, 3.15), (-0.45, -0.8, 3.15), (-0.8, -0.45, 3.15), (-0.8, 0.0, 3.15),
    (-0.112, -0.2, 2.7), (-0.2, -0.112, 2.7), (-0.2, 0.0, 2.7),
    (0.0, 0.002, 3.15), (-0.8, 0.45, 3.15), (-0.45, 0.8, 3.15), (0.0, 0.8, 3.15),
    (-0.2, 0.112, 2.7), (-0.112, 0.2, 2.7), (0.0, 0.2, 2.7),
    (0.45, 0.8, 3.15), (0.8, 0.45, 3.15),
    (0.112, 0.2, 2.7), (0.2, 0.112, 2.7),
    (0.4, 0.0, 2.55), (0.4, -0.224, 2.55), (0.224, -0.4, 2.55), (0.0, -0.4, 2.55),
    (1.3, 0.0, 2.55), (1.3, -0.728, 2.55), (0.728, -1.3, 2.55), (0.0, -1.3, 2.55),
    (1.3, 0.0, 2.4), (1.3, -0.728, 2.4), (0.728, -1.3, 2.4), (0.0, -1.3, 2.4),
    (-0.224, -0.4, 2.55), (-0.4, -0.224, 2.55), (-0.4, 0.0, 2.55),
    (-0.728, -1.3, 2.55), (-1.3, -0.728, 2.55), (-1.3, 0.0, 2.55),
    (-0.728, -1.3, 2.4), (-1.3, -0.728, 2.4), (-1.3, 0.0, 2.4),
    (-0.4, 0.224, 2.55), (-0.224, 0.4, 2.55), (0.0, 0.4, 2.55),
    (-1.3, 0.728, 2.55), (-0.728, 1.3, 2.55), (0.0, 1.3, 2.55),
    (-1.3, 0.728, 2.4), (-0.728, 1.3, 2.4), (0.0, 1.3, 2.4),
    (0.224, 0.4, 2.55), (0.4, 0.224, 2.55),
    (0.728, 1.3, 2.55), (1.3, 0.728, 2.55),
    (0.728, 1.3, 2.4), (1.3, 0.728, 2.4),
    (0.0, 0.0, 0.0),
    (1.5, 0.0, 0.15), (1.5, 0.84, 0.15), (0.84, 1.5, 0.15), (0.0, 1.5, 0.15),
    (1.5, 0.0, 0.075), (1.5, 0.84, 0.075), (0.84, 1.5, 0.075), (0.0, 1.5, 0.075),
    (1.425, 0.0, 0.0), (1.425, 0.798, 0.0), (0.798, 1.425, 0.0), (0.0, 1.425, 0.0),
    (-0.84, 1.5, 0.15), (-1.5, 0.84, 0.15), (-1.5, 0.0, 0.15),
    (-0.84, 1.5, 0.075), (-1.5, 0.84, 0.075), (-1.5, 0.0, 0.075),
    (-0.798, 1.425, 0.0), (-1.425, 0.798, 0.0), (-1.425, 0.0, 0.0),
    (-1.5, -0.84, 0.15), (-0.84, -1.5, 0.15), (0.0, -1.5, 0.15),
    (-1.5, -0.84, 0.075), (-0.84, -1.5, 0.075), (0.0, -1.5, 0.075),
    (-1.425, -0.798, 0.0), (-0.798, -1.425, 0.0), (0.0, -1.425, 0.0),
    (0.84, -1.5, 0.15), (1.5, -0.84, 0.15),
    (0.84, -1.5, 0.075), (1.5, -0.84, 0.075),
    (0.798, -1.425, 0.0), (1.425, -0.798, 0.0),
], dtype=np.float64)

#: Which part each patch belongs to (for colouring and the tests).
PARTS = {"rim": range(0, 4), "body": range(4, 12), "handle": range(12, 16), "spout": range(16, 20),
         "lid": range(20, 28), "bottom": range(28, 32)}

#: Points closer than this (in the data's units: the teapot is 3.15 high) are one vertex.
WELD = 1e-6


def bernstein(t):
    """The cubic Bernstein basis at parameters t (...,): B_k(t) = C(3, k) t^k (1 − t)^(3 − k),
    k = 0..3, as (..., 4)."""
    t = np.asarray(t, dtype=np.float64)
    s = 1.0 - t
    return np.stack([s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t], axis=-1)


def control_points(patch=None):
    """The 4 × 4 control points of one patch (4, 4, 3), or of all 32 (32, 4, 4, 3)."""
    idx = PATCHES if patch is None else PATCHES[patch]
    return VERTICES[idx].reshape(idx.shape[:-1] + (4, 4, 3))


def evaluate(patch, u, v):
    """The bicubic patch at (u, v): Σ_i Σ_j B_i(u) B_j(v) P_ij, P_ij = control point [4 i + j].
    u and v broadcast; the result is (..., 3)."""
    p = control_points(patch)
    bu, bv = bernstein(u), bernstein(v)
    bu, bv = np.broadcast_arrays(bu, bv)
    return np.einsum("...i,...j,ijc->...c", bu, bv, p)


def grid(n):
    """Every patch on an (n + 1) × (n + 1) grid of (u, v) = (i/n, j/n): (32, n + 1, n + 1, 3)."""
    t = np.linspace(0.0, 1.0, n + 1)
    b = bernstein(t)  # (n + 1, 4)
    return np.einsum("ai,bj,pijc->pabc", b, b, control_points())


@dataclass(frozen=True)
class Tessellation:
    vertices: np.ndarray      # (V, 3) float64, z up
    quads: np.ndarray         # (Q, 4) vertex indices
    triangles: np.ndarray     # (T, 3) vertex indices (the grid cells at the poles)
    quad_patch: np.ndarray    # (Q,) the patch each quad comes from
    triangle_patch: np.ndarray  # (T,)

    @property
    def faces(self):
        """Quads then triangles, as lists (for ``Mesh.from_pydata``)."""
        return [list(map(int, q)) for q in self.quads] + [list(map(int, t)) for t in self.triangles]

    @property
    def face_patch(self):
        return np.concatenate([self.quad_patch, self.triangle_patch])

    def loops(self):
        """(loop_start, loop_total, corner vertices) of the faces, quads first, for
        ``foreach_set`` on ``Mesh.polygons`` and ``Mesh.loops``."""
        total = np.r_[np.full(len(self.quads), 4), np.full(len(self.triangles), 3)].astype(np.int32)
        start = np.r_[0, np.cumsum(total)[:-1]].astype(np.int32)
        corners = np.r_[self.quads.ravel(), self.triangles.ravel()].astype(np.int32)
        return start, total, corners

    def edges(self):
        """Every face edge as a sorted vertex pair (E, 2), with repeats (one per face using it)."""
        e = [np.stack([f, np.roll(f, -1, axis=1)], axis=-1).reshape(-1, 2) for f in (self.quads, self.triangles)]
        return np.sort(np.concatenate(e), axis=1)

    def boundary_edges(self):
        """The edges only one face uses (where the surface is open): (B, 2)."""
        pairs, counts = np.unique(self.edges(), axis=0, return_counts=True)
        return pairs[counts == 1]

    def triangulated(self):
        """All faces as triangles (a quad along its 0–2 diagonal): (T, 3)."""
        q = self.quads
        return np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]], self.triangles])


def tessellate(n=8, weld=WELD):
    """The teapot as a mesh: each patch on an n × n grid of cells, shared points welded.

    Faces are wound so that their normals (right-hand rule) point out of the teapot.  Newell's
    patches all run the same way (adjacent patches cross their shared edges in opposite
    directions, as ``tests/test_demo.py`` checks), so one sign fits all: the winding (u, v) gives
    (grid cell (i, j), (i, j+1), (i+1, j+1), (i+1, j)), turned over if the enclosed volume comes
    out negative.  Returns a ``Tessellation``.
    """
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    pts = grid(n)                                   # (32, n+1, n+1, 3)
    flat = pts.reshape(-1, 3)
    key = np.round(flat / weld).astype(np.int64)    # weld: one vertex per rounded position
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    # keep the vertices in the order they first appear (patch by patch): stable numbering
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    vertex_of = rank[inverse].reshape(32, n + 1, n + 1)
    vertices = flat[first[order]]

    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()
    quads, quad_patch, tris, tri_patch = [], [], [], []
    for p in range(32):
        vid = vertex_of[p]
        cells = np.stack([vid[i, j], vid[i, j + 1], vid[i + 1, j + 1], vid[i + 1, j]], axis=1)
        for cell in cells:
            distinct = [c for k, c in enumerate(cell) if c != cell[k - 1]]  # repeats dropped (cyclic)
            if len(distinct) == 4 and len(set(distinct)) == 4:
                quads.append(distinct)
                quad_patch.append(p)
            elif len(distinct) == 3 and len(set(distinct)) == 3:
                tris.append(distinct)
                tri_patch.append(p)
    quads = np.array(quads, dtype=np.int32).reshape(-1, 4)
    tris = np.array(tris, dtype=np.int32).reshape(-1, 3)
    if signed_volume(vertices, quads, tris) < 0:  # wound inwards: turn every face over
        quads, tris = quads[:, ::-1].copy(), tris[:, ::-1].copy()
    return Tessellation(vertices, quads, tris, np.array(quad_patch, dtype=np.int32),
                        np.array(tri_patch, dtype=np.int32))


def signed_volume(vertices, quads, triangles):
    """Σ a · (b × c) / 6 over the faces' triangles (divergence theorem): the enclosed volume,
    positive when the faces are wound with outward normals.  The teapot is not quite closed (the
    gap between lid and rim, the open ends of spout and handle), but the body dominates."""
    v = np.asarray(vertices, dtype=np.float64)
    t = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], triangles]) if len(quads) else triangles
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def extent():
    """The teapot's axis-aligned bounds (min, max) from a fine tessellation (a patch lies in
    its control points' convex hull, so the control points bound it too)."""
    pts = grid(32).reshape(-1, 3)
    return pts.min(axis=0), pts.max(axis=0)
