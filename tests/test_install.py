# SPDX-License-Identifier: GPL-3.0-or-later
"""The built zip installs, enables, and survives being disabled and enabled again."""

import importlib
import importlib.util
import inspect
import sys
from pathlib import Path

import addon_utils
import bpy
import pytest

MODULE = "bl_ext.user_default.pickball"


def _raise(ex):
    raise ex


def _blender_classes():
    """Every bpy class the package defines (AddonPreferences, later operators, panels...)."""
    return {cls for name, mod in list(sys.modules.items()) if name.startswith(MODULE + ".")
            for cls in vars(mod).values()
            if inspect.isclass(cls) and issubclass(cls, bpy.types.bpy_struct)
            and not issubclass(cls, bpy.types.WorkSpaceTool)  # tools: see tool_ids()
            and cls.__module__ == name}


def _registered(classes):
    return {cls for cls in classes if cls.is_registered}


def tool_ids(mode="OBJECT"):
    """The idnames of the tools in the 3D viewport's toolbar for ``mode``."""
    from bl_ui.space_toolsystem_toolbar import VIEW3D_PT_tools_active

    def walk(items):
        for item in items:
            if getattr(item, "idname", None):  # a ToolDef (a namedtuple: test it first)
                yield item.idname
            elif isinstance(item, tuple):  # a group of tools
                yield from walk(item)
    return set(walk(VIEW3D_PT_tools_active._tools[mode]))


@pytest.fixture
def reenable():
    """Whatever a test does, leave the add-on enabled for the tests after it."""
    yield
    if MODULE not in bpy.context.preferences.addons:
        addon_utils.enable(MODULE, default_set=True, handle_error=_raise)


def test_installed_from_zip_and_enabled(pb):
    assert MODULE in bpy.context.preferences.addons
    assert addon_utils.check(MODULE) == (True, True)
    assert importlib.import_module(MODULE) is pb
    # Blender's copy in the temporary user folder, not the checkout.
    installed = Path(bpy.utils.user_resource("EXTENSIONS"), "user_default", "pickball").resolve()
    assert Path(pb.__file__).resolve() == installed / "__init__.py"
    for name in ("addon", "operators"):  # the checkout's top-level folders must not be importable
        assert importlib.util.find_spec(name) is None, f"{name!r} importable outside the package"


def test_preferences_registered(pb):
    cls = pb.operators.preferences.PICKBALL_AP_preferences
    assert cls.bl_idname == MODULE
    assert cls.is_registered
    # AddonPreferences never show up as bpy.types.<name>; they hang off the add-on instead.
    prefs = bpy.context.preferences.addons[MODULE].preferences
    assert isinstance(prefs, cls)
    assert prefs.bl_rna.identifier == "PICKBALL_AP_preferences"
    assert prefs.pick_mode == "exact"


def test_disable_enable_twice(pb, reenable):
    classes = _blender_classes()
    registered = _registered(classes)
    assert pb.operators.preferences.PICKBALL_AP_preferences in registered
    for _ in range(2):
        addon_utils.disable(MODULE, default_set=True, handle_error=_raise)
        assert MODULE not in bpy.context.preferences.addons
        assert addon_utils.check(MODULE) == (False, False)
        assert not _registered(classes), "left registered after disable"
        assert not [name for name in dir(bpy.types) if name.startswith("PICKBALL_")]
        assert "pickball.tool" not in tool_ids()
        assert not [f for f in bpy.types.VIEW3D_MT_object._dyn_ui_initialize() if "pickball" in repr(f)]

        module = addon_utils.enable(MODULE, default_set=True, handle_error=_raise)
        assert module is pb
        assert MODULE in bpy.context.preferences.addons
        assert _blender_classes() == classes
        assert _registered(classes) == registered
        assert bpy.context.preferences.addons[MODULE].preferences.pick_mode == "exact"
        assert "pickball.tool" in tool_ids()


def test_clean_scene_keeps_addon(clean_scene, pb):
    assert clean_scene == bpy.context.scene
    assert len(bpy.data.objects) == 0 and len(bpy.data.meshes) == 0
    assert MODULE in bpy.context.preferences.addons
    assert pb.operators.preferences.PICKBALL_AP_preferences.is_registered


def test_operators_tool_and_menu_registered(pb):
    assert bpy.ops.pickball.pick.idname() == "PICKBALL_OT_pick"
    assert bpy.ops.pickball.arcball_rotate.idname() == "PICKBALL_OT_arcball_rotate"
    assert "pickball.tool" in tool_ids()
    assert pb.operators.rotate.menu in bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    assert {"REGISTER", "UNDO", "BLOCKING"} <= pb.operators.rotate.PICKBALL_OT_arcball_rotate.bl_options
