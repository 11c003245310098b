# SPDX-License-Identifier: GPL-3.0-or-later
"""arcball.png: the camera's image after the drag over the one before it, the lecture's ball (the
unit circle of the 2 × 2 square, stretched over the screen), the drag's points, the arc on the
ball, the rotation axis through the teapot, the drag's numbers; an inset with the ball itself,
seen obliquely: v on the unit sphere, v_0, v_n and the axis.

The ball's shapes are the lecture's (``pickball.addon.lecture.shapes``), in the ball's space,
seen on the screen as the lecture makes them (``shapes.ball_to_screen``)."""

import math

import numpy as np

from pickball.addon import rays
from pickball.addon.lecture import labels, shapes
from pickball.addon.lecture.style import ARC, AXIS, BALL, GREY, INK, PAPER
from pickball.addon.lecture.text import fmt, vec

from .canvas import SIZE, Canvas, runs
from .render import compose

#: the room the drawn "√" takes in a text (its font has no such glyph): two spaces
ROOT_ROOM = "  "


def draw(bpy, view, turned, drag, background, before, out):
    """arcball.png at ``out``, for ``turned`` (the drag's report) of ``drag`` (the ArcballDrag, for
    its object) in ``view`` (the picking camera's), over ``background`` (the camera's render after
    the drag) with ``before`` (the one before it) mixed in faintly.  Returns its layout: the size
    and the scale from the picking camera's image."""
    s = SIZE[0] / view.width
    w, h = view.width, view.height

    def scr(v):  # ball vectors (x right, y up) -> figure pixels
        return shapes.ball_to_screen(v, w, h) * s

    pairs = [(pair["v_i"], pair["v_j"]) for pair in turned["pairs"]]
    c = Canvas(bpy)
    try:
        c.line(scr(shapes.ball_rim(240)), 3.5, BALL)
        centre = np.array([w / 2.0, h / 2.0]) * s
        c.line([(0, centre[1]), (SIZE[0], centre[1])], 1.5, GREY, dash=(8, 8))
        c.line([(centre[0], 0), (centre[0], SIZE[1])], 1.5, GREY, dash=(8, 8))
        places = ((8, centre[1] + 30, "LEFT"), (SIZE[0] - 8, centre[1] + 30, "RIGHT"), (centre[0] + 12, 34, "LEFT"),
                  (centre[0] + 12, SIZE[1] - 14, "LEFT"))
        for (label, _), (x, y, al) in zip(labels.SQUARE_EDGES, places, strict=True):
            c.text(label, x, y, 24, color=BALL, align=al, box=PAPER, pad=4)
        pts = np.asarray(turned["points"], dtype=float) * s
        # the arc on the ball: each pair's great circle from v_i to v_{i+1}
        arc = scr(shapes.ball_arc(pairs, 12))
        c.line(arc, 7, ARC)
        for p in pts:
            c.disc(p, 6, INK)
        c.arrow(arc[-3], arc[-1] + (arc[-1] - arc[-3]) / max(np.hypot(*(arc[-1] - arc[-3])), 1e-9) * 14, 7, ARC)
        c.disc(centre, 7, BALL)
        c.text(labels.drag_point(0), pts[0][0] - 16, pts[0][1] + 40, 30, align="RIGHT", box=PAPER, pad=4)
        c.text(labels.drag_point(len(pts) - 1), pts[-1][0] + 18, pts[-1][1] - 18, 30, box=PAPER, pad=4)
        # the axis, through the object's origin, in the picking camera's perspective
        total = turned["total"]
        origin = np.array(drag.obj.matrix_world.translation)
        back, ahead = shapes.axis_segment(origin, total["axis_world"], forward=1.6, back=0.5)
        ends = rays.project_to_screen(np.array([back, ahead, origin]), view) * s
        c.line([ends[0], ends[2]], 5, AXIS, dash=(14, 9))
        c.arrow(ends[2], ends[1], 6, AXIS)
        c.disc(ends[2], 8, AXIS)
        c.text(labels.angle(total["angle_degrees"]), ends[1][0] + 22, ends[1][1] + 10, 28, color=AXIS, box=PAPER)
        # the legend
        first = turned["pairs"][0]
        rows = ["The arcball: the lecture's ball, the w × h screen as the 2 × 2 square",
                "q = (2x/w − 1, 1 − 2y/h),  v = (q_x, q_y, √(1 − q_x² − q_y²))",
                f"{len(turned['pairs'])} moves; each pair: axis = v_i × v_i+1, angle = acos(v_i · v_i+1)",
                f"first pair: v₀ = {vec(first['v_i'], 3)}, v₁ = {vec(first['v_j'], 3)}, "
                f"angle = {fmt(first['angle_degrees'], 3)}°",
                f"whole drag: angle = {fmt(total['angle_degrees'], 4)}° about {vec(total['axis_camera'], 3)} (camera)",
                f"= {vec(total['axis_world'], 3)} (world), {vec(total['axis_object'], 3)} ({turned['object']}'s space)",
                "(faint: the teapot before the drag)"]
        # "√" is drawn (the text font has no such glyph): two spaces of room for it in the text
        root = 1
        head, tail = rows[root].split("√", 1)
        radicand = tail[:tail.index(")") + 1]
        rows[root] = head + ROOT_ROOM + tail
        top = SIZE[1] - 36 - 35 * (len(rows) - 1) - 14
        c.text("\n".join(rows), 36, top, 26, box=PAPER, border=GREY)
        baseline = top + root * c.line_pitch(26)
        c.radical(36 + c.advance(head, 26), 36 + c.advance(head + ROOT_ROOM + radicand, 26), baseline, 26)
        _ball_inset(c, turned, pairs)
        compose(bpy, background, c, out, ghost_png=before, ghost=0.35)
    finally:
        c.free()
    return {"size": list(SIZE), "scale": s}


