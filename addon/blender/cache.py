# SPDX-License-Identifier: GPL-3.0-or-later
"""The object-space geometry kept between picks, and the handlers that keep it in step with
Blender (depsgraph updates drop what was re-evaluated; a file load drops everything)."""

import threading

import bpy


class GeometryCache:
    """Object-space geometry, kept between picks: moving an object or the view reuses it (the
    lecture's reason for testing in object space).  An object whose geometry the depsgraph
    re-evaluates (a mesh edit, a modifier) loses its entries; so does one that is gone (not seen
    by the last full pass over the depsgraph); a file load clears everything."""

    def __init__(self):
        self.entries = {}   # key -> Geometry;  key = (owner session_uid, which geometry)
        self.builds = 0     # how many geometries were read and built (for tests and benchmarks)
        self._lock = threading.Lock()  # (``put`` may come from the threads that build geometry)

    def get(self, key, read):
        geo = self.entries.get(key)
        if geo is None:
            geo = self.entries[key] = read()
            self.builds += 1
        return geo

    def put(self, keys, geo):
        """Keep ``geo``, just read and built, under every key that shows it (linked duplicates
        share one geometry); returns it."""
        with self._lock:
            for key in keys:
                self.entries[key] = geo
            self.builds += 1
        return geo

    def forget_unseen(self, seen):
        """After a full pass over the depsgraph: free the entries no row showed whose objects are
        gone from the file (an object only hidden now keeps its geometry)."""
        unseen = [k for k in self.entries if k not in seen]
        if unseen:
            alive = {o.session_uid for o in bpy.data.objects}
            for key in unseen:
                if key[0] not in alive:
                    del self.entries[key]

    def drop_owner(self, uid):
        self.drop_owners({uid})

    def drop_owners(self, uids):
        """Forget the geometry of these objects (session ids): one pass, however many (an edit of
        a mesh 10,000 objects show updates all 10,000)."""
        for key in [k for k in self.entries if k[0] in uids]:
            del self.entries[key]

    def clear(self):
        self.entries.clear()

    @property
    def nbytes(self):
        return sum(g.nbytes for g in {id(g): g for g in self.entries.values()}.values())

    @property
    def triangles(self):
        return sum(len(g.tri_a) for g in {id(g): g for g in self.entries.values()}.values())

    def on_depsgraph_update(self, scene, depsgraph):
        """depsgraph_update_post: forget the geometry of the objects re-evaluated (an edit of
        object data comes with an update of every object using it)."""
        uids = {update.id.original.session_uid for update in depsgraph.updates
                if update.is_updated_geometry and isinstance(update.id, bpy.types.Object)}
        if uids:
            self.drop_owners(uids)

    def on_load(self, *_args):
        self.clear()


CACHE = GeometryCache()

#: What else keeps itself in step with Blender through these handlers (``live.LIVE``): objects
#: with ``on_depsgraph_update(depsgraph)`` and ``on_change()`` (frame change, undo, redo, load).
LISTENERS = []


@bpy.app.handlers.persistent
def _depsgraph_update_post(scene, depsgraph):
    CACHE.on_depsgraph_update(scene, depsgraph)
    for listener in LISTENERS:
        listener.on_depsgraph_update(depsgraph)


@bpy.app.handlers.persistent
def _load_post(*args):
    CACHE.on_load(*args)
    for listener in LISTENERS:
        listener.on_change()


@bpy.app.handlers.persistent
def _undo_post(*_args):
    """Undo and redo may have rebuilt every datablock (memfile undo): nothing read stays."""
    CACHE.clear()
    for listener in LISTENERS:
        listener.on_change()


@bpy.app.handlers.persistent
def _frame_change_post(*_args):
    for listener in LISTENERS:
        listener.on_change()


def tracking():
    """Whether CACHE is kept in step with Blender now (``track_updates`` is on)."""
    return _depsgraph_update_post in bpy.app.handlers.depsgraph_update_post


def track_updates(enable=True):
    """Keep CACHE (and the LISTENERS) in step with Blender: the add-on calls this in register and
    unregister.  Idempotent.  (Scripts that pick once per process need not: see
    ``pickables.gather``.)"""
    for handlers, fn in ((bpy.app.handlers.depsgraph_update_post, _depsgraph_update_post),
                         (bpy.app.handlers.load_post, _load_post),
                         (bpy.app.handlers.load_pre, _load_post),
                         (bpy.app.handlers.undo_post, _undo_post),
                         (bpy.app.handlers.redo_post, _undo_post),
                         (bpy.app.handlers.frame_change_post, _frame_change_post)):
        present = [h for h in handlers if getattr(h, "__name__", "") == fn.__name__
                   and getattr(h, "__module__", "") == fn.__module__]
        for h in present:
            handlers.remove(h)
        if enable:
            handlers.append(fn)
    if not enable:
        CACHE.clear()
    for listener in LISTENERS:
        listener.on_change()
