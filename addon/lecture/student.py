# SPDX-License-Identifier: GPL-3.0-or-later
"""A student's exercise file in the viewport (issue #17): a click's and a drag's steps run
through the student's functions (``exercise.call_step``), each in the slides' conventions,
converted here at the seam (``conventions``), with Pickball's own answer wherever the file has
no such step or its step raises or returns nonsense (for that click only).  Pure: the scene comes
in as Pickball's ``picking.PickScene``, the view as a ``rays.View``; what comes out is Pickball's
own kinds (a world ray, ``picking.Hit`` items, ball vectors and axes), so the pick and the drag
go on as they do with Pickball's steps.

What was done is recorded for the panel and the overlay: per click (``Click``) and per drag
(``DragRecord``) each step that failed (its message and the line of the student's file), the
first step whose answer differs from Pickball's on the same inputs, and the student's ray,
volumes and hit beside Pickball's.

The viewport runs the steps one by one (camera_ray, camera_to_world, world_to_object,
ray_sphere, ray_aabb, ray_triangle; ball_point, axis_angle, axis_to_object), not the student's
``pick`` (which needs every triangle of the scene as lists): the nearest of the student's hits is
chosen by world distance, as Pickball chooses.  Which triangles ray_triangle is asked about is
Pickball's acceleration (the leaf clusters the student's object ray reaches, nearest first, at
most ``MAX_TRIANGLES``), not a step of the lecture.
"""

import contextlib
import math
import signal
import threading
from dataclasses import dataclass, field

import numpy as np

from .. import arcball, clusters, conventions, picking, rays
from . import exercise

#: triangles of one object the student's ray_triangle is asked about in a click (nearest first)
#: seconds one call of a student's step may take in the viewport before it is stopped (and
#: Pickball's answer used for that click): a step that never returns must not hang Blender
STEP_SECONDS = 1.0
#: seconds the file's own top-level code may take when it is loaded
LOAD_SECONDS = 5.0


class StepTookTooLong(BaseException):
    """Raised inside a student's step that runs past ``STEP_SECONDS`` (by SIGALRM)."""


@contextlib.contextmanager
def time_limit(seconds):
    """Stop the Python code run inside after ``seconds`` (a timer signal raising
    ``StepTookTooLong`` between its bytecodes) where that can be done: on the main thread of a
    system with SIGALRM, the signal's own handler put back after.  A step stuck inside one long C
    call (a numpy call on a huge array) ends when that call returns."""
    if not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(_signum, _frame):
        raise StepTookTooLong(f"took longer than {seconds:g} s (stopped)")
    old = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


MAX_TRIANGLES = 2048
#: rows up to which the student's step 4 is asked of every row (the lecture's "for each object");
#: past it only of the rows whose world boxes the student's ray reaches
ALL_ROWS_UP_TO = 192
#: how far apart the student's answer and Pickball's may be and still be the same (relative, as the
#: grader compares: ``exercise.RTOL``)
RTOL = exercise.RTOL
#: screen points whose ball vectors a drag keeps (a drag has one per mouse position)
MAX_POINTS = 100_000
#: the order the steps are taken in a click and a drag (the first that differs is named)
PICK_ORDER = ("camera_ray", "camera_to_world", "world_to_object", "ray_sphere", "ray_aabb", "ray_triangle")
DRAG_ORDER = ("ball_point", "axis_angle", "axis_to_object")


def view_axes(view):
    """The contract's camera: u, v, n_axis (right, up, forward into the screen) and eye, world space."""
    inv = rays.inverse_view(view.view_matrix)
    return inv[:3, 0].copy(), inv[:3, 1].copy(), -inv[:3, 2], inv[:3, 3].copy()


def _size(*xs):
    """The size of the numbers a step is given (what its answer's tolerance is scaled to)."""
    out = 0.0
    for x in xs:
        a = np.asarray(x, dtype=float)
        if a.size:
            out = max(out, float(np.abs(a[np.isfinite(a)]).max(initial=0.0)))
    return out


