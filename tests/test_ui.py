# SPDX-License-Identifier: GPL-3.0-or-later
"""The Pickball tool in a real Blender UI (issue #3): ``tests/ui/drive_tool.py`` under Xvfb.

Runs only with ``PICKBALL_UI=1``: ``scripts/test.sh`` runs it once, as its "ui" build, after the
three pytest builds.  By hand (any Python with pytest; no bpy needed, so no conftest):

    PICKBALL_UI=1 python -m pytest --noconftest -s tests/test_ui.py

It installs the built zip (``$PICKBALL_ZIP``, default the newest ``dist/pickball-*.zip``) with
``blender --command extension install-file -r user_default -e ZIP`` into a fresh user folder
(``$PICKBALL_USER_DIR`` if set, else a new one under /tmp), then runs Debian's blender 4.3 in the
chroot (or ``$BLENDER``) with its full UI under Xvfb (``scripts/xvfb_blender.sh``) on
``drive_tool.py``, which sends simulated events through the tool and checks what they did.
Screenshots, ``report.json`` and Blender's output (``log.txt``) go to ``$PICKBALL_TEST_OUT``
(default /tmp/pickball-ui; with the chroot it must be under /tmp or the checkout, the folders the
chroot shares).  Fails on a failed check, a non-zero exit, a missing screenshot, or any Python
traceback or error report in Blender's output.
"""

import json
import os
import re
import runpy
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "tests" / "ui" / "drive_tool.py"
TIMEOUT = 720  # seconds for the whole Blender run (the script's own watchdog is shorter)
_USER_VARS = ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS",
              "BLENDER_USER_DATAFILES")
# Python tracebacks, and the reports Blender prints for errors ("Error: ..."), e.g. the operator's
# "Arcball drag failed and was cancelled".
BAD_OUTPUT = re.compile(r"^(Traceback \(most recent call last\)|Error: )", re.MULTILINE)

# (tests/conftest.py leaves this file out of the builds that run inside Blender: scripts/test.sh
# runs it as a build of its own, "ui", with --noconftest)


def _zip_path():
    cli = runpy.run_path(str(REPO / "scripts" / "cli.py"))  # (no bpy in it)
    try:
        return cli["newest_zip"]()
    except cli["UsageError"] as ex:
        pytest.fail(str(ex))


def _shared_with_chroot(path):
    """The chroot (scripts/chroot.sh) sees the host's /tmp and the checkout, nothing else."""
    path = Path(path).resolve()
    return any(path == root or root in path.parents for root in (Path("/tmp").resolve(), REPO))


def _blender(*args, user):
    """A blender command line with BLENDER_USER_RESOURCES=user: $BLENDER, or Debian's in the chroot."""
    if os.environ.get("BLENDER"):
        return [os.environ["BLENDER"], *args]
    return [str(REPO / "scripts" / "chroot.sh"), "env", f"BLENDER_USER_RESOURCES={user}", "blender", *args]


def test_drive_tool():
    t0 = time.monotonic()
    out = Path(os.environ.get("PICKBALL_TEST_OUT") or "/tmp/pickball-ui").resolve()
    chroot = not os.environ.get("BLENDER")
    if chroot and not _shared_with_chroot(out):
        pytest.fail(f"PICKBALL_TEST_OUT={out}: Blender runs in the chroot, which only shares /tmp and {REPO}")
    out.mkdir(parents=True, exist_ok=True)
    for old in list(out.glob("*.png")) + [out / "report.json", out / "log.txt"]:
        old.unlink(missing_ok=True)

    user = os.environ.get("PICKBALL_USER_DIR") or tempfile.mkdtemp(prefix="pickball-user-", dir="/tmp")
    owns_user = "PICKBALL_USER_DIR" not in os.environ
    staging = Path(tempfile.mkdtemp(prefix="pickball-ui-zip-", dir="/tmp"))
    try:
        if any(Path(user).iterdir()):
            pytest.fail(f"the user folder {user} is not empty")
        zip_copy = staging / _zip_path().name  # under /tmp, where the chroot sees it
        shutil.copy2(_zip_path(), zip_copy)
        env = {k: v for k, v in os.environ.items() if k not in _USER_VARS}
        env.update(BLENDER_USER_RESOURCES=user, PICKBALL_TEST_OUT=str(out),
                   PICKBALL_XVFB_TIMEOUT=str(TIMEOUT - 20))

        install = subprocess.run(
            _blender("--factory-startup", "--command", "extension", "install-file", "-r", "user_default",
                     "-e", str(zip_copy), user=user),
            env=env, cwd=REPO, capture_output=True, text=True, timeout=120)
        assert install.returncode == 0 and "Installed" in install.stdout, \
            f"installing {zip_copy} failed ({install.returncode}):\n{install.stdout}\n{install.stderr}"
        t_install = time.monotonic() - t0

        run = subprocess.run(["bash", str(REPO / "scripts" / "xvfb_blender.sh"), "--python", str(SCRIPT)],
                             env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, timeout=TIMEOUT)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if owns_user:
            shutil.rmtree(user, ignore_errors=True)
    log = run.stdout
    (out / "log.txt").write_text(log)
    for line in log.splitlines():
        if line.startswith("drive_tool:"):
            print(line)

    report_path = out / "report.json"
    report = json.loads(report_path.read_text()) if report_path.exists() else None
    print(f"test_ui: install {t_install:.1f}s, whole run {time.monotonic() - t0:.1f}s; "
          f"Blender's output in {out / 'log.txt'}")
    if report:
        for name, path in report["screenshots"].items():
            print(f"test_ui: screenshot {name}: {path}")

    def fail(msg, tail=True):
        pytest.fail(msg + (f"\n--- the end of Blender's output ---\n{log[-3000:]}" if tail else ""),
                    pytrace=False)

    bad = [m.group(0) + log[m.end():].split("\n", 1)[0] for m in BAD_OUTPUT.finditer(log)]
    if bad:
        fail(f"Blender printed errors: {bad}")
    if report is None:
        fail(f"drive_tool.py wrote no report (blender exit {run.returncode})")
    failed = [f"  {c['name']}: {c['detail']}" for c in report["checks"] if not c["ok"]]
    if failed or not report["ok"]:
        fail(f"{len(failed)} of {len(report['checks'])} checks failed:\n" + "\n".join(failed), tail=False)
    if run.returncode != 0:
        fail(f"blender exited {run.returncode}")
    missing = [p for p in report["screenshots"].values() if not Path(p).is_file()]
    if not report["screenshots"] or missing:
        fail(f"missing screenshots: {missing or 'none taken'}", tail=False)
