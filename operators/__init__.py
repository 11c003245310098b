# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user touches: preferences now; the pick/arcball operators, tool and overlays (#3)."""

import bpy

from . import preferences

_modules = (preferences,)


def register():
    for module in _modules:
        for cls in module.classes:
            bpy.utils.register_class(cls)


def unregister():
    for module in reversed(_modules):
        for cls in reversed(module.classes):
            bpy.utils.unregister_class(cls)
