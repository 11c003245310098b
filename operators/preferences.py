# SPDX-License-Identifier: GPL-3.0-or-later
"""Add-on preferences: the defaults the operators and the viewport tool start from."""

import bpy

from ..addon.picking import MODES

# The preferences are keyed by the add-on's package name, whatever repository Blender put it in
# (``bl_ext.user_default.pickball``, ``bl_ext.blender_org.pickball``, ...).
ADDON_PACKAGE = __package__.rpartition(".")[0]


class PICKBALL_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    pick_mode: bpy.props.EnumProperty(
        name="Pick Mode",
        description="How a ray is tested against each object",
        items=[
            ("exact", "Exact", "Bounding sphere and box cull, then every triangle (Cramer's rule)"),
            ("sphere", "Bounding Sphere", "The object's tight bounding sphere only"),
            ("box", "Bounding Box", "The object's axis-aligned bounding box only (slab test)"),
        ],
        default="exact",
    )

    def draw(self, context):
        self.layout.prop(self, "pick_mode")


def get(context):
    """The add-on's preferences, or None when it is not enabled as an add-on (scripts)."""
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    return addon.preferences if addon else None


classes = (PICKBALL_AP_preferences,)

assert tuple(m[0] for m in PICKBALL_AP_preferences.__annotations__["pick_mode"].keywords["items"]) == MODES