@dataclass
class Volume:
    """One object's bounding volumes as the student's steps met them on the student's ray and
    Pickball's on Pickball's (object space): t of the sphere and the box (None: missed, or not
    tested), and the object's world matrix (Blender's form), for drawing."""
    label: str
    matrix_world: np.ndarray
    centre: np.ndarray
    radius: float
    box_min: np.ndarray
    box_max: np.ndarray
    start: np.ndarray        # the student's object-space ray
    direction: np.ndarray
    t_sphere: float | None = None
    t_box: float | None = None
    ref_t_sphere: float | None = None
    ref_t_box: float | None = None

    @property
    def differs(self):
        return not (_same_t(self.t_sphere, self.ref_t_sphere) and _same_t(self.t_box, self.ref_t_box))


def _same_t(a, b):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= RTOL * (abs(b) + 1.0)


@dataclass
class Record:
    """What a student's steps did in one click or drag: ``failures`` (step -> why Pickball's was
    used: the message and the line), ``missing`` (the steps the file does not have), ``skipped``
    (step -> why its contract does not apply to this view: Pickball's used), ``diverged``
    (the first step, in the lecture's order, whose answer differs from Pickball's on the same
    inputs, and how), and ``used`` (the steps of the file that answered)."""
    failures: dict = field(default_factory=dict)
    missing: list = field(default_factory=list)
    used: list = field(default_factory=list)
    differed: dict = field(default_factory=dict)   # step -> the first difference's text
    skipped: dict = field(default_factory=dict)    # step -> why its contract does not apply here
    order: tuple = PICK_ORDER

    @property
    def diverged(self):
        """(step, how) of the first step in the lecture's order that differs, or None."""
        for step in self.order:
            if step in self.differed:
                return step, self.differed[step]
        return None


@dataclass
class Click(Record):
    """One click through the student's steps: the screen point, the world rays (the student's,
    used, and Pickball's), each object's volumes, the student's nearest hit and Pickball's."""
    x_s: float = 0.0
    y_s: float = 0.0
    mode: str = "exact"
    ray: tuple | None = None
    ref_ray: tuple | None = None
    volumes: list = field(default_factory=list)
    hit: tuple | None = None       # (label, t, world point) of the student's nearest hit
    ref_hit: tuple | None = None   # Pickball's on Pickball's ray
    error: str | None = None       # Pickball's own code failed on the student's answers
    report_stamp: int | None = None  # the pick report it belongs to (the operators say)

    @property
    def ray_differs(self):
        if self.ray is None or self.ref_ray is None:
            return False
        scale = _size(*self.ref_ray) + 1.0
        return any(np.linalg.norm(np.asarray(a) - b) > RTOL * scale for a, b in zip(self.ray, self.ref_ray,
                                                                                     strict=True))

    @property
    def hit_differs(self):
        if self.hit is None or self.ref_hit is None:
            return (self.hit is None) != (self.ref_hit is None)
        return self.hit[0] != self.ref_hit[0] or \
            np.linalg.norm(np.asarray(self.hit[2]) - self.ref_hit[2]) > RTOL * (_size(self.ref_hit[2]) + 1.0)


@dataclass
class DragRecord(Record):
    order: tuple = DRAG_ORDER
    pairs: int = 0


def _describe(step, answer):
    """An answer in a line of the panel: its numbers to 4 significant digits."""
    def short(x):
        if x is None:
            return "None"
        if isinstance(x, (tuple, list, np.ndarray)):
            return "(" + ", ".join(short(y) for y in x) + ")"
        return f"{float(x):.4g}"
    return short(answer)


