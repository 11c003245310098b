# SPDX-License-Identifier: GPL-3.0-or-later
"""Issue #5's demo: the Utah teapot (``addon/lecture/teapot.py``) and ``scripts/demo.py``, the README's
main command, run as a user runs it (Blender as a Python module: ``python scripts/demo.py``; a
blender binary: ``blender --background --python scripts/demo.py -- ...``, under a private Xvfb
when there is no display, so that Workbench can render the figures)."""

import json
import math
import os
import runpy
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

import commands

REPO = Path(__file__).resolve().parent.parent
DEMO = REPO / "scripts" / "demo.py"
BINARY = bool(bpy.app.binary_path) and not getattr(bpy.app, "is_module", False) \
    and Path(bpy.app.binary_path).name.startswith("blender")


# --- the teapot data and its tessellation ------------------------------------------------------

def test_newell_data_counts(pb):
    t = pb.addon.lecture.teapot
    assert t.PATCHES.shape == (32, 16)
    assert t.VERTICES.shape == (306, 3)
    assert t.PATCHES.min() == 0 and t.PATCHES.max() == 305
    # four points of the distributed data belong to no patch (the knob's pole, nudged)
    assert sorted(set(range(306)) - set(t.PATCHES.ravel().tolist())) == [204, 205, 215, 222]
    assert sorted(i for part in t.PARTS.values() for i in part) == list(range(32))


def _key(points):
    return sorted(map(tuple, np.round(points, 6)))


def test_newell_data_is_symmetric(pb):
    """A typo in the 306 points or the 512 indices would break the teapot's symmetries: every
    patch has a mirror image in y = 0, and the round parts map onto themselves turned by 90°."""
    t = pb.addon.lecture.teapot
    cp = t.control_points().reshape(32, 16, 3)
    keys = [_key(c) for c in cp]
    mirror = np.diag([1.0, -1.0, 1.0])
    assert all(_key(c @ mirror.T) in keys for c in cp)
    quarter = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    round_parts = [p for name in ("rim", "body", "lid", "bottom") for p in t.PARTS[name]]
    assert all(_key(cp[p] @ quarter.T) in keys for p in round_parts)


def test_patch_corners_are_corner_control_points(pb):
    t = pb.addon.lecture.teapot
    for p in range(32):
        cp = t.control_points(p)
        for (u, v), (i, j) in (((0, 0), (0, 0)), ((1, 0), (3, 0)), ((0, 1), (0, 3)), ((1, 1), (3, 3))):
            np.testing.assert_allclose(t.evaluate(p, u, v), cp[i, j], atol=1e-12)
    g = t.grid(5)
    np.testing.assert_allclose(g[:, 0, 0], t.control_points()[:, 0, 0], atol=1e-12)
    np.testing.assert_allclose(g[:, -1, -1], t.control_points()[:, 3, 3], atol=1e-12)


def _de_casteljau(points, s):
    points = np.asarray(points, dtype=float)
    while len(points) > 1:
        points = (1.0 - s) * points[:-1] + s * points[1:]
    return points[0]


def test_patch_evaluation_is_de_casteljaus(pb, rng):
    """The Bernstein sum against an independent evaluation: de Casteljau along v in each row,
    then along u."""
    t = pb.addon.lecture.teapot
    np.testing.assert_allclose(t.bernstein(rng.random(50)).sum(axis=-1), 1.0, atol=1e-14)
    for _ in range(40):
        p, u, v = int(rng.integers(32)), float(rng.random()), float(rng.random())
        cp = t.control_points(p)
        rows = [_de_casteljau(cp[i], v) for i in range(4)]
        np.testing.assert_allclose(t.evaluate(p, u, v), _de_casteljau(rows, u), atol=1e-12)


