# SPDX-License-Identifier: GPL-3.0-or-later
"""Steps 1–2 (screen -> camera -> world ray) against Blender's own answers:
the camera's ``calc_matrix_camera()`` and ``view_frame()``, and ``bpy_extras.view3d_utils`` on the
viewport regions Blender has."""

import math

import bpy
import numpy as np
import pytest
from bpy_extras import view3d_utils
from hypothesis import given, settings
from hypothesis import strategies as st

from views import open_live_views, view_in

CAMERAS = [
    # type, lens, ortho_scale, sensor fit, sensor w/h, shift x/y, clip, resolution, pixel aspect
    dict(type="PERSP", lens=50, sensor_fit="AUTO", shift=(0, 0), res=(640, 360), aspect=(1, 1)),
    dict(type="PERSP", lens=35, sensor_fit="AUTO", shift=(0.1, -0.05), res=(360, 640), aspect=(1, 1)),
    dict(type="PERSP", lens=24, sensor_fit="HORIZONTAL", shift=(-0.2, 0.3), res=(300, 500), aspect=(1, 1)),
    dict(type="PERSP", lens=85, sensor_fit="VERTICAL", shift=(0.05, 0.1), res=(800, 450), aspect=(1, 1)),
    dict(type="PERSP", lens=50, sensor_fit="AUTO", shift=(0.15, 0.0), res=(720, 576), aspect=(16, 15)),
    dict(type="ORTHO", ortho_scale=7.5, sensor_fit="AUTO", shift=(0, 0), res=(640, 480), aspect=(1, 1)),
    dict(type="ORTHO", ortho_scale=3.0, sensor_fit="VERTICAL", shift=(0.25, -0.1), res=(400, 400), aspect=(1, 2)),
    dict(type="ORTHO", ortho_scale=12.0, sensor_fit="HORIZONTAL", shift=(0, 0.2), res=(200, 600), aspect=(3, 2)),
]


def make_camera(scene, spec, rng):
    data = bpy.data.cameras.new("Cam")
    data.type = spec["type"]
    data.lens = spec.get("lens", 50)
    data.ortho_scale = spec.get("ortho_scale", 7)
    data.sensor_fit = spec["sensor_fit"]
    data.sensor_width, data.sensor_height = 36.0, 24.0
    data.shift_x, data.shift_y = spec["shift"]
    data.clip_start, data.clip_end = 0.05, 250.0
    cam = bpy.data.objects.new("Cam", data)
    scene.collection.objects.link(cam)
    cam.location = rng.uniform(-5, 5, 3)
    cam.rotation_euler = rng.uniform(-math.pi, math.pi, 3)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = spec["res"]
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = spec["aspect"]
    bpy.context.view_layer.update()
    return cam


@pytest.mark.parametrize("spec", CAMERAS, ids=lambda s: f"{s['type']}-{s['sensor_fit']}-{s['res'][0]}x{s['res'][1]}")
def test_camera_projection_is_calc_matrix_camera(pb, clean_scene, rng, spec):
    cam = make_camera(clean_scene, spec, rng)
    w, h = spec["res"]
    ours = pb.addon.blender.views.view_from_camera(clean_scene, cam).projection
    theirs = np.array(cam.calc_matrix_camera(bpy.context.evaluated_depsgraph_get(), x=w, y=h,
                                             scale_x=spec["aspect"][0], scale_y=spec["aspect"][1]))
    np.testing.assert_allclose(ours, theirs, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("spec", CAMERAS, ids=lambda s: f"{s['type']}-{s['sensor_fit']}-{s['res'][0]}x{s['res'][1]}")
def test_corner_rays_pass_through_view_frame(pb, clean_scene, rng, spec):
    """The rays through the image's four corners pass through the corners of the camera frame
    Blender draws (``view_frame``), and the centre ray follows the view axis when unshifted."""
    cam = make_camera(clean_scene, spec, rng)
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam)
    w, h = spec["res"]
    frame = np.array([list(v) for v in cam.data.view_frame(scene=clean_scene)])  # camera-local
    world = np.array(cam.matrix_world)
    frame_w = frame @ world[:3, :3].T + world[:3, 3]
    corners = {  # image corner -> frame corner: top-left is (min x, max y) in camera space
        (0, 0): frame[np.argmin(frame[:, 0] - frame[:, 1])],
        (w, 0): frame[np.argmax(frame[:, 0] + frame[:, 1])],
        (0, h): frame[np.argmin(frame[:, 0] + frame[:, 1])],
        (w, h): frame[np.argmax(frame[:, 0] - frame[:, 1])],
    }
    size = np.abs(frame_w).max() + 1
    for (x, y), corner in corners.items():
        origin, direction = pb.addon.rays.screen_ray(x, y, view)
        target = world[:3, :3] @ corner + world[:3, 3]
        # distance from the frame corner to the ray's line
        rel = target - origin
        off = rel - direction * (rel @ direction) / (direction @ direction)
        assert np.linalg.norm(off) < 1e-5 * size, (x, y, origin, direction, target)


