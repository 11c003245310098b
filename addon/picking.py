# SPDX-License-Identifier: GPL-3.0-or-later
"""The picking pipeline: one world-space ray against every pickable instance, nearest hit first.

This is the one entry point the operators, the scripts and the teaching report share.  It knows
nothing of Blender: the scene adapter (``scene.py``) hands it ``Pickable`` items.

Per item, as the lecture orders it: the ray into the object's space (step 3), the bounding
volumes (step 4), the triangles (step 5); then the nearest hit across objects by world distance.
Steps 3 and 4 run for all items at once (their inverse world matrices and bounds stacked); step 5
only for the items whose volumes the ray passes, through each geometry's cluster hierarchy.
"""

import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import bounds, clusters, rays, triangles
from .geometry import Geometry
from .vec3 import cross3, dot3

#: ``exact``: bounding sphere and box cull, then triangles.  ``sphere`` / ``box``: bounds only.
MODES = ("exact", "sphere", "box")


class GeometrySlot:
    """An object's Geometry, read the first time a ray needs it.  Until then only a box known to
    contain it (Blender's own bounding box of the evaluated object) stands for it, so a pick reads
    no mesh whose box the ray misses.  Instances of one geometry share one slot."""

    def __init__(self, geometry=None, loader=None, box=None):
        self._geometry, self._loader, self.box = geometry, loader, box

    @property
    def loaded(self):
        return self._geometry is not None

    def get(self):
        if self._geometry is None:
            self._geometry, self._loader = self._loader(), None
        return self._geometry


@dataclass(frozen=True)
class Pickable:
    """One thing the ray can hit: an object, or one instance of it, with its world matrix."""

    object: Any                 # what a hit reports as its object (the adapter's choice)
    name: str                   # the object's name
    instance: Any               # the instancer (collection instance, vertex/GN instancer) or None
    instance_name: str | None
    matrix_world: np.ndarray
    slot: Any                   # a GeometrySlot (or a Geometry, wrapped into one)
    is_instance: bool = False   # a depsgraph instance (also an object's own geometry-nodes instances)

    def __post_init__(self):
        if isinstance(self.slot, Geometry):
            object.__setattr__(self, "slot", GeometrySlot(self.slot))

    @functools.cached_property
    def inverse_world(self):
        """M_world⁻¹ (step 3), or None for a matrix that cannot be inverted (a zero scale).
        PickScene computes it for all its items at once."""
        return rays.inverse_world(self.matrix_world)

    @property
    def geometry(self):
        return self.slot.get()

    @property
    def label(self):
        return self.name if self.instance_name is None else f"{self.instance_name}/{self.name}"


@dataclass
class Hit:
    """What a pick reports.  location, normal, distance are in world space."""

    object: Any
    name: str
    instance: Any
    instance_name: str | None
    polygon: int | None
    triangle: int | None
    location: np.ndarray
    normal: np.ndarray
    distance: float
    barycentric: tuple | None     # (u, v, w): p = u a + v b + w c
    t: float                      # the ray parameter (the same in world and object space)
    bounds_passed: list = field(default_factory=list)
    item: Any = None              # the Pickable hit (its geometry, matrices)


#: A geometry not read yet stands in the object-level test by volumes that surely contain its own:
#: Blender's box, padded, and a sphere about the box's centre this many half-diagonals wide (the
#: tight sphere's centre lies in the box and its radius is at most about one half-diagonal).
STAND_IN_SPHERE = 2.2


