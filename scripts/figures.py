# SPDX-License-Identifier: GPL-3.0-or-later
"""The demo's figures, PNG, made headlessly in Blender (any build whose Workbench engine renders:
Blender as a Python module, or a blender binary with a display or EGL).

Each figure is two Workbench renders composited: the scene (studio lighting, object colours)
through some camera, and a 2D drawing over it: a second scene of flat-coloured meshes and texts
under an orthographic camera whose units are the figure's pixels (``Canvas``).  Points of the
scene get onto the drawing by the lecture's pipeline run forwards (``rays.project_to_screen``), so
what is drawn is exactly where the numbers say.

- ``click.png``: the picking camera's image, the clicked pixel (x_s, y_s) and the screen's axes.
- ``pick.png``: the scene from the side: the picking camera, its near plane and the start point
  on it, the ray to the hit and beyond, every object's bounding sphere and box as the ray tests
  them (in each object's space, so they are ellipsoids and slanted boxes in the world), passed
  ones in green; an inset with the hit triangle split at p into the three triangles whose areas
  are the barycentric weights.
- ``arcball.png``: the camera's image after the drag over the one before it, the lecture's ball
  (the unit circle of the 2 × 2 square), the drag's points, the arc on the ball, v_0 and v_n, and
  the rotation axis through the teapot.

Everything takes the numbers from the reports (``addon.lab``) the demo prints.
"""

import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SIZE = (1600, 900)        # every figure, pixels (16:9, a slide)

# sRGB colours
INK = (0.12, 0.12, 0.15)
GREY = (0.45, 0.46, 0.50)
PAPER = (1.0, 1.0, 1.0)
RAY = (0.86, 0.10, 0.12)
PASS = (0.05, 0.62, 0.25)
FAIL = (0.50, 0.52, 0.58)
NEAR = (0.16, 0.45, 0.95)
HIT = (1.0, 0.78, 0.0)
U_COL, V_COL, W_COL = (0.93, 0.36, 0.33), (0.36, 0.74, 0.38), (0.33, 0.50, 0.93)
BALL = (0.20, 0.22, 0.30)
ARC = (0.0, 0.62, 0.90)
AXIS = (0.80, 0.10, 0.62)

PROBE = ("import bpy; s = bpy.context.scene; s.render.engine = 'BLENDER_WORKBENCH'; "
         "s.render.resolution_x = s.render.resolution_y = 4; bpy.ops.render.render()")


def can_render(bpy):
    """Whether Workbench renders here, found out in a child process (where it cannot, Blender may
    abort rather than raise: a blender binary in the background with no display and no EGL)."""
    if getattr(bpy.app, "is_module", False) or not bpy.app.binary_path:
        cmd = [sys.executable, "-c", PROBE]
    else:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python-expr", PROBE]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"cannot run {cmd[0]}: {exc}"
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or p.stdout.strip().splitlines() or ["?"])[-1]
        return False, f"Workbench cannot render here (exit {p.returncode}: {last})"
    return True, ""


def _light(c, k=0.45):
    """A colour mixed with white (opaque fills that read like tints)."""
    return tuple(x + (1.0 - x) * k for x in c)


def srgb_to_linear(c):
    return tuple(x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4 for x in c)


# --- images ------------------------------------------------------------------------------------

def read_png(bpy, path):
    """A PNG as float RGBA (H, W, 4), row 0 at the top, values as stored (no colour transform)."""
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        img.colorspace_settings.name = "Non-Color"
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, 4)[::-1].copy()


def write_png(bpy, path, rgba):
    """Float RGBA (H, W, 4), row 0 at the top, to an 8-bit PNG, values as given."""
    h, w = rgba.shape[:2]
    img = bpy.data.images.new("pickball-figure", w, h, alpha=True)
    try:
        img.colorspace_settings.name = "Non-Color"
        img.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel())
        img.filepath_raw = str(path)
        img.file_format = "PNG"
        img.save()
    finally:
        bpy.data.images.remove(img)


def over(top, bottom):
    """``top`` (straight alpha) over an opaque ``bottom``."""
    a = top[..., 3:4]
    out = bottom.copy()
    out[..., :3] = top[..., :3] * a + bottom[..., :3] * (1.0 - a)
    out[..., 3] = 1.0
    return out


def workbench_render(bpy, scene, size, path, *, light, transparent, outline, specular):
    """Render ``scene`` with Workbench in object colours, no colour transform, to PNG ``path``."""
    r, shading = scene.render, scene.display.shading
    r.engine = "BLENDER_WORKBENCH"
    r.resolution_x, r.resolution_y = size
    r.resolution_percentage = 100
    r.film_transparent = transparent
    r.dither_intensity = 0.0
    r.image_settings.file_format = "PNG"
    r.image_settings.color_mode = "RGBA"
    r.filepath = str(path)
    scene.display.render_aa = "16"
    shading.light = light
    shading.color_type = "OBJECT"
    shading.show_object_outline = outline
    if outline:
        shading.object_outline_color = srgb_to_linear((0.15, 0.15, 0.18))
    shading.show_specular_highlight = specular
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    bpy.ops.render.render(write_still=True, scene=scene.name)


