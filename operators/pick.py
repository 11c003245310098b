# SPDX-License-Identifier: GPL-3.0-or-later
"""``pickball.pick``: select the object under the mouse with the lecture's pipeline, the way the
Tweak tool's click-select does (a click selects only it, Shift+click toggles, a click on nothing
deselects all, clicking again at the same spot cycles to the next object behind), and only what
click-select could select in that viewport (``selectable``: its Selectable and Visibility toggles,
local view, the clipping region).  Ctrl+click deselecting is Pickball's own."""

import bpy
import numpy as np

from ..addon import conventions, picking, rays
from ..addon.blender import live, selectable, views
from . import overlay, preferences, reports, student

MODE_ITEMS = preferences.MODE_ITEMS
CYCLE_RADIUS = 4  # pixels: a click this close to the last one cycles through what lies behind


class PickState:
    """Where the last pick was, for cycling (one per Blender session, as Blender's own)."""

    last = None  # (region pointer, x, y)
    same_spot = False  # whether the last pick was at the spot of the one before


def view_of(context):
    """The View of the 3D viewport region the operator runs in, or None."""
    region, rv3d = context.region, context.region_data
    if region is None or rv3d is None or getattr(context.area, "type", None) != "VIEW_3D":
        return None
    return views.view_from_region(region, rv3d)


def selection_target(hit):
    """What a click on a hit selects: the instancer for an instance (as Blender does)."""
    return hit.instance if hit.instance is not None else hit.object


def ray_at(view, x, y):
    """The world ray through region point (x, y) (region coordinates: y up from the bottom)."""
    return rays.screen_ray(*conventions.screen_from_region(x, y, view.height), view)


#: What a click does to the selection, as ``pickball.arcball_rotate`` records it for its execute():
#: the press's pick again, on the object it picked, without a view.
SELECTION_ITEMS = [
    ("KEEP", "Keep", "Leave the selection as it is (a script's call, the menu)"),
    ("SET", "Select", "Select only the object and make it active (a click)"),
    ("ADD", "Extend", "Add the object to the selection and make it active (Shift+click)"),
    ("REMOVE", "Deselect", "Remove the object from the selection (Ctrl+click; Shift+click on the active object)"),
    ("CLEAR", "Deselect All", "Deselect everything (a click on nothing)"),
]


class Pick:
    """A pick's outcome: ``obj`` (the object selected by it, or None), ``hit``, and what it did to the
    selection: ``action`` (a ``SELECTION_ITEMS`` key) on ``target`` (the object clicked, or None).
    ``done``: whether Blender's click-select would count the click as done (an undo step): an
    object under the mouse, even one already selected ("so undo pushes are predictable", as
    view3d.select has it), or a click on nothing that deselected something."""

    __slots__ = ("obj", "hit", "action", "target", "done")

    def __init__(self, obj, hit, action, target, done=True):
        self.obj, self.hit, self.action, self.target, self.done = obj, hit, action, target, done

    def __iter__(self):  # obj, hit = pick_at(...)
        return iter((self.obj, self.hit))


def apply_selection(context, action, obj):
    """Change the selection as a click does (``SELECTION_ITEMS``): the one place a click selects."""
    view_layer = context.view_layer
    if action == "CLEAR":
        for other in context.selected_objects:
            other.select_set(False)
    elif action == "REMOVE":
        obj.select_set(False)
    elif action in ("SET", "ADD"):
        if action == "SET":
            for other in context.selected_objects:
                if other != obj:
                    other.select_set(False)
        obj.select_set(True)
        view_layer.objects.active = obj


def selectable_hits(context, view, x, y, mode, every=True):
    """The hits at region point (x, y) that Blender's click-select could select in this viewport
    (``selectable.ClickSelect``: its toggles, local view, the clipping region), nearest first, and
    the scene picked in (``live``: kept between clicks).  With ``every`` False only the nearest
    is looked for (``picking.pick``, front to back), unless the viewport's rules skip it: a click
    that does not cycle needs no more.  With a student's file loaded (``student``) its steps
    make the ray and the hits, Pickball's where they fail."""
    depsgraph = context.evaluated_depsgraph_get()
    scene = live.pick_scene(depsgraph, context.view_layer)
    exercise = student.active()
    if exercise is None:
        origin, direction = ray_at(view, x, y)
    else:
        origin, direction = student.world_ray(exercise, view, *conventions.screen_from_region(x, y, view.height),
                                              mode, lambda: ray_at(view, x, y))
    rules = selectable.ClickSelect.of(context)
    clipped = rules.clip_ray(origin, direction)
    if clipped is None:  # the ray misses the clipping region: nothing there is drawn
        return [], scene
    start, planes = clipped
    if exercise is not None:
        hits = student.hits(exercise, scene, start, direction, mode)
        if hits is not None:
            return rules.filter(hits, planes, target=selection_target), scene
    if not every:
        nearest, _ = picking.pick(scene, start, direction, mode)
        hits = rules.filter([nearest] if nearest is not None else [], planes, target=selection_target)
        if hits or nearest is None:
            return hits, scene
    hits, _ = picking.hits_along(scene, start, direction, mode)
    return rules.filter(hits, planes, target=selection_target), scene


