# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender adapter: reads views and evaluated geometry out of Blender into numpy.

This is the only module of ``addon/`` that imports bpy.  It reads; it never changes the scene.
Geometry comes from the evaluated mesh's loop triangles through ``foreach_get`` (no per-vertex
Python loops); views from a viewport region's own matrices or from a camera's parameters.
"""

import bpy
import numpy as np

from .geometry import Geometry
from .picking import GeometrySlot, Pickable
from .projection import CameraParams, camera_projection
from .rays import View

#: Object types whose evaluated geometry is a mesh that the viewport draws (and Blender's
#: ray casts hit): meshes with their modifiers, curves, text and surfaces, metaballs.
GEOMETRY_TYPES = {"MESH", "CURVE", "FONT", "SURFACE", "META"}


def matrix(m):
    """A mathutils Matrix as a float64 numpy array (rows as Blender prints them)."""
    return np.array(m, dtype=float)


# --- views ------------------------------------------------------------------------------------

def view_from_region(region, rv3d):
    """The View of a 3D viewport region: its own projection (perspective, orthographic, or camera
    view with zoom and offset: Blender has folded all of it into ``window_matrix``) and view
    matrix, and the region's size in pixels."""
    return View(matrix(rv3d.window_matrix), matrix(rv3d.view_matrix), region.width, region.height)


def render_size(scene):
    """The render resolution in pixels, percentage applied, as Blender rounds it."""
    r = scene.render
    return (max(1, int(r.resolution_x * r.resolution_percentage / 100)),
            max(1, int(r.resolution_y * r.resolution_percentage / 100)))


def camera_params(camera_data):
    """The parameters ``projection.camera_projection`` needs, read off a ``bpy.types.Camera``."""
    if camera_data.type not in {"PERSP", "ORTHO"}:
        raise ValueError(f"camera '{camera_data.name}' is {camera_data.type.lower()}: "
                         "only perspective and orthographic cameras can be picked through")
    return CameraParams(camera_data.type == "ORTHO", camera_data.lens, camera_data.ortho_scale,
                        camera_data.sensor_width, camera_data.sensor_height, camera_data.sensor_fit,
                        camera_data.shift_x, camera_data.shift_y, camera_data.clip_start,
                        camera_data.clip_end)


def camera_view_matrix(camera_world):
    """M_view for a camera object: TR, with EYE its location and R the rows u, v, n of its
    normalised axes (Blender, too, ignores the camera object's scale)."""
    m = np.asarray(camera_world, dtype=float)
    axes = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0)
    eye = m[:3, 3]
    view = np.eye(4)
    view[:3, :3] = axes.T
    view[:3, 3] = -axes.T @ eye
    return view


def view_from_camera(scene, camera, width=None, height=None):
    """The View of ``camera`` (a camera object) rendering an image of width × height pixels
    (default: the scene's render size); the pixel aspect comes from the render settings."""
    if camera is None or camera.type != "CAMERA":
        raise ValueError("a camera object is needed")
    if width is None or height is None:
        width, height = render_size(scene)
    r = scene.render
    proj = camera_projection(camera_params(camera.data), width, height, r.pixel_aspect_x, r.pixel_aspect_y)
    return View(proj, camera_view_matrix(matrix(camera.matrix_world)), width, height)


# --- geometry ---------------------------------------------------------------------------------

def _attribute(mesh, name, size, dtype, field):
    """An attribute's data by foreach_get (a plain copy on Blender's side), or None."""
    attr = mesh.attributes.get(name)
    if attr is None:
        return None
    out = np.empty(size, dtype=dtype)
    attr.data.foreach_get(field, out)
    return out


