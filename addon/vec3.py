# SPDX-License-Identifier: GPL-3.0-or-later
"""Arithmetic on 3-vectors over the last axis of numpy arrays, written out component by component.

Written out, not through BLAS or numpy's reductions over a short axis: the same rounding for one
ray and for a million (a matrix product may round differently by shape, and the batch path must
answer every pixel exactly as the single ray does), and faster for (N, 3) arrays.
"""

import numpy as np


def dot3(x, y):
    """x · y over the last axis."""
    return x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]


def cross3(x, y):
    """x × y over the last axis, written out (see ``dot3``)."""
    return np.stack([x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1],
                     x[..., 2] * y[..., 0] - x[..., 0] * y[..., 2],
                     x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]], axis=-1)


def max3(x):
    """The largest of the three values on the last axis (numpy's reduction over an axis of three
    is slow; this is exact, so it changes no answer)."""
    return np.maximum(np.maximum(x[..., 0], x[..., 1]), x[..., 2])


def min3(x):
    return np.minimum(np.minimum(x[..., 0], x[..., 1]), x[..., 2])


def two_sum(a, b):
    """a + b as (s, e) with s = fl(a + b) and s + e = a + b exactly (Knuth's TwoSum)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def two_product(a, b):
    """a · b as (p, e) with p = fl(a b) and p + e = a b exactly (Dekker's product, by splitting
    each factor into halves of 26 bits)."""
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _split(a):
    c = 134217729.0 * a  # 2^27 + 1
    hi = c - (c - a)
    return hi, a - hi