class PickScene:
    """Pickable items with their per-object arrays stacked once, for steps 3 and 4 over all of
    them at a time.  Build one per scene state and pick through it as often as needed."""

    def __init__(self, items):
        items = list(items)
        pending = [i for i in items if "inverse_world" not in i.__dict__]
        if pending:  # step 3's matrices, all at once
            inverse, ok = rays.inverse_world_many([i.matrix_world for i in pending])
            for item, inv, good in zip(pending, inverse, ok, strict=True):
                item.__dict__["inverse_world"] = inv if good else None
        self.items = [i for i in items if i.inverse_world is not None
                      and not (i.slot.loaded and i.geometry.empty)]
        n = len(self.items)
        self.inverse = np.array([i.inverse_world for i in self.items]).reshape(n, 4, 4)
        self.centres, self.radii = np.zeros((n, 3)), np.zeros(n)
        self.box_min, self.box_max = np.zeros((n, 3)), np.zeros((n, 3))
        self.loaded = np.zeros(n, dtype=bool)
        self.empty = np.zeros(n, dtype=bool)  # read, and nothing in it: never hit
        for k, item in enumerate(self.items):
            if item.slot.loaded:
                self._fill(k)
            else:
                lo, hi = (np.asarray(x, dtype=float) for x in item.slot.box)
                pad = 1e-6 * max(float(np.abs(hi - lo).max()), float(np.abs(lo).max()), float(np.abs(hi).max()), 1e-30)
                self.box_min[k], self.box_max[k] = lo - pad, hi + pad
                self.centres[k] = (lo + hi) / 2.0
                self.radii[k] = STAND_IN_SPHERE * np.linalg.norm(hi - lo) / 2.0 + pad

    def _fill(self, k):
        geo = self.items[k].geometry
        self.centres[k], self.radii[k] = geo.sphere_centre, geo.sphere_radius
        self.box_min[k], self.box_max[k] = geo.box_min, geo.box_max
        self.loaded[k] = True
        self.empty[k] = geo.empty

    def load(self, indices=None):
        """Read the geometry of these items (default: all) if it is not read yet."""
        todo = np.flatnonzero(~self.loaded) if indices is None else [k for k in indices if not self.loaded[k]]
        for k in todo:
            self._fill(k)
        return len(todo)

    @classmethod
    def of(cls, items):
        return items if isinstance(items, cls) else cls(items)

    def object_rays(self, origin_w, direction_w):
        """Step 3 for every item: (s, d), each (N, 3), by the inverse world matrices (written out
        as ``rays.transform_points`` is, so they round alike)."""
        lin, tr = self.inverse[:, :3, :3], self.inverse[:, :3, 3]
        o, v = origin_w[None, :], direction_w[None, :]
        with np.errstate(over="ignore", invalid="ignore"):  # a ray that does not fit: it hits nothing
            s = o[..., 0:1] * lin[:, :, 0] + o[..., 1:2] * lin[:, :, 1] + o[..., 2:3] * lin[:, :, 2] + tr
            d = v[..., 0:1] * lin[:, :, 0] + v[..., 1:2] * lin[:, :, 1] + v[..., 2:3] * lin[:, :, 2]
        return s, d

    def bounds_t(self, s, d, mode, rows=slice(None)):
        """Step 4 for every item (or those ``rows``; s and d are theirs): the sphere's and the
        box's smallest positive t (inf: missed; 0 for a volume the mode does not test)."""
        t_sphere, t_box = bounds.ray_volumes(s, d, self.centres[rows], self.radii[rows], self.box_min[rows],
                                             self.box_max[rows], mode)
        empty = self.empty[rows]
        return np.where(empty, np.inf, t_sphere), np.where(empty, np.inf, t_box)


def world_normal(normal_object, inverse_world):
    """An object-space normal into world space: by the inverse transpose of M_world, renormalised
    (so non-uniform and negative scale keep it perpendicular to the surface)."""
    n = inverse_world[:3, :3].T @ normal_object
    length = np.linalg.norm(n)
    return n / length if length > 0 else n


def item_hit(item, s, d, mode, origin_w):
    """Step 5 for one item whose bounding volumes the ray passed: its nearest Hit, or None (in a
    volume mode, the point on that volume)."""
    geo = item.geometry
    if mode == "exact":
        found = clusters.nearest(s, d, geo)
        if found is None:
            return None
        k, t, u, v = found
        w = 1.0 - u - v
        a, b, c = geo.vertices_of(k)
        p = triangles.barycentric_point(a, b, c, u, v)
        n_obj = cross3(b - a, c - a)
        polygon, tri, bary = int(geo.polygon[k]), int(geo.triangle[k]), (u, v, w)
    else:
        t, p = volume_point(s, d, geo, mode)
        if mode == "sphere":
            n_obj = p - geo.sphere_centre
        else:  # the box face the point lies on
            size = np.maximum(geo.box_max - geo.box_min, 1e-300)
            rel = np.stack([(p - geo.box_min) / size, (geo.box_max - p) / size])
            side, axis = np.unravel_index(np.argmin(rel), rel.shape)
            n_obj = np.zeros(3)
            n_obj[axis] = -1.0 if side == 0 else 1.0
        polygon = tri = bary = None
    location = rays.transform_points(item.matrix_world, p)
    return Hit(item.object, item.name, item.instance, item.instance_name, polygon, tri, location,
               world_normal(n_obj, item.inverse_world), float(distance(location, origin_w)),
               bary, float(t), item=item)


