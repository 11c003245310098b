# SPDX-License-Identifier: GPL-3.0-or-later
"""The step-by-step report (issue #5, ``addon/lecture/``) and its sidebar panel and operators
(``operators/panel.py``): the report's numbers are the slides' relationships (the slides' own
matrices send the start point back to (x_s, y_s), Cramer's ratios are (t, u, v), p = ua + vb + wc
= s + td), its hit is ``picking.pick``'s on real scenes, its lecture form is Blender's by the
documented conversions, and a drag's axes and angles are mathutils' between the ball vectors."""

import json
import math
import re
from itertools import pairwise
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Quaternion, Vector, geometry

import oracle
from oracle import report_array
from scenes import make_object
from standins import Layout, drag_context, event
from views import open_live_view

W, H = 640, 400
F3, F4 = np.diag([1.0, 1.0, -1.0]), np.diag([1.0, 1.0, -1.0, 1.0])


# --- scenes ------------------------------------------------------------------------------------

def add_camera(scene, kind="PERSP", shift=(0.0, 0.0), res=(W, H)):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.data.type = kind
    cam.data.ortho_scale = 9.0
    cam.data.shift_x, cam.data.shift_y = shift
    cam.data.clip_start, cam.data.clip_end = 0.1, 100.0
    cam.location = (1.0, -11.0, 4.5)
    cam.rotation_euler = (1.2, 0.0, 0.1)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    return cam


def lecture_scene(scene, **camera):
    """The lecture's kind of scene: a 'piece' and a sphere with their own world transforms, a
    box behind them, a sheared child; and a camera."""
    bpy.ops.mesh.primitive_monkey_add(location=(-1.3, 0.2, 0.6), rotation=(0.3, 0.1, 0.5), scale=(1.0, 0.8, 1.2))
    bpy.context.object.name = "Piece"
    bpy.context.object.modifiers.new("Subdivision", "SUBSURF").levels = 1
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.7, -0.3, 0.8), radius=0.9)
    bpy.context.object.name = "Sphere"
    bpy.ops.mesh.primitive_cube_add(location=(0.2, 4.0, 1.0), rotation=(0.2, 0.4, 0.9), scale=(3.0, 0.5, 2.0))
    bpy.context.object.name = "Wall"
    bpy.ops.mesh.primitive_cone_add(location=(-3.5, -1.0, 2.5), scale=(0.7, -0.7, 1.1))  # mirrored
    bpy.context.object.name = "Cone"
    cam = add_camera(scene, **camera)
    bpy.context.view_layer.update()
    return cam


def view_and_items(pb, scene, cam):
    view = pb.addon.blender.views.view_from_camera(scene, cam)
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    return view, items


def centre_pixel(pb, view, name):
    p = np.array(bpy.data.objects[name].matrix_world.translation)
    return pb.addon.rays.project_to_screen(p, view)


def pixels(pb, view, rng, n=24):
    """The objects' centres, the image's corners and centre, and seeded random pixels."""
    out = [tuple(centre_pixel(pb, view, name)) for name in ("Piece", "Sphere", "Wall", "Cone")]
    out += [(0.5, 0.5), (W - 0.5, H - 0.5), (W / 2, H / 2)]
    out += [tuple(p) for p in rng.uniform([0, 0], [W, H], (n, 2))]
    return out


@pytest.fixture
def lab_scene(pb, clean_scene):
    cam = lecture_scene(clean_scene)
    return (*view_and_items(pb, clean_scene, cam), cam)


# --- the pick report ---------------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["exact", "sphere", "box"])
def test_report_hit_is_picking_pick(pb, lab_scene, rng, mode):
    """The report's chosen hit and the objects whose bounds passed are picking.pick's, pixel by
    pixel, whether the report reads every geometry or only what the pipeline did; and the report
    is strict JSON."""
    view, items, _ = lab_scene
    lecture, picking = pb.addon.lecture, pb.addon.picking
    hits = 0
    for x_s, y_s in pixels(pb, view, rng):
        origin, direction = pb.addon.rays.screen_ray(x_s, y_s, view)
        hit, passed = picking.pick(items, origin, direction, mode)
        for read_all in (True, False):
            r = lecture.report.pick_report(view, items, x_s, y_s, mode, read_all=read_all)
            json.dumps(r, allow_nan=False)
            assert r["bounds_passed"] == passed
            assert [o["label"] for o in r["objects"] if o["passed"]] == passed
            assert all(r["agrees"].values()), r["agrees"]
            np.testing.assert_allclose(r["world_ray"]["origin"], origin, rtol=0, atol=0)
            np.testing.assert_allclose(r["world_ray"]["direction"], direction, rtol=0, atol=0)
            if hit is None:
                assert r["hit"] is None and r["triangle"] is None
                continue
            got = r["hit"]
            assert (got["object"], got["polygon"], got["triangle"]) == (hit.name, hit.polygon, hit.triangle)
            np.testing.assert_allclose(got["location"], hit.location, rtol=0, atol=0)
            np.testing.assert_allclose(got["normal"], hit.normal, rtol=0, atol=0)
            assert got["distance"] == hit.distance and got["t"] == hit.t
            assert r["hits"][0]["label"] == got["label"]
            assert (r["triangle"] is not None) == (mode == "exact")
        hits += hit is not None
    assert "## " + lecture.markdown.PICK_HEADINGS[-1] in lecture.markdown.to_markdown(r)
    assert hits >= 4  # the centres hit, at least


