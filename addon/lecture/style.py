# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture's palette: what each thing the figures draw is coloured, so that the demo's figures
(``scripts/figures/``) and the viewport's drawing of the same things can share one.

Colours are sRGB triples in [0, 1], as a person picks them; Blender wants scene-linear ones for an
object's or a material's colour: ``srgb_to_linear``.
"""

INK = (0.12, 0.12, 0.15)          # text, the eye, the drag's points
GREY = (0.45, 0.46, 0.50)         # secondary text, guides, frames
PAPER = (1.0, 1.0, 1.0)           # panels behind text
OUTLINE = (0.15, 0.15, 0.18)      # the objects' outlines in a render of the scene

RAY = (0.86, 0.10, 0.12)          # the picking ray, the clicked pixel
NEAR = (0.16, 0.45, 0.95)         # the near plane and the ray's start on it
PASS = (0.05, 0.62, 0.25)         # a bounding volume the ray passes
FAIL = (0.50, 0.52, 0.58)         # a bounding volume that culls the object
HIT = (1.0, 0.78, 0.0)            # the hit point and the hit triangle
U_COL = (0.93, 0.36, 0.33)        # the barycentric weights' triangles: u = area(p, b, c) / area(a, b, c)
V_COL = (0.36, 0.74, 0.38)        # v = area(p, c, a) / ...
W_COL = (0.33, 0.50, 0.93)        # w = area(p, a, b) / ...

BALL = (0.20, 0.22, 0.30)         # the arcball's rim and centre
ARC = (0.0, 0.62, 0.90)           # the arc dragged on the ball, v_0 and v_n
AXIS = (0.80, 0.10, 0.62)         # the rotation axis

STUDENT = (0.58, 0.16, 1.0)       # a student's answer drawn beside Pickball's (ray, volumes, hit)


def srgb_to_linear(colour):
    """An sRGB colour (any number of channels, each in [0, 1]) in scene-linear values: the sRGB
    transfer function undone."""
    return tuple(x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4 for x in colour)


def tint(colour, k=0.45):
    """``colour`` mixed with white by ``k``: an opaque fill that reads like a transparent one."""
    return tuple(x + (1.0 - x) * k for x in colour)
