# SPDX-License-Identifier: GPL-3.0-or-later
"""The live pick scene brought up to date while the user does nothing, so that the click finds
it ready: after a file load, an undo, a frame change, objects added or edited, a selection
changed.  Only for windows whose workspace has the Pickball tool active (a user who does not
pick pays nothing), only after ``DELAY`` seconds without a change (an edit in progress, a
playing animation: later), never in background mode (no timers run there: scripts gather at
their first pick).

What a warm-up does is what the next click would have done first (``live.LIVE.get``): gather
again, patch moved objects' rows, compare the pickable objects.  A click in a scene of 100,000
geometry-nodes instances on Blender 4.2 to 4.4 (where they are read one by one) is then as quick
as on 5.0 and newer."""

import time

import bpy

from ..addon.blender import live
from .tool import TOOL_ID

DELAY = 0.3  # seconds without a change before the scene is brought up to date
POLL = 0.5   # seconds between looks while waiting (a playing animation, DELAY changed meanwhile)
_state = {"changed": 0.0}


def tool_active(window):
    """Whether ``window``'s workspace has the Pickball tool active in the 3D view's Object Mode."""
    workspace = window.workspace
    if workspace is None or getattr(workspace, "object_mode", "OBJECT") != "OBJECT":
        return False
    active = workspace.tools.from_space_view3d_mode("OBJECT", create=False)
    return active is not None and active.idname == TOOL_ID


def _on_stale():
    _state["changed"] = time.monotonic()
    if not bpy.app.background and not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=min(DELAY, POLL), persistent=True)  # (set in load_post)


def _playing():
    return any(getattr(w.screen, "is_animation_playing", False) for w in bpy.context.window_manager.windows)


def _tick():
    """The timer: wait for DELAY seconds of quiet, then bring the scene of the first window with
    the tool up to date.  Returns when to run again, or None when done."""
    if not live.LIVE.stale and live.LIVE.scene is not None:
        return None
    quiet = time.monotonic() - _state["changed"]
    if quiet < DELAY:
        return min(max(DELAY - quiet, 0.05), POLL)
    if _playing():
        return POLL
    for window in bpy.context.window_manager.windows:
        if tool_active(window):
            with bpy.context.temp_override(window=window):
                context = bpy.context
                if context.mode == "OBJECT":
                    live.pick_scene(context.evaluated_depsgraph_get(), context.view_layer)
            break
    return None


def register():
    if _on_stale not in live.LIVE.on_stale:
        live.LIVE.on_stale.append(_on_stale)
    _on_stale()  # (a file already open when the add-on is enabled)


def unregister():
    if _on_stale in live.LIVE.on_stale:
        live.LIVE.on_stale.remove(_on_stale)
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