def pick_at(context, x, y, *, extend=False, deselect=False, mode="exact", cycle="next", view=None):
    """Pick at region point (x, y) and change the selection as Blender's click-select does.
    At the spot of the last pick, with the active object under the mouse, ``cycle="next"`` picks
    the object behind it (a click) and ``cycle="keep"`` keeps it (a press that may start a drag:
    the release cycles, if there was no drag).  Returns a ``Pick`` (it unpacks as (selected
    object or None, its Hit)).  ``view``: the context's region's (``view_of``) unless given (a
    camera's, for a script or a benchmark without a viewport)."""
    view = view if view is not None else view_of(context)
    if view is None:
        raise RuntimeError("picking needs a 3D viewport region")
    region = context.region
    here = (region.as_pointer() if region is not None else 0, x, y)
    last = PickState.last
    near_last = (last is not None and last[0] == here[0]
                 and max(abs(last[1] - x), abs(last[2] - y)) <= CYCLE_RADIUS)
    # every hit along the ray only where the click may cycle through them
    hits, scene = selectable_hits(context, view, x, y, mode, every=near_last)
    reports.record_pick(view, scene, *conventions.screen_from_region(x, y, view.height), mode)
    student.note_pick(reports.latest()[1])
    targets, target_hits = [], []
    for hit in hits:  # one entry per selectable object, nearest first
        t = selection_target(hit)
        if t not in targets:
            targets.append(t)
            target_hits.append(hit)
    PickState.last = here
    active = context.view_layer.objects.active
    if not targets:
        PickState.same_spot = False
        action = "KEEP" if (extend or deselect) else "CLEAR"
        done = action == "CLEAR" and bool(context.selected_objects)
        apply_selection(context, action, None)
        overlay.show_pick(context, None)
        return Pick(None, None, action, None, done)
    k = 0
    PickState.same_spot = near_last and active in targets and not (extend or deselect)
    if PickState.same_spot:
        k = targets.index(active) + (1 if cycle == "next" else 0)
        k %= len(targets)
    obj, hit = targets[k], target_hits[k]
    if deselect:
        action = "REMOVE"
    elif extend:
        action = "REMOVE" if obj.select_get() and obj == active else "ADD"
    else:
        action = "SET"
    apply_selection(context, action, obj)
    overlay.show_pick(context, hit)
    return Pick(obj if obj.select_get() else None, hit, action, obj)


class PICKBALL_OT_pick(bpy.types.Operator):
    """Select the object under the mouse: the lecture's picking ray, bounding volumes and
    triangles (Shift toggles, Ctrl deselects; clicking again cycles to the object behind)"""

    bl_idname = "pickball.pick"
    bl_label = "Pickball Pick"
    bl_options = {"REGISTER", "UNDO"}

    x: bpy.props.IntProperty(name="X", description="Region x of the click, in pixels from the region's left")
    y: bpy.props.IntProperty(name="Y", description="Region y of the click, in pixels from the region's bottom")
    extend: bpy.props.BoolProperty(name="Extend", description="Toggle the object in the selection (Shift+click)")
    deselect: bpy.props.BoolProperty(name="Deselect",
                                     description="Remove the object from the selection (Ctrl+click)")
    mode: bpy.props.EnumProperty(name="Mode", description="How the picking ray is tested against each object",
                                 items=MODE_ITEMS, default="exact")

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def invoke(self, context, event):
        self.x, self.y = event.mouse_region_x, event.mouse_region_y
        self.extend, self.deselect = event.shift, event.ctrl
        if not self.properties.is_property_set("mode"):
            self.mode = preferences.default(context, "pick_mode", self.mode)
        return self.execute(context)

    def execute(self, context):
        if view_of(context) is None:
            self.report({"ERROR"}, "Pickball Pick runs in a 3D viewport")
            return {"CANCELLED"}
        picked = pick_at(context, self.x, self.y, extend=self.extend, deselect=self.deselect, mode=self.mode)
        hit = picked.hit
        if hit is None:
            self.report({"INFO"}, "Nothing under the mouse")
        else:
            self.report({"INFO"}, f"Picked {selection_target(hit).name} at {np.round(hit.location, 4).tolist()}")
        # as view3d.select: nothing under the mouse and nothing deselected is no undo step
        return {"FINISHED"} if picked.done else {"CANCELLED"}


classes = (PICKBALL_OT_pick,)
