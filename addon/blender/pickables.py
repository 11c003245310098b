# SPDX-License-Identifier: GPL-3.0-or-later
"""What a ray can hit, read off Blender: every drawn object and instance as a row of an
``instances.InstanceTable``, with the visibility and selectability rules of Blender's
click-select.

Gathering costs Python work per object, so it does as little of it as Blender allows:

- objects: the view layer's matrices, types, flags and session ids read in bulk (``foreach_get``),
  then a few attribute reads for each object that shows geometry (10,000 objects in about 20 ms);
- geometry-nodes instances, on Blender 5.0 and newer (``Object.evaluated_geometry``): their
  transforms read in bulk from the ``instance_transform`` attribute and composed with the
  instancer's matrix in one product (100,000 in about 15 ms);
- every other instance (collections, vertices, faces, particles; geometry-nodes instances on
  Blender 4.2 to 4.4): one pass over ``depsgraph.object_instances`` reading four attributes an
  instance, then their matrices by ``foreach_get`` over the same iterator (100,000 in about
  0.3 s: in the viewport ``operators/warmup`` does it while the user does nothing).

Rows showing one geometry share one slot: 10,000 linked duplicates of a mesh read it once.
"""

import contextlib
import gc
import math

import bpy
import numpy as np

from ..geometry import Geometry
from ..instances import InstanceTable
from ..picking import GeometrySlot
from . import cache as geometry_cache
from .meshes import mesh_arrays, read_arrays, read_geometry

#: Object types whose evaluated geometry is a mesh that the viewport draws (and Blender's
#: ray casts hit): meshes with their modifiers, curves, text and surfaces, metaballs.
GEOMETRY_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}

#: The numbers Blender stores those types as (what ``foreach_get("type")`` reads), and whether
#: each number is one of them (a lookup by the number: ``np.isin`` costs 0.2 ms a gather).
_TYPE_VALUES = {item.identifier: item.value for item in bpy.types.Object.bl_rna.properties["type"].enum_items}
IS_GEOMETRY_VALUE = np.zeros(max(_TYPE_VALUES.values()) + 1, dtype=bool)
IS_GEOMETRY_VALUE[[_TYPE_VALUES[t] for t in GEOMETRY_TYPES]] = True
MESH_VALUE = _TYPE_VALUES["MESH"]

