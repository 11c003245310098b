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
FLAT_ROWS = 2048  # rows up to which candidates are the slab test of every box (no hierarchy)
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

    def forget(self, rows):
        """Rows whose matrices changed: their items are made again when next asked for."""
        for r in rows:
            self._made.pop(int(r), None)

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


def world_boxes(e, lo, hi, index=None):
    """Object-space boxes [lo, hi] (N, 3) through world matrices given entry by entry (e (16, N),
    as ``InstanceTable.entries``): the world-space axis-aligned boxes that contain them,
    (lo_w, hi_w), padded and rounded outward to float32.  The centre goes through the matrix, the
    half-size through the absolute values of its 3 × 3 part: exact for the box's corners, so the
    object inside is inside too.  With ``index`` (N,), the boxes are lo[index], hi[index] (the
    rows' slots: 100,000 instances of one geometry use its box as numbers, not as an array).
    (Written out on the contiguous entries, in place: einsum over 100,000 matrices is slow, and so
    are temporaries.)"""
    n = e.shape[1]
    if index is None:
        centre, half = ((lo + hi) * 0.5).T.copy(), ((hi - lo) * 0.5).T.copy()
    elif n and index.min() == index.max():
        centre, half = ((lo[index[0]] + hi[index[0]]) * 0.5).tolist(), ((hi[index[0]] - lo[index[0]]) * 0.5).tolist()
    else:
        centre, half = ((lo + hi) * 0.5).T.take(index, axis=1), ((hi - lo) * 0.5).T.take(index, axis=1)
    c, h, tmp = np.empty((3, n)), np.empty((3, n)), np.empty(n)
    with np.errstate(invalid="ignore", over="ignore"):
        for i in range(3):
            ci, hi_ = c[i], h[i]
            np.multiply(e[4 * i], centre[0], out=ci)
            for j in (1, 2):
                np.multiply(e[4 * i + j], centre[j], out=tmp)
                ci += tmp
            ci += e[4 * i + 3]
            np.abs(e[4 * i], out=hi_)
            hi_ *= half[0]
            for j in (1, 2):
                np.abs(e[4 * i + j], out=tmp)
                tmp *= half[j]
                hi_ += tmp
        pad = np.maximum(np.maximum(h[0], h[1]), h[2])
        pad *= PAD_REL
        h += pad
        low = c - h
        c += h
    return _outward_rows(low, -np.inf), _outward_rows(c, np.inf)


def _outward_rows(values, direction):
    """``clusters.outward`` of (3, N) values, as (N, 3) rows (a view: no copy).  A value past
    float32's range becomes an infinity of its sign: still outward."""
    with np.errstate(over="ignore"):
        out = values.astype(np.float32)
    np.nextafter(out, np.float32(direction), out=out)
    return out.T


class InstanceTree:
    """World boxes of the rows, and the hierarchy over them: ``order`` the rows in Morton order,
    leaf j holding order[j·LEAF : (j+1)·LEAF]; ``lows``/``highs`` the levels of boxes, top first,
    the last being the leaves'.

    The hierarchy is made when a second ray asks for candidates: the first (a click on a scene just
    gathered) is answered by the slab test of every box, which costs a fraction of making it, so a
    first click pays for the boxes alone.  Up to ``FLAT_ROWS`` rows it is never made: the slab
    test of every box is the quicker (measured, bpy 5.3: 101 boxes 36 µs against the walk's 68;
    they cross near 2,000; 10,000 boxes 447 µs against 82)."""

    def __init__(self, box_lo, box_hi):
        self.boxes = np.stack([box_lo, box_hi])  # (2, N, 3) float32, per row (not in Morton order)
        self.box_lo, self.box_hi = self.boxes  # (views of it)
        self.order = self.levels = None
        self.asked = 0
        self._last = None  # (the last ray, its candidates): a click's report asks again for its ray

    @classmethod
    def build(cls, box_lo, box_hi):
        return cls(box_lo, box_hi)

    def _make(self):
        centre = (self.box_lo.astype(np.float64) + self.box_hi) / 2.0
        centre[~np.isfinite(centre).all(axis=1)] = 0.0
        self.order = clusters.morton_order(centre)
        self._levels()

    def _levels(self):
        lo_sorted = np.ascontiguousarray(self.box_lo[self.order].T)
        hi_sorted = np.ascontiguousarray(self.box_hi[self.order].T)
        self.levels = clusters.box_levels(clusters.chunk_reduce(lo_sorted, LEAF, np.min).T.copy(),
                                                    clusters.chunk_reduce(hi_sorted, LEAF, np.max).T.copy(), FANOUT)

    def entry(self, origin, direction, rows):
        """Where the world ray enters the world boxes of ``rows`` (t ≥ 0), as ``candidates``
        computes it."""
        with np.errstate(divide="ignore"):
            inv_d = 1.0 / direction
        t_in, _ = clusters.slab(origin, inv_d, self.boxes[:, rows], clusters.rounding_pad(origin))
        return np.maximum(t_in, 0.0)

    def refit(self, rows, lo, hi):
        """Rows moved: their new world boxes in, and every box above them grown or shrunk to fit
        (the Morton order stays: a click after a few moves walks the same tree)."""
        self.box_lo[rows], self.box_hi[rows] = lo, hi
        self._last = None
        if self.order is not None:
            self._levels()

    @property
    def nbytes(self):
        levels = self.levels if self.levels is not None else ()
        order = self.order.nbytes if self.order is not None else 0
        return order + self.boxes.nbytes + sum(a.nbytes for a in levels)

    def candidates(self, origin, direction):
        """The rows whose world box the world ray passes (beyond its start), nearest box entry
        first: (rows, entry t ≥ 0)."""
        n = len(self.box_lo)
        if not n:
            return np.zeros(0, np.int64), np.zeros(0)
        ray = (origin.tobytes(), direction.tobytes())
        if self._last is not None and self._last[0] == ray:
            return self._last[1]
        self.asked += 1
        if self.order is None and self.asked > 1 and n > FLAT_ROWS:
            self._make()
        with np.errstate(divide="ignore"):
            inv_d = 1.0 / direction
        if self.order is None:
            rows = np.arange(n)
            boxes = self.boxes
        else:
            leaves, _ = clusters.walk(origin, inv_d, self.levels, FANOUT)
            rows = clusters.members_of(leaves, self.order, LEAF)
            boxes = self.boxes[:, rows]
        t_in, t_out = clusters.slab(origin, inv_d, boxes, clusters.rounding_pad(origin))
        keep = (t_in <= t_out) & (t_out > 0.0)
        rows, entry = rows[keep], np.maximum(t_in[keep], 0.0)
        by_entry = np.lexsort((rows, entry))
        found = rows[by_entry], entry[by_entry]
        for a in found:
            a.flags.writeable = False
        self._last = (ray, found)
        return found
