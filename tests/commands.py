# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's command lines run as a user runs them on this build: ``python scripts/X.py`` under
Blender as a Python module, ``blender --background [SCENE.blend] --python scripts/X.py -- ...``
under a blender binary."""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import bpy

REPO = Path(__file__).resolve().parent.parent
BINARY = bool(bpy.app.binary_path) and not getattr(bpy.app, "is_module", False) \
    and Path(bpy.app.binary_path).name.startswith("blender")


def command(script, args, blend=None):
    """The command line that runs ``scripts/<script>`` (or a script at that path) with ``args``
    on this build, a .blend given the build's way: to blender itself under a binary, as --blend
    under the module."""
    path = REPO / "scripts" / script
    if BINARY:
        cmd = [bpy.app.binary_path, "--background", "--factory-startup"]
        cmd += [str(blend)] if blend is not None else []
        return cmd + ["--python", str(path), "--", *map(str, args)]
    return [sys.executable, str(path)] + (["--blend", str(blend)] if blend is not None else []) + list(map(str, args))


def plain_python():
    """(a Python without bpy, its environment) for running a script as the README's command runs
    it on a fresh machine: the script sets up bpy 4.2 itself with ``scripts/setup.sh --module``
    (here with that venv made already by test.sh: nothing to install).  Skips on a binary build
    (inside the Debian root there is no host venv) and where every Python has bpy."""
    import pytest  # (only the tests that call this skip)

    if BINARY:
        pytest.skip("runs on the bpy builds: it needs the host's bpy 4.2 venv")
    cache = Path(os.environ.get("PICKBALL_CACHE") or Path.home() / ".cache" / "pickball")
    if not list((cache / "venv-4.2").glob(".stamp-*")):  # scripts/setup.sh, run by test.sh, makes it
        pytest.fail(f"no bpy 4.2 venv set up in {cache}: run scripts/setup.sh --module")
    plain = next((p for p in ("/usr/bin/python3", shutil.which("python3") or "")
                  if p and subprocess.run([p, "-c", "import bpy"], capture_output=True).returncode != 0), None)
    if plain is None:
        pytest.skip("no Python without bpy here")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHON"))}
    env["PICKBALL_CACHE"] = str(cache)
    return plain, env


def python():
    """A plain Python for the scripts that need no Blender (make_icon.py): this one under the
    module, the system's inside a blender binary."""
    return "python3" if BINARY else sys.executable


def run(script, args, blend=None, timeout=300, env=None, preexec_fn=None, cmd=None, cwd=None):
    """Run ``scripts/<script>`` with ``args`` (``command``; or ``cmd`` as given), with ``env``'s
    variables added to this process's, in ``cwd``; returns (returncode, stdout, stderr)."""
    cmd = command(script, args, blend) if cmd is None else cmd
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                       env=None if env is None else {**os.environ, **env}, preexec_fn=preexec_fn)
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


def assert_usage_error(result, prog, message, status=2):
    """Exit status 2 (or ``status``: 1 for a failure after the work), nothing on stdout, no
    traceback, exactly one line of ours naming ``message``; under Blender as a module nothing else
    on stderr either (a binary prints its banner first)."""
    code, out, err = result
    assert code == status, (code, err)
    assert out == "", out
    assert "Traceback" not in err and "Warning" not in err, err
    ours = error_lines(err, prog)
    assert len(ours) == 1 and message in ours[0], err
    if not BINARY:
        # (a failure after the work may follow the pick map's progress bar; a refusal never does)
        rest = [line for line in re.split(r"[\r\n]", err) if line.strip()
                and not (status != 2 and line.startswith("pick map ["))]
        assert len(rest) == 1, err