#: ``_Gather._object_slot``'s box when it is to be read off the evaluated object.
ASK = object()
#: The view layer's boxes are read in one call (about 0.15 µs an object) when there is a mesh
#: shown as it is for at least one object in this many; else one by one (about 4 µs a slot, cold).
BULK_BOXES_PER_SLOT = 16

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
        self.objects, self._index = [], None  # the rows' objects; pointer -> place, made when asked
        self.wanted = set()                   # pointers of the instancers read by _dupli_instances
        self.visible = None                   # visible_objects(), if known
        self.slots, self.slot_index = [], {}  # what a slot shows -> its index
        self.keys = set()                     # cache keys seen
        self.parts = []                       # (entries (16, n), slot, owner, instancer, is_instance), arrays

    # --- objects and slots -------------------------------------------------------------------

    def object(self, original):
        """The place of ``original`` in ``objects``, added if new (the index by pointer is made on
        first use: a view layer of plain objects never needs it)."""
        if self._index is None:
            self._index = {o.as_pointer(): k for k, o in enumerate(self.objects)}
        ptr = original.as_pointer()
        k = self._index.get(ptr)
        if k is None:
            k = self._index[ptr] = len(self.objects)
            self.objects.append(original)
        return k

    def add_new_objects(self, originals):
        """Objects known to be new (the view layer's, each once): their places follow on."""
        self.objects.extend(originals)
        self._index = None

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
        return self._object_slot(original, shows, [key])  # (its box read off its evaluated object)

    def object_slots(self, originals, shows, uids, read_boxes):
        """``object_slot`` for many objects at once (the view layer's), grouped by ``shows``
        (a mesh's pointer for an object showing its mesh as it is, else a negative number of its
        own): the objects showing one mesh as it is share its slot.  ``uids``: their session ids;
        ``read_boxes()``: their ``stand_in_boxes`` (lo, hi), which stand in for the meshes shown as
        they are, out of Edit Mode, read when there are enough such meshes (10,000 objects
        showing one mesh read one box, not 10,000)."""
        groups = {}
        for k, key in enumerate(shows):
            members = groups.get(key)
            if members is None:
                groups[key] = [k]
            else:
                members.append(k)
        boxes = {}  # a mesh's first object -> (lo, hi) as Python lists, or None if not finite
        firsts = [members[0] for key, members in groups.items() if key >= 0]
        if firsts and len(firsts) * BULK_BOXES_PER_SLOT >= len(originals):
            lows, highs = (x[firsts].tolist() for x in read_boxes())
            boxes = {k: None if math.isnan(lo[0]) else (lo, hi)
                     for k, lo, hi in zip(firsts, lows, highs, strict=True)}
        out = np.empty(len(originals), dtype=np.int32)
        for key, members in groups.items():
            first = originals[members[0]]
            box = ASK
            if key >= 0:  # a mesh as it is
                mesh = first.data
                if mesh.shape_keys is not None:  # shape keys: each its own
                    for k in members:
                        out[k] = self.object_slot(originals[k])
                    continue
                if boxes and not mesh.is_editmode:  # (its original's box: its evaluated one's)
                    box = boxes[members[0]]
            keys = [(uids[k], 0) for k in members]
            self.keys.update(keys)
            shown = ("mesh", key) if key >= 0 else ("object", first.as_pointer())
            j = self.slot_index.get(shown)
            if j is None:
                j = self._object_slot(first, shown, keys, box)
            else:
                self.slots[j][1].extend(keys)
            out[members] = j
        return out

    def _object_slot(self, original, shows, keys, box=ASK):
        """A new slot for ``original``'s geometry: from the cache, or read when a ray first
        reaches it, its box standing in until then.  ``box``: its ``stand_in_box`` if known (read
        off the original; None: not finite), ``ASK`` to read it off the evaluated object, as for
        a mesh in Edit Mode."""
        cache, depsgraph = self.cache, self.depsgraph
        entries = cache.entries  # (an empty cache, as a first pick's: nothing to look up)
        geo = next((g for g in map(entries.get, keys) if g is not None), None) if entries else None
        if geo is not None:
            slot = GeometrySlot(geo)
        else:
            def read():  # (Blender's data, in this thread; the build from numpy arrays alone)
                arrays = read_arrays(original.evaluated_get(depsgraph))
                return len(arrays[1]), lambda: cache.put(keys, Geometry.from_arrays(*arrays))
            # (a curve's, a text's, a surface's box may leave out what its evaluation adds, a
            # bevel or an extrusion: those are read at once, as is a mesh without a finite box)
            if box is ASK:
                box = stand_in_box(original.evaluated_get(depsgraph)) if original.type == "MESH" else None
            slot = GeometrySlot(reader=read, box=box)
            if box is None:
                slot.get()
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


def stand_in_box(ob_eval):
    """An evaluated object's own bounding box, (lo, hi) float64, or None if it is not finite.
    Blender makes the 8 corners of ``Object.bound_box`` from the box's two corners (corner 0 the
    low one, 6 the high one: ``bounds::corners``); taken from those two, per coordinate the
    smaller and the larger (the one read a corner costs, not 8)."""
    bb = ob_eval.bound_box
    c0, c6 = bb[0][:], bb[6][:]
    if not all(map(math.isfinite, c0 + c6)):
        return None
    return (np.array([min(x, y) for x, y in zip(c0, c6, strict=True)]),
            np.array([max(x, y) for x, y in zip(c0, c6, strict=True)]))


