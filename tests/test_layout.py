# SPDX-License-Identifier: GPL-3.0-or-later
"""The package's shape: the lecture's math modules never import bpy; nothing touches sys.path;
imports inside the package are relative (Blender loads it as ``bl_ext.<repo>.pickball``)."""

import ast
import sys
from pathlib import Path

import pytest

PURE = ["conventions", "projection", "rays", "bounds", "triangles", "clusters", "geometry", "picking",
        "arcball", "drag", "lab", "teapot"]
# Blender's own modules (everything of it but mathutils): the math modules must run without them
BLENDER = {"bpy", "bmesh", "gpu", "gpu_extras", "blf", "bgl", "bpy_extras", "bpy_types", "addon_utils", "bl_ui",
           "bl_operators", "aud", "idprop", "imbuf", "freestyle", "bl_math"}


def imports(path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield 0, alias.name
        elif isinstance(node, ast.ImportFrom):
            yield node.level, node.module or ""


def package_files(pb):
    root = Path(pb.__file__).parent
    return root, sorted(p for p in root.rglob("*.py"))


@pytest.mark.parametrize("name", PURE)
def test_math_modules_import_numpy_and_mathutils_only(pb, name):
    root, _ = package_files(pb)
    for level, module in imports(root / "addon" / f"{name}.py"):
        if level:  # relative: must stay inside the pure modules
            assert module.split(".")[0] in PURE + [""], (name, module)
        else:
            top = module.split(".")[0]
            assert top not in BLENDER, f"addon/{name}.py imports {module}"
            assert top in {"numpy", "mathutils"} or top in sys.stdlib_module_names, f"addon/{name}.py imports {module}"


def test_relative_imports_and_no_sys_path(pb):
    root, files = package_files(pb)
    assert files
    for path in files:
        text = path.read_text()
        assert "sys.path" not in text, path
        assert "bgl" not in {m.split(".")[0] for _, m in imports(path)}, path
        for level, module in imports(path):
            assert level or module.split(".")[0] not in {"addon", "operators", "pickball"}, (path, module)
