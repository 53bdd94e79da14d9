"""search.distinct_rows: exact classes of equal rows, numbered by first occurrence."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from search import distinct_rows as dr
from search import level_kernels


def _oracle(rows: np.ndarray) -> tuple[list[int], list[int]]:
    seen: dict[bytes, int] = {}
    first, inverse = [], []
    for i, r in enumerate(rows):
        key = r.tobytes()
        if key not in seen:
            seen[key] = len(first)
            first.append(i)
        inverse.append(seen[key])
    return first, inverse


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from([(np.uint32, 8), (np.int64, 8), (np.uint64, 1), (np.int32, 16), (np.uint8, 3)]),
    st.integers(0, 300),
    st.integers(1, 4),
    st.integers(0, 2**32 - 1),
)
def test_classes_equal_a_first_occurrence_oracle(kind, n, values, seed):
    dtype, width = kind
    rows = np.random.default_rng(seed).integers(0, values, (n, width)).astype(dtype)
    first, inverse = dr.distinct_rows(rows)
    assert first.dtype == np.int64 and inverse.dtype == np.int32
    assert (first.tolist(), inverse.tolist()) == _oracle(rows)


def test_a_hash_collision_is_decided_by_the_rows_themselves(monkeypatch):
    """Every row hashed alike (the kernel's Python source run with a constant hash): equal
    hashes are candidates only, the rows decide."""
    rows = np.random.default_rng(1).integers(0, 3, (500, 8)).astype(np.uint32)
    monkeypatch.setattr(level_kernels, "_row_hash", lambda words, r: np.uint64(0))
    first, inverse = level_kernels.distinct_rows.py_func(rows.view(np.uint64).reshape(500, 4))
    assert (first.tolist(), inverse.tolist()) == _oracle(rows)
    np.testing.assert_array_equal(rows[first][inverse], rows)


def test_sorted_distinct_is_np_unique():
    rng = np.random.default_rng(2)
    for n, high in ((0, 1), (1, 3), (1000, 7), (5000, 1 << 40)):
        values = rng.integers(0, high, n)
        np.testing.assert_array_equal(dr.sorted_distinct(values), np.unique(values))
