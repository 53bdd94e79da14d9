"""Compiled kernels of the SVDAG build and of the orders its items are numbered in (DESIGN §5).

A level's nodes are gathered from the sorted child keys below them (:func:`parent_rows`). Two
orders decide which copy of a subtree the structure keeps and where it is stored, so that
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


@njit(cache=True, nogil=True)
def parent_rows(keys, ids, times, slot_bits):
    """The parents of sorted child items, in one pass.

    keys: uint64 (n,) strictly increasing child keys; ids: int32 (n,) their items; times: uint64
    (n, 2) their first touches, or (0, 2) for none. Returns the parents' keys uint64 (m,)
    (key >> slot_bits), their rows int32 (m, 2^slot_bits) of child items (-1 where absent) and
    their first touches uint64 (m, 2) (the least child's, lexicographic; (0, 2) without times).
    """
    n = keys.shape[0]
    shift = np.uint64(slot_bits)
    m = 0
    for i in range(n):
        if i == 0 or (keys[i] >> shift) != (keys[i - 1] >> shift):
            m += 1
    width = 1 << slot_bits
    out_keys = np.empty(m, np.uint64)
    rows = np.full((m, width), -1, np.int32)
    timed = times.shape[0] == n and n > 0
    out_times = np.empty((m if timed else 0, 2), np.uint64)
    slot_mask = np.uint64(width - 1)
    p = -1
    for i in range(n):
        parent = keys[i] >> shift
        if p < 0 or parent != out_keys[p]:
            p += 1
            out_keys[p] = parent
            if timed:
                out_times[p, 0] = times[i, 0]
                out_times[p, 1] = times[i, 1]
        elif timed:
            a, b = times[i, 0], times[i, 1]
            if a < out_times[p, 0] or (a == out_times[p, 0] and b < out_times[p, 1]):
                out_times[p, 0] = a
                out_times[p, 1] = b
        rows[p, keys[i] & slot_mask] = ids[i]
    return out_keys, rows, out_times


@njit(cache=True, nogil=True)
def radix_order(keys, order):
    """``order`` (int64 (n,), indices into ``keys``) stably sorted by ``keys`` (uint64): a new
    int64 (n,) array; ties keep their order in ``order``. Least significant byte first, the
    eight histograms in one counting pass, a pass skipped where every key has the same byte:
    O(n) where numpy's stable sort of 64-bit keys (timsort) is O(n log n); a lexicographic
    order is two of these in a row."""
    n = order.shape[0]
    idx = order.copy()
    key = np.empty(n, np.uint64)
    for i in range(n):
        key[i] = keys[idx[i]]
    counts = np.zeros((8, 257), np.int64)
    for i in range(n):
        k = key[i]
        for p in range(8):
            counts[p, ((k >> np.uint64(8 * p)) & np.uint64(255)) + np.uint64(1)] += 1
    idx2 = np.empty(n, np.int64)
    key2 = np.empty(n, np.uint64)
    for p in range(8):
        shift = np.uint64(8 * p)
        if n == 0 or counts[p, ((key[0] >> shift) & np.uint64(255)) + np.uint64(1)] == n:
            continue  # one byte value for all: the pass would keep the order
        at = counts[p]
        for v in range(1, 257):
            at[v] += at[v - 1]
        for i in range(n):
            digit = (key[i] >> shift) & np.uint64(255)
            j = at[digit]
            at[digit] = j + 1
            idx2[j] = idx[i]
            key2[j] = key[i]
        idx, idx2 = idx2, idx
        key, key2 = key2, key
    return idx