def volume_point(s, d, geo, mode):
    """Where rays (s, d) (one or many) first meet ``geo``'s bounding sphere ("sphere") or box
    ("box"): (t, the point in object space; inf and NaN for a miss), solved from the start near
    the sphere's centre (``rays.start_near``) as ``bounds.ray_volumes`` tests it, the point taken
    from there too."""
    t_shift, near = rays.start_near(s, d, geo.sphere_centre)
    if mode == "sphere":
        t = bounds.ray_sphere(near, d, geo.sphere_centre, geo.sphere_radius, -t_shift)
    else:
        t = bounds.ray_aabb(near, d, geo.box_min, geo.box_max, -t_shift)
    return t_shift + t, near + t[..., None] * d


def distance(p, q):
    """|p − q| over the last axis, written out (see ``vec3``)."""
    diff = np.asarray(p, dtype=float) - q
    return np.sqrt(dot3(diff, diff))


#: Infinities and NaNs are data in the pipeline, not accidents: a test whose numbers overflow or
#: divide by zero (a ray parallel to a slab, a ray too far out to be computed) answers "no hit",
#: and every result is checked for being finite.  So numpy keeps quiet about them (a warning on a
#: user's stderr says nothing they can act on): ``np.errstate(**IEEE_SPECIALS_ARE_DATA)``.
IEEE_SPECIALS_ARE_DATA = {"over": "ignore", "invalid": "ignore", "divide": "ignore", "under": "ignore"}

#: A direction longer or shorter than this (its largest component) is scaled into range by a
#: power of two, exactly: its volume tests would overflow or underflow (t = 1/d_x).
DIRECTION_RANGE = (2.0 ** -200, 2.0 ** 200)


def check_ray(origin_w, direction_w):
    """A world ray as two float64 3-vectors: ValueError unless both are finite and the direction
    is not zero.  A direction out of ``DIRECTION_RANGE`` comes back scaled into it (t then counts
    along the scaled direction; the ray is the same)."""
    origin_w = np.asarray(origin_w, dtype=float).reshape(3)
    direction_w = np.asarray(direction_w, dtype=float).reshape(3)
    if not (np.isfinite(origin_w).all() and np.isfinite(direction_w).all()) or not direction_w.any():
        raise ValueError("a ray needs a finite origin and a finite, non-zero direction")
    big = float(np.abs(direction_w).max())
    if not DIRECTION_RANGE[0] <= big <= DIRECTION_RANGE[1]:
        direction_w = np.ldexp(direction_w, -np.frexp(big)[1])  # largest component into [0.5, 1)
    return origin_w, direction_w


def hits_along(items, origin_w, direction_w, mode="exact"):
    """Every item's nearest hit along the world ray, nearest first (the order click-cycling steps
    through), and the labels of the items whose bounding volumes the ray passed.

    Hits are compared by world distance: object-space lengths differ between objects."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    origin_w, direction_w = check_ray(origin_w, direction_w)
    with np.errstate(**IEEE_SPECIALS_ARE_DATA):
        return _hits_along(PickScene.of(items), origin_w, direction_w, mode)


def _hits_along(scene, origin_w, direction_w, mode):
    if not scene.items:
        return [], []
    s, d = scene.object_rays(origin_w, direction_w)
    t_sphere, t_box = scene.bounds_t(s, d, mode)
    passed = np.isfinite(t_sphere) & np.isfinite(t_box)
    stand_ins = np.flatnonzero(passed & ~scene.loaded)
    if len(stand_ins):  # read what the ray may hit, and test its own volumes
        scene.load(stand_ins)
        ts, tb = scene.bounds_t(s[stand_ins], d[stand_ins], mode, stand_ins)
        t_sphere[stand_ins], t_box[stand_ins] = ts, tb
        passed[stand_ins] = np.isfinite(ts) & np.isfinite(tb)
    passed_idx = np.flatnonzero(passed)
    passed = [scene.items[k].label for k in passed_idx]
    found = []
    for k in passed_idx:
        hit = item_hit(scene.items[k], s[k], d[k], mode, origin_w)
        if hit is not None:
            found.append(hit)
    found.sort(key=lambda h: h.distance)
    for hit in found:
        hit.bounds_passed = passed
    return found, passed


def pick(items, origin_w, direction_w, mode="exact"):
    """The nearest hit along the world ray, or None.  Returns (hit, bounds_passed)."""
    found, passed = hits_along(items, origin_w, direction_w, mode)
    return (found[0] if found else None), passed
