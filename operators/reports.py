# SPDX-License-Identifier: GPL-3.0-or-later
"""The last pick's and the last drag's step-by-step reports (``addon.lecture.report``), kept for
the sidebar panel (``panel``) and its Copy and Save operators.

The operators fill it: ``record_pick`` after each pick, ``record_drag`` when a drag ends; scripts
can put a report of their own with ``remember_pick`` / ``remember_drag``.  ``clear`` forgets both:
a file load and unregister call it.  Nothing here draws: the panel reads ``form`` and redraws
when told by ``viewports.tag_redraw``.  ``latest`` says which was remembered last; ``watch``
lets one function hear of each report remembered (the lecture in the viewport, while it is on:
otherwise no one is told anything).
"""

import traceback

from ..addon import rays
from ..addon.lecture import markdown
from ..addon.lecture import report as lecture_report
from . import viewports

READ_ALL_UP_TO = 32   # objects: up to this many, the report reads every geometry (tight volumes)
MAX_OBJECTS = 64      # objects listed in a report (all that passed, then culled ones)

_last = {"pick": None, "drag": None}
_forms = {}  # (kind, form) -> the report in that form, made when first asked for
_stamps = {"pick": 0, "drag": 0, "count": 0}  # kind -> when it was last remembered (a count)
_watcher = {"fn": None}  # called with the kind of each report remembered, if set


def remember_pick(report):
    """Show this pick report (``report.pick_report``, Blender's form) in the panel."""
    _remember("pick", report)


def remember_drag(report):
    """Show this drag report (``report.drag_report``, Blender's form) in the panel."""
    _remember("drag", report)


def _remember(kind, report):
    """``report``: the report, or a function that makes it (``record_pick``: made when first
    asked for)."""
    _last[kind] = report
    for key in [k for k in _forms if k[0] == kind]:
        del _forms[key]
    _stamps["count"] += 1
    _stamps[kind] = _stamps["count"]
    if _watcher["fn"] is not None:
        _watcher["fn"](kind)
    viewports.tag_redraw()


def watch(fn):
    """Call ``fn(kind)`` after each report remembered from now on ("pick", "drag"); None stops."""
    _watcher["fn"] = fn


def latest():
    """The kind of the report remembered last ("pick" or "drag"), or None when there is none;
    and its stamp (a count that grows with each report remembered)."""
    have = [k for k in ("pick", "drag") if _last[k] is not None]
    if not have:
        return None, 0
    kind = max(have, key=lambda k: _stamps[k])
    return kind, _stamps[kind]


def _report(kind):
    """The stored report of ``kind``, made now if it was stored as a recipe."""
    report = _last[kind]
    if callable(report):
        report = _last[kind] = _made(report)
    return report


def _made(make):
    """The report ``make()`` returns, or None if it fails: a report is a view of what happened,
    never the cause of a pick or drag failing (the failure is printed)."""
    try:
        return make()
    except Exception:  # any failure: see the docstring
        traceback.print_exc()
        return None


def record_pick(view, scene, x_s, y_s, mode="exact"):
    """After a pick in ``scene`` (a PickScene): the report of the same ray, made when first asked
    for (the panel drawn, Copy, Save), from what the pick's ray reached, as it was then
    (``PickScene.snapshot``: a click costs no second pick, and a drag after it changes nothing
    in it).  A scene of up to READ_ALL_UP_TO objects is kept whole: the report lists each."""
    origin, direction = rays.screen_ray(x_s, y_s, view)
    items = scene.snapshot(origin, direction, whole_up_to=READ_ALL_UP_TO, mode=mode)
    remember_pick(lambda: lecture_report.pick_report(
        view, items, x_s, y_s, mode, read_all=len(items) <= READ_ALL_UP_TO, max_objects=MAX_OBJECTS))


def record_drag(drag):
    """When a drag ends: its report."""
    remember_drag(_made(lambda: lecture_report.drag_report(drag)))


def clear():
    """Forget both reports (a file load, unregister).  Safe to call any number of times."""
    _last["pick"] = _last["drag"] = None
    _forms.clear()
    viewports.tag_redraw()


def last_pick():
    return _report("pick")


def made(kind):
    """Whether the stored report of ``kind`` is made (not a recipe waiting to be asked for)."""
    return _last[kind] is not None and not callable(_last[kind])


def last_drag():
    return _report("drag")


def reports():
    """The reports there are, pick first."""
    return [r for r in (_report("pick"), _report("drag")) if r is not None]


def report_markdown(conventions="both"):
    """The stored reports as one Markdown document, or None when there is none."""
    have = reports()
    return markdown.to_markdown(have, conventions) if have else None


def form(kind, name):
    """The stored report of ``kind`` ("pick", "drag") in form ``name`` ("blender", "lecture"), or
    None; the lecture's form is made the first time it is asked for."""
    report = _report(kind)
    if report is None:
        return None
    if (kind, name) not in _forms:
        _forms[kind, name] = report if name == "blender" else lecture_report.lecture_form(report)
    return _forms[kind, name]
