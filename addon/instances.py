# SPDX-License-Identifier: GPL-3.0-or-later
"""Every pickable thing of a scene as rows of arrays, and the hierarchy of world boxes over them.

The lecture tests each object in its own space (steps 3 and 4); a scene of 100,000 instances
would make that 100,000 tests a click.  So the objects themselves get the "multiple bounding
volume test" that ``clusters`` gives an object's triangles: each row's world-space box (its
object-space box through its world matrix, which contains the object, so no hit is lost), the
rows sorted along a Morton curve, boxes of ``LEAF`` rows, boxes of ``FANOUT`` boxes above them.
A ray walks that top-down and only the rows whose world box it passes take the lecture's own
steps 3 and 4; step 5 then runs front to back.

A row is an object or one instance of one: its world matrix, the geometry it shows (a slot:
instances of one geometry share it), the object a hit reports and its instancer.  Rows live in
numpy arrays, not Python objects: 100,000 instances cost about 160 bytes each here.
"""

from dataclasses import dataclass, field

import numpy as np

from . import clusters, rays

LEAF = 8       # rows a leaf box holds
FANOUT = 16    # boxes a box of the level above holds
PAD_REL = 1e-6  # world boxes padded by this much of their size (and rounded outward to float32)


@dataclass
class InstanceTable:
    """The rows, as the scene adapter gathers them (``addon/blender/pickables.gather``) or as
    ``from_pickables`` makes them from ``picking.Pickable`` items.

    Iterating it gives ``picking.Pickable`` items, one per row, made when asked for (a scene of
    100,000 instances holds no 100,000 Python objects): ``table[k]`` is row k's."""

    entries: np.ndarray         # (16, N) float64: the world matrices entry by entry, row 4 i + j
                                #   holding every row's (i, j) (``rays.entries``; ``matrices`` the view)
    slot: np.ndarray            # (N,) int32: index into ``slots``
    owner: np.ndarray           # (N,) int32: index into ``objects``: what a hit on the row reports
    instancer: np.ndarray       # (N,) int32: index into ``objects``, −1 for none
    is_instance: np.ndarray     # (N,) bool: a depsgraph instance (also an object's own instances)
    slots: list                 # picking.GeometrySlot, one per distinct geometry
    objects: list               # the adapter's objects (what a hit reports, what a click selects)
    names: list                 # their names
    _made: dict = field(default_factory=dict, repr=False)

    def __len__(self):
        return len(self.slot)

    @property
    def matrices(self):
        """The world matrices (N, 4, 4), a view of ``entries``."""
        return self.entries.T.reshape(-1, 4, 4)

    def __getitem__(self, k):
        item = self._made.get(k)
        if item is None:
            from .picking import Pickable  # (picking imports this module)
            inst = int(self.instancer[k])
            owner = int(self.owner[k])
            item = self._made[k] = Pickable(
                self.objects[owner], self.names[owner], self.objects[inst] if inst >= 0 else None,
                self.names[inst] if inst >= 0 else None, self.entries[:, k].reshape(4, 4),
                self.slots[int(self.slot[k])], bool(self.is_instance[k]))
        return item

    def __iter__(self):
        return (self[k] for k in range(len(self)))

    def label(self, k):
        """Row k's name in reports: "instancer/object" for an instance, else the object's."""
        inst, owner = int(self.instancer[k]), int(self.owner[k])
        return self.names[owner] if inst < 0 else f"{self.names[inst]}/{self.names[owner]}"

    @property
    def nbytes(self):
        """The rows' own memory (the geometries they share are not counted)."""
        return sum(a.nbytes for a in (self.entries, self.slot, self.owner, self.instancer, self.is_instance))

    @classmethod
    def from_pickables(cls, items):
        """A table of ``picking.Pickable`` items (each its own row; items sharing a slot share it,
        and items reporting the same object share its entry)."""
        items = list(items)
        slots, slot_of, objects, object_of, names = [], {}, [], {}, []

        def index(obj, name, table, where):
            key = id(obj)
            if key not in where:
                where[key] = len(table)
                table.append(obj)
                names.append(name)
            return where[key]

        rows = []
        for item in items:
            s = slot_of.setdefault(id(item.slot), len(slots))
            if s == len(slots):
                slots.append(item.slot)
            owner = index(item.object, item.name, objects, object_of)
            inst = index(item.instance, item.instance_name, objects, object_of) if item.instance is not None else -1
            rows.append((s, owner, inst, item.is_instance))
        n = len(items)
        table = cls(rays.entries(np.array([np.asarray(i.matrix_world, dtype=float) for i in items]).reshape(n, 4, 4)),
                    np.array([r[0] for r in rows], dtype=np.int32), np.array([r[1] for r in rows], dtype=np.int32),
                    np.array([r[2] for r in rows], dtype=np.int32), np.array([r[3] for r in rows], dtype=bool),
                    slots, objects, names)
        table._made.update(enumerate(items))  # the same items back, not copies
        return table


