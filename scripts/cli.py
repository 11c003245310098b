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
import errno
import importlib.util
import io
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
USAGE_ERROR = 2
PROG = "pickball"  # the script's name in error lines: each script sets its own


class UsageError(Exception):
    """A mistake in what the user asked for: reported in one line, exit status 2."""


class BlendError(UsageError):
    """A .blend that cannot be read: Blender's own messages say why, before our one line."""


def setup_messages():
    """Hold back Blender's messages while a script sets up (loads its scene, checks its inputs):
    a bad input is then one line of ours, and only a .blend that cannot be read (``BlendError``)
    or a crash shows what Blender said."""
    return captured_output(show_on_error=lambda exc: isinstance(exc, BlendError))


#: What a negative number looks like on a command line: argparse's own pattern knows -5 and -.5,
#: not -1e2 or -inf (which it takes for unknown options).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but an error is a UsageError (one line), not argparse's usage text + exit,
    "-1e2" is a number (``NEGATIVE_NUMBER``), and an option's text is never empty (an
    empty name or path would otherwise read as "not given": ``nonempty``)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if hasattr(self, "_negative_number_matcher"):  # argparse's own (Python 3.11 to 3.13)
            self._negative_number_matcher = NEGATIVE_NUMBER

    def add_argument(self, *args, **kwargs):
        action = kwargs.get("action", "store")
        takes_value = action in ("store", "append", "extend") or isinstance(action, type)
        if takes_value and kwargs.get("type") is None and kwargs.get("nargs") != 0:
            kwargs["type"] = nonempty
        return super().add_argument(*args, **kwargs)

    def error(self, message):
        raise UsageError(message)


def nonempty(value):
    """An argparse type (every option's without one of its own): any text but the empty string."""
    if value == "":
        raise argparse.ArgumentTypeError("must not be empty")
    return value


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


#: The largest image side: Blender's own limit for a render resolution.
MAX_SIDE = 65536


