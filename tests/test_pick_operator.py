# SPDX-License-Identifier: GPL-3.0-or-later
"""``pickball.pick`` selects as Blender's click-select does, on a real viewport region (one a
live Blender UI drew: tests/ui/make_view_fixtures.py), run as an operator."""

import bpy
import pytest
from bpy_extras import view3d_utils
from mathutils import Vector

from views import open_live_view


@pytest.fixture
def viewport(pb):
    return open_live_view()


def click(viewport, x, y, **kw):
    screen, area, region, _ = viewport
    with bpy.context.temp_override(screen=screen, area=area, region=region):
        return bpy.ops.pickball.pick(x=int(round(x)), y=int(round(y)), **kw)


def selected():
    return sorted(o.name for o in bpy.context.view_layer.objects if o.select_get())


def test_click_select_shift_ctrl_nothing_and_cycling(pb, viewport):
    _, _, region, rv3d = viewport
    cube = bpy.data.objects["Cube"]
    xy = view3d_utils.location_3d_to_region_2d(region, rv3d, cube.matrix_world.translation)
    origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, xy)
    direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, xy)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.8, location=cube.matrix_world.translation + direction * 4)
    sphere = bpy.context.object
    sphere.name = "Behind"
    bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5, location=origin + direction * 0.5 + Vector((50, 0, 0)))
    far = bpy.context.object  # far off to the side: never under the mouse
    far.name = "Aside"
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    bpy.context.view_layer.update()

    assert click(viewport, *xy) == {"FINISHED"}
    assert selected() == ["Cube"] and bpy.context.view_layer.objects.active == cube
    # the same spot again: the next object behind, nearest first, then round again
    click(viewport, *xy)
    assert selected() == ["Behind"] and bpy.context.view_layer.objects.active == sphere
    click(viewport, *xy)
    assert selected() == ["Cube"]
    # Shift: the object joins the selection and becomes active; Shift on the active one: leaves
    cube.select_set(False)
    far.select_set(True)
    bpy.context.view_layer.objects.active = far
    click(viewport, xy[0] + 20, xy[1] + 10, extend=True)  # moved: no cycling
    assert selected() == ["Aside", "Cube"] and bpy.context.view_layer.objects.active == cube
    click(viewport, xy[0] + 20, xy[1] + 10, extend=True)
    assert selected() == ["Aside"]
    # Ctrl: deselect what is under the mouse
    cube.select_set(True)
    click(viewport, xy[0] + 1, xy[1] + 1, deselect=True)
    assert selected() == ["Aside"]
    # a click on nothing: deselect all (an undo step); again, or with Shift, nothing is left to
    # change: no undo step (CANCELLED), as view3d.select returns then
    assert click(viewport, 2, 2) == {"FINISHED"}
    assert selected() == []
    assert click(viewport, 2, 2) == {"CANCELLED"}
    assert click(viewport, 2, 2, extend=True) == {"CANCELLED"}
    # an object under the mouse is an undo step even when it is selected already ("so undo
    # pushes are predictable", view3d.select's comment says)
    assert click(viewport, *xy) == {"FINISHED"} and selected() == ["Cube"]
    assert click(viewport, xy[0] + 20, xy[1] + 10) == {"FINISHED"} and selected() == ["Cube"]


def test_pick_outside_a_viewport_reports_and_cancels(pb, clean_scene):
    bpy.ops.mesh.primitive_cube_add()
    bpy.context.object.select_set(False)
    with pytest.raises(RuntimeError, match="3D viewport"):
        bpy.ops.pickball.pick(x=10, y=10)
    assert bpy.context.object.select_get() is False
