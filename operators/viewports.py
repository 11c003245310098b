# SPDX-License-Identifier: GPL-3.0-or-later
"""The 3D viewports Pickball draws in or shows numbers for, found the one way everything here
finds them, and the draw handlers it adds to them."""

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


_shaders = {}


def builtin_shader(name):
    """Blender's built-in shader ``name``, made on first use (in a draw callback: never in
    background mode) and kept for every later draw."""
    shader = _shaders.get(name)
    if shader is None:
        import gpu
        shader = _shaders[name] = gpu.shader.from_builtin(name)
    return shader


class DrawHandlers:
    """One module's ``SpaceView3D`` draw handlers (WINDOW regions), by name: each added once,
    never in background mode (there is nothing to draw and no shader may be made), and every one
    removed by ``clear`` (safe to call any number of times)."""

    def __init__(self):
        self._handles = {}  # name -> the handle draw_handler_add returned

    def add(self, name, callback, draw_type):
        if bpy.app.background or name in self._handles:
            return
        self._handles[name] = bpy.types.SpaceView3D.draw_handler_add(callback, (), "WINDOW", draw_type)

    def remove(self, name):
        handle = self._handles.pop(name, None)
        if handle is not None:
            bpy.types.SpaceView3D.draw_handler_remove(handle, "WINDOW")

    def clear(self):
        for name in list(self._handles):
            self.remove(name)

    def names(self):
        """The names of the handlers in place (for the tests)."""
        return sorted(self._handles)
