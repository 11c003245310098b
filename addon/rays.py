# SPDX-License-Identifier: GPL-3.0-or-later
"""Lecture steps 1–3: the picking ray from the screen, into camera, world and object space.

All arrays are Blender's frame (see ``conventions``): column vectors, camera looking down −Z,
projection matrices in OpenGL form (NDC z in [−1, 1]).  Functions take one point or many: the
last axis holds the coordinates, everything before it is broadcast.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from .vec3 import dot3, two_product, two_sum


@dataclass(frozen=True)
class View:
    """A view, as the lecture needs it: the projection, the view transform and the screen size.

    ``projection`` is Blender's window (projection) matrix, world-to-camera ``view_matrix`` is
    M_view, both 4×4 for column vectors.  ``width`` × ``height`` is the screen in pixels (w, h).
    Everything else is read off them: perspective or orthographic, n and f, m11 and m22, and the
    off-centre terms a lens shift or a viewport's camera-view offset puts in the third (perspective)
    or fourth (orthographic) column.
    """

    projection: np.ndarray
    view_matrix: np.ndarray
    width: float
    height: float
    is_perspective: bool = field(init=False)
    near: float = field(init=False)
    far: float = field(init=False)
    m11: float = field(init=False)
    m22: float = field(init=False)
    shift: tuple = field(init=False)

    def __post_init__(self):
        p = np.array(self.projection, dtype=float).reshape(4, 4)
        v = np.array(self.view_matrix, dtype=float).reshape(4, 4)
        if not (np.isfinite(p).all() and np.isfinite(v).all()):
            raise ValueError("view matrices must be finite")
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"screen size must be positive, got {self.width} x {self.height}")
        persp = bool(abs(p[3, 3]) < 1e-12 and abs(p[3, 2] + 1.0) < 1e-9)
        if persp:  # p22 = −(f+n)/(f−n), p23 = −2fn/(f−n)
            # p22 + 1 = −2n/(f−n): 0 once f/n passes about 1e16 (p22 rounds to −1), a far plane at
            # infinity as far as float64 can tell (a camera's 0.001 to 1e14 clip range)
            near = p[2, 3] / (p[2, 2] - 1.0)
            far = p[2, 3] / (p[2, 2] + 1.0) if p[2, 2] + 1.0 != 0.0 else np.inf
            shift = (p[0, 2], p[1, 2])
        else:  # p22 = −2/(f−n), p23 = −(f+n)/(f−n)
            near, far = (p[2, 3] + 1.0) / p[2, 2], (p[2, 3] - 1.0) / p[2, 2]
            shift = (p[0, 3], p[1, 3])
        if not (np.isfinite(near) and not np.isnan(far) and far > near and (near > 0 or not persp)
                and p[0, 0] != 0 and p[1, 1] != 0):
            raise ValueError("the projection is not a frustum (near and far planes, or a zero scale)")
        for name, value in (("projection", p), ("view_matrix", v), ("is_perspective", persp),
                            ("near", float(near)), ("far", float(far)), ("m11", float(p[0, 0])),
                            ("m22", float(p[1, 1])), ("shift", (float(shift[0]), float(shift[1])))):
            object.__setattr__(self, name, value)


def normalized_device_xy(x_s, y_s, w, h):
    """The viewport matrix inverted for x and y: screen (x_s, y_s), y down, -> NDC (x, y) in [−1, 1].

    The slide's viewport maps NDC to "(w/2 (x+1), −h/2 (y−1))", so x = 2x_s/w − 1 and
    y = −(2y_s/h − 1) = 1 − 2y_s/h.  (The slide prints "2Y_s/w 1" for y: w where h belongs and
    the minus sign lost.  This is the corrected form.)
    """
    # as 4 (x_s/2w − 1/4): the same numbers (scaling by 4 is exact), and no overflow for any
    # finite x_s (2 x_s overflows past 9e307)
    return (4.0 * (np.asarray(x_s, dtype=float) / (2.0 * w) - 0.25),
            4.0 * (0.25 - np.asarray(y_s, dtype=float) / (2.0 * h)))


def camera_ray(x_s, y_s, view):
    """Step 1 — "the camera-space ray's start point (x_c, y_c, n) ... on the near plane" and its
    direction, for the screen point (x_s, y_s).

    Perspective: x_c = n/m11 (2x_s/w − 1), y_c = n/m22 (1 − 2y_s/h)  (the corrected y_c), the start
    point on the near plane and the direction "obtained by connecting the origin and the start
    point", divided by n: (1/m11 (2x_s/w − 1), 1/m22 (1 − 2y_s/h), 1).
    Orthographic: x_ndc = m11 x_c + shift, so x_c = (2x_s/w − 1 − shift)/m11, and every ray has
    the direction of the view axis.

    In Blender's camera frame the near plane is z = −n and the direction's z is −1 (the lecture's
    z = +n and +1: see ``conventions``).  A lens shift / camera-view offset adds the projection's
    off-centre term to the NDC coordinate before the division.  Returns (start, direction), each
    (..., 3); the direction is not normalised (z = −1), as on the slide.
    """
    x_ndc, y_ndc = normalized_device_xy(x_s, y_s, view.width, view.height)
    x_ndc, y_ndc = np.broadcast_arrays(x_ndc, y_ndc)
    n = view.near
    sx, sy = view.shift
    if view.is_perspective:
        dx = (x_ndc + sx) / view.m11
        dy = (y_ndc + sy) / view.m22
        direction = np.stack([dx, dy, -np.ones_like(dx)], axis=-1)
        start = direction * n
    else:
        xc = (x_ndc - sx) / view.m11
        yc = (y_ndc - sy) / view.m22
        start = np.stack([xc, yc, np.full_like(xc, -n)], axis=-1)
        direction = np.broadcast_to(np.array([0.0, 0.0, -1.0]), start.shape).copy()
    return start, direction


def inverse_view(view_matrix):
    """M_view⁻¹ = R⁻¹T⁻¹ for a view transform M_view = TR (translate by −EYE, then rotate).

    "The inverse of a rotation is simply its transpose", and T⁻¹ translates by +EYE, so no general
    matrix inverse is needed.  Blender's view matrix is [R | −R·EYE] for column vectors: the rows
    of R are the camera's axes u, v, n in world space, EYE = −Rᵀ(−R·EYE).
    """
    m = np.asarray(view_matrix, dtype=float)
    r = m[:3, :3]
    eye = -r.T @ m[:3, 3]
    inv = np.eye(4)
    inv[:3, :3] = r.T
    inv[:3, 3] = eye
    return inv


def world_ray(start_c, direction_c, view):
    """Step 2 — camera space -> world space by M_view⁻¹ (a point takes the translation, a direction
    does not).  Returns (origin, direction) in world space, each (..., 3)."""
    inv = inverse_view(view.view_matrix)
    return transform_points(inv, start_c), transform_vectors(inv, direction_c)


def screen_ray(x_s, y_s, view):
    """Steps 1 and 2 together: the world-space picking ray through screen point (x_s, y_s)."""
    return world_ray(*camera_ray(x_s, y_s, view), view)


def screen_ray_grid(x_s, y_s, view):
    """``screen_ray`` through every point of a grid: columns ``x_s`` (W,) by rows ``y_s`` (H,),
    row after row (the point of row i and column j at i W + j): (origins, directions), each
    (H W, 3), the same numbers to the bit (``screen_ray_grid_columns``, stacked)."""
    origins, directions = screen_ray_grid_columns(x_s, y_s, view)
    return np.stack(origins, axis=-1), np.stack(directions, axis=-1)


def screen_ray_grid_columns(x_s, y_s, view):
    """``screen_ray_grid`` as coordinate columns: ((x, y, z) of the origins, of the directions),
    each (H W,), row after row.

    Step 1 (``camera_ray``) gives a camera-space x that depends on the column alone and a y that
    depends on the row alone, so it runs once per column and once per row; step 2's products
    with M_view⁻¹'s columns too, and only its sums, in ``transform_points``' order, are made per
    point: a pick map's tile of 128 × 128 rays took a third of the work."""
    x_s, y_s = np.asarray(x_s, dtype=float).reshape(-1), np.asarray(y_s, dtype=float).reshape(-1)
    column_start, column_direction = camera_ray(x_s, 0.0, view)  # (W, 3): x of each column
    row_start, row_direction = camera_ray(0.0, y_s, view)        # (H, 3): y of each row
    inv = inverse_view(view.view_matrix)
    shape = (len(y_s), len(x_s))

    def world(column, row, i, translate):  # c0 m[i, 0] + c1 m[i, 1] + c2 m[i, 2] (+ m[i, 3]), c2 one number
        part = (column[:, 0] * inv[i, 0])[None, :] + (row[:, 1] * inv[i, 1])[:, None] + row[:1, 2] * inv[i, 2]
        if translate:
            part = part + inv[i, 3]
        return np.broadcast_to(part, shape).reshape(-1)

    return (tuple(world(column_start, row_start, i, True) for i in range(3)),
            tuple(world(column_direction, row_direction, i, False) for i in range(3)))


