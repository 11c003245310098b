# SPDX-License-Identifier: GPL-3.0-or-later
"""The 3D viewports Pickball draws in or shows numbers for, found the one way everything here
finds them."""

import bpy


def view3d_areas(screen=None):
    """The 3D viewport areas of ``screen``, or of every window's screen."""
    if screen is not None:
        screens = [screen]
    else:
        try:
            screens = [w.screen for w in bpy.context.window_manager.windows]
        except AttributeError:  # no window manager (Blender as a module, before a file loads)
            return []
    return [area for s in screens if s is not None for area in s.areas if area.type == "VIEW_3D"]


def tag_redraw(context=None):
    """Redraw the 3D viewports of the context's screen (or of every window): what they draw from
    Pickball's state has changed."""
    screen = getattr(context, "screen", None) if context is not None else None
    for area in view3d_areas(screen):
        area.tag_redraw()