def image_side(value):
    """An argparse type: an image's width or height, 1 to ``MAX_SIDE`` pixels."""
    try:
        side = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {value!r}") from None
    if side <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {value!r}")
    if side > MAX_SIDE:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_SIDE} (Blender's largest image side): {value!r}")
    return side


def image_size(resolution, scene):
    """The image a script works at: ``--resolution`` (checked by ``image_side``), or the scene's
    render size with its percentage applied (``views.render_size``), which may pass ``MAX_SIDE``
    (Blender takes up to 65536 pixels a side at up to 32767 %): UsageError then."""
    if resolution:
        return tuple(resolution)
    views = importlib.import_module("pickball.addon.blender.views")
    w, h = views.render_size(scene)
    if max(w, h) > MAX_SIDE:
        r = scene.render
        raise UsageError(f"the scene's render size, {w} × {h} ({r.resolution_x} × {r.resolution_y} at "
                         f"{r.resolution_percentage} %), passes {MAX_SIDE} pixels a side (Blender's largest "
                         "image side): give --resolution W H")
    return w, h


def floats(values):
    """A vector or a row of a matrix as a list of plain floats, for JSON."""
    return [float(x) for x in values]


def json_line(value):
    """One line of JSON: strict JSON, so a NaN or an infinity is an error here (a bug), never a
    bare ``NaN`` on stdout."""
    return json.dumps(value, allow_nan=False) + "\n"


_json_out = None


def json_stdout():
    """The stream for JSON lines (the real stdout); from now on fd 1 goes to stderr.  Also where
    a script's run starts: from here a signal that ends it ends it quietly (``end_quietly``)."""
    global _json_out
    if _json_out is None:
        sys.stdout.flush()
        _json_out = os.fdopen(os.dup(1), "w", buffering=1)
        os.dup2(2, 1)
        sys.stdout = sys.stderr
        end_quietly()
    return _json_out


def one_line(text):
    """``text`` on one line: line breaks in it (a path may have them) written as \\n, \\r."""
    return str(text).replace("\r", "\\r").replace("\n", "\\n")


def fail(message, status=USAGE_ERROR):
    """One line on stderr and exit; works alike under the bpy module and a blender binary.

    ``os._exit``, not ``sys.exit``: the process ends at once, the same way under both, and nothing
    of Blender's own shutdown (``atexit`` under the module, its quit under a binary) can follow the
    one line ("Blender quit", "Not freed memory blocks").  What that shutdown would have cleaned
    up, Blender's session temporary folder, is removed here (``remove_blender_tempdir``)."""
    sys.stderr.write(f"{PROG}: error: {one_line(message)}\n")
    sys.stderr.flush()
    if _json_out is not None:
        _json_out.flush()
    remove_blender_tempdir()
    os._exit(status)


#: The session folder Blender makes as it starts (``BLI_temp_dir_session``): blender_ and six
#: letters or digits, in its base temporary folder.
BLENDER_TEMPDIR = re.compile(r"^blender_[A-Za-z0-9]{6}$")


def remove_blender_tempdir():
    """Remove Blender's session temporary folder (``bpy.app.tempdir``), as Blender does when it
    quits: for an exit that skips Blender's shutdown (``os._exit``, a signal).  Only Blender's
    own: a folder named blender_XXXXXX in the system's temporary folder ($TMPDIR) or the one the
    preferences name; nothing if bpy was never loaded."""
    bpy = sys.modules.get("bpy")
    if bpy is None:
        return
    try:
        folder = Path(bpy.app.tempdir)
        bases = {Path(tempfile.gettempdir()).resolve()}
        with contextlib.suppress(Exception):
            if bpy.context.preferences.filepaths.temporary_directory:
                bases.add(Path(bpy.context.preferences.filepaths.temporary_directory).resolve())
    except Exception:  # (a bpy half loaded, or without these: leave it)
        return
    if BLENDER_TEMPDIR.match(folder.name) and folder.parent.resolve() in bases and not folder.is_symlink() \
            and folder.is_dir():
        shutil.rmtree(folder, ignore_errors=True)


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


class ImportAlongside:
    """Modules imported on a thread of their own while this one works on, for ``join`` to wait
    for (re-raising what their import raised).  For the lecture's pure modules, and numpy, which
    bpy 4.2 does not import (45 ms; 62–132 ms in a slower hour), while Blender reads a .blend:
    its file load lets go of the interpreter (bpy 4.2, scene A: numpy and the load 86 ms one
    after the other, 50 ms together;
    ``pick.py --pick-map`` at 640 × 360, 0.954 s -> 0.905 s).  Never for a module that reads
    Blender's data, or its types, as it is imported: Blender's data is the loading thread's."""

    def __init__(self, names):
        self.error = None

        def run():
            try:
                for name in names:
                    importlib.import_module(name)
            except BaseException as exc:  # (handed to join, which raises it in its own thread)
                self.error = exc
        self.thread = threading.Thread(target=run, name="pickball-import", daemon=True)
        self.thread.start()

    def join(self):
        self.thread.join()
        if self.error is not None:
            raise self.error


def load_script(name):
    """``scripts/<name>.py`` or the package ``scripts/<name>/``, as ``pickball_<name>``."""
    here = ROOT / "scripts"
    return import_path(f"pickball_{name}", here / name if (here / name).is_dir() else here / f"{name}.py")


# --- outputs: checked before any work, written whole or not at all --------------------------------

def names_a_folder(path):
    """Whether ``path``, as written, can only name a folder: it ends in a slash, or in "." or
    ".." (Path() would drop the slash and the ".", and a file would be written there instead)."""
    return os.path.basename(str(path)) in ("", ".", "..")


def check_output(path, what="output", new_folders=False):
    """The file a script will write, checked before any work starts: not a folder (nor a name
    that can only be one: ``names_a_folder``), in a folder that exists and takes a new file (tried,
    not guessed: a read-only or special file system says no only when asked).  With
    ``new_folders`` the folder may be missing, if the script can make it (``check_folder``): the
    caller makes it once every check has passed.  Returns it as an absolute Path; UsageError says
    why not.  Nothing is made: the file tried is removed at once."""
    if names_a_folder(path):
        raise UsageError(f"cannot write the {what} {path}: it names a folder")
    target = Path(path).expanduser().absolute()
    if target.is_dir():
        raise UsageError(f"cannot write the {what} {path}: it is a folder")
    folder = target.parent
    if new_folders:
        check_folder(folder, f"folder of the {what}")
    elif not folder.is_dir():
        raise UsageError(f"cannot write the {what} {path}: no folder {folder}")
    if target.exists() and not target.is_file():
        raise UsageError(f"cannot write the {what} {path}: it is not a regular file")
    if folder.is_dir():  # tried with the longest name a write makes there (a name too long fails now)
        try_writing(folder, f"cannot write the {what} {path}", *temporary_name(target))
    return target


def temporary_name(target):
    """The prefix and suffix of ``write_atomic``'s temporary file for ``target``; the suffix
    tried also has the "@" Blender's save writes its own temporary file with."""
    return f".{target.name}.", ".tmp" + target.suffix + "@"


def check_folder(path, what="folder"):
    """A folder a script will write into, made if missing: checked before any work, making
    nothing.  It is a folder, or it can be made: the nearest of its parents that exists is a
    folder that takes a new entry (tried), and nothing on the way is a file.  Returns it as an
    absolute Path (the caller makes it, ``mkdir(parents=True, exist_ok=True)``, once every check
    has passed); UsageError says why not."""
    folder = Path(path).expanduser().absolute()
    for sub in (folder, *folder.parents):
        if os.path.lexists(sub) and not sub.is_dir():
            raise UsageError(f"cannot write into the {what} {path}: {sub} is not a folder")
        if sub.is_dir():
            try_writing(sub, f"cannot write into the {what} {path}")
            return folder
    raise UsageError(f"cannot write into the {what} {path}: no folder on its way exists")


def try_writing(folder, message, prefix=".pickball.", suffix=".probe"):
    """UsageError(message: the system's reason) unless ``folder`` takes a new file, tried (and
    removed at once)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{message}: {exc.strerror or exc}") from None


#: The signals that end a script: SIGTERM and SIGHUP end a process by default, and Ctrl-C's
#: SIGINT (Python's KeyboardInterrupt, a traceback) is taken alike: ``end_quietly``'s handler ends
#: the process by the signal, with no traceback, the temporary files of a write in progress and
#: Blender's session folder removed.
TERMINATING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP", "SIGINT") if hasattr(signal, name))
_writing = set()  # the temporary files a write is making now (``write_atomic``)


def _end_by_signal(signum, frame):
    """The process ends by ``signum``, as it would have by default (its exit status says so):
    what it printed flushed, the temporary files of a write in progress and Blender's session
    folder (``remove_blender_tempdir``) removed first."""
    for path in list(_writing):
        with contextlib.suppress(OSError):
            os.unlink(path)
    for stream in (_json_out, sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            if stream is not None:
                stream.flush()
    remove_blender_tempdir()
    signal.signal(signum, signal.SIG_DFL)
    signal.raise_signal(signum)
    os._exit(128 + signum)  # (only if the signal did not end the process)


def ensure_bpy(prog, script, argv, flag, needs="bpy"):
    """Run ``script`` where ``needs`` (a module: bpy, or numpy) imports: in this Python if it has
    it (what bpy prints as it starts is held back: 5.x logs "Using config from OCIO" on stdout
    when $OCIO is set), else set up Blender as a Python module, bpy 4.2 LTS, with ``scripts/setup.sh
    --module`` (idempotent) and run ``script`` again there with ``argv``, one line on stderr
    saying so.  ``flag``: the environment variable that marks the second run, where a missing
    module is a failure, not another set-up."""
    try:
        with captured_output():
            importlib.import_module(needs)
        return
    except ImportError:
        pass
    cache = Path(os.environ.get("PICKBALL_CACHE")
                 or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pickball")
    python = cache / "venv-4.2" / "bin" / "python"  # 4.2 LTS: a .blend it saves opens in every supported Blender
    if os.environ.get(flag) == "1":
        fail(f"{python} has no {needs} even after scripts/setup.sh --module", status=1)
    what = "Blender" if needs == "bpy" else needs
    sys.stderr.write(f"{prog}: no {what} in this Python ({sys.executable}): setting up Blender as a "
                     f"Python module (bpy 4.2 LTS) in {python.parent.parent} with scripts/setup.sh --module, "
                     "then running there\n")
    sys.stderr.flush()
    setup = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh"), "--module"], stdout=sys.stderr)
    if setup.returncode:
        fail(f"scripts/setup.sh --module failed (exit {setup.returncode})", status=1)
    os.environ[flag] = "1"
    os.environ["PICKBALL_CACHE"] = str(cache)
    os.execv(str(python), [str(python), str(Path(script).resolve()), *argv])


def quiet_exit():
    """What Blender prints as it shuts down ("Not freed memory blocks" from Blender as a module,
    "Blender quit") says nothing to the user of a script that has finished: send it nowhere.  Only
    in the background (in Blender's UI the script's output is not the terminal's), and only once
    bpy is there."""
    bpy = sys.modules.get("bpy")
    if bpy is None or not bpy.app.background:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    os.close(null)


def end_quietly():
    """From now on SIGTERM, SIGHUP and SIGINT end the process quietly (``_end_by_signal``): in
    the middle of a pick map or a drag as in a write.  Only in Python's main thread (where
    signals are caught), and only for a signal whose handler is its default (Python's for SIGINT):
    a handler a caller put there is left alone."""
    if threading.current_thread() is threading.main_thread():
        for sig in TERMINATING:
            if signal.getsignal(sig) in (signal.SIG_DFL, signal.default_int_handler):
                signal.signal(sig, _end_by_signal)


def write_atomic(path, write, backup=False):
    """Write ``path`` whole or not at all: ``write(tmp)`` writes a temporary file beside it (same
    folder, so the rename cannot cross file systems), which then replaces ``path`` in one rename.
    Nothing is left half-written, and a folder is never moved; a SIGTERM, SIGHUP or SIGINT on the
    way removes the temporary file (and Blender's own beside it, "@") before it ends the process
    (``end_quietly``, which a write turns on).  ``backup`` keeps the file it replaces as ``path``
    + "1", as Blender's "Save Versions" does for a .blend.  Returns ``path``; an OSError on the
    way leaves ``path`` as it was."""
    target = Path(path)
    end_quietly()
    prefix, suffix = temporary_name(target)
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix.rstrip("@"), dir=target.parent)
    os.close(fd)
    os.unlink(tmp)  # a fresh name for ``write`` (Blender would keep an existing file as a backup)
    temporary = {tmp, tmp + "@"}
    _writing.update(temporary)
    try:
        write(tmp)
        if backup and target.is_file():
            old = target.with_name(target.name + "1")
            if not old.is_dir():
                os.replace(target, old)
        os.replace(tmp, target)
    except BaseException:
        for name in temporary:
            with contextlib.suppress(OSError):
                os.unlink(name)
        raise
    finally:
        _writing.difference_update(temporary)
    return target


#: The pieces ``write_npz`` deflates on its threads, bytes: each starts a deflate stream afresh
#: (its dictionary empty), which costs well under 1 % in size at this length
NPZ_PIECE = 1 << 22


def write_npz(path, arrays, workers=1, level=1, date_time=None):
    """``arrays`` (name -> array) to ``path`` as ``np.savez_compressed`` writes them: a zip of
    .npy members (``np.load`` reads it; zip64 headers, as numpy forces), deflated at ``level``.
    Each member is deflated in pieces of ``NPZ_PIECE`` bytes on ``workers`` threads (zlib lets
    go of the interpreter): every piece a raw deflate stream of its own, ended by a sync flush but
    the last, so that one after another they are one stream (as pigz writes it), which the
    member stores.  The file is the same, byte for byte, for any number of workers.
    ``date_time``: the members' time (a ``time.struct_time``; default now, as numpy's)."""
    import struct
    import time
    import zlib
    from concurrent.futures import ThreadPoolExecutor

    import numpy as np

    def deflate(piece, last):
        c = zlib.compressobj(level, zlib.DEFLATED, -15)
        return c.compress(piece) + c.flush(zlib.Z_FINISH if last else zlib.Z_SYNC_FLUSH)

    def npy_pieces(array):
        """The member's bytes, in pieces: the .npy header, then the data (no copy of it)."""
        array = np.asanyarray(array)
        if not (array.flags.c_contiguous and array.dtype.kind in "biuf"):  # (small ones: numpy's own writer)
            buf = io.BytesIO()
            np.lib.format.write_array(buf, array, allow_pickle=False)
            return [buf.getvalue()]
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(header, np.lib.format.header_data_from_array_1_0(array))
        data = memoryview(array.reshape(-1)).cast("B") if array.size else memoryview(b"")
        return [header.getvalue()] + [data[k:k + NPZ_PIECE] for k in range(0, len(data), NPZ_PIECE)]

    now = time.localtime() if date_time is None else date_time
    dos_time = now.tm_hour << 11 | now.tm_min << 5 | now.tm_sec // 2
    dos_date = (max(now.tm_year, 1980) - 1980) << 9 | now.tm_mon << 5 | now.tm_mday
    with ThreadPoolExecutor(max_workers=max(1, int(workers)), thread_name_prefix="pickball-npz") as pool, \
            open(path, "wb") as out:
        central = []
        for name, array in arrays.items():
            pieces = npy_pieces(array)
            done = [pool.submit(deflate, piece, k == len(pieces) - 1) for k, piece in enumerate(pieces)]
            crc = 0
            for piece in pieces:  # (meanwhile, on this thread)
                crc = zlib.crc32(piece, crc)
            packed = [d.result() for d in done]
            size, packed_size = sum(len(p) for p in pieces), sum(len(p) for p in packed)
            filename = (name + ".npy").encode("ascii")
            offset = out.tell()
            out.write(struct.pack("<4s5H3L2H", b"PK\x03\x04", 45, 0, 8, dos_time, dos_date, crc,
                                  0xFFFFFFFF, 0xFFFFFFFF, len(filename), 20))
            out.write(filename + struct.pack("<2H2Q", 1, 16, size, packed_size))
            for p in packed:
                out.write(p)
            central.append(struct.pack("<4s4B4H3L5H2L", b"PK\x01\x02", 45, 3, 45, 0, 0, 8, dos_time, dos_date,
                                       crc, 0xFFFFFFFF, 0xFFFFFFFF, len(filename), 28, 0, 0, 0, 0o600 << 16,
                                       0xFFFFFFFF) + filename + struct.pack("<2H3Q", 1, 24, size, packed_size, offset))
        start = out.tell()
        for entry in central:
            out.write(entry)
        end = out.tell()
        n = len(central)
        out.write(struct.pack("<4sQ2H2L4Q", b"PK\x06\x06", 44, 45, 45, 0, 0, n, n, end - start, start))
        out.write(struct.pack("<4sLQL", b"PK\x06\x07", 0, end, 1))
        out.write(struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, min(n, 0xFFFF), min(n, 0xFFFF),
                              min(end - start, 0xFFFFFFFF), min(start, 0xFFFFFFFF), 0))


def write_text(path, text):
    """``write_atomic`` for UTF-8 text."""
    def write(tmp):
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
    return write_atomic(path, write)


def save_blend(bpy, path):
    """Blender's save of the open file (``wm.save_as_mainfile``, a copy) written whole to ``path``
    (``write_atomic``), the file it replaces kept as ``path``1 when Blender's "Save Versions" asks
    for one, as Blender saves.  Blender's messages are held back: a failure is an OSError with the
    reason in one line (``blender_save_failure``)."""
    def write(tmp):
        with captured_output():
            bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True)
    try:
        return write_atomic(path, write, backup=bpy.context.preferences.filepaths.save_version > 0)
    except RuntimeError as exc:
        raise blender_save_failure(bpy, exc, Path(path).parent) from None


