# SPDX-License-Identifier: GPL-3.0-or-later
"""The picking pipeline: one world-space ray against every pickable instance, nearest hit first.

This is the one entry point the operators, the scripts and the teaching report share.  It knows
nothing of Blender: the scene adapter (``addon/blender/pickables``) hands it the scene's rows, an
``instances.InstanceTable`` (or ``Pickable`` items).

Per item, as the lecture orders it: the ray into the object's space (step 3), the bounding
volumes (step 4), the triangles (step 5); then the nearest hit across objects by world distance.
Steps 3 and 4 run for the items whose world boxes the ray reaches (``instances``: a hierarchy
over the objects, as ``clusters`` is over an object's triangles), a few of them one at a time on
Python floats, more at once in numpy (the same numbers either way); step 5 only for the
items whose volumes the ray passes, front to back, through each geometry's cluster hierarchy.
"""

import dataclasses
import functools
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import bounds, clusters, instances, rays
from .geometry import Geometry
from .instances import InstanceTable
from .vec3 import dot3, max3

#: ``exact``: bounding sphere and box cull, then triangles.  ``sphere`` / ``box``: bounds only.
MODES = ("exact", "sphere", "box")


class GeometrySlot:
    """An object's Geometry, read the first time a ray needs it.  Until then only a box known to
    contain it (Blender's own bounding box of the evaluated object) stands for it, so a pick reads
    no mesh whose box the ray misses.  Instances of one geometry share one slot.

    ``loader`` gives the Geometry.  Or ``reader`` reads what it is built from, where the scene's
    data may be read (Blender's: its main thread), and gives (its triangles, a function of no
    arguments that builds it from numpy arrays alone, in any thread): ``PickScene.load`` builds
    big geometries on another thread while it reads the next ones."""

    __slots__ = ("_geometry", "_reader", "box")  # (a first pick in 10,000 objects makes 10,000)

    def __init__(self, geometry=None, loader=None, box=None, reader=None):
        if loader is not None and reader is None:
            def reader():  # (a loader's Geometry: nothing to build on another thread)
                return 0, loader
        self._geometry, self._reader, self.box = geometry, reader, box

    @property
    def loaded(self):
        return self._geometry is not None

    def get(self):
        if self._geometry is None:
            self.built(self.read()[1]())
        return self._geometry

    def read(self):
        """(triangles, build): the reader's (a loader's with triangles 0), or the Geometry held.
        Then ``built(build())``: here for a small one, anywhere for a big one."""
        if self._reader is not None:
            return self._reader()
        geometry = self._geometry
        return 0, lambda: geometry

    def built(self, geometry):
        self._geometry, self._reader = geometry, None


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
    index: int | None = None      # its row in the PickScene (``scene.items[index]``)


#: A geometry not read yet stands in the object-level test by volumes that surely contain its own:
#: Blender's box, padded, and a sphere about the box's centre this many half-diagonals wide (the
#: tight sphere's centre lies in the box and its radius is at most about one half-diagonal).
STAND_IN_SPHERE = 2.2
#: rows up to which a scene keeps each row's M_world⁻¹ once a ray asks for it (128 bytes a row)
KEEP_INVERSES = 4096
#: candidate rows up to which a ray's steps 3 and 4 run row by row on Python floats, not numpy
#: (``PickScene.passing``: numpy's microsecond a call is more than a few rows' arithmetic)
FEW_ROWS = 8
#: rows whose world boxes a geometry's first reading tightens at once (``PickScene._tighten``)
TIGHTEN_ROWS = 4096
#: triangles from which a geometry is big: its build is a few numpy calls on long arrays, which let
#: go of the interpreter (``PickScene._build_alongside``; ``batch.BIG_OBJECT`` is the same measure
#: for a pick map's tiles).  Scene A's icosphere, 327,680 triangles: 58 ms to build; its 100 small
#: spheres, 2,560 each: 40 ms to read, 58 ms to build (bpy 5.3, in one process).
BIG_GEOMETRY = 65_536