def test_read_all_or_not_the_same_numbers_where_read(pb, lab_scene):
    """Without read_all, an object the ray's stand-in volumes miss shows the stand-ins, flagged;
    an object the pipeline read shows the same volumes either way."""
    view, items, _ = lab_scene
    lecture = pb.addon.lecture
    x_s, y_s = centre_pixel(pb, view, "Sphere")
    pb.addon.blender.cache.CACHE.clear()
    fresh = view_and_items(pb, bpy.context.scene, bpy.context.scene.camera)[1]
    lazy = lecture.report.pick_report(view, fresh, x_s, y_s, read_all=False)
    full = lecture.report.pick_report(view, items, x_s, y_s, read_all=True)
    assert lazy["hit"]["object"] == full["hit"]["object"] == "Sphere"
    assert all(o["volumes_read"] for o in full["objects"])
    assert not all(o["volumes_read"] for o in lazy["objects"]), "the ray misses some stand-in"
    by_label = {o["label"]: o for o in full["objects"]}
    for o in lazy["objects"]:
        if o["volumes_read"]:
            assert o["sphere"] == by_label[o["label"]]["sphere"]
        else:
            assert not o["passed"]


def test_screen_to_camera_as_the_slides_derive_it(pb, lab_scene):
    """m11, m22 from fovy and aspect; the slides' row-vector projection and viewport matrices send
    the lecture-form start point to "(x_c m11, y_c m22, 0, n)" and then to (x_s, y_s, 0, 1);
    (x_c, y_c) are the (corrected) slide formulas; Blender's matrices send Blender's start point
    to the region point."""
    view, items, cam = lab_scene
    lecture, conv = pb.addon.lecture, pb.addon.conventions
    for x_s, y_s in [(0, 0), (W, H), (123.25, 301.5), centre_pixel(pb, view, "Piece")]:
        b = lecture.report.pick_report(view, items, x_s, y_s)
        lec = lecture.report.lecture_form(b)
        pr = lec["projection"]
        m11, m22, n, f = pr["m11"], pr["m22"], pr["near"], pr["far"]
        assert m22 == pytest.approx(1 / math.tan(pr["fovy"] / 2)) and m11 == pytest.approx(m22 / pr["aspect"])
        fovy = cam.data.angle_y if W < H else 2 * math.atan(math.tan(cam.data.angle_x / 2) * H / W)
        assert pr["fovy"] == pytest.approx(fovy)
        assert (n, f) == (pytest.approx(0.1), pytest.approx(100.0))
        p_lec = report_array(pr["matrix"])
        np.testing.assert_allclose(p_lec, conv.lecture_projection(m11, m22, n, f), atol=1e-12)
        np.testing.assert_allclose(report_array(pr["viewport"]), conv.lecture_viewport(W, H))
        x_c, y_c, z_c = lec["camera"]["start"]
        assert z_c == pytest.approx(n)                                   # on the near plane, +n
        assert x_c == pytest.approx(n / m11 * (2 * x_s / W - 1))
        assert y_c == pytest.approx(n / m22 * (1 - 2 * y_s / H))         # h, and the sign: corrected
        np.testing.assert_allclose(lec["camera"]["direction"], [x_c / n, y_c / n, 1.0], atol=1e-12)
        clip = np.array([x_c, y_c, n, 1.0]) @ p_lec
        np.testing.assert_allclose(clip, [x_c * m11, y_c * m22, 0, n], atol=1e-12)
        np.testing.assert_allclose(lec["camera"]["forward"]["clip"], clip, atol=1e-12)
        screen = (clip / clip[3]) @ report_array(pr["viewport"])
        np.testing.assert_allclose(screen, [x_s, y_s, 0, 1], atol=1e-9)
        np.testing.assert_allclose(lec["camera"]["forward"]["screen"], screen, atol=1e-12)
        # Blender's form: −Z, column vectors, region y up, depth 0 on the near plane
        start_b = np.append(b["camera"]["start"], 1.0)
        assert start_b[2] == pytest.approx(-n)
        region = report_array(b["projection"]["viewport"]) @ (report_array(b["projection"]["matrix"]) @ start_b / n)
        np.testing.assert_allclose(region, [x_s, H - y_s, 0, 1], atol=1e-9)
        np.testing.assert_allclose(b["camera"]["forward"]["screen"], region, atol=1e-9)
        assert (b["screen"]["x_region"], b["screen"]["y_region"]) == (x_s, H - y_s)


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_shifted_and_orthographic_frusta(pb, clean_scene, kind):
    """An off-centre (lens-shifted) frustum and an orthographic one: the start point still lands
    on (x_s, y_s) through the report's own matrices in both forms; the lecture's matrix is the
    slide's plus the shift terms, and the report's world ray is the pipeline's."""
    cam = lecture_scene(clean_scene, kind=kind, shift=(0.12, -0.07))
    view, items = view_and_items(pb, clean_scene, cam)
    lecture, conv = pb.addon.lecture, pb.addon.conventions
    for x_s, y_s in [(17.5, 390.0), (320, 200), (600.25, 3.75)]:
        b = lecture.report.pick_report(view, items, x_s, y_s)
        lec = lecture.report.lecture_form(b)
        pr = lec["projection"]
        assert pr["is_perspective"] == (kind == "PERSP") and any(pr["shift"])
        for form, r in (("lecture", lec), ("blender", b)):
            start = np.append(r["camera"]["start"], 1.0)
            p, vp = report_array(r["projection"]["matrix"]), report_array(r["projection"]["viewport"])
            if form == "lecture":
                clip = start @ p
                out = (clip / clip[3]) @ vp
                expect = [x_s, y_s, 0, 1]
            else:
                clip = p @ start
                out = vp @ (clip / clip[3])
                expect = [x_s, H - y_s, 0, 1]
            np.testing.assert_allclose(out, expect, atol=1e-8, err_msg=form)
        if kind == "PERSP":
            expect = conv.lecture_projection(pr["m11"], pr["m22"], pr["near"], pr["far"])
            expect[2, :2] = -np.array(pr["shift"])  # the camera's z row: z_c = −z_Blender
            np.testing.assert_allclose(report_array(pr["matrix"]), expect, atol=1e-12)
            assert pr["fovy"] is not None
        else:
            assert pr["fovy"] is None
            np.testing.assert_allclose(lec["camera"]["direction"], [0, 0, 1])
        md = lecture.markdown.to_markdown(b)
        assert ("orthographic view" in md) == (kind == "ORTHO") and "off-centre terms" in md
        origin, direction = pb.addon.rays.screen_ray(x_s, y_s, view)
        np.testing.assert_array_equal(b["world_ray"]["origin"], origin)
        np.testing.assert_array_equal(b["world_ray"]["direction"], direction)