@pytest.mark.parametrize("n", [2, 6, 10])
def test_tessellation_is_closed_enough(pb, n):
    """Welded: every edge joins two faces except along the six open rims the data has (the
    body's rim and the lid's edge, 4 patches × n edges each; both ends of the handle and of the
    spout, 2 patches × n each); every face wound outwards, consistently (a shared edge is crossed
    both ways)."""
    t = pb.addon.lecture.teapot
    m = t.tessellate(n)
    assert len(m.quads) + len(m.triangles) == 32 * n * n  # a pole cell is a triangle, none vanish
    assert len(m.triangles) == 8 * n                       # lid and bottom: 4 patches × n cells each
    faces = [list(f) for f in m.quads] + [list(f) for f in m.triangles]
    directed = {}
    for f in faces:
        assert len(set(f)) == len(f)
        for a, b in zip(f, f[1:] + f[:1], strict=True):
            assert (a, b) not in directed, "an edge crossed twice the same way: inconsistent winding"
            directed[(a, b)] = True
    undirected = {}
    for a, b in directed:
        undirected.setdefault((min(a, b), max(a, b)), []).append((a, b))
    assert all(len(v) in (1, 2) for v in undirected.values())
    boundary = [e for e, v in undirected.items() if len(v) == 1]
    assert len(boundary) == 16 * n
    assert len(m.boundary_edges()) == len(boundary)
    # the boundary is closed loops: every boundary vertex on exactly two boundary edges
    degree = {}
    for a, b in boundary:
        degree[a] = degree.get(a, 0) + 1
        degree[b] = degree.get(b, 0) + 1
    assert set(degree.values()) == {2}
    loops, seen = 0, set()
    for start in degree:
        if start in seen:
            continue
        loops += 1
        stack = [start]
        while stack:
            x = stack.pop()
            if x in seen:
                continue
            seen.add(x)
            stack += [b if a == x else a for a, b in boundary if x in (a, b)]
    assert loops == 6
    # no degenerate face; outward: a positive enclosed volume, about the teapot's (≈ 25.7)
    tri = m.triangulated()
    v = m.vertices
    area = np.linalg.norm(np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]), axis=1)
    assert area.min() > 0.0
    volume = t.signed_volume(v, m.quads, m.triangles)
    assert 20.0 < volume < 28.0


def test_tessellation_bounds_and_up_axis(pb):
    """Newell's teapot stands on z = 0 with its knob at z = 3.15 (z up, as Blender), the spout
    towards +x (tip at x ≈ 3.43), the handle towards −x (x = −3), 4 wide in y."""
    t = pb.addon.lecture.teapot
    lo, hi = t.extent()
    np.testing.assert_allclose(lo, [-3.0, -2.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(hi, [3.434, 2.0, 3.15], atol=2e-3)
    m = t.tessellate(8)
    assert m.vertices[:, 2].min() == pytest.approx(0.0, abs=1e-9)
    assert m.vertices[:, 2].max() == pytest.approx(3.15, abs=1e-9)
    # outward normals: the bottom's point down, the body's point away from the axis
    v = m.vertices
    faces = np.concatenate([m.quads[:, :3], m.triangles])
    patches = m.face_patch
    n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    c = v[faces].mean(axis=1)
    bottom = np.isin(patches, list(t.PARTS["bottom"]))
    assert bottom.sum() == 4 * 8 * 8 and (n[bottom, 2] < 0).mean() > 0.95
    body = np.isin(patches, list(t.PARTS["body"]))
    assert body.sum() == 8 * 8 * 8 and ((n[body, :2] * c[body, :2]).sum(axis=1) > 0).all()


def test_teapot_mesh_in_blender(pb, clean_scene):
    """The tessellation as a Blender mesh (foreach_set, as the demo makes it): valid as it is,
    and Blender's own ray cast hits it where Pickball's does."""
    t = pb.addon.lecture.teapot
    m = t.tessellate(6)
    start, _total, corners = m.loops()
    mesh, corrected = pb.addon.blender.meshes.new_mesh("Teapot", m.vertices, start, corners)  # as the demo makes it
    assert not corrected, "the teapot's faces needed Blender's corrections"
    assert len(mesh.edges) == len(np.unique(m.edges(), axis=0))
    obj = bpy.data.objects.new("Teapot", mesh)
    clean_scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler, obj.scale = (0.3, -0.2, 0.1), (0.2, 0.1, 0.7), (0.5, 0.7, 0.6)
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph))
    for origin in ((0.4, -5.0, 0.9), (5.0, 0.1, 0.8), (0.2, 0.1, 6.0)):
        direction = Vector((0.3, -0.2, 1.0)) - Vector(origin)
        ok, loc, _n, _i, hit_obj, _m = clean_scene.ray_cast(depsgraph, Vector(origin), direction.normalized())
        hit, _passed = pb.addon.picking.pick(items, np.array(origin), np.array(direction))
        assert ok and hit is not None and hit_obj.name == hit.name == "Teapot"
        np.testing.assert_allclose(hit.location, np.array(loc), atol=1e-4)


