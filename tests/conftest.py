# SPDX-License-Identifier: GPL-3.0-or-later
"""Load Pickball the way Blender does: install the built zip into a throw-away user folder.

Tests never import the checkout.  The session installs ``$PICKBALL_ZIP`` (default: the newest
``dist/pickball-*.zip``; make it with ``scripts/build.sh``) with Blender's "Install from Disk"
operator into the ``user_default`` repository and tests reach the package as Blender loaded it,
through the ``pb`` fixture (``pb.addon.rays``...).

Blender's user folders (config, scripts, extensions) go to a fresh temporary folder, or to
``$PICKBALL_USER_DIR``, never to your own ``~/.config/blender``.  Blender reads them once, when bpy
starts, so this file sets them before ``import bpy``.  Inside a real Blender (``run_in_blender.py``)
bpy has started already: the caller must pass ``BLENDER_USER_RESOURCES=<empty dir>`` to blender.
"""

import atexit
import importlib
import json
import os
import pkgutil
import runpy
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
# The real-UI run (test_ui.py) starts a Blender of its own: scripts/test.sh runs it once, as the
# "ui" build, with --noconftest; inside a Blender it is not collected at all.
collect_ignore = ["test_ui.py"]
MODULE = "bl_ext.user_default.pickball"
SEED = int(os.environ.get("PICKBALL_SEED", "1234"))
_USER_VARS = ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS",
              "BLENDER_USER_DATAFILES")

# `python -m pytest` puts the working directory first on sys.path: with it, `import addon` would
# quietly load the checkout instead of the installed package.  (For the same reason tests/ has no
# __init__.py: pytest would then import the checkout's root __init__.py as a package.)
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != REPO]

if "bpy" in sys.modules:  # a real Blender binary: its user folders are fixed already
    USER_DIR = os.environ.get("BLENDER_USER_RESOURCES", "")
else:
    USER_DIR = os.environ.get("PICKBALL_USER_DIR") or tempfile.mkdtemp(prefix="pickball-user-")
    if "PICKBALL_USER_DIR" not in os.environ:
        atexit.register(shutil.rmtree, USER_DIR, True)  # registered first, so runs after bpy's
    os.environ["BLENDER_USER_RESOURCES"] = USER_DIR
    for var in _USER_VARS:  # each of these would win over BLENDER_USER_RESOURCES
        os.environ.pop(var, None)

import bpy  # noqa: E402  (only now: bpy reads the variables above when it starts)
from hypothesis import settings  # noqa: E402  (after bpy, as above)

# Hypothesis the same on every run and build: a failure reproduces, and nothing is written into the
# checkout (no example database).
settings.register_profile("pickball", derandomize=True, deadline=None, database=None)
settings.load_profile("pickball")


def _check_user_dir():
    """Refuse to install anything unless Blender's user folder is the throw-away one."""
    actual = bpy.utils.resource_path("USER")
    overridden = [v for v in _USER_VARS if os.environ.get(v)]
    if not USER_DIR or Path(actual).resolve() != Path(USER_DIR).resolve() or overridden:
        pytest.exit(f"pickball: Blender's user folder is {actual!r} (wanted a temporary one; "
                    f"{' '.join(overridden) or 'BLENDER_USER_RESOURCES'} set?): not installing "
                    "there. Run Blender with BLENDER_USER_RESOURCES=$(mktemp -d)", returncode=4)


def _zip_path():
    cli = runpy.run_path(str(REPO / "scripts" / "cli.py"))  # (no bpy in it)
    try:
        return cli["newest_zip"]()
    except cli["UsageError"] as ex:
        pytest.exit(f"pickball: {ex}", returncode=4)


def _enable_traceback():
    """Enable once more to show where it fails: Blender's own report has no traceback."""
    import traceback

    import addon_utils

    def fail(ex):
        raise ex

    try:
        addon_utils.enable(MODULE, handle_error=fail)
    except Exception:
        return traceback.format_exc()
    return ""