def test_inverse_view_is_r_inverse_t_inverse(pb, lab_scene):
    """M_view⁻¹ from Rᵀ and EYE: the factors multiply to the inverse in each form's order, EYE is
    the camera's location, u, v, n its axes (n the direction it looks in), and the lecture's
    M_view⁻¹ takes the lecture's start point to the world-space origin (row vectors)."""
    view, items, cam = lab_scene
    lecture = pb.addon.lecture
    b = lecture.report.pick_report(view, items, 200.0, 150.0)
    lec = lecture.report.lecture_form(b)
    camera_world = np.array(cam.matrix_world)
    for r in (b, lec):
        vw = r["view"]
        np.testing.assert_allclose(report_array(vw["product"]), report_array(vw["inverse"]), atol=1e-12)
        np.testing.assert_allclose(vw["eye"], camera_world[:3, 3], atol=1e-6)
        np.testing.assert_allclose(vw["axes"]["u"], camera_world[:3, 0], atol=1e-6)
        np.testing.assert_allclose(vw["axes"]["v"], camera_world[:3, 1], atol=1e-6)
    assert (b["view"]["order"], lec["view"]["order"]) == ("T⁻¹R⁻¹", "R⁻¹T⁻¹")
    np.testing.assert_allclose(b["view"]["axes"]["n"], camera_world[:3, 2], atol=1e-6)     # Blender's +Z
    np.testing.assert_allclose(lec["view"]["axes"]["n"], -camera_world[:3, 2], atol=1e-6)  # looks along
    np.testing.assert_allclose(report_array(b["view"]["inverse"]), np.linalg.inv(report_array(b["view"]["matrix"])),
                               atol=1e-9)
    np.testing.assert_allclose(report_array(b["view"]["rotation_inverse"])[:3, :3], report_array(b["view"]["R"]).T)
    # row vectors: (x_c, y_c, n, 1) M_view⁻¹ = the world origin; a direction takes no translation
    origin = np.append(lec["camera"]["start"], 1.0) @ report_array(lec["view"]["inverse"])
    np.testing.assert_allclose(origin[:3], b["world_ray"]["origin"], atol=1e-9)
    direction = np.append(lec["camera"]["direction"], 0.0) @ report_array(lec["view"]["inverse"])
    np.testing.assert_allclose(direction[:3], b["world_ray"]["direction"], atol=1e-12)
    # the lecture's M_view (row vectors) takes a world point to the lecture's camera space
    p = np.array([0.3, -2.0, 1.7, 1.0])
    np.testing.assert_allclose(p @ report_array(lec["view"]["matrix"]), F4 @ (report_array(b["view"]["matrix"]) @ p),
                               atol=1e-12)
    # (float32 axes)
    np.testing.assert_allclose(report_array(lec["view"]["matrix"]) @ report_array(lec["view"]["inverse"]), np.eye(4),
                               atol=1e-8)


def test_objects_rays_and_bounding_volumes(pb, lab_scene):
    """Per object: M_world⁻¹ is the inverse (transposed in the lecture's form), the object-space
    ray is it applied to the world ray, the quadratic is the sphere equation's, its roots solve
    it, the slabs' bounds lie on the box's planes, pass/fail is the discriminant's and the
    intervals'."""
    view, items, _ = lab_scene
    lecture = pb.addon.lecture
    x_s, y_s = centre_pixel(pb, view, "Piece")
    b = lecture.report.pick_report(view, items, x_s, y_s)
    lec = lecture.report.lecture_form(b)
    origin, direction = np.array(b["world_ray"]["origin"]), np.array(b["world_ray"]["direction"])
    assert {o["label"] for o in b["objects"]} == {"Piece", "Sphere", "Wall", "Cone"}
    outcomes = set()
    for o, ol in zip(b["objects"], lec["objects"], strict=True):
        m, inv = report_array(o["matrix_world"]), report_array(o["inverse_world"])
        np.testing.assert_allclose(m, np.array(bpy.data.objects[o["object"]].matrix_world), atol=1e-6)
        np.testing.assert_allclose(inv @ m, np.eye(4), atol=1e-9)
        np.testing.assert_allclose(report_array(ol["inverse_world"]), inv.T)
        np.testing.assert_allclose(report_array(ol["matrix_world"]), m.T)
        s, d = np.array(o["start"]), np.array(o["direction"])
        np.testing.assert_allclose(s, inv[:3, :3] @ origin + inv[:3, 3], atol=1e-9)
        np.testing.assert_allclose(d, inv[:3, :3] @ direction, atol=1e-12)
        np.testing.assert_allclose(np.append(origin, 1) @ report_array(ol["inverse_world"]), np.append(s, 1), atol=1e-9)
        sp = o["sphere"]
        centre, r = np.array(sp["centre"]), sp["radius"]
        assert sp["a"] == pytest.approx(d @ d)
        assert sp["b"] == pytest.approx(2 * d @ (s - centre))
        assert sp["c"] == pytest.approx((s - centre) @ (s - centre) - r * r)
        assert sp["discriminant"] == pytest.approx(sp["b"] ** 2 - 4 * sp["a"] * sp["c"])
        if sp["discriminant"] >= 0:
            for t in sp["roots"]:
                assert np.linalg.norm(s + t * d - centre) == pytest.approx(r, rel=1e-6)
            assert sp["passed"] == (max(sp["roots"]) > 0)
            if sp["passed"]:
                assert sp["t"] == pytest.approx(min(t for t in sp["roots"] if t > 0))
        else:
            assert sp["roots"] is None and not sp["passed"]
        bx = o["box"]
        lo, hi = np.array(bx["min"]), np.array(bx["max"])
        for k, slab in enumerate(bx["slabs"]):
            assert not slab["parallel"]
            planes = sorted([(s + slab["enter"] * d)[k], (s + slab["exit"] * d)[k]])
            np.testing.assert_allclose(planes, [lo[k], hi[k]], atol=1e-9)
        assert bx["enter"] == max(sl["enter"] for sl in bx["slabs"])
        assert bx["exit"] == min(sl["exit"] for sl in bx["slabs"])
        assert bx["passed"] == (bx["enter"] <= bx["exit"] and bx["exit"] > 0)
        assert o["passed"] == (sp["passed"] and bx["passed"])
        # the tight volumes contain the geometry
        geo = next(i for i in items if i.label == o["label"]).geometry
        pts = geo.points()
        assert (np.linalg.norm(pts - centre, axis=1) <= r).all()
        assert ((pts >= lo) & (pts <= hi)).all()
        outcomes.add(o["passed"])
    assert outcomes == {True, False}


