# SPDX-License-Identifier: GPL-3.0-or-later
"""A figure's two layers, at the figures' size: ``scene_image``, the scene through a camera, and
over it ``Canvas``, the 2D drawing of shapes and texts in the figure's pixels; both rendered by
Workbench (``render``).

Colours are sRGB, from the lecture's palette (``pickball.addon.lecture.style``).
"""

import math

import numpy as np

from pickball.addon.lecture.style import INK, OUTLINE, srgb_to_linear

from .render import render_scene, workbench_render

SIZE = (1600, 900)        # every figure, pixels (16:9, a slide)


def scene_image(bpy, scene, camera, path):
    """The layer under a drawing: the scene through ``camera`` at the figures' size, in studio
    light and object colours, the objects outlined, to the PNG ``path`` (returned)."""
    render_scene(bpy, scene, camera, SIZE, path, outline=srgb_to_linear(OUTLINE))
    return path


class Canvas:
    """A drawing in a figure's pixels (x right, y down, origin top-left), rendered by Workbench:
    an orthographic camera over flat-coloured meshes and texts in a scene of its own.  Later
    shapes lie over earlier ones.  ``free()`` removes it all from the file."""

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
            for a, b in zip(piece[:-1], piece[1:], strict=True):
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

    def _extent(self, body, size):
        """The x and y ranges (lo, hi) of ``body``'s glyphs at ``size``, from its origin (y up)."""
        bpy = self.bpy
        cu = bpy.data.curves.new("pickball-figure-measure", "FONT")
        cu.body, cu.size, cu.space_line, cu.align_y = body, size, 1.15, "TOP_BASELINE"
        obj = bpy.data.objects.new("pickball-figure-measure", cu)
        self.scene.collection.objects.link(obj)
        self.scene.view_layers[0].update()
        corners = np.array([list(c) for c in obj.bound_box])[:, :2]
        bpy.data.objects.remove(obj)
        bpy.data.curves.remove(cu)
        return corners.min(axis=0), corners.max(axis=0)

    def advance(self, body, size):
        """How far right of a text's origin the next character after ``body`` (one line) starts."""
        return float(self._extent(body + "l", size)[1][0] - self._extent("l", size)[1][0])

    def line_pitch(self, size):
        """The distance between two lines' baselines of a text at ``size`` (``text``'s spacing)."""
        return float(self._extent("l", size)[0][1] - self._extent("l\nl", size)[0][1])

    def radical(self, x0, x1, baseline, size, color=INK, width=2.0):
        """The square-root sign drawn (the text font has no "√": it renders as a tick): its hook
        from x0, its bar over the radicand to x1, for text of ``size`` on ``baseline`` (y down)."""
        top = baseline - 0.80 * size
        self.line([(x0 + 0.04 * size, baseline - 0.32 * size), (x0 + 0.15 * size, baseline - 0.40 * size),
                   (x0 + 0.30 * size, baseline + 0.04 * size), (x0 + 0.52 * size, top), (x1, top)],
                  width, color)

    def render(self, path):
        """The drawing, on a transparent background, to the PNG ``path``."""
        workbench_render(self.bpy, self.scene, (self.w, self.h), path, light="FLAT", transparent=True,
                         outline=None, specular=False)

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


def runs(points, mask):
    """The pieces of a polyline where ``mask`` holds (each at least two points long)."""
    out, cur = [], []
    for p, m in zip(points, mask, strict=True):
        if m:
            cur.append(p)
        elif cur:
            out.append(np.array(cur))
            cur = []
    if cur:
        out.append(np.array(cur))
    return [r for r in out if len(r) > 1]
