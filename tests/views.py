# SPDX-License-Identifier: GPL-3.0-or-later
"""The viewport fixtures the tests share (a helper module, no tests of its own): the views a
live Blender UI drew, recorded by ``tests/ui/make_view_fixtures.py`` (``scripts/test.sh`` makes
them under Xvfb and sets ``PICKBALL_VIEWS``), loaded here with their UI and handed out as the
screen, area, region and RegionView3D each view is in."""

import json
import os

import bpy
import pytest


def live_views():
    """The views recorded in a live Blender UI by tests/ui/make_view_fixtures.py (scripts/test.sh
    makes them under Xvfb and sets PICKBALL_VIEWS): the .blend and its JSON of Blender's answers."""
    path = os.environ.get("PICKBALL_VIEWS")
    if not path or not os.path.isfile(path):
        pytest.fail("PICKBALL_VIEWS is not set to the viewport fixtures: run scripts/test.sh, or "
                    "scripts/xvfb_blender.sh --python tests/ui/make_view_fixtures.py -- OUT.blend and "
                    "set PICKBALL_VIEWS=OUT.blend")
    with open(os.path.splitext(path)[0] + ".json") as f:
        return path, json.load(f)


def open_live_views():
    """The fixtures' file loaded with its UI: its screen, and the JSON's record of each view."""
    path, data = live_views()
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=True)
    return bpy.data.screens[data["screen"]], data["views"]


def view_in(screen, rec):
    """The view ``rec`` (one of the JSON's records) on the loaded screen: (area, region, rv3d)."""
    area = screen.areas[rec["area_index"]]
    region = area.regions[rec["region_index"]]
    return area, region, area.spaces.active.region_3d


def open_live_view(name="persp"):
    """The fixtures' file loaded with its UI, and its view ``name``: (screen, area, region, rv3d)."""
    screen, views = open_live_views()
    return (screen, *view_in(screen, next(v for v in views if v["name"] == name)))