# --- the demo, run as a user runs it -------------------------------------------------------------

def _start_xvfb():
    """A private X display for a blender binary with none (Workbench needs GL): (proc, ":N")."""
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        return None, None
    read, write = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
                             "-noreset"], pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        proc.wait()
        return None, None
    return proc, f":{number}"


def run_demo(out, *extra, python=None, env=None):
    env = dict(os.environ if env is None else env)
    env.pop("PICKBALL_DEMO_SETUP", None)
    xvfb = None
    if python is not None:
        cmd = [python, str(DEMO), "--out", str(out), *extra]
    elif BINARY:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python-exit-code", "1",
               "--python", str(DEMO), "--", "--out", str(out), *extra]
        if not env.get("DISPLAY") and not env.get("WAYLAND_DISPLAY"):
            xvfb, display = _start_xvfb()
            if display:
                env["DISPLAY"] = display
    else:
        cmd = [sys.executable, str(DEMO), "--out", str(out), *extra]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait(timeout=30)
    return p


@pytest.fixture(scope="module")
def demo(tmp_path_factory, pb):
    out = tmp_path_factory.mktemp("demo") / "out"
    p = run_demo(out)
    assert p.returncode == 0, f"demo.py failed ({p.returncode}):\n{p.stderr[-4000:]}"
    return {"out": out, "stdout": p.stdout, "stderr": p.stderr,
            "json": json.loads((out / "demo.json").read_text())}


def test_demo_prints_the_report_only(demo, pb):
    lecture = pb.addon.lecture
    out = demo["stdout"]
    assert out.startswith("# Pickball: picking step by step")
    for heading in lecture.markdown.PICK_HEADINGS + lecture.markdown.DRAG_HEADINGS:
        assert f"## {heading}" in out
    assert "### Teapot: passed" in out and "### Sphere: culled" in out
    for noise in ("Read blend", "Saved:", "Blender quit", "Fra:", "EGL", "Warning", "Error"):
        assert noise not in out, f"Blender's {noise!r} on stdout"
    assert "demo: saved" in demo["stderr"]
    report = (demo["out"] / "report.md").read_text()
    assert report.endswith(out)
    for name in ("click", "pick", "arcball"):
        if name in demo["json"]["figures"]:
            assert f"](figures/{name}.png)" in report


def test_demo_scene(demo, pb):
    bpy.ops.wm.open_mainfile(filepath=str(demo["out"] / "demo.blend"))
    scene = bpy.context.scene
    names = {o.name: o.type for o in scene.objects}
    assert names == {"Teapot": "MESH", "Sphere": "MESH", "Camera": "CAMERA", "Sun": "LIGHT", "Area": "LIGHT"}
    assert {o.data.type for o in scene.objects if o.type == "LIGHT"} == {"SUN", "AREA"}
    assert scene.camera.name == "Camera"
    pot, ball = scene.objects["Teapot"], scene.objects["Sphere"]
    m = pb.addon.lecture.teapot.tessellate(10)
    assert len(pot.data.vertices) == len(m.vertices) and len(pot.data.polygons) == 32 * 10 * 10
    # each its own world transform: the teapot turned, the sphere non-uniformly scaled
    assert pot.matrix_world.to_euler().z != 0.0 and len(set(round(s, 6) for s in ball.scale)) == 3
    # the teapot stands upright: its lowest point is its base, its knob straight above it
    corners = np.array([pot.matrix_world @ Vector(c) for c in pot.bound_box])
    assert corners[:, 2].min() == pytest.approx(pot.matrix_world.translation.z, abs=1e-6)
    assert pot.matrix_world.col[2].xyz.normalized().z == pytest.approx(1.0, abs=1e-9)


def _camera_ray(scene, camera, x_s, y_s, w, h):
    """Blender's own picking ray through image point (x_s, y_s): the camera's view frame
    (``Camera.view_frame``), independent of Pickball's rays."""
    tr, br, bl, tl = [Vector(c) for c in camera.data.view_frame(scene=scene)]
    u, v = x_s / w, 1.0 - y_s / h
    local = bl + (br - bl) * u + (tl - bl) * v
    m = camera.matrix_world.normalized()
    return m.translation.copy(), (m.to_3x3() @ local).normalized()