def det3(m):
    """The determinant of 3 × 3 matrices (..., 3, 3), by cofactors along the first row (written
    out: numpy's LU for a stack of 100,000 3 × 3 matrices is far slower)."""
    return (m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
            - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
            + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0]))


INVERTIBLE_EPS = 1e-12  # |det| of the 3 × 3 part with each column scaled to a largest entry of 1


def invertible_many(matrices):
    """Which world matrices (N, 4, 4) can be inverted: finite, every axis (column of the 3 × 3
    part) non-zero, and the axes far from a plane: the determinant of the axes, each scaled to a
    largest entry of 1, above INVERTIBLE_EPS.  A zero scale cannot be inverted (such an object
    cannot be hit); a long or thin one can, whatever its axes' lengths (1e6 by 1 by 1, 1e-20 by 1
    by 1e20: the scaling is exact in binary, and divides each axis by its own size)."""
    return invertible_entries(entries(matrices))


def invertible_entries(e):
    """``invertible_many`` for matrices given entry by entry (``entries``: e[4 i + j] holds every
    matrix's (i, j))."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        finite = np.isfinite(e[0])
        for k in range(1, 16):
            finite &= np.isfinite(e[k])
        axes = []
        for j in range(3):  # column j: entries j, 4 + j, 8 + j; scaled by a power of two (exact)
            size = np.maximum(np.maximum(np.abs(e[j]), np.abs(e[4 + j])), np.abs(e[8 + j]))
            finite &= size >= np.finfo(float).tiny  # (a subnormal axis's inverse overflows)
            scale = np.exp2(-np.frexp(np.where(size > 0, size, 1.0))[1].astype(float))
            axes.append((e[j] * scale, e[4 + j] * scale, e[8 + j] * scale))
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = axes  # the columns (x, y, z of each)
        det = a0 * (b1 * c2 - c1 * b2) - b0 * (a1 * c2 - c1 * a2) + c0 * (a1 * b2 - b1 * a2)
        return finite & (np.abs(det) > INVERTIBLE_EPS)


def entries(matrices):
    """A stack of matrices (N, 4, 4) entry by entry: (16, N), row ``4 i + j`` holding every
    matrix's (i, j), contiguous (arithmetic over a stack's strided entries is slow)."""
    return np.ascontiguousarray(np.asarray(matrices, dtype=float).reshape(-1, 16).T)


def inverse_world(matrix_world):
    """M_world⁻¹ of an object (any invertible affine matrix: scale, shear and mirror included), or
    None when it cannot be inverted (``invertible_many``)."""
    m = np.asarray(matrix_world, dtype=float)
    if not invertible_many(m)[0]:
        return None
    lin = m[:3, :3]
    inv = np.eye(4)
    inv[:3, :3] = np.linalg.inv(lin)
    inv[:3, 3] = -inv[:3, :3] @ m[:3, 3]
    return inv


def inverse_world_many(matrices, invertible=None):
    """``inverse_world`` for a stack of world matrices (N, 4, 4) at once: (inverses, invertible).
    ``invertible``: ``invertible_many`` of them, if the caller knows it already (a PickScene's
    rows, which are the invertible ones)."""
    m = np.asarray(matrices, dtype=float).reshape(-1, 4, 4)
    lin = m[:, :3, :3]
    ok = invertible_many(m) if invertible is None else invertible
    inv = np.zeros_like(m)
    if ok.any():
        inv_lin = np.linalg.inv(lin[ok])
        inv[ok, :3, :3] = inv_lin
        inv[ok, :3, 3] = -np.einsum("nij,nj->ni", inv_lin, m[ok, :3, 3])
        inv[ok, 3, 3] = 1.0
    return inv, ok


def object_ray(origin_w, direction_w, inv_world):
    """Step 3 — world space -> one object's space by its M_world⁻¹.

    The direction is not renormalised, so the ray parameter t means the same point in both spaces:
    M_world (s + t d) = s_w + t d_w.  (Distances still differ under scale, which is why hits are
    compared by world distance.)
    """
    return transform_points(inv_world, origin_w), transform_vectors(inv_world, direction_w)


NEAR_RADII = 4.0  # a start within this many radii of an object's sphere centre is near it already


def start_near(s, d, centre, radius):
    """The ray s + t d written from another start: where it passes closest to ``centre`` (an
    object's bounding-sphere centre, of ``radius``), never backwards, unless it starts within
    NEAR_RADII radii of it.  Returns (t_shift, s + t_shift d), the new start computed in twice
    float64's precision (``vec3.two_product``, ``two_sum``): the same ray to within 1e-32 of its
    length scale, where plain float64 would move it sideways by 1e-16.

    Steps 4 and 5 are solved from there, for t' = t − t_shift (so t > 0 is t' > −t_shift): from a
    start 1 away, a mesh 1e-13 across is 13 of float64's 16 digits down, and its volume tests and
    Cramer's triple products lose them; from a start beside it they keep them all.  A start near
    the sphere already has the object's digits, and moving it along a ray through a huge object
    would lose the hit's: a mesh with a vertex 1e38 away, hit at t = 9, shifted by 1e38."""
    s = np.asarray(s, dtype=float)
    d = np.asarray(d, dtype=float)
    if s.shape == d.shape and s.size >= 3 * BY_COORDINATE:  # (many rays: coordinate by coordinate)
        t_shift, near = start_near_columns(tuple(s[..., k] for k in range(3)), tuple(d[..., k] for k in range(3)),
                                           centre, radius)
        return t_shift, np.stack(near, axis=-1)
    rel = s - centre
    t_shift = np.maximum(-dot3(rel, d) / dot3(d, d), 0.0)
    with np.errstate(over="ignore"):  # (a radius past 1e154: every start is near it)
        t_shift = np.where(dot3(rel, rel) <= (NEAR_RADII * radius) ** 2, 0.0, t_shift)
    p, p_err = two_product(t_shift[..., None], d)
    q, q_err = two_sum(s, p)
    return t_shift, q + (q_err + p_err)


