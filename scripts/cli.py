# SPDX-License-Identifier: GPL-3.0-or-later
"""What Pickball's command lines share, under Blender as a Python module and under a blender binary.

- ``arguments()``: the script's own arguments (after ``--`` under a blender binary).
- ``json_stdout()``: stdout for JSON only.  The process's file descriptor 1 is pointed at stderr,
  so everything Blender itself prints (its banner, "Read blend: ...", "Blender quit", which C code
  writes to stdout) lands on stderr; the JSON goes to the original stdout.
- ``fail(message)``: a user's mistake: one line on stderr, exit status 2, no traceback.
- ``load_pickball()``: the add-on package next to ``scripts/``, imported under the name
  ``pickball`` (through importlib, without touching sys.path); ``load_script(name)`` another
  script's module or package of ``scripts/`` (the demo's ``figures``).

A script reaches this file by its path, in one line (Blender runs ``--python FILE`` without
putting FILE's folder on sys.path, and nothing here touches sys.path)::

    cli = runpy.run_path(str(Path(__file__).with_name("cli.py")))["load"]("pick.py")

``load`` imports this file once per process as the module ``pickball_cli`` and names the script
in its error lines.
"""

import argparse
import contextlib
import importlib.util
import math
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
USAGE_ERROR = 2
PROG = "pickball"  # the script's name in error lines: each script sets its own


class UsageError(Exception):
    """A mistake in what the user asked for: reported in one line, exit status 2."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but an error is a UsageError (one line), not argparse's usage text + exit."""

    def error(self, message):
        raise UsageError(message)


def arguments(argv=None):
    argv = sys.argv if argv is None else argv
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def finite_float(text):
    """An argparse type: a finite number (NaN and infinities are refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def floats(values):
    """A vector or a row of a matrix as a list of plain floats, for JSON."""
    return [float(x) for x in values]


_json_out = None


def json_stdout():
    """The stream for JSON lines (the real stdout); from now on fd 1 goes to stderr."""
    global _json_out
    if _json_out is None:
        sys.stdout.flush()
        _json_out = os.fdopen(os.dup(1), "w", buffering=1)
        os.dup2(2, 1)
        sys.stdout = sys.stderr
    return _json_out


def fail(message, status=USAGE_ERROR):
    """One line on stderr and exit; works alike under the bpy module and a blender binary."""
    sys.stderr.write(f"{PROG}: error: {message}\n")
    sys.stderr.flush()
    if _json_out is not None:
        _json_out.flush()
    os._exit(status)


def import_path(name, path):
    """The module (a .py file) or package (a folder with __init__.py) at ``path``, imported as
    ``name`` once per process: the one loader of Pickball's command lines."""
    if name in sys.modules:
        return sys.modules[name]
    path = Path(path)
    if path.is_dir():
        spec = importlib.util.spec_from_file_location(name, path / "__init__.py",
                                                      submodule_search_locations=[str(path)])
    else:
        spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load(prog):
    """This file as the module ``pickball_cli``, with ``prog`` the script's name in error lines."""
    module = import_path("pickball_cli", Path(__file__).resolve())
    module.PROG = prog
    return module


def load_pickball():
    """Import the checkout's add-on package as ``pickball``."""
    return import_path("pickball", ROOT)


def load_script(name):
    """``scripts/<name>.py`` or the package ``scripts/<name>/``, as ``pickball_<name>``."""
    here = ROOT / "scripts"
    return import_path(f"pickball_{name}", here / name if (here / name).is_dir() else here / f"{name}.py")


@contextlib.contextmanager
def captured_output(show_on_error=False):
    """Blender's own messages while loading a file (fd 1 and 2, C code included) go to a
    temporary file, so a failure is reported in our one line and a success prints nothing.
    With ``show_on_error`` the messages go to stderr after all if the block raises."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        failed = False
        try:
            yield
        except BaseException:
            failed = True
            raise
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            if failed and show_on_error:
                sink.seek(0)
                sys.stderr.write(sink.read().decode(errors="replace"))


def open_blend(bpy, path):
    """Load a .blend for a script, or raise UsageError saying why it cannot be."""
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"no such .blend file: {path}")
    try:
        with captured_output():
            bpy.ops.wm.open_mainfile(filepath=str(p), load_ui=False)
    except RuntimeError as exc:
        reason = str(exc).strip().splitlines()[-1].removeprefix("Error: ")
        raise UsageError(f"cannot read {path}: {reason}") from None


def blend_given_to_blender(argv=None):
    """Under a blender binary: the .blend named on blender's own command line (before ``--``)."""
    argv = sys.argv if argv is None else argv
    head = argv[:argv.index("--")] if "--" in argv else argv
    return next((a for a in head[1:] if a.endswith(".blend")), None)


def find_camera(bpy, scene, name=None):
    """The camera object to look through: ``name``, or the scene's camera; UsageError if none."""
    if name:
        camera = bpy.data.objects.get(name)
        if camera is None:
            raise UsageError(f"no object named {name!r}")
        if camera.type != "CAMERA":
            raise UsageError(f"object {name!r} is a {camera.type.lower()}, not a camera")
        return camera
    if scene.camera is None:
        raise UsageError(f"scene {scene.name!r} has no camera: give --camera NAME")
    return scene.camera


def add_scene_options(parser):
    """The options every Pickball command line shares: the scene and the camera view."""
    parser.add_argument("--blend", help="the .blend to load (with a blender binary: give it to blender)")
    parser.add_argument("--camera", help="camera object (default: the scene camera)")
    parser.add_argument("--resolution", nargs=2, type=positive_int, metavar=("W", "H"),
                        help="image size (default: the render size × percentage)")


def load_scene(bpy, blend):
    """Load ``blend``, or, under a blender binary, take the .blend blender has read."""
    if blend:
        open_blend(bpy, blend)
    elif not bpy.data.filepath:
        given = blend_given_to_blender()
        raise UsageError(f"cannot read {given}" if given else
                         "no scene: give --blend SCENE.blend (or the .blend to blender)")
    return bpy.context.scene
