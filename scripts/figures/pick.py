# SPDX-License-Identifier: GPL-3.0-or-later
"""pick.png: the scene from the side: the picking camera, its near plane and the start point on
it, the ray to the hit and beyond, every object's bounding sphere and box as the ray tests them
(in each object's space, so they are ellipsoids and slanted boxes in the world), passed ones in
green; an inset with the hit triangle split at p into the three triangles whose areas are the
barycentric weights.

The shapes are the lecture's (``pickball.addon.lecture.shapes``), in the world; the side
camera's view takes them onto the figure by the pipeline run forwards (``rays.project_to_screen``).
"""

from pathlib import Path

import numpy as np
from mathutils import Vector

from pickball.addon import rays
from pickball.addon.blender import views
from pickball.addon.lecture import labels, shapes
from pickball.addon.lecture.style import FAIL, GREY, HIT, INK, NEAR, PAPER, PASS, RAY, U_COL, V_COL, W_COL, tint
from pickball.addon.lecture.text import fmt

from .canvas import SIZE, Canvas, scene_image
from .render import compose


def draw(bpy, scene, view, pick, work, out):
    """pick.png at ``out``, for ``pick`` (the pick's report) in ``view`` (the picking camera's):
    the scene rendered from a side camera (into the folder ``work``) under the drawing.  Returns
    its layout: the size and the side camera's projection and view matrices."""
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
        background = scene_image(bpy, scene, side, Path(work) / "side.png")
        fig = views.view_from_camera(scene, side, *SIZE)
        fig_eye = np.array(side.matrix_world.translation)
    finally:
        bpy.data.objects.remove(side)
        bpy.data.cameras.remove(cam_data)

    def px(points):
        return rays.project_to_screen(np.asarray(points, dtype=float), fig)

    c = Canvas(bpy)
    try:
        # bounding volumes, failed ones first (under), passed ones over them
        outlines = []
        for obj in sorted(pick["objects"], key=lambda o: o["passed"]):
            m = obj["matrix_world"]
            sp, bx = obj["sphere"], obj["box"]
            col = PASS if sp["passed"] else FAIL
            outline = shapes.sphere_outline(m, sp["centre"], sp["radius"], fig_eye)
            if outline is not None:
                c.line(px(outline), 4 if sp["passed"] else 3, col)
            col = PASS if bx["passed"] else FAIL
            edges, seen = shapes.box_edges(m, bx["min"], bx["max"], fig_eye)
            for edge, visible in zip(edges, seen, strict=True):
                c.line(px(edge), 3 if bx["passed"] else 2.5, col, dash=None if visible else (10, 9))
            outlines.append((obj, outline))
        # the picking camera: eye, frustum to the near plane, the near plane
        e2 = px([eye])[0]
        cp = px(shapes.near_plane(view))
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
        c.text(labels.eye(), e2[0], e2[1] - 30, 28, align="CENTER", box=PAPER)
        box = c.text(f"{labels.near_plane(view.near)}:\nthe ray starts at\n(x_c, y_c, n)", 40, 290, 26,
                     box=PAPER)
        c.line([(box[2], (box[1] + box[3]) / 2), start2], 2, NEAR, dash=(8, 6))
        c.text(labels.hit(hit["label"], hit["t"]), hit2[0] + 26, hit2[1] - 30, 28, box=PAPER, border=HIT)
        for obj, outline in outlines:
            if outline is None:
                continue
            o2 = px(outline)
            if obj["passed"]:
                end = o2[np.nanargmin(o2[:, 1])]
                c.text(labels.passed(obj["label"]), end[0], end[1] - 16, 28, align="CENTER", color=PASS,
                       box=PAPER)
            else:
                end = o2[np.nanargmax(o2[:, 1])]
                failed = [name for name in ("sphere", "box") if not obj[name]["passed"]]
                c.text(labels.culled(obj["label"], failed), end[0], end[1] + 62, 28,
                       align="CENTER", color=GREY, box=PAPER)

        # the legend: what each test said
        rows = [f"Picking at {labels.screen_point(pick['screen']['x_s'], pick['screen']['y_s'])}: the ray s + t·d"]
        for obj in pick["objects"]:
            sp, bx = obj["sphere"], obj["box"]
            sph = f"sphere {'pass' if sp['passed'] else 'fail'}" + (
                f" ({labels.t_value(sp['t'])})" if sp["passed"] else
                f" (b² − 4ac = {fmt(sp['discriminant'], 4)})" if sp["discriminant"] < 0 else " (behind)")
            box = f"box {'pass' if bx['passed'] else 'fail'}" + (
                f" ({labels.t_value(bx['t'])})" if bx["passed"] else " (slabs do not overlap)")
            tri_txt = ""
            if obj["hit"]:
                tri_txt = f", triangle hit at t = {fmt(obj['hit']['t'], 4)}"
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
        compose(bpy, background, c, out)
    finally:
        c.free()
    return {"size": list(SIZE), "projection": np.asarray(fig.projection).tolist(),
            "view_matrix": np.asarray(fig.view_matrix).tolist()}


