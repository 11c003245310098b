# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user touches, one module each: ``preferences``, the operators ``pick`` and ``rotate``
(the modal arcball), the toolbar ``tool`` (its icon in ``icons/``), the ``overlay`` drawing, the
sidebar's two panels: ``lecture`` (the lecture drawn live in the viewport, step by step; its gpu
drawing in ``lecture_draw``) and ``panel`` (the last pick's and drag's numbers, kept by
``reports``; how both show numbers in ``display``), ``student`` (a student's exercise file
loaded, its steps run by the tool), ``viewports`` (finding and redrawing 3D views), ``warmup``
(the live pick scene brought up to date in idle time).  Their classes are
registered here in order and unregistered in reverse, with the handlers that end a drag when a
file loads or an undo runs."""

import bpy
from bpy.app.handlers import persistent

from ..addon.blender import cache
from . import lecture, panel, pick, preferences, rotate, student, tool, warmup

_modules = (preferences, pick, rotate, student, lecture, panel)


@persistent
def _on_load_pre(*_args):
    """A file is loading: end any drag and remove every overlay (their data is going away)."""
    rotate.end_running()


@persistent
def _on_undo_pre(*_args):
    """An undo or redo is about to run (from a script: the operator swallows the keys): end any
    drag first, the object restored, so that the step undone is the one before the drag."""
    rotate.end_session()


_HANDLERS = (("load_pre", _on_load_pre), ("undo_pre", _on_undo_pre), ("redo_pre", _on_undo_pre))


def register():
    for module in _modules:
        for cls in module.classes:
            bpy.utils.register_class(cls)
    tool.register()
    bpy.types.VIEW3D_MT_object.append(rotate.menu)
    for name, handler in _HANDLERS:
        getattr(bpy.app.handlers, name).append(handler)
    cache.track_updates(True)
    warmup.register()


def unregister():
    warmup.unregister()
    for name, handler in _HANDLERS:
        if handler in getattr(bpy.app.handlers, name):
            getattr(bpy.app.handlers, name).remove(handler)
    rotate.end_running()  # the object restored before the operator goes (Blender frees it uncancelled)
    cache.track_updates(False)
    bpy.types.VIEW3D_MT_object.remove(rotate.menu)
    tool.unregister()
    for module in reversed(_modules):
        for cls in reversed(module.classes):
            bpy.utils.unregister_class(cls)
    student.forget()
