# SPDX-License-Identifier: GPL-3.0-or-later
"""One arcball drag on one Blender object: the state the modal operator and scripts/arcball.py
share (one code path), on top of the pure math in ``arcball``; and ``Turn``, what a drag and the
operator's execute() share: a world-space turn about the object's origin written into its
rotation property.

Frames, as the lecture's "Object-space Rotation Axis" slide takes them: the arcball's axis is in
view (camera) space; the inverse view rotation takes it to world space, and the inverse of the
object's world rotation to the object's own space, where the rotation is applied *before* the
world transform (on the right of the object's rotation): the object turns about its own origin,
its location and scale unchanged.

The object's world matrix is M = P · B: B its own transform (location, delta and own rotation,
scale), P everything above it (parents, parent inverse, constraints), read off as M · B⁻¹.  The
world axis goes into B's frame by P⁻¹ and into the object's space by the inverse of B's rotation
(delta · own).  Only rotations are composed into the rotation property, so a non-uniformly scaled
object stays a rotation with the same scale (no shear): the axis passes through the rotation part
only.  Under a parent with non-uniform scale the turn is a rotation in the object's frame whose
world axis is the parent-mapped one (exact for uniform parent scale, as tested).

Screen points are the lecture's (x, y): origin top-left, y down, over a w × h screen.
"""

import math

import numpy as np
from mathutils import Euler, Quaternion

from .. import arcball, numinput, rays

SNAP_STEP = math.radians(5.0)
PRECISION = 0.1  # Shift: mouse motion counts a tenth, as in Blender's transforms
ROTATION_PATHS = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}


def rotation_path(obj):
    """The rotation property the object's rotation mode uses."""
    return ROTATION_PATHS.get(obj.rotation_mode, "rotation_euler")


def save_rotation(obj):
    """Everything a drag changes, exactly (the floats as Blender stores them)."""
    return {"rotation_euler": tuple(obj.rotation_euler), "rotation_quaternion": tuple(obj.rotation_quaternion),
            "rotation_axis_angle": tuple(obj.rotation_axis_angle), "rotation_mode": obj.rotation_mode}


def restore_rotation(obj, saved):
    obj.rotation_mode = saved["rotation_mode"]
    obj.rotation_euler = saved["rotation_euler"]
    obj.rotation_quaternion = saved["rotation_quaternion"]
    obj.rotation_axis_angle = saved["rotation_axis_angle"]


def property_quaternion(saved):
    """The rotation the object's own rotation property holds (deltas not included), as (w, x, y, z)."""
    mode = saved["rotation_mode"]
    if mode == "QUATERNION":
        q = Quaternion(saved["rotation_quaternion"]).normalized()
    elif mode == "AXIS_ANGLE":
        angle, *axis = saved["rotation_axis_angle"]
        q = Quaternion(axis, angle) if any(axis) else Quaternion()
    else:
        q = Euler(saved["rotation_euler"], mode).to_quaternion()
    return np.array(q)


def delta_quaternion(obj):
    """The object's delta rotation, which Blender applies before its rotation (D · R).  Axis-angle
    mode has no delta rotation in the Python API: identity there."""
    mode = obj.rotation_mode
    if mode == "QUATERNION":
        return np.array(Quaternion(obj.delta_rotation_quaternion).normalized())
    if mode == "AXIS_ANGLE":
        return arcball.IDENTITY.copy()
    return np.array(Euler(obj.delta_rotation_euler, mode).to_quaternion())


def write_rotation(obj, q, saved):
    """Put rotation q (w, x, y, z) into the object's rotation property, in its rotation mode:
    Euler angles kept continuous with the current ones, the quaternion in the current hemisphere,
    locked axes (``lock_rotation``) left as they were when the drag started."""
    mode = saved["rotation_mode"]
    quat = Quaternion(q)
    locks = tuple(obj.lock_rotation)
    if mode == "QUATERNION":
        if any(locks):
            quat = _locked(quat, locks, saved, "XYZ")
        if quat.dot(Quaternion(obj.rotation_quaternion)) < 0:
            quat.negate()
        obj.rotation_quaternion = quat
    elif mode == "AXIS_ANGLE":
        if any(locks):
            quat = _locked(quat, locks, saved, "XYZ")
        axis, angle = quat.to_axis_angle()
        old_angle, *old_axis = obj.rotation_axis_angle
        if np.dot(axis, old_axis) < 0:
            axis, angle = -axis, -angle
        angle += 2 * math.pi * round((old_angle - angle) / (2 * math.pi))
        obj.rotation_axis_angle = (angle, *axis)
    else:
        euler = quat.to_euler(mode, obj.rotation_euler)
        for k in range(3):
            if locks[k]:
                euler[k] = saved["rotation_euler"][k]
        obj.rotation_euler = euler