class PickScene:
    """A scene's rows (``instances.InstanceTable``, or ``Pickable`` items) ready for picking: the
    rows that can be hit (invertible world matrices, geometry not known to be empty), the
    volumes of their shared geometries, their world boxes and the hierarchy over those.  Build one
    per scene state and pick through it as often as needed (``addon/blender/live`` keeps one
    between clicks).

    Indices k below count the rows that can be hit (``items[k]``); ``rows[k]`` is that row in
    the table.  Per-row arrays (``centres``, ``inverse``...) are made for all rows only when asked
    for: a click computes them for the rows its ray reaches."""

    def __init__(self, items):
        if isinstance(items, PickScene):
            items = items.table
        table = items if isinstance(items, InstanceTable) else InstanceTable.from_pickables(items)
        self.table = table
        self._slot_volumes()
        invertible = rays.invertible_entries(table.entries)
        self.rows = np.flatnonzero(invertible & ~(self.slot_loaded & self.slot_empty)[table.slot])
        self.slot_of = table.slot[self.rows]
        self.items = _Items(self)
        every = len(self.rows) == len(table)  # (then no copy of 100,000 matrices)
        box_lo, box_hi = instances.world_boxes(table.entries if every else table.entries[:, self.rows],
                                               *self._held(np.arange(len(table.slots))), self.slot_of)
        self.tree = instances.InstanceTree.build(box_lo, box_hi)
        self._spheres_held = False
        self._inverse = None

    @classmethod
    def of(cls, items):
        return items if isinstance(items, cls) else cls(items)

    def __len__(self):
        return len(self.rows)

    def __iter__(self):
        return iter(self.items)

    # --- the shared geometries' volumes --------------------------------------------------------

    def _slot_volumes(self):
        g = len(self.table.slots)
        self._slot_floats = {}  # slot -> its volumes as Python floats (``_volumes_one``)
        self.slot_centre, self.slot_radius = np.zeros((g, 3)), np.zeros(g)
        self.slot_lo, self.slot_hi = np.zeros((g, 3)), np.zeros((g, 3))
        self.slot_loaded, self.slot_empty = np.zeros(g, dtype=bool), np.zeros(g, dtype=bool)
        waiting = []
        for j, slot in enumerate(self.table.slots):
            if slot.loaded:
                self._fill_slot(j)
            else:
                waiting.append(j)
        if waiting:  # the stand-ins, all at once (a first pick in 100 objects meets 100 of them)
            slots = self.table.slots
            lo = np.array([slots[j].box[0] for j in waiting], dtype=float).reshape(-1, 3)
            hi = np.array([slots[j].box[1] for j in waiting], dtype=float).reshape(-1, 3)
            size = hi - lo
            pad = 1e-6 * np.maximum(np.maximum(max3(np.abs(size)), max3(np.abs(lo))),
                                    np.maximum(max3(np.abs(hi)), 1e-30))
            self.slot_lo[waiting], self.slot_hi[waiting] = lo - pad[:, None], hi + pad[:, None]
            self.slot_centre[waiting] = (lo + hi) / 2.0
            self.slot_radius[waiting] = STAND_IN_SPHERE * np.sqrt(dot3(size, size)) / 2.0 + pad

    def _fill_slot(self, j):
        geo = self.table.slots[j].get()
        self._slot_floats.pop(j, None)
        self.slot_centre[j], self.slot_radius[j] = geo.sphere_centre, geo.sphere_radius
        self.slot_lo[j], self.slot_hi[j] = geo.box_min, geo.box_max
        self.slot_loaded[j] = True
        self.slot_empty[j] = geo.empty

    def load(self, ks=None, workers=1):
        """Read the geometry of these rows (default: all) if it is not read yet (the world boxes
        keep the stand-in's, which contains it).  Returns how many geometries were read.  With
        ``workers`` > 1, the big ones are built alongside (``_build_alongside``)."""
        wanted = np.zeros(len(self.slot_loaded), dtype=bool)  # (not np.unique: its first call imports numpy.ma)
        wanted[self.slot_of if ks is None else self.slot_of[np.asarray(ks, dtype=np.int64)]] = True
        todo = np.flatnonzero(wanted & ~self.slot_loaded).tolist()
        if workers > 1 and len(todo) > 1:
            self._build_alongside(todo, workers)
        for j in todo:
            self._fill_slot(j)
        if len(todo):
            self._tighten(todo)
        return len(todo)

    def _build_alongside(self, todo, workers):
        """Each slot's geometry read in this thread, in order; a big one's build (``BIG_GEOMETRY``
        triangles or more: a few numpy calls on long arrays, which let go of the interpreter)
        handed to ``workers`` − 1 other threads, a small one's (many short calls, which hold it)
        done here at once.  Then this thread takes the big builds no thread has started, last
        first.  Each geometry is built from its own arrays as ``get`` builds it: the same."""
        slots = self.table.slots
        state = np.geterr()  # (numpy's error state is each thread's own: the builds run in the caller's)

        def build(work):
            with np.errstate(**state):
                return work()

        big = []
        with ThreadPoolExecutor(max_workers=workers - 1, thread_name_prefix="pickball-read") as pool:
            try:
                for j in todo:
                    triangles, work = slots[j].read()
                    if triangles >= BIG_GEOMETRY:
                        big.append((j, work, pool.submit(build, work)))
                    else:
                        slots[j].built(work())
                for j, work, future in reversed(big):
                    slots[j].built(work() if future.cancel() else future.result())
            finally:  # (an error: the builds not yet started are not started)
                pool.shutdown(wait=True, cancel_futures=True)

    def held_boxes(self, mode="exact"):
        """Per row (k), in its object's space, a box that holds all of its geometry a pick in
        ``mode`` can hit, whether the geometry is read or not: (lo, hi), (N, 3) each.  The box
        (``_held``) in the exact and box modes; in the sphere mode, the box of the sphere, of the
        stand-in's sphere for a geometry not read yet (which holds the geometry's own)."""
        return self._held(self.slot_of) if mode != "sphere" else self._sphere_boxes(self.slot_of)

    def volume_boxes(self, ks, mode="exact"):
        """For rows ``ks`` whose geometry is read, in object space, the box of what ``mode``
        tests: the geometry's box (its triangles lie in it), or its sphere's box in the sphere
        mode: (lo, hi), (len(ks), 3) each."""
        slots = self.slot_of[ks]
        return (self.slot_lo[slots], self.slot_hi[slots]) if mode != "sphere" else self._sphere_boxes(slots)

    def _sphere_boxes(self, slots):
        centre, radius = self.slot_centre[slots], self.slot_radius[slots][:, None]
        return centre - radius, centre + radius

    def _held(self, slots):
        """What the world boxes of rows showing these slots hold, in object space: (lo, hi), per
        slot.  A read geometry's box and sphere (every mode's volumes: the sphere mode tests the
        sphere alone, which may reach past the box); a stand-in's box alone, which holds every
        point the geometry can be hit at (the exact and box modes test the box; a pick in the
        sphere mode reads every geometry first: ``reached``).  A stand-in's sphere, 2.2
        half-diagonals wide, would make its world box some 50 times the box's volume."""
        lo, hi = self.slot_lo[slots], self.slot_hi[slots]
        read = self.slot_loaded[slots][:, None]
        r = self.slot_radius[slots][:, None]
        return (np.where(read, np.minimum(lo, self.slot_centre[slots] - r), lo),
                np.where(read, np.maximum(hi, self.slot_centre[slots] + r), hi))

    def reached(self, origin_w, direction_w, mode="exact"):
        """The rows whose world boxes the world ray passes, nearest entry first: (ks, entry t)
        (``instances.InstanceTree.candidates``).  In the sphere mode every geometry is read first
        and every world box made to hold its sphere (``_held``), once."""
        if mode == "sphere" and not self._spheres_held:
            self.load()
            ks = np.arange(len(self.rows))
            self.tree.refit(ks, *instances.world_boxes(self.table.entries[:, self.rows], *self._held(self.slot_of)))
            self._spheres_held = True
        return self.tree.candidates(origin_w, direction_w)

    def _tighten(self, slots):
        """The world boxes of the rows showing these just-read geometries made from their own
        volumes, not the stand-in's (2.2 half-diagonals wide: later rays reach fewer rows).  Not
        past ``TIGHTEN_ROWS`` rows: a geometry 100,000 instances share keeps its looser boxes,
        which still contain it."""
        read = np.zeros(len(self.slot_loaded), dtype=bool)
        read[slots] = True
        ks = np.flatnonzero(read[self.slot_of])
        if not len(ks) or len(ks) > TIGHTEN_ROWS:
            return
        self.tree.refit(ks, *instances.world_boxes(self.table.entries[:, self.rows[ks]], *self._held(self.slot_of[ks])))

    # per-row views of the slots' volumes
    centres = property(lambda self: self.slot_centre[self.slot_of])
    radii = property(lambda self: self.slot_radius[self.slot_of])
    box_min = property(lambda self: self.slot_lo[self.slot_of])
    box_max = property(lambda self: self.slot_hi[self.slot_of])
    loaded = property(lambda self: self.slot_loaded[self.slot_of])
    empty = property(lambda self: self.slot_empty[self.slot_of])

    # --- step 3 ----------------------------------------------------------------------------------

    @property
    def inverse(self):
        """M_world⁻¹ of every row that can be hit (N, 4, 4), made when first asked for."""
        if self._inverse is None or not self._inverted.all():
            self._inverse_rows(np.arange(len(self.rows)))
        return self._inverse

    @staticmethod
    def _inverses(matrices):
        """M_world⁻¹ of rows that can be hit (so known to be invertible: not tested again)."""
        return rays.inverse_world_many(matrices, np.ones(len(matrices), dtype=bool))[0]

    def inverse_of(self, ks):
        """M_world⁻¹ of the rows ``ks`` (the same numbers as ``inverse[ks]``): kept once made, in
        a scene of up to ``KEEP_INVERSES`` rows (a warm pick then inverts nothing; a first pick
        inverts the rows its ray reaches, not every row); in a bigger one, of these rows alone
        (128 bytes a row kept would pass the 200 of a row), unless ``inverse`` made them all."""
        if self._inverse is None and len(self.rows) > KEEP_INVERSES:
            return self._inverses(self.table.matrices[self.rows[ks]])
        return self._inverse_rows(np.asarray(ks, dtype=np.int64))

    def _inverse_rows(self, ks):
        """``inverse[ks]``, the rows not inverted yet inverted now and kept."""
        if self._inverse is None:
            self._inverse = np.zeros((len(self.rows), 4, 4))
            self._inverted = np.zeros(len(self.rows), dtype=bool)
        todo = ks[~self._inverted[ks]]
        if len(todo):
            self._inverse[todo] = self._inverses(self.table.matrices[self.rows[todo]])
            self._inverted[todo] = True
        return self._inverse[ks]

    def object_rays(self, origin_w, direction_w, ks=None):
        """Step 3 for every row (or the rows ``ks``): (s, d), each (N, 3), by the inverse world
        matrices (written out as ``rays.transform_points`` is, so they round alike)."""
        inv = self.inverse if ks is None else self.inverse_of(ks)
        lin, tr = inv[:, :3, :3], inv[:, :3, 3]
        o, v = origin_w[None, :], direction_w[None, :]
        with np.errstate(over="ignore", invalid="ignore"):  # a ray that does not fit: it hits nothing
            s = o[..., 0:1] * lin[:, :, 0] + o[..., 1:2] * lin[:, :, 1] + o[..., 2:3] * lin[:, :, 2] + tr
            d = v[..., 0:1] * lin[:, :, 0] + v[..., 1:2] * lin[:, :, 1] + v[..., 2:3] * lin[:, :, 2]
        return s, d

    # --- step 4 ----------------------------------------------------------------------------------

    def bounds_t(self, s, d, mode, ks=slice(None)):
        """Step 4 for every row (or the rows ``ks``; s and d are theirs): the sphere's and the
        box's smallest positive t (inf: missed; 0 for a volume the mode does not test)."""
        slots = self.slot_of[ks]
        t_sphere, t_box = bounds.ray_volumes(s, d, self.slot_centre[slots], self.slot_radius[slots],
                                             self.slot_lo[slots], self.slot_hi[slots], mode)
        empty = self.slot_empty[slots]
        return np.where(empty, np.inf, t_sphere), np.where(empty, np.inf, t_box)

    def passing(self, origin_w, direction_w, mode):
        """The rows whose bounding volumes the ray passes (steps 3 and 4, stand-ins read and
        tested again), nearest world-box entry first: (ks, entry t, s, d) for those rows.  Only
        the rows whose world box the ray reaches are tested (``instances.InstanceTree``: a row's
        world box holds its volumes, so no row that passes is left out); up to ``FEW_ROWS`` of
        them row by row on Python floats (``rays.object_ray_one``, ``bounds.ray_volumes_one``:
        the same numbers as numpy's, without its cost a call), more at once."""
        ks, entry = self.reached(origin_w, direction_w, mode)
        if len(ks) <= FEW_ROWS:
            return self._passing_few(ks, entry, origin_w, direction_w, mode)
        s, d = self.object_rays(origin_w, direction_w, ks)
        t_sphere, t_box = self.bounds_t(s, d, mode, ks)
        passed = np.isfinite(t_sphere) & np.isfinite(t_box)
        stand_ins = np.flatnonzero(passed & ~self.slot_loaded[self.slot_of[ks]])
        if len(stand_ins):  # read what the ray may hit, and test its own volumes
            self.load(ks[stand_ins])
            ts, tb = self.bounds_t(s[stand_ins], d[stand_ins], mode, ks[stand_ins])
            passed[stand_ins] = np.isfinite(ts) & np.isfinite(tb)
        return ks[passed], entry[passed], s[passed], d[passed]

    def _passing_few(self, ks, entry, origin_w, direction_w, mode):
        """``passing`` for a few candidate rows, one at a time, in the same order of work: every
        row tested, then the stand-ins that passed read and tested again."""
        o, v = origin_w.tolist(), direction_w.tolist()
        rows = [rays.object_ray_one(o, v, inv) for inv in self.inverse_of(ks).tolist()]
        slots = self.slot_of[ks].tolist()
        passed = [self._volumes_one(j, s, d, mode) for j, (s, d) in zip(slots, rows, strict=True)]
        stand_ins = [i for i, j in enumerate(slots) if passed[i] and not self.slot_loaded[j]]
        if stand_ins:  # read what the ray may hit, and test its own volumes
            self.load(ks[stand_ins])
            for i in stand_ins:
                passed[i] = self._volumes_one(slots[i], *rows[i], mode)
        keep = [i for i, ok in enumerate(passed) if ok]
        s = np.array([rows[i][0] for i in keep], dtype=float).reshape(-1, 3)
        d = np.array([rows[i][1] for i in keep], dtype=float).reshape(-1, 3)
        return ks[keep], entry[keep], s, d

    def _volumes_one(self, j, s, d, mode):
        """Whether one object ray (Python floats) passes geometry slot j's volumes (step 4)."""
        volumes = self._slot_floats.get(j)
        if volumes is None:  # (as Python floats, once per slot and reading)
            volumes = self._slot_floats[j] = (self.slot_centre[j].tolist(), float(self.slot_radius[j]),
                                              self.slot_lo[j].tolist(), self.slot_hi[j].tolist())
        return not self.slot_empty[j] and bounds.passes_volumes_one(s, d, *volumes, mode)

    def move_rows(self, rows, matrices):
        """Table rows ``rows`` (sorted) have new world matrices (n, 4, 4): put them in, their
        world boxes refitted in place.  False, and nothing changed, if that would change which rows
        can be hit (a zero scale come or gone): then build the scene anew."""
        e = rays.entries(matrices)
        ks = np.searchsorted(self.rows, rows)
        kept = (ks < len(self.rows)) & (self.rows[np.minimum(ks, len(self.rows) - 1)] == rows)
        if not np.array_equal(rays.invertible_entries(e), kept):
            return False
        table = self.table
        table.entries[:, rows] = e
        table.forget(rows)
        ks, e = ks[kept], e[:, kept]
        if self._inverse is not None:
            self._inverted[ks] = False  # (inverted again when next asked for)
        self.tree.refit(ks, *instances.world_boxes(e, *self._held(self.slot_of[ks])))
        return True

    # --- what is not picked --------------------------------------------------------------------

    def skipped(self):
        """The rows that can never be hit, with why: [(label, reason)] (for the report)."""
        kept = np.zeros(len(self.table), dtype=bool)
        kept[self.rows] = True
        out = []
        for r in np.flatnonzero(~kept):
            empty = self.slot_loaded[self.table.slot[r]] and self.slot_empty[self.table.slot[r]]
            out.append((self.table.label(r), "no triangles" if empty else "zero scale: M_world cannot be inverted"))
        return out

    def label(self, k):
        return self.table.label(self.rows[k])

    def snapshot(self, origin_w, direction_w, whole_up_to=0, mode="exact"):
        """The items a world ray reaches in ``mode`` (the rows whose world box it passes:
        ``reached``; all rows if there are no more than ``whole_up_to``), as ``Pickable`` items
        with their world matrices copied: what a report of that ray needs, as it is now, whatever
        happens to the scene after."""
        if len(self) <= whole_up_to:
            ks = np.arange(len(self))
        else:
            with np.errstate(**IEEE_SPECIALS_ARE_DATA):
                ks = np.sort(self.reached(*check_ray(origin_w, direction_w), mode)[0])
        table = self.table  # (the table's items, not ``items``: those compute an inverse the copy drops)
        return [dataclasses.replace(table[int(r)], matrix_world=table.entries[:, r].reshape(4, 4).copy())
                for r in self.rows[ks]]

    @property
    def nbytes(self):
        """Memory per scene beyond the geometries: the table's rows, the world boxes, the tree."""
        return self.table.nbytes + self.tree.nbytes + self.rows.nbytes + self.slot_of.nbytes


