# SPDX-License-Identifier: GPL-3.0-or-later
"""What the scripts that drive Blender's full UI share: ``tests/ui/drive_tool.py``,
``tests/ui/make_view_fixtures.py``, ``docs/ui_screenshots.py``, ``scripts/bench_ui.py`` and
``scripts/lecture_cost.py``, each run by a Blender binary as
``scripts/xvfb_blender.sh ... --python SCRIPT``.

Blender does not put a script's folder on sys.path (and this project never touches sys.path), so
each script loads this file by its path, as a namespace of its globals:

    ui = SimpleNamespace(**runpy.run_path(str(Path(__file__).with_name("uiloop.py"))))

- ``Loop(name, watchdog=SECONDS, on_fail=...)``: the run's guard.  From then on any Python
  exception (the script's steps, an operator, a draw handler: whatever Blender prints through
  ``sys.excepthook``), ``loop.fail(msg)`` and, once running, the watchdog's timeout print
  "NAME: [t] ERROR: msg" on stderr, call ``on_fail(msg)`` (e.g. to write a report) and exit 1.
  ``loop.run(steps, tick=SECONDS)`` (which refuses ``--background``) starts the watchdog and runs
  the generator ``steps`` from a ``bpy.app.timers`` timer, one step a call: each bare ``yield``
  lets Blender run its event loop once (the timer is persistent: a step may load a file).  When
  ``steps`` returns, the process exits with its return value (None: 0).  ``loop.log(msg)`` prints
  "NAME: [t] msg", ``loop.screenshot(path)`` writes the whole X screen as a PNG.
- ``exit_now(code)``: leave Blender at once, output flushed.
- ``Mouse(window)``: events through ``window.event_simulate`` (needs ``--enable-event-simulate``,
  which xvfb_blender.sh passes), each at the mouse's position.
- ``ticks(n)``: ``yield`` n times; ``close_splash(mouse)``: factory startup's splash screen away;
  ``window_open_with(module)``: those first steps, and the installed extension enabled.
- ``draw_window(window)``: the window drawn once, now (``wm.redraw_timer``, DRAW_WIN_SWAP: every
  draw handler runs); ``redraw(window, n)``: n passes of the event loop, each followed by a draw,
  then one more pass.
- ``viewport()``: the first window's largest 3D viewport as a temp_override's keywords (its
  region: the camera's in quad view); ``camera_frame(where)``: the camera's frame in that region,
  in pixels; ``frame_pixels(frame, n, rng)``: n random pixels inside it.
- ``ms(samples)``: the median of timings in seconds, in milliseconds.
"""

import ctypes
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time
import traceback

import bpy
import numpy as np
from bpy_extras import view3d_utils


def exit_now(code):
    """Leave Blender at once with code: Python's and C's output flushed (os._exit skips both) and
    Blender's session temp folder removed (os._exit skips that too).  Not wm.quit_blender: it
    writes the undo memory to /tmp/quit.blend (the chroot's /tmp is the host's), and its exit code
    cannot say that something failed."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        ctypes.CDLL(None).fflush(None)
    except Exception:
        pass
    shutil.rmtree(bpy.app.tempdir, ignore_errors=True)
    os._exit(code)


class Loop:
    """One script's run: its log, its failure, its watchdog and the timer that runs its steps."""

    def __init__(self, name, *, watchdog, on_fail=None):
        self.name = name
        self.on_fail = on_fail
        self.t0 = time.monotonic()
        self.watchdog = watchdog
        self._watchdog = None
        self._excepthook = sys.excepthook
        sys.excepthook = self._on_exception

    def seconds(self):
        return time.monotonic() - self.t0

    def log(self, msg, file=None):
        print(f"{self.name}: [{self.seconds():5.1f}s] {msg}", file=file or sys.stdout, flush=True)

    def fail(self, msg):
        """Print msg, let on_fail record it, exit 1 (from any thread: the watchdog's too)."""
        self.log(f"ERROR: {msg}", file=sys.stderr)
        try:
            if self.on_fail is not None:
                self.on_fail(msg)
        finally:
            exit_now(1)

    def _on_exception(self, tp, value, tb):
        # Any traceback Blender prints through Python ends the run at once.
        self._excepthook(tp, value, tb)
        self.fail(f"Python exception: {tp.__name__}: {value}")

    def run(self, steps, *, tick, first_interval=0.2):
        """Run the generator steps, one step every tick seconds, then exit with what it returns;
        from now on the watchdog runs.  Fails at once without Blender's UI."""
        if bpy.app.background:
            self.fail("needs Blender's UI: run it with scripts/xvfb_blender.sh, not --background")
        self._watchdog = threading.Timer(self.watchdog, self.fail, args=(f"timed out after {self.watchdog}s",))
        self._watchdog.daemon = True
        self._watchdog.start()

        def timer():
            try:
                next(steps)
            except StopIteration as done:
                self._watchdog.cancel()
                exit_now(done.value or 0)
            except BaseException as ex:
                traceback.print_exc()
                self.fail(f"Python exception in the steps: {type(ex).__name__}: {ex}")
            return tick

        bpy.app.timers.register(timer, first_interval=first_interval, persistent=True)  # steps may load files

    def screenshot(self, path):
        """The whole X screen as a PNG (Blender's own screen.screenshot reads back black under Xvfb
        and llvmpipe)."""
        os.makedirs(os.path.dirname(path), exist_ok=True)
        r = subprocess.run(["sh", "-c", 'xwd -root -silent | convert xwd:- "$1"', "sh", path],
                           capture_output=True, text=True)
        if r.returncode != 0 or not os.path.exists(path):
            self.fail(f"screenshot {path} failed: {r.stderr.strip()}")
        self.log(f"screenshot {path}")
        return path