def _locked(quat, locks, saved, order):
    """Locks for quaternion and axis-angle modes act on the rotation's Euler (XYZ) angles."""
    start = Quaternion(property_quaternion(saved)).to_euler(order)
    euler = quat.to_euler(order, start)
    for k in range(3):
        if locks[k]:
            euler[k] = start[k]
    return euler.to_quaternion()


class Turn:
    """One object's frame at the start of a turn, and what a world-space rotation about the
    object's own origin writes into its rotation property: the code path of a drag
    (``ArcballDrag``) and of the operator's execute() with an axis and an angle.  ValueError for a
    zero scale (nothing to turn)."""

    def __init__(self, obj):
        self.obj = obj
        self.saved = save_rotation(obj)
        self.start_property = property_quaternion(self.saved)
        self.start_basis = arcball.multiply(delta_quaternion(obj), self.start_property)  # D · R
        world4, basis4 = np.array(obj.matrix_world, dtype=float), np.array(obj.matrix_basis, dtype=float)
        if not rays.invertible_many(np.stack([world4, basis4])).all():  # (as a pick tells a zero scale)
            raise ValueError(f"'{obj.name}' has a zero scale: it cannot be rotated")
        world, basis = world4[:3, :3], basis4[:3, :3]
        self.parent_linear = world @ np.linalg.inv(basis)  # P's 3 × 3 part
        self.parent_inverse = np.linalg.inv(self.parent_linear)
        axes = world / np.abs(world).max(axis=0)  # (scaled first: a tiny axis's squares underflow)
        self.local_axes = axes / np.linalg.norm(axes, axis=0)  # the object's axes in world space

    def axis(self, k, space="GLOBAL"):
        """The world axis k (0, 1, 2) of an orientation: the world's ("GLOBAL") or the object's
        own at the start ("LOCAL")."""
        return self.local_axes[:, k].copy() if space == "LOCAL" else np.eye(3)[k]

    def world_to_parent(self, axis_w, angle):
        """A world rotation in the frame of the object's own transform B: the axis by P⁻¹ (a
        mirroring P turns the rotation's sense)."""
        if not np.any(axis_w):
            return np.zeros(3), 0.0
        axis_p = self.parent_inverse @ axis_w
        axis_p /= np.linalg.norm(axis_p)
        return axis_p, (angle if np.linalg.det(self.parent_linear) > 0 else -angle)

    def object_rotation(self, axis_w, angle):
        """A world rotation (unit axis, angle) in the object's space at the start: (axis, angle)."""
        axis_p, angle_p = self.world_to_parent(axis_w, angle)
        return arcball.rotate_vector(conjugate(self.start_basis), axis_p), angle_p

    def apply_world(self, axis_w, angle):
        """Object rotation = its rotation at the start, then the turn by ``angle`` about the world
        axis ``axis_w`` through its origin (applied before the world transform, in its space)."""
        axis_o, angle_o = self.object_rotation(np.asarray(axis_w, dtype=float), float(angle))
        q_obj = arcball.quaternion(axis_o, angle_o) if axis_o.any() else arcball.IDENTITY
        write_rotation(self.obj, arcball.multiply(self.start_property, q_obj), self.saved)

    def restore(self):
        """Cancel: the object's rotation exactly as it was, bit for bit."""
        restore_rotation(self.obj, self.saved)

    def keyframe_if_auto(self, scene):
        """Auto-keying (``tool_settings.use_keyframe_insert_auto``): key the rotation property as
        Blender's transforms do, with the scene's keyframe type, and in the Replace mode only
        where a key already is.  Returns whether auto-keying is on."""
        settings = scene.tool_settings
        if not settings.use_keyframe_insert_auto:
            return False
        options = {"INSERTKEY_REPLACE"} if settings.auto_keying_mode == "REPLACE_KEYS" else set()
        self.obj.keyframe_insert(rotation_path(self.obj), options=options, keytype=settings.keyframe_type)
        return True