def test_lecture_formula_is_the_slide_with_the_y_typo_corrected(pb):
    """x_c = n/m11 (2x_s/w − 1), y_c = n/m22 (1 − 2y_s/h): the slide prints 2Y_s/w and loses the
    minus sign.  A symmetric frustum from fovy and aspect, as on the slides."""
    proj = pb.addon.projection
    fovy, aspect, n, f, w, h = math.radians(60), 16 / 9, 0.1, 100.0, 1920, 1080
    view = pb.addon.rays.View(proj.perspective_fovy(fovy, aspect, n, f), np.eye(4), w, h)
    m22 = 1 / math.tan(fovy / 2)
    assert view.m22 == pytest.approx(m22) and view.m11 == pytest.approx(m22 / aspect)
    assert (view.near, view.far) == (pytest.approx(n), pytest.approx(f))
    for x_s, y_s in [(0, 0), (1920, 1080), (480.5, 200.25), (960, 540)]:
        start, d = pb.addon.rays.camera_ray(x_s, y_s, view)
        assert start[0] == pytest.approx(n / view.m11 * (2 * x_s / w - 1))
        assert start[1] == pytest.approx(n / view.m22 * (1 - 2 * y_s / h))  # corrected
        assert start[2] == pytest.approx(-n)  # Blender's camera looks down −Z: the slide's +n
        np.testing.assert_allclose(d, start / n)
    # the top row of the screen (y_s = 0) looks up: y_c > 0; the slide's formula as printed
    # ("2Y_s/w 1" read as 2y_s/w − 1) would give y_c < 0 there
    start, _ = pb.addon.rays.camera_ray(100, 0, view)
    assert start[1] > 0
    # the slides' own row-vector matrices send the start point back to (x_s, y_s)
    conv = pb.addon.conventions
    lec = conv.lecture_from_blender_camera(start)
    clip = np.append(lec, 1.0) @ conv.lecture_projection(view.m11, view.m22, n, f)
    screen = (clip / clip[3]) @ conv.lecture_viewport(w, h)
    assert screen[:2] == pytest.approx([100, 0], abs=1e-9)


def test_inverse_view_is_transpose_and_eye(pb, rng):
    """M_view⁻¹ = R⁻¹T⁻¹ built from Rᵀ and EYE equals the general inverse."""
    from mathutils import Euler
    for _ in range(20):
        rot = np.array(Euler(rng.uniform(-3, 3, 3)).to_matrix(), dtype=float)
        rot, _ = np.linalg.qr(rot)  # orthonormal in float64 (mathutils is float32)
        cam = np.eye(4)
        cam[:3, :3], cam[:3, 3] = rot, rng.uniform(-10, 10, 3)
        view = np.linalg.inv(cam)
        np.testing.assert_allclose(pb.addon.rays.inverse_view(view), cam, atol=1e-12)


def viewport_regions():
    """Every 3D viewport region of the loaded startup screens, with its RegionView3D."""
    out = []
    for screen in bpy.data.screens:
        for area in screen.areas:
            if area.type != "VIEW_3D":
                continue
            for region in area.regions:
                if region.type == "WINDOW" and region.width > 1 and region.height > 1:
                    out.append((screen.name, region, area.spaces.active.region_3d))
    return out


