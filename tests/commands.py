# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's command lines run as a user runs them on this build: ``python scripts/X.py`` under
Blender as a Python module, ``blender --background [SCENE.blend] --python scripts/X.py -- ...``
under a blender binary."""

import atexit
import json
import locale
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import warnings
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


#: Environment variables a Blender reads as it starts (its folders, its temporary folder, Python's,
#: the loader's, colour management, threads): a run that sets one of them to another value than the
#: script server started with gets a fresh process.
START_VARIABLES = ("BLENDER_", "TMPDIR", "TEMP", "TMP", "PYTHON", "LD_", "OCIO", "HOME", "XDG_",
                   "TBB_", "OMP_", "MALLOC_")

#: Seconds a forked run may take before it is taken for a child stuck in the fork (a lock another
#: thread of the server held as it forked) and run again in a process of its own, with the run's
#: whole timeout; a warning names it.  The tests' script runs take a few seconds.
FORK_DEADLINE = 60


def run(script, args, blend=None, timeout=300, env=None, preexec_fn=None, cmd=None, cwd=None, fresh=False):
    """Run ``scripts/<script>`` with ``args`` (``command``; or ``cmd`` as given), with ``env``'s
    variables added to this process's, in ``cwd``; returns (returncode, stdout, stderr).

    The run is a child forked from one Blender started once (tests/script_server.py: the same
    script, arguments, environment and files, without paying for Blender's start each time),
    unless it needs a process of its own: ``fresh`` (the test checks what Blender does as it
    starts or ends), ``cmd`` or ``preexec_fn`` given, a variable of ``START_VARIABLES`` changed,
    or PICKBALL_FRESH=1 set.  A .blend given to a blender binary the child opens as blender
    opens it (``wm.open_mainfile``); one that does not open runs again in a fresh process, which
    shows how blender itself refuses it.  So does a forked run that has not ended after
    ``FORK_DEADLINE`` seconds (with a warning): a fresh process then shows whether the script
    itself hangs."""
    given = cmd is not None
    cmd = command(script, args, blend) if cmd is None else cmd
    full_env = None if env is None else {**os.environ, **env}
    if not (fresh or given or preexec_fn is not None or os.environ.get("PICKBALL_FRESH") == "1"):
        server = ScriptServer.get()
        if server.can_run(full_env or os.environ):
            result = server.run(cmd, full_env or dict(os.environ), cwd or os.getcwd(),
                                min(timeout, FORK_DEADLINE), blend if BINARY else None)
            if result is None:
                warnings.warn(f"a forked run of {script} had not ended after {min(timeout, FORK_DEADLINE)} s: "
                              "run again in a process of its own", RuntimeWarning, stacklevel=2)
            elif result[0] != ScriptServer.CANNOT_LOAD:
                return result
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                       env=full_env, preexec_fn=preexec_fn)
    return p.returncode, p.stdout, p.stderr


class ScriptServer:
    """tests/script_server.py, started at the first run that can use it and ended with this
    process: ``run`` sends it a run and reads back the exit status and the two outputs (None: the
    child ran past the timeout and was killed).  Under Debian's blender the server runs without
    jemalloc's background threads (``MALLOC_CONF``; blender turns them on), two threads fewer
    that could hold a lock at a fork."""

    _one = None
    CANNOT_LOAD = 75  # script_server.CANNOT_LOAD: the .blend did not open

    @classmethod
    def get(cls):
        if cls._one is None or cls._one.proc.poll() is not None:
            cls._one = cls()
        return cls._one

    def __init__(self):
        path = REPO / "tests" / "script_server.py"
        ours, theirs = socket.socketpair()
        if BINARY:
            cmd = [bpy.app.binary_path, "--background", "--factory-startup", "--python", str(path),
                   "--", str(theirs.fileno())]
        else:
            cmd = [sys.executable, str(path), str(theirs.fileno())]
        self.env = dict(os.environ)
        env = {**self.env, "MALLOC_CONF": self.env.get("MALLOC_CONF", "background_thread:false")} if BINARY else None
        self.proc = subprocess.Popen(cmd, pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        theirs.close()
        self.sock = ours
        self.replies = ours.makefile("r", encoding="utf-8")
        self.folder = tempfile.mkdtemp(prefix="pickball-runs-")
        atexit.register(self.close)

    def can_run(self, env):
        names = {k for k in (*env, *self.env) if k.startswith(START_VARIABLES)}
        return all(env.get(k) == self.env.get(k) for k in names)

    def run(self, cmd, env, cwd, timeout, blend=None):
        out, err = (os.path.join(self.folder, name) for name in ("stdout", "stderr"))
        for name in (out, err):
            open(name, "w").close()
        argv = cmd if BINARY else cmd[1:]
        script = cmd[cmd.index("--python") + 1] if BINARY else cmd[1]
        request = {"script": script, "argv": argv, "env": env, "cwd": str(cwd), "timeout": timeout,
                   "stdout": out, "stderr": err, "blend": None if blend is None else str(blend)}
        self.sock.sendall((json.dumps(request) + "\n").encode())
        reply = self.replies.readline()
        if not reply:
            raise RuntimeError("tests/script_server.py ended (see PICKBALL_FRESH=1 to run without it)")
        status = json.loads(reply)["status"]
        if status is None:
            return None
        return status, *(text_of(name) for name in (out, err))

    def close(self):
        self.replies.close()
        self.sock.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        shutil.rmtree(self.folder, ignore_errors=True)


def text_of(path):
    """A file's bytes as ``subprocess.run(text=True)`` gives a process's output: decoded in the
    locale's encoding, every newline ``\\n``."""
    data = Path(path).read_bytes().decode(locale.getpreferredencoding(False))
    return data.replace("\r\n", "\n").replace("\r", "\n")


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
