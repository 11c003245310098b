# SPDX-License-Identifier: GPL-3.0-or-later
"""Stand-ins for the parts of a context and the events a modal operator's handlers read, so the
tests can drive its state machine without Blender's event loop; and for the layout a panel's
draw() fills, so they can read what it puts up without a UI."""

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


def drag_context(scene):
    """A context as the arcball's drag session reads it: the area and the workspace (Recorders,
    for the header and status texts) and the scene."""
    return SimpleNamespace(area=Recorder(), workspace=Recorder(), scene=scene)


def event(kind, value="NOTHING", x=0, y=0, ctrl=False, shift=False, oskey=False, unicode=""):
    """An event as the handlers read it: its type and value, the mouse in region pixels, the
    modifier keys and the character typed."""
    return SimpleNamespace(type=kind, value=value, mouse_region_x=x, mouse_region_y=y, ctrl=ctrl,
                           shift=shift, oskey=oskey, unicode=unicode)



class Layout:
    """A stand-in for bpy.types.UILayout that records what a draw puts up, every panel open: a
    tuple an item, (kind, text or name, alert, what else it shows): ("label", text, alert, icon),
    ("prop", name, alert, icon), ("op", idname, alert, depress), ("panel", idname, alert,
    default_closed); alert is the alert colour (a highlighted step) of the row it is in."""

    def __init__(self, log, alert=False):
        self.log, self.alert, self.enabled = log, alert, True

    def _child(self, *args, **kw):
        return Layout(self.log, self.alert)

    row = column = split = box = _child

    def label(self, text="", icon="NONE"):
        self.log.append(("label", text, self.alert, icon))

    def prop(self, data, name, **kw):
        assert hasattr(data, name)
        self.log.append(("prop", name, self.alert, kw.get("icon")))

    def operator(self, idname, **kw):
        self.log.append(("op", idname, self.alert, kw.get("depress")))
        return SimpleNamespace()

    def panel(self, idname, default_closed=False):
        self.log.append(("panel", idname, self.alert, default_closed))
        return Layout(self.log, self.alert), Layout(self.log, self.alert)
