# SPDX-License-Identifier: GPL-3.0-or-later
"""An object's pickable geometry in its own space: triangles and their bounding volumes.

Built once per evaluated geometry from flat arrays (as ``foreach_get`` reads them) and shared by
every instance of it; moving the object or the view changes only the ray.
"""

from dataclasses import dataclass

import numpy as np

from . import bounds


@dataclass(frozen=True)
class Geometry:
    """Triangles <a, b, c> (T, 3) each, the mesh polygon each came from, and the bounds."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    polygon: np.ndarray      # (T,) int: the mesh face (n-gons included) of each triangle
    triangle: np.ndarray     # (T,) int: the loop-triangle index in the mesh
    sphere_centre: np.ndarray
    sphere_radius: float
    box_min: np.ndarray
    box_max: np.ndarray

    @property
    def empty(self):
        return len(self.a) == 0

    @classmethod
    def from_arrays(cls, vertices, triangles, polygons=None):
        """vertices (V, 3) float, triangles (T, 3) vertex indices, polygons (T,) face indices.

        Triangles with a non-finite vertex (NaN, inf) are dropped: they cannot be hit, and they must
        not poison the bounds.  A geometry with no triangle left is empty: never hit.
        """
        v = np.asarray(vertices, dtype=float).reshape(-1, 3)
        tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        poly = (np.arange(len(tri)) if polygons is None else np.asarray(polygons, dtype=np.int64)).reshape(-1)
        index = np.arange(len(tri))
        if len(tri):
            finite = np.isfinite(v).all(axis=1)
            keep = finite[tri].all(axis=1)
            tri, poly, index = tri[keep], poly[keep], index[keep]
        a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
        if len(tri):
            pts = v[np.unique(tri)]
            centre, radius = bounds.bounding_sphere(pts)
            lo, hi = bounds.aabb(pts)
        else:
            centre, radius = np.zeros(3), -1.0
            lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        return cls(a, b, c, poly, index, centre, float(radius), lo, hi)

    def points(self):
        """The distinct vertices the triangles use (for the tightness report and the tests)."""
        return np.unique(np.concatenate([self.a, self.b, self.c]), axis=0)
