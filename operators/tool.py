# SPDX-License-Identifier: GPL-3.0-or-later
"""The Pickball tool in the 3D viewport's toolbar (Object Mode): left press picks and grabs,
dragging turns the object with the arcball.  Its header shows the operator's options and the
lecture's toggle (``lecture``: the last pick drawn step by step in every 3D view).

Its icon is its own, ``icons/pickball.tool.dat`` (the arcball with a hit point and a pointer), in
Blender's toolbar icon format, made from geometry by ``scripts/make_icon.py``.  ``bl_icon`` takes a
path for an add-on's icon: Blender's toolbar adds ``.dat`` to it (``space_toolsystem_common``)."""

import os

import bpy

from . import lecture, rotate

TOOL_ID = "pickball.tool"
ICON = os.path.join(os.path.dirname(__file__), "icons", "pickball.tool")  # + ".dat"


class PICKBALL_WT_tool(bpy.types.WorkSpaceTool):
    bl_space_type = "VIEW_3D"
    bl_context_mode = "OBJECT"
    bl_idname = TOOL_ID
    bl_label = "Pickball"
    bl_description = ("Click to pick an object (the lecture's picking ray); drag to turn it with the "
                      "arcball.  Shift+click toggles, Ctrl+click deselects; while dragging X/Y/Z "
                      "constrain, Ctrl snaps, Shift for precision, digits type the angle")
    bl_icon = ICON
    bl_widget = None
    bl_keymap = (
        (rotate.PICKBALL_OT_arcball_rotate.bl_idname, {"type": "LEFTMOUSE", "value": "PRESS"}, None),
        (rotate.PICKBALL_OT_arcball_rotate.bl_idname, {"type": "LEFTMOUSE", "value": "PRESS", "shift": True}, None),
        (rotate.PICKBALL_OT_arcball_rotate.bl_idname, {"type": "LEFTMOUSE", "value": "PRESS", "ctrl": True}, None),
    )

    def draw_settings(context, layout, tool):
        props = tool.operator_properties(rotate.PICKBALL_OT_arcball_rotate.bl_idname)
        layout.prop(props, "ball")
        layout.prop(props, "mode")
        wm = context.window_manager
        if hasattr(wm, lecture.PROP):  # the lecture in the viewport
            on = getattr(wm, lecture.PROP)
            layout.prop(wm, lecture.PROP, text="Lecture", icon="HIDE_OFF" if on else "HIDE_ON")


def register():
    bpy.utils.register_tool(PICKBALL_WT_tool, after={"builtin.transform"}, separator=True)


def unregister():
    bpy.utils.unregister_tool(PICKBALL_WT_tool)
