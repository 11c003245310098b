# SPDX-License-Identifier: GPL-3.0-or-later
"""What a ray can hit, read off Blender: every drawn object and instance as a row of an
``instances.InstanceTable``, with the visibility and selectability rules of Blender's
click-select.

Gathering costs Python work per object, so it does as little of it as Blender allows:

- objects: one pass over the view layer's objects, their world matrices and flags read in bulk
  (``foreach_get``), about 1 µs an object (10,000 objects in about 15 ms);
- geometry-nodes instances, on Blender 5.0 and newer (``Object.evaluated_geometry``): their
  transforms read in bulk from the ``instance_transform`` attribute (100,000 in a few ms);
- every other instance (collections, vertices, faces, particles; geometry-nodes instances on
  Blender 4.2 to 4.4): one pass over ``depsgraph.object_instances``, taking only the instances
  (Blender's own iterator: several µs an instance).

Rows showing one geometry share one slot: 10,000 linked duplicates of a mesh read it once.
"""

import bpy
import numpy as np

from ..geometry import Geometry
from ..instances import InstanceTable
from ..picking import GeometrySlot
from . import cache as geometry_cache
from .meshes import mesh_arrays, read_geometry

#: Object types whose evaluated geometry is a mesh that the viewport draws (and Blender's
#: ray casts hit): meshes with their modifiers, curves, text and surfaces, metaballs.
GEOMETRY_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}

#: Whether this Blender reads geometry-nodes instances in bulk (5.0 and newer).
BULK_INSTANCES = hasattr(bpy.types.Object, "evaluated_geometry")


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


def shares_its_mesh(obj):
    """Whether ``obj`` shows its mesh as it is (no modifiers, no shape keys): then every object
    using that mesh shows the same geometry, and they share one slot."""
    return obj.type == "MESH" and not len(obj.modifiers) and getattr(obj.data, "shape_keys", None) is None


class _Names:
    """The objects' names, read when a label asks for one."""

    def __init__(self, objects):
        self.objects = objects

    def __getitem__(self, k):
        return self.objects[k].name

    def __len__(self):
        return len(self.objects)


