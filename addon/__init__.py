# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture's math, one module per step, and the adapter that reads Blender data.

Pure modules (numpy only, never bpy): conventions, projection, rays (steps 1–3), bounds (step 4),
triangles (step 5), geometry, picking (the pipeline).  ``scene`` is the Blender adapter: import it
explicitly (``from .addon import scene``); it is the one that needs bpy.
"""

from . import conventions, projection, rays, bounds, triangles, geometry, picking  # noqa: F401
