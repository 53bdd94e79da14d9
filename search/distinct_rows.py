"""Numbering the distinct rows of an array, exactly, in one pass and little memory.

``np.unique`` over rows sorts copies of the rows themselves: at the largest level of a 65536³
scene (about 30 M canonical forms of 32 to 64 bytes) its copies and its sort buffer take several
GiB, and even a sort of 64-bit row hashes is most of a level's build at 2048³. Here the rows go
through a hash table of their classes' first rows (:func:`search.level_kernels.distinct_rows`,
compiled): each row is compared with the first row of every class its hash meets, so the
result is exact whatever the hash does, and classes are numbered by first occurrence, which
does not depend on the hash, nor on how the rows were gathered.
"""

from __future__ import annotations

import numpy as np

from search.compiled import kernel


def distinct_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Classes of equal rows of a 2-D array (any dtype), numbered by first occurrence.

    Returns ``first``: int64 (m,) the first row of each class, ascending, and ``inverse``:
    int32 (n,) the class of each row, so that ``rows[first][inverse]`` equals ``rows``.
    Memory: the table's 8 bytes per slot, 4/3 to 8/3 slots per row, beside the outputs."""
    rows = np.ascontiguousarray(rows)
    n = rows.shape[0]
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int32)
    width = rows.dtype.itemsize * rows.shape[1]
    if width % 8:  # whole 64-bit words per row: zero padding compares as the bytes do
        padded = np.zeros((n, -(-width // 8) * 8), np.uint8)
        padded[:, :width] = rows.view(np.uint8).reshape(n, width)
        rows, width = padded, padded.shape[1]
    return kernel("distinct_rows")(rows.view(np.uint64).reshape(n, width // 8))


def sorted_distinct(values: np.ndarray) -> np.ndarray:
    """The distinct values of a 1-D array, ascending: ``np.unique(values)``, which on numpy 2.3+
    imports ``numpy.ma`` on its first call (35 ms of a cold build)."""
    v = np.sort(np.ravel(values))
    return v[np.r_[True, v[1:] != v[:-1]]] if v.shape[0] else v
