# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture's math, one module a step, numpy and the standard library only (never bpy):

==============  ===========================================================================
conventions     where Blender's frame (column vectors, camera −Z) meets the slides' (row, +z)
projection      the projection matrices: the slides' fovy/aspect form, a Blender camera's
rays            steps 1–3: screen point -> camera-space ray -> world -> object space
bounds          step 4: bounding sphere and AABB, the ray's quadratic and slab tests
triangles       step 5: ray–triangle by Cramer's rule, barycentric (u, v, w)
clusters        the "multiple bounding volume test": a hierarchy of cluster volumes
geometry        an object's triangles in its own space, with its volumes (built once)
instances       the scene's objects and instances as rows, and the hierarchy over their world boxes
picking         the pipeline over many objects: the one entry point of every pick
batch           the same pipeline for a ray through every pixel (pick maps)
arcball         the arcball slides (and Shoemake's ball)
numinput        a typed angle during a drag, key by key as Blender's transforms take it
clipping        a viewport's clipping region (Alt+B) against the ray: the segment inside it
vec3            dot and cross products written out (the same rounding for one ray and many)
==============  ===========================================================================

Two packages beside them say what else there is:

- ``blender/``: the boundary with Blender, the only code here that imports bpy: views, meshes
  and the depsgraph read into numpy, the geometry cache, the arcball drag that writes an
  object's rotation.
- ``lecture/``: the teaching material, pure like the math: the step-by-step report of a pick
  and a drag, its Markdown, the shapes and colours of its figures, the Utah teapot.
"""

from . import (
           arcball,
           batch,
           bounds,
           clipping,
           clusters,
           conventions,
           geometry,
           instances,
           numinput,
           picking,
           projection,
           rays,
           triangles,
           vec3,
)

__all__ = ["arcball", "batch", "bounds", "clipping", "clusters", "conventions", "geometry", "instances", "numinput",
           "picking", "projection", "rays", "triangles", "vec3"]
