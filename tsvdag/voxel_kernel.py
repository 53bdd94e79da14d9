"""The per-voxel triangle tests of the voxelizer, compiled (numba; DESIGN §6).

:func:`emit_voxels` walks, for each triangle of one authors' voxelizer tile, the columns of its
bounding box along its dominant axis, keeps the columns that pass the 2D edge test in that
plane, and tests the few voxels of each column around the plane's depth (the float64 depth only
picks candidates; the float32 tests decide). Every test is the authors' float32 expression in
their operation order: numba compiles float32 arithmetic as float32 and, without ``fastmath``,
never contracts a multiply and an add into one rounding, so the decisions are theirs bit for
bit. Fused this way, no per-candidate temporary is written to memory: several times faster than
the same tests as numpy array expressions.

The triangle constants come packed per row of ``table`` (:func:`tsvdag.triangle_table.triangle_table`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tsvdag.triangle_table import D1, D2, EDGES, HAS_PLANE, NRM

MAX_DEPTHS = 6  # candidates per column: at most 5 (|spread| <= 1, margin <= 0.25), one spare
_MIX = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing of brick keys: the top bits pick a slot

_EPS = np.float32(1e-6)  # the authors' loop-bound epsilon


@njit(cache=True, nogil=True, inline="always")
def _other(axis):
    if axis == 0:
        return 1, 2
    if axis == 1:
        return 2, 0
    return 0, 1


@njit(cache=True, nogil=True, inline="always")
def box_first(lo, lower):
    """First voxel of the authors' box loop that passes their box test, clipped at ``lower``:
    their test keeps q with q + 1 >= lo, their loop starts at floor(lo - 1e-6) (float32)."""
    return max(math.ceil(lo) - 1, math.floor(lo - _EPS), lower)


@njit(cache=True, nogil=True, inline="always")
def box_last(hi, upper):
    """Last voxel as :func:`box_first`: q <= hi, and their loop ends before ceil(hi + 1e-6)."""
    return min(math.floor(hi), math.ceil(hi + _EPS) - 1, upper)


@njit(cache=True, nogil=True, inline="always")
def _passes(table, t, b, q1, q2):
    """One edge test: the edge's constants at ``table[t, b : b + 3]``."""
    return (q1 * table[t, b] + q2 * table[t, b + 1]) + table[t, b + 2] >= 0


@njit(cache=True, nogil=True, inline="always")
def _edges(table, t, axis, q1, q2):
    """Schwarz–Seidel edge tests in the plane orthogonal to ``axis`` at (q1, q2), float32."""
    if table[t, HAS_PLANE + axis] == 0:
        return True
    b = EDGES + 9 * axis
    return _passes(table, t, b, q1, q2) and _passes(table, t, b + 3, q1, q2) and _passes(table, t, b + 6, q1, q2)


@njit(cache=True, nogil=True)
def _row_span(table, t, axis, q2, lo, hi):
    """The columns q1 in [lo, hi] of row q2 that pass :func:`_edges` (empty: first > last).

    Each of the three edge tests is a float32 expression monotone in q1 (rounding is monotone,
    so ``q1 * a`` then ``+ c`` keep the order), so the columns passing it are a ray of q1 and
    those passing all three an interval: its ends are found by stepping the exact test from
    the real root, ``-(q2 * b + c) / a`` in float64, a step or two away. Bit for bit the
    columns :func:`_edges` keeps, without testing each column of the triangle's box."""
    if table[t, HAS_PLANE + axis] == 0:
        return lo, hi
    first, last = lo, hi
    for e in range(3):
        b = EDGES + 9 * axis + 3 * e
        a = table[t, b]
        if a == 0:  # the test does not depend on q1
            if not _passes(table, t, b, np.float32(first), q2):
                return lo, lo - 1
            continue
        root = -(np.float64(q2) * np.float64(table[t, b + 1]) + np.float64(table[t, b + 2])) / np.float64(a)
        if not math.isfinite(root):  # (NaN: no column passes, found by stepping)
            root = np.float64(first) if a > 0 else np.float64(last)
        root = min(max(root, np.float64(first - 1)), np.float64(last + 1))
        if a > 0:  # passes from some q1 on
            q = min(max(math.ceil(root), first), last + 1)
            while q > first and _passes(table, t, b, np.float32(q - 1), q2):
                q -= 1
            while q <= last and not _passes(table, t, b, np.float32(q), q2):
                q += 1
            first = q
        else:  # passes up to some q1
            q = max(min(math.floor(root), last), first - 1)
            while q < last and _passes(table, t, b, np.float32(q + 1), q2):
                q += 1
            while q >= first and not _passes(table, t, b, np.float32(q), q2):
                q -= 1
            last = q
        if first > last:
            return lo, lo - 1
    return first, last