def stand_in_boxes(objects):
    """``stand_in_box`` of every object of a collection (the view layer's) in one
    ``foreach_get``: (lo (n, 3), hi (n, 3)) float64, a row of NaN where a box is not finite.

    Read off the original objects: Blender copies each evaluated object's box back to its
    original after the active depsgraph evaluates it (``BKE_object_sync_to_original``), so it is
    the evaluated box.  Not always: a mesh in Edit Mode on Blender 4.2 (the original's box leaves
    out its modifiers), a geometry-nodes instancer (the original's box is its mesh's, the
    evaluated one's is empty).  So ``_Gather.object_slots`` takes it for the meshes shown as they
    are, out of Edit Mode, and reads the others' one by one."""
    flat = np.empty(len(objects) * 24, dtype=np.float32)
    objects.foreach_get("bound_box", flat)
    corners = flat.reshape(-1, 8, 3)[:, [0, 6]].astype(np.float64)
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    bad = ~(np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1))
    lo[bad], hi[bad] = np.nan, np.nan
    return lo, hi


def _stored_entries(flat, n):
    """Matrices as Blender stores them (float32, column after column: ``foreach_get`` of a
    matrix property or a float4x4 attribute) -> their entries (16, n) float64, contiguous."""
    out = np.empty((4, 4, n))
    out[:] = flat.reshape(n, 4, 4).transpose(2, 1, 0)  # (one copy, converting as it goes)
    return out.reshape(16, n)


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
    flags read in bulk and the rest in one pass of a few attribute reads an object.  Returns the
    objects that also make instances (to be read by ``_bulk_instances`` or ``_dupli_instances``)."""
    layer_objects = g.view_layer.objects
    n = len(layer_objects)
    world = np.empty(n * 16, dtype=np.float32)
    layer_objects.foreach_get("matrix_world", world)
    instancer = np.empty(n, dtype=bool)
    layer_objects.foreach_get("is_instancer", instancer)
    uids = np.empty(n, dtype=np.int64)
    layer_objects.foreach_get("session_uid", uids)
    kinds = np.empty(n, dtype=np.int32)
    layer_objects.foreach_get("type", kinds)
    geometric = IS_GEOMETRY_VALUE[kinds]
    candidates = np.flatnonzero(geometric | instancer).tolist()  # (cameras, lights, empties: no further)
    geometric, instancer, meshes = geometric.tolist(), instancer.tolist(), (kinds == MESH_VALUE).tolist()
    pickable = g.visible if g.visible is not None else visible_objects(g.view_layer, g.selectable_only)
    objs = list(layer_objects)
    rows, shows, makes_instances = [], [], []
    for k in candidates:
        ob = objs[k]
        if ob not in pickable:
            continue
        instances = instancer[k]
        if geometric[k]:
            modifiers = ob.modifiers
            if len(modifiers):
                shows.append(-1 - k)  # its own evaluated geometry
                instances = instances or any(m.type == "NODES" for m in modifiers)
            else:
                shows.append(ob.data.as_pointer() if meshes[k] else -1 - k)
            rows.append(k)
        if instances:
            makes_instances.append(ob)
    if rows:
        originals = [objs[k] for k in rows]
        slots = g.object_slots(originals, shows, uids[rows].tolist(),
                               lambda: tuple(x[rows] for x in stand_in_boxes(layer_objects)))
        g.add(_stored_entries(world, n)[:, rows], slots, np.arange(len(g.objects), len(g.objects) + len(rows)),
              -1, False)
        g.add_new_objects(originals)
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
    world = _stored_entries(local, n)  # the instances' own transforms, then the object's on the left:
    m = np.array(ob_eval.matrix_world, dtype=float)
    if not np.array_equal(m, np.eye(4)):  # entries (4 i + j, n) as (4, 4 n): one product for all
        world = (m @ world.reshape(4, 4 * n)).reshape(16, n)
    owner = g.object(ob)
    one = len(refs) == 1 or not reference.any()
    for r, ref in enumerate(refs):
        rows = slice(None) if one else reference == r
        if not one and not rows.any():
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
    be read in bulk), then their world matrices in bulk (``foreach_get`` over the same iterator,
    which yields the instances in the same order).  The pass reads a handful of attributes an
    instance; what an instance is (its slot, the object it reports, its instancer) is worked out
    once per (instancer, object, geometry)."""
    g.wanted = {o.as_pointer() for o in owners}
    owner_of = {}       # evaluated parent pointer -> the original instancer, or None if not wanted
    kinds = {}          # (parent, object, geometry) pointers -> (slot, reported, instancer)
    places, picked = [], []
    with _collector_paused():  # (the pass makes a tuple an instance: no cycles to look for)
        n = _instance_pass(g, owner_of, kinds, places, picked)
    if not places:
        return
    flat = np.empty(n * 16, dtype=np.float32)
    g.depsgraph.object_instances.foreach_get("matrix_world", flat)
    kinds_of = np.array(picked, dtype=np.int32).reshape(-1, 3)
    flat = flat.reshape(n, 16)[places].ravel()
    g.add(_stored_entries(flat, len(places)), kinds_of[:, 0], kinds_of[:, 1], kinds_of[:, 2], True)