def turn_axis(turn, axis, constraint="NONE", orient_type="GLOBAL"):
    """The world axis of a turn as the operator's properties give it: ``axis`` (normalised) with
    no constraint, else the constraint's axis ("X", "Y", "Z") of the orientation.  ValueError for
    a zero or non-finite axis."""
    if constraint != "NONE":
        return turn.axis("XYZ".index(constraint), orient_type)
    a = np.asarray(axis, dtype=float)
    length = float(np.linalg.norm(a)) if np.isfinite(a).all() else 0.0
    if not length > 0.0:
        raise ValueError("the axis must be a finite, non-zero vector")
    return a / length


def ball_on_screen(view, matrix_world, geometry):
    """Shoemake's ball: centred on the object's projected origin, with the radius (pixels) of its
    projected bounding sphere (the sphere's centre and a point r away along the view's up axis)."""
    m = np.asarray(matrix_world, dtype=float)
    centre_px = rays.project_to_screen(m[:3, 3], view)
    radius_px = 0.0
    if geometry is not None and not geometry.empty:
        centre_w = m[:3, :3] @ geometry.sphere_centre + m[:3, 3]
        r_w = geometry.sphere_radius * float(np.linalg.norm(m[:3, :3], axis=0).max())
        up_w = rays.inverse_view(view.view_matrix)[:3, 1]
        a, b = rays.project_to_screen(np.array([centre_w, centre_w + r_w * up_w]), view)
        radius_px = float(np.linalg.norm(b - a))
    if not np.isfinite(centre_px).all():
        centre_px = np.array([view.width / 2.0, view.height / 2.0])
    if not (np.isfinite(radius_px) and radius_px > 1.0):
        radius_px = min(view.width, view.height) / 2.0
    return centre_px, radius_px


