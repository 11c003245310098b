# SPDX-License-Identifier: GPL-3.0-or-later
"""Add-on preferences: the defaults the operators and the viewport tool start from."""

import bpy

# The preferences are keyed by the add-on's package name, whatever repository Blender put it in
# (``bl_ext.user_default.pickball``, ``bl_ext.blender_org.pickball``, ...).
ADDON_PACKAGE = __package__.rpartition(".")[0]

MODE_ITEMS = [
    ("exact", "Exact", "Bounding sphere and box cull, then every triangle (Cramer's rule)"),
    ("sphere", "Bounding Sphere", "The objects' tight bounding spheres only"),
    ("box", "Bounding Box", "The objects' axis-aligned bounding boxes only (slab test)"),
]
BALL_ITEMS = [
    ("lecture", "Lecture", "The lecture's arcball: the screen as the unit ball, one rotation per "
                           "pair of successive mouse positions"),
    ("shoemake", "Shoemake", "Shoemake's ArcBall: the ball on the object, the rotation from the drag's "
                             "start (twice the arc), independent of the path"),
]


class PICKBALL_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    pick_mode: bpy.props.EnumProperty(name="Pick Mode", description="How a ray is tested against each object",
                                      items=MODE_ITEMS, default="exact")
    ball: bpy.props.EnumProperty(name="Arcball", description="Which arcball a drag turns", items=BALL_ITEMS,
                                 default="lecture")
    student_file: bpy.props.StringProperty(
        name="Student File", subtype="FILE_PATH",
        description="A student's exercise file (scripts/exercise.py new): Load runs it inside Blender, and the "
                    "Pickball tool then picks and turns with its steps (Pickball's where they fail)")

    def draw(self, context):
        from . import student  # (it imports this module)
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "pick_mode")
        layout.prop(self, "ball")
        box = layout.box()
        box.use_property_split = False
        box.label(text="Exercise: the student's code in the viewport")
        student.draw(box, context)


def default(context, name, fallback):
    """A preference's value, or ``fallback`` when the add-on's preferences are not there."""
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    return getattr(addon.preferences, name, fallback) if addon else fallback


classes = (PICKBALL_AP_preferences,)