def _ball_inset(c, turned, pairs):
    """The ball itself, seen obliquely: the unit sphere, its rim (z = 0: the screen's plane), the
    path of v on it, v_0 and v_n from the centre, and the whole drag's axis."""
    box_w, box_h = 380.0, 372.0
    x0, y0 = SIZE[0] - box_w - 24, SIZE[1] - box_h - 24
    c.polygon([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], PAPER)
    c.line([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], 2.0, GREY, closed=True)
    c.text("the ball, seen from above:\nv on the unit sphere", x0 + 16, y0 + 34, 24, color=GREY)
    radius = 120.0
    centre = np.array([x0 + box_w / 2.0 - 8, y0 + box_h / 2.0 + 34])
    ay, ax = math.radians(-20.0), math.radians(55.0)
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    rot = rx @ ry

    def to2(v):  # ball vectors -> the inset's pixels, and their depth (towards the viewer > 0)
        q = np.atleast_2d(v) @ rot.T
        return np.c_[centre[0] + radius * q[:, 0], centre[1] - radius * q[:, 1]], q[:, 2]

    rim = shapes.ball_rim(120)
    c.line(centre + radius * rim[:, :2], 2.5, BALL)  # the sphere's outline: a circle from anywhere
    rim2, depth = to2(rim)
    for part in runs(rim2, depth >= 0):
        c.line(part, 2.5, BALL)
    for part in runs(rim2, depth < 0):
        c.line(part, 2.0, GREY, dash=(7, 6))
    for k, name in enumerate(("x", "y", "z")):
        e = np.eye(3)[k]
        (a, b), _ = to2(np.array([e * 0.0, e * 1.22]))
        c.arrow(a, b, 2.5, GREY)
        c.text(name, *(b + (b - a) / np.hypot(*(b - a)) * 18), 22, color=GREY, align="CENTER", valign="CENTER")
    path2, _ = to2(shapes.ball_arc(pairs, 10))
    c.line(path2, 6, ARC)
    (o,), _ = to2(np.zeros(3))
    (p0,), _ = to2(np.asarray(pairs[0][0]))
    (pn,), _ = to2(np.asarray(pairs[-1][1]))
    c.arrow(o, p0, 3.5, ARC)
    c.arrow(o, pn, 3.5, ARC)
    c.text(labels.ball_point(0), p0[0] - 12, p0[1] + 30, 26, color=ARC, align="RIGHT")
    c.text(labels.ball_point(len(turned["points"]) - 1), pn[0] + 12, pn[1] - 10, 26, color=ARC)
    axis = np.asarray(turned["total"]["axis_camera"], dtype=float)
    (a,), _ = to2(axis * 1.25)
    c.arrow(o, a, 4, AXIS)
    c.text("axis", a[0] + 10, a[1] - 8, 24, color=AXIS)
    c.disc(o, 5, BALL)

