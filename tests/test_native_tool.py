# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball as a native Blender tool (issue #11), on every build: ``pickball.arcball_rotate``'s
execute() with values (against ``transform.rotate``), the drag's recorded properties reproducing
it bit for bit, typed angles (``numinput``) in the operator's session, the viewport's select
rules (type toggles, local collections, the clipping region) in ``pickball.pick``, the status
bar's draw function, property descriptions, the tool's icon and the manifest's permissions.  The
real UI's versions (quad view, several views, view3d.select pixel by pixel, F9, Shift+R, typed
digits) are scenarios of ``tests/ui/drive_tool.py``."""

import math
import runpy
import tomllib
from functools import partial
from pathlib import Path
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from bpy_extras import view3d_utils
from mathutils import Matrix, Quaternion, Vector

import scenes
from scenes import snapshot
from standins import drag_context, event
from views import open_live_view

REPO = Path(__file__).resolve().parent.parent
W, H = 640, 480
#: ``transform.rotate``'s value turns clockwise about its axis in Blender 4.x (4.2 and 4.3, measured
#: here) and counterclockwise in 5.x (5.3); Pickball's angle is counterclockwise on every build.
TRANSFORM_SIGN = -1.0 if bpy.app.version < (5, 0, 0) else 1.0


def world(obj):
    bpy.context.view_layer.update()
    return Matrix(obj.matrix_world)


#: the objects here are scaled non-uniformly unless a test says otherwise
make_object = partial(scenes.make_object, scale=(1.0, 1.3, 0.7))


def max_diff(a, b):
    return max(abs(a[i][j] - b[i][j]) for i in range(3) for j in range(3))


# --- execute() with values ------------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["XYZ", "ZXY", "QUATERNION", "AXIS_ANGLE"])
@pytest.mark.parametrize("axis,orient", [("X", "GLOBAL"), ("Z", "GLOBAL"), ("Y", "LOCAL")])
def test_execute_turns_as_transform_rotate(pb, clean_scene, mode, axis, orient):
    """The same turn as ``transform.rotate(value, orient_axis, orient_type)`` (one object: about
    its origin; value's sign as the build takes it), within float32; location and scale bit for bit."""
    obj = make_object(mode=mode)
    before = snapshot(obj)
    angle = 0.7
    assert bpy.ops.transform.rotate(value=TRANSFORM_SIGN * angle, orient_axis=axis,
                                    orient_type=orient) == {"FINISHED"}
    blender = world(obj)
    pb.addon.blender.drag.restore_rotation(obj, {"rotation_mode": before[0], "rotation_euler": before[1],
                                                 "rotation_quaternion": before[2], "rotation_axis_angle": before[3]})
    assert snapshot(obj) == before
    assert bpy.ops.pickball.arcball_rotate(angle=angle, constraint=axis, orient_type=orient) == {"FINISHED"}
    ours = world(obj)
    assert max_diff(blender.to_3x3(), ours.to_3x3()) < 2e-6
    now = snapshot(obj)
    assert now[5:] == before[5:] and now[0] == mode


def test_execute_about_a_world_axis_and_by_name(pb, clean_scene):
    obj = make_object()
    other = make_object("Other")
    r0 = world(obj).to_quaternion()
    axis = Vector((1.0, -2.0, 0.5)).normalized()
    # "object" names what turns, "selection" what the press did: SET selects it only, makes it active
    assert bpy.ops.pickball.arcball_rotate(axis=axis, angle=-1.2, object="Obj", selection="SET") == {"FINISHED"}
    q = world(obj).to_quaternion()
    expected = Quaternion(axis, -1.2) @ r0
    assert max(abs(a - b) for a, b in zip(q if q.dot(expected) > 0 else -q, expected, strict=True)) < 2e-6
    assert [o.name for o in bpy.context.selected_objects] == ["Obj"]
    assert bpy.context.view_layer.objects.active == obj
    assert snapshot(other)[4] == snapshot(other)[4]
    # ADD keeps the others; REMOVE and CLEAR deselect; KEEP leaves the selection
    bpy.ops.pickball.arcball_rotate(object="Other", selection="ADD")
    assert sorted(o.name for o in bpy.context.selected_objects) == ["Obj", "Other"]
    assert bpy.context.view_layer.objects.active == other
    bpy.ops.pickball.arcball_rotate(object="Obj", selection="REMOVE")
    assert [o.name for o in bpy.context.selected_objects] == ["Other"]
    bpy.ops.pickball.arcball_rotate(selection="CLEAR")
    assert bpy.context.selected_objects == []


def test_execute_repeats_exactly(pb, clean_scene):
    """Two calls with the same values (what Shift+R does) turn twice as far about the same axis."""
    obj = make_object(mode="QUATERNION")
    r0 = world(obj).to_quaternion()
    for _ in range(2):
        bpy.ops.pickball.arcball_rotate(axis=(0.0, 0.6, 0.8), angle=0.4)
    q, expected = world(obj).to_quaternion(), Quaternion((0.0, 0.6, 0.8), 0.8) @ r0
    assert max(abs(a - b) for a, b in zip(q if q.dot(expected) > 0 else -q, expected, strict=True)) < 3e-6


@pytest.mark.parametrize("kwargs,message", [
    ({"axis": (0.0, 0.0, 0.0), "angle": 0.5}, "non-zero"),
    ({"angle": 0.5, "object": "Nobody"}, "No object 'Nobody'"),
])
def test_execute_bad_input_reports_and_changes_nothing(pb, clean_scene, kwargs, message):
    obj = make_object()
    obj.select_set(False)
    before = snapshot(obj), [o.name for o in bpy.context.selected_objects]
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.pickball.arcball_rotate(selection="SET", **kwargs)
    assert (snapshot(obj), [o.name for o in bpy.context.selected_objects]) == before


def test_execute_without_an_object_or_with_a_zero_scale(pb, clean_scene):
    with pytest.raises(RuntimeError, match="No active object"):
        bpy.ops.pickball.arcball_rotate(angle=0.5, selection="SET")
    obj = make_object(scale=(1.0, 0.0, 1.0))
    before = snapshot(obj)
    with pytest.raises(RuntimeError, match="zero scale"):
        bpy.ops.pickball.arcball_rotate(angle=0.5)
    assert snapshot(obj) == before


def test_execute_auto_keys(pb, clean_scene):
    obj = make_object()
    settings = clean_scene.tool_settings
    settings.use_keyframe_insert_auto = True
    try:
        bpy.ops.pickball.arcball_rotate(angle=0.3, constraint="Z")
    finally:
        settings.use_keyframe_insert_auto = False
    assert obj.animation_data is not None and obj.animation_data.action is not None


# --- the drag records what execute() applies ------------------------------------------------------

def key(s, context, kind, char="", **mods):
    return s.handle(context, event(kind, "PRESS", unicode=char, **mods))


@pytest.fixture
def session(pb, clean_scene):
    view = scenes.camera_view(pb, clean_scene, W, H)
    obj = make_object()
    context = drag_context(clean_scene)
    s = pb.operators.rotate.DragSession(context, obj, None, view, (300, 280), "lecture", 3)
    yield s, context, obj
    s.end()


def execute_recorded(obj, recorded):
    return bpy.ops.pickball.arcball_rotate(object=obj.name, selection="KEEP", **recorded)


@pytest.mark.parametrize("keys", [[], [("X", "")], [("X", ""), ("X", "")], [("FOUR", "4"), ("FIVE", "5")]])
def test_a_confirmed_drag_is_what_execute_gives_bit_for_bit(pb, session, keys):
    """The drag's result, and execute() with the properties it records on the state before the
    drag (what F9 and Shift+R run): the same floats.  And within float32 of the drag's own turn."""
    s, context, obj = session
    before = snapshot(obj)
    for x, y in [(310, 285), (340, 300), (380, 330)]:
        s.handle(context, event("MOUSEMOVE", x=x, y=y))
    for kind, char in keys:
        key(s, context, kind, char)
    unrounded = world(obj)
    assert s.handle(context, event("LEFTMOUSE", "RELEASE", 380, 330)) == {"FINISHED"}
    after = snapshot(obj)
    rec = s.recorded
    assert max_diff(unrounded.to_3x3(), world(obj).to_3x3()) < 1e-6
    assert all(np.float32(v) == v for v in (*rec["axis"], rec["angle"]))  # as Blender stores them
    if keys == [("X", "")]:
        assert (rec["constraint"], rec["orient_type"]) == ("X", "GLOBAL")
    if keys == [("X", ""), ("X", "")]:
        assert (rec["constraint"], rec["orient_type"]) == ("X", "LOCAL")
    if keys and keys[0][0] == "FOUR":
        assert rec["angle"] == np.float32(math.radians(45.0))
    s.drag.restore()
    assert snapshot(obj) == before
    assert execute_recorded(obj, rec) == {"FINISHED"}
    assert snapshot(obj) == after


def test_typed_angle_digits_minus_backspace_escape(pb, session):
    s, context, obj = session
    before = snapshot(obj)
    r0 = world(obj).to_quaternion()
    view_axis = s.drag.view_axis_world()
    # digits before any motion: the drag starts, about the view axis (toward the viewer)
    assert key(s, context, "FOUR", "4") == {"RUNNING_MODAL"} and s.dragging
    key(s, context, "FIVE", "5")
    assert "[45|] = 45°" in context.area.calls[-1]
    q = world(obj).to_quaternion()
    expected = Quaternion(view_axis, math.radians(45)) @ r0
    assert abs(abs(q.dot(expected)) - 1) < 1e-9
    # mouse motion does not change a typed angle
    s.handle(context, event("MOUSEMOVE", x=420, y=350))
    assert abs(abs(world(obj).to_quaternion().dot(expected)) - 1) < 1e-9
    key(s, context, "MINUS", "-")
    assert "[-(45|)] = -45°" in context.area.calls[-1]
    key(s, context, "PERIOD", ".")
    key(s, context, "FIVE", "5")
    assert "[-(45.5|)] = -45.5°" in context.area.calls[-1]
    for _ in range(3):
        key(s, context, "BACK_SPACE")
    assert "[-(4|)] = -4°" in context.area.calls[-1]
    key(s, context, "BACK_SPACE", ctrl=True)  # Ctrl+Backspace: the whole number
    key(s, context, "BACK_SPACE")             # on an empty text: the angle back to the mouse
    assert not s.drag.typed
    # X constrains while typing: about world X.  The '-' is still on, as in Blender (numinput
    # keeps NUM_NEGATE when Backspace empties the text): pressed again, it goes
    key(s, context, "X")
    key(s, context, "NINE", "9")
    assert "[-(9|)] = -9°" in context.area.calls[-1]
    key(s, context, "MINUS", "-")
    key(s, context, "ZERO", "0")
    q = world(obj).to_quaternion()
    expected = Quaternion((1.0, 0.0, 0.0), math.radians(90)) @ r0
    assert abs(abs(q.dot(expected)) - 1) < 1e-9 and "along X (global)" in context.area.calls[-1]
    assert s.handle(context, event("ESC", "PRESS")) == {"CANCELLED"}
    assert snapshot(obj) == before


def test_typed_angle_enter_confirms_and_expressions(pb, session):
    s, context, obj = session
    s.handle(context, event("MOUSEMOVE", x=330, y=300))
    axis_w, _ = s.drag.turn_world()
    key(s, context, "EQUAL", "=")  # the advanced mode: an expression
    for c in "90/4+1":
        key(s, context, "NUMPAD_SLASH" if c == "/" else "NUMPAD_PLUS" if c == "+" else "ONE", c)
    assert "[90/4+1|] = 23.5°" in context.area.calls[-1]
    assert s.handle(context, event("RET", "PRESS")) == {"FINISHED"}
    assert s.recorded["angle"] == np.float32(math.radians(23.5))
    assert np.allclose(s.recorded["axis"], axis_w, atol=1e-7)  # the drag's axis when typing began


def test_numinput_keys_as_blender(pb):
    ni = pb.addon.numinput
    n = ni.NumInput(12.5)
    assert not n.key("BACK_SPACE") or not n.active  # nothing typed: the mouse keeps the value
    for k, c in (("ONE", "1"), ("TWO", "2"), ("PERIOD", "."), ("FIVE", "5")):
        assert n.key(k, c)
    assert n.active and n.value == 12.5 and n.text_form() == "[12.5|] = 12.5°"
    assert n.key("LEFT_ARROW") and n.key("BACK_SPACE") and n.text == "125" and n.cursor == 2
    assert n.key("END") and n.key("MINUS") and n.value == -125.0
    assert not n.key("A", "a") and not n.key("PLUS", "+")  # the simple mode takes digits and '.' only
    assert n.key("BACK_SPACE", shift=True) and not n.active and n.value == 12.5
    m = ni.NumInput()
    m.key("EQUAL", "=")
    for c in "2^3*pi":
        m.key("X", c)
    assert math.isclose(m.value, 8 * math.pi)
    m.key("X", "(")
    assert m.invalid and math.isclose(m.value, 8 * math.pi) and m.text_form().endswith("= Invalid")
    for bad in ("__import__('os')", "9**9**9", "1/0", "x"):
        with pytest.raises((ValueError, ZeroDivisionError)):
            ni.evaluate(bad)


# --- the viewport's select rules in pickball.pick -------------------------------------------------

@pytest.fixture
def viewport(pb):
    screen, area, region, _ = open_live_view()
    space = area.spaces.active
    cube = bpy.data.objects["Cube"]
    rv3d = space.region_3d
    xy = view3d_utils.location_3d_to_region_2d(region, rv3d, cube.matrix_world.translation)
    direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, xy)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.8, location=cube.matrix_world.translation + direction * 4)
    bpy.context.object.name = "Behind"
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    bpy.context.view_layer.objects.active = None
    bpy.context.view_layer.update()
    yield SimpleNamespace(screen=screen, area=area, region=region, space=space, rv3d=rv3d, xy=xy,
                          direction=direction, cube=cube)
    rv3d.use_clip_planes = False


