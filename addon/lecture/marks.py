# SPDX-License-Identifier: GPL-3.0-or-later
"""What the lecture draws in the viewport about the last pick and the last drag, step by step, as
plain marks for whoever draws them (``operators/lecture_draw.py``; the numbers, shapes, colours
and words are those of the demo's figures: ``report``, ``shapes``, ``style``, ``labels``).

The pick, in the lecture's eight steps (``PICK_STEPS``; step ``WHOLE`` draws the pick at once):

==  ===================  ===========================================================================
1   screen point         the screen as the near plane shows it, the clicked point on it; in the
                         clicked region a cross at (x_s, y_s)
2   NDC                  the 2 × 2 square on the near plane: its axes, its corners (±1, ±1), the point
3   camera-space ray     EYE, the frustum to the near plane, the direction from EYE to the start
                         (x_c, y_c, n) on the near plane ("connecting the origin and the start point")
4   world-space ray      EYE with the camera's axes u, v, n (the rows of R in M_view⁻¹ = R⁻¹T⁻¹), the
                         ray o + t·d through the scene
5   object space         each object tested: its origin and axes, its own ray's start s
6   bounding volumes     each object's sphere and box as the ray tests them (in its space: an
                         ellipsoid and a slanted box in the world), passed or culled, and each
                         passed volume's t on the ray
7   triangles            the hit triangle split at p into (p, b, c), (p, c, a), (p, a, b): u, v, w
8   the chosen hit       the ray to the hit, dashed beyond it, the hit point and its t
==  ===================  ===========================================================================

A ``Mark`` is one thing to draw: segments, a polyline, filled triangles, dots or a label, at world
points, or at screen points (x_s, y_s: origin top-left, y down) for the 2D parts of the action,
in a colour of ``style``, and where it goes: the region of the action (``ACTION``), the other 3D
views of its window (``OTHERS``) or every one (``EVERY``).  What a view sees of a volume's
outline depends on where it looks from: ``Eye``.
"""

import math
from dataclasses import dataclass

import numpy as np

from .. import rays
from . import labels, shapes
from .report import array, kind_of
from .style import ARC, AXIS, BALL, FAIL, GREY, HIT, INK, NEAR, PASS, RAY, STUDENT, U_COL, V_COL, W_COL, tint

PICK_STEPS = (
    ("screen", "Screen point (x_s, y_s)"),
    ("ndc", "NDC: the 2 × 2 square"),
    ("camera", "Camera-space ray"),
    ("world", "World-space ray"),
    ("object", "Object space"),
    ("volumes", "Bounding volumes"),
    ("triangles", "Triangles: Cramer"),
    ("hit", "The chosen hit"),
)
WHOLE = 0  # the step that draws the whole pick at once

ACTION, OTHERS, EVERY = "action", "others", "every"
LINES, STRIP, TRIS, DOTS, LABEL = "lines", "strip", "tris", "dots", "label"
MAX_LABELLED = 8  # objects labelled by name (the passed first): more would cover the picture
DASHES = 24       # dashes along a dashed line (the ray beyond the hit)
BOX_DASHES = 6    # dashes along a hidden edge of a box


@dataclass(frozen=True, eq=False)
class Mark:
    """One thing to draw.  ``points``: (N, 3) world points, or (N, 2) screen points when
    ``screen``; LINES takes them in pairs, STRIP in order, TRIS in threes (``alpha``: their
    opacity), DOTS one disc each (``width``: its radius in pixels), LABEL its ``text`` at the
    first point, ``offset`` pixels away (x right, y up), starting there or centred on it
    (``align``).  ``step``: the pick's step it belongs to (0: the drag); ``obj``: the object it is
    about, if any."""

    step: int
    part: str
    kind: str
    points: np.ndarray
    colour: tuple
    width: float = 2.0
    text: str = ""
    where: str = EVERY
    screen: bool = False
    offset: tuple = (0.0, 0.0)
    obj: str | None = None
    align: str = "left"
    alpha: float = 1.0