class ArcballDrag:
    """A drag in progress: ``move`` for each mouse position, ``restore`` to cancel exactly.

    ``steps`` holds, for every pair of successive positions, the rotation it added: axis in
    camera space, the same axis in the object's space (at that moment), angle in radians.

    ``student``: a loaded exercise file (``addon/lecture/student.Student``), or None.  With one,
    the lecture's ball takes its ball points and each pair's rotation from the student's steps
    (``Student.drag_steps``: ball_point, axis_angle, axis_to_object, Pickball's where they fail);
    everything else is the same.
    """

    def __init__(self, obj, view, start, ball="lecture", geometry=None, student=None):
        if ball not in ("lecture", "shoemake"):
            raise ValueError(f"ball must be 'lecture' or 'shoemake', not {ball!r}")
        self.obj = obj
        self.view = view
        self.ball = ball
        self.turn = Turn(obj)
        t = self.turn
        self.saved, self.start_property, self.start_basis = t.saved, t.start_property, t.start_basis
        self.parent_linear, self.parent_inverse, self.local_axes = t.parent_linear, t.parent_inverse, t.local_axes
        self.view_rotation = np.asarray(view.view_matrix, dtype=float)[:3, :3]  # R: world -> camera
        self.centre, self.radius = ball_on_screen(view, obj.matrix_world, geometry)
        self.points = [np.asarray(start, dtype=float)]  # effective positions (precision applied)
        self.raw_last = np.asarray(start, dtype=float)
        self.offset = np.zeros(2)  # effective minus raw position: what precision motion left
        self.precision = False
        self.snap = False
        self.constraint = None  # None, or (axis index 0..2, "GLOBAL" | "LOCAL")
        self.numeric = None     # a numinput.NumInput once a number is typed
        self.typed_free_axis = None  # the world axis a typed angle turns about, unconstrained
        self.totals = [arcball.IDENTITY.copy()]  # camera-space rotation after each position
        self.steps = []
        self.student_steps = student.drag_steps(view, self.turn) if student is not None and ball == "lecture" \
            else None

    # --- input ------------------------------------------------------------------------------

    def move(self, x, y):
        """The mouse is at screen (x, y): extend the drag and turn the object."""
        raw = np.array([x, y], dtype=float)
        if self.precision:  # a tenth of the motion since the last position
            point = self.points[-1] + (raw - self.raw_last) * PRECISION
            self.offset = point - raw
        else:  # the mouse's own position (after any precision motion, shifted by what it left)
            point = raw + self.offset if self.offset.any() else raw
        self.raw_last = raw
        self.points.append(point)
        self.totals.append(self._total_after(len(self.points) - 1))
        self._record_step(len(self.points) - 1)
        self.apply()

    def set_constraint(self, axis):
        """X, Y, Z pressed: a world axis, pressed again the local axis, a third time none, as
        Blender's transforms cycle.  The whole drag is replayed under the new constraint."""
        if self.constraint and self.constraint[0] == axis:
            self.constraint = (axis, "LOCAL") if self.constraint[1] == "GLOBAL" else None
        else:
            self.constraint = (axis, "GLOBAL")
        self._replay()

    def set_snap(self, on):
        self.snap = bool(on)
        self.apply()

    def type_key(self, kind, char="", ctrl=False, shift=False):
        """A key pressed during the drag, for a typed angle (``numinput``: digits, '.', '-',
        Backspace... as Blender's Rotate takes them): the angle in degrees about the constraint
        axis, or without one about the drag's axis when typing started (the view axis, toward
        the viewer, before any motion).  Returns whether the key was taken."""
        if self.numeric is None or not self.numeric.active:
            if self.numeric is None and not numinput.is_number_key(kind):
                return False
            _, angle = self.turn_world(typed=False)
            free_axis, _ = self.turn_world(typed=False, constrained=False)
            if self.numeric is None:
                self.numeric = numinput.NumInput(math.degrees(angle))
            else:  # typing again after Backspace gave the angle back to the mouse
                self.numeric.original = math.degrees(angle)
            self.typed_free_axis = free_axis
        taken = self.numeric.key(kind, char, ctrl, shift)
        if taken:
            self.apply()
        return taken

    @property
    def typed(self):
        """Whether a typed angle sets the rotation now (not the mouse)."""
        return self.numeric is not None and self.numeric.active

    # --- the rotation -----------------------------------------------------------------------

    def constraint_axis_world(self):
        """The constraint axis in world space, or None."""
        if self.constraint is None:
            return None
        return self.turn.axis(*self.constraint)

    def constraint_axis_camera(self):
        """The constraint axis in camera space (R · a_world), or None."""
        axis_w = self.constraint_axis_world()
        return None if axis_w is None else self.view_rotation @ axis_w

    def view_axis_world(self):
        """The view's axis toward the viewer, in world space (what Rotate turns about, unconstrained)."""
        return self.view_rotation.T @ np.array([0.0, 0.0, 1.0])

    def ball_vector(self, p):
        """Screen point p (y down) -> v on the drag's ball (the lecture's or Shoemake's), projected
        onto the plane perpendicular to the constraint axis when there is one."""
        w, h = self.view.width, self.view.height
        if self.student_steps is not None:
            v = self.student_steps.ball_point(p[0], p[1], w, h)
        elif self.ball == "lecture":
            v = arcball.project_to_sphere(arcball.normalize_to_square(p[0], p[1], w, h))
        else:
            v = arcball.ball_point(p[0], p[1], self.centre, self.radius)
        axis = self.constraint_axis_camera()
        return v if axis is None else arcball.constrain(v, axis)

    def _total_after(self, i):
        """The camera-space rotation after position i: the lecture's ball composes one rotation
        per successive pair; Shoemake's is the quaternion from the start to position i."""
        if self.ball == "lecture":
            before = self.totals[i - 1]
            v_i, v_j = self.ball_vector(self.points[i - 1]), self.ball_vector(self.points[i])
            if self.student_steps is not None:
                axis, angle = self.student_steps.rotation(v_i, v_j, before)
            else:
                axis, angle = arcball.rotation_between(v_i, v_j)
            return arcball.multiply(arcball.quaternion(axis, angle), before) if axis.any() else before
        return arcball.shoemake_quaternion(self.ball_vector(self.points[0]), self.ball_vector(self.points[i]))

    def _record_step(self, i):
        delta = arcball.multiply(self.totals[i], conjugate(self.totals[i - 1]))
        axis_c, angle = arcball.axis_angle(delta)
        axis_p, angle_p = self.world_to_parent(self.view_rotation.T @ axis_c, angle)
        basis_before = arcball.multiply(self.parent_rotation(self.totals[i - 1]), self.start_basis)
        axis_o = arcball.rotate_vector(conjugate(basis_before), axis_p)
        self.steps.append((axis_c, axis_o, angle))

    def _replay(self):
        self.totals = [arcball.IDENTITY.copy()]
        self.steps = []
        for i in range(1, len(self.points)):
            self.totals.append(self._total_after(i))
            self._record_step(i)
        self.apply()

    def camera_to_world(self, q_camera):
        """A camera-space rotation in world space: its axis turned by the inverse view rotation."""
        axis_c, angle = arcball.axis_angle(q_camera)
        if not axis_c.any():
            return arcball.IDENTITY.copy()
        return arcball.quaternion(self.view_rotation.T @ axis_c, angle)

    def world_to_parent(self, axis_w, angle):
        """A world rotation in the frame of the object's own transform B (``Turn.world_to_parent``)."""
        return self.turn.world_to_parent(axis_w, angle)

    def parent_rotation(self, q_camera):
        axis_c, angle = arcball.axis_angle(q_camera)
        axis_p, angle_p = self.world_to_parent(self.view_rotation.T @ axis_c, angle)
        return arcball.quaternion(axis_p, angle_p) if axis_p.any() else arcball.IDENTITY.copy()

    def typed_axis_world(self):
        """The world axis a typed angle turns about: the constraint's, else the one fixed when
        typing started."""
        axis_w = self.constraint_axis_world()
        return self.typed_free_axis if axis_w is None else axis_w

    def total_camera(self):
        """The whole drag's rotation in camera space: the typed angle about its axis, else the
        mouse's rotation (snapped with Ctrl)."""
        if self.typed:
            return arcball.quaternion(self.view_rotation @ self.typed_axis_world(),
                                      math.radians(self.numeric.value))
        q = self.totals[-1]
        return arcball.snap(q, SNAP_STEP) if self.snap else q

    def turn_world(self, typed=True, constrained=True):
        """The whole drag as one world-space turn (unit axis, angle in radians): about the
        constraint axis with a signed angle when there is one, about the typed angle's axis when
        typed, else the rotation's own axis (the view axis for no rotation yet); what the
        operator records and its execute() applies."""
        if typed and self.typed:
            return self.typed_axis_world().copy(), math.radians(self.numeric.value)
        q = self.totals[-1]
        q = arcball.snap(q, SNAP_STEP) if self.snap else q
        axis_c, angle = arcball.axis_angle(q)
        along = self.constraint_axis_world() if constrained else None
        if along is not None:
            if not axis_c.any():
                return along, 0.0
            return along, (angle if float(np.dot(self.view_rotation.T @ axis_c, along)) >= 0 else -angle)
        if not axis_c.any():
            return self.view_axis_world(), 0.0
        axis_w = self.view_rotation.T @ axis_c
        return axis_w / np.linalg.norm(axis_w), angle

    def total_object(self):
        """The whole drag's rotation in the object's space (at the drag's start): (axis, angle)."""
        axis_c, angle = arcball.axis_angle(self.total_camera())
        return self.turn.object_rotation(self.view_rotation.T @ axis_c, angle)

    def apply(self):
        """Object rotation = its rotation at the start, then the drag's rotation about the
        object-space axis (applied before the world transform)."""
        axis_c, angle = arcball.axis_angle(self.total_camera())
        self.turn.apply_world(self.view_rotation.T @ axis_c, angle)

    def restore(self):
        """Cancel: the object's rotation exactly as it was, bit for bit."""
        self.turn.restore()

    def keyframe_if_auto(self, scene):
        """Auto-keying as Blender's transforms do it (``Turn.keyframe_if_auto``)."""
        return self.turn.keyframe_if_auto(scene)

    def header(self):
        """The header text while dragging: angle and axis (a typed number as Blender shows it:
        ``[45|] = 45°``), constraint, snapping, precision."""
        axis_w, angle = self.turn_world()
        value = self.numeric.text_form() if self.typed else f"{math.degrees(angle):.2f}°"
        parts = [f"Arcball ({self.ball}): {value}", "about world ({:.3f}, {:.3f}, {:.3f})".format(*axis_w)]
        if self.constraint:
            parts.append(f"along {'XYZ'[self.constraint[0]]} ({self.constraint[1].lower()})")
        if self.snap:
            parts.append("snap 5°")
        if self.precision:
            parts.append("precision")
        return "  ".join(parts)


def conjugate(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])