def click(vp, pb):
    pb.operators.pick.PickState.last = None
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    with bpy.context.temp_override(screen=vp.screen, area=vp.area, region=vp.region):
        bpy.ops.pickball.pick(x=int(round(vp.xy[0])), y=int(round(vp.xy[1])))
    return sorted(o.name for o in bpy.context.view_layer.objects if o.select_get())


def test_pick_honours_the_viewport_toggles(pb, viewport):
    vp = viewport
    assert click(vp, pb) == ["Cube"]
    for prop in ("show_object_select_mesh", "show_object_viewport_mesh"):
        setattr(vp.space, prop, False)
        assert click(vp, pb) == [], prop  # every surface is a mesh: nothing behind counts either
        setattr(vp.space, prop, True)
    vp.cube.hide_select = True
    assert click(vp, pb) == ["Behind"]  # the next one along the ray
    vp.cube.hide_select = False
    assert click(vp, pb) == ["Cube"]


def test_pick_honours_the_clipping_region(pb, viewport):
    """A plane through the cube's middle, facing away from the viewer, keeps its back half: the
    ray enters the region inside the cube, its back face counts; a plane beyond the cube: the
    sphere behind it; a region the ray misses: nothing."""
    vp = viewport
    c, d = Vector(vp.cube.matrix_world.translation), vp.direction.normalized()
    vp.space.shading.type = "SOLID"
    vp.rv3d.use_clip_planes = True
    for plane_at, want in ((c, ["Cube"]), (c + d * 2.0, ["Behind"]), (c + d * 50.0, [])):
        vp.rv3d.clip_planes = [(*d, -d.dot(plane_at))] + [(0.0, 0.0, 0.0, 0.0)] * 5
        assert click(vp, pb) == want, plane_at
    vp.space.shading.type = "RENDERED"  # Blender clips in Solid and Wireframe only
    assert click(vp, pb) == ["Cube"]
    vp.space.shading.type = "SOLID"
    vp.rv3d.use_clip_planes = False
    assert click(vp, pb) == ["Cube"]