class Student:
    """A loaded student module and what its steps did last (``click``, ``drag``)."""

    def __init__(self, module, path):
        self.module, self.path = module, path
        self.click = None
        self.drag = None
        self.stamp = 0  # grows with each click and drag recorded
        self.latest = None  # "click" or "drag": which was recorded last

    def has(self, step):
        return callable(getattr(self.module, step, None))

    @property
    def steps(self):
        """The contract's steps the file has (of ``exercise.STEPS``)."""
        return [s for s in exercise.STEPS if self.has(s)]

    # --- one call --------------------------------------------------------------------------------

    def call(self, record, step, args, scale=1.0):
        """The step's answer for the click or drag ``record``: the student's when it answers in the
        contract's form, else Pickball's (the failure recorded; the student's step is not asked
        again in this click); the difference from Pickball's recorded."""
        if not self.has(step):
            if step not in record.missing:
                record.missing.append(step)
            return exercise.REFERENCE[step](*args)
        if step in record.failures:
            return exercise.REFERENCE[step](*args)
        try:
            with time_limit(STEP_SECONDS):
                got = exercise.call_step(self.module, step, *args, fallback=False)
        except StepTookTooLong as exc:
            got = exercise.StepCall(None, False, f"{step}: {exc}")
        except BaseException as exc:  # (the student's code: even SystemExit costs this click only)
            got = exercise.StepCall(None, False, f"{step}: {exercise.describe_exception(exc, self.path)}")
        if not got.student:
            record.failures[step] = got.failure
            return exercise.REFERENCE[step](*args)
        if step not in record.used:
            record.used.append(step)
        if step not in record.differed:  # (once it differs, Pickball's answer is not needed again)
            checked, _ = exercise.check_answer(step, exercise.to_plain(exercise.REFERENCE[step](*args)))
            if not exercise.same_answer(step, got.answer, checked, scale):
                record.differed[step] = (f"yours {_describe(step, got.answer)}, "
                                         f"Pickball's {_describe(step, checked)}")
        return got.answer

    # --- a click ---------------------------------------------------------------------------------

    def world_ray(self, view, x_s, y_s, mode="exact"):
        """Steps 1 and 2 for the screen point (x_s, y_s) (y down): the world ray (origin,
        direction) in Blender's numbers (world space is the same in both conventions) by the
        student's camera_ray and camera_to_world; a new click recorded."""
        click = self.click = Click(x_s=float(x_s), y_s=float(y_s), mode=mode)
        self.stamp, self.latest = self.stamp + 1, "click"
        ref = rays.screen_ray(x_s, y_s, view)
        click.ref_ray = (np.asarray(ref[0], dtype=float), np.asarray(ref[1], dtype=float))
        start_c, direction_c = rays.camera_ray(x_s, y_s, view)
        start_c = conventions.lecture_from_blender_camera(start_c)
        direction_c = conventions.lecture_from_blender_camera(direction_c)
        if view.is_perspective and view.shift == (0.0, 0.0):
            args = (float(x_s), float(y_s), float(view.width), float(view.height), view.near, view.m11, view.m22)
            start_c, direction_c = self.call(click, "camera_ray", args, _size(view.near))
        else:  # the contract's camera_ray is a centred perspective view's
            click.skipped["camera_ray"] = ("the exercise's camera_ray is a centred perspective view's; this view "
                                           "is orthographic or shifted")
        u, v, n_axis, eye = view_axes(view)
        s_w, d_w = self.call(click, "camera_to_world",
                             (np.asarray(start_c, dtype=float), np.asarray(direction_c, dtype=float), u, v, n_axis,
                              eye), _size(start_c, direction_c, eye))
        s_w, d_w = np.asarray(s_w, dtype=float), np.asarray(d_w, dtype=float)
        try:
            picking.check_ray(s_w, d_w)
        except ValueError:
            click.failures["camera_to_world"] = "camera_to_world: a zero direction: Pickball's"
            s_w, d_w = click.ref_ray
        click.ray = (s_w, d_w)
        return s_w, d_w

    def hits(self, scene, origin_w, direction_w, mode="exact"):
        """Steps 3 to 5 for the world ray in ``scene`` (a PickScene) by the student's world_to_object,
        ray_sphere, ray_aabb and ray_triangle: every object's nearest hit, nearest first (as
        ``picking.hits_along``), Pickball's ``Hit`` items.  Pickball's own nearest hit on its own
        ray is recorded beside them."""
        click = self.click if self.click is not None else Click(mode=mode)
        click.mode = mode
        try:
            if click.ref_ray is not None:
                ref, _ = picking.pick(scene, *click.ref_ray, mode)
                click.ref_hit = None if ref is None else (ref.name if ref.instance_name is None else
                                                          f"{ref.instance_name}/{ref.name}", ref.t,
                                                          np.asarray(ref.location, dtype=float))
        except ValueError:
            click.ref_hit = None
        origin_w, direction_w = picking.check_ray(origin_w, direction_w)
        if len(scene) <= ALL_ROWS_UP_TO:
            ks = np.arange(len(scene))
        else:
            with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
                ks = np.sort(scene.reached(origin_w, direction_w, mode)[0])
        if len(ks):
            scene.load(ks)
        found = []
        with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
            for k in ks:
                hit = self._item(click, scene, int(k), origin_w, direction_w, mode)
                if hit is not None:
                    found.append(hit)
        found.sort(key=lambda h: h.distance)
        passed = [v.label for v in click.volumes if _passes(v, mode)]
        for hit in found:
            hit.bounds_passed = passed
        if found:
            h = found[0]
            click.hit = (h.name if h.instance_name is None else f"{h.instance_name}/{h.name}", h.t,
                         np.asarray(h.location, dtype=float))
        return found

    def _item(self, click, scene, k, origin_w, direction_w, mode):
        item = scene.items[k]
        geo = item.geometry
        if geo.empty:
            return None
        world = conventions.row_from_column(item.matrix_world)
        s, d = self.call(click, "world_to_object", (origin_w, direction_w, world), _size(origin_w, world))
        s, d = np.asarray(s, dtype=float), np.asarray(d, dtype=float)
        # Pickball's own volumes are met by Pickball's own ray (what the lecture draws of them)
        ref_s, ref_d = exercise.reference_world_to_object(*(click.ref_ray or (origin_w, direction_w)), world)
        volume = Volume(item.label, np.asarray(item.matrix_world, dtype=float), geo.sphere_centre,
                        float(geo.sphere_radius), geo.box_min, geo.box_max, s, d)
        click.volumes.append(volume)
        scale = _size(s, geo.sphere_centre, geo.sphere_radius)
        if mode in ("exact", "sphere"):
            volume.t_sphere = self.call(click, "ray_sphere", (s, d, geo.sphere_centre, float(geo.sphere_radius)),
                                        scale)
            volume.ref_t_sphere = exercise.reference_ray_sphere(ref_s, ref_d, geo.sphere_centre, geo.sphere_radius)
        if mode in ("exact", "box") and (mode == "box" or volume.t_sphere is not None):
            volume.t_box = self.call(click, "ray_aabb", (s, d, geo.box_min, geo.box_max), _size(s, geo.box_min,
                                                                                                  geo.box_max))
        if mode in ("exact", "box"):
            volume.ref_t_box = exercise.reference_ray_aabb(ref_s, ref_d, geo.box_min, geo.box_max)
        if mode == "exact" and volume.ref_t_sphere is None:
            volume.ref_t_box = None  # (Pickball's culls at the sphere too: its box is not asked)
        if not _passes(volume, mode):
            return None
        if mode != "exact":
            t = volume.t_sphere if mode == "sphere" else volume.t_box
            p = s + t * d
            if mode == "sphere":
                n_obj = p - geo.sphere_centre
            else:
                size = np.maximum(geo.box_max - geo.box_min, 1e-300)
                rel = np.stack([(p - geo.box_min) / size, (geo.box_max - p) / size])
                side, axis = np.unravel_index(np.argmin(rel), rel.shape)
                n_obj = np.zeros(3)
                n_obj[axis] = -1.0 if side == 0 else 1.0
            return self._hit(item, k, t, origin_w, direction_w, n_obj, None, None, None)
        best = None
        for j in self._triangles(geo, s, d):
            a, b, c = geo.vertices_of(j)
            got = self.call(click, "ray_triangle", (s, d, a, b, c), scale)
            if got is not None and (best is None or got[0] < best[1][0]):
                best = (j, got)
        if best is None:
            return None
        j, (t, u, v, w) = best
        a, b, c = geo.vertices_of(j)
        return self._hit(item, k, t, origin_w, direction_w, np.cross(b - a, c - a), int(geo.polygon[j]),
                         int(geo.triangle[j]), (u, v, w))

    @staticmethod
    def _triangles(geo, s, d):
        """The triangles the student's ray_triangle is asked about: those of the leaf clusters
        the object ray reaches (Pickball's acceleration), nearest first."""
        n = len(geo.tri_a)
        if geo.clusters is None:
            return range(min(n, MAX_TRIANGLES))
        with np.errstate(**picking.IEEE_SPECIALS_ARE_DATA):
            nodes, _ = clusters.leaf_candidates(s, d, geo.clusters, 0.0)
        return geo.clusters.triangles_of(nodes)[:MAX_TRIANGLES].tolist()

    @staticmethod
    def _hit(item, k, t, origin_w, direction_w, n_obj, polygon, tri, bary):
        location = origin_w + float(t) * direction_w
        if not np.isfinite(location).all():  # (a t too big to be a point: no hit)
            return None
        return picking.Hit(item.object, item.name, item.instance, item.instance_name, polygon, tri, location,
                           picking.world_normal(np.asarray(n_obj, dtype=float), item.inverse_world),
                           float(picking.distance(location, origin_w)), bary, float(t), item=item, index=k)

    # --- a drag ----------------------------------------------------------------------------------

    def drag_steps(self, view, turn):
        """The steps a lecture-ball drag on the object of ``turn`` (``drag.Turn``) takes with the
        student's ball_point, axis_angle and axis_to_object: a ``DragSteps`` (recorded as the
        last drag once it asks for a step)."""
        return DragSteps(self, DragRecord(), view, turn.local_axes)

    def _dragged(self, record):
        """A drag's steps were first asked for (a press that never moves is no drag: the click's
        record stays the last)."""
        if self.drag is not record:
            self.drag = record
            self.stamp, self.latest = self.stamp + 1, "drag"


