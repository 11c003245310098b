# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's command lines run as a user runs them on this build: ``python scripts/X.py`` under
Blender as a Python module, ``blender --background [SCENE.blend] --python scripts/X.py -- ...``
under a blender binary."""

import json
import subprocess
import sys
from pathlib import Path

import bpy

REPO = Path(__file__).resolve().parent.parent
BINARY = bool(bpy.app.binary_path) and not getattr(bpy.app, "is_module", False) \
    and Path(bpy.app.binary_path).name.startswith("blender")


def run(script, args, blend=None, timeout=300):
    """Run ``scripts/<script>`` with ``args`` (a .blend given the build's way: to blender itself
    under a binary, as --blend under the module); returns (returncode, stdout, stderr)."""
    path = REPO / "scripts" / script
    if BINARY:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup"]
        cmd += [str(blend)] if blend is not None else []
        cmd += ["--python", str(path), "--", *args]
    else:
        cmd = [sys.executable, str(path)] + (["--blend", str(blend)] if blend is not None else []) + list(args)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def strict_json(line):
    """One line of JSON that must be strict JSON: NaN or Infinity in it fails the test."""
    def refuse(name):
        raise AssertionError(f"not JSON: {name} in {line[:200]}")
    return json.loads(line, parse_constant=refuse)


def lines(stdout):
    return [strict_json(line) for line in stdout.splitlines()]


def error_lines(err, prog):
    """The script's own error lines ("pick.py: error: ...")."""
    return [line for line in err.splitlines() if line.startswith(f"{prog}: error:")]


def assert_usage_error(result, prog, message):
    """Exit status 2, nothing on stdout, no traceback, exactly one line of ours naming
    ``message``; under Blender as a module nothing else on stderr either (a binary prints its
    banner first)."""
    code, out, err = result
    assert code == 2, (code, err)
    assert out == "", out
    assert "Traceback" not in err and "Warning" not in err, err
    ours = error_lines(err, prog)
    assert len(ours) == 1 and message in ours[0], err
    if not BINARY:
        assert len(err.strip().splitlines()) == 1, err