def mesh_arrays(mesh):
    """(vertices (V, 3) float32, loop triangles (T, 3) vertex indices, polygon index (T,)) of a
    mesh, by foreach_get.

    Meshes of triangles and quads are triangulated here as Blender triangulates them (a triangle
    as it is; a quad along its 0–2 diagonal, or 1–3 when 0–2 folds it: the same test as Blender's
    tessellation), from the corner-vertex attribute, which reads as one copy; meshes with n-gons
    read Blender's own loop triangles.  ``tests/test_scale.py`` checks both against
    ``Mesh.loop_triangles``.
    """
    nv, nl, nf = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    co = _attribute(mesh, "position", nv * 3, np.float32, "vector")
    if co is None:
        co = np.empty(nv * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    corner_vert = _attribute(mesh, ".corner_vert", nl, np.int32, "value")
    if corner_vert is not None and nf and nl in (3 * nf, 4 * nf):
        size = nl // nf
        corners = corner_vert.reshape(nf, size)
        if size == 3:
            return co, corners, np.arange(nf, dtype=np.int32)
        return (co, *_quads(co, corners, np.arange(nf, dtype=np.int32), np.arange(nf, dtype=np.int32)))
    if corner_vert is not None and nf:
        start = np.empty(nf, dtype=np.int32)
        mesh.polygons.foreach_get("loop_start", start)
        total = np.diff(np.append(start, nl))
        if total.max() <= 4:
            return (co, *_mixed(co, corner_vert, start, total))
    tris = mesh.loop_triangles
    tri = np.empty(len(tris) * 3, dtype=np.int32)
    tris.foreach_get("vertices", tri)
    poly = np.empty(len(tris), dtype=np.int32)
    tris.foreach_get("polygon_index", poly)
    return co, tri.reshape(-1, 3), poly


def _quads(co, corners, faces, first_tri):
    """Quads (F, 4) of vertex indices -> their two triangles each, in Blender's order and split."""
    p = co[corners]  # (F, 4, 3)
    d12, d13, d14 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    flip = (np.cross(d12, d13) * np.cross(d14, d13)).sum(-1) > 0  # 0–2 folds the quad
    t0 = np.where(flip[:, None], corners[:, [0, 1, 3]], corners[:, [0, 1, 2]])
    t1 = np.where(flip[:, None], corners[:, [1, 2, 3]], corners[:, [0, 2, 3]])
    tri = np.empty((2 * len(corners), 3), dtype=np.int32)
    poly = np.empty(2 * len(corners), dtype=np.int32)
    tri[0::2], tri[1::2] = t0, t1
    poly[0::2] = poly[1::2] = faces
    return tri, poly


def _mixed(co, corner_vert, start, total):
    """Triangles and quads mixed: each face's triangles at loop_start − 2·face, in face order."""
    nf = len(start)
    faces = np.arange(nf, dtype=np.int32)
    first = start - 2 * faces
    ntri = int(first[-1] + total[-1] - 2)
    tri = np.empty((ntri, 3), dtype=np.int32)
    poly = np.empty(ntri, dtype=np.int32)
    is_tri = total == 3
    ft = faces[is_tri]
    tri[first[ft]] = corner_vert[start[ft, None] + np.arange(3)]
    poly[first[ft]] = ft
    fq = faces[~is_tri]
    if len(fq):
        qt, qp = _quads(co, corner_vert[start[fq, None] + np.arange(4)], fq, first[fq])
        tri[first[fq]], tri[first[fq] + 1] = qt[0::2], qt[1::2]
        poly[first[fq]] = poly[first[fq] + 1] = fq
    return tri, poly


def new_mesh(name, vertices, loop_start, corners):
    """A new Blender mesh from polygons given as corner vertex indices (``corners``) and where
    each polygon's corners start (``loop_start``), written by foreach_set; validated."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(vertices))
    mesh.vertices.foreach_set("co", np.asarray(vertices, dtype=np.float32).ravel())
    mesh.loops.add(len(corners))
    mesh.loops.foreach_set("vertex_index", np.asarray(corners, dtype=np.int32))
    mesh.polygons.add(len(loop_start))
    mesh.polygons.foreach_set("loop_start", np.asarray(loop_start, dtype=np.int32))
    mesh.update(calc_edges=True)
    corrected = mesh.validate()
    return mesh, corrected


def read_geometry(obj_eval):
    """The evaluated geometry of an evaluated object (modifiers, curves, text, surfaces) as a
    Geometry in its object space."""
    if obj_eval.type == "MESH":
        return Geometry.from_arrays(*mesh_arrays(obj_eval.data))
    mesh = obj_eval.to_mesh()
    try:
        return Geometry.from_arrays(*mesh_arrays(mesh)) if mesh is not None else Geometry.from_arrays([], [])
    finally:
        obj_eval.to_mesh_clear()


class GeometryCache:
    """Object-space geometry, kept between picks: moving an object or the view reuses it (the
    lecture's reason for testing in object space).  An object whose geometry the depsgraph
    re-evaluates (a mesh edit, a modifier) loses its entries; so does one that is gone (not seen
    by the last full pass over the depsgraph); a file load clears everything."""

    def __init__(self):
        self.entries = {}   # key -> Geometry;  key = (owner session_uid, which geometry)
        self.builds = 0     # how many geometries were read and built (for tests and benchmarks)

    def get(self, key, read):
        geo = self.entries.get(key)
        if geo is None:
            geo = self.entries[key] = read()
            self.builds += 1
        return geo

    def drop_owner(self, uid):
        for key in [k for k in self.entries if k[0] == uid]:
            del self.entries[key]

    def clear(self):
        self.entries.clear()

    @property
    def nbytes(self):
        return sum(g.nbytes for g in self.entries.values())

    @property
    def triangles(self):
        return sum(len(g.tri_a) for g in self.entries.values())

    def on_depsgraph_update(self, scene, depsgraph):
        """depsgraph_update_post: forget the geometry of the objects re-evaluated (an edit of
        object data comes with an update of every object using it)."""
        for update in depsgraph.updates:
            if update.is_updated_geometry and isinstance(update.id, bpy.types.Object):
                self.drop_owner(update.id.original.session_uid)

    def on_load(self, *_args):
        self.clear()


CACHE = GeometryCache()


@bpy.app.handlers.persistent
def _depsgraph_update_post(scene, depsgraph):
    CACHE.on_depsgraph_update(scene, depsgraph)


@bpy.app.handlers.persistent
def _load_post(*args):
    CACHE.on_load(*args)


def track_updates(enable=True):
    """Keep CACHE in step with Blender: the add-on calls this in register and unregister.
    Idempotent.  (Scripts that pick once per process need not: see ``pickables``.)"""
    for handlers, fn in ((bpy.app.handlers.depsgraph_update_post, _depsgraph_update_post),
                         (bpy.app.handlers.load_post, _load_post),
                         (bpy.app.handlers.load_pre, _load_post)):
        present = [h for h in handlers if getattr(h, "__name__", "") == fn.__name__
                   and getattr(h, "__module__", "") == fn.__module__]
        for h in present:
            handlers.remove(h)
        if enable:
            handlers.append(fn)
    if not enable:
        CACHE.clear()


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
    it is not there.  The default is the module's CACHE while ``track_updates`` keeps it in step
    with Blender (the add-on does, from register to unregister), else a cache for this call only:
    a cache nobody keeps up to date would answer with stale geometry.
    """
    if cache is None:
        tracked = _depsgraph_update_post in bpy.app.handlers.depsgraph_update_post
        cache = CACHE if tracked else GeometryCache()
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