@dataclass(frozen=True)
class Eye:
    """Where a view looks from: a world point (a perspective view), or the world direction from
    the scene towards the viewer (an orthographic view, from infinitely far); and the world
    direction that is up on its screen (labels go above or below an outline)."""

    point: np.ndarray | None = None
    towards: np.ndarray | None = None
    up: np.ndarray | None = None

    @classmethod
    def of_view(cls, view_matrix, is_perspective):
        """The eye of a view: EYE, the translation of M_view⁻¹; or its n axis (Blender's view
        looks down −n: the viewer is towards +n); its v axis is up."""
        inv = rays.inverse_view(view_matrix)
        if is_perspective:
            return cls(point=inv[:3, 3], up=inv[:3, 1])
        return cls(towards=inv[:3, 2], up=inv[:3, 1])


def report_view(report):
    """The ``rays.View`` a pick report was made in (its projection and view matrices, its w × h)."""
    sc = report["screen"]
    return rays.View(np.array(report["projection"]["matrix"], dtype=float),
                     np.array(report["view"]["matrix"], dtype=float), sc["w"], sc["h"])


def _loop(points):
    """Segments (pairs) round a closed polygon."""
    p = np.asarray(points, dtype=float)
    return np.stack([p, np.roll(p, -1, axis=0)], axis=1).reshape(-1, p.shape[-1])