def start_near_columns(s, d, centre, radius):
    """``start_near`` for rays given as coordinate columns (s = (x, y, z), d too; see
    ``BY_COORDINATE``): (t_shift, the new starts' columns), every number as ``start_near``
    computes it, in its order."""
    centre = np.asarray(centre, dtype=float)
    rel = [s[k] - centre[..., k] for k in range(3)]
    t_shift = np.maximum(-(rel[0] * d[0] + rel[1] * d[1] + rel[2] * d[2])
                         / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), 0.0)
    with np.errstate(over="ignore"):  # (a radius past 1e154: every start is near it)
        t_shift = np.where(rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] <= (NEAR_RADII * radius) ** 2,
                           0.0, t_shift)
    near = []
    for k in range(3):
        p, p_err = two_product(t_shift, d[k])
        q, q_err = two_sum(s[k], p)
        near.append(q + (q_err + p_err))
    return t_shift, tuple(near)


def start_near_one(s, d, centre, radius):
    """``start_near`` for one ray, on Python floats: s, d and centre 3-sequences, radius a number.
    The same numbers, operation for operation (numpy's elementwise arithmetic and Python's are
    both IEEE float64, rounded alike), without numpy's microsecond a call, which is most of a
    pick that tests a few rows.  Returns (t_shift, [x, y, z])."""
    s0, s1, s2 = s
    d0, d1, d2 = d
    r0, r1, r2 = s0 - centre[0], s1 - centre[1], s2 - centre[2]
    t_shift = maximum(ieee_div(-(r0 * d0 + r1 * d1 + r2 * d2), d0 * d0 + d1 * d1 + d2 * d2), 0.0)
    near = NEAR_RADII * radius
    if r0 * r0 + r1 * r1 + r2 * r2 <= near * near:
        t_shift = 0.0
    out = []
    for sk, dk in ((s0, d0), (s1, d1), (s2, d2)):
        p, p_err = two_product(t_shift, dk)
        q, q_err = two_sum(sk, p)
        out.append(q + (q_err + p_err))
    return t_shift, out