@njit(cache=True, nogil=True, inline="always")
def _spread3(v):
    v = np.uint64(v) & np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


@njit(cache=True, nogil=True)
def emit_voxels(
    table, v, lo, hi, dominant, faces, tile, corner, lower, upper, size, conservative, start, keys, masks, major, minor
):
    """Voxels that the triangles set, from position ``start`` on, until the output is full.

    table: float32 (T, TABLE_WIDTH); v: float32 (T, 3, 3) vertices, lo, hi float32 (T, 3)
    their bounds, all in the tile's coordinates; dominant: int (T,); faces: int64 (T,) each
    triangle's index in the mesh; tile: the tile's place in the authors' loop; corner: int64 (3,)
    the tile's corner in the grid; lower, upper: int64 (3,) the inclusive part of the tile to
    keep; size: the tile's width (sets the candidate margin); start: int64 (2,) (triangle,
    column) to resume at. Writes up to len(keys) entries: brick key (Morton), mask of the voxels
    set in the brick, their first touch (major = tile << 40 | face, minor = z << 32 | y << 16 |
    x, tile coordinates), one entry per brick in the call (not sorted). Returns (entries
    written, triangle, column) where the next call resumes; the triangle is T when every
    triangle is done.

    A call writes each brick once: a hash table of the call's entries (2^k >= 2·capacity slots)
    finds the entry a voxel's brick already has, so the caller sorts distinct bricks only, not
    one entry per run of voxels (bunny 2048³: 0.9 M entries instead of 4.7 M).
    """
    capacity = keys.shape[0]
    bits = 1
    while (1 << bits) < 2 * capacity:
        bits += 1
    slots = np.full(1 << bits, -1, np.int64)
    slot_mask = np.uint64((1 << bits) - 1)
    shift = np.uint64(64 - bits)
    n_out = 0
    margin = 0.05 + 1e-5 * size
    tile_major = np.uint64(tile) << np.uint64(40)
    col0 = start[1]
    for t in range(start[0], table.shape[0]):
        axis = dominant[t]
        a1, a2 = _other(axis)
        u0 = box_first(lo[t, a1], lower[a1])
        u1 = box_last(hi[t, a1], upper[a1])
        w0 = box_first(lo[t, a2], lower[a2])
        w1 = box_last(hi[t, a2], upper[a2])
        d_first = box_first(lo[t, axis], lower[axis])
        d_last = box_last(hi[t, axis], upper[axis])
        nu = u1 - u0 + 1
        ncols = nu * (w1 - w0 + 1) if nu > 0 and w1 >= w0 else 0
        n0, n1, n2 = np.float64(table[t, NRM]), np.float64(table[t, NRM + 1]), np.float64(table[t, NRM + 2])
        n_ax = (n0, n1, n2)[axis]
        n_a1 = (n0, n1, n2)[a1]
        n_a2 = (n0, n1, n2)[a2]
        offset = (n0 * np.float64(v[t, 0, 0]) + n1 * np.float64(v[t, 0, 1])) + n2 * np.float64(v[t, 0, 2])
        spread = 0.5 * (abs(n_a1) + abs(n_a2)) / abs(n_ax) if conservative else 0.0
        major_t = tile_major | np.uint64(faces[t])
        # row by row, only the columns of the row that pass the 2D edge test (:func:`_row_span`);
        # ``start`` resumes at the column (u, w) = (u0 + col0 % nu, w0 + col0 // nu)
        if ncols > 0:
            ru, rw = u0 + col0 % nu, w0 + col0 // nu
            for cw in range(rw, w1 + 1):
                w_f = np.float32(cw)
                first_u, last_u = _row_span(table, t, axis, w_f, u0, u1)
                for cu in range(max(first_u, ru) if cw == rw else first_u, last_u + 1):
                    if n_out + MAX_DEPTHS > capacity:
                        return n_out, t, (cw - w0) * nu + (cu - u0)
                    depth = ((offset - n_a1 * (cu + 0.5)) - n_a2 * (cw + 0.5)) / n_ax
                    first = max(math.ceil(((depth - spread) - 1.0) - margin), d_first)
                    last = min(math.floor((depth + spread) + margin), d_last)
                    for d in range(first, last + 1):
                        if axis == 0:
                            x, y, z = d, cu, cw
                        elif axis == 1:
                            x, y, z = cw, d, cu
                        else:
                            x, y, z = cu, cw, d
                        px, py, pz = np.float32(x), np.float32(y), np.float32(z)
                        dot = (table[t, NRM] * px + table[t, NRM + 1] * py) + table[t, NRM + 2] * pz
                        if not (dot + table[t, D1]) * (dot + table[t, D2]) <= 0:
                            continue
                        pa = (px, py, pz)
                        b1, b2 = _other(a1)
                        if not _edges(table, t, a1, pa[b1], pa[b2]):
                            continue
                        b1, b2 = _other(a2)
                        if not _edges(table, t, a2, pa[b1], pa[b2]):
                            continue
                        gx, gy, gz = x + corner[0], y + corner[1], z + corner[2]
                        key = _spread3(gx >> 2) | (_spread3(gy >> 2) << np.uint64(1))
                        key |= _spread3(gz >> 2) << np.uint64(2)
                        # the voxel's bit in its brick: the Morton code of (x, y, z) & 3
                        bit = (gx & 1) | ((gy & 1) << 1) | ((gz & 1) << 2)
                        bit |= ((gx & 2) << 2) | ((gy & 2) << 3) | ((gz & 2) << 4)
                        mask = np.uint64(1) << np.uint64(bit)
                        time = (np.uint64(z) << np.uint64(32)) | (np.uint64(y) << np.uint64(16)) | np.uint64(x)
                        e = n_out - 1  # neighbours share a brick, so the last entry is the likeliest
                        if not (n_out and keys[e] == key):
                            s = (key * _MIX) >> shift
                            while slots[s] >= 0 and keys[slots[s]] != key:
                                s = (s + np.uint64(1)) & slot_mask
                            e = slots[s]
                            if e < 0:
                                slots[s] = n_out
                                keys[n_out], masks[n_out], major[n_out], minor[n_out] = key, mask, major_t, time
                                n_out += 1
                                continue
                        masks[e] |= mask
                        if major_t < major[e] or (major_t == major[e] and time < minor[e]):
                            major[e], minor[e] = major_t, time
        col0 = 0
    return n_out, table.shape[0], 0