def dashes(a, b, count=DASHES, duty=0.55):
    """The segment a -> b as ``count`` dashes (segments, in pairs), each ``duty`` of its period."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    s = np.arange(count) / count
    starts = a + np.outer(s, b - a)
    ends = a + np.outer(s + duty / count, b - a)
    return np.stack([starts, ends], axis=1).reshape(-1, a.shape[-1])


class _Pick:
    """One pick report's marks, each step a method (``eye``: the view drawing them)."""

    def __init__(self, report, numbers):
        self.r, self.n = report, numbers
        self.form = numbers["conventions"]
        self.view = report_view(report)
        self.corners = shapes.near_plane(self.view)   # top-left, top-right, bottom-right, bottom-left
        self.origin = array(report["world_ray"]["origin"])
        self.direction = array(report["world_ray"]["direction"])
        self.eye = array(report["view"]["eye"])
        self.t_far = self._t_far()
        self.far = self.at(self.t_far)
        order = sorted(range(len(report["objects"])), key=lambda k: not report["objects"][k]["passed"])
        self.labelled = {report["objects"][k]["label"] for k in order[:MAX_LABELLED]}

    def at(self, t):
        """The world point o + t·d of the ray."""
        return self.origin + float(t) * self.direction

    def _t_far(self):
        """How far to draw the ray: beyond the hit, every passed box and every object's sphere
        (its centre's t plus its radius, at most), a quarter more."""
        d, dd = self.direction, float(self.direction @ self.direction)
        ts = []
        hit = self.r["hit"]
        if hit is not None and hit["t"] is not None:
            ts.append(hit["t"])
        for obj in self.r["objects"]:
            if obj["passed"] and obj["box"]["exit"] is not None:
                ts.append(obj["box"]["exit"])
            m = np.array(obj["matrix_world"], dtype=float)
            centre = rays.transform_points(m, array(obj["sphere"]["centre"]))
            scale = float(np.linalg.norm(m[:3, :3], axis=0).max())
            ts.append(((centre - self.origin) @ d + obj["sphere"]["radius"] * scale * math.sqrt(dd)) / dd)
        ts = [t for t in ts if t is not None and math.isfinite(t) and t > 0]
        if ts:
            return 1.25 * max(ts)
        return max(20.0 * abs(self.view.near), 1.0) / math.sqrt(dd)

    def label(self, step, part, at, text, colour=INK, offset=(10.0, 8.0), where=EVERY, obj=None, align="left"):
        return Mark(step, part, LABEL, np.atleast_2d(np.asarray(at, dtype=float)), colour, text=text,
                    offset=offset, where=where, obj=obj, align=align)

    def rectangle(self, step):
        """The near plane: filled faintly (as the figure fills it) and outlined."""
        c = self.corners
        # (not filled in the picking view itself: there it is the whole screen)
        return [Mark(step, "near plane fill", TRIS, np.array([c[0], c[1], c[2], c[0], c[2], c[3]]), NEAR, alpha=0.22,
                     where=OTHERS),
                Mark(step, "near plane", LINES, _loop(c), NEAR, 2.0)]

    def start_dot(self, step, colour=NEAR, where=EVERY):
        return Mark(step, "ray start", DOTS, self.origin[None], colour, 5.0, where=where)

    def screen_cross(self, step):
        """The clicked pixel, in the clicked region: a cross and its (x_s, y_s)."""
        sc = self.r["screen"]
        x, y = sc["x_s"], sc["y_s"]
        cross = np.array([[x - 14, y], [x + 14, y], [x, y - 14], [x, y + 14]], dtype=float)
        return [Mark(step, "clicked pixel", LINES, cross, RAY, 3.0, where=ACTION, screen=True),
                Mark(step, "clicked pixel label", LABEL, np.array([[x, y]], dtype=float), INK,
                     text=labels.step(step, labels.screen_point(x, y)), where=ACTION, screen=True,
                     offset=(16.0, -26.0))]

    # --- the steps -------------------------------------------------------------------------------

    def screen(self, eye):
        sc = self.r["screen"]
        return [*self.rectangle(1),
                Mark(1, "screen point", DOTS, self.origin[None], RAY, 5.0, where=OTHERS),
                self.label(1, "screen point label", self.origin, labels.step(1, labels.screen_point(sc["x_s"],
                                                                                                    sc["y_s"])),
                           where=OTHERS),
                self.label(1, "screen origin", self.corners[0], labels.screen_origin(), GREY, (4.0, -16.0),
                           where=OTHERS),
                self.label(1, "screen size", self.corners[2], labels.screen_size(sc["w"], sc["h"]), GREY,
                           (4.0, 6.0), where=OTHERS),
                *self.screen_cross(1)]

    def ndc(self, eye):
        c = self.corners
        mid = [(c[3] + c[0]) / 2, (c[1] + c[2]) / 2, (c[0] + c[1]) / 2, (c[2] + c[3]) / 2]
        x, y = self.n["camera"]["ndc"]
        out = [*self.rectangle(2), Mark(2, "ndc axes", LINES, np.array(mid), GREY, 1.5),
               Mark(2, "ndc point", DOTS, self.origin[None], NEAR, 5.0),
               self.label(2, "ndc label", self.origin, labels.step(2, labels.ndc(x, y)))]
        for k, (cx, cy) in enumerate(((-1, 1), (1, 1), (1, -1), (-1, -1))):
            out.append(self.label(2, f"ndc corner {cx:+d} {cy:+d}", c[k], labels.ndc_corner(cx, cy), GREY,
                                  (4.0, -16.0) if cy > 0 else (4.0, 6.0)))
        return out

    def camera(self, eye):
        out = []
        if self.view.is_perspective:
            out += [Mark(3, "frustum", LINES, np.stack([np.repeat(self.eye[None], 4, 0), self.corners], 1)
                         .reshape(-1, 3), INK, 1.0),
                    Mark(3, "direction", LINES, dashes(self.eye, self.origin, 8), RAY, 2.0),
                    Mark(3, "eye", DOTS, self.eye[None], INK, 5.0),
                    self.label(3, "eye label", self.eye, labels.eye())]
        out += [*self.rectangle(3),  # over the frustum's edges
                self.start_dot(3),
                self.label(3, "ray start label", self.origin,
                           labels.step(3, labels.ray_start(self.n["camera"]["start"], self.form))),
                self.label(3, "near plane label", self.corners[3], labels.near_plane(self.view.near), NEAR,
                           (4.0, 6.0))]
        return out

    def world(self, eye):
        axes = self.n["view"]["axes"]  # u, v, n as the form writes them (the slides' n looks ahead)
        length = 0.2 * float(np.linalg.norm(self.far - self.eye))
        out = [Mark(4, "world ray", LINES, np.array([self.origin, self.far]), RAY, 2.0),
               Mark(4, "eye", DOTS, self.eye[None], INK, 5.0),
               self.label(4, "eye label", self.eye, labels.eye_at(self.r["view"]["eye"])),
               self.label(4, "world ray label", self.origin,
                          labels.step(4, labels.world_ray(self.r["world_ray"]["origin"],
                                                          self.r["world_ray"]["direction"])), offset=(10.0, -22.0))]
        for name in ("u", "v", "n"):
            tip = self.eye + length * array(axes[name])
            out += [Mark(4, f"camera axis {name}", LINES, np.array([self.eye, tip]), GREY, 2.0),
                    self.label(4, f"camera axis {name} label", tip, labels.camera_axis(name), GREY, (4.0, 4.0))]
        return out

    def objects(self, eye):
        out = []
        for obj in self.r["objects"]:
            m = np.array(obj["matrix_world"], dtype=float)
            lo, hi = array(obj["box"]["min"]), array(obj["box"]["max"])
            reach = np.maximum(np.maximum(np.abs(lo), np.abs(hi)), 1e-6) * 1.15
            origin = m[:3, 3]
            tips = rays.transform_points(m, np.diag(reach))
            out += [Mark(5, "object axes", LINES, np.stack([np.repeat(origin[None], 3, 0), tips], 1).reshape(-1, 3),
                         GREY, 1.5, obj=obj["label"]),
                    Mark(5, "object origin", DOTS, origin[None], INK, 4.0, obj=obj["label"])]
            if obj["label"] in self.labelled:
                start = next(o for o in self.n["objects"] if o["label"] == obj["label"])["start"]
                text = labels.step(5, labels.object_space(obj["label"], start))
                out.append(self.label(5, "object label", origin, text, obj=obj["label"]))
        return out

    def volumes(self, eye, ray=True):
        out = [Mark(6, "ray", LINES, np.array([self.origin, self.far]), RAY, 1.5)] if ray else []
        for obj in sorted(self.r["objects"], key=lambda o: o["passed"]):  # culled under, passed over
            out += self.volume(obj, eye)
        return out

    def volume(self, obj, eye):
        m = np.array(obj["matrix_world"], dtype=float)
        sp, bx, name = obj["sphere"], obj["box"], obj["label"]
        out = []
        outline = None
        if sp["tested"]:
            if eye.point is not None:
                outline = shapes.sphere_outline(m, array(sp["centre"]), sp["radius"], eye.point, 96)
            else:
                outline = shapes.sphere_outline_along(m, array(sp["centre"]), sp["radius"], eye.towards, 96)
            if outline is not None:
                out.append(Mark(6, "sphere", STRIP, outline, PASS if sp["passed"] else FAIL,
                                2.5 if sp["passed"] else 2.0, obj=name))
        if bx["tested"]:
            edges, seen = shapes.box_edges(m, array(bx["min"]), array(bx["max"]), eye.point, towards=eye.towards)
            colour, width = (PASS, 2.5) if bx["passed"] else (FAIL, 2.0)
            if seen.any():
                out.append(Mark(6, "box", LINES, edges[seen].reshape(-1, 3), colour, width, obj=name))
            if (~seen).any():
                hidden = np.concatenate([dashes(a, b, BOX_DASHES) for a, b in edges[~seen]])
                out.append(Mark(6, "box hidden", LINES, hidden, colour, width * 0.7, obj=name))
        for k, (vol_name, vol) in enumerate((("sphere", sp), ("box", bx))):
            if vol["tested"] and vol["passed"] and vol["t"] is not None:
                at = self.at(vol["t"])
                out += [Mark(6, f"{vol_name} t", DOTS, at[None], PASS, 4.0, obj=name),
                        self.label(6, f"{vol_name} t label", at, labels.step(6, labels.volume_t(vol_name, vol["t"])),
                                   PASS, (10.0, 8.0) if k == 0 else (10.0, -22.0), obj=name)]
        if name in self.labelled:
            # the verdict above the outline if passed, below it if culled (as the figure puts them)
            at = rays.transform_points(m, array(sp["centre"]))
            if outline is not None and eye.up is not None:
                height = outline @ np.asarray(eye.up, dtype=float)
                at = outline[int(np.argmax(height) if obj["passed"] else np.argmin(height))]
            if obj["passed"]:
                text, colour, offset = labels.passed(name), PASS, (0.0, 8.0)
            else:
                text, colour, offset = labels.culled(name, [v for v in ("sphere", "box") if obj[v]["tested"]
                                                            and not obj[v]["passed"]]), GREY, (0.0, -24.0)
            out.append(self.label(6, "verdict", at, text, colour, offset, obj=name, align="centre"))
        return out

    def triangle(self, eye, vertices=True):
        tri = self.r["triangle"]
        if tri is None:
            why = labels.no_hit() if self.r["hit"] is None else labels.no_triangle(self.r["mode"])
            return [self.label(7, "no triangle", self.far, labels.step(7, why))]
        a, b, c, p = (array(tri[k]) for k in ("a_world", "b_world", "c_world", "point_world"))
        parts = shapes.barycentric_triangles(a, b, c, p)
        out = [Mark(7, name, TRIS, part, tint(colour), obj=tri["label"])
               for name, part, colour in zip("uvw", parts, (U_COL, V_COL, W_COL), strict=True)]
        out += [Mark(7, "triangle", LINES, _loop([a, b, c]), INK, 2.0, obj=tri["label"]),
                Mark(7, "spokes", LINES, np.array([p, a, p, b, p, c]), INK, 1.0, obj=tri["label"]),
                Mark(7, "p", DOTS, p[None], INK, 4.0, obj=tri["label"])]
        for name, vtx in (("a", a), ("b", b), ("c", c)) if vertices else ():
            out.append(self.label(7, f"vertex {name}", vtx, labels.vertex(name), INK, (5.0, 5.0)))
        out.append(self.label(7, "barycentric label", p,
                              labels.step(7, labels.barycentric(tri["t"], tri["u"], tri["v"], tri["w"])),
                              offset=(14.0, -30.0), obj=tri["label"]))
        return out

    def hit(self, eye):
        hit = self.r["hit"]
        if hit is None:
            return [Mark(8, "ray", LINES, np.array([self.origin, self.far]), RAY, 2.0),
                    self.label(8, "hit label", self.far, labels.step(8, labels.no_hit()))]
        at = array(hit["location"])
        return [Mark(8, "ray", LINES, np.array([self.origin, at]), RAY, 3.0),
                Mark(8, "ray beyond", LINES, dashes(at, self.far), RAY, 2.0),
                Mark(8, "hit ring", DOTS, at[None], INK, 7.0, obj=hit["label"]),
                Mark(8, "hit point", DOTS, at[None], HIT, 5.0, obj=hit["label"]),
                self.label(8, "hit label", at, labels.step(8, labels.hit(hit["label"], hit["t"])), INK, (12.0, 12.0),
                           obj=hit["label"])]

    def whole(self, eye):
        """The pick at once: the near plane with the ray's start, the volumes, the triangle, the
        ray to the hit and dashed beyond, the hit."""
        return [*self.rectangle(1),
                self.start_dot(3),
                self.label(3, "ray start label", self.origin,
                           labels.step(3, labels.ray_start(self.n["camera"]["start"], self.form)), where=OTHERS),
                *self.screen_cross(1),
                *self.volumes(eye, ray=False),
                *self.triangle(eye, vertices=False),
                *self.hit(eye)]