def render_scene(bpy, scene, camera, size, path, outline=True):
    """The scene through ``camera`` by Workbench (studio light, object colours), to ``path``."""
    saved_camera = scene.camera
    scene.camera = camera
    try:
        workbench_render(bpy, scene, size, path, light="STUDIO", transparent=False, outline=outline, specular=True)
    finally:
        scene.camera = saved_camera


# --- the 2D drawing ----------------------------------------------------------------------------

class Canvas:
    """A drawing in a figure's pixels (x right, y down, origin top-left), rendered by Workbench:
    an orthographic camera over flat-coloured meshes and texts in a scene of its own.  Later
    shapes lie over earlier ones."""

    def __init__(self, bpy, size=SIZE):
        self.bpy = bpy
        self.w, self.h = size
        self.scene = bpy.data.scenes.new("PickballFigure")
        self.objects, self.data = [], []
        cam_data = bpy.data.cameras.new("PickballFigureCamera")
        cam_data.type = "ORTHO"
        cam_data.ortho_scale = max(self.w, self.h)
        cam_data.clip_start, cam_data.clip_end = 0.1, 1000.0
        self.data.append(cam_data)
        cam = bpy.data.objects.new("PickballFigureCamera", cam_data)
        cam.location = (self.w / 2.0, self.h / 2.0, 500.0)
        self.scene.collection.objects.link(cam)
        self.objects.append(cam)
        self.scene.camera = cam
        self.layer = 0.0

    def _link(self, data, color, alpha=1.0):
        self.layer += 0.05
        obj = self.bpy.data.objects.new("pickball-figure", data)
        obj.color = (*srgb_to_linear(color), alpha)
        obj.location.z = self.layer
        self.scene.collection.objects.link(obj)
        self.objects.append(obj)
        self.data.append(data)
        return obj

    def _xy(self, p):
        return (float(p[0]), float(self.h - p[1]), 0.0)

    def mesh(self, verts, faces, color, alpha=1.0):
        if not faces:
            return None
        me = self.bpy.data.meshes.new("pickball-figure")
        me.from_pydata([self._xy(v) for v in verts], [], faces)
        return self._link(me, color, alpha)

    def polygon(self, pts, color, alpha=1.0):
        pts = [p for p in np.asarray(pts, dtype=float) if np.isfinite(p).all()]
        return self.mesh(pts, [list(range(len(pts)))] if len(pts) >= 3 else [], color, alpha)

    def disc(self, centre, radius, color, alpha=1.0, segments=40):
        t = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
        return self.polygon(np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)], color, alpha)

    def line(self, pts, width, color, alpha=1.0, dash=None, closed=False, joins=True):
        """A polyline ``width`` pixels wide (round joins), solid or dashed (dash = (on, off))."""
        pts = np.asarray(pts, dtype=float)
        if closed and len(pts) > 2:
            pts = np.vstack([pts, pts[:1]])
        pieces = [pts] if dash is None else self._dashes(pts, *dash)
        verts, faces = [], []
        r = width / 2.0
        for piece in pieces:
            for a, b in zip(piece[:-1], piece[1:]):
                d = b - a
                n = float(np.hypot(*d))
                if not (np.isfinite(n) and n > 1e-9):
                    continue
                off = np.array([-d[1], d[0]]) / n * r
                k = len(verts)
                verts += [a + off, b + off, b - off, a - off]
                faces.append([k, k + 1, k + 2, k + 3])
            if joins and width > 2.0:
                for p in (piece if dash is None else piece[[0, -1]]):
                    if not np.isfinite(p).all():
                        continue
                    t = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
                    k = len(verts)
                    verts += list(np.c_[p[0] + r * np.cos(t), p[1] + r * np.sin(t)])
                    faces.append(list(range(k, k + 16)))
        return self.mesh(verts, faces, color, alpha)

    @staticmethod
    def _dashes(pts, on, off):
        seg = np.hypot(*np.diff(pts, axis=0).T)
        ok = np.isfinite(seg)
        cum = np.r_[0.0, np.cumsum(np.where(ok, seg, 0.0))]
        total, out, s = cum[-1], [], 0.0
        while s < total:
            e = min(s + on, total)
            ts = np.r_[s, cum[(cum > s) & (cum < e)], e]
            out.append(np.array([np.interp(t, cum, pts[:, 0]) for t in ts]).reshape(-1, 1).repeat(2, 1))
            out[-1][:, 1] = [np.interp(t, cum, pts[:, 1]) for t in ts]
            s = e + off
        return out

    def arrow(self, a, b, width, color, head=None, alpha=1.0):
        """A line from a to b with a filled head at b."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        head = head or width * 4.5
        d = b - a
        n = float(np.hypot(*d))
        if n < 1e-9:
            return
        u = d / n
        base = b - u * head
        self.line([a, base + u * 0.5], width, color, alpha)
        side = np.array([-u[1], u[0]]) * head * 0.45
        self.polygon([b, base + side, base - side], color, alpha)

    def text(self, body, x, y, size, color=INK, align="LEFT", valign="BASELINE", box=None, box_alpha=1.0,
             pad=None, border=None):
        """Text at (x, y) (pixels, y down); align LEFT/CENTER/RIGHT, valign TOP/CENTER/BASELINE/
        BOTTOM.  ``box``: a colour for a panel behind it.  Returns the panel's (x0, y0, x1, y1)."""
        bpy = self.bpy
        cu = bpy.data.curves.new("pickball-figure-text", "FONT")
        cu.body = body
        cu.size = size
        cu.space_line = 1.15
        cu.align_x = align
        cu.align_y = {"TOP": "TOP", "CENTER": "CENTER", "BASELINE": "TOP_BASELINE",
                      "BOTTOM": "BOTTOM"}[valign]
        obj = self._link(cu, color)
        obj.location.x, obj.location.y = x, self.h - y
        self.layer += 0.05
        obj.location.z = self.layer + 0.05  # over its panel
        self.scene.view_layers[0].update()
        corners = np.array([list(c) for c in obj.bound_box])[:, :2]
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        pad = size * 0.35 if pad is None else pad
        x0, x1 = x + lo[0] - pad, x + hi[0] + pad
        y0, y1 = y - hi[1] - pad, y - lo[1] + pad
        if box is not None:
            z = obj.location.z
            panel = self.polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], box, box_alpha)
            panel.location.z = z - 0.04
            if border is not None:
                edge = self.line([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], 2.0, border, closed=True)
                edge.location.z = z - 0.02
        return x0, y0, x1, y1

    def render(self, path):
        workbench_render(self.bpy, self.scene, (self.w, self.h), path, light="FLAT", transparent=True,
                         outline=False, specular=False)

    def free(self):
        bpy = self.bpy
        for obj in self.objects:
            bpy.data.objects.remove(obj)
        for data in self.data:
            kind = data.__class__.__name__
            if kind == "Mesh":
                bpy.data.meshes.remove(data)
            elif kind in ("TextCurve", "Curve"):
                bpy.data.curves.remove(data)
            elif kind == "Camera":
                bpy.data.cameras.remove(data)
        bpy.data.scenes.remove(self.scene)


