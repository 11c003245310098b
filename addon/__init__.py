# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture's math, one module per step, and the adapter that reads Blender data.

Pure modules (numpy and mathutils only, never bpy): conventions, projection, rays (steps 1–3),
bounds (step 4), triangles (step 5), clusters and geometry (the cached object-space geometry),
picking (the pipeline), batch (pick maps), arcball and drag (the arcball slides), lab (the
step-by-step report).  ``scene`` is the Blender adapter: import it
explicitly (``from .addon import scene``); it is the one that needs bpy.
"""

from . import conventions, projection, rays, bounds, triangles, clusters, geometry, picking, batch  # noqa: F401
from . import arcball, drag, lab  # noqa: F401