def _instance_pass(g, owner_of, kinds, places, picked):
    """``_dupli_instances``' one pass: appends each wanted instance's place in the iteration and
    its kind; returns how many items the iteration has.  (``parent`` is None for what is not an
    instance: one attribute read fewer than asking ``is_instance`` first.)"""
    n = 0
    for n, inst in enumerate(g.depsgraph.object_instances, 1):
        parent = inst.parent
        if parent is None:
            continue
        ob = inst.object
        data = ob.data
        key = (parent.as_pointer(), ob.as_pointer(), data.as_pointer() if data is not None else 0)
        kind = kinds.get(key)
        if kind is None:
            kind = kinds[key] = _instance_kind(g, owner_of, parent, ob)
        if kind is not None:
            places.append(n - 1)
            picked.append(kind)
    return n


@contextlib.contextmanager
def _collector_paused():
    """Python's cycle collector off for a bulk pass that makes many small objects and no
    cycles (it would otherwise scan every live object again and again: 12 % of 100,000 instances'
    pass on Blender 4.2, more in a UI full of Python objects), as it was afterwards."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _instance_kind(g, owner_of, parent, ob):
    """(slot, reported object, instancer) of an instance of ``ob`` made by ``parent``, or None if
    ``parent`` is not one of the wanted instancers or ``ob`` shows no geometry."""
    ptr = parent.as_pointer()
    if ptr not in owner_of:
        owner = parent.original
        owner_of[ptr] = owner if owner.as_pointer() in g.wanted else None
    owner = owner_of[ptr]
    if owner is None or ob.type not in GEOMETRY_TYPES:
        return None
    original = ob.original
    if owner == original and ob.data is not None:
        # the object's own geometry-set instances (geometry-nodes output): they report the object
        # itself, and live only while the depsgraph is iterated (read now)
        data = ob.data.as_pointer()
        slot = g.read_slot(("geometry", data), (owner.session_uid, data), lambda: read_geometry(ob))
        return slot, g.object(owner), -1
    return g.object_slot(original), g.object(original), g.object(owner)


def gather(depsgraph, view_layer=None, selectable_only=True, cache=None, bulk=BULK_INSTANCES, visible=None):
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
    ``visible``: ``visible_objects(view_layer, selectable_only)``, if the caller has it already.
    """
    if cache is None:
        cache = geometry_cache.CACHE if geometry_cache.tracking() else geometry_cache.GeometryCache()
    g = _Gather(depsgraph, view_layer or depsgraph.view_layer, selectable_only, cache)
    g.visible = visible
    makes_instances = _objects(g)
    duplis = [ob for ob in makes_instances if not (bulk and not ob.is_instancer and _bulk_instances(g, ob))]
    if duplis:
        _dupli_instances(g, duplis)
    cache.forget_unseen(g.keys)
    return g.table()


def pickables(depsgraph, view_layer=None, selectable_only=True, cache=None):
    """``gather``'s table: iterating it gives one ``picking.Pickable`` per row."""
    return gather(depsgraph, view_layer, selectable_only, cache)