def pytest_configure(config):
    """numpy's RuntimeWarnings (overflow, invalid value, division by zero) are errors in every
    test: Pickball treats IEEE specials as data where it means to, and a warning anywhere else is
    a defect a user would see on stderr (issue #9)."""
    config.addinivalue_line("filterwarnings", "error::RuntimeWarning")


def shards(modules, weights, n):
    """``modules`` (test file names) in ``n`` groups of about equal time: the longest first, each
    to the group with the least so far (``weights``: seconds per file; a file not in it counts as
    the median).  The same on every build and run, so each shard is one fixed set of files."""
    known = sorted(weights.values())
    default = known[len(known) // 2] if known else 1.0
    groups = [[] for _ in range(n)]
    totals = [0.0] * n
    for name in sorted(modules, key=lambda m: (-weights.get(m, default), m)):
        k = totals.index(min(totals))
        groups[k].append(name)
        totals[k] += weights.get(name, default)
    return groups


def pytest_collection_modifyitems(config, items):
    """``PICKBALL_SHARD=K/N`` (scripts/test.sh, which runs the shards of a build side by side):
    only the K-th of N groups of test files, ``shards`` by ``tests/durations.json``."""
    shard = os.environ.get("PICKBALL_SHARD")
    if not shard:
        return
    k, n = (int(x) for x in shard.split("/"))
    weights = json.loads((REPO / "tests" / "durations.json").read_text())["seconds"]
    mine = set(shards({item.path.name for item in items}, weights, n)[k - 1])
    keep = [item for item in items if item.path.name in mine]
    config.hook.pytest_deselected(items=[item for item in items if item.path.name not in mine])
    items[:] = keep


def pytest_report_header(config):
    where = bpy.app.binary_path or "bpy module"
    return [f"blender: {bpy.app.version_string} ({where}), PICKBALL_SEED={SEED}"
            + (f", shard {os.environ['PICKBALL_SHARD']}" if os.environ.get("PICKBALL_SHARD") else ""),
            f"pickball: {os.environ.get('PICKBALL_ZIP') or 'newest dist/pickball-*.zip'},"
            f" user folder {USER_DIR}"]


@pytest.fixture(scope="session", autouse=True)
def pickball_zip():
    """Install and enable the built zip once per session, as Blender's "Install from Disk" does."""
    _check_user_dir()
    path = _zip_path()
    try:
        result = bpy.ops.extensions.package_install_files(
            filepath=str(path), repo="user_default", enable_on_install=True)
    except RuntimeError as ex:  # an error the operator reported, e.g. register() raised
        pytest.exit(f"pickball: installing {path} failed: {ex}\n{_enable_traceback()}", returncode=3)
    if result != {"FINISHED"} or MODULE not in bpy.context.preferences.addons:
        pytest.exit(f"pickball: installing {path} gave {result} and did not enable {MODULE}",
                    returncode=3)
    return path


@pytest.fixture(scope="session")
def pb(pickball_zip):
    """The installed package, ``bl_ext.user_default.pickball``, as Blender imported it, with every
    submodule imported too, so ``pb.addon.scene`` works like ``pb.addon.rays``."""
    package = importlib.import_module(MODULE)
    for module in pkgutil.walk_packages(package.__path__, MODULE + "."):
        importlib.import_module(module.name)
    return package


@pytest.fixture
def clean_scene(pickball_zip):
    """An empty scene (no objects, meshes, cameras...); the add-on stays enabled."""
    bpy.ops.wm.read_homefile(use_empty=True)
    assert MODULE in bpy.context.preferences.addons
    return bpy.context.scene


@pytest.fixture
def rng():
    """A numpy Generator seeded with PICKBALL_SEED (default 1234), fresh for every test."""
    import numpy as np

    return np.random.default_rng(SEED)
