# SPDX-License-Identifier: GPL-3.0-or-later
"""The lecture drawn in the viewport: the marks of ``addon/lecture/marks.py`` with the ``gpu``
module and ``blf``, each where it belongs, by ``overlay``'s rule: the 2D parts of the action (the
clicked pixel, the ball, the drag's points) only in the region where it happened, the scene's
parts in every 3D view of that window, each in its own view, labels at the points that region's
own view projects them to.

Two draw handlers, in place only while the lecture is on (``start``, ``stop``: ``lecture`` calls
them from its toggle, a file load and unregister): POST_VIEW draws the world's lines and filled
triangles (depth test off: over the scene, as the figures draw over their renders), POST_PIXEL
the dots, the labels (on a panel, as the figures write them; never over one another, nor under a
sidebar or toolbar drawn over the region: ``place_label``, ``visible_part``) and the action's 2D
parts.  What
to draw comes from ``lecture`` (``start(source)``: a function returning (key, where, make) or
None; ``make(eye)`` gives the marks as that view sees them, kept per region while key and the
region's view stay the same).  Shaders are made on first draw, never in background mode (no
handler is added there).  ``drawn`` records what each region drew since the last ``changed``
(for the tests): parts, dots and labels with the region pixels they went to.
"""

import bpy
import numpy as np

from ..addon.lecture import marks as lecture_marks
from ..addon.lecture.style import PAPER
from . import overlay, viewports

LABEL_SIZE = 12.0  # points at UI scale 1
#: where a label looks for room off the labels and dots before it: lines down (−) and up (+)
LABEL_MOVES = (0, -1, 1, -2, 2, -3, 3, -4, 4, -5, 5, -6, 6, -7, 7, -8, 8)
HALO, HALO_ALPHA = 2.0, 0.55  # the light casing under lines and dots: pixels wider, its opacity
#: the regions drawn over a 3D view's with region overlap: the toolbar and sidebar at its sides,
#: the header and the tool settings at its top (or bottom)
OVERLAPPING = ("TOOLS", "UI", "HEADER", "TOOL_HEADER")
_handlers = viewports.DrawHandlers()
_source = {"fn": None}
_cache = {}        # region pointer -> ((key, the view it was made for), marks)
#: (window, region) pointers -> {"parts": {(step, part, obj)}, "dots": {(part, obj): [(x, y)]},
#: "labels": {(part, obj): (text, anchor (x, y), where the text went (x, y), its panel (x0, y0,
#: x1, y1))}, "dropped": [(part, obj)] (labels with no room left)}: what that region drew last
#: (region pixels, y up) since ``changed``
drawn = {}


def start(source):
    """Draw what ``source()`` says in every 3D view (not in background mode)."""
    _source["fn"] = source
    changed()
    _handlers.add("lecture_3d", _draw_3d, "POST_VIEW")
    _handlers.add("lecture_2d", _draw_2d, "POST_PIXEL")


def stop():
    """Remove both draw handlers and forget everything (safe to call any number of times)."""
    _source["fn"] = None
    _handlers.clear()
    changed()


def handlers():
    """The names of the draw handlers in place (for the tests)."""
    return _handlers.names()


def changed():
    """What to draw has changed (a pick, a drag, another step or form): forget the marks made
    and what was drawn."""
    _cache.clear()
    drawn.clear()


def _marks_here():
    """The marks the region drawing now draws, and its (window, region) pointers; or None."""
    source = _source["fn"]
    got = source() if source is not None else None
    if got is None:
        return None
    key, where, make = got
    context = bpy.context
    region, rv3d = context.region, context.region_data
    here = overlay.where(context)
    if where is None or rv3d is None or here[0] != where[0]:
        return None  # another window's, or no view
    view = (tuple(map(tuple, rv3d.view_matrix)), bool(rv3d.is_perspective))
    cached = _cache.get(here[1])
    if key is None or cached is None or cached[0] != (key, view):
        eye = lecture_marks.Eye.of_view(np.array(rv3d.view_matrix, dtype=float), rv3d.is_perspective)
        cached = _cache[here[1]] = ((key, view), make(eye))
    action = here == where
    marks = [m for m in cached[1] if m.where == lecture_marks.EVERY
             or (m.where == lecture_marks.ACTION) == action]
    return marks, here, region, rv3d


