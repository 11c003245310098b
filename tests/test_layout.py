# SPDX-License-Identifier: GPL-3.0-or-later
"""The package's shape, checked by folder (``addon/__init__.py`` says which is which):

- ``addon/*.py`` (the lecture's math) and ``addon/lecture/`` (the teaching material) import
  numpy, mathutils and the standard library only, never Blender's modules, and never the
  Blender side (``addon/blender/``) or the operators;
- ``addon/blender/`` (the boundary with Blender) never imports the operators;
- nothing touches sys.path or imports bgl; imports inside the package are relative (Blender loads
  it as ``bl_ext.<repo>.pickball``).
"""

import ast
import re
import sys
from pathlib import Path

import pytest

# Blender's own modules (everything of it but mathutils): the pure modules must run without them
BLENDER = {"bpy", "bmesh", "gpu", "gpu_extras", "blf", "bgl", "bpy_extras", "bpy_types", "addon_utils", "bl_ui",
           "bl_operators", "aud", "idprop", "imbuf", "freestyle", "bl_math"}
PURE_FOLDERS = ("addon", "addon/lecture")


def imports(path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield 0, alias.name, []
        elif isinstance(node, ast.ImportFrom):
            yield node.level, node.module or "", [a.name for a in node.names]


def root(pb):
    return Path(pb.__file__).parent


def resolve(path, level, module, names, top):
    """Where a relative import lands, as package paths from the package root ("addon/blender",
    "addon/rays", ...): one per name imported from a package, else the module itself."""
    base = path.parent
    for _ in range(level - 1):
        base = base.parent
    target = (base / module.replace(".", "/")) if module else base
    rel = target.relative_to(top).as_posix()
    if (target / "__init__.py").exists():
        return [f"{rel}/{n}" if (target / f"{n}.py").exists() or (target / n).is_dir() else rel for n in names]
    return [rel]


def pure_files(pb):
    top = root(pb)
    return [p for folder in PURE_FOLDERS for p in sorted((top / folder).glob("*.py"))]


def test_the_folders_hold_what_the_layout_says(pb):
    """Every module is in one of the folders, and the pure ones are the ones the docstrings list."""
    top = root(pb)
    names = {p.relative_to(top).as_posix() for p in top.rglob("*.py")}
    assert {n.split("/")[0] for n in names} <= {"__init__.py", "addon", "operators"}, names
    assert {"addon/batch.py", "addon/rays.py", "addon/lecture/report.py", "addon/lecture/teapot.py",
            "addon/blender/pickables.py", "addon/blender/drag.py", "operators/reports.py"} <= names
    tables = {"addon": pb.addon.__doc__, "addon/lecture": pb.addon.lecture.__doc__,
              "addon/blender": pb.addon.blender.__doc__}
    for n in names:
        folder, stem = n.rsplit("/", 1)[0] if "/" in n else "", Path(n).stem
        if stem == "__init__":
            continue
        if folder == "operators":  # its docstring names each module as ``name``
            assert f"``{stem}``" in pb.operators.__doc__, f"{n} is not named in operators/__init__.py"
        else:
            assert f"\n{stem} " in tables[folder], f"{n} is not in its own package's table ({folder}/__init__.py)"


def test_math_and_lecture_import_numpy_and_mathutils_only(pb):
    top = root(pb)
    files = pure_files(pb)
    assert len(files) >= 15
    for path in files:
        rel = path.relative_to(top).as_posix()
        for level, module, names in imports(path):
            if level:  # relative: must land in a pure folder
                for target in resolve(path, level, module, names, top):
                    assert not target.startswith(("addon/blender", "operators")), f"{rel} imports {target}"
                    assert target.rsplit("/", 1)[0] in PURE_FOLDERS or target in PURE_FOLDERS, \
                        f"{rel} imports {target}"
            else:
                first = module.split(".")[0]
                assert first not in BLENDER, f"{rel} imports {module}"
                assert first in {"numpy", "mathutils"} or first in sys.stdlib_module_names, f"{rel} imports {module}"


@pytest.mark.parametrize("folder", ["addon", "addon/lecture", "addon/blender"])
def test_addon_never_imports_the_operators(pb, folder):
    top = root(pb)
    for path in sorted((top / folder).glob("*.py")):
        for level, module, names in imports(path):
            if level:
                for target in resolve(path, level, module, names, top):
                    assert not target.startswith("operators"), f"{path.relative_to(top)} imports {target}"


def test_relative_imports_and_no_sys_path(pb):
    top = root(pb)
    files = sorted(top.rglob("*.py"))
    assert files
    for path in files:
        text = path.read_text()
        assert "sys.path" not in text, path
        assert "bgl" not in {m.split(".")[0] for _, m, _ in imports(path)}, path
        for level, module, _ in imports(path):
            assert level or module.split(".")[0] not in {"addon", "operators", "pickball"}, (path, module)


NOQA = "# " + "noqa"  # (written so that this file's own lines are not one)


def test_every_noqa_names_its_rule_and_a_reason():
    """ruff (``ruff.toml``: PGH004, RUF100) makes each ``noqa`` name a rule that is broken there;
    the reason beside it is this test's: after the rule, ``--`` or a parenthesis with words."""
    repo = Path(__file__).resolve().parents[1]
    files = [p for p in repo.rglob("*.py") if not {".git", "__pycache__", "dist"} & set(p.parts)]
    assert len(files) > 50
    found = []
    for path in files:
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if NOQA in line:
                found.append(path)
                m = re.search(NOQA + r": [A-Z]+[0-9]+(?:, [A-Z]+[0-9]+)*\s+(?:--\s*\S|\(\w)", line)
                assert m, f"{path.relative_to(repo)}:{k}: a noqa without its reason: {line.strip()}"
    assert found  # (the test reads the files it means to)