def test_demo_pick_hits_the_teapot_as_blender_does(demo, pb):
    d = demo["json"]
    bpy.ops.wm.open_mainfile(filepath=str(demo["out"] / "demo.blend"))
    scene = bpy.context.scene
    cam = scene.camera
    w, h = d["resolution"]
    x_s, y_s = d["pixel"]
    assert (x_s % 1.0, y_s % 1.0) == (0.5, 0.5)  # a pixel's centre
    assert d["hit"]["object"] == "Teapot"
    origin, direction = _camera_ray(scene, cam, x_s, y_s, w, h)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ok, loc, _n, _i, obj, _m = scene.ray_cast(depsgraph, origin, direction)
    assert ok and obj.name == "Teapot"
    np.testing.assert_allclose(d["hit"]["location"], np.array(loc), atol=1e-4)
    # Pickball on the saved file, in this process, says the same as the demo did
    view = pb.addon.blender.views.view_from_camera(scene, cam, w, h)
    items = pb.addon.picking.PickScene(pb.addon.blender.pickables.pickables(depsgraph))
    hit, passed = pb.addon.picking.pick(items, *pb.addon.rays.screen_ray(x_s, y_s, view))
    assert hit.name == "Teapot" and hit.polygon == d["hit"]["polygon"]
    np.testing.assert_allclose(hit.location, d["hit"]["location"], atol=1e-9)
    # and the hit projects back into the clicked pixel (Blender's own projection)
    from bpy_extras.object_utils import world_to_camera_view
    u, v, _ = world_to_camera_view(scene, cam, Vector(d["hit"]["location"]))
    assert (math.floor(u * w) + 0.5, math.floor((1 - v) * h) + 0.5) == (x_s, y_s)
    # the scene teaches what it should: the sphere's box passes, its bounding sphere does not
    assert d["objects"] == {"Teapot": {"sphere": True, "box": True}, "Sphere": {"sphere": False, "box": True}}
    assert passed == ["Teapot"] == d["bounds_passed"]
    # aimed at the middle of the triangle: every barycentric weight shows in the figure
    assert min(d["hit"]["barycentric"]) > 0.2


def test_barycentric_weights_are_area_ratios(demo, pb):
    """The slide's definition, on the demo's hit: u = area(p, b, c) / area(a, b, c), v = area(p,
    c, a) / ..., w = area(p, a, b) / ... (the areas the pick figure's inset draws), and they are
    the report's Cramer solution."""
    d = demo["json"]
    bpy.ops.wm.open_mainfile(filepath=str(demo["out"] / "demo.blend"))
    scene = bpy.context.scene
    view = pb.addon.blender.views.view_from_camera(scene, scene.camera, *d["resolution"])
    items = pb.addon.blender.pickables.pickables(bpy.context.evaluated_depsgraph_get())
    tri = pb.addon.lecture.report.pick_report(view, items, *d["pixel"])["triangle"]
    a, b, c, p = (np.array(tri[k]) for k in ("a_world", "b_world", "c_world", "point_world"))

    def area(x, y, z):
        return np.linalg.norm(np.cross(y - x, z - x)) / 2.0

    whole = area(a, b, c)
    parts = pb.addon.lecture.shapes.barycentric_triangles(a, b, c, p)  # as the inset draws them
    np.testing.assert_allclose(parts, [[p, b, c], [p, c, a], [p, a, b]], atol=0)
    np.testing.assert_allclose([area(*part) / whole for part in parts], [tri["u"], tri["v"], tri["w"]], atol=1e-6)
    np.testing.assert_allclose([tri["u"], tri["v"], tri["w"]], d["hit"]["barycentric"], atol=1e-12)