def ieee_div(x, y):
    """x / y on Python floats as IEEE (and numpy) divide: ±inf or NaN for a zero y, not an
    exception."""
    try:
        return x / y
    except ZeroDivisionError:
        if x != x or x == 0.0:
            return math.nan
        return math.copysign(math.inf, x) * math.copysign(1.0, y)


def maximum(x, y):
    """``np.maximum`` of two Python floats: a NaN in either is the answer."""
    if x != x or y != y:
        return math.nan
    return x if x >= y else y


def minimum(x, y):
    """``np.minimum`` of two Python floats: a NaN in either is the answer."""
    if x != x or y != y:
        return math.nan
    return x if x <= y else y


def object_ray_one(origin_w, direction_w, inv_world):
    """Step 3 for one ray, on Python floats (``inv_world`` as nested lists, 4 × 4): the numbers
    ``PickScene.object_rays`` gives, operation for operation.  Returns (s, d), two lists."""
    o0, o1, o2 = origin_w
    v0, v1, v2 = direction_w
    s, d = [], []
    for row in inv_world[:3]:
        m0, m1, m2, tr = row
        s.append(o0 * m0 + o1 * m1 + o2 * m2 + tr)
        d.append(v0 * m0 + v1 * m1 + v2 * m2)
    return s, d


