# SPDX-License-Identifier: GPL-3.0-or-later
"""How the lecture's numbers are written, in the Markdown report, the sidebar panel and the demo's
figures alike: values to a number of significant digits, vectors, matrices, a volume's verdict."""

import math

DIGITS = 6  # significant digits in the Markdown (the panel and the figures ask for fewer)


def fmt(x, digits=DIGITS):
    """One value as text: numbers to ``digits`` significant digits (no "-0"), None as "—"."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    text = f"{x:.{digits}g}"
    return "0" if text in ("-0", "0") or float(text) == 0.0 else text


def vec(values, digits=DIGITS):
    """A vector as "(x, y, z)", each value as ``fmt`` writes it."""
    return "(" + ", ".join(fmt(x, digits) for x in values) + ")"


def matrix_block(rows, digits=DIGITS):
    """A matrix as a fenced Markdown block, columns aligned."""
    cells = [[fmt(x, digits) for x in row] for row in rows]
    width = max(len(c) for row in cells for c in row)
    return ["```", *("  ".join(c.rjust(width) for c in row) for row in cells), "```"]


def matrix_cells(rows, digits=4):
    """A matrix's entries as text with one number of decimals for all, ``digits`` significant
    digits of its largest entry (so a float32 round-off of 1e-8 next to 4.17 reads 0, and the
    columns line up): the panel's grid of labels."""
    values = [[float(x) for x in row] for row in rows]
    top = max((abs(x) for row in values for x in row if math.isfinite(x)), default=0.0)
    decimals = 0 if top == 0 else min(8, max(0, digits - 1 - math.floor(math.log10(top))))
    out = []
    for row in values:
        cells = []
        for x in row:
            text = f"{x:.{decimals}f}"
            if "." in text:
                text = text.rstrip("0").rstrip(".")
            cells.append("0" if text in ("-0", "0", "") else text)
        out.append(cells)
    return out


def verdict(volume, digits=DIGITS):
    """A bounding volume's test in words: "t = 2.5: pass", "t = —: fail", or not tested (a mode
    that tests only the other volume)."""
    if not volume["tested"]:
        return "not tested in this mode"
    return f"t = {fmt(volume['t'], digits)}: {'pass' if volume['passed'] else 'fail'}"
