# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball: object picking and arcball rotation as the lecture derives them.

Blender loads this file as the extension's package (``bl_ext.<repo>.pickball``): it only
registers and unregisters.  The lecture's math lives in ``addon/``, what the user touches in
``operators/``, which ``register`` imports: the scripts that import the package for ``addon/``
alone (``scripts/pick.py``, headless) do not pay for the user interface's modules (the package
and what pick.py uses took 22 ms to import with them, 13–17 ms without).
"""


def register():
    from . import operators  # (here, not on import: a script's ``import`` of the package needs none of it)

    operators.register()


def unregister():
    from . import operators

    operators.unregister()
