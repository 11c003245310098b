# SPDX-License-Identifier: GPL-3.0-or-later
"""What a ray can hit, read off Blender's depsgraph: one ``Pickable`` per drawn instance, with the
visibility and selectability rules of Blender's click-select."""

import bpy
import numpy as np

from ..picking import GeometrySlot, Pickable
from . import cache as geometry_cache
from .meshes import read_geometry
from .views import matrix

#: Object types whose evaluated geometry is a mesh that the viewport draws (and Blender's
#: ray casts hit): meshes with their modifiers, curves, text and surfaces, metaballs.
GEOMETRY_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}


def unselectable_by_collection():
    """The objects in a collection with selection disabled (``Collection.hide_select``)."""
    return {o.as_pointer() for c in bpy.data.collections if c.hide_select for o in c.objects}


def is_pickable(obj, view_layer, selectable_only=True, unselectable=None):
    """Hidden (eye), disabled in viewports, in an excluded or hidden collection: not pickable.
    With ``selectable_only``, neither is an unselectable object (``hide_select``, its own or a
    collection's it is in: ``unselectable``, from ``unselectable_by_collection``)."""
    if not obj.visible_get(view_layer=view_layer):
        return False
    if selectable_only:
        if unselectable is None:
            unselectable = unselectable_by_collection()
        if obj.hide_select or obj.as_pointer() in unselectable:
            return False
    return True


def geometry_key(inst, ob, owner):
    """Which geometry an instance shows, as a cache key (owner's session_uid, tag): an object's
    own evaluated geometry (also what its collection and vertex instances show), or one of the
    geometries an object makes as instances of its own (a curve's mesh, geometry-nodes
    instances), told apart by their evaluated data."""
    if inst.is_instance and owner == ob.original and ob.data is not None:
        return (owner.session_uid, ob.data.as_pointer())
    return (ob.original.session_uid, 0)


def geometry_slot(key, inst, ob, depsgraph, cache):
    """The geometry an instance shows: from the cache, or read when a ray first needs it (its
    stand-in until then: Blender's bounding box of the evaluated object).  What an object makes as
    instances of its own (geometry-nodes output) lives only while the depsgraph is iterated: read
    at once."""
    geo = cache.entries.get(key)
    if geo is not None:
        return GeometrySlot(geo)
    if key[1] != 0:
        return GeometrySlot(cache.get(key, lambda: read_geometry(ob)))
    original = ob.original
    corners = np.array([list(c) for c in ob.bound_box], dtype=float)
    if not np.isfinite(corners).all():
        return GeometrySlot(cache.get(key, lambda: read_geometry(ob)))
    return GeometrySlot(loader=lambda: cache.get(key, lambda: read_geometry(original.evaluated_get(depsgraph))),
                        box=(corners.min(axis=0), corners.max(axis=0)))


def pickables(depsgraph, view_layer=None, selectable_only=True, cache=None):
    """Everything the depsgraph draws as geometry, as Pickable items: one per instance.

    A hit reports the original object (not the evaluated copy) and, for an instance, the original
    instancer (the collection-instance empty, the vertex or geometry-nodes instancer).  Visibility
    is the instancer's for instances (the instanced objects may live in an excluded collection).
    Instances of one geometry share one Geometry; geometry comes from ``cache``, read only when
    it is not there.  The default is ``cache.CACHE`` while ``track_updates`` keeps it in step
    with Blender (the add-on does, from register to unregister), else a cache for this call only:
    a cache nobody keeps up to date would answer with stale geometry.
    """
    if cache is None:
        cache = geometry_cache.CACHE if geometry_cache.tracking() else geometry_cache.GeometryCache()
    view_layer = view_layer or depsgraph.view_layer
    items = []
    seen = set()
    slots = {}
    unselectable = unselectable_by_collection() if selectable_only else set()
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in GEOMETRY_TYPES:
            continue
        owner = inst.parent.original if inst.is_instance and inst.parent else ob.original
        if not is_pickable(owner, view_layer, selectable_only, unselectable):
            continue
        key = geometry_key(inst, ob, owner)
        seen.add(key)
        slot = slots.get(key)
        if slot is None:
            slot = slots[key] = geometry_slot(key, inst, ob, depsgraph, cache)
        original = ob.original
        # (an object's own geometry-set instances, e.g. a curve's mesh or geometry-nodes output,
        # have the object itself as instancer: those are not instances of another object)
        instancer = owner if inst.is_instance and owner != original else None
        items.append(Pickable(original, original.name, instancer,
                              instancer.name if instancer else None,
                              matrix(inst.matrix_world), slot, inst.is_instance))
    unseen = [k for k in cache.entries if k not in seen]
    if unseen:  # keep what is only hidden now; free what is gone from the file
        alive = {o.session_uid for o in bpy.data.objects}
        for key in unseen:
            if key[0] not in alive:
                del cache.entries[key]
    return items