class _Gather:
    """The rows as they are read: objects by pointer, slots by the geometry they show."""

    def __init__(self, depsgraph, view_layer, selectable_only, cache):
        self.depsgraph, self.view_layer, self.cache = depsgraph, view_layer, cache
        self.selectable_only = selectable_only
        self.unselectable = unselectable_by_collection() if selectable_only else set()
        self.objects, self.object_index = [], {}
        self.pickable = {}                    # owner pointer -> bool
        self.slots, self.slot_index = [], {}  # what a slot shows -> its index
        self.keys = set()                     # cache keys seen
        self.parts = []                       # (entries (16, n), slot, owner, instancer, is_instance), arrays

    # --- objects and slots -------------------------------------------------------------------

    def owner_ok(self, original):
        ptr = original.as_pointer()
        ok = self.pickable.get(ptr)
        if ok is None:
            ok = self.pickable[ptr] = is_pickable(original, self.view_layer, self.selectable_only, self.unselectable)
        return ok

    def object(self, original):
        ptr = original.as_pointer()
        k = self.object_index.get(ptr)
        if k is None:
            k = self.object_index[ptr] = len(self.objects)
            self.objects.append(original)
        return k

    def object_slot(self, original):
        """The slot of an object's own evaluated geometry (shared by the objects showing one
        mesh as it is), cached under the object's key, read when a ray first reaches it."""
        key = (original.session_uid, 0)
        shows = ("mesh", original.data.as_pointer()) if shares_its_mesh(original) else ("object", original.as_pointer())
        self.keys.add(key)
        j = self.slot_index.get(shows)
        if j is not None:
            self.slots[j][1].append(key)
            return j
        return self._object_slot(original, shows, [key])

    def object_slots(self, originals, uids):
        """``object_slot`` for many objects at once (the view layer's), grouped first: the
        objects showing one mesh as it is share its slot."""
        groups = {}
        for k, ob in enumerate(originals):
            shows = ob.data.as_pointer() if ob.type == "MESH" and not len(ob.modifiers) else -1 - k
            groups.setdefault(shows, []).append(k)
        out = np.empty(len(originals), dtype=np.int32)
        for shows, members in groups.items():
            first = originals[members[0]]
            if shows >= 0 and first.data.shape_keys is not None:  # shape keys: each its own
                for k in members:
                    out[k] = self.object_slot(originals[k])
                continue
            keys = [(int(uids[k]), 0) for k in members]
            self.keys.update(keys)
            key = ("mesh", shows) if shows >= 0 else ("object", first.as_pointer())
            j = self.slot_index.get(key)
            if j is None:
                j = self._object_slot(first, key, keys)
            else:
                self.slots[j][1].extend(keys)
            out[members] = j
        return out

    def _object_slot(self, original, shows, keys):
        cache, depsgraph = self.cache, self.depsgraph
        geo = next((g for g in map(cache.entries.get, keys) if g is not None), None)
        if geo is not None:
            slot = GeometrySlot(geo)
        else:
            ob_eval = original.evaluated_get(depsgraph)
            corners = np.array([c[:] for c in ob_eval.bound_box], dtype=float)

            def load():
                return cache.put(keys, read_geometry(original.evaluated_get(depsgraph)))
            # (a curve's, a text's, a surface's box may leave out what its evaluation adds, a
            # bevel or an extrusion: those are read at once, as is a mesh without a finite box)
            slot = (GeometrySlot(loader=load, box=(corners.min(axis=0), corners.max(axis=0)))
                    if original.type == "MESH" and np.isfinite(corners).all() else GeometrySlot(load()))
        return self._new_slot(shows, slot, keys)

    def read_slot(self, shows, key, read):
        """The slot of geometry that lives only as long as the evaluation that made it (an
        object's own geometry-set instances): read at once."""
        self.keys.add(key)
        j = self.slot_index.get(shows)
        if j is not None:
            return j
        geo = self.cache.entries.get(key) or self.cache.put([key], read())
        return self._new_slot(shows, GeometrySlot(geo), [key])

    def _new_slot(self, shows, slot, keys):
        j = self.slot_index[shows] = len(self.slots)
        self.slots.append((slot, keys))
        return j

    # --- rows ----------------------------------------------------------------------------------

    def add(self, entries, slot, owner, instancer, is_instance):
        """Rows with world matrices ``entries`` (16, n), as ``InstanceTable.entries``."""
        n = entries.shape[1]
        self.parts.append((entries, np.broadcast_to(np.asarray(slot, dtype=np.int32), (n,)),
                           np.broadcast_to(np.asarray(owner, dtype=np.int32), (n,)),
                           np.broadcast_to(np.asarray(instancer, dtype=np.int32), (n,)),
                           np.broadcast_to(np.asarray(is_instance, dtype=bool), (n,))))

    def table(self):
        if not self.parts:
            self.parts.append((np.zeros((16, 0)),) + (np.zeros(0, np.int32),) * 3 + (np.zeros(0, bool),))
        cat = [np.ascontiguousarray(np.concatenate([p[0] for p in self.parts], axis=1))] + \
            [np.concatenate([p[i] for p in self.parts]) for i in range(1, 5)]
        return InstanceTable(cat[0], *cat[1:4], cat[4], [s for s, _ in self.slots], self.objects,
                             _Names(self.objects))


def _entries(matrices):
    """Blender matrices (mathutils, row-major) -> their entries (16, n) float64."""
    flat = []
    for m in matrices:
        flat.extend(m[0])
        flat.extend(m[1])
        flat.extend(m[2])
    out = np.zeros((16, len(matrices)))
    out[:12] = np.array(flat, dtype=float).reshape(-1, 12).T
    out[15] = 1.0
    return out


def _stored_entries(flat, n):
    """Matrices as Blender stores them (float32, column after column: ``foreach_get`` of a
    matrix property or a float4x4 attribute) -> their entries (16, n) float64."""
    return flat.reshape(n, 4, 4).transpose(2, 1, 0).reshape(16, n).astype(np.float64)