def compose(bpy, background_png, canvas, out_path, ghost_png=None, ghost=0.0):
    """The canvas rendered over the background render (and, if given, a ghost of another render
    mixed in at ``ghost``), written to ``out_path``."""
    with tempfile.TemporaryDirectory(prefix="pickball-fig-") as tmp:
        overlay = Path(tmp) / "overlay.png"
        canvas.render(overlay)
        top = read_png(bpy, overlay)
    bottom = read_png(bpy, background_png)
    if ghost_png is not None and ghost > 0.0:
        g = read_png(bpy, ghost_png)
        bottom[..., :3] = bottom[..., :3] * (1.0 - ghost) + g[..., :3] * ghost
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_png(bpy, out_path, over(top, bottom))
    return out_path


# --- numbers for the figures --------------------------------------------------------------------

def fmt(x, digits=3):
    return f"{x:.{digits}f}".replace("-", "−")


def vec(v, digits=3):
    return "(" + ", ".join(fmt(x, digits) for x in v) + ")"


def apply(m, p):
    m = np.asarray(m, dtype=float)
    p = np.asarray(p, dtype=float)
    return p @ m[:3, :3].T + m[:3, 3]


def sphere_outline(matrix_world, centre, radius, eye_w, samples=160):
    """The outline of an object's bounding sphere (object space) seen from ``eye_w``: the circle
    where the view rays touch it, in object space, taken to the world (an affine map keeps
    tangency, so it is the outline of the ellipsoid the sphere becomes)."""
    m = np.asarray(matrix_world, dtype=float)
    eye = np.linalg.solve(m[:3, :3], np.asarray(eye_w, dtype=float) - m[:3, 3])
    c = np.asarray(centre, dtype=float)
    to_eye = eye - c
    dist = float(np.linalg.norm(to_eye))
    if dist <= radius:
        return None
    n = to_eye / dist
    middle = c + n * radius * radius / dist
    rho = radius * math.sqrt(dist * dist - radius * radius) / dist
    e1 = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    t = np.linspace(0.0, 2.0 * math.pi, samples)
    pts = middle + rho * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
    return apply(m, pts)


