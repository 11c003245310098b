# SPDX-License-Identifier: GPL-3.0-or-later
"""The pick scene that lives between clicks: built on the first click, kept in step with Blender
by its update handlers (``cache.track_updates``), never stale.

What a change costs at the next click:

- an object moved (a depsgraph update with only its transform): its rows' matrices read again
  and their world boxes refitted, in place;
- an object's geometry re-evaluated (a mesh edit, a modifier): the scene gathered again, and that
  geometry alone read again (the others come from the geometry cache);
- what is visible or selectable may have changed (a scene update without flags: selection,
  hiding, a collection excluded): the view layer's pickable objects compared with the scene's,
  and the scene gathered again only if they differ;
- objects added or deleted, a frame change, an undo or redo: gathered again (undo also drops the
  geometry cache: Blender may have rebuilt every datablock);
- another scene or view layer, a file load: a scene of their own.

Without the handlers (a script that picks in a Blender nobody tracks) every call gathers anew.
"""

import bpy
import numpy as np

from ..picking import PickScene
from . import cache as geometry_cache
from .pickables import gather, visible_objects


class LiveScene:
    """One pick scene, for one (scene, view layer, selectable_only), and what changed since.
    ``on_stale``: functions called (with no arguments) whenever something changed that the next
    ``get`` has to bring in (the viewport's idle-time warm-up listens)."""

    def __init__(self):
        self.on_stale = []
        self.reset()

    @property
    def stale(self):
        """Whether the next ``get`` has work to do for the scene it was made for."""
        return self.dirty or self.check_visible or bool(self.moved)

    def _changed(self):
        for fn in self.on_stale:
            fn()

    def reset(self):
        self.key = None
        self.scene = None        # the PickScene
        self.visible = None      # the pickable objects it was gathered with
        self.dirty = True        # gather again at the next click
        self.moved = set()       # pointers of original objects whose transform changed
        self.check_visible = False
        self.rows_of = None      # object pointer -> (plain rows, any instance rows): made when needed
        self.builds = 0          # gathers done (for tests and benchmarks)
        self.patches = 0         # transform patches done

    # --- what Blender tells ------------------------------------------------------------------------

    def on_depsgraph_update(self, depsgraph):
        for update in depsgraph.updates:
            what = update.id
            if isinstance(what, bpy.types.Object):
                if update.is_updated_geometry:
                    self.dirty = True
                elif update.is_updated_transform:
                    self.moved.add(what.original.as_pointer())
                else:  # flags only: selectability, visibility of its own
                    self.check_visible = True
            elif isinstance(what, bpy.types.Scene):
                if update.is_updated_geometry or update.is_updated_transform:
                    self.dirty = True  # (objects deleted)
                else:  # selection, hiding, collections excluded, the active object
                    self.check_visible = True
            elif isinstance(what, bpy.types.Collection):
                self.dirty = True  # objects linked, unlinked, added, collections hidden
        if self.stale:
            self._changed()

    def on_change(self, *_args):
        """A frame change, undo, redo, file load, the add-on disabled: gather again (and hold no
        object of the scene before meanwhile)."""
        builds, patches = self.builds, self.patches
        self.reset()
        self.builds, self.patches = builds, patches
        self._changed()

    # --- the scene -----------------------------------------------------------------------------------

    def get(self, depsgraph, view_layer, selectable_only=True):
        """The PickScene of ``depsgraph`` now, made or brought up to date."""
        key = (depsgraph.scene.as_pointer(), view_layer.as_pointer(), bool(selectable_only))
        if key != self.key or self.scene is None:
            self.dirty = True
        if not self.dirty and self.check_visible:
            self.check_visible = False
            if visible_objects(view_layer, selectable_only) != self.visible:
                self.dirty = True
        if not self.dirty and self.moved:
            self._patch()
        if self.dirty:
            self._build(depsgraph, view_layer, selectable_only, key)
        return self.scene

    def _build(self, depsgraph, view_layer, selectable_only, key):
        self.visible = visible_objects(view_layer, selectable_only)
        self.scene = PickScene(gather(depsgraph, view_layer, selectable_only, visible=self.visible))
        self.key, self.dirty, self.moved, self.check_visible, self.rows_of = key, False, set(), False, None
        self.builds += 1

    def _patch(self):
        """The objects in ``moved`` have new world matrices: read them into their rows (objects
        only: an instancer or an instanced object moved means its instances moved: ``dirty``,
        gathered anew)."""
        table = self.scene.table
        if self.rows_of is None:
            self.rows_of = {}
            for r in range(len(table)):
                ptr = table.objects[int(table.owner[r])].as_pointer()
                plain, inst = self.rows_of.get(ptr, ([], False))
                if table.is_instance[r]:
                    inst = True
                else:
                    plain.append(r)
                self.rows_of[ptr] = (plain, inst)
            for r in np.flatnonzero(table.instancer >= 0):
                ptr = table.objects[int(table.instancer[r])].as_pointer()
                plain, _ = self.rows_of.get(ptr, ([], False))
                self.rows_of[ptr] = (plain, True)
        rows, objects = [], []
        for ptr in self.moved:
            plain, inst = self.rows_of.get(ptr, ([], False))
            if inst:
                self.dirty = True
                break
            if plain:
                rows.extend(plain)
                objects.extend([table.objects[int(table.owner[plain[0]])]] * len(plain))
        self.moved = set()
        if rows and not self.dirty:
            matrices = np.array([np.array(o.matrix_world, dtype=float) for o in objects]).reshape(-1, 4, 4)
            if self.scene.move_rows(np.array(rows), matrices):
                self.patches += 1
            else:  # a row became hittable or unhittable (a zero scale): gathered anew
                self.dirty = True


LIVE = LiveScene()
geometry_cache.LISTENERS.append(LIVE)


def pick_scene(depsgraph, view_layer=None, selectable_only=True):
    """The scene a click picks in: ``LIVE``'s, kept between clicks, while the add-on tracks
    Blender's updates (``cache.tracking``); else one gathered for this call."""
    view_layer = view_layer or depsgraph.view_layer
    if not geometry_cache.tracking():
        return PickScene(gather(depsgraph, view_layer, selectable_only))
    return LIVE.get(depsgraph, view_layer, selectable_only)
