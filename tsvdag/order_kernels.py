"""Compiled kernels of the orders in which items are numbered (DESIGN §5): first touch, hashes.

Two orders decide which copy of a subtree the structure keeps and where it is stored, so that
counts and bytes equal the authors' tools: the SVDAG numbers each level's items by their first
touch (:func:`class_min`, for :func:`tsvdag.dag.by_first_touch`), and the construction numbers
them by a hash of their sorted child pointers (:func:`sorted_row_seeds`, for
:mod:`tsvdag.construction_order`). In numpy both were scattered minima and per-row sorts over
whole levels, a fifth of a 2048³ build. Numba source only: :func:`tsvdag.kernels.kernel`
serves the ahead-of-time build.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def class_min(classes, times, n):
    """The earliest time of each class 0..n-1, uint64 (n, 2), times compared lexicographically:
    classes int32 (k,), times uint64 (k, 2) (every class occurs)."""
    out = np.full((n, 2), np.uint64(0xFFFFFFFFFFFFFFFF), np.uint64)
    for i in range(classes.shape[0]):
        c = classes[i]
        a, b = times[i, 0], times[i, 1]
        if a < out[c, 0] or (a == out[c, 0] and b < out[c, 1]):
            out[c, 0] = a
            out[c, 1] = b
    return out


@njit(cache=True, nogil=True)
def sorted_row_seeds(rows, handle, mapped):
    """boost-style ``hash_combine`` over each row's values sorted ascending (std::hash of an
    integer is the integer, arithmetic wraps as size_t does), uint64 (n,).

    rows: int64 (n, k); if ``mapped`` a value v >= 0 stands for handle[v] (int64) and a
    negative one (an empty child) for 0xFFFFFFFF, as the authors' empty handle; else the
    values are hashed as they are."""
    n, k = rows.shape
    out = np.empty(n, np.uint64)
    vals = np.empty(k, np.uint64)
    for r in range(n):
        for j in range(k):
            v = rows[r, j]
            if mapped:
                vals[j] = np.uint64(0xFFFFFFFF) if v < 0 else np.uint64(handle[v])
            else:
                vals[j] = np.uint64(v)
        for j in range(1, k):  # insertion sort: k <= 8
            x = vals[j]
            i = j - 1
            while i >= 0 and vals[i] > x:
                vals[i + 1] = vals[i]
                i -= 1
            vals[i + 1] = x
        seed = np.uint64(0)
        for j in range(k):
            seed ^= vals[j] + np.uint64(0x9E3779B9) + (seed << np.uint64(6)) + (seed >> np.uint64(2))
        out[r] = seed
    return out
