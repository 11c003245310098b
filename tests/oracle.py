# SPDX-License-Identifier: GPL-3.0-or-later
"""The slides' formulas written again with mathutils, independently of the add-on: what the
tests hold Pickball's answers against where Blender has no function of its own (the arcball)."""

import math

from mathutils import Vector


def slide_vector(x, y, w, h):
    """The arcball's v for screen point (x, y) (y from the top) of a w × h screen: q in the 2 × 2
    square, x' = 2x/w − 1, y' = −2y/h + 1; v = (x', y', √(1 − x'² − y'²)), normalised onto the rim
    when q lies outside the unit circle."""
    qx, qy = 2 * x / w - 1, -2 * y / h + 1
    if qx * qx + qy * qy > 1:
        return Vector((qx, qy, 0)).normalized()
    return Vector((qx, qy, math.sqrt(1 - qx * qx - qy * qy)))
