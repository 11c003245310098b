# SPDX-License-Identifier: GPL-3.0-or-later
"""The picking pipeline: one world-space ray against every pickable instance, nearest hit first.

This is the one entry point the operators, the scripts and the teaching report share.  It knows
nothing of Blender: the scene adapter (``scene.py``) hands it ``Pickable`` items.

Per item, as the lecture orders it: the ray into the object's space (step 3), the bounding
volumes (step 4), the triangles (step 5); then the nearest hit across objects by world distance.
"""

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import bounds, rays, triangles
from .geometry import Geometry

#: ``exact``: bounding sphere and box cull, then triangles.  ``sphere`` / ``box``: bounds only.
MODES = ("exact", "sphere", "box")


@dataclass(frozen=True)
class Pickable:
    """One thing the ray can hit: an object, or one instance of it, with its world matrix."""

    object: Any                 # what a hit reports as its object (the adapter's choice)
    name: str                   # the object's name
    instance: Any               # the instancer (collection instance, vertex/GN instancer) or None
    instance_name: str | None
    matrix_world: np.ndarray
    geometry: Geometry
    is_instance: bool = False   # a depsgraph instance (also an object's own geometry-nodes instances)
    inverse_world: np.ndarray = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "inverse_world", rays.inverse_world(self.matrix_world))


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


def world_normal(normal_object, inverse_world):
    """An object-space normal into world space: by the inverse transpose of M_world, renormalised
    (so non-uniform and negative scale keep it perpendicular to the surface)."""
    n = inverse_world[:3, :3].T @ normal_object
    length = np.linalg.norm(n)
    return n / length if length > 0 else n


def _hit_item(item, origin_w, direction_w, mode):
    """(passed_bounds, Hit or None) for one item."""
    geo = item.geometry
    if item.inverse_world is None or geo.empty:
        return False, None
    s, d = rays.object_ray(origin_w, direction_w, item.inverse_world)
    m = item.matrix_world
    t_sphere = float(bounds.ray_sphere(s, d, geo.sphere_centre, geo.sphere_radius)) if mode != "box" else 0.0
    t_box = float(bounds.ray_aabb(s, d, geo.box_min, geo.box_max)) if mode != "sphere" else 0.0
    if not (np.isfinite(t_sphere) and np.isfinite(t_box)):
        return False, None
    if mode == "exact":
        found = triangles.nearest_triangle(s, d, geo.a, geo.b, geo.c)
        if found is None:
            return True, None
        k, t, u, v = found
        w = 1.0 - u - v
        p = u * geo.a[k] + v * geo.b[k] + w * geo.c[k]
        n_obj = np.cross(geo.b[k] - geo.a[k], geo.c[k] - geo.a[k])
        polygon, tri, bary = int(geo.polygon[k]), int(geo.triangle[k]), (u, v, w)
    else:
        t = t_sphere if mode == "sphere" else t_box
        p = s + t * d
        if mode == "sphere":
            n_obj = p - geo.sphere_centre
        else:  # the box face the point lies on
            size = np.maximum(geo.box_max - geo.box_min, 1e-300)
            rel = np.stack([(p - geo.box_min) / size, (geo.box_max - p) / size])
            side, axis = np.unravel_index(np.argmin(rel), rel.shape)
            n_obj = np.zeros(3)
            n_obj[axis] = -1.0 if side == 0 else 1.0
        polygon = tri = bary = None
    location = m[:3, :3] @ p + m[:3, 3]
    hit = Hit(item.object, item.name, item.instance, item.instance_name, polygon, tri, location,
              world_normal(n_obj, item.inverse_world), float(np.linalg.norm(location - origin_w)),
              bary, float(t), item=item)
    return True, hit


def hits_along(items, origin_w, direction_w, mode="exact"):
    """Every item's nearest hit along the world ray, nearest first (the order click-cycling steps
    through), and the names of the items whose bounding volumes the ray passed.

    Hits are compared by world distance: object-space lengths differ between objects."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    origin_w = np.asarray(origin_w, dtype=float)
    direction_w = np.asarray(direction_w, dtype=float)
    if not (np.isfinite(origin_w).all() and np.isfinite(direction_w).all()) or not direction_w.any():
        raise ValueError("a ray needs a finite origin and a finite, non-zero direction")
    passed, found = [], []
    for item in items:
        ok, hit = _hit_item(item, origin_w, direction_w, mode)
        if ok:
            passed.append(item.name if item.instance_name is None else f"{item.instance_name}/{item.name}")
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