class DragSteps:
    """What ``ArcballDrag`` asks of the lecture's ball when a student's file is loaded: the ball
    point, the rotation between two ball points in the ball's frame (camera space: x right, y
    up, z toward the viewer, the contract's as it is), by the student's steps."""

    def __init__(self, student, record, view, local_axes):
        self.student, self.record, self.view = student, record, view
        self.u, self.v, self.n_axis, _ = view_axes(view)
        self.view_rotation = np.asarray(view.view_matrix, dtype=float)[:3, :3]
        self.local_axes = np.asarray(local_axes, dtype=float)
        self.points = {}  # (x_s, y_s, w, h) -> v, as the student's ball_point gave it

    def ball_point(self, x_s, y_s, w, h):
        """v for the screen point, each point's asked once (the lecture's drawing of the drag asks
        again, from a draw callback: the student's code is not run there)."""
        key = (float(x_s), float(y_s), float(w), float(h))
        if key not in self.points:
            self.student._dragged(self.record)
            if len(self.points) >= MAX_POINTS:
                self.points.clear()
            self.points[key] = np.asarray(self.student.call(self.record, "ball_point", key), dtype=float)
        return self.points[key].copy()

    def rotation(self, v_i, v_j, before_camera):
        """(unit camera-space axis, angle) of the turn from v_i to v_j: the student's axis_angle,
        its axis into the object by the student's axis_to_object (the object's rotation after
        ``before_camera``, the drag's camera-space rotation so far) and back into the ball's frame
        by Pickball's inverse (so a wrong axis_to_object turns the object wrongly)."""
        record = self.record
        self.student._dragged(record)
        record.pairs += 1
        axis, angle = self.student.call(record, "axis_angle", (np.asarray(v_i, dtype=float),
                                                                np.asarray(v_j, dtype=float)))
        axis, angle = np.asarray(axis, dtype=float), float(angle)
        if not axis.any() or not math.isfinite(angle):
            return np.zeros(3), 0.0
        q_world = _camera_to_world(self.view_rotation, before_camera)
        rotation = np.stack([arcball.rotate_vector(q_world, self.local_axes[:, k]) for k in range(3)], axis=1)
        a_o = np.asarray(self.student.call(record, "axis_to_object",
                                           (axis / np.linalg.norm(axis), self.u, self.v, self.n_axis,
                                            conventions.row_from_column(rotation))), dtype=float)
        a_c = self.view_rotation @ (rotation @ a_o)
        length = float(np.linalg.norm(a_c))
        if not (math.isfinite(length) and length > 0.0):
            return np.zeros(3), 0.0
        return a_c / length, angle


def _camera_to_world(view_rotation, q_camera):
    axis_c, angle = arcball.axis_angle(q_camera)
    if not axis_c.any():
        return arcball.IDENTITY.copy()
    return arcball.quaternion(view_rotation.T @ axis_c, angle)


def _passes(volume, mode):
    if mode == "sphere":
        return volume.t_sphere is not None
    if mode == "box":
        return volume.t_box is not None
    return volume.t_sphere is not None and volume.t_box is not None