def _record(here):
    return drawn.setdefault(here, {"parts": set(), "dots": {}, "labels": {}, "dropped": []})


def _begin():
    """A draw callback's start: (marks, region, rv3d, region size, this region's record) with
    blending on and no depth test, or None where nothing is drawn."""
    got = _marks_here()
    if got is None:
        return None
    marks, here, region, rv3d = got
    import gpu
    gpu.state.depth_test_set("NONE")
    gpu.state.blend_set("ALPHA")
    return marks, region, rv3d, (float(region.width), float(region.height)), _record(here)


def _end():
    import gpu
    gpu.state.blend_set("NONE")


def _rgba(colour, alpha=1.0):
    return (*map(float, colour[:3]), alpha)


def _xyz(points):
    p = np.asarray(points, dtype=float)
    if p.shape[-1] == 2:
        p = np.c_[p, np.zeros(len(p))]
    return [tuple(q) for q in p]


def _lines(points, kind, colour, width, size, halo=True):
    """Lines ``width`` pixels wide; ``halo``: on a light casing first, so that the figures' dark
    inks read on the viewport's dark background as on their white paper."""
    from gpu_extras.batch import batch_for_shader
    shader = viewports.builtin_shader("POLYLINE_UNIFORM_COLOR")
    batch = batch_for_shader(shader, "LINES" if kind == lecture_marks.LINES else "LINE_STRIP", {"pos": _xyz(points)})
    shader.uniform_float("viewportSize", size)
    for w, c in (((width + HALO, _rgba(PAPER, HALO_ALPHA)),) if halo else ()) + ((width, _rgba(colour)),):
        shader.uniform_float("lineWidth", float(w))
        shader.uniform_float("color", c)
        batch.draw(shader)


def _tris(points, colour, alpha=1.0):
    from gpu_extras.batch import batch_for_shader
    shader = viewports.builtin_shader("UNIFORM_COLOR")
    batch = batch_for_shader(shader, "TRIS", {"pos": _xyz(points)})
    shader.uniform_float("color", _rgba(colour, alpha))
    batch.draw(shader)


def _draw_3d():
    """The world's lines and triangles, in the region's own view (every 3D view of the window)."""
    got = _begin()
    if got is None:
        return
    marks, region, _, size, record = got
    world = [m for m in marks if not m.screen]
    for m in sorted((m for m in world if m.kind == lecture_marks.TRIS), key=lambda m: m.step):
        _tris(m.points, m.colour, m.alpha)
        record["parts"].add((m.step, m.part, m.obj))
    for m in world:
        if m.kind in (lecture_marks.LINES, lecture_marks.STRIP) and len(m.points) > 1:
            _lines(m.points, m.kind, m.colour, m.width, size)
            record["parts"].add((m.step, m.part, m.obj))
    _end()