def test_clipping_segment(pb):
    cl = pb.addon.clipping
    o, d = np.zeros(3), np.array([0.0, 0.0, 1.0])
    assert cl.ray_segment(o, d, [(0, 0, 1, -2), (0, 0, -1, 5), (0, 0, 0, 0)]) == (2.0, 5.0)
    assert cl.ray_segment(o, d, [(0, 0, -1, -1)]) is None          # behind the start
    assert cl.ray_segment(o, d, [(1, 0, 0, -1)]) is None           # parallel, outside
    assert cl.ray_segment(o, d, [(1, 0, 0, 1)]) == (0.0, math.inf)  # parallel, inside
    assert cl.inside(np.array([[0, 0, 2.0], [0, 0, 1.9]]), [(0, 0, 1, -2)]).tolist() == [True, False]


# --- the status bar, descriptions, icon, manifest -------------------------------------------------

def test_status_bar_draws_key_icons(pb):
    rotate = pb.operators.rotate
    icons = {i.identifier for i in bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items}
    labels = []

    class Row:
        def label(self, text="", icon="NONE"):
            labels.append((text, icon))

        def separator(self, factor=1.0):
            pass
    header = SimpleNamespace(layout=SimpleNamespace(row=lambda align=False: Row()))
    rotate.PICKBALL_OT_arcball_rotate._session = SimpleNamespace(window=None)
    try:
        rotate.draw_status(header, SimpleNamespace(window=None))
    finally:
        rotate.PICKBALL_OT_arcball_rotate._session = None
    used = [icon for _, icon in labels]
    assert used and all(icon in icons for icon in used)
    assert {"MOUSE_LMB", "EVENT_ESC", "EVENT_X", "EVENT_CTRL", "EVENT_SHIFT"} <= set(used)


