# SPDX-License-Identifier: GPL-3.0-or-later
"""An object's pickable geometry in its own space: triangles, their bounding volumes, and the
hierarchy of cluster volumes under them.

Built once per evaluated geometry from flat arrays (as ``foreach_get`` reads them) and shared by
every instance of it; moving the object or the view changes only the ray.  The triangles are kept
as float32 vertex triples in the mesh's order (Blender's own precision; the tests are solved in
float64), with the mesh polygon and the loop-triangle index of each: 44 bytes a triangle, plus
about eight for the clusters (3.6 for their boxes and spheres, 4 for the triangles' Morton
order), made when a ray first walks them (a pick map never does; nor does a small geometry's
first ray: ``clusters_for_a_ray``).
"""

from dataclasses import dataclass

import numpy as np

from . import bounds
from . import clusters as cluster_tree

#: Triangles up to which a geometry's first ray tests every one of them, not the cluster hierarchy
#: (``Geometry.clusters_for_a_ray``): one test of them all costs less than building the hierarchy
#: and walking it.  A UV sphere of 4,992 triangles: 0.73 ms against 1.22 ms (bpy 5.3); one of
#: 16,384 (128 × 64): 1.66 ms against 1.67 ms, where the two meet.
FIRST_RAY_TESTS_ALL = 16_384


@dataclass(frozen=True)
class Geometry:
    tri_a: np.ndarray        # (T, 3) float32, in the mesh's order
    tri_b: np.ndarray
    tri_c: np.ndarray
    polygon: np.ndarray      # (T,) int32: the mesh face (n-gons included) of each triangle
    triangle: np.ndarray     # (T,) int32: its loop-triangle index in the mesh
    sphere_centre: np.ndarray
    sphere_radius: float
    box_min: np.ndarray
    box_max: np.ndarray
    _clusters: cluster_tree.Clusters | None = None  # (``clusters``: made when a ray first walks them)
    _tested_whole: bool = False  # (``clusters_for_a_ray``: a ray has tested every triangle once)

    @property
    def empty(self):
        return len(self.tri_a) == 0

    # float64 views of the vertices, for the callers that want them whole (tests, drawing)
    a = property(lambda self: self.tri_a.astype(np.float64))
    b = property(lambda self: self.tri_b.astype(np.float64))
    c = property(lambda self: self.tri_c.astype(np.float64))

    @property
    def clusters(self):
        """The hierarchy of cluster volumes over the triangles (``clusters.build``), made the first
        time a ray walks it: a pick map, which tests its tiles' triangles, never does.  None for
        an empty geometry."""
        if self._clusters is None and not self.empty:
            size = float(np.abs(self.box_max - self.box_min).max())
            object.__setattr__(self, "_clusters", cluster_tree.build(self.tri_a, self.tri_b, self.tri_c, size))
        return self._clusters

    def clusters_for_a_ray(self):
        """The hierarchy a ray walks (``clusters``), or None: this ray tests every triangle.  A
        geometry of up to ``FIRST_RAY_TESTS_ALL`` triangles is tested whole by its first ray,
        which makes nothing (a first click in a scene of many small objects builds no hierarchy
        of them); the second ray makes the hierarchy, which every later one walks.  The walk finds
        what a test of every triangle finds, to the bit (``clusters.nearest``)."""
        if self._clusters is None and not self._tested_whole and len(self.tri_a) <= FIRST_RAY_TESTS_ALL:
            object.__setattr__(self, "_tested_whole", True)
            return None
        return self.clusters

    @property
    def nbytes(self):
        """The memory the geometry holds (its arrays, and its clusters once made)."""
        own = sum(x.nbytes for x in (self.tri_a, self.tri_b, self.tri_c, self.polygon, self.triangle))
        return own + (self._clusters.nbytes if self._clusters is not None else 0)

    def vertices_of(self, k):
        """The three vertices (float64) of the triangle stored at index k."""
        return tuple(np.asarray(x[k], dtype=np.float64) for x in (self.tri_a, self.tri_b, self.tri_c))

    def index_of_triangle(self, triangle):
        """Where the mesh's loop triangle ``triangle`` is stored."""
        return int(np.flatnonzero(self.triangle == triangle)[0])

    @classmethod
    def from_arrays(cls, vertices, triangles, polygons=None):
        """vertices (V, 3) float, triangles (T, 3) vertex indices, polygons (T,) face indices.

        Triangles with a non-finite vertex (NaN, inf) are dropped: they cannot be hit, and they must
        not poison the bounds.  A geometry with no triangle left is empty: never hit.
        """
        v = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
        tri = np.asarray(triangles).reshape(-1, 3)
        if tri.dtype.kind not in "iu":
            tri = tri.astype(np.int64)
        poly = (np.arange(len(tri)) if polygons is None else np.asarray(polygons)).astype(np.int32).reshape(-1)
        index = np.arange(len(tri), dtype=np.int32)
        if len(tri) and not np.isfinite(v).all():
            keep = np.isfinite(v).all(axis=1)[tri].all(axis=1)
            tri, poly, index = tri[keep], poly[keep], index[keep]
        if not len(tri):
            empty = np.zeros((0, 3), np.float32)
            return cls(empty, empty, empty, poly[:0], index[:0], np.zeros(3), -1.0,
                       np.full(3, np.inf), np.full(3, -np.inf))
        used = np.zeros(len(v), dtype=bool)
        used[tri.ravel()] = True
        pts = v[used].astype(np.float64)
        centre, radius = bounds.bounding_sphere(pts)
        lo, hi = bounds.aabb(pts)
        # (np.take along the rows: the same copies as indexing, several times quicker for (T, 3))
        a, b, c = (np.take(v, tri[:, k], axis=0) for k in range(3))
        return cls(a, b, c, poly, index, centre, float(radius), lo, hi)

    def points(self):
        """The distinct vertices the triangles use (for the tightness report and the tests)."""
        return np.unique(np.concatenate([self.tri_a, self.tri_b, self.tri_c]), axis=0).astype(np.float64)