def _shown_by_context(context, view_layer):
    """Whether the context's lists of visible objects are ``view_layer``'s: it is the one the
    window shows (without a window: the scene's only one).  A view layer given through a context
    override does not change those lists (Blender builds them from the window's layer)."""
    if context.view_layer != view_layer:
        return False
    window = context.window
    if window is not None:
        return window.view_layer == view_layer
    return len(context.scene.view_layers) == 1


def visible_objects(view_layer, selectable_only=True):
    """The view layer's objects that can be picked, as a set: visible in it (Blender's own list,
    ``context.visible_objects``: the eye, viewport disabling, excluded and hidden collections),
    and with ``selectable_only`` selectable too (``context.selectable_objects``: hide_select, the
    object's or a collection's).  The view layer's, not one viewport's: a viewport's local view and
    its per-type toggles are for the operator to apply to what a click hits."""
    context = bpy.context
    if _shown_by_context(context, view_layer):
        with context.temp_override(area=None, region=None):
            return set(context.selectable_objects if selectable_only else context.visible_objects)
    unselectable = unselectable_by_collection() if selectable_only else set()
    return {o for o in view_layer.objects if is_pickable(o, view_layer, selectable_only, unselectable)}


def _objects(g):
    """The view layer's objects that show geometry themselves, a row each, their matrices and
    flags read in bulk.  Returns the objects that also make instances (to be read by
    ``_bulk_instances`` or ``_dupli_instances``)."""
    layer_objects = g.view_layer.objects
    objs = list(layer_objects)
    n = len(objs)
    world = np.empty(n * 16, dtype=np.float32)
    layer_objects.foreach_get("matrix_world", world)
    instancer = np.empty(n, dtype=bool)
    layer_objects.foreach_get("is_instancer", instancer)
    uids = np.empty(n, dtype=np.int64)
    layer_objects.foreach_get("session_uid", uids)
    pickable = visible_objects(g.view_layer, g.selectable_only)
    g.pickable.update((o.as_pointer(), True) for o in pickable)
    plain, makes_instances = [], []
    for k, ob in enumerate(objs):
        if ob not in pickable:
            continue
        geometric = ob.type in GEOMETRY_TYPES
        if instancer[k] or (geometric and len(ob.modifiers) and any(m.type == "NODES" for m in ob.modifiers)):
            makes_instances.append(ob)
        if geometric:
            plain.append(k)
    if plain:
        g.add(_stored_entries(world, n)[:, plain], g.object_slots([objs[k] for k in plain], uids[plain]),
              np.arange(len(g.objects), len(g.objects) + len(plain)), -1, False)
        for k in plain:  # (each a new object: the rows are the view layer's objects, once each)
            g.object_index[objs[k].as_pointer()] = len(g.objects)
            g.objects.append(objs[k])
    return makes_instances


def _bulk_instances(g, ob):
    """The geometry-nodes instances ``ob`` makes, read in bulk (Blender 5.0 and newer): their
    transforms by ``foreach_get``, one slot per geometry they show.  False for what this does not
    read (instances of collections, instances inside instances): ``_dupli_instances`` does."""
    ob_eval = ob.evaluated_get(g.depsgraph)
    geometry = ob_eval.evaluated_geometry()
    points = geometry.instances_pointcloud()
    if points is None or not len(points.points):
        return True
    refs = geometry.instance_references()
    if not all(isinstance(r, bpy.types.Object) or (isinstance(r, bpy.types.GeometrySet) and _just_a_mesh(r))
               for r in refs):
        return False
    n = len(points.points)
    local = np.empty(n * 16, dtype=np.float32)
    points.attributes["instance_transform"].data.foreach_get("value", local)
    reference = np.empty(n, dtype=np.int32)
    points.attributes[".reference_index"].data.foreach_get("value", reference)
    lo = _stored_entries(local, n)  # the instances' own transforms, then the object's on the left
    m = np.array(ob_eval.matrix_world, dtype=float)
    world = np.zeros((16, n))
    for i in range(3):
        for j in range(4):
            world[4 * i + j] = m[i, 0] * lo[j] + m[i, 1] * lo[4 + j] + m[i, 2] * lo[8 + j] + m[i, 3] * lo[12 + j]
    world[15] = 1.0
    owner = g.object(ob)
    for r, ref in enumerate(refs):
        rows = reference == r
        if not rows.any():
            continue
        if isinstance(ref, bpy.types.Object):
            if ref.type not in GEOMETRY_TYPES:
                continue
            g.add(world[:, rows], g.object_slot(ref.original), g.object(ref.original), owner, True)
        else:  # a geometry set (a mesh): the object's own instances, reported as itself
            mesh = ref.mesh  # (cached by its place among the references: its wrapper is new each call)
            slot = g.read_slot(("geometry", mesh.as_pointer()), (ob.session_uid, ("reference", r)),
                               lambda mesh=mesh: Geometry.from_arrays(*mesh_arrays(mesh)))
            g.add(world[:, rows], slot, owner, -1, True)
    return True