class _Items:
    """``PickScene.items``: the rows that can be hit as ``Pickable`` items, made when asked for
    (each with the scene's M_world⁻¹)."""

    def __init__(self, scene):
        self.scene = scene

    def __len__(self):
        return len(self.scene.rows)

    def __bool__(self):
        return len(self) > 0

    def __getitem__(self, k):
        scene = self.scene
        item = scene.table[int(scene.rows[k])]
        if "inverse_world" not in item.__dict__:
            item.__dict__["inverse_world"] = scene.inverse_of(np.array([k]))[0]
        return item

    def __iter__(self):
        return (self[k] for k in range(len(self)))


def world_normal(normal_object, inverse_world):
    """An object-space normal into world space: by the inverse transpose of M_world, renormalised
    (so non-uniform and negative scale keep it perpendicular to the surface).  On Python floats:
    one 3-vector, where numpy's cost a call is the whole cost."""
    n0, n1, n2 = np.asarray(normal_object, dtype=float).tolist()
    rows = np.asarray(inverse_world, dtype=float)[:3, :3].tolist()
    n = [rows[0][j] * n0 + rows[1][j] * n1 + rows[2][j] * n2 for j in range(3)]  # (M_world⁻¹)ᵀ n
    length = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    return np.array([x / length for x in n] if length > 0 else n)