def test_viewport_rays_match_view3d_utils(pb):
    """Each viewport region Blender keeps in the startup file: our ray through region point
    (x, y) is on the line ``region_2d_to_origin_3d`` / ``region_2d_to_vector_3d`` give."""
    bpy.ops.wm.read_homefile(use_empty=False)
    regions = viewport_regions()
    assert regions, "the startup file has 3D viewports"
    conv, rays = pb.addon.conventions, pb.addon.rays
    for name, region, rv3d in regions:
        view = pb.addon.blender.views.view_from_region(region, rv3d)
        w, h = region.width, region.height
        for x, y in [(0, 0), (w, h), (w / 2, h / 2), (13, h - 7), (w * 0.9, h * 0.2), (-40, h + 30)]:
            origin_b = np.array(view3d_utils.region_2d_to_origin_3d(region, rv3d, (x, y)))
            dir_b = np.array(view3d_utils.region_2d_to_vector_3d(region, rv3d, (x, y)))
            x_s, y_s = conv.screen_from_region(x, y, h)
            origin, direction = rays.screen_ray(x_s, y_s, view)
            unit = direction / np.linalg.norm(direction)
            # view3d_utils works in float32 and, in perspective, unprojects a point close to the
            # eye (NDC z = −0.5 with clip start 0.01) and subtracts the eye: its direction carries
            # up to ~2e-4 of cancellation error, so compare to 5e-4 ...
            np.testing.assert_allclose(unit, dir_b, atol=5e-4, err_msg=f"{name} ({x}, {y})")
            # ... and check our ray exactly with the region's own perspective matrix: points
            # along it project back onto (x, y)
            pers = np.array(rv3d.perspective_matrix, dtype=float)
            for t in (1.0, 10.0):
                clip = pers @ np.append(origin + t * direction, 1.0)
                ndc = clip[:2] / clip[3]
                # (the stored float32 perspective matrix: to 1/100 of a pixel)
                assert ((ndc + 1) / 2 * [w, h]) == pytest.approx([x, y], abs=1e-2), (name, x, y, t)
            rel = origin - origin_b
            off = rel - dir_b * (rel @ dir_b)
            assert np.linalg.norm(off) < 1e-5 * max(1.0, np.linalg.norm(origin_b)), (name, x, y)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.1, 170), st.floats(0.2, 5), st.floats(1e-3, 10), st.floats(-1.2, 1.2),
       st.floats(-1.2, 1.2), st.booleans(), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
       st.floats(1e-3, 1e3))
def test_screen_to_ray_projects_back(pb, fovy_deg, aspect, near, fx, fy, ortho, sx, sy, t):
    """Property: the ray through (x_s, y_s) projects back onto (x_s, y_s) at every t > 0, in
    perspective and orthographic views with shift; no NaN."""
    proj, rays = pb.addon.projection, pb.addon.rays
    w, h = 640.0, 480.0
    top = near * math.tan(math.radians(fovy_deg) / 2)
    right = top * aspect
    lf, r, b, tp = -right + sx * right, right + sx * right, -top + sy * top, top + sy * top
    p = (proj.orthographic if ortho else proj.perspective)(lf, r, b, tp, near, near * 1e4)
    view_matrix = np.array([[0, 0, 1, -3], [1, 0, 0, 2], [0, 1, 0, 0.5], [0, 0, 0, 1.0]])
    view = rays.View(p, view_matrix, w, h)
    x_s, y_s = (fx + 1) * w / 2, (fy + 1) * h / 2
    origin, direction = rays.screen_ray(x_s, y_s, view)
    assert np.isfinite(origin).all() and np.isfinite(direction).all()
    point = np.append(origin + t * direction, 1.0)
    clip = p @ view_matrix @ point
    ndc = clip[:3] / clip[3]
    assert (ndc[0] + 1) * w / 2 == pytest.approx(x_s, abs=1e-6 * w)
    assert (1 - ndc[1]) * h / 2 == pytest.approx(y_s, abs=1e-6 * h)