def test_cramer_ratios_and_the_hit_point(pb, lab_scene):
    """The four determinants are those of the 3×3 systems [d A B], [S A B], [d S B], [d A S];
    their ratios are the reported (t, u, v); p = ua + vb + wc = s + td, in world space the hit's
    location, and mathutils' intersect_ray_tri finds the same point."""
    view, items, _ = lab_scene
    lecture = pb.addon.lecture
    for name in ("Piece", "Sphere", "Cone"):
        r = lecture.report.pick_report(view, items, *centre_pixel(pb, view, name))
        tri = r["triangle"]
        assert tri["label"] == r["hit"]["label"]
        a, b, c = (np.array(tri[k]) for k in "abc")
        s, d = np.array(tri["start"]), np.array(tri["direction"])
        A, B, S = c - a, c - b, c - s
        np.testing.assert_allclose([tri["A"], tri["B"], tri["S"]], [A, B, S])
        for key, m in (("det", (d, A, B)), ("det_t", (S, A, B)), ("det_u", (d, S, B)),
                       ("det_v", (d, A, S))):
            assert tri[key] == pytest.approx(np.linalg.det(np.column_stack(m)), rel=1e-9, abs=1e-12)
        assert (tri["t"], tri["u"], tri["v"]) == (tri["det_t"] / tri["det"], tri["det_u"] / tri["det"],
                                                 tri["det_v"] / tri["det"])
        np.testing.assert_allclose(np.linalg.solve(np.column_stack((d, A, B)), S), [tri["t"], tri["u"], tri["v"]],
                                   rtol=1e-9, atol=1e-9)
        assert tri["w"] == pytest.approx(1 - tri["u"] - tri["v"]) and tri["inside"]
        assert min(tri["u"], tri["v"], tri["w"]) >= 0
        p = tri["u"] * a + tri["v"] * b + tri["w"] * c
        np.testing.assert_allclose(tri["point"], p, atol=1e-12)
        np.testing.assert_allclose(tri["point_ray"], p, atol=1e-9)
        np.testing.assert_allclose(tri["point_world"], r["hit"]["location"], atol=1e-9)
        np.testing.assert_allclose(r["hit"]["barycentric"], [tri["u"], tri["v"], tri["w"]], atol=1e-12)
        theirs = geometry.intersect_ray_tri(Vector(a), Vector(b), Vector(c), Vector(d), Vector(s), True)
        np.testing.assert_allclose(np.array(theirs), p, atol=1e-4)
        m = np.array(bpy.data.objects[tri["object"]].matrix_world)
        np.testing.assert_allclose(tri["a_world"], m[:3, :3] @ a + m[:3, 3], atol=1e-6)


def test_lecture_form_is_blender_form_converted(pb, lab_scene):
    """The lecture form is Blender's by the documented conversions: matrices transposed (with the
    z flip into and out of camera space), camera points and vectors with z negated, clip
    coordinates with depth in [0, 1]; everything in world and object space unchanged."""
    view, items, _ = lab_scene
    lecture, conv = pb.addon.lecture, pb.addon.conventions
    b = lecture.report.pick_report(view, items, *centre_pixel(pb, view, "Sphere"))
    lec = lecture.report.lecture_form(b)
    assert (b["conventions"], lec["conventions"]) == ("blender", "lecture")
    assert lecture.report.lecture_form(lec) == lec
    assert lecture.report.pick_report(view, items, *centre_pixel(pb, view, "Sphere"), conventions="lecture") == lec
    p_b = report_array(b["projection"]["matrix"])
    np.testing.assert_allclose(report_array(lec["projection"]["matrix"]), (conv.DEPTH_01 @ p_b @ F4).T)
    np.testing.assert_allclose(lec["camera"]["start"], report_array(b["camera"]["start"]) * [1, 1, -1])
    np.testing.assert_allclose(lec["camera"]["direction"], report_array(b["camera"]["direction"]) * [1, 1, -1])
    clip_b = report_array(b["camera"]["forward"]["clip"])
    np.testing.assert_allclose(lec["camera"]["forward"]["clip"], conv.lecture_clip_from_blender(clip_b), atol=1e-12)
    np.testing.assert_allclose(conv.lecture_clip_from_blender(clip_b), conv.DEPTH_01 @ clip_b)
    ndc_b, ndc_l = report_array(b["camera"]["forward"]["ndc"]), report_array(lec["camera"]["forward"]["ndc"])
    np.testing.assert_allclose(ndc_l[:2], ndc_b[:2], atol=1e-12)
    assert (ndc_b[2], ndc_l[2]) == (pytest.approx(-1.0), pytest.approx(0.0, abs=1e-12))  # near plane
    np.testing.assert_allclose(report_array(lec["view"]["matrix"]), (F4 @ report_array(b["view"]["matrix"])).T)
    np.testing.assert_allclose(report_array(lec["view"]["inverse"]), (report_array(b["view"]["inverse"]) @ F4).T)
    np.testing.assert_allclose(report_array(lec["view"]["R"]), (F3 @ report_array(b["view"]["R"])).T)
    for key in ("screen", "world_ray", "triangle", "hit", "hits", "bounds_passed", "mode"):
        assert lec[key] == b[key], key
    for o, ol in zip(b["objects"], lec["objects"], strict=True):
        assert {k: v for k, v in o.items() if k not in ("matrix_world", "inverse_world")} == \
               {k: v for k, v in ol.items() if k not in ("matrix_world", "inverse_world")}
    # the symmetric frustum: the slide's own matrix, and Blender's perspective_fovy
    pr = b["projection"]
    np.testing.assert_allclose(p_b, pb.addon.projection.perspective_fovy(pr["fovy"], pr["aspect"], pr["near"],
                                                                          pr["far"]), atol=1e-9)