def transform_point_one(m, p):
    """``transform_points`` for one point, on Python floats: the same numbers, as a list."""
    p0, p1, p2 = np.asarray(p, dtype=float).tolist()
    return [p0 * r0 + p1 * r1 + p2 * r2 + r3 for r0, r1, r2, r3 in np.asarray(m, dtype=float)[:3].tolist()]


#: vectors from which ``transform_vectors`` works coordinate by coordinate: numpy is slow on a
#: (n, 3) array against a (3,) one, each of its inner loops three numbers long (16,384 rays:
#: 0.67 ms against 0.11), and quick on few, where one call beats three
BY_COORDINATE = 1024


def transform_vectors(m, v):
    """M's 3 × 3 part times vectors v (..., 3), written out element by element: the same rounding
    for one ray and for a whole image of them (a matrix product may not round alike)."""
    return _transform(np.asarray(v, dtype=float), np.asarray(m, dtype=float), False)


def transform_points(m, p):
    """M times points p (..., 3): ``transform_vectors`` plus M's translation."""
    return _transform(np.asarray(p, dtype=float), np.asarray(m, dtype=float), True)


def _transform(v, m, translate):
    """Row i of the answer: v_x m[i, 0] + v_y m[i, 1] + v_z m[i, 2] (+ m[i, 3]), summed in that
    order, whole (3,)-rows at once or one coordinate at a time: the same numbers."""
    lin = m[:3, :3]
    if v.size < 3 * BY_COORDINATE:
        out = v[..., 0:1] * lin[:, 0] + v[..., 1:2] * lin[:, 1] + v[..., 2:3] * lin[:, 2]
        return out + m[:3, 3] if translate else out
    out = np.empty(v.shape)
    for i, row in enumerate(transform_columns(m, (v[..., 0], v[..., 1], v[..., 2]), translate)):
        out[..., i] = row
    return out


def transform_columns(m, columns, translate=True):
    """``transform_points`` (``translate``) or ``transform_vectors`` on points given as their
    coordinate columns (x, y, z): the answer's columns, the same numbers."""
    x, y, z = columns
    m = np.asarray(m, dtype=float)
    if translate:
        return tuple(x * m[i, 0] + y * m[i, 1] + z * m[i, 2] + m[i, 3] for i in range(3))
    return tuple(x * m[i, 0] + y * m[i, 1] + z * m[i, 2] for i in range(3))


def project_to_screen(points_w, view):
    """The pipeline run forwards, for drawing and for the arcball's centre: world points ->
    screen (x_s, y_s), y down, by M_view, the projection and the viewport matrix.  Points behind
    a perspective camera (w ≤ 0) come out as NaN."""
    p = np.atleast_2d(np.asarray(points_w, dtype=float))
    clip = np.c_[p, np.ones(len(p))] @ (view.projection @ view.view_matrix).T
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(clip[:, 3] > 0, clip[:, 3], np.nan)
        ndc = clip[:, :2] / w[:, None]
    xy = np.c_[(ndc[:, 0] + 1.0) * view.width / 2.0, (1.0 - ndc[:, 1]) * view.height / 2.0]
    return xy.reshape(np.shape(points_w)[:-1] + (2,))