def item_hit(item, s, d, mode, origin_w, index=None):
    """Step 5 for one item whose bounding volumes the ray passed: its nearest Hit, or None (in a
    volume mode, the point on that volume).  ``index``: its row in the PickScene."""
    geo = item.geometry
    if mode == "exact":
        found = clusters.nearest(s, d, geo)
        if found is None:
            return None
        k, t, u, v, p = found
        w = 1.0 - u - v
        a, b, c = (x[k].tolist() for x in (geo.tri_a, geo.tri_b, geo.tri_c))  # (float32, exactly)
        e0, e1, e2 = (y - x for x, y in zip(a, b, strict=True))
        f0, f1, f2 = (z - x for x, z in zip(a, c, strict=True))
        n_obj = np.array([e1 * f2 - e2 * f1, e2 * f0 - e0 * f2, e0 * f1 - e1 * f0])  # (b − a) × (c − a)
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
    location = rays.transform_point_one(item.matrix_world, p)
    o0, o1, o2 = np.asarray(origin_w, dtype=float).tolist()
    r0, r1, r2 = location[0] - o0, location[1] - o1, location[2] - o2
    return Hit(item.object, item.name, item.instance, item.instance_name, polygon, tri, np.array(location),
               world_normal(n_obj, item.inverse_world), math.sqrt(r0 * r0 + r1 * r1 + r2 * r2),  # (``distance``)
               bary, float(t), item=item, index=index)