def test_a_miss_an_empty_scene_and_a_zero_scale(pb, clean_scene):
    lecture = pb.addon.lecture
    cam = add_camera(clean_scene)
    bpy.ops.mesh.primitive_cube_add(location=(0, 0, 1))
    bpy.context.object.scale = (1, 0, 1)
    bpy.context.object.name = "Flat"
    bpy.context.view_layer.update()
    view, items = view_and_items(pb, clean_scene, cam)
    r = lecture.report.pick_report(view, items, 320, 200)
    assert r["hit"] is None and r["objects"] == [] and r["bounds_passed"] == []
    assert r["objects_skipped"] == [{"label": "Flat", "reason": "zero scale: M_world cannot be inverted"}]
    json.dumps(r, allow_nan=False)
    md = lecture.markdown.to_markdown(r)
    assert "Nothing hit." in md and "Flat: not tested" in md
    r = lecture.report.pick_report(view, [], 10, 10)
    assert r["hit"] is None and r["objects"] == [] and "No pickable object." in lecture.markdown.to_markdown(r)
    with pytest.raises(ValueError, match="mode"):
        lecture.report.pick_report(view, [], 10, 10, mode="nearest")


def test_parallel_slab_and_max_objects(pb, clean_scene):
    """An axis-aligned ray: the slabs it runs parallel to are (−∞, ∞) inside, flagged, None in
    the JSON; max_objects lists every object that passed and cuts the culled."""
    lecture = pb.addon.lecture
    for i in range(6):
        bpy.ops.mesh.primitive_cube_add(location=(4.0 * i, 0.0, 0.0), size=1.0)
    bpy.context.view_layer.update()
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    # a camera at (0, −10, 0) looking along +Y, exactly: rows u = x, v = z, and its +Z = −Y
    view_matrix = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, -10], [0, 0, 0, 1]])
    view = pb.addon.rays.View(pb.addon.projection.perspective_fovy(0.8, W / H, 0.1, 100.0), view_matrix, W, H)
    r = lecture.report.pick_report(view, items, W / 2, H / 2, max_objects=2)
    assert r["hit"]["object"] == "Cube" and len(r["objects"]) == 2 and r["objects_omitted"] == 4
    cube = r["objects"][0]
    x, y, z = cube["box"]["slabs"]
    assert x["parallel"] and z["parallel"] and x["inside"] and z["inside"] and not y["parallel"]
    assert x["enter"] is None and x["exit"] is None and cube["box"]["passed"]
    json.dumps(r, allow_nan=False)
    assert "(−∞, ∞): parallel, inside the slab" in lecture.markdown.to_markdown(r)


# --- the drag report ---------------------------------------------------------------------------

DRAG = [(300, 200), (330, 215), (370, 240), (420, 250), (470, 300), (630, 390), (20, 390)]


@pytest.fixture
def drag_setup(pb, clean_scene):
    cam = add_camera(clean_scene)
    obj = make_object("Suzanne", scale=(1.3, 1.3, 1.3))
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam)
    return obj, view


def world_rotation(obj):
    bpy.context.view_layer.update()
    m = np.array(obj.matrix_world)[:3, :3]
    return m / np.linalg.norm(m, axis=0)