BOX_EDGES = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]


def box_edges(matrix_world, lo, hi, eye_w):
    """The 12 edges of an object's AABB (object space) in the world, each with whether the
    viewer at ``eye_w`` sees it (an edge is hidden when both faces it joins face away)."""
    m = np.asarray(matrix_world, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    eye = np.linalg.solve(m[:3, :3], np.asarray(eye_w, dtype=float) - m[:3, 3])
    corners = np.array([[(hi if (k >> a) & 1 else lo)[a] for a in range(3)] for k in range(8)])
    front = {(a, s): (eye[a] > hi[a] if s else eye[a] < lo[a]) for a in range(3) for s in (0, 1)}
    out = []
    for i, j in BOX_EDGES:
        axis = int(np.flatnonzero(corners[i] != corners[j])[0])
        faces = [(a, (i >> a) & 1) for a in range(3) if a != axis]
        out.append((apply(m, corners[i]), apply(m, corners[j]), any(front[f] for f in faces)))
    return out


def near_plane(view, rays):
    """The picking camera's near-plane rectangle in the world (its four corners)."""
    w, h = view.width, view.height
    start, _ = rays.camera_ray(np.array([0.0, w, w, 0.0]), np.array([0.0, 0.0, h, h]), view)
    return rays.transform_points(rays.inverse_view(view.view_matrix), start)


# --- the figures ---------------------------------------------------------------------------------

_renders = {}

#: For each figure, what a program needs to find things in it: the size, the scale from the
#: picking camera's image, the side camera's matrices (``scripts/demo.py`` puts it in demo.json).
LAYOUT = {}


def before_drag(bpy, scene, camera, view, pick, folder):
    """click.png and pick.png, from the scene as it is before the drag."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="pickball-renders-"))
    _renders["tmp"] = tmp
    before = tmp / "camera-before.png"
    render_scene(bpy, scene, camera, SIZE, before)
    _renders["before"] = before
    return {"click": click_figure(bpy, view, pick, before, folder / "click.png"),
            "pick": pick_figure(bpy, scene, view, pick, tmp, folder / "pick.png")}


def after_drag(bpy, scene, camera, view, pick, turned, drag, folder):
    """arcball.png, from the scene after the drag (with the one before as a ghost)."""
    folder = Path(folder)
    tmp = _renders.get("tmp") or Path(tempfile.mkdtemp(prefix="pickball-renders-"))
    after = tmp / "camera-after.png"
    render_scene(bpy, scene, camera, SIZE, after)
    try:
        return {"arcball": arcball_figure(bpy, view, turned, drag, after, _renders.get("before"),
                                          folder / "arcball.png")}
    finally:
        import shutil
        shutil.rmtree(tmp, ignore_errors=True)
        _renders.clear()


def click_figure(bpy, view, pick, background, out):
    """The camera's image with the clicked pixel and the screen's axes (origin top-left, y down)."""
    s = SIZE[0] / view.width
    LAYOUT["click"] = {"size": list(SIZE), "scale": s}
    sc, cam = pick["screen"], pick["camera"]
    x, y = sc["x_s"] * s, sc["y_s"] * s
    c = Canvas(bpy)
    try:
        # the screen's axes from the top-left corner
        c.arrow((6, 6), (250, 6), 6, INK)
        c.arrow((6, 6), (6, 250), 6, INK)
        c.text("x_s", 262, 8, 30, valign="CENTER")
        c.text("y_s", 22, 262, 30, valign="CENTER")
        c.text("(0, 0)", 26, 40, 24, color=GREY, valign="CENTER")
        # guides and the cross at the pixel
        c.line([(6, y), (x - 30, y)], 2, INK, dash=(10, 8))
        c.line([(x, 6), (x, y - 30)], 2, INK, dash=(10, 8))
        c.line([(x - 26, y), (x + 26, y)], 4, RAY)
        c.line([(x, y - 26), (x, y + 26)], 4, RAY)
        c.disc((x, y), 6, RAY)
        label = (f"(x_s, y_s) = ({fmt(sc['x_s'], 1)}, {fmt(sc['y_s'], 1)})\n"
                 f"in a screen of w × h = {sc['w']:.0f} × {sc['h']:.0f} pixels")
        c.text(label, x + 40, y + 60, 30, box=PAPER, border=GREY)
        ndc = cam["ndc"]
        steps = ("The click: step 1 of the lecture\n"
                 f"NDC: (2x_s/w − 1, 1 − 2y_s/h) = ({fmt(ndc[0], 4)}, {fmt(ndc[1], 4)})\n"
                 f"start on the near plane (x_c, y_c, n) = ({fmt(cam['start'][0], 4)}, "
                 f"{fmt(cam['start'][1], 4)}, {fmt(-cam['start'][2], 2)})")
        c.text(steps, SIZE[0] - 40, 60, 30, align="RIGHT", box=PAPER, border=GREY)
        return compose(bpy, background, c, out)
    finally:
        c.free()


def pick_figure(bpy, scene, view, pick, tmp, out):
    """The scene from the side: camera, near plane, ray, bounding volumes, hit; the triangle inset."""
    from mathutils import Vector
    from pickball.addon import rays
    from pickball.addon.blender import views


    eye = np.asarray(pick["view"]["eye"], dtype=float)
    hit = pick["hit"]
    tri = pick["triangle"]
    hit_w = np.asarray(hit["location"], dtype=float)
    origin = np.asarray(pick["world_ray"]["origin"], dtype=float)
    direction = np.asarray(pick["world_ray"]["direction"], dtype=float)

    # A camera to the side, looking at the middle of the ray, far enough to see it all.
    cam_data = bpy.data.cameras.new("PickballSide")
    cam_data.lens = 35.0
    side = bpy.data.objects.new("PickballSide", cam_data)
    scene.collection.objects.link(side)
    middle = (eye + hit_w) / 2.0 + np.array([0.6, 0.0, -0.4])
    side.location = Vector(middle + np.array([10.5, 0.8, 3.6]))
    side.rotation_euler = (Vector(middle) - side.location).to_track_quat("-Z", "Y").to_euler()
    bpy.context.view_layer.update()
    try:
        background = Path(tmp) / "side.png"
        render_scene(bpy, scene, side, SIZE, background)
        fig = views.view_from_camera(scene, side, *SIZE)
        fig_eye = np.array(side.matrix_world.translation)
        LAYOUT["pick"] = {"size": list(SIZE), "projection": np.asarray(fig.projection).tolist(),
                          "view_matrix": np.asarray(fig.view_matrix).tolist()}
    finally:
        bpy.data.objects.remove(side)
        bpy.data.cameras.remove(cam_data)

    def px(points):
        return rays.project_to_screen(np.asarray(points, dtype=float), fig)

    c = Canvas(bpy)
    try:
        # bounding volumes, failed ones first (under), passed ones over them
        labels = []
        for obj in sorted(pick["objects"], key=lambda o: o["passed"]):
            m = obj["matrix_world"]
            sp, bx = obj["sphere"], obj["box"]
            col = PASS if sp["passed"] else FAIL
            outline = sphere_outline(m, sp["centre"], sp["radius"], fig_eye)
            if outline is not None:
                c.line(px(outline), 4 if sp["passed"] else 3, col)
            col = PASS if bx["passed"] else FAIL
            for a, b, seen in box_edges(m, bx["min"], bx["max"], fig_eye):
                c.line(px([a, b]), 3 if bx["passed"] else 2.5, col, dash=None if seen else (10, 9))
            labels.append((obj, outline))
        # the picking camera: eye, frustum to the near plane, the near plane
        corners = near_plane(view, rays)
        e2 = px([eye])[0]
        cp = px(corners)
        c.polygon(cp, NEAR, alpha=0.35)
        c.line(cp, 3, NEAR, closed=True)
        for q in cp:
            c.line([e2, q], 2.5, INK)
        # the ray: eye -> start (the direction), start -> hit, hit -> beyond
        start2, hit2 = px([origin, hit_w])
        far_t = max((o["box"]["exit"] or 0.0) for o in pick["objects"]) if pick["objects"] else hit["t"]
        beyond = origin + direction * max(far_t + 0.6 * np.linalg.norm(direction), hit["t"] * 1.25)
        c.line([e2, start2], 3, RAY, dash=(9, 7))
        c.line([start2, hit2], 6, RAY)
        c.line([hit2, px([beyond])[0]], 3.5, RAY, dash=(14, 10))
        c.disc(e2, 8, INK)
        c.disc(start2, 7, NEAR)
        c.disc(hit2, 10, INK)
        c.disc(hit2, 7, HIT)

        # labels in the scene
        c.text("EYE (the camera)", e2[0], e2[1] - 30, 28, align="CENTER", box=PAPER)
        box = c.text(f"near plane z = n = {fmt(view.near, 1)}:\nthe ray starts at\n(x_c, y_c, n)", 40, 290, 26,
                     box=PAPER)
        c.line([(box[2], (box[1] + box[3]) / 2), start2], 2, NEAR, dash=(8, 6))
        c.text(f"hit: {hit['object']}, t = {fmt(hit['t'])}", hit2[0] + 26, hit2[1] - 30, 28,
               box=PAPER, border=HIT)
        for obj, outline in labels:
            if outline is None:
                continue
            o2 = px(outline)
            if obj["passed"]:
                end = o2[np.nanargmin(o2[:, 1])]
                c.text(f"{obj['label']}: passed", end[0], end[1] - 16, 28, align="CENTER", color=PASS,
                       box=PAPER)
            else:
                end = o2[np.nanargmax(o2[:, 1])]
                failed = " and ".join(name for name in ("sphere", "box") if not obj[name]["passed"])
                c.text(f"{obj['label']}: culled ({failed} test failed)", end[0], end[1] + 62, 28,
                       align="CENTER", color=GREY, box=PAPER)

        # the legend: what each test said
        rows = [f"Picking at (x_s, y_s) = ({fmt(pick['screen']['x_s'], 1)}, {fmt(pick['screen']['y_s'], 1)}): "
                "the ray s + t·d"]
        for obj in pick["objects"]:
            sp, bx = obj["sphere"], obj["box"]
            sph = f"sphere {'pass' if sp['passed'] else 'fail'}" + (
                f" (t = {fmt(sp['t'])})" if sp["passed"] else f" (b² − 4ac = {fmt(sp['discriminant'])})"
                if sp["discriminant"] < 0 else " (behind)")
            box = f"box {'pass' if bx['passed'] else 'fail'}" + (f" (t = {fmt(bx['t'])})" if bx["passed"] else
                                                                   " (slabs do not overlap)")
            tri_txt = ""
            if obj["hit"]:
                tri_txt = f", triangle hit at t = {fmt(obj['hit']['t'])}"
            elif obj["passed"]:
                tri_txt = ", no triangle hit"
            rows.append(f"{obj['label']}: {sph}, {box}{tri_txt}")
        c.text("\n".join(rows), 36, 56, 27, box=PAPER, border=GREY)
        key_x, key_y = SIZE[0] - 430, SIZE[1] - 200
        for k, (col, name) in enumerate(((PASS, "passed volume"), (FAIL, "culled volume"),
                                         (RAY, "the picking ray"), (NEAR, "near plane"))):
            xk, yk = key_x + 210 * (k % 2), key_y + 40 * (k // 2)
            c.line([(xk, yk), (xk + 46, yk)], 5, col)
            c.text(name, xk + 56, yk, 24, valign="CENTER", box=PAPER, pad=4)
        c.text("dashed: hidden box edges;\nthe ray beyond the hit", key_x, key_y + 100, 24, color=GREY,
               box=PAPER, pad=4)

        if tri is not None:
            _triangle_inset(c, view, tri, hit2)
        return compose(bpy, background, c, out)
    finally:
        c.free()


def _triangle_inset(c, view, tri, hit2):
    """The hit triangle, enlarged, as the picking camera sees it (orthographically along its view
    axis: an affine map, so areas keep their ratios): split at p into (p, b, c), (p, c, a),
    (p, a, b), whose areas over the whole are u, v, w."""
    r = np.asarray(view.view_matrix, dtype=float)[:3, :3]
    a, b, cc, p = (np.asarray(tri[k], dtype=float) for k in ("a_world", "b_world", "c_world", "point_world"))
    flat = np.array([r @ x for x in (a, b, cc, p)])[:, :2] * np.array([1.0, -1.0])  # y down
    box_w, box_h = 640.0, 440.0
    x0, y0 = 30, SIZE[1] - box_h - 30
    c.polygon([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], PAPER)
    c.line([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], 2.5, HIT, closed=True)
    c.line([(x0 + box_w, y0 + box_h * 0.3), hit2], 2.5, HIT, dash=(10, 7))
    lo, hi = flat[:3].min(axis=0), flat[:3].max(axis=0)
    area = np.array([x0 + 60, y0 + 200, x0 + box_w - 60, y0 + box_h - 40])
    scale = min((area[2] - area[0]) / (hi[0] - lo[0]), (area[3] - area[1]) / (hi[1] - lo[1]))
    centre = (area[:2] + area[2:]) / 2.0
    q = (flat - (lo + hi) / 2.0) * scale + centre
    A, B, C, P = q
    c.polygon([P, B, C], _light(U_COL))
    c.polygon([P, C, A], _light(V_COL))
    c.polygon([P, A, B], _light(W_COL))
    c.line([A, B, C], 3, INK, closed=True)
    for x in (A, B, C):
        c.line([P, x], 2, INK)
    c.disc(P, 8, INK)
    c.disc(P, 5, HIT)
    g = q[:3].mean(axis=0)
    for name, vtx in (("a", A), ("b", B), ("c", C)):
        d = vtx - g
        d = d / (np.hypot(*d) or 1.0)
        c.text(name, *(vtx + d * 28), 30, align="CENTER", valign="CENTER")
    c.text("p", P[0] + 12, P[1] - 12, 28, box=PAPER, pad=3)
    c.text("The hit triangle, as the camera sees it: p = ua + vb + wc", x0 + 20, y0 + 42, 25)
    for k, (name, weight, col, sub) in enumerate((("u", tri["u"], U_COL, "p,b,c"), ("v", tri["v"], V_COL, "p,c,a"),
                                                 ("w", tri["w"], W_COL, "p,a,b"))):
        yk = y0 + 84 + 34 * k
        c.polygon([(x0 + 24, yk - 12), (x0 + 52, yk - 12), (x0 + 52, yk + 12), (x0 + 24, yk + 12)], _light(col))
        c.text(f"{name} = area({sub}) / area(a,b,c) = {fmt(weight)}", x0 + 64, yk, 24, valign="CENTER")


def arcball_figure(bpy, view, turned, drag, background, before, out):
    """The lecture's ball over the camera's image: rim, drag points, arc, v_0, v_n, axis."""
    from pickball.addon import arcball, rays
    s = SIZE[0] / view.width
    w, h = view.width, view.height
    LAYOUT["arcball"] = {"size": list(SIZE), "scale": s}

    def scr(v):  # a ball vector (x right, y up) -> figure pixels: orthographic, as q = (v_x, v_y)
        return np.array([(v[0] + 1.0) * w / 2.0, (1.0 - v[1]) * h / 2.0]) * s

    c = Canvas(bpy)
    try:
        t = np.linspace(0.0, 2.0 * math.pi, 240)
        rim = np.c_[(np.cos(t) + 1.0) * w / 2.0, (1.0 - np.sin(t)) * h / 2.0] * s
        c.line(rim, 3.5, BALL)
        centre = np.array([w / 2.0, h / 2.0]) * s
        c.line([(0, centre[1]), (SIZE[0], centre[1])], 1.5, GREY, dash=(8, 8))
        c.line([(centre[0], 0), (centre[0], SIZE[1])], 1.5, GREY, dash=(8, 8))
        for label, pos, al in (("x' = −1", (8, centre[1] + 30), "LEFT"), ("x' = 1", (SIZE[0] - 8, centre[1] + 30), "RIGHT"),
                               ("y' = 1", (centre[0] + 12, 34), "LEFT"), ("y' = −1", (centre[0] + 12, SIZE[1] - 14), "LEFT")):
            c.text(label, *pos, 24, color=BALL, align=al, box=PAPER, pad=4)
        pts = np.asarray(turned["points"], dtype=float) * s
        # the arc on the ball: each pair's great circle from v_i to v_{i+1}
        arc = []
        for pair in turned["pairs"]:
            vi, vj = np.asarray(pair["v_i"]), np.asarray(pair["v_j"])
            axis, angle = arcball.rotation_between(vi, vj)
            for a in np.linspace(0.0, angle, 12):
                arc.append(scr(arcball.rotate_vector(arcball.quaternion(axis, a), vi)))
        c.line(arc, 7, ARC)
        for p in pts:
            c.disc(p, 6, INK)
        c.arrow(arc[-3], arc[-1] + (arc[-1] - arc[-3]) / max(np.hypot(*(arc[-1] - arc[-3])), 1e-9) * 14, 7, ARC)
        c.disc(centre, 7, BALL)
        c.text("p₀", pts[0][0] - 16, pts[0][1] + 40, 30, align="RIGHT", box=PAPER, pad=4)
        c.text(f"p{_sub(len(pts) - 1)}", pts[-1][0] + 18, pts[-1][1] - 18, 30, box=PAPER, pad=4)
        # the axis, through the object's origin, in the picking camera's perspective
        total = turned["total"]
        axis_w = np.asarray(total["axis_world"], dtype=float)
        origin = np.array(drag.obj.matrix_world.translation)
        size = 1.6
        ends = rays.project_to_screen(np.array([origin - axis_w * 0.5, origin + axis_w * size, origin]), view) * s
        c.line([ends[0], ends[2]], 5, AXIS, dash=(14, 9))
        c.arrow(ends[2], ends[1], 6, AXIS)
        c.disc(ends[2], 8, AXIS)
        c.text(f"rotation axis, angle = {fmt(total['angle_degrees'], 1)}°", ends[1][0] + 22, ends[1][1] + 10, 28,
               color=AXIS, box=PAPER)
        # the legend
        first = turned["pairs"][0]
        rows = ["The arcball: the lecture's ball, the w × h screen as the 2 × 2 square",
                "q = (2x/w − 1, 1 − 2y/h),  v = (q_x, q_y, √(1 − q_x² − q_y²))",
                f"{len(turned['pairs'])} moves; each pair: axis = v_i × v_i+1, angle = acos(v_i · v_i+1)",
                f"first pair: v₀ = {vec(first['v_i'])}, v₁ = {vec(first['v_j'])}, angle = {fmt(first['angle_degrees'], 2)}°",
                f"whole drag: angle = {fmt(total['angle_degrees'], 2)}° about {vec(total['axis_camera'])} (camera)",
                f"= {vec(total['axis_world'])} (world), {vec(total['axis_object'])} ({turned['object']}'s space)",
                "(faint: the teapot before the drag)"]
        c.text("\n".join(rows), 36, SIZE[1] - 36 - 35 * (len(rows) - 1) - 14, 26, box=PAPER,
               border=GREY)
        _ball_inset(c, turned)
        return compose(bpy, background, c, out, ghost_png=before, ghost=0.35)
    finally:
        c.free()


def _ball_inset(c, turned):
    """The ball itself, seen obliquely: the unit sphere, its rim (z = 0: the screen's plane), the
    path of v on it, v_0 and v_n from the centre, and the whole drag's axis."""
    from pickball.addon import arcball
    box_w, box_h = 380.0, 372.0
    x0, y0 = SIZE[0] - box_w - 24, SIZE[1] - box_h - 24
    c.polygon([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], PAPER)
    c.line([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], 2.0, GREY, closed=True)
    c.text("the ball, seen from above:\nv on the unit sphere", x0 + 16, y0 + 34, 24, color=GREY)
    radius = 120.0
    centre = np.array([x0 + box_w / 2.0 - 8, y0 + box_h / 2.0 + 34])
    ay, ax = math.radians(-20.0), math.radians(55.0)
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    rot = rx @ ry

    def to2(v):
        q = np.atleast_2d(v) @ rot.T
        return np.c_[centre[0] + radius * q[:, 0], centre[1] - radius * q[:, 1]], q[:, 2]

    t = np.linspace(0.0, 2.0 * math.pi, 120)
    c.line(np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)], 2.5, BALL)
    rim, depth = to2(np.c_[np.cos(t), np.sin(t), np.zeros_like(t)])
    for part in _runs(rim, depth >= 0):
        c.line(part, 2.5, BALL)
    for part in _runs(rim, depth < 0):
        c.line(part, 2.0, GREY, dash=(7, 6))
    for k, name in enumerate(("x", "y", "z")):
        e = np.eye(3)[k]
        (a, b), _ = to2(np.array([e * 0.0, e * 1.22]))
        c.arrow(a, b, 2.5, GREY)
        c.text(name, *(b + (b - a) / np.hypot(*(b - a)) * 18), 22, color=GREY, align="CENTER", valign="CENTER")
    path = []
    for pair in turned["pairs"]:
        vi, vj = np.asarray(pair["v_i"]), np.asarray(pair["v_j"])
        axis, angle = arcball.rotation_between(vi, vj)
        for a in np.linspace(0.0, angle, 10):
            path.append(arcball.rotate_vector(arcball.quaternion(axis, a), vi))
    path2, _ = to2(np.array(path))
    c.line(path2, 6, ARC)
    (o,), _ = to2(np.zeros(3))
    v0 = np.asarray(turned["pairs"][0]["v_i"])
    vn = np.asarray(turned["pairs"][-1]["v_j"])
    (p0,), _ = to2(v0)
    (pn,), _ = to2(vn)
    c.arrow(o, p0, 3.5, ARC)
    c.arrow(o, pn, 3.5, ARC)
    c.text("v₀", p0[0] - 12, p0[1] + 30, 26, color=ARC, align="RIGHT")
    c.text(f"v{_sub(len(turned['points']) - 1)}", pn[0] + 12, pn[1] - 10, 26, color=ARC)
    axis = np.asarray(turned["total"]["axis_camera"], dtype=float)
    (a,), _ = to2(axis * 1.25)
    c.arrow(o, a, 4, AXIS)
    c.text("axis", a[0] + 10, a[1] - 8, 24, color=AXIS)
    c.disc(o, 5, BALL)


def _runs(points, mask):
    """The pieces of a polyline where mask holds."""
    out, cur = [], []
    for p, m in zip(points, mask):
        if m:
            cur.append(p)
        elif cur:
            out.append(np.array(cur))
            cur = []
    if cur:
        out.append(np.array(cur))
    return [r for r in out if len(r) > 1]


def _sub(n):
    return str(n).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


if __name__ == "__main__":
    sys.exit("figures.py is used by scripts/demo.py: run that")
