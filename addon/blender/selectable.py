# SPDX-License-Identifier: GPL-3.0-or-later
"""What Blender's click-select can select in one 3D viewport, as a filter over the picking ray's
hits (``picking.hits_along``: every object's nearest hit, nearest first): a hit that click-select
would not select is skipped, and the next one behind it counts.

The viewport's own rules, on top of the view layer's (``pickables``: hidden, disabled,
``hide_select``, excluded collections):

- the per-type **Selectable** and **Visibility** toggles (``SpaceView3D.show_object_select_*``,
  ``show_object_viewport_*``).  Blender draws every evaluated surface as a mesh, so the mesh
  toggles apply to every hit, and the toggles of the selected object's own type too (a curve's,
  a text's; an instance's instancer: an empty), as ``view3d.select`` does (tested in the real UI);
- **local view** and the viewport's **local collections** (``Object.visible_get(viewport=...)``);
- the **clipping region** (Alt+B, ``RegionView3D.use_clip_planes``, drawn in Solid and Wireframe
  shading only): the ray starts where it enters the region (``clipping.ray_segment``) and a hit
  beyond it is skipped, so a surface the region cuts away lets the ray on to what lies behind.
"""

from ..clipping import inside, ray_segment

#: ``Object.type`` -> the suffix of its ``SpaceView3D.show_object_select_*`` and
#: ``show_object_viewport_*`` toggles.
TOGGLE_SUFFIX = {"MESH": "mesh", "CURVE": "curve", "SURFACE": "surf", "META": "meta", "FONT": "font",
                 "CURVES": "curves", "POINTCLOUD": "pointcloud", "VOLUME": "volume", "GPENCIL": "grease_pencil",
                 "GREASEPENCIL": "grease_pencil", "ARMATURE": "armature", "LATTICE": "lattice", "EMPTY": "empty",
                 "LIGHT": "light", "LIGHT_PROBE": "light_probe", "CAMERA": "camera", "SPEAKER": "speaker"}
#: The shading types in which Blender clips to the clipping region.
CLIPPED_SHADING = {"WIREFRAME", "SOLID"}


class ClickSelect:
    """The rules of one viewport: ``space`` (a SpaceView3D), ``region_3d`` (its RegionView3D, the
    quadrant's in quad view), ``view_layer``.  Any of them may be None (a script without a
    viewport): then only the view layer's rules apply."""

    def __init__(self, space=None, region_3d=None, view_layer=None):
        self.space, self.region_3d, self.view_layer = space, region_3d, view_layer

    @classmethod
    def of(cls, context):
        space = context.space_data if getattr(context.space_data, "type", None) == "VIEW_3D" else None
        return cls(space, context.region_data if space is not None else None, context.view_layer)

    def type_shown(self, object_type):
        """Whether objects of this type are both visible and selectable in the viewport."""
        suffix = TOGGLE_SUFFIX.get(object_type)
        if self.space is None or suffix is None:
            return True
        return (getattr(self.space, f"show_object_viewport_{suffix}", True)
                and getattr(self.space, f"show_object_select_{suffix}", True))

    def selects(self, target):
        """Whether a click on a surface of ``target`` (the object a click selects: the instancer
        for an instance) selects it."""
        if target.hide_select or not (self.type_shown("MESH") and self.type_shown(target.type)):
            return False
        if self.space is not None and self.view_layer is not None:
            return target.visible_get(view_layer=self.view_layer, viewport=self.space)
        return True

    def clip_planes(self):
        """The clipping region's planes (world space, (a, b, c, d) rows), or None when the
        viewport does not clip."""
        rv3d, space = self.region_3d, self.space
        if rv3d is None or space is None or not rv3d.use_clip_planes:
            return None
        if space.shading.type not in CLIPPED_SHADING:
            return None
        return [tuple(plane) for plane in rv3d.clip_planes]

    def clip_ray(self, origin, direction):
        """The ray as far as the clipping region lets it go: (origin, planes), the origin moved to
        where the ray enters the region (planes None: no clipping); or None when the ray misses
        the region (nothing under the mouse can be selected)."""
        planes = self.clip_planes()
        if planes is None:
            return origin, None
        segment = ray_segment(origin, direction, planes)
        if segment is None:
            return None
        return origin + segment[0] * direction, planes

    def filter(self, hits, planes=None, target=lambda hit: hit.object):
        """The hits click-select would select, in their order: each hit's ``target(hit)``
        selectable here and, with ``planes``, the hit point inside the clipping region."""
        return [h for h in hits
                if self.selects(target(h)) and (planes is None or bool(inside(h.location, planes)))]
