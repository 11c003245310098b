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
    """Quads (F, 4) of vertex indices -> their two triangles each, in Blender's order and split.

    Written out on coordinate rows (3, F) gathered with ``np.take``, the cross products as
    ``np.cross`` computes them and the dot product summed in its order (x + y) + z, all in float32:
    the same split to the bit, about four times quicker on a small mesh than ``np.cross`` over
    (F, 3) arrays gathered by indexing."""
    xyz = np.ascontiguousarray(co.T)
    c0, c1, c2, c3 = (np.ascontiguousarray(corners[:, i]) for i in range(4))
    p0, p1, p2, p3 = (np.take(xyz, c, axis=1) for c in (c0, c1, c2, c3))
    # a quad with a coordinate that is not finite, or whose float32 products overflow, compares
    # False (split 0–2) without a word: its numbers are data, as in the pipeline
    with np.errstate(over="ignore", invalid="ignore"):
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = p1 - p0, p2 - p0, p3 - p0
        ux, uy, uz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # (1 − 0) × (2 − 0)
        vx, vy, vz = cy * bz - cz * by, cz * bx - cx * bz, cx * by - cy * bx  # (3 − 0) × (2 − 0)
        flip = (ux * vx + uy * vy) + uz * vz > 0  # 0–2 folds the quad: split 1–3
    tri = np.empty((2 * len(corners), 3), dtype=np.int32)
    tri[0::2, 0], tri[0::2, 1], tri[0::2, 2] = c0, c1, np.where(flip, c3, c2)  # 0 1 2, or 0 1 3
    tri[1::2, 0], tri[1::2, 1], tri[1::2, 2] = np.where(flip, c1, c0), c2, c3  # 0 2 3, or 1 2 3
    poly = np.empty(2 * len(corners), dtype=np.int32)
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