def pick_marks(report, numbers=None, step=WHOLE, eye=None):
    """The marks of pick ``step`` (1 to 8, ``PICK_STEPS``; ``WHOLE``: the whole pick) of
    ``report`` (``report.pick_report``, Blender's form: the shapes are drawn from it) as a view
    from ``eye`` sees them (default: the picking view's own eye), labelled with the numbers of
    ``numbers`` (the same report in the form to show; default ``report``)."""
    if kind_of(report) != "pick" or report.get("conventions") != "blender":
        raise ValueError("pick_marks draws a pick report in Blender's form (``report.pick_report``)")
    p = _Pick(report, numbers if numbers is not None else report)
    if eye is None:
        eye = Eye.of_view(p.view.view_matrix, p.view.is_perspective)
    steps = (p.whole, p.screen, p.ndc, p.camera, p.world, p.objects, p.volumes, p.triangle, p.hit)
    if not (isinstance(step, int) and 0 <= step < len(steps)):
        raise ValueError(f"no pick step {step!r}: 0 (the whole pick) to {len(steps) - 1}")
    return steps[step](eye)


def student_marks(click, step=WHOLE):
    """What a student's steps made of a click (``student.Click``) drawn beside Pickball's, in the
    student's colour (``style.STUDENT``), wherever it differs: the ray (steps 4 on), each volume
    met at another t or not at all (step 6), the hit (step 8).  Nothing where they agree."""
    if click is None or click.ray is None:
        return []
    out = []
    s, d = (np.asarray(x, dtype=float) for x in click.ray)
    ts = [click.hit[1]] if click.hit is not None else []
    if click.ref_hit is not None:
        ts.append(click.ref_hit[1])
    for v in click.volumes:
        centre = rays.transform_points(v.matrix_world, v.centre)
        ts.append(float((centre - s) @ d / (d @ d)) + v.radius * float(np.abs(v.matrix_world[:3, :3]).sum())
                  / max(float(np.linalg.norm(d)), 1e-300))
    t_far = 1.25 * max([t for t in ts if np.isfinite(t)] + [1.0])
    shown = step == WHOLE or step >= 4
    if shown and click.ray_differs:
        end = click.hit[2] if click.hit is not None else s + t_far * d
        out += [Mark(4 if step != WHOLE else 8, "student ray", LINES, np.array([s, end]), STUDENT, 3.0),
                Mark(4 if step != WHOLE else 8, "student ray beyond", LINES, dashes(end, s + t_far * d), STUDENT, 2.0),
                Mark(4 if step != WHOLE else 8, "student ray label", LABEL, s[None] + 0.15 * t_far * d[None], STUDENT,
                     text=labels.yours("the ray o + t·d"), offset=(10.0, -20.0))]
    if step in (WHOLE, 6):
        for v in click.volumes[:MAX_LABELLED]:
            if not v.differs:
                continue
            for name, t, ref in (("sphere", v.t_sphere, v.ref_t_sphere), ("box", v.t_box, v.ref_t_box)):
                if _same(t, ref):
                    continue
                if t is None:
                    at = rays.transform_points(v.matrix_world, v.centre)
                    out.append(Mark(6, "student volume", LABEL, at[None], STUDENT,
                                    text=labels.step(6, labels.yours_missed(f"{v.label}'s {name}")),
                                    offset=(0.0, -40.0), obj=v.label, align="centre"))
                    continue
                at = rays.transform_points(v.matrix_world, v.start + t * v.direction)
                out += [Mark(6, "student volume", DOTS, at[None], STUDENT, 5.0, obj=v.label),
                        Mark(6, "student volume", LABEL, at[None], STUDENT,
                             text=labels.step(6, labels.yours(labels.volume_t(name, t))), offset=(10.0, -22.0),
                             obj=v.label)]
    if step in (WHOLE, 8) and click.hit_differs:
        if click.hit is None:
            out.append(Mark(8, "student hit label", LABEL, (s + t_far * d)[None], STUDENT,
                            text=labels.step(8, labels.yours(labels.no_hit())), offset=(10.0, -22.0)))
        else:
            label, t, at = click.hit
            at = np.asarray(at, dtype=float)
            out += [Mark(8, "student hit ring", DOTS, at[None], INK, 7.0, obj=label),
                    Mark(8, "student hit", DOTS, at[None], STUDENT, 5.0, obj=label),
                    Mark(8, "student hit label", LABEL, at[None], STUDENT,
                         text=labels.step(8, labels.yours(labels.hit(label, t))), offset=(12.0, -26.0), obj=label)]
    return out


