# SPDX-License-Identifier: GPL-3.0-or-later
"""One Blender, started once, that runs Pickball's scripts in forked children (tests/commands.py).

Each script run under test otherwise starts a Blender of its own: importing bpy (or starting
``blender --background``) costs about 0.9 s of CPU, some 150 times per build.  This process
imports bpy once and then forks a child per run, the child starting where a fresh process
starts: Blender's factory state, nothing of Pickball imported, the script run as ``__main__``
with the run's arguments, environment, working folder, stdin from /dev/null and stdout and
stderr to the files given.  The parent waits for the child (killing it at the run's timeout)
and answers with its exit status, as ``subprocess`` gives it (negative: the signal).

What a fork cannot give, commands.run gives a fresh process for: variables Blender reads as it
starts (``commands.START_VARIABLES``), resource limits (preexec_fn), and every run the test asks
to be fresh (what Blender does as it starts up and shuts down: its temporary folder, its
messages at exit).  The child ends with ``os._exit`` after the script, as Pickball's scripts end
(``cli.quiet_exit``: Blender's shutdown prints nothing of theirs); its Blender never shuts down,
so its session folder is this process's, removed when this process ends.

    python tests/script_server.py FD                       (Blender as a Python module)
    blender --background --factory-startup --python tests/script_server.py -- FD

FD is one end of a socket pair: one JSON line a request, one a reply; the server ends when the
other end closes.
"""

import ctypes
import json
import os
import runpy
import select
import signal
import socket
import sys
import traceback

import bpy

BINARY = not getattr(bpy.app, "is_module", False)
LIBC = ctypes.CDLL(None)
#: The exit status of a child whose .blend did not load: commands.run runs it again, fresh.
CANNOT_LOAD = 75


def flush():
    """Python's and C's buffered output written out (C's as exit() would: Blender prints through
    C's stdio, which a fork copies and os._exit drops)."""
    sys.stdout.flush()
    sys.stderr.flush()
    LIBC.fflush(None)


def exit_status(exc):
    """What Python's own exit makes of a SystemExit: None 0, a number itself, else printed, 1."""
    code = exc.code
    if code is None:
        return 0
    if isinstance(code, int):
        return code & 0xFF
    print(code, file=sys.stderr)
    return 1


def child(req):
    """In the forked child: become the script's process and run it; never returns."""
    status = 1
    try:
        fds = [os.open(os.devnull, os.O_RDONLY),
               os.open(req["stdout"], os.O_WRONLY | os.O_TRUNC),
               os.open(req["stderr"], os.O_WRONLY | os.O_TRUNC)]
        for fd, target in zip(fds, (0, 1, 2), strict=True):
            os.dup2(fd, target)
            os.close(fd)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGPIPE, signal.SIGALRM):
            signal.signal(sig, signal.default_int_handler if sig == signal.SIGINT
                          else signal.SIG_IGN if sig == signal.SIGPIPE else signal.SIG_DFL)
        os.environ.clear()
        os.environ.update(req["env"])
        os.chdir(req["cwd"])
        sys.argv = list(req["argv"])
        if req.get("blend"):  # a blender binary loads the .blend given before --python as it starts
            try:
                bpy.ops.wm.open_mainfile(filepath=os.path.abspath(req["blend"]))
            except RuntimeError:  # a failed load ends blender as it starts: a fresh process shows how
                status = CANNOT_LOAD
                return
        try:
            runpy.run_path(req["script"], run_name="__main__")
            status = 0
        except SystemExit as exc:
            status = exit_status(exc)
        except BaseException:  # any uncaught error: printed as the process would print it
            traceback.print_exc()
            status = 0 if BINARY else 1  # a --python script's error does not fail blender without --python-exit-code
    except BaseException:  # a failure to set the child up: shown, and the run fails
        traceback.print_exc()
        status = 70
    finally:
        try:
            flush()
        finally:
            os._exit(status)


def wait(pid, timeout):
    """The child's exit status as subprocess gives it, or None when it ran past timeout (killed)."""
    pidfd = os.pidfd_open(pid)
    try:
        ready, _, _ = select.select([pidfd], [], [], timeout)
        if not ready:
            os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
    finally:
        os.close(pidfd)
    if not ready:
        return None
    return os.waitstatus_to_exitcode(status)


def serve(sock):
    reader = sock.makefile("r", encoding="utf-8")
    for line in reader:
        req = json.loads(line)
        flush()
        pid = os.fork()
        if pid == 0:
            sock.close()
            child(req)
        status = wait(pid, req["timeout"])
        sock.sendall((json.dumps({"status": status}) + "\n").encode())


def main():
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    sock = socket.socket(fileno=int(args[0]))
    try:
        serve(sock)
    finally:
        sock.close()


main()
