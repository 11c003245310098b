# SPDX-License-Identifier: GPL-3.0-or-later
"""Viewport overlays with the ``gpu`` module: after a pick the hit point and the hit triangle;
during a drag the arcball circle, the arc being dragged and the rotation axis.

Every part is drawn where it belongs.  The 2D parts (the ball's rim, the dragged arc and its end
points, the hit point) are pixels of the region the action happens in: they are drawn there
only, never in the other quadrants of a quad view, another 3D view or another window.  The 3D
parts (the hit triangle, the axis) are in the scene: they are drawn in every 3D view of the
window the action happens in, each in its own view.  A ``SpaceView3D`` draw callback runs for
every WINDOW region of every 3D view; each one asks ``bpy.context`` which region it draws
(``where``) and compares it with the region and window the operator ran in.

Drawing is kept apart from the operators: they say what to draw (``show_pick`` with a Hit,
``show_drag`` with an ``ArcballDrag``); this module owns the draw handlers (``_handlers``, a
``viewports.DrawHandlers``) and removes every one of them on
``clear`` (confirm, cancel, error, file load, unregister).  Shaders are made on first draw, never
in background mode.  A draw callback never raises: one whose object is gone draws nothing.
``drawn`` records which regions drew which part since the last ``show_*`` (for the tests).

While the lecture is drawn in the viewport (``lecture``'s toggle), these markers give way
(``give_way``): the lecture draws the same things, and more, in the figures' colours; the state
here stays as it is (the lecture reads the drag in progress from ``live_drag``).
"""

import math

import bpy
import numpy as np

from ..addon import arcball
from . import viewports

PICK_SECONDS = 3.0  # how long the pick markers stay
HIT_COLOR = (1.0, 0.55, 0.1, 1.0)
TRIANGLE_COLOR = (1.0, 0.85, 0.2, 0.45)
BALL_COLOR = (0.85, 0.85, 0.9, 0.8)
ARC_COLOR = (0.2, 0.8, 1.0, 1.0)
AXIS_COLOR = (1.0, 0.3, 0.3, 1.0)

_handlers = viewports.DrawHandlers()
#: pick: {"point", "triangle", "where"}; drag: {"drag", "height", "where"}; where: (window, region)
#: pointers of the region the action happens in
_state = {"pick": None, "drag": None}
drawn = {}  # part name -> the (window, region) pointers that drew it since the last show_*
_give_way = {"on": False}


def where(context):
    """(window, region) pointers of the context's region (None for what it lacks)."""
    window, region = getattr(context, "window", None), getattr(context, "region", None)
    return (window.as_pointer() if window is not None else None,
            region.as_pointer() if region is not None else None)


def _here(part, state, region_only):
    """Whether the region drawing now is where ``part`` of ``state`` goes: the action's region
    (2D parts) or any 3D view region of its window (3D parts); recorded in ``drawn``."""
    here = where(bpy.context)
    want = state.get("where") or (None, None)
    ok = here == want if region_only else here[0] == want[0]
    if ok:
        drawn.setdefault(part, set()).add(here)
    return ok


def give_way(on):
    """Whether the markers here draw nothing (the lecture in the viewport draws them instead)."""
    _give_way["on"] = bool(on)


def live_drag():
    """The drag in progress and the (window, region) pointers of its region, or None."""
    state = _state["drag"]
    return None if not state else (state["drag"], state["where"])


def _draw(kind, coords, color, width=1.0, point_size=None):
    import gpu
    from gpu_extras.batch import batch_for_shader
    shader = viewports.builtin_shader("UNIFORM_COLOR")
    batch = batch_for_shader(shader, kind, {"pos": [tuple(map(float, c)) for c in coords]})
    gpu.state.blend_set("ALPHA")
    if point_size:
        gpu.state.point_size_set(point_size)
    gpu.state.line_width_set(width)
    shader.uniform_float("color", color)
    batch.draw(shader)
    gpu.state.line_width_set(1.0)
    gpu.state.point_size_set(1.0)
    gpu.state.blend_set("NONE")


# --- pick markers ------------------------------------------------------------------------------

def show_pick(context, hit):
    """Mark the hit point (in the context's region) and the hit triangle (in every 3D view of its
    window) for a few seconds; None clears."""
    _state["pick"] = None
    for part in ("hit point", "hit triangle"):
        drawn.pop(part, None)
    if hit is not None and hit.triangle is not None:
        g, m = hit.item.geometry, hit.item.matrix_world
        tri = [m[:3, :3] @ v + m[:3, 3] for v in g.vertices_of(g.index_of_triangle(hit.triangle))]
        _state["pick"] = {"point": hit.location.copy(), "triangle": tri, "where": where(context)}
    elif hit is not None:
        _state["pick"] = {"point": hit.location.copy(), "triangle": None, "where": where(context)}
    if _state["pick"] is None:
        _handlers.remove("pick")
        _handlers.remove("pick_2d")
    else:
        _handlers.add("pick", _draw_pick, "POST_VIEW")
        _handlers.add("pick_2d", _draw_pick_2d, "POST_PIXEL")
        if not bpy.app.background:
            if bpy.app.timers.is_registered(_expire_pick):
                bpy.app.timers.unregister(_expire_pick)
            bpy.app.timers.register(_expire_pick, first_interval=PICK_SECONDS)
    viewports.tag_redraw(context)


def _expire_pick():
    _state["pick"] = None
    _handlers.remove("pick")
    _handlers.remove("pick_2d")
    viewports.tag_redraw()


