# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture, live in the viewport (issue #12): what it draws (``addon/lecture/marks.py``) is
where Blender puts the things it stands for: the near plane where the camera's frame
(``Camera.view_frame``) or a viewport's rays (``view3d_utils``) meet the clip start, the ray's
start there, Scene.ray_cast's hit and its loop triangle split into u, v, w, each object's
bounding box at Blender's ``bound_box`` and its sphere as its report has it, the values of t on
Blender's ray; each step draws its own marks only; a drag's v_i and v_{i+1} on the hemisphere and
its axis and angle are the slides' arcball (``oracle``).  The toggle costs nothing while off,
goes with a file load and with the add-on, and the sidebar highlights the step's numbers."""

import math
import re
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from mathutils import Vector, geometry

import oracle
from oracle import report_array
from standins import Layout
from views import open_live_view, open_live_views, view_in

W, H = 800, 450
CLIP = 1.5


def number(text):
    """The last number in a label ("8. hit: Sphere, t = 6.509" -> 6.509)."""
    return float(re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)[-1])


@pytest.fixture
def scene(pb, clean_scene):
    """A turned, non-uniformly scaled cube and a UV sphere, a camera 1.5 from its near plane,
    an 800 × 450 image."""
    bpy.ops.mesh.primitive_cube_add(location=(-1.2, 0.5, 0.4), rotation=(0.3, -0.2, 0.5), scale=(1.0, 1.25, 0.8))
    bpy.context.object.name = "Cube"
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.6, 0.3, 0.7), radius=0.9)
    bpy.context.object.name = "Sphere"
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    clean_scene.collection.objects.link(cam)
    cam.data.clip_start, cam.data.clip_end = CLIP, 100.0
    cam.location = (2.5, -9.0, 4.0)
    cam.rotation_euler = (Vector((0.2, 0.4, 0.6)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    clean_scene.camera = cam
    r = clean_scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = W, H, 100
    bpy.context.view_layer.update()
    view = pb.addon.blender.views.view_from_camera(clean_scene, cam)
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    return SimpleNamespace(scene=clean_scene, cam=cam, view=view, items=items)


def blender_click(s, x_s, y_s):
    """Blender's own answers for the pixel (x_s, y_s) of the camera's image: the near plane's
    corners (its frame, ``view_frame``, scaled to the clip start), the point of the pixel on it,
    the direction D from the eye to it with camera depth 1, Scene.ray_cast's hit from the eye, the
    loop triangle of the polygon hit that the ray goes through, and t with hit = start + t·D."""
    cam = s.cam
    frame = [Vector(c) * (CLIP / -c.z) for c in cam.data.view_frame(scene=s.scene)]  # TR, BR, BL, TL
    tr, br, bl, tl = (cam.matrix_world @ c for c in frame)
    start = tl + (tr - tl) * (x_s / W) + (bl - tl) * (y_s / H)
    eye = cam.matrix_world.translation
    d = (start - eye) / CLIP
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ok, hit, _, index, obj, _ = s.scene.ray_cast(depsgraph, eye, (start - eye).normalized())
    tri = None
    if ok:
        me = obj.evaluated_get(depsgraph).data
        for lt in me.loop_triangles:
            corners = [obj.matrix_world @ me.vertices[i].co for i in lt.vertices]
            if lt.polygon_index == index and geometry.intersect_ray_tri(*corners, d, eye, True) is not None:
                tri = corners
    return SimpleNamespace(corners=[tl, tr, br, bl], start=start, eye=eye, d=d, hit=hit if ok else None,
                           obj=obj if ok else None, triangle=tri, t=(hit - start).dot(d) / d.dot(d) if ok else None)


def by_part(marks, part, obj=None):
    return [m for m in marks if m.part == part and (obj is None or m.obj == obj)]


def close(a, b, tol=1e-5):
    return np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=0, atol=tol)


def matches(points, wanted, tol=1e-5):
    """Every point is one of wanted and every one of wanted is among the points."""
    points, wanted = np.asarray(points, dtype=float), np.asarray(wanted, dtype=float)
    near = np.linalg.norm(points[:, None] - wanted[None], axis=-1) < tol
    return bool(near.any(axis=1).all() and near.any(axis=0).all())


def pick(pb, s, name):
    """The report of a click on the middle of the triangle Blender hits at ``name``'s centre (u,
    v, w near a third each), and Blender's answers there."""
    x_s, y_s = pb.addon.rays.project_to_screen(np.array(bpy.data.objects[name].matrix_world.translation), s.view)
    b = blender_click(s, x_s, y_s)
    x_s, y_s = pb.addon.rays.project_to_screen(np.array(sum(b.triangle, Vector()) / 3), s.view)
    report = pb.addon.lecture.report.pick_report(s.view, s.items, x_s, y_s)
    return report, blender_click(s, x_s, y_s)


def test_the_whole_pick_is_drawn_where_blender_puts_it(pb, scene):
    lecture = pb.addon.lecture
    marks_of, report_of = lecture.marks, lecture.report
    report, b = pick(pb, scene, "Sphere")
    lec = report_of.lecture_form(report)
    assert b.obj.name == "Sphere" == report["hit"]["object"]
    marks = marks_of.pick_marks(report, lec, marks_of.WHOLE)
    # the near plane: the camera's frame at the clip start; the ray's start: the pixel's point on it
    (plane,) = by_part(marks, "near plane")
    assert matches(plane.points, b.corners)
    (start,) = by_part(marks, "ray start")
    assert close(start.points[0], b.start)
    # the ray to Blender's hit, dashed beyond it along the same line; the hit point
    (ray,), (beyond,) = by_part(marks, "ray"), by_part(marks, "ray beyond")
    assert close(ray.points, [b.start, b.hit]) and ray.step == 8
    along = beyond.points - np.array(b.hit)
    d = np.array(b.d) / b.d.length
    assert np.allclose(np.linalg.norm(np.cross(along, d), axis=1), 0.0, atol=1e-5) and (along @ d > -1e-6).all()
    assert close(by_part(marks, "hit point")[0].points[0], b.hit)
    # the hit triangle: Blender's loop triangle, split at the hit into (p,b,c), (p,c,a), (p,a,b),
    # each the area of its weight (the slide's u, v, w of Blender's points, mathutils' areas)
    tri = report["triangle"]
    a, bb, c = (Vector(tri[k]) for k in ("a_world", "b_world", "c_world"))
    assert matches([a, bb, c], b.triangle)
    whole = geometry.area_tri(a, bb, c)
    for name, part, style in (("u", (b.hit, bb, c), lecture.style.U_COL), ("v", (b.hit, c, a), lecture.style.V_COL),
                              ("w", (b.hit, a, bb), lecture.style.W_COL)):
        (m,) = by_part(marks, name)
        assert m.kind == marks_of.TRIS and m.colour == lecture.style.tint(style) and close(m.points, part)
        assert math.isclose(geometry.area_tri(*part) / whole, tri[name], rel_tol=1e-4)
    # the labels' t: Blender's, where the ray meets the volumes and the hit
    (hit_label,) = by_part(marks, "hit label")
    assert math.isclose(number(hit_label.text), b.t, rel_tol=5e-4) and close(hit_label.points[0], b.hit)
    (bary,) = by_part(marks, "barycentric label")
    assert [number(x) for x in re.findall(r"[tuvw] = [-\d.e]+", bary.text)] == pytest.approx(
        [b.t, tri["u"], tri["v"], tri["w"]], rel=2e-3)
    sphere = bpy.data.objects["Sphere"]
    obj = next(o for o in report["objects"] if o["label"] == "Sphere")
    centre_w, r = sphere.matrix_world @ Vector(obj["sphere"]["centre"]), obj["sphere"]["radius"]
    assert max((v.co - Vector(obj["sphere"]["centre"])).length for v in sphere.data.vertices) <= r * (1 + 1e-6)
    f = b.start - centre_w  # |start + t d − centre|² = r²: the sphere's smaller root (it is not scaled)
    qa, qb, qc = b.d.dot(b.d), 2 * f.dot(b.d), f.dot(f) - r * r
    t_sphere = (-qb - math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    (label,) = by_part(marks, "sphere t label", "Sphere")
    assert math.isclose(number(label.text), t_sphere, rel_tol=5e-4)
    assert close(label.points[0], b.start + t_sphere * b.d, 1e-4)


def test_bounding_volumes_are_the_reports_and_blenders(pb, scene):
    """Each object's box is Blender's bound_box in the world, its sphere's outline lies on its
    report's sphere (which holds every vertex) where the eye's rays graze it, from a point (a
    perspective view) or from infinitely far (an orthographic one); passed volumes in the passed
    colour."""
    lecture = pb.addon.lecture
    marks_of = lecture.marks
    report, _ = pick(pb, scene, "Sphere")
    eyes = [marks_of.Eye(point=np.array([3.0, -7.0, 6.0]), up=np.array([0.0, 0.0, 1.0])),
            marks_of.Eye(towards=np.array([0.3, -0.8, 0.52]) / np.linalg.norm([0.3, -0.8, 0.52]),
                         up=np.array([0.0, 0.0, 1.0]))]
    for eye in eyes:
        marks = marks_of.pick_marks(report, step=6, eye=eye)
        for obj in report["objects"]:
            ob = bpy.data.objects[obj["label"]]
            # the box: its seen edges join corners of Blender's bound_box, its hidden ones (dashed)
            # lie along its edges; between them all twelve edges
            corners = np.array([ob.matrix_world @ Vector(c) for c in ob.bound_box])
            box_edges = [(corners[i], corners[j]) for i in range(8) for j in range(i + 1, 8)
                         if sum(a != b for a, b in zip(ob.bound_box[i], ob.bound_box[j], strict=True)) == 1]
            solid = np.concatenate([m.points for m in by_part(marks, "box", ob.name)] or [np.empty((0, 3))])
            hidden = np.concatenate([m.points for m in by_part(marks, "box hidden", ob.name)] or [np.empty((0, 3))])
            assert np.linalg.norm(solid[:, None] - corners[None], axis=-1).min(axis=1).max() < 1e-5
            for p in hidden:
                assert min(np.linalg.norm(np.cross(p - a, b - a)) / np.linalg.norm(b - a) for a, b in box_edges) < 1e-5
            assert len(solid) // 2 + len(hidden) // (2 * marks_of.BOX_DASHES) == 12
            inv = np.array(ob.matrix_world.inverted())
            (outline,) = by_part(marks, "sphere", ob.name)
            local = outline.points @ inv[:3, :3].T + inv[:3, 3]
            c, r = report_array(obj["sphere"]["centre"]), obj["sphere"]["radius"]
            assert np.allclose(np.linalg.norm(local - c, axis=1), r, rtol=1e-6)  # (mathutils' inverse: float32)
            assert max((v.co - Vector(c)).length for v in ob.data.vertices) <= r * (1 + 1e-6)
            if eye.point is not None:  # grazing: the ray from the eye is at right angles to the radius
                to_eye = local - (inv[:3, :3] @ eye.point + inv[:3, 3])
            else:
                to_eye = np.broadcast_to(inv[:3, :3] @ eye.towards, local.shape)
            assert np.allclose(np.einsum("ij,ij->i", local - c, to_eye), 0.0, atol=1e-5 * (1 + np.abs(to_eye).max()))
            want = lecture.style.PASS if obj["sphere"]["passed"] else lecture.style.FAIL
            assert outline.colour == want


def test_each_step_draws_only_its_own(pb, scene):
    """Steps 1 to 8, each only its own marks (and what its slide adds); together they hold every
    part the whole pick draws; the numbers are those of the form asked for."""
    lecture = pb.addon.lecture
    marks_of = lecture.marks
    report, b = pick(pb, scene, "Sphere")
    lec = lecture.report.lecture_form(report)
    adds = {1: {"near plane", "screen point", "clicked pixel"}, 2: {"ndc axes", "ndc point"},
            3: {"frustum", "direction", "eye", "ray start"}, 4: {"world ray", "camera axis u", "camera axis n"},
            5: {"object axes", "object origin"}, 6: {"sphere", "box", "sphere t", "verdict"},
            7: {"u", "v", "w", "triangle"}, 8: {"ray", "ray beyond", "hit point", "hit label"}}
    every = set()
    for k in range(1, 9):
        marks = marks_of.pick_marks(report, lec, k)
        assert {m.step for m in marks} == {k}
        parts = {m.part for m in marks}
        assert adds[k] <= parts, (k, adds[k] - parts)
        every |= parts
    assert {m.part for m in marks_of.pick_marks(report, lec)} <= every
    cam = scene.cam
    # step 3: the frustum from the eye (the camera's origin) to the near plane's corners
    (frustum,) = by_part(marks_of.pick_marks(report, lec, 3), "frustum")
    assert matches(frustum.points, [b.eye, *b.corners])
    # step 4: the camera's axes from EYE: u, v its x and y, n as the form has it (the slides' n
    # looks ahead: the camera's −z; Blender's its +z)
    for form, sign in ((lec, -1.0), (report, 1.0)):
        marks = marks_of.pick_marks(report, form, 4)
        for name, col in (("u", 0), ("v", 1), ("n", 2)):
            (axis,) = by_part(marks, f"camera axis {name}")
            d = axis.points[1] - axis.points[0]
            want = np.array(cam.matrix_world.to_3x3().col[col]) * (sign if name == "n" else 1.0)
            assert close(axis.points[0], b.eye) and close(d / np.linalg.norm(d), want, 1e-6)
    # step 5: each object's origin, and axes along its own
    marks = marks_of.pick_marks(report, lec, 5)
    for obj in report["objects"]:
        ob = bpy.data.objects[obj["label"]]
        (origin,) = by_part(marks, "object origin", ob.name)
        assert close(origin.points[0], ob.matrix_world.translation)
        (axes,) = by_part(marks, "object axes", ob.name)
        for k in range(3):
            d = axes.points[2 * k + 1] - axes.points[2 * k]
            col = np.array(ob.matrix_world.to_3x3().col[k])
            assert close(np.cross(d, col), 0.0, 1e-6) and d @ col > 0
    # step 3's label: (x_c, y_c, n) with z = +n in the slides' form, (x_c, y_c, −n) = ... −n in Blender's
    for form, z in ((lec, CLIP), (report, -CLIP)):
        (label,) = by_part(marks_of.pick_marks(report, form, 3), "ray start label")
        assert number(label.text) == pytest.approx(z)
    # the clicked pixel's cross: in the clicked region only, at (x_s, y_s)
    (cross,) = by_part(marks_of.pick_marks(report, lec, 1), "clicked pixel")
    assert cross.where == marks_of.ACTION and cross.screen
    assert close(cross.points.mean(axis=0), (report["screen"]["x_s"], report["screen"]["y_s"]), 1e-9)
    with pytest.raises(ValueError):
        marks_of.pick_marks(report, lec, 9)
    with pytest.raises(ValueError):
        marks_of.pick_marks(lec, lec, 1)  # the shapes come from Blender's form


def test_a_miss_and_a_box_mode_pick_are_drawn(pb, scene):
    """Nothing hit: the ray to the end, "nothing hit"; a mode without triangles: no u, v, w."""
    marks_of, report_of = pb.addon.lecture.marks, pb.addon.lecture.report
    miss = report_of.pick_report(scene.view, scene.items, 2.0, 2.0)
    assert miss["hit"] is None
    for k in range(9):
        marks = marks_of.pick_marks(miss, step=k)
        assert not by_part(marks, "hit point") and not by_part(marks, "u")
    assert any("nothing hit" in m.text for m in marks_of.pick_marks(miss, step=8))
    x_s, y_s = pb.addon.rays.project_to_screen(np.array(bpy.data.objects["Sphere"].matrix_world.translation),
                                               scene.view)
    box = report_of.pick_report(scene.view, scene.items, x_s, y_s, "box")
    marks = marks_of.pick_marks(box)
    assert by_part(marks, "hit point") and not by_part(marks, "u") and not by_part(marks, "sphere")


def test_live_viewport_near_plane_is_view3d_utils(pb):
    """On regions a live UI drew: after ``pickball.pick`` with the lecture on, the near plane's
    corners are where the region's corner rays (view3d_utils) meet its clip start: for a
    perspective view the eye's ray at depth n, for an orthographic one
    ``region_2d_to_origin_3d`` itself (Blender's origin is on the near plane there); the ray's
    start likewise at the clicked point."""
    from bpy_extras import view3d_utils
    screen, views = open_live_views()
    wm = bpy.context.window_manager
    wm.pickball_show_lecture = True
    reports, marks_of = pb.operators.reports, pb.addon.lecture.marks
    try:
        kinds = set()
        for rec in views:
            if rec["view_perspective"] == "CAMERA":
                continue
            area, region, rv3d = view_in(screen, rec)
            x, y = region.width // 3, region.height // 2
            with bpy.context.temp_override(screen=screen, area=area, region=region):
                # (a click on nothing with nothing to deselect is no undo step: CANCELLED; the
                # lecture draws its ray all the same)
                assert bpy.ops.pickball.pick(x=x, y=y) in ({"FINISHED"}, {"CANCELLED"})
            report = reports.last_pick()
            assert not callable(reports._last["pick"])  # with the lecture on, made with the pick
            marks = marks_of.pick_marks(report)
            persp = rv3d.is_perspective
            forward = -(rv3d.view_matrix.inverted().to_3x3() @ Vector((0.0, 0.0, 1.0)))

            def on_near(coord, persp=persp, rv3d=rv3d, region=region, forward=forward, rec=rec):
                origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, coord)
                if not persp:
                    return origin
                v = view3d_utils.region_2d_to_vector_3d(region, rv3d, coord)
                return origin + v * (rec["clip_start"] / v.dot(forward))
            corners = [on_near(c) for c in ((0, region.height), (region.width, region.height), (region.width, 0),
                                            (0, 0))]
            (plane,) = by_part(marks, "near plane")
            scale = max(1.0, max(c.length for c in corners))
            assert matches(plane.points, corners, 2e-4 * scale), rec["name"]
            (start,) = by_part(marks, "ray start")
            assert close(start.points[0], on_near((x, y)), 2e-4 * scale), rec["name"]
            kinds.add(persp)
        assert kinds == {True, False}
    finally:
        wm.pickball_show_lecture = False
        bpy.ops.wm.read_homefile(use_empty=True)


# --- the drag ----------------------------------------------------------------------------------

DRAG = [(300, 200), (330, 215), (370, 240), (420, 250), (470, 300)]


def shoemake_vector(x, y, centre, radius):
    """Shoemake's ball point for screen (x, y) (y down): q the offset from the ball's centre in
    radii (y up), v = (q_x, q_y, √(1 − |q|²)), onto the rim outside it."""
    qx, qy = (x - centre[0]) / radius, (centre[1] - y) / radius
    if qx * qx + qy * qy > 1:
        return Vector((qx, qy, 0.0)).normalized()
    return Vector((qx, qy, math.sqrt(1 - qx * qx - qy * qy)))


@pytest.mark.parametrize("ball", ["lecture", "shoemake"])
def test_drag_marks_are_the_slides_arcball(pb, scene, ball):
    """The ball in the dragged region: the lecture's the ellipse inscribed in the w × h screen,
    Shoemake's the circle on the object; v_i and v_{i+1} on the hemisphere around the object in the
    others (its origin + size · Rᵀ v, v by the slides' formula); the axis through the origin and
    the accumulated angle as the slides' pairs compose them (mathutils)."""
    marks_of = pb.addon.lecture.marks
    obj = bpy.data.objects["Cube"]
    drag = pb.addon.blender.drag.ArcballDrag(obj, scene.view, DRAG[0], ball)
    for p in DRAG[1:]:
        drag.move(*p)
    origin = obj.matrix_world.translation.copy()  # (a turn keeps it)
    marks = pb.operators.lecture._live_drag(drag)
    size = max([0.25] + [(obj.matrix_world @ Vector(c) - origin).length for c in obj.bound_box])
    r_view = np.asarray(scene.view.view_matrix, dtype=float)[:3, :3]  # world -> camera
    (rim,) = by_part(marks, "ball rim")
    assert rim.where == marks_of.ACTION and rim.screen
    if ball == "lecture":
        q = (rim.points - [W / 2, H / 2]) / [W / 2, H / 2]
        assert np.allclose(np.hypot(*q.T), 1.0)
        vs = [oracle.slide_vector(x, y, W, H) for x, y in DRAG]
        total = None
        for v0, v1 in zip(vs[:-1], vs[1:], strict=True):
            step = v0.rotation_difference(v1)
            total = step if total is None else step @ total
        axis_c, angle = total.to_axis_angle()
    else:
        centre = pb.addon.rays.project_to_screen(np.array(origin), scene.view)
        assert np.allclose(np.linalg.norm(rim.points - centre, axis=1), drag.radius)
        # Shoemake's ball: the slides' projection onto the unit ball, of the circle's square
        vs = [shoemake_vector(x, y, centre, drag.radius) for x, y in DRAG]
        axis_c, angle = vs[0].rotation_difference(vs[-1]).to_axis_angle()
        angle *= 2.0  # the quaternion from the start to here: twice the arc, as Shoemake (1992) has it
    for name, v in (("v_i", vs[-2]), ("v_i+1", vs[-1])):
        (dot,) = by_part(marks, name)
        assert dot.where == marks_of.OTHERS
        assert close(dot.points[0], np.array(origin) + size * (r_view.T @ np.array(v)), 1e-5)
    (axis,) = by_part(marks, "axis")
    d = axis.points[1] - axis.points[0]
    want = r_view.T @ np.array(axis_c)
    assert close(np.cross(d / np.linalg.norm(d), want / np.linalg.norm(want)), 0.0, 1e-4) and d @ want > 0
    assert np.linalg.norm(np.cross(np.array(origin) - axis.points[0], d)) < 1e-6 * np.linalg.norm(d)
    (label,) = by_part(marks, "angle label")
    degrees = math.degrees(angle)  # written to 3 significant digits
    last_digit = 10 ** (math.floor(math.log10(degrees)) - 2)
    assert number(label.text.rstrip("°")) == pytest.approx(degrees, abs=0.5 * last_digit)
    assert all(m.where == marks_of.OTHERS for m in by_part(marks, "hemisphere"))


# --- the toggle, its cost and its exits ------------------------------------------------------------

def click_in_live_view(pb):
    from bpy_extras import view3d_utils
    screen, area, region, _ = open_live_view()
    cube = bpy.data.objects["Cube"]
    x, y = view3d_utils.location_3d_to_region_2d(region, area.spaces.active.region_3d, cube.matrix_world.translation)

    def click():
        with bpy.context.temp_override(screen=screen, area=area, region=region):
            assert bpy.ops.pickball.pick(x=int(round(x)), y=int(round(y))) == {"FINISHED"}
    return click


def test_off_it_costs_nothing_on_it_makes_the_report_with_the_pick(pb):
    lecture, reports, draw = pb.operators.lecture, pb.operators.reports, pb.operators.lecture_draw
    prop = bpy.types.WindowManager.bl_rna.properties["pickball_show_lecture"]
    assert prop.name == "Show the lecture in the viewport" and prop.default is False
    click = click_in_live_view(pb)
    wm = bpy.context.window_manager  # (the file's)
    try:
        assert wm.pickball_show_lecture is False
        click()
        # off: the report is a recipe, not made; no one heard of the pick; no handler, no drawing
        assert callable(reports._last["pick"]) and reports._watcher["fn"] is None
        assert draw.handlers() == [] and draw.drawn == {} and not pb.operators.overlay._give_way["on"]
        wm.pickball_show_lecture = True
        assert lecture.is_on() and reports._watcher["fn"] is not None and pb.operators.overlay._give_way["on"]
        assert draw.handlers() == []  # never a draw handler in background mode
        click()
        assert not callable(reports._last["pick"])  # made with the pick: the viewport writes its numbers
        assert lecture._source()[0][0] == "pick"
        wm.pickball_show_lecture = False
        assert not lecture.is_on() and reports._watcher["fn"] is None and not pb.operators.overlay._give_way["on"]
        # a file load turns it off (and a file saying on is read as off)
        wm.pickball_show_lecture = True
        bpy.ops.wm.read_homefile(use_empty=True)
        assert not bpy.context.window_manager.pickball_show_lecture and not lecture.is_on()
        assert reports._watcher["fn"] is None
    finally:
        bpy.context.window_manager.pickball_show_lecture = False
        bpy.ops.wm.read_homefile(use_empty=True)


def test_the_toggle_goes_with_the_add_on(pb):
    import addon_utils
    module = "bl_ext.user_default.pickball"
    try:
        for _ in range(2):
            bpy.context.window_manager.pickball_show_lecture = True
            bpy.context.window_manager.pickball_lecture_step = 4
            addon_utils.disable(module, default_set=True)
            assert not hasattr(bpy.types.WindowManager, "pickball_show_lecture")
            assert pb.operators.reports._watcher["fn"] is None and pb.operators.lecture_draw.handlers() == []
            addon_utils.enable(module, default_set=True)
            wm = bpy.context.window_manager
            assert wm.pickball_show_lecture is False and wm.pickball_lecture_step == 0  # on again: off
    finally:
        if module not in bpy.context.preferences.addons:
            addon_utils.enable(module, default_set=True)
        bpy.context.window_manager.pickball_show_lecture = False


def test_step_buttons(pb):
    wm = bpy.context.window_manager
    wm.pickball_lecture_step = 0
    seen = []
    for _ in range(9):
        assert bpy.ops.pickball.lecture_step(action="NEXT") == {"FINISHED"}
        seen.append(wm.pickball_lecture_step)
    assert seen == [1, 2, 3, 4, 5, 6, 7, 8, 1]
    bpy.ops.pickball.lecture_step(action="PREVIOUS")
    bpy.ops.pickball.lecture_step(action="PREVIOUS")
    assert wm.pickball_lecture_step == 7
    bpy.ops.pickball.lecture_step(action="SET", step=0)
    bpy.ops.pickball.lecture_step(action="PREVIOUS")
    assert wm.pickball_lecture_step == 8
    bpy.ops.pickball.lecture_step(action="SET", step=0)
    assert wm.pickball_lecture_step == 0


# --- the sidebar and the tool's header -------------------------------------------------------------

def draw(panel_class, wm):
    log = []
    panel_class.draw(SimpleNamespace(layout=Layout(log)),
                     SimpleNamespace(window_manager=wm, preferences=bpy.context.preferences))
    return log


def test_the_panels_highlight_the_steps_numbers(pb, scene):
    """With the lecture on at step k, its panel shows step k's numbers in the alert colour, in the
    form the report panel's switch says, and the report panel marks that step's section; the tool's
    header has the toggle."""
    lecture, panel, reports = pb.operators.lecture, pb.operators.panel, pb.operators.reports
    display = pb.operators.display
    report, b = pick(pb, scene, "Sphere")
    wm = bpy.context.window_manager
    reports.remember_pick(report)
    try:
        wm.pickball_show_lecture = False
        log = draw(lecture.PICKBALL_PT_lecture, wm)
        student_rows = []
        pb.operators.student.draw(Layout(student_rows), SimpleNamespace(preferences=bpy.context.preferences))
        # off: the toggle, and the student file's rows (the tool runs its steps, lecture or not), alone
        assert log == [("prop", "pickball_show_lecture", False, "HIDE_ON"), *student_rows]
        wm.pickball_show_lecture = True
        for form_on in (True, False):
            setattr(wm, display.CONVENTIONS_PROP, form_on)
            for k in range(1, 9):
                wm.pickball_lecture_step = k
                log = draw(lecture.PICKBALL_PT_lecture, wm)
                lit = [text for kind, text, alert, _ in log if kind == "label" and alert]
                steps = [d for kind, idname, _, d in log if kind == "op" and idname == "pickball.lecture_step"]
                assert steps.count(True) == 1  # the step's button pressed (and the whole pick's not)
                if k == 1:
                    assert pb.addon.lecture.text.fmt(report["screen"]["x_s"], display.DIGITS) in " ".join(lit)
                if k == 3:  # the start's z: +n in the slides' form, −n in Blender's
                    z = pb.addon.lecture.text.fmt(CLIP if form_on else -CLIP, display.DIGITS)
                    assert any(t.endswith(f", {z})") for t in lit), lit
                if k == 8:
                    assert "Sphere" in lit and pb.addon.lecture.text.fmt(report["hit"]["t"], display.DIGITS) in lit
                marked = [text for kind, text, _, icon in draw(panel.PICKBALL_PT_report, wm)
                          if kind == "label" and icon == display.MARK]
                assert marked == [panel.PICK_TITLES[i] if i != 5 else marked[0]
                                  for i in panel.STEP_SECTIONS[k] if i != 3 or k != 2], (k, marked)
        wm.pickball_lecture_step = 0
        assert not [x for x in draw(panel.PICKBALL_PT_report, wm) if x[3] == display.MARK]
        # the tool's header: the arcball's options and the toggle
        log = []
        props = SimpleNamespace(ball="lecture", mode="exact")
        pb.operators.tool.PICKBALL_WT_tool.draw_settings(
            SimpleNamespace(window_manager=wm), Layout(log), SimpleNamespace(operator_properties=lambda _: props))
        assert [x[1] for x in log if x[0] == "prop"] == ["ball", "mode", "pickball_show_lecture"]
    finally:
        wm.pickball_show_lecture = False
        wm.pickball_lecture_step = 0
        reports.clear()