def _project(rv3d, region, points):
    """World points -> region pixels (y up) by the region's own perspective matrix; NaN where
    a point is behind a perspective view."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    clip = np.c_[p, np.ones(len(p))] @ np.array(rv3d.perspective_matrix, dtype=float).T
    w = np.where(clip[:, 3] > 1e-9, clip[:, 3], np.nan)
    with np.errstate(invalid="ignore"):
        ndc = clip[:, :2] / w[:, None]
    return np.c_[(ndc[:, 0] + 1.0) * region.width / 2.0, (ndc[:, 1] + 1.0) * region.height / 2.0]


def _disc(centre, radius, segments=20):
    t = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    ring = np.c_[centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)]
    return np.stack([np.repeat(np.asarray(centre, dtype=float)[None], segments, 0), ring[:-1], ring[1:]],
                    1).reshape(-1, 2)


def visible_part(region, regions, overlap=True):
    """The part of ``region`` (region pixels: x0, y0, x1, y1) not under a toolbar, sidebar or
    header that overlaps it (``preferences.system.use_region_overlap``: they are drawn over the
    viewport, and Blender keeps its own text out of them): each such region of the area
    (``regions``, ``OVERLAPPING``) shown over it cuts the side it is on."""
    x0, y0, x1, y1 = 0.0, 0.0, float(region.width), float(region.height)
    if not overlap:
        return x0, y0, x1, y1
    for r in regions:
        if r.type not in OVERLAPPING or r.width <= 1 or r.height <= 1:
            continue
        if r.x >= region.x + region.width or r.x + r.width <= region.x or \
                r.y >= region.y + region.height or r.y + r.height <= region.y:
            continue  # not over this region (another quadrant's side, or beside it: no overlap)
        if r.type in ("TOOLS", "UI"):  # a side
            if r.x + r.width / 2.0 < region.x + region.width / 2.0:
                x0 = max(x0, float(r.x + r.width - region.x))
            else:
                x1 = min(x1, float(r.x - region.x))
        elif r.y + r.height / 2.0 > region.y + region.height / 2.0:  # a header at the top
            y1 = min(y1, float(r.y - region.y))
        else:  # or at the bottom
            y0 = max(y0, float(r.y + r.height - region.y))
    return x0, y0, x1, y1


#: regions that float over a corner of the viewport (Adjust Last Operation's panel): labels keep
#: off their boxes, as off one another's
FLOATING = ("HUD",)


def covering_boxes(region, regions):
    """The boxes (region pixels: x0, y0, x1, y1) of the floating panels (``FLOATING``) shown over
    ``region``: labels are not drawn under them."""
    boxes = []
    for r in regions:
        if r.type not in FLOATING or r.width <= 1 or r.height <= 1:
            continue
        box = (float(r.x - region.x), float(r.y - region.y), float(r.x + r.width - region.x),
               float(r.y + r.height - region.y))
        if box[0] < region.width and box[2] > 0 and box[1] < region.height and box[3] > 0:
            boxes.append(box)
    return boxes


def place_label(x, y, w, h, pad, rect, placed):
    """Where a label of text w × h (its start at x, y; ``pad`` around it) goes: the first place,
    a line at a time down and up (``LABEL_MOVES``), then beside its point on the other side, that
    lies inside ``rect`` (the region's visible part) and off every box in ``placed``; moved inside
    ``rect`` if it would cross its edge.  Returns (x, y, its panel) or None where no place is free
    or the label is bigger than ``rect`` (it is not drawn: labels never cover one another, nor
    run under a sidebar; ``fit_text`` shortens a text first)."""
    line = h + 2.0 * pad + 2.0
    x0, y0, x1, y1 = rect
    if w + 2.0 * pad > x1 - x0 or h + 2.0 * pad > y1 - y0:  # it cannot lie inside: not drawn
        return None
    for dx in (0.0, -(w + 2.0 * pad + 24.0)):
        for move in LABEL_MOVES:
            bx = min(max(x + dx, x0 + pad), x1 - w - pad)
            bx = max(bx, x0 + pad)  # (wider than the region: from its left edge)
            by = min(max(y + move * line, y0 + pad), y1 - h - pad)
            box = (bx - pad, by - pad, bx + w + pad, by + h + pad)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed):
                return bx, by, box
    return None


def fit_text(text, room, width_of):
    """``text``, or its longest start followed by "…" whose width (``width_of``) is at most
    ``room``, as Blender shortens a label too long for its button; "" where not even "…" fits."""
    if width_of(text) <= room:
        return text
    lo, hi = 0, len(text)  # the longest start that fits: width_of(text[:n] + "…") grows with n
    while lo < hi:
        n = (lo + hi + 1) // 2
        if width_of(text[:n].rstrip() + "…") <= room:
            lo = n
        else:
            hi = n - 1
    short = text[:lo].rstrip() + "…"
    return short if width_of(short) <= room else ""


def _label(text, xy, colour, scale, size, align, placed, rect):
    """Text at region pixel xy (its start, or its middle: ``align``) on a white panel with a
    border in its colour, as the figures write their labels, where ``place_label`` finds room
    inside ``rect`` off the boxes ``placed`` before it (dots and panels: a list it adds this
    one's to); a text wider than ``rect`` shortened to fit (``fit_text``).  Returns where it went,
    its panel and the text drawn, or None (no room: not drawn)."""
    import blf

    font = 0
    blf.size(font, LABEL_SIZE * scale)
    pad = 3.0 * scale
    text = fit_text(text, rect[2] - rect[0] - 2.0 * pad, lambda t: blf.dimensions(font, t)[0])
    if not text:
        return None
    w, h = blf.dimensions(font, text)
    got = place_label(float(xy[0]) - (w / 2.0 if align == "centre" else 0.0), float(xy[1]), w, h, pad, rect, placed)
    if got is None:
        return None
    x, y, box = got
    placed.append(box)
    corners = [(box[0], box[1]), (box[2], box[1]), (box[2], box[3]), (box[0], box[3])]
    _tris([corners[0], corners[1], corners[2], corners[0], corners[2], corners[3]], PAPER)
    _lines(corners + corners[:1], lecture_marks.STRIP, colour, 1.0, size, halo=False)
    blf.position(font, x, y, 0.0)
    blf.color(font, *_rgba(colour))
    blf.draw(font, text)
    return (x, y), box, text


def _draw_2d():
    """Dots and labels where the region's view puts them; the action's 2D parts in its region."""
    got = _begin()
    if got is None:
        return
    marks, region, rv3d, size, record = got
    context = bpy.context
    scale = context.preferences.system.ui_scale
    area = context.area
    rect = visible_part(region, area.regions if area is not None else (),
                        bool(getattr(context.preferences.system, "use_region_overlap", False)))

    def pixels(m):
        if m.screen:  # the lecture's screen (y down) -> region pixels (y up)
            return np.c_[m.points[:, 0], region.height - m.points[:, 1]]
        return _project(rv3d, region, m.points)

    for m in marks:
        if m.screen and m.kind in (lecture_marks.LINES, lecture_marks.STRIP) and len(m.points) > 1:
            _lines(pixels(m), m.kind, m.colour, m.width, size)
            record["parts"].add((m.step, m.part, m.obj))
    # the boxes labels keep off: floating panels', the dots', then each label's
    placed = covering_boxes(region, area.regions) if area is not None else []
    for m in marks:
        if m.kind == lecture_marks.DOTS:
            xy = pixels(m)
            xy = xy[np.isfinite(xy).all(axis=1)]
            r = m.width * scale + HALO
            placed += [(x - r, y - r, x + r, y + r) for x, y in xy]
            if len(xy):
                _tris(np.concatenate([_disc(c, m.width * scale + HALO / 2) for c in xy]), PAPER, HALO_ALPHA)
                _tris(np.concatenate([_disc(c, m.width * scale) for c in xy]), m.colour)
                record["parts"].add((m.step, m.part, m.obj))
                record["dots"][m.part, m.obj] = [tuple(map(float, c)) for c in xy]
    # the later steps' labels first (the hit's, then the triangle's...): they keep their places
    for m in sorted((m for m in marks if m.kind == lecture_marks.LABEL), key=lambda m: -m.step):
        xy = pixels(m)[0]
        if np.isfinite(xy).all():
            got = _label(m.text, xy + np.asarray(m.offset, dtype=float) * scale, m.colour, scale, size,
                         m.align, placed, rect)
            if got is None:  # no room left in the region's visible part
                record["dropped"].append((m.part, m.obj))
                continue
            at, box, text = got
            record["parts"].add((m.step, m.part, m.obj))
            record["labels"][m.part, m.obj] = (text, (float(xy[0]), float(xy[1])), at, box)
    _end()