def _draw_pick():
    """The hit triangle (3D): in every 3D view of the pick's window."""
    if _give_way["on"]:
        return
    pick = _state["pick"]
    if not pick or pick["triangle"] is None or not _here("hit triangle", pick, region_only=False):
        return
    import gpu
    gpu.state.depth_test_set("NONE")
    _draw("TRIS", pick["triangle"], TRIANGLE_COLOR)
    _draw("LINES", _loop(pick["triangle"]), HIT_COLOR, width=2.0)


def _draw_pick_2d():
    """The hit point (2D): in the region clicked, where its view puts the point now."""
    if _give_way["on"]:
        return
    pick = _state["pick"]
    if not pick or not _here("hit point", pick, region_only=True):
        return
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    xy = location_3d_to_region_2d(bpy.context.region, bpy.context.region_data, pick["point"])
    if xy is not None:
        _draw("POINTS", [xy], HIT_COLOR, point_size=8.0)


def _loop(points):
    return [p for i in range(len(points)) for p in (points[i], points[(i + 1) % len(points)])]


# --- the drag ----------------------------------------------------------------------------------

def show_drag(context, drag, region_height):
    """Draw ``drag`` (an ArcballDrag) until ``clear``: its ball and arc in the context's region,
    its axis in every 3D view of its window."""
    _state["drag"] = {"drag": drag, "height": region_height, "where": where(context)}
    for part in ("ball", "axis"):
        drawn.pop(part, None)
    _handlers.add("drag_2d", _draw_drag_2d, "POST_PIXEL")
    _handlers.add("drag_3d", _draw_drag_3d, "POST_VIEW")


def _region_xy(points_screen, height):
    """Screen points (y down) -> region pixels (y up), for POST_PIXEL drawing."""
    return [(float(x), float(height - y)) for x, y in points_screen]


def ball_outline(drag, segments=96):
    """The arcball's rim on the screen (y down): the whole region's ellipse for the lecture's
    ball (the unit circle of the 2 × 2 square), the object's circle for Shoemake's."""
    t = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    if drag.ball == "lecture":
        w, h = drag.view.width, drag.view.height
        return np.c_[(np.cos(t) + 1) * w / 2, (1 - np.sin(t)) * h / 2]
    return np.c_[drag.centre[0] + drag.radius * np.cos(t), drag.centre[1] - drag.radius * np.sin(t)]


def arc_points(drag, samples=24):
    """The arc dragged on the ball, from the first point to the last, as screen points (y down):
    the great-circle arc between the two ball vectors, projected back orthographically."""
    v0, v1 = drag.ball_vector(drag.points[0]), drag.ball_vector(drag.points[-1])
    axis, angle = arcball.rotation_between(v0, v1)
    if not axis.any():
        return np.empty((0, 2))
    vs = [arcball.rotate_vector(arcball.quaternion(axis, a), v0) for a in np.linspace(0, angle, samples)]
    return np.array([ball_to_screen(drag, v) for v in vs])


def ball_to_screen(drag, v):
    if drag.ball == "lecture":
        w, h = drag.view.width, drag.view.height
        return np.array([(v[0] + 1) * w / 2, (1 - v[1]) * h / 2])
    return np.array([drag.centre[0] + drag.radius * v[0], drag.centre[1] - drag.radius * v[1]])


def _draw_drag_2d():
    """The ball's rim, the arc and its end points (2D): in the region dragged in only."""
    if _give_way["on"]:
        return
    state = _state["drag"]
    if not state or not _here("ball", state, region_only=True):
        return
    drag, height = state["drag"], state["height"]
    _draw("LINE_STRIP", _region_xy(np.vstack([ball_outline(drag), ball_outline(drag)[:1]]), height), BALL_COLOR)
    arc = arc_points(drag)
    if len(arc) > 1:
        _draw("LINE_STRIP", _region_xy(arc, height), ARC_COLOR, width=3.0)
    _draw("POINTS", _region_xy([drag.points[0], drag.points[-1]], height), ARC_COLOR, point_size=7.0)


def _draw_drag_3d():
    """The rotation axis through the object's origin (3D): in every 3D view of the drag's window."""
    if _give_way["on"]:
        return
    state = _state["drag"]
    if not state:
        return
    drag = state["drag"]
    axis_c, angle = arcball.axis_angle(drag.total_camera())
    if not axis_c.any():
        return
    axis_w = drag.view_rotation.T @ axis_c
    try:
        origin = np.array(drag.obj.matrix_world.translation)
        size = max(float(np.abs(np.array(drag.obj.dimensions)).max()), 0.5)
    except ReferenceError:  # the object is gone (deleted, undone): the drag ends at its next tick
        return
    if not _here("axis", state, region_only=False):
        return
    import gpu
    gpu.state.depth_test_set("NONE")
    _draw("LINES", [origin - axis_w * size, origin + axis_w * size], AXIS_COLOR, width=2.0)


def end_drag():
    """Remove the drag's overlays (ball, arc, axis); pick markers stay until they expire."""
    _state["drag"] = None
    _handlers.remove("drag_2d")
    _handlers.remove("drag_3d")
    viewports.tag_redraw()


def clear():
    """Remove every draw handler and forget what was drawn (safe to call any number of times)."""
    _state["pick"] = None
    _state["drag"] = None
    drawn.clear()
    _handlers.clear()
    if bpy.app.timers.is_registered(_expire_pick):
        bpy.app.timers.unregister(_expire_pick)
    viewports.tag_redraw()


def handlers():
    """The names of the draw handlers in place (for the tests)."""
    return _handlers.names()
