# SPDX-License-Identifier: GPL-3.0-or-later
"""The boundary with Blender: everything that reads or writes Blender data, and nothing else does.

==============  ===========================================================================
views           a viewport region's or a camera's view as the lecture's ``rays.View``
meshes          evaluated meshes into numpy by ``foreach_get`` (and ``new_mesh``, the writer)
pickables       the depsgraph's instances as ``picking.Pickable`` items, Blender's visibility
cache           the object-space geometry kept between picks, and the handlers that keep it
live            the pick scene kept between clicks, brought up to date by those handlers
drag            one arcball drag on one object: the state the operator and arcball.py share
selectable      what click-select selects in a viewport: its toggles, local view, clipping
exercise_cases  Blender's own answers for the exercise's cases: real cameras and scenes
                (``Scene.ray_cast``, ``view3d_utils``, ``intersect_ray_tri``, mathutils)
==============  ===========================================================================

A pick walks down only: operator -> here (view, pickables) -> the math (``addon/``) -> a hit.
"""