def world_boxes(e, lo, hi):
    """Object-space boxes [lo, hi] (N, 3) through world matrices given entry by entry (e (16, N),
    as ``InstanceTable.entries``): the world-space axis-aligned boxes that contain them,
    (lo_w, hi_w), padded and rounded outward to float32.  The centre goes through the matrix, the
    half-size through the absolute values of its 3 × 3 part: exact for the box's corners, so the
    object inside is inside too.  (Written out on the contiguous entries: einsum over 100,000
    matrices is slow.)"""
    centre = np.ascontiguousarray(((lo + hi) / 2.0).T)
    half = np.ascontiguousarray(((hi - lo) / 2.0).T)
    with np.errstate(invalid="ignore", over="ignore"):
        c = np.stack([e[4 * i] * centre[0] + e[4 * i + 1] * centre[1] + e[4 * i + 2] * centre[2] + e[4 * i + 3]
                      for i in range(3)])
        h = np.stack([np.abs(e[4 * i]) * half[0] + np.abs(e[4 * i + 1]) * half[1] + np.abs(e[4 * i + 2]) * half[2]
                      for i in range(3)])
        pad = PAD_REL * np.maximum(np.maximum(h[0], h[1]), h[2])
    return clusters.outward((c - h - pad).T, -np.inf), clusters.outward((c + h + pad).T, np.inf)


@dataclass(frozen=True)
class InstanceTree:
    """World boxes of the rows, and the hierarchy over them: ``order`` the rows in Morton order,
    leaf j holding order[j·LEAF : (j+1)·LEAF]; ``lows``/``highs`` the levels of boxes, top first,
    the last being the leaves'."""

    order: np.ndarray
    box_lo: np.ndarray   # (N, 3) float32, per row (not in Morton order)
    box_hi: np.ndarray
    lows: tuple
    highs: tuple

    @classmethod
    def build(cls, box_lo, box_hi):
        n = len(box_lo)
        if n == 0:
            empty = np.zeros((0, 3), np.float32)
            return cls(np.zeros(0, np.int64), empty, empty, (empty,), (empty,))
        centre = (box_lo.astype(np.float64) + box_hi) / 2.0
        finite = np.isfinite(centre).all(axis=1)
        centre[~finite] = 0.0
        order = clusters.morton_order(centre)
        lo_sorted = np.ascontiguousarray(box_lo[order].T)
        hi_sorted = np.ascontiguousarray(box_hi[order].T)
        lows, highs = clusters.box_levels(clusters.chunk_reduce(lo_sorted, LEAF, np.min).T.copy(),
                                          clusters.chunk_reduce(hi_sorted, LEAF, np.max).T.copy(), FANOUT)
        return cls(order, box_lo, box_hi, lows, highs)

    def refit(self, rows, lo, hi):
        """Rows moved: their new world boxes in, and every box above them grown or shrunk to fit
        (the Morton order stays: a click after a few moves walks the same tree)."""
        self.box_lo[rows], self.box_hi[rows] = lo, hi
        lo_sorted = np.ascontiguousarray(self.box_lo[self.order].T)
        hi_sorted = np.ascontiguousarray(self.box_hi[self.order].T)
        lows, highs = clusters.box_levels(clusters.chunk_reduce(lo_sorted, LEAF, np.min).T.copy(),
                                          clusters.chunk_reduce(hi_sorted, LEAF, np.max).T.copy(), FANOUT)
        object.__setattr__(self, "lows", lows)
        object.__setattr__(self, "highs", highs)

    @property
    def nbytes(self):
        return self.order.nbytes + self.box_lo.nbytes + self.box_hi.nbytes + \
            sum(a.nbytes for a in (*self.lows, *self.highs))

    def candidates(self, origin, direction):
        """The rows whose world box the world ray passes (beyond its start), nearest box entry
        first: (rows, entry t ≥ 0)."""
        if not len(self.order):
            return np.zeros(0, np.int64), np.zeros(0)
        with np.errstate(divide="ignore"):
            inv_d = 1.0 / direction
        leaves, _ = clusters.walk(origin, inv_d, self.lows, self.highs, FANOUT)
        rows = (leaves[:, None] * LEAF + np.arange(LEAF)).ravel()
        rows = self.order[rows[rows < len(self.order)]]
        t_in, t_out = clusters.slab(origin, inv_d, self.box_lo[rows], self.box_hi[rows], clusters.rounding_pad(origin))
        keep = (t_in <= t_out) & (t_out > 0.0)
        rows, entry = rows[keep], np.maximum(t_in[keep], 0.0)
        by_entry = np.lexsort((rows, entry))
        return rows[by_entry], entry[by_entry]