@njit(cache=True, nogil=True)
def merge_bricks(order, keys, masks, major, minor, out_keys, out_masks, out_major, out_minor):
    """Merge brick entries visited in key order: each distinct key once, with the OR of its
    entries' masks and their earliest first touch (``major``, then ``minor``). Returns the number
    of distinct keys, written to the front of the ``out_*`` arrays.

    order: int64 (n,), a permutation that sorts ``keys``; keys, masks: uint64 (n,); major,
    minor: uint64 (n,), or both (0,) for no times (then ``out_major``/``out_minor`` too).
    One linear pass in place of numpy's gathers, ``reduceat`` and the two-word minimum.
    """
    n = order.shape[0]
    timed = major.shape[0] == n and n > 0
    out = 0
    for r in range(n):
        i = order[r]
        k = keys[i]
        if out and out_keys[out - 1] == k:
            out_masks[out - 1] |= masks[i]
            if timed and (
                major[i] < out_major[out - 1] or (major[i] == out_major[out - 1] and minor[i] < out_minor[out - 1])
            ):
                out_major[out - 1] = major[i]
                out_minor[out - 1] = minor[i]
            continue
        out_keys[out] = k
        out_masks[out] = masks[i]
        if timed:
            out_major[out] = major[i]
            out_minor[out] = minor[i]
        out += 1
    return out