def _triangle_inset(c, view, tri, hit2):
    """The hit triangle, enlarged, as the picking camera sees it (orthographically along its view
    axis: an affine map, so areas keep their ratios): split at p into (p, b, c), (p, c, a),
    (p, a, b), whose areas over the whole are u, v, w."""
    r = np.asarray(view.view_matrix, dtype=float)[:3, :3]
    a, b, cc, p = (np.asarray(tri[k], dtype=float) for k in ("a_world", "b_world", "c_world", "point_world"))

    def flat(points):  # world -> the camera's image plane, y down (still in world units)
        return (np.asarray(points) @ r.T)[..., :2] * np.array([1.0, -1.0])

    box_w, box_h = 640.0, 440.0
    x0, y0 = 30, SIZE[1] - box_h - 30
    c.polygon([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], PAPER)
    c.line([(x0, y0), (x0 + box_w, y0), (x0 + box_w, y0 + box_h), (x0, y0 + box_h)], 2.5, HIT, closed=True)
    c.line([(x0 + box_w, y0 + box_h * 0.3), hit2], 2.5, HIT, dash=(10, 7))
    corners = flat([a, b, cc])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    area = np.array([x0 + 60, y0 + 200, x0 + box_w - 60, y0 + box_h - 40])
    scale = min((area[2] - area[0]) / (hi[0] - lo[0]), (area[3] - area[1]) / (hi[1] - lo[1]))
    centre = (area[:2] + area[2:]) / 2.0

    def fit(points):  # the image plane -> the inset's pixels
        return (flat(points) - (lo + hi) / 2.0) * scale + centre

    for part, col in zip(shapes.barycentric_triangles(a, b, cc, p), (U_COL, V_COL, W_COL), strict=True):
        c.polygon(fit(part), tint(col))
    A, B, C, P = fit([a, b, cc, p])
    c.line([A, B, C], 3, INK, closed=True)
    for x in (A, B, C):
        c.line([P, x], 2, INK)
    c.disc(P, 8, INK)
    c.disc(P, 5, HIT)
    g = np.mean([A, B, C], axis=0)
    for name, vtx in (("a", A), ("b", B), ("c", C)):
        d = vtx - g
        d = d / (np.hypot(*d) or 1.0)
        c.text(labels.vertex(name), *(vtx + d * 28), 30, align="CENTER", valign="CENTER")
    c.text("p", P[0] + 12, P[1] - 12, 28, box=PAPER, pad=3)
    c.text("The hit triangle, as the camera sees it: p = ua + vb + wc", x0 + 20, y0 + 42, 25)
    for k, (name, weight, col, sub) in enumerate((("u", tri["u"], U_COL, "p,b,c"), ("v", tri["v"], V_COL, "p,c,a"),
                                                 ("w", tri["w"], W_COL, "p,a,b"))):
        yk = y0 + 84 + 34 * k
        c.polygon([(x0 + 24, yk - 12), (x0 + 52, yk - 12), (x0 + 52, yk + 12), (x0 + 24, yk + 12)], tint(col))
        c.text(labels.weight(name, weight, sub), x0 + 64, yk, 24, valign="CENTER")
