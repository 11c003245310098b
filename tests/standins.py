# SPDX-License-Identifier: GPL-3.0-or-later
"""Stand-ins for the parts of a context and the events a modal operator's handlers read, so the
tests can drive its state machine without Blender's event loop."""

from types import SimpleNamespace


class Recorder:
    """An area, a workspace or a window manager: records the header and status texts set and
    the timers removed; redraws nothing."""

    def __init__(self):
        self.calls = []

    def header_text_set(self, text):
        self.calls.append(text)

    def status_text_set(self, text):
        self.calls.append(text)

    def event_timer_remove(self, timer):
        self.calls.append(("timer removed", timer))

    def tag_redraw(self):
        pass


def event(kind, value="NOTHING", x=0, y=0, ctrl=False, shift=False, oskey=False, unicode=""):
    """An event as the handlers read it: its type and value, the mouse in region pixels, the
    modifier keys and the character typed."""
    return SimpleNamespace(type=kind, value=value, mouse_region_x=x, mouse_region_y=y, ctrl=ctrl,
                           shift=shift, oskey=oskey, unicode=unicode)
