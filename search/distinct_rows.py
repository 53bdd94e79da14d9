"""Numbering the distinct rows of an array, exactly, in less memory than sorting the rows.

``np.unique`` over rows sorts copies of the rows themselves: at the largest level of a 65536³
scene (about 30 M canonical forms of 32 to 64 bytes) its copies and its sort buffer take several
GiB. Here the rows are hashed to 64 bits, the hashes are sorted, and every row is then compared
with the first row of its hash group: equal hashes are only a candidate, equal rows decide, so
the result is exact; a collision (two different rows with one hash, about n²/2⁶⁵ likely) falls
back to ``np.unique`` for that call. Classes are numbered by first occurrence, which does not
depend on the hash, nor on how the rows were gathered.
"""

from __future__ import annotations

import numpy as np

COMPARE_ROWS = 1 << 21  # rows compared with their group's first row at once


def _row_hashes(words: np.ndarray) -> np.ndarray:
    """A 64-bit hash of each row of uint64 (n, w) words (multiply-xorshift per word, then the
    splitmix64 finalizer)."""
    u = np.uint64
    h = np.full(words.shape[0], 0x9E3779B97F4A7C15, u)
    with np.errstate(over="ignore"):
        for j in range(words.shape[1]):
            h ^= words[:, j]
            h *= u(0xBF58476D1CE4E5B9)
            h ^= h >> u(31)
        h *= u(0x94D049BB133111EB)
        h ^= h >> u(29)
    return h


def _by_first_occurrence(leader: np.ndarray, group_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index of each class ascending, class of each row) from classes numbered any way:
    ``leader``: int (g,) first row of class c; ``group_of``: int (n,) class of each row."""
    rank = np.argsort(leader, kind="stable")
    new_id = np.empty(rank.shape[0], np.int32)
    new_id[rank] = np.arange(rank.shape[0], dtype=np.int32)
    return leader[rank].astype(np.int64), new_id[group_of]


def _exact(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    packed = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(packed, return_index=True, return_inverse=True)
    return _by_first_occurrence(first, inverse.ravel())


def distinct_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Classes of equal rows of a 2-D array (any dtype), numbered by first occurrence.

    Returns ``first``: int64 (m,) the first row of each class, ascending, and ``inverse``:
    int32 (n,) the class of each row, so that ``rows[first][inverse]`` equals ``rows``."""
    rows = np.ascontiguousarray(rows)
    n = rows.shape[0]
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int32)
    width = rows.dtype.itemsize * rows.shape[1]
    if width % 8:
        return _exact(rows)
    words = rows.view(np.uint64).reshape(n, width // 8)
    h = _row_hashes(words)
    order = np.argsort(h, kind="stable")  # equal hashes: ascending row
    h = h[order]
    start = np.empty(n, bool)
    start[0] = True
    np.not_equal(h[1:], h[:-1], out=start[1:])
    del h
    group_sorted = np.cumsum(start, dtype=np.int32) - 1
    leader = order[start]  # the first row of each hash group
    del start
    for a in range(0, n, COMPARE_ROWS):
        here = order[a : a + COMPARE_ROWS]
        if not np.array_equal(words[here], words[leader[group_sorted[a : a + COMPARE_ROWS]]]):
            return _exact(rows)  # a hash collision: decide by the rows themselves
    group_of = np.empty(n, np.int32)
    group_of[order] = group_sorted
    del order, group_sorted
    return _by_first_occurrence(leader, group_of)