def test_drag_report_is_the_slides_arcball(pb, drag_setup):
    """q, v, v_i × v_{i+1} and θ per pair as the slides compute them, the axis and angle as
    mathutils' rotation_difference, the applied camera axis the same rotation, its world axis by
    Rᵀ, its object axis the world axis in the object's frame at that moment; the total turns
    the object as its world matrix says."""
    obj, view = drag_setup
    lecture, dragging = pb.addon.lecture, pb.addon.blender.drag
    start_rot = world_rotation(obj)
    drag = dragging.ArcballDrag(obj, view, DRAG[0])
    for p in DRAG[1:]:
        drag.move(*p)
    r = lecture.report.drag_report(drag)
    json.dumps(r, allow_nan=False)
    assert r["object"] == obj.name and len(r["pairs"]) == len(DRAG) - 1 and r["steps_consistent"]
    r_view = np.array(view.view_matrix)[:3, :3]
    rot = Matrix(start_rot.tolist()).to_quaternion()  # the object's world rotation before each step
    for (p, q), pair in zip(pairwise(DRAG), r["pairs"], strict=True):
        np.testing.assert_allclose(pair["q_i"], [2 * p[0] / W - 1, 1 - 2 * p[1] / H])
        vi, vj = oracle.slide_vector(*p, W, H), oracle.slide_vector(*q, W, H)
        np.testing.assert_allclose(pair["v_i"], vi, atol=1e-6)
        np.testing.assert_allclose(pair["v_j"], vj, atol=1e-6)
        assert pair["rim_i"] == (pair["q_i"][0] ** 2 + pair["q_i"][1] ** 2 > 1)
        np.testing.assert_allclose(pair["cross"], np.cross(pair["v_i"], pair["v_j"]), atol=1e-15)
        theirs = Vector(pair["v_i"]).rotation_difference(Vector(pair["v_j"]))
        assert pair["angle"] == pytest.approx(theirs.angle, abs=1e-4)  # mathutils: float32
        assert pair["angle_degrees"] == pytest.approx(math.degrees(pair["angle"]))
        np.testing.assert_allclose(pair["axis"], np.array(theirs.axis), atol=1e-3)
        assert pair["consistent"]
        np.testing.assert_allclose(pair["axis_camera"], pair["axis"], atol=1e-9)
        assert pair["step_angle"] == pytest.approx(pair["angle"], abs=1e-9)
        np.testing.assert_allclose(pair["axis_world"], r_view.T @ np.array(pair["axis_camera"]), atol=1e-12)
        np.testing.assert_allclose(pair["axis_object"], np.array(rot.to_matrix()).T @ pair["axis_world"], atol=1e-5)
        rot = Quaternion(pair["axis_world"], pair["angle"]) @ rot
    assert any(p["rim_j"] for p in r["pairs"]) and not r["pairs"][0]["rim_i"]
    rim = next(p for p in r["pairs"] if p["rim_j"])
    assert rim["v_j"][2] == 0 and np.linalg.norm(rim["v_j"]) == pytest.approx(1)
    # the whole drag: the object's new world rotation is the total's, after the old one
    t = r["total"]
    turn = Quaternion(t["axis_world"], t["angle"]).to_matrix()
    np.testing.assert_allclose(world_rotation(obj), np.array(turn) @ start_rot, atol=2e-5)
    np.testing.assert_allclose(np.array(rot.to_matrix()), world_rotation(obj), atol=2e-5)
    np.testing.assert_allclose(t["axis_object"], start_rot.T @ np.array(t["axis_world"]), atol=1e-6)
    assert t["angle_object"] == pytest.approx(t["angle"])


def test_drag_lecture_form(pb, drag_setup):
    """In the slides' camera space (z into the screen) the rotation's axis is the cross product of
    the ball vectors written there (F v): (−a_x, −a_y, a_z), the rotation F R F; the lecture's
    M_view takes the world axis to it with the reflection's sign; the rest is unchanged."""
    obj, view = drag_setup
    lecture = pb.addon.lecture
    drag = pb.addon.blender.drag.ArcballDrag(obj, view, DRAG[0])
    for p in DRAG[1:4]:
        drag.move(*p)
    b = lecture.report.drag_report(drag)
    lec = lecture.report.lecture_form(b)
    assert lecture.report.drag_report(drag, conventions="lecture") == lec
    r_lec = report_array(lec["view_rotation"])
    for pb_, pl in zip(b["pairs"], lec["pairs"], strict=True):
        a_b, a_l = np.array(pb_["axis_camera"]), np.array(pl["axis_camera"])
        np.testing.assert_allclose(a_l, a_b * [-1, -1, 1])
        cross = np.cross(F3 @ pl["v_i"], F3 @ pl["v_j"])
        np.testing.assert_allclose(a_l, cross / np.linalg.norm(cross), atol=1e-9)
        rot_b = np.array(Quaternion(a_b, pb_["angle"]).to_matrix())
        rot_l = np.array(Quaternion(a_l, pl["angle"]).to_matrix())
        np.testing.assert_allclose(rot_l, F3 @ rot_b @ F3, atol=1e-6)
        np.testing.assert_allclose(a_l, -(np.array(pl["axis_world"]) @ r_lec), atol=1e-9)
        def same(pair):
            return {k: v for k, v in pair.items() if k != "axis_camera"}
        assert same(pb_) == same(pl)
    # the total as a quaternion: the same rotation seen in the lecture's frame, F R F
    q_b, q_l = Quaternion(b["total"]["quaternion_camera"]), Quaternion(lec["total"]["quaternion_camera"])
    np.testing.assert_allclose(np.array(q_l.to_matrix()), F3 @ np.array(q_b.to_matrix()) @ F3, atol=1e-6)
    np.testing.assert_allclose(lec["total"]["axis_camera"], np.array(q_l.axis), atol=1e-5)
    # a constraint axis is a direction: z negated, and perpendicular to the lecture's ball vectors
    drag.set_constraint(0)
    b = lecture.report.drag_report(drag)
    lec = lecture.report.lecture_form(b)
    a_b, a_l = np.array(b["constraint"]["axis_camera"]), np.array(lec["constraint"]["axis_camera"])
    np.testing.assert_allclose(a_l, a_b * [1, 1, -1])
    np.testing.assert_allclose(a_l, np.array([1.0, 0, 0]) @ r_lec, atol=1e-12)  # world X, row vectors
    for pair in lec["pairs"]:
        assert abs(np.dot(F3 @ pair["v_i"], a_l)) < 1e-9