class Mouse:
    """The mouse in one window.  event_simulate puts every event's position into the window's
    event state, so key and button events go at the mouse's position too (x = y = 0 would move
    the mouse)."""

    def __init__(self, window):
        self.window = window
        self.x, self.y = window.width // 2, window.height // 2

    def move(self, x, y, **mods):
        self.x, self.y = int(round(x)), int(round(y))
        self.window.event_simulate(type='MOUSEMOVE', value='NOTHING', x=self.x, y=self.y, **mods)

    def send(self, type, value, **mods):
        """A key or button event (type, value as in bpy.types.Event), modifiers as keywords."""
        self.window.event_simulate(type=type, value=value, x=self.x, y=self.y, **mods)


def ticks(n):
    """n passes of Blender's event loop (in a generator: ``yield from ticks(n)``)."""
    for _ in range(n):
        yield


def close_splash(mouse):
    """Factory startup opens the splash screen: Esc, with the mouse in the middle of the window."""
    mouse.move(mouse.window.width // 2, mouse.window.height // 2)
    mouse.send('ESC', 'PRESS')
    mouse.send('ESC', 'RELEASE')


def window_open_with(module):
    """A script's first steps: the window open (4 passes), the splash closed, the installed
    extension ``module`` enabled (in a generator: ``yield from window_open_with(MODULE)``)."""
    import addon_utils
    yield from ticks(4)
    close_splash(Mouse(bpy.context.window_manager.windows[0]))
    yield
    addon_utils.enable(module, default_set=True)



# --- drawing ----------------------------------------------------------------------------------------

def draw_window(window):
    """Draw window once, now, as Blender's event loop would (every draw handler runs: one that
    raises ends the run); returns the operator's result."""
    with bpy.context.temp_override(window=window, screen=window.screen):
        return bpy.ops.wm.redraw_timer(type='DRAW_WIN_SWAP', iterations=1)


def redraw(window, n=1):
    """n passes of the event loop, each followed by a draw of window, then one more pass (in a
    generator: ``yield from redraw(window, n)``)."""
    for _ in range(n):
        yield
        draw_window(window)
    yield


# --- the viewport, for measurements -----------------------------------------------------------------

def viewport():
    """The first window's largest 3D viewport, as a temp_override's keywords (window, screen, area,
    region): its WINDOW region, in quad view the one looking through the camera."""
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    regions = [r for r in area.regions if r.type == "WINDOW"]
    region = max(regions, key=lambda r: r.data.view_perspective == "CAMERA")
    return dict(window=window, screen=window.screen, area=area, region=region)


def camera_frame(where, margin=None):
    """The scene camera's frame as region ``where["region"]`` shows it: (x_min, y_min, x_max, y_max),
    region pixels; with a margin, clipped to the region less that many pixels on each side."""
    scene, region = bpy.context.scene, where["region"]
    cam = scene.camera
    corners = [view3d_utils.location_3d_to_region_2d(region, region.data, cam.matrix_world @ v)
               for v in cam.data.view_frame(scene=scene)]
    xs, ys = [c.x for c in corners], [c.y for c in corners]
    if margin is None:
        return min(xs), min(ys), max(xs), max(ys)
    return (max(min(xs), margin), max(min(ys), margin),
            min(max(xs), region.width - margin), min(max(ys), region.height - margin))


def frame_pixels(frame, n, rng):
    """n region pixels inside frame (x_min, y_min, x_max, y_max), drawn from the numpy Generator
    rng (all the x's, then all the y's): an n × 2 int array."""
    x0, y0, x1, y1 = frame
    return np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)]).astype(int)


def ms(samples, digits=None):
    """The median of samples (seconds) in milliseconds; rounded to that many digits if given."""
    median = statistics.median(samples) * 1e3
    return median if digits is None else round(median, digits)