def volume_point(s, d, geo, mode):
    """Where rays (s, d) (one or many) first meet ``geo``'s bounding sphere ("sphere") or box
    ("box"): (t, the point in object space; inf and NaN for a miss), solved from the start near
    the sphere's centre (``rays.start_near``) as ``bounds.ray_volumes`` tests it, the point taken
    from there too."""
    t_shift, near = rays.start_near(s, d, geo.sphere_centre, geo.sphere_radius)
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
    o, v = origin_w.tolist(), direction_w.tolist()  # (Python floats: a few numpy calls less a pick)
    if not all(map(math.isfinite, o + v)) or not any(v):
        raise ValueError("a ray needs a finite origin and a finite, non-zero direction")
    big = max(map(abs, v))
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
    ks, _, s, d = scene.passing(origin_w, direction_w, mode)
    order = np.argsort(ks, kind="stable")  # in the scene's order
    ks, s, d = ks[order], s[order], d[order]
    passed = [scene.label(k) for k in ks]
    found = []
    for k, sk, dk in zip(ks, s, d, strict=True):
        hit = item_hit(scene.items[k], sk, dk, mode, origin_w, int(k))
        if hit is not None:
            found.append(hit)
    found.sort(key=lambda h: h.distance)
    for hit in found:
        hit.bounds_passed = passed
    return found, passed


