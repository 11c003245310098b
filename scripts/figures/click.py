# SPDX-License-Identifier: GPL-3.0-or-later
"""click.png: the picking camera's image, the clicked pixel (x_s, y_s) and the screen's axes
(origin top-left, y down), with step 1's numbers: the NDC point and the ray's start on the near
plane."""

from pickball.addon.lecture import labels
from pickball.addon.lecture.report import lecture_form
from pickball.addon.lecture.style import GREY, INK, PAPER, RAY

from .canvas import SIZE, Canvas
from .render import compose

ORIGIN = 16  # pixels: where the screen's axes start, in from the figure's top-left corner


def draw(bpy, view, pick, background, out):
    """click.png at ``out``, over ``background`` (the camera's render at ``SIZE``), for ``pick``
    (the pick's report) in ``view`` (the picking camera's).  Returns its layout: the size and the
    scale from the picking camera's image."""
    s = SIZE[0] / view.width
    sc, cam = pick["screen"], pick["camera"]
    x, y = sc["x_s"] * s, sc["y_s"] * s
    c = Canvas(bpy)
    try:
        # the screen's axes from the top-left corner (ORIGIN in from the edges: the arrows' heads
        # and the x_s label whole inside the figure)
        o = ORIGIN
        c.arrow((o, o), (250, o), 6, INK)
        c.arrow((o, o), (o, 250), 6, INK)
        c.text("x_s", 262, o + 4, 30, valign="CENTER")
        c.text("y_s", o + 16, 262, 30, valign="CENTER")
        c.text(labels.screen_origin(), o + 20, o + 34, 24, color=GREY, valign="CENTER")
        # guides and the cross at the pixel
        c.line([(o, y), (x - 30, y)], 2, INK, dash=(10, 8))
        c.line([(x, o), (x, y - 30)], 2, INK, dash=(10, 8))
        c.line([(x - 26, y), (x + 26, y)], 4, RAY)
        c.line([(x, y - 26), (x, y + 26)], 4, RAY)
        c.disc((x, y), 6, RAY)
        label = f"{labels.screen_point(sc['x_s'], sc['y_s'])}\nin a screen of {labels.screen_size(sc['w'], sc['h'])}"
        c.text(label, x + 40, y + 60, 30, box=PAPER, border=GREY)
        start = lecture_form(pick)["camera"]["start"]  # the slides' camera frame: the near plane at z = +n
        steps = ("The click: step 1 of the lecture\n"
                 f"{labels.ndc(*cam['ndc'])}\n"
                 f"start on the near plane {labels.ray_start(start, 'lecture')}")
        c.text(steps, SIZE[0] - 40, 60, 30, align="RIGHT", box=PAPER, border=GREY)
        compose(bpy, background, c, out)
    finally:
        c.free()
    return {"size": list(SIZE), "scale": s}
