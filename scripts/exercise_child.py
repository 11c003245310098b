# SPDX-License-Identifier: GPL-3.0-or-later
"""The child process of ``scripts/exercise.py check``: it imports the student's file and runs its
steps on the cases it is sent, so that nothing the student's code does (hang, crash, exit, print)
reaches the grader's own process.

    python -I -B scripts/exercise_child.py FILE  < request.json

The request (stdin, read whole before the student's file is imported): {"steps": [names],
"cases": {step: [encoded arguments]}, "memory": the address space it may take, in bytes}.  The
answers go out on stdout, one JSON line each: {"ready": true} (this process has started);
{"import": "ok"} or {"import": "error", "message": ..., "line": ...}; then per step {"start":
step} and {"step": step, "results": [{"ok": answer} or {"error": message}]} (or {"step": step,
"missing": [names]}).  The student's own output (fd 1 included) goes to stderr.
Only numpy and the add-on's pure exercise package are imported here, never bpy.
"""

import importlib
import importlib.machinery
import importlib.util
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PIPELINE_NEEDS = ("camera_ray", "camera_to_world", "pick")


def load_exercise():
    """The pure exercise package (``addon/lecture/exercise``), with the add-on's math, imported
    from the checkout by path (as ``pickball_addon``), without Blender."""
    spec = importlib.util.spec_from_file_location("pickball_addon", ROOT / "addon" / "__init__.py",
                                                  submodule_search_locations=[str(ROOT / "addon")])
    module = importlib.util.module_from_spec(spec)
    sys.modules["pickball_addon"] = module
    spec.loader.exec_module(module)
    return importlib.import_module("pickball_addon.lecture.exercise")


def limit_memory(size):
    """At most ``size`` bytes of address space for this process (RLIMIT_AS): a student's step that
    asks for more gets a MemoryError (its answer) instead of the machine's memory, which the
    grader needs too.  Where the limit cannot be set it is left as it is."""
    if not size:
        return
    try:
        import resource
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if soft == resource.RLIM_INFINITY or soft > size:
            resource.setrlimit(resource.RLIMIT_AS, (size if hard == resource.RLIM_INFINITY else min(size, hard), hard))
    except (ImportError, ValueError, OSError):
        pass


def main():
    file = os.path.abspath(sys.argv[1])
    request = json.loads(sys.stdin.read())
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)  # (the student's code reads no more of the request)
    os.close(null)
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # what the student prints goes to stderr, not into the answers
    sys.stdout = sys.stderr

    def send(message):
        out.write(json.dumps(message) + "\n")
        out.flush()

    limit_memory(request.get("memory"))
    exercise = load_exercise()
    send({"ready": True})  # (the time limits start here: this process's own start is not the student's)
    sys.path.insert(0, os.path.dirname(file))  # (the student's own helper modules beside the file)
    try:
        loader = importlib.machinery.SourceFileLoader("pickball_exercise", file)
        spec = importlib.util.spec_from_loader("pickball_exercise", loader)
        module = importlib.util.module_from_spec(spec)
        sys.modules["pickball_exercise"] = module
        loader.exec_module(module)
    except BaseException as exc:  # (whatever the student's file raises, SystemExit too, is its grade)
        message, line = exercise.import_failure(exc, file)
        send({"import": "error", "message": message, "line": line})
        return
    send({"import": "ok"})
    for step in request["steps"]:
        send({"start": step})
        needs = PIPELINE_NEEDS if step == "pipeline" else (step,)
        missing = [name for name in needs if not callable(getattr(module, name, None))]
        if missing:
            send({"step": step, "missing": missing})
            continue
        results = []
        for encoded in request["cases"][step]:
            try:
                results.append(exercise.run_case(module, step, exercise.decode(encoded)))
            except BaseException as exc:  # (SystemExit, KeyboardInterrupt from the student's code)
                results.append({"error": exercise.describe_exception(exc, file)})
        send({"step": step, "results": results})


if __name__ == "__main__":
    main()