def test_figure_shapes_are_what_they_say(pb, rng):
    """The shapes the figures draw (``addon/lecture/shapes.py``), checked by what defines them:
    the sphere's outline touches the sphere where the eye's rays graze it, the box's edges join
    its corners and the eye sees those of faces turned to it, the near plane is where the
    corners' rays start, the ball's arc runs on the unit ball from v_0 to v_n."""
    shapes, rays = pb.addon.lecture.shapes, pb.addon.rays
    m = np.eye(4)
    m[:3, :3] = np.array(Matrix.Rotation(0.7, 3, Vector((0.3, -0.5, 0.8)).normalized())) @ np.diag([0.6, 1.3, 0.9])
    m[:3, 3] = (0.4, -1.2, 2.0)
    inv = rays.inverse_world(m)
    centre, radius, eye = np.array([0.2, -0.1, 0.3]), 0.8, np.array([4.0, -6.0, 3.5])
    outline = shapes.sphere_outline(m, centre, radius, eye)
    local, eye_o = rays.transform_points(inv, outline), rays.transform_points(inv, eye)
    np.testing.assert_allclose(np.linalg.norm(local - centre, axis=1), radius, atol=1e-9)
    np.testing.assert_allclose(np.einsum("ij,ij->i", local - centre, local - eye_o), 0.0, atol=1e-9)  # grazing
    np.testing.assert_allclose(outline[0], outline[-1], atol=1e-12)
    assert shapes.sphere_outline(m, centre, radius, rays.transform_points(m, centre)) is None  # eye inside
    lo, hi = np.array([-0.5, -0.3, 0.0]), np.array([0.7, 0.4, 1.1])
    edges, seen = shapes.box_edges(m, lo, hi, eye)
    assert edges.shape == (12, 2, 3) and seen.shape == (12,)
    ends = rays.transform_points(inv, edges)
    assert np.all(np.isclose(ends, lo, atol=1e-9) | np.isclose(ends, hi, atol=1e-9))
    assert (np.isclose(ends[:, 0], ends[:, 1], atol=1e-9).sum(axis=1) == 2).all()  # along one axis each
    assert seen.sum() in (4, 7, 9)  # from outside: the edges of the one, two or three faces turned to the eye
    view = rays.View(np.array([[1.2, 0, 0, 0], [0, 2.1, 0, 0], [0, 0, -1.04, -2.04], [0, 0, -1, 0]]),
                     np.array(Matrix.Translation((0.5, -0.2, -3.0))), 800, 450)
    corners = shapes.near_plane(view)
    origins, _ = rays.screen_ray(np.array([0.0, 800, 800, 0]), np.array([0.0, 0, 450, 450]), view)
    np.testing.assert_allclose(corners, origins, atol=1e-12)
    np.testing.assert_allclose(rays.project_to_screen(corners, view), [[0, 0], [800, 0], [800, 450], [0, 450]],
                               atol=1e-6)
    v = rng.normal(size=(4, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    arc = shapes.ball_arc(list(zip(v[:-1], v[1:], strict=True)), 7)
    assert arc.shape == (21, 3)
    np.testing.assert_allclose(np.linalg.norm(arc, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(arc[[0, -1]], v[[0, -1]], atol=1e-9)
    rim = shapes.ball_rim(41)  # every 9°, round to the start
    np.testing.assert_allclose(rim[:, 2], 0.0)
    np.testing.assert_allclose(shapes.ball_to_screen(rim, 800, 450)[[0, 10, 40]], [[800, 225], [400, 0], [800, 225]],
                               atol=1e-9)
    np.testing.assert_allclose(shapes.axis_segment(m[:3, 3], [0, 0, 1], forward=2, back=1),
                               [m[:3, 3] - [0, 0, 1], m[:3, 3] + [0, 0, 2]])


def test_demo_drag_turns_the_teapot_about_its_axis(demo):
    """The drag's result, checked against its own reported axis and angle: the world matrix after
    is the rotation about the world axis (through the teapot's origin) times the one before."""
    d = demo["json"]
    bpy.ops.wm.open_mainfile(filepath=str(demo["out"] / "demo.blend"))
    before = bpy.context.scene.objects["Teapot"].matrix_world.copy()
    after = Matrix(d["drag"]["matrix_world"])
    total = d["drag"]["total"]
    assert 20.0 < total["angle_degrees"] < 90.0
    turn = Matrix.Rotation(total["angle"], 3, Vector(total["axis_world"]))
    np.testing.assert_allclose(np.array(after.to_3x3()), np.array(turn @ before.to_3x3()), atol=1e-5)
    np.testing.assert_allclose(np.array(after.translation), np.array(before.translation), atol=1e-9)
    assert len(d["drag"]["points"]) == 11


def read_png(path):
    """RGB (H, W, 3), row 0 at the top, by the figures' own reader (scripts/figures/render.py)."""
    cli = runpy.run_path(str(REPO / "scripts" / "cli.py"))["load"]("test_demo.py")
    return cli.load_script("figures").read_png(bpy, path)[..., :3]


def near(img, xy, colour, radius=3, tol=0.08):
    """Whether some pixel within ``radius`` of xy (x right, y down) has ``colour``."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    h, w = img.shape[:2]
    patch = img[max(0, y - radius):min(h, y + radius + 1), max(0, x - radius):min(w, x + radius + 1)]
    return bool((np.abs(patch - np.array(colour)).max(axis=-1) < tol).any())


@pytest.fixture(scope="module")
def figures(demo):
    figs = demo["json"]["figures"]
    if not figs:  # every build the tests run can render (the binary's runs under Xvfb)
        pytest.fail("the demo made no figures here: " + next(
            (line for line in demo["stderr"].splitlines() if "no figures" in line), "?"))
    return {name: read_png(path) for name, path in figs.items()}


def test_figures_are_pictures(figures, demo):
    assert set(figures) == {"click", "pick", "arcball"}
    for name, img in figures.items():
        assert img.shape == (900, 1600, 3), name
        colours = np.unique((img[::4, ::4] * 255).round().astype(np.uint8).reshape(-1, 3), axis=0)
        assert len(colours) > 500, f"{name}.png has {len(colours)} colours"
        assert img.std() > 0.05, name


def test_click_figure_marks_the_pixel(figures, demo, pb):
    style = pb.addon.lecture.style  # the figures' palette (sRGB, as they draw it)
    d = demo["json"]
    s = d["figure_layout"]["click"]["scale"]
    x, y = d["pixel"][0] * s, d["pixel"][1] * s
    img = figures["click"]
    for dx, dy in ((-18, 0), (18, 0), (0, -18), (0, 18)):
        assert near(img, (x + dx, y + dy), style.RAY), (dx, dy)
    assert not near(img, (x + 60, y - 60), style.RAY, radius=2)


def test_pick_figure_draws_the_ray_where_it_is(figures, demo, pb):
    """The ray from its start on the near plane to the hit, projected here by the side camera's
    matrices (from demo.json) with Pickball's forward pipeline: red along it."""
    style = pb.addon.lecture.style
    d = demo["json"]
    lay = d["figure_layout"]["pick"]
    view = pb.addon.rays.View(np.array(lay["projection"]), np.array(lay["view_matrix"]), *lay["size"])
    start = np.array(d["ray"]["origin"])
    hit = np.array(d["hit"]["location"])
    img = figures["pick"]
    along = pb.addon.rays.project_to_screen(start + np.linspace(0.05, 0.95, 40)[:, None] * (hit - start), view)
    on_ray = [near(img, p, style.RAY, radius=2) for p in along]
    assert sum(on_ray) >= 0.85 * len(on_ray), f"{sum(on_ray)} of {len(on_ray)} samples red"
    off = pb.addon.rays.project_to_screen(start + 0.5 * (hit - start), view) + np.array([0.0, 60.0])
    assert not near(img, off, style.RAY, radius=2)


def test_arcball_figure_draws_ball_and_drag(figures, demo, pb):
    style = pb.addon.lecture.style
    d = demo["json"]
    s = d["figure_layout"]["arcball"]["scale"]
    w, h = d["resolution"]
    img = figures["arcball"]
    # the lecture's ball: the unit circle of the 2 × 2 square, the ellipse inscribed in the screen
    angles = np.radians([35, 60, 120, 145, 165])
    rim = [((math.cos(a) + 1) * w / 2 * s, (1 - math.sin(a)) * h / 2 * s) for a in angles]
    hits = [near(img, p, style.BALL, radius=3, tol=0.1) for p in rim]
    assert sum(hits) >= 4, hits
    # the drag's points (dots) and the arc through them
    pts = np.array(d["drag"]["points"]) * s
    assert sum(near(img, p, style.INK, radius=3, tol=0.1) for p in pts) >= len(pts) - 1
    mids = (pts[:-1] + pts[1:]) / 2
    assert sum(near(img, p, style.ARC, radius=3, tol=0.1) for p in mids) >= len(mids) - 1


def test_demo_sets_up_blender_from_a_plain_python(tmp_path, pb):
    """The README's main command on a Python without bpy: scripts/setup.sh --module (here with
    its venv made already: nothing to install), then the demo re-runs under that venv."""
    plain, env = commands.plain_python()
    p = run_demo(tmp_path / "out", "--no-figures", python=plain, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    notes = [line for line in p.stderr.splitlines() if line.startswith("demo.py: no Blender")]
    assert len(notes) == 1 and "setup.sh --module" in notes[0]
    assert p.stdout.startswith("# Pickball: picking step by step")
    assert (tmp_path / "out" / "demo.blend").is_file() and not (tmp_path / "out" / "figures").exists()