def _just_a_mesh(geometry):
    """Whether a geometry set referenced by instances is a mesh and nothing else to pick (no
    instances inside it, no curves to be meshed): what ``_bulk_instances`` reads."""
    inner = geometry.instances_pointcloud()
    return geometry.mesh is not None and (inner is None or not len(inner.points)) and \
        getattr(geometry, "curves", None) is None


def _dupli_instances(g, owners):
    """The instances the objects ``owners`` make, from one pass over the depsgraph's instances
    (collection, vertex, face and particle instancing; geometry-nodes instances where they cannot
    be read in bulk)."""
    wanted = {o.as_pointer() for o in owners}
    matrices, slots, reported, instancers = [], [], [], []
    for inst in g.depsgraph.object_instances:
        if not inst.is_instance:
            continue
        parent = inst.parent
        owner = parent.original if parent is not None else None
        if owner is None or owner.as_pointer() not in wanted:
            continue
        ob = inst.object
        if ob.type not in GEOMETRY_TYPES:
            continue
        original = ob.original
        if owner == original and ob.data is not None:
            # the object's own geometry-set instances (geometry-nodes output): they report the
            # object itself, and live only while the depsgraph is iterated
            ptr = ob.data.as_pointer()
            slots.append(g.read_slot(("geometry", ptr), (owner.session_uid, ptr), lambda ob=ob: read_geometry(ob)))
            reported.append(g.object(owner))
            instancers.append(-1)
        else:
            slots.append(g.object_slot(original))
            reported.append(g.object(original))
            instancers.append(g.object(owner))
        matrices.append(inst.matrix_world.copy())
    if matrices:
        g.add(_entries(matrices), np.array(slots), np.array(reported), np.array(instancers), True)


def gather(depsgraph, view_layer=None, selectable_only=True, cache=None, bulk=BULK_INSTANCES):
    """Everything the depsgraph draws as geometry, as an ``InstanceTable``: one row per object and
    per instance.

    A hit reports the original object (not the evaluated copy) and, for an instance, the original
    instancer (the collection-instance empty, the vertex or geometry-nodes instancer).  Visibility
    is the instancer's for instances (the instanced objects may live in an excluded collection).
    Rows of one geometry share one slot; geometry comes from ``cache``, read only when it is not
    there.  The default is ``cache.CACHE`` while ``track_updates`` keeps it in step with Blender
    (the add-on does, from register to unregister), else a cache for this call only: a cache
    nobody keeps up to date would answer with stale geometry.

    The world matrices are the view layer's objects' own, which Blender keeps evaluated for the
    view layer's active depsgraph (the context's, ``evaluated_depsgraph_get``).  ``bulk`` False
    reads geometry-nodes instances from ``object_instances`` too (as Blender 4.2 to 4.4 must).
    """
    if cache is None:
        cache = geometry_cache.CACHE if geometry_cache.tracking() else geometry_cache.GeometryCache()
    g = _Gather(depsgraph, view_layer or depsgraph.view_layer, selectable_only, cache)
    makes_instances = _objects(g)
    duplis = [ob for ob in makes_instances if not (bulk and not ob.is_instancer and _bulk_instances(g, ob))]
    if duplis:
        _dupli_instances(g, duplis)
    cache.forget_unseen(g.keys)
    return g.table()


def pickables(depsgraph, view_layer=None, selectable_only=True, cache=None):
    """``gather``'s table: iterating it gives one ``picking.Pickable`` per row."""
    return gather(depsgraph, view_layer, selectable_only, cache)