def test_every_operator_property_has_a_description(pb):
    for idname in ("pick", "arcball_rotate", "report_copy", "report_save"):
        rna = getattr(bpy.ops.pickball, idname).get_rna_type()
        missing = [p.identifier for p in rna.properties if p.identifier != "rna_type" and not p.description]
        assert not missing, (idname, missing)


def test_the_tool_has_its_own_icon(pb):
    tool = pb.operators.tool.PICKBALL_WT_tool
    path = Path(tool.bl_icon + ".dat")
    installed = Path(pb.__file__).parent / "operators" / "icons" / "pickball.tool.dat"
    assert path.resolve() == installed.resolve() and path.is_file()
    data = path.read_bytes()
    make = runpy.run_path(str(REPO / "scripts" / "make_icon.py"), run_name="make_icon")
    assert data == make["icon_bytes"](make["drawing"]())  # what scripts/make_icon.py makes
    header, tris, colours = make["read_icon"](data)
    assert header == (255, 255, 0, 0) and len(tris) > 50
    assert all(make["signed_area2"](*t) > 0 for t in tris)  # counterclockwise, as Blender keeps them
    rotate_icon = Path(bpy.utils.system_resource("DATAFILES", path="icons")) / "ops.transform.rotate.dat"
    if rotate_icon.is_file():
        assert rotate_icon.read_bytes() != data
    icon = bpy.app.icons.new_triangles_from_file(str(path))
    assert icon > 0
    bpy.app.icons.release(icon)


def test_manifest_declares_files_and_clipboard(pb):
    manifest = tomllib.loads((Path(pb.__file__).parent / "blender_manifest.toml").read_text())
    permissions = manifest["permissions"]
    assert set(permissions) == {"files", "clipboard"}
    for reason in permissions.values():
        assert 0 < len(reason) <= 64 and reason[-1].isalnum()
