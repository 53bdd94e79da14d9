"""The permutation of libstdc++'s ``std::sort`` by descending key, ties where the authors' tools
put them (the kernel and why: :mod:`tsvdag._stdsort`)."""

from __future__ import annotations

import numpy as np

from tsvdag.kernels import kernel


def std_sort_desc(keys: np.ndarray) -> np.ndarray:
    """The permutation ``std::sort(iota(n), [&](a, b) { return keys[a] > keys[b]; })`` gives.

    keys: int (n,). Returns int64 (n,) indices."""
    k = np.ascontiguousarray(keys, np.int64)
    a = np.arange(k.shape[0], dtype=np.int64)
    n = a.shape[0]
    if n > 1:
        kernel("std_sort")(a, k, 2 * (n.bit_length() - 1))
    return a