def test_drag_constraint_and_shoemake(pb, drag_setup):
    obj, view = drag_setup
    lecture, dragging, ab = pb.addon.lecture, pb.addon.blender.drag, pb.addon.arcball
    drag = dragging.ArcballDrag(obj, view, DRAG[0])
    drag.set_constraint(2)
    for p in DRAG[1:4]:
        drag.move(*p)
    r = lecture.report.drag_report(drag)
    axis_c = np.array(r["constraint"]["axis_camera"])
    assert r["constraint"]["axis"] == "Z" and r["steps_consistent"]
    for pair in r["pairs"]:
        assert abs(np.dot(pair["v_i"], axis_c)) < 1e-9 and "v_i_ball" in pair
        z = np.sign(pair["axis_world"][2]) * np.array([0, 0, 1.0])
        np.testing.assert_allclose(pair["axis_world"], z, atol=1e-7)
    drag.restore()
    bpy.context.view_layer.update()
    geo = pb.addon.blender.meshes.read_geometry(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    drag = dragging.ArcballDrag(obj, view, DRAG[0], "shoemake", geo)
    for p in DRAG[1:4]:
        drag.move(*p)
    r = lecture.report.drag_report(drag)
    assert r["ball"] == "shoemake" and r["steps_consistent"] is None
    for pair in r["pairs"]:
        np.testing.assert_allclose(pair["v_i"], ab.ball_point(*pair["p_i"], drag.centre, drag.radius))
        assert pair["consistent"] is None
    q = ab.shoemake_quaternion(np.array(r["pairs"][0]["v_i"]), np.array(r["pairs"][-1]["v_j"]))
    axis, angle = ab.axis_angle(q)
    np.testing.assert_allclose(r["total"]["axis_camera"], axis, atol=1e-12)
    assert r["total"]["angle"] == pytest.approx(angle)
    assert "Shoemake's ball" in lecture.markdown.to_markdown(r)


# --- Markdown ------------------------------------------------------------------------------------

@pytest.mark.parametrize("conventions", ["both", "lecture", "blender"])
def test_markdown_has_every_step(pb, lab_scene, drag_setup, conventions):
    view, items, _ = lab_scene
    lecture = pb.addon.lecture
    pick = lecture.report.pick_report(view, items, *centre_pixel(pb, view, "Piece"))
    obj, drag_view = drag_setup  # (its camera and object join the same scene: the pick is done)
    drag = pb.addon.blender.drag.ArcballDrag(obj, drag_view, DRAG[0])
    for p in DRAG[1:]:
        drag.move(*p)
    dr = lecture.report.drag_report(drag)
    for report, headings in ((pick, lecture.markdown.PICK_HEADINGS), (dr, lecture.markdown.DRAG_HEADINGS)):
        md = lecture.markdown.to_markdown(report, conventions)
        for heading in headings:
            assert f"\n## {heading}\n" in md, heading
        assert not re.search(r"\b(nan|inf|infinity)\b", md, re.IGNORECASE)
        labelled = "*The slides' form" in md and "*Blender's form" in md
        assert labelled == (conventions == "both")
    md = lecture.markdown.to_markdown(pick, conventions)
    lec = lecture.report.lecture_form(pick)
    assert lecture.text.fmt(lec["projection"]["m11"]) in md and lecture.text.fmt(lec["triangle"]["det"]) in md
    for name in ("Piece", "Sphere", "Wall", "Cone"):
        assert f"### {name}: " in md
    if conventions != "blender":  # the lecture's start point: z = +n
        assert lecture.text.vec(lec["camera"]["start"]) in md
    if conventions != "lecture":
        assert lecture.text.vec(pick["camera"]["start"]) in md
    both = lecture.markdown.to_markdown([pick, dr], conventions)
    assert both.startswith("# Pickball: picking") and "# Pickball: the arcball drag" in both
    assert lecture.markdown.to_markdown(lec, "lecture") == lecture.markdown.to_markdown(pick, "lecture")
    if conventions != "lecture":
        with pytest.raises(ValueError, match="lecture's form"):
            lecture.markdown.to_markdown(lec, conventions)  # Blender's form cannot be made from it
    assert lecture.text.fmt(-0.0) == "0" and lecture.text.fmt(1 / 3) == "0.333333" and lecture.text.fmt(None) == "—"


# --- the panel and its operators ------------------------------------------------------------------

def draw_panel(pb, lecture):
    panel, display = pb.operators.panel, pb.operators.display
    wm = bpy.context.window_manager
    setattr(wm, display.CONVENTIONS_PROP, lecture)
    log = []
    panel.PICKBALL_PT_report.draw(SimpleNamespace(layout=Layout(log)), SimpleNamespace(window_manager=wm))
    texts = []  # a label's text, a panel's idname, "prop:NAME", "op:IDNAME"
    for kind, text, *_ in log:
        if kind == "panel":
            assert text not in texts, "panel idnames must be unique"
        texts.append(text if kind in ("label", "panel") else f"{kind}:{text}")
    return texts


def test_panel_draws_the_report_in_both_forms(pb, lab_scene, drag_setup):
    panel, reports, lecture = pb.operators.panel, pb.operators.reports, pb.addon.lecture
    display = pb.operators.display
    reports.clear()
    assert "Pick an object with the Pickball tool" in draw_panel(pb, True)
    view, items, _ = lab_scene
    pick = lecture.report.pick_report(view, items, *centre_pixel(pb, view, "Sphere"))
    obj, drag_view = drag_setup
    drag = pb.addon.blender.drag.ArcballDrag(obj, drag_view, DRAG[0])
    for p in DRAG[1:]:
        drag.move(*p)
    reports.remember_pick(pick)
    reports.record_drag(drag)
    assert reports.last_drag()["pairs"] == lecture.report.drag_report(drag)["pairs"]
    logs = {}
    for lecture_form in (True, False):
        log = logs[lecture_form] = draw_panel(pb, lecture_form)
        assert "op:pickball.report_copy" in log and "op:pickball.report_save" in log
        assert "Pick: Sphere" in log and any(x.startswith("Drag: ") for x in log)
        for title in panel.PICK_TITLES[:5] + panel.PICK_TITLES[6:]:
            assert title in log, title
        assert any(x.startswith(panel.PICK_TITLES[5] + ": ") for x in log)
        assert not [x for x in log if "nan" in x.lower()]
    form = lecture.report.lecture_form(pick)
    assert lecture.text.fmt(form["camera"]["start"][2], display.DIGITS) in logs[True]       # z = +n
    assert lecture.text.fmt(pick["camera"]["start"][2], display.DIGITS) in logs[False]      # z = −n
    reports.clear()
    assert reports.reports() == []


def test_copy_and_save_operators(pb, lab_scene, tmp_path):
    reports, lecture = pb.operators.reports, pb.addon.lecture
    reports.clear()
    target = tmp_path / "report.md"
    # no report yet: both say so and cancel, and write nothing
    assert bpy.ops.pickball.report_copy() == {"CANCELLED"}
    assert bpy.ops.pickball.report_save(filepath=str(target)) == {"CANCELLED"}
    assert not target.exists()
    view, items, _ = lab_scene
    pick = lecture.report.pick_report(view, items, *centre_pixel(pb, view, "Piece"))
    reports.remember_pick(pick)
    for conventions in ("both", "lecture", "blender"):
        assert bpy.ops.pickball.report_save(filepath=str(target), conventions=conventions) == {"FINISHED"}
        assert target.read_text(encoding="utf-8") == lecture.markdown.to_markdown(pick, conventions)
    with pytest.raises(RuntimeError, match="Cannot save the report"):
        bpy.ops.pickball.report_save(filepath=str(tmp_path / "no such folder" / "r.md"))
    # The clipboard: Blender in background mode has none (setting it does nothing, it reads back
    # empty), and the operator says so and cancels; with a UI it copies.
    result = bpy.ops.pickball.report_copy()
    if bpy.app.background:
        assert result == {"CANCELLED"} and bpy.context.window_manager.clipboard == ""
    else:
        assert result == {"FINISHED"} and bpy.context.window_manager.clipboard == lecture.markdown.to_markdown(pick)
    reports.clear()


def test_pick_operator_fills_the_panel_and_a_file_load_clears_it(pb):
    """The pickball.pick operator on a viewport a live UI drew: the panel's report is the pick's
    (the same ray: its hit is the selected object), and loading a file clears it."""
    from bpy_extras import view3d_utils

    reports = pb.operators.reports
    screen, area, region, rv3d = open_live_view("persp")
    assert reports.reports() == []
    cube = bpy.data.objects["Cube"]
    x, y = view3d_utils.location_3d_to_region_2d(region, rv3d, cube.matrix_world.translation)
    with bpy.context.temp_override(screen=screen, area=area, region=region):
        assert bpy.ops.pickball.pick(x=int(round(x)), y=int(round(y))) == {"FINISHED"}
    r = reports.last_pick()
    assert r["hit"]["object"] == "Cube" and cube.select_get()
    assert (r["screen"]["x_region"], r["screen"]["y_region"]) == (int(round(x)), int(round(y)))
    assert (r["screen"]["w"], r["screen"]["h"]) == (region.width, region.height)
    origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, (round(x), round(y)))
    direction = np.array(view3d_utils.region_2d_to_vector_3d(region, rv3d, (round(x), round(y))))
    d = np.array(r["world_ray"]["direction"])
    np.testing.assert_allclose(d / np.linalg.norm(d), direction, atol=5e-4)
    rel = np.array(r["world_ray"]["origin"]) - np.array(origin)
    assert np.linalg.norm(rel - direction * (rel @ direction)) < 1e-3
    bpy.ops.wm.read_homefile(use_empty=True)  # load_pre -> rotate.end_running -> reports.clear
    assert reports.reports() == []


