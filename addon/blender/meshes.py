# SPDX-License-Identifier: GPL-3.0-or-later
"""Evaluated geometry out of Blender into numpy: vertices and loop triangles through
``foreach_get`` (no per-vertex Python loops), as an object-space ``Geometry``.  And the one writer,
``new_mesh``, that makes a Blender mesh from numpy arrays (the demo's teapot, the tests' meshes)."""

import bpy
import numpy as np

from ..geometry import Geometry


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
    ``Mesh.loop_triangles``.  Every read is one copy on Blender's side: the faces' sizes come
    from each loop triangle's face (``loop_triangle_polygons``), not from ``polygons``'
    loop_start, which Blender reads out face by face (a 2,560-face UV sphere read fresh, bpy 5.3:
    0.30 ms -> 0.19 ms).  A mesh whose faces have four corners on average is read as quads only
    if every face is one.
    """
    nv, nl, nf = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    co = _attribute(mesh, "position", nv * 3, np.float32, "vector")
    if co is None:
        co = np.empty(nv * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    corner_vert = _attribute(mesh, ".corner_vert", nl, np.int32, "value")
    if corner_vert is not None and nf and nl == 3 * nf:  # (no face has fewer than three corners)
        return co, corner_vert.reshape(nf, 3), np.arange(nf, dtype=np.int32)
    # the rest: each loop triangle's face, in one copy (``loop_triangle_polygons``: ``polygons``'
    # loop_start and ``loop_triangles``' polygon_index are read out item by item).  A face of n
    # corners has n − 2 of them, which gives each face's size: four corners a face on average is
    # not a mesh of quads (a triangle and a pentagon)
    tris = mesh.loop_triangles
    poly = np.empty(len(tris), dtype=np.int32)
    mesh.loop_triangle_polygons.foreach_get("value", poly)
    if corner_vert is not None and nf:
        if nl == 4 * nf:  # (each face two triangles, 0 0 1 1 2 2 ...: quads alone)
            face = np.arange(nf)
            if np.array_equal(poly[0::2], face) and np.array_equal(poly[1::2], face):
                return co, _quads(co, corner_vert.reshape(nf, 4)), poly
        size = _triangles_per_face(poly, nf) + 2
        if size.max() <= 4:
            return co, _mixed(co, corner_vert, poly, size), poly
    tri = np.empty(len(tris) * 3, dtype=np.int32)
    tris.foreach_get("vertices", tri)
    return co, tri.reshape(-1, 3), poly


def _triangles_per_face(poly, nf):
    """How many loop triangles each of ``nf`` faces has, from each triangle's face ``poly``
    (Blender's loop triangles come face after face).  By the runs of equal faces: ``np.bincount``
    on numpy 2 takes ten times as long on a million faces."""
    count = np.zeros(nf, dtype=np.intp)
    if len(poly):
        starts = np.flatnonzero(np.concatenate(([True], poly[1:] != poly[:-1])))
        count[poly[starts]] = np.diff(np.append(starts, len(poly)))
    return count


def _quad_flips(co, c0, c1, c2, c3):
    """Which quads (corner vertices c0..c3, each (F,)) Blender splits along 1–3: where the 0–2
    diagonal folds the quad.  Written out on coordinate rows (3, F) gathered with ``np.take``,
    the cross products as ``np.cross`` computes them and the dot product summed in its order
    (x + y) + z, all in float32: the same split to the bit, about four times quicker on a small
    mesh than ``np.cross`` over (F, 3) arrays gathered by indexing."""
    xyz = np.ascontiguousarray(co.T)
    p0, p1, p2, p3 = (np.take(xyz, c, axis=1) for c in (c0, c1, c2, c3))
    # a quad with a coordinate that is not finite, or whose float32 products overflow, compares
    # False (split 0–2) without a word: its numbers are data, as in the pipeline
    with np.errstate(over="ignore", invalid="ignore"):
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = p1 - p0, p2 - p0, p3 - p0
        ux, uy, uz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # (1 − 0) × (2 − 0)
        vx, vy, vz = cy * bz - cz * by, cz * bx - cx * bz, cx * by - cy * bx  # (3 − 0) × (2 − 0)
        return (ux * vx + uy * vy) + uz * vz > 0  # 0–2 folds the quad: split 1–3


def _quads(co, corners):
    """Quads (F, 4) of vertex indices -> their two triangles each (2F, 3), in Blender's order and
    split: 0 1 2 and 0 2 3, or 0 1 3 and 1 2 3 where 0–2 folds the quad (``_quad_flips``)."""
    c0, c1, c2, c3 = (np.ascontiguousarray(corners[:, i]) for i in range(4))
    flip = _quad_flips(co, c0, c1, c2, c3)
    tri = np.empty((2 * len(corners), 3), dtype=np.int32)
    tri[0::2, 0], tri[0::2, 1], tri[0::2, 2] = c0, c1, np.where(flip, c3, c2)  # 0 1 2, or 0 1 3
    tri[1::2, 0], tri[1::2, 1], tri[1::2, 2] = np.where(flip, c1, c0), c2, c3  # 0 2 3, or 1 2 3
    return tri


def _mixed(co, corner_vert, poly, size):
    """Triangles and quads mixed: the triangles (T, 3) of vertex indices, in Blender's order and
    split, from each triangle's face ``poly`` (T,) and the faces' sizes (3 or 4).

    Triangle i is the j-th (0 or 1) of its face, whose corners start at s; its corners are
    s + (j & f), s + 1 + j, s + 2 + (j | f), with f 1 for a quad split along 1–3 (``_quad_flips``)
    and 0 otherwise: 0 1 2 and 0 2 3, or 0 1 3 and 1 2 3, as ``_quads`` writes them."""
    start = np.cumsum(size) - size  # (each face's first corner)
    quads = np.flatnonzero(size == 4)
    flip = np.zeros(len(size), dtype=np.intp)
    if len(quads):
        corners = corner_vert[start[quads, None] + np.arange(4)]
        flip[quads] = _quad_flips(co, *(corners[:, k] for k in range(4)))
    s = start[poly]
    j = np.arange(len(poly)) - (s - 2 * poly.astype(np.intp))  # (face f's first triangle is start[f] − 2f)
    f = flip[poly]
    tri = np.empty((len(poly), 3), dtype=np.int32)
    tri[:, 0] = np.take(corner_vert, s + (j & f))
    tri[:, 1] = np.take(corner_vert, s + 1 + j)
    tri[:, 2] = np.take(corner_vert, s + 2 + (j | f))
    return tri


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
    Geometry in its object space.

    A mesh is read as it is, except a mesh in Edit Mode (``Mesh.is_editmode``: its mesh, or one
    linked to it, is being edited): its evaluated data may be Blender's wrapper around the edit
    mesh, whose vertices and faces read as none until it is made real.  ``Object.to_mesh()`` is
    the documented way to the evaluated mesh "as displayed in the viewport" (bpy.types.Depsgraph:
    "Object.to_mesh()"); on an object in Edit Mode it copies the edit mesh's final evaluation
    (Blender's ``mesh_new_from_mesh_object``: "use evaluated mesh from edit structure, matching to
    what viewport is using"), which is what ``Scene.ray_cast`` casts against."""
    return Geometry.from_arrays(*read_arrays(obj_eval))


def read_arrays(obj_eval):
    """What ``read_geometry`` builds the Geometry from: (vertices, triangles, polygons) of
    ``mesh_arrays``, numpy arrays of their own (the mesh ``to_mesh`` made is freed after)."""
    if obj_eval.type == "MESH" and not obj_eval.data.is_editmode:
        return mesh_arrays(obj_eval.data)
    mesh = obj_eval.to_mesh()
    try:
        if mesh is None:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros(0, np.int32)
        return mesh_arrays(mesh)
    finally:
        obj_eval.to_mesh_clear()
