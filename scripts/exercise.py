# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture as exercises: hand out the exercise file, grade a student's.

    python3 scripts/exercise.py new DIR
    python3 scripts/exercise.py check FILE [--step NAME] [--json OUT] [--timeout S]
    blender --background --factory-startup --python scripts/exercise.py -- check FILE ...

``new`` writes DIR/pickball_exercise.py (DIR is made if missing; an existing file is never
overwritten): one function per step of the lecture, its docstring the slide's formula (with the
corrections of docs/lecture-notes.md), its body ``raise NotImplementedError``.

``check`` grades FILE step by step (``addon/lecture/exercise``): seeded random cases and the hard
ones, against Pickball's own functions and, where Blender has an answer, against Blender's
(``addon/blender/exercise_cases``: Scene.ray_cast, intersect_ray_tri, view3d_utils, the camera's
matrices, Matrix.inverted).  It prints per step pass or fail, the first failing case (inputs, the
expected answer, the student's) and a hint for a known mistake, then the score.  ``--step`` grades
one step, ``--json OUT`` writes Gradescope's results.json, ``--timeout`` is each step's time limit
in seconds (default 10).

The student's code runs in a child process (``scripts/exercise_child.py``), never in this one: a
step that hangs, raises, returns a wrong shape or NaN fails that step alone; a file that does not
import fails every step with its line and message; either way the grade is written and the exit
status is 0.  Misuse (no such file, a bad option) is one line on stderr, exit status 2.

With no Blender in the Python that runs it, it first sets up Blender as a Python module (bpy 4.2
LTS, ``scripts/setup.sh --module``, as demo.py does) and runs itself again there.
"""

import argparse
import json
import os
import runpy
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

cli = runpy.run_path(str(HERE / "cli.py"))["load"]("exercise.py")

#: The cases are the same on every run (a grade can be reproduced).
SEED = 17
TIMEOUT = 10.0
CHILD = HERE / "exercise_child.py"
START = 120.0  # seconds the child process may take to start (Python, numpy, the grader's package)
STEPS = ("camera_ray", "camera_to_world", "world_to_object", "ray_sphere", "ray_aabb", "ray_triangle", "pick",
         "ball_point", "axis_angle", "axis_to_object")  # (addon/lecture/exercise's STEPS: checked by the tests)


def positive_seconds(text):
    value = cli.finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def parser():
    p = cli.ArgumentParser(prog="exercise.py", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True, metavar="new|check", parser_class=cli.ArgumentParser)
    new = sub.add_parser("new", help="write DIR/pickball_exercise.py")
    new.add_argument("dir", metavar="DIR")
    check = sub.add_parser("check", help="grade a student's file")
    check.add_argument("file", metavar="FILE")
    check.add_argument("--step", choices=STEPS, help="grade this step only")
    check.add_argument("--json", metavar="OUT", help="write Gradescope's results.json here")
    check.add_argument("--timeout", type=positive_seconds, default=TIMEOUT, metavar="S",
                       help="each step's time limit in seconds (default: %(default)s)")
    return p


def parse(argv):
    args = parser().parse_args(argv)
    if args.command == "check":
        path = Path(args.file)
        if not path.exists():
            raise cli.UsageError(f"no such file: {args.file}")
        if path.is_dir():
            raise cli.UsageError(f"{args.file} is a folder, not a Python file")
        if not path.is_file():
            raise cli.UsageError(f"{args.file} is not a regular file")
        if not os.access(path, os.R_OK):
            raise cli.UsageError(f"cannot read {args.file}: permission denied")
        # (what it holds is the student's: a file that is not Python fails every step, as a grade)
        args.json_out = cli.check_output(args.json, "results file") if args.json is not None else None
    return args


def exercise_module():
    """The pure exercise package, without Blender (``new`` needs nothing more)."""
    import importlib
    cli.import_path("pickball_addon", cli.ROOT / "addon")
    return importlib.import_module("pickball_addon.lecture.exercise")


# --- new ---------------------------------------------------------------------------------------

def new(args):
    ex = exercise_module()
    folder = cli.check_folder(args.dir, "exercise's folder")
    target = folder / ex.FILE_NAME
    if os.path.lexists(target):
        raise cli.UsageError(f"{target} exists already: not overwriting it (move it away, or choose another DIR)")
    cli.check_output(target, "exercise file", new_folders=True)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        cli.write_text(target, ex.template())
    except OSError as exc:
        cli.fail(f"cannot write {target}: {exc.strerror or exc}", status=1)
    print(f"wrote {target}: {len(ex.STEPS)} functions to write ({', '.join(ex.STEPS)})")


# --- check: the child process ------------------------------------------------------------------

class Child:
    """One child process running the student's file on the steps it is given; answers come back
    one JSON line at a time (``scripts/exercise_child.py``)."""

    def __init__(self, file, steps, cases):
        self.log = tempfile.TemporaryFile()  # the student's own output (a pipe could fill and stall it)
        # -I: none of this environment's Python settings; -B: no __pycache__ beside the student's file
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        self.process = subprocess.Popen([sys.executable, "-I", "-B", str(CHILD), str(file)], stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=self.log, env=env, start_new_session=True)
        self.buffer = b""
        request = json.dumps({"steps": steps, "cases": cases, "memory": child_memory()}).encode()
        try:
            self.process.stdin.write(request)
            self.process.stdin.close()
        except BrokenPipeError:
            pass

    def message(self, deadline):
        """The next line as JSON, or "timeout", or "ended" (the process is gone)."""
        fd = self.process.stdout.fileno()
        while b"\n" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                return "timeout"
            ready, _, _ = select.select([fd], [], [], left)
            if ready:
                chunk = os.read(fd, 1 << 20)
                if not chunk:
                    return "ended"
                self.buffer += chunk
        line, _, self.buffer = self.buffer.partition(b"\n")
        try:
            return json.loads(line)
        except ValueError:
            return "garbled"

    def end(self):
        """Stop it and what the student's code started (its whole process group, its own: made by
        start_new_session, and signalled before the child is reaped, so its id is still ours)."""
        if self.process.returncode is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except OSError:
                pass
            self.process.wait()
        self.process.stdout.close()

    def how_it_ended(self):
        self.end()
        code = self.process.returncode
        why = f"killed by signal {-code}" if code < 0 else f"exit status {code}"
        self.log.seek(0)
        tail = [line for line in self.log.read()[-4000:].decode(errors="replace").splitlines() if line.strip()]
        return why + (f"; its last words: {tail[-1].strip()}" if tail else "")

    def close(self):
        self.end()
        self.log.close()


#: The child's address space: half the memory this process could take now, within these bounds.
CHILD_MEMORY = (2 ** 30, 4 * 2 ** 30)


def child_memory():
    """How much address space the child process may take (``CHILD_MEMORY``, from
    ``cli.memory_limits``): a student's step that asks for more gets a MemoryError."""
    limits = cli.memory_limits()
    free = min(size for size, _ in limits) if limits else CHILD_MEMORY[1] * 2
    return int(min(max(free // 2, CHILD_MEMORY[0]), CHILD_MEMORY[1]))


def run_student(file, steps, cases, timeout):
    """Each step's outcome for the grader: {"results": [...]} or {"failed": why}.  One child
    process for all steps; one that hangs or dies is stopped, that step fails, and a new child
    takes the steps after it."""
    outcomes = {}
    todo = list(steps)
    shown = Path(file)
    while todo:
        child = Child(file, todo, {s: cases[s] for s in todo})
        try:
            ready = child.message(time.monotonic() + START)
            if not (isinstance(ready, dict) and ready.get("ready")):
                cli.fail(f"the grader's child process did not start ({child.how_it_ended()})", status=1)
            first = child.message(time.monotonic() + timeout)
            if not isinstance(first, dict) or "import" not in first:
                why = (f"importing it took longer than {timeout:g} s (the time limit)" if first == "timeout"
                       else f"importing it ended the process ({child.how_it_ended()})")
                for step in todo:
                    outcomes[step] = {"failed": f"{shown} did not import: {why}"}
                return outcomes
            if first["import"] != "ok":
                line = f", line {first['line']}" if first.get("line") else ""
                for step in todo:
                    outcomes[step] = {"failed": f"{shown}{line}: {first['message']} (the file does not import)"}
                return outcomes
            while todo:
                step = todo[0]
                started = child.message(time.monotonic() + timeout)
                if isinstance(started, dict) and started.get("start") == step:
                    got = child.message(time.monotonic() + timeout)
                else:
                    got = started
                if isinstance(got, dict) and got.get("step") == step:
                    todo.pop(0)
                    if "missing" in got:
                        outcomes[step] = {"failed": f"{shown} has no function {', '.join(got['missing'])}"}
                    else:
                        outcomes[step] = {"results": got["results"]}
                    continue
                todo.pop(0)
                if got == "timeout":
                    outcomes[step] = {"failed": f"it took longer than {timeout:g} s (the time limit): stopped"}
                else:
                    outcomes[step] = {"failed": f"it ended the process ({child.how_it_ended()})"}
                break  # a new child for the steps left
        finally:
            child.close()
    return outcomes


# --- check ---------------------------------------------------------------------------------------

def check(args, out):
    import importlib

    import bpy
    cli.load_pickball()
    ex = importlib.import_module("pickball.addon.lecture.exercise")
    blender_cases = importlib.import_module("pickball.addon.blender.exercise_cases")
    with cli.setup_messages():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        cases = ex.seeded_cases(SEED)
        made = blender_cases.make_cases(SEED)
    for step, extra in made.cases.items():
        cases.setdefault(step, []).extend(extra)
    steps = [args.step] if args.step else [*ex.STEPS, "pipeline"]
    cases = {s: cases[s] for s in steps}
    request = ex.child_request(cases)
    file = Path(args.file).absolute()
    outcomes = run_student(file, steps, request, args.timeout)
    grades = ex.grade_all(cases, outcomes)
    out.write(ex.report_text(grades, args.file))
    if made.set_aside:
        out.write(f"(Blender's answer set aside, float32 against float64: {', '.join(made.set_aside)})\n")
    out.flush()
    if args.json_out is not None:
        results = ex.gradescope(grades)
        try:
            cli.write_text(args.json_out, json.dumps(results, indent=1, allow_nan=False) + "\n")
        except OSError as exc:
            cli.fail(f"cannot write {args.json}: {exc.strerror or exc}", status=1)


def main():
    argv = cli.arguments()
    try:
        args = parse(argv)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    cli.ensure_bpy("exercise.py", __file__, argv, "PICKBALL_EXERCISE_SETUP",
                   needs="bpy" if args.command == "check" else "numpy")
    try:
        if args.command == "new":
            new(args)
            return 0
        out = cli.json_stdout()  # the real stdout: the report only; fd 1 (Blender's C code) -> stderr
        check(args, out)
    except cli.UsageError as exc:
        cli.fail(str(exc))
    cli.quiet_exit()
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    if code:
        sys.exit(code)
