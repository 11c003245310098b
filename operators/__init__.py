# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user touches, one module each: ``preferences``, the operators ``pick`` and ``rotate``
(the modal arcball), the toolbar ``tool``, the ``overlay`` drawing, the sidebar ``panel`` and the
``reports`` it shows, ``viewports`` (finding and redrawing 3D views).  Registered here in order,
unregistered in reverse, with the handler that ends a drag when a file loads."""

import bpy
from bpy.app.handlers import persistent

from ..addon.blender import cache
from . import panel, pick, preferences, rotate, tool

_modules = (preferences, pick, rotate, panel)


@persistent
def _on_load_pre(*_args):
    """A file is loading: end any drag and remove every overlay (their data is going away)."""
    rotate.end_running()


def register():
    for module in _modules:
        for cls in module.classes:
            bpy.utils.register_class(cls)
    tool.register()
    bpy.types.VIEW3D_MT_object.append(rotate.menu)
    bpy.app.handlers.load_pre.append(_on_load_pre)
    cache.track_updates(True)


def unregister():
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    rotate.end_running()
    cache.track_updates(False)
    bpy.types.VIEW3D_MT_object.remove(rotate.menu)
    tool.unregister()
    for module in reversed(_modules):
        for cls in reversed(module.classes):
            bpy.utils.unregister_class(cls)
