# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball: object picking and arcball rotation as the lecture derives them.

Blender loads this file as the extension's package (``bl_ext.<repo>.pickball``): it only
registers and unregisters.  The lecture's math lives in ``addon/``, what the user touches in
``operators/``.
"""

from . import operators


def register():
    operators.register()


def unregister():
    operators.unregister()