def test_drag_session_fills_the_panel(pb, drag_setup):
    """A drag through the operator's session (stand-in events, as test_arcball drives it): when it
    ends, the panel holds its report; a press released without motion leaves none."""
    obj, view = drag_setup
    reports, rotate = pb.operators.reports, pb.operators.rotate

    context = drag_context(bpy.context.scene)
    reports.clear()
    s = rotate.DragSession(context, obj, None, view, (300, 280), "lecture", 3)
    s.handle(context, event("LEFTMOUSE", "RELEASE", 300, 280))
    s.end()
    assert reports.last_drag() is None
    s = rotate.DragSession(context, obj, None, view, (300, 280), "lecture", 3)
    for x, y in [(310, 285), (340, 300), (380, 330)]:
        s.handle(context, event("MOUSEMOVE", x=x, y=y))
    assert s.handle(context, event("LEFTMOUSE", "RELEASE", 380, 330)) == {"FINISHED"}
    s.end()
    r = reports.last_drag()
    assert r["object"] == obj.name and len(r["pairs"]) == 3
    np.testing.assert_allclose(r["points"][-1], [380, H - 330])
    rotate.end_running()
    assert reports.reports() == []


def test_panel_property_and_classes_come_and_go(pb):
    """The "Lecture conventions" switch lives on the WindowManager while the add-on is enabled;
    disabling removes it with the panel and operators, twice over."""
    import addon_utils
    module = "bl_ext.user_default.pickball"
    panel, reports, display = pb.operators.panel, pb.operators.reports, pb.operators.display
    classes = (*pb.operators.lecture.classes, *panel.classes)
    try:
        for _ in range(2):
            assert hasattr(bpy.types.WindowManager, display.CONVENTIONS_PROP)
            assert all(c.is_registered for c in classes)
            assert bpy.ops.pickball.report_save.idname() == "PICKBALL_OT_report_save"
            reports.remember_pick({"kind": "pick"})
            addon_utils.disable(module, default_set=True)
            assert not hasattr(bpy.types.WindowManager, display.CONVENTIONS_PROP)
            assert not any(c.is_registered for c in classes)
            assert reports.reports() == []
            addon_utils.enable(module, default_set=True)
    finally:
        if module not in bpy.context.preferences.addons:
            addon_utils.enable(module, default_set=True)
    assert getattr(bpy.context.window_manager, display.CONVENTIONS_PROP) is True