#: The front-to-back walk over objects stops at an object whose world box the ray enters
#: farther than the best hit's t by more than this share of it (as ``clusters.ENTRY_SLACK``).
ENTRY_SLACK = 1e-9


def pick(items, origin_w, direction_w, mode="exact"):
    """The nearest hit along the world ray, or None: (hit, bounds_passed), the hit as
    ``hits_along`` would put first (the smallest world distance; of equal ones the first in the
    scene's order).  Step 5 runs front to back over the objects whose volumes the ray passes, in
    the order their world boxes are entered, and stops when the next box lies beyond the best
    hit: a click in a scene of 100,000 instances solves triangles of a handful."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    origin_w, direction_w = check_ray(origin_w, direction_w)
    with np.errstate(**IEEE_SPECIALS_ARE_DATA):
        scene = PickScene.of(items)
        ks, entry, s, d = scene.passing(origin_w, direction_w, mode)
        passed = [scene.label(k) for k in np.sort(ks)]
        best = None
        for k, t_in, sk, dk in zip(ks, entry, s, d, strict=True):
            if best is not None and t_in > best.t + ENTRY_SLACK * abs(best.t):
                break
            hit = item_hit(scene.items[k], sk, dk, mode, origin_w, int(k))
            if hit is not None and (best is None or (hit.distance, hit.index) < (best.distance, best.index)):
                best = hit
        if best is not None:
            best.bounds_passed = passed
        return best, passed