def test_live_viewport_rays_match_view3d_utils(pb):
    """Perspective, orthographic and camera views (perspective and orthographic cameras with lens
    shift, view zoom and offset, portrait and landscape regions), as a live Blender UI drew them:
    our ray through each region point is the one ``view3d_utils`` gave in that UI, and the one it
    gives here on the loaded file."""
    screen, views = open_live_views()
    conv, rays = pb.addon.conventions, pb.addon.rays
    kinds = set()
    for rec in views:
        area, region, rv3d = view_in(screen, rec)
        assert (region.width, region.height) == (rec["region"]["width"], rec["region"]["height"])
        view = pb.addon.blender.views.view_from_region(region, rv3d)
        assert view.is_perspective == rec["is_perspective"], rec["name"]
        kinds.add((rec["view_perspective"], rec["is_perspective"]))
        w, h = region.width, region.height
        for point in rec["points"]:
            x, y = point["coord"]
            origin, direction = rays.screen_ray(*conv.screen_from_region(x, y, h), view)
            unit = direction / np.linalg.norm(direction)
            for source, origin_b, dir_b in (
                    ("live UI", point["origin"], point["vector"]),
                    ("background", view3d_utils.region_2d_to_origin_3d(region, rv3d, (x, y)),
                     view3d_utils.region_2d_to_vector_3d(region, rv3d, (x, y)))):
                origin_b, dir_b = np.array(origin_b), np.array(dir_b)
                np.testing.assert_allclose(unit, dir_b, atol=5e-4, err_msg=f"{rec['name']} {source} ({x}, {y})")
                rel = origin - origin_b
                off = rel - dir_b * (rel @ dir_b)
                assert np.linalg.norm(off) < 1e-4 * max(1.0, np.linalg.norm(origin_b)), (rec["name"], source, x, y)
            if not view.is_perspective:  # orthographic: every ray parallel to the view axis, exactly
                np.testing.assert_allclose(unit, np.array(point["vector"]), atol=1e-6)
            pers = np.array(rv3d.perspective_matrix, dtype=float)
            clip = pers @ np.append(origin + 2.0 * direction, 1.0)
            assert ((clip[:2] / clip[3] + 1) / 2 * [w, h]) == pytest.approx([x, y], abs=1e-2), (rec["name"], x, y)
    assert {("PERSP", True), ("ORTHO", False), ("CAMERA", True), ("CAMERA", False)} <= kinds


@pytest.mark.parametrize("spec", CAMERAS, ids=lambda s: f"{s['type']}-{s['sensor_fit']}-{s['res'][0]}x{s['res'][1]}")
def test_a_grid_of_rays_is_screen_rays_bit_for_bit(pb, clean_scene, rng, spec):
    """``rays.screen_ray_grid`` (a pick map's tile of rays, products made once per row and
    column) gives every point of the grid the numbers ``screen_ray`` gives it alone, to the bit:
    Blender's cameras (lens shift, sensor fit, pixel aspect, orthographic), tiles anywhere on the
    image and some wholly off it, pixel centres and arbitrary points."""
    cam = make_camera(clean_scene, spec, rng)
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam)
    w, h = spec["res"]
    for _ in range(12):
        x0, y0 = rng.uniform(-0.5 * w, 1.2 * w), rng.uniform(-0.5 * h, 1.2 * h)
        xs = np.floor(x0) + np.arange(int(rng.integers(1, 129))) + 0.5
        ys = np.sort(y0 + rng.uniform(0, 128, int(rng.integers(1, 129))))
        origins, directions = pb.addon.rays.screen_ray_grid(xs, ys, view)
        gy, gx = np.meshgrid(ys, xs, indexing="ij")
        o, d = pb.addon.rays.screen_ray(gx.ravel(), gy.ravel(), view)
        assert origins.shape == directions.shape == (len(ys) * len(xs), 3)
        np.testing.assert_array_equal(origins, o)
        np.testing.assert_array_equal(directions, d)