def _same(a, b):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-6 * (abs(b) + 1.0)


# --- the drag ----------------------------------------------------------------------------------

def drag_marks(*, ball, width, height, centre, radius, points, vectors, view_rotation, origin, size,
               axis_world, angle_degrees):
    """The marks of an arcball drag: in its region the ball (the lecture's: the unit circle of
    the 2 × 2 square, the ellipse inscribed in the w × h screen, with the square's axes;
    Shoemake's: the circle of ``centre`` and ``radius``, pixels), the arc dragged on it and the
    points p_i (``points``, screen); in the window's other 3D views the ball's front half around
    the object (``size`` around its world ``origin``, turned as the dragging view's
    ``view_rotation`` is: z towards that view's eye), the path of v and the last pair v_i,
    v_{i+1} (``vectors``: the ball's v for each point) on it; in every view the rotation axis
    through the origin (the unit world ``axis_world``, or zero before any turn) and the drag's
    accumulated angle."""
    vectors = np.asarray(vectors, dtype=float).reshape(-1, 3)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = []

    def to_screen(v):
        return (shapes.ball_to_screen(v, width, height) if ball == "lecture"
                else shapes.shoemake_to_screen(v, centre, radius))

    rim = shapes.ball_to_screen(shapes.ball_rim(), width, height) if ball == "lecture" else \
        shapes.shoemake_rim(centre, radius)
    out.append(Mark(0, "ball rim", STRIP, rim, BALL, 2.0, where=ACTION, screen=True))
    if ball == "lecture":
        axes = np.array([[0.0, height / 2], [width, height / 2], [width / 2, 0.0], [width / 2, height]])
        out.append(Mark(0, "square axes", LINES, np.concatenate([dashes(axes[0], axes[1], 40),
                                                                   dashes(axes[2], axes[3], 40)]),
                        GREY, 1.0, where=ACTION, screen=True))
        for text, (qx, qy) in labels.SQUARE_EDGES:
            at = shapes.ball_to_screen(np.array([qx, qy, 0.0]), width, height)
            offset = (-58.0 if qx > 0 else 6.0, -18.0 if qy > 0 else 8.0)
            out.append(Mark(0, "square label", LABEL, at[None], BALL, text=text, where=ACTION, screen=True,
                            offset=offset))
    pairs = list(zip(vectors[:-1], vectors[1:], strict=True))
    if pairs:
        out.append(Mark(0, "arc", STRIP, to_screen(shapes.ball_arc(pairs, 8)), ARC, 4.0, where=ACTION, screen=True))
    if len(points):
        out += [Mark(0, "drag points", DOTS, points[-100:], INK, 3.0, where=ACTION, screen=True),
                Mark(0, "drag start label", LABEL, points[:1], INK, text=labels.drag_point(0), where=ACTION,
                     screen=True, offset=(-26.0, -22.0)),
                Mark(0, "drag end label", LABEL, points[-1:], INK, text=labels.drag_point(len(points) - 1),
                     where=ACTION, screen=True, offset=(12.0, 10.0))]

    def world(v):
        return shapes.ball_to_world(v, view_rotation, origin, size)

    wire = [world(line) for line in shapes.hemisphere()]
    out.append(Mark(0, "hemisphere", LINES, np.concatenate([np.stack([w[:-1], w[1:]], 1).reshape(-1, 3)
                                                            for w in wire]), BALL, 1.5, where=OTHERS))
    if pairs:
        out.append(Mark(0, "v path", STRIP, world(shapes.ball_arc(pairs, 8)), ARC, 3.0, where=OTHERS))
    if len(vectors):
        n = len(vectors) - 1
        ends = world(vectors[-2:]) if n else world(vectors[-1:])
        names = ("v_i", "v_i+1") if n else ("v_i+1",)
        first = n - len(ends) + 1
        origin = np.asarray(origin, dtype=float)
        out.append(Mark(0, "v radii", LINES, np.stack([np.repeat(origin[None], len(ends), 0), ends], 1)
                        .reshape(-1, 3), ARC, 1.5, where=OTHERS))
        for k, (name, at) in enumerate(zip(names, ends, strict=True)):
            out += [Mark(0, name, DOTS, at[None], ARC, 5.0, where=OTHERS),
                    Mark(0, f"{name} label", LABEL, at[None], ARC, text=labels.ball_point(first + k), where=OTHERS,
                         offset=(8.0, 6.0) if k else (8.0, -20.0))]
    axis = np.asarray(axis_world, dtype=float)
    if np.any(axis):
        seg = shapes.axis_segment(origin, axis, forward=1.6 * size, back=0.5 * size)
        out += [Mark(0, "axis", LINES, seg, AXIS, 3.0),
                Mark(0, "axis origin", DOTS, np.asarray(origin, dtype=float)[None], AXIS, 4.0),
                Mark(0, "angle label", LABEL, seg[1:], AXIS, text=labels.angle(angle_degrees), offset=(10.0, 6.0))]
    return out