#: Below this much free space a failed save is taken for a full disk, whatever Blender says.
SAVE_ROOM = 2 ** 20


def blender_save_failure(bpy, exc, folder):
    """The OSError for Blender's failed save ``exc`` (a RuntimeError): its reason, without
    Blender's "Error: "; or, on a full disk, "No space left on device": Blender reports what its
    last system call left in errno, which on a full disk is "No such file or directory".  The disk
    counts as full when the folder has less room than the file it would write needs (taken as the
    size of the .blend that was loaded, at least ``SAVE_ROOM``)."""
    lines = str(exc).strip().splitlines() or ["Blender's save failed"]
    reason = lines[-1].removeprefix("Error: ")
    needed = SAVE_ROOM
    with contextlib.suppress(OSError, AttributeError):
        if bpy.data.filepath:
            needed = max(needed, os.path.getsize(bpy.data.filepath))
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        free = None
    if free is not None and free < needed:
        return OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({free // 1024} KiB free)")
    return OSError(reason)


def memory_limits():
    """The memory this process can still take, by each limit that applies, as (bytes, what):
    the machine's (Linux's MemAvailable), and what the process's own limits leave of it: its
    address space (``ulimit -v``, RLIMIT_AS, less its VmSize) and its data (``ulimit -d``,
    RLIMIT_DATA, less its VmData).  Unknown ones are left out."""
    limits = []
    free = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    free = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    if free is None:
        with contextlib.suppress(ValueError, OSError, AttributeError):
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    if free is not None:
        limits.append((free, "free"))
    status = {}
    with contextlib.suppress(OSError, ValueError, IndexError):
        with open("/proc/self/status") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key in ("VmSize", "VmData"):
                    status[key] = int(value.split()[0]) * 1024
    try:
        import resource
    except ImportError:
        return limits
    for name, used, what in (("RLIMIT_AS", "VmSize", "address-space limit (ulimit -v)"),
                             ("RLIMIT_DATA", "VmData", "data limit (ulimit -d)")):
        with contextlib.suppress(ValueError, OSError, AttributeError):
            soft = resource.getrlimit(getattr(resource, name))[0]
            if soft != resource.RLIM_INFINITY:
                limits.append((max(soft - status.get(used, 0), 0), f"left under the process's {what}"))
    return limits


def check_memory(needed, what):
    """UsageError, before anything is allocated, if ``what`` needs more memory than this process
    can take (``memory_limits``: what the machine has free, and the process's own limits)."""
    limits = memory_limits()
    if limits:
        free, why = min(limits)
        if needed > free:
            raise UsageError(f"{what} needs about {needed / 2 ** 30:.1f} GiB of memory; "
                             f"{free / 2 ** 30:.1f} GiB are {why}")


# --- inputs ------------------------------------------------------------------------------------------

def read_text_file(path, what, max_bytes):
    """A text file a user gave, as str: UTF-8 (with or without a byte-order mark) or UTF-16 with
    its mark; at most ``max_bytes`` (read no further: /dev/zero is a file too).  UsageError for a
    file that cannot be read, is too large, or is not text."""
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise UsageError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise UsageError(f"{what} {path} is larger than {max_bytes // 2 ** 20} MiB")
    if data.startswith((b"\xff\xfe\0\0", b"\0\0\xfe\xff")):  # (before UTF-16's: FF FE starts both)
        raise UsageError(f"{what} {path} is UTF-32 text (its byte-order mark says so): "
                         "give it as UTF-8, or UTF-16 with its mark")
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        encoding = "utf-16"
    elif b"\0" in data:
        raise UsageError(f"{what} {path} is not a text file (it holds NUL bytes)")
    else:
        encoding = "utf-8-sig"
    try:
        decoded = data.decode(encoding)
    except UnicodeDecodeError as exc:
        raise UsageError(f"{what} {path} is not {'UTF-16' if encoding == 'utf-16' else 'UTF-8'} text "
                         f"(byte {exc.start})") from None
    if "\0" in decoded:  # (UTF-16 can spell a NUL too)
        raise UsageError(f"{what} {path} is not a text file (it holds NUL characters)")
    return decoded


# --- Blender's own messages ----------------------------------------------------------------------------

#: The holder: a child that keeps what it is sent, and writes it to stderr unless the last thing
#: it got is HELD_BACK (a load that went well).  If the process dies on the way (Blender crashes
#: on a corrupt file) the pipe closes without it, and the messages reach stderr all the same.
HELD_BACK = b"\x1b[pickball: held back]\n"
HOLDER = ("import sys; data = sys.stdin.buffer.read(); "
          f"sys.stdout.buffer.write(b'' if data.endswith({HELD_BACK!r}) else data); sys.stdout.flush()")


@contextlib.contextmanager
def captured_output(show_on_error=False):
    """Blender's own messages while the block runs (fd 1 and 2, C code included) are held back,
    so a success prints nothing of them; with ``show_on_error`` (True, or a test of the exception)
    they reach stderr if the block raises, and they always do if Blender crashes in it (they go to
    a holder process, which outlives a crash).  Blocks nest: an inner one that shows its messages
    passes them on to the outer one."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        holder = subprocess.Popen([sys.executable, "-c", HOLDER], stdin=subprocess.PIPE, stdout=2,
                                  stderr=subprocess.DEVNULL)
        sink = holder.stdin
    except OSError:  # no Python to run it: a temporary file (which a crash takes with it)
        holder, sink = None, tempfile.TemporaryFile()
    saved = os.dup(1), os.dup(2)
    os.dup2(sink.fileno(), 1)
    os.dup2(sink.fileno(), 2)
    failed = False
    try:
        yield
    except BaseException as exc:
        failed = show_on_error(exc) if callable(show_on_error) else show_on_error
        raise
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        show = failed
        if holder is not None:
            if not show:
                sink.write(HELD_BACK)
            sink.close()
            holder.wait()
        else:
            if show:
                sink.seek(0)
                sys.stderr.write(sink.read().decode(errors="replace"))
            sink.close()


def open_blend(bpy, path):
    """Load a .blend for a script, or raise UsageError saying why it cannot be (after Blender's
    own messages, which say more)."""
    p = Path(path)
    if not os.path.isfile(path):  # (as the system reads it: "F.blend/" is no file)
        raise UsageError(f"no such .blend file: {path}")
    try:
        with captured_output(show_on_error=True):
            bpy.ops.wm.open_mainfile(filepath=str(p), load_ui=False)
    except RuntimeError as exc:
        reason = str(exc).strip().splitlines()[-1].removeprefix("Error: ")
        raise BlendError(f"cannot read {path}: {reason}") from None


def blend_given_to_blender(argv=None):
    """Under a blender binary: the .blend named on blender's own command line (before ``--``)."""
    argv = sys.argv if argv is None else argv
    head = argv[:argv.index("--")] if "--" in argv else argv
    return next((a for a in head[1:] if a.endswith(".blend")), None)


def find_camera(bpy, scene, name=None):
    """The camera object to look through: ``name``, or the scene's camera; UsageError if none."""
    if name is not None:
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
    parser.add_argument("--resolution", nargs=2, type=image_side, metavar=("W", "H"),
                        help="image size (default: the render size × percentage)")


def load_scene(bpy, blend):
    """Load ``blend``, or, under a blender binary, take the .blend blender has read."""
    if blend is not None:
        open_blend(bpy, blend)
    elif not bpy.data.filepath:
        given = blend_given_to_blender()
        raise UsageError(f"cannot read {given}" if given else
                         "no scene: give --blend SCENE.blend (or the .blend to blender)")
    return bpy.context.scene


# --- Blender's real UI, for measurements -------------------------------------------------------

def newest_zip():
    """The zip to install: $PICKBALL_ZIP if set (scripts/test.sh sets it), else the newest built
    dist/pickball-*.zip; UsageError if there is none (the tests load this file for it too)."""
    if os.environ.get("PICKBALL_ZIP"):
        path = Path(os.environ["PICKBALL_ZIP"]).resolve()
        if not path.is_file():
            raise UsageError(f"PICKBALL_ZIP={path}: no such file")
        return path
    zips = sorted((ROOT / "dist").glob("pickball-*.zip"), key=lambda p: p.stat().st_mtime)
    if not zips:
        raise UsageError("no dist/pickball-*.zip: run scripts/build.sh or set PICKBALL_ZIP")
    return zips[-1]


def run_in_ui(script, script_args, prefix, timeout=1800):
    """Run a Blender script (``--python script -- script_args``) in Blender's real UI under Xvfb
    (``scripts/xvfb_blender.sh``: Debian's Blender in its root, or $BLENDER), with the newest built
    zip installed into a throw-away user folder (removed after), and yield Blender's output line by
    line as it comes (a run takes minutes).  Lines starting with ``prefix + ":"`` are the script's
    own.  Exits the process with one line if installing or the run fails."""
    import shutil
    package = newest_zip()
    user = tempfile.mkdtemp(prefix="pickball-user-", dir="/tmp")  # (under /tmp: the Debian root shares it)
    last, error = "", None
    try:
        zip_copy = Path(user) / package.name
        shutil.copy2(package, zip_copy)
        env = dict(os.environ, BLENDER_USER_RESOURCES=user, PICKBALL_XVFB_TIMEOUT=str(timeout))
        blender = [os.environ["BLENDER"]] if os.environ.get("BLENDER") else \
            [str(ROOT / "scripts" / "chroot.sh"), "env", f"BLENDER_USER_RESOURCES={user}", "blender"]
        install = subprocess.run([*blender, "--factory-startup", "--command", "extension", "install-file",
                                  "-r", "user_default", "-e", str(zip_copy)], env=env, capture_output=True, text=True)
        if install.returncode or "Installed" not in install.stdout:
            error = f"installing {package.name} failed: {(install.stderr or install.stdout).strip()}"
        else:
            with subprocess.Popen(["bash", str(ROOT / "scripts" / "xvfb_blender.sh"), "--python", str(script),
                                   "--", *map(str, script_args)], env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True) as run:
                for line in run.stdout:
                    last = line.strip() or last
                    yield line.rstrip("\n")
            if run.returncode:
                error = f"the run in Blender's UI failed ({run.returncode}): {last}"
    finally:
        shutil.rmtree(user, ignore_errors=True)
    if error:
        fail(error, 1)
