"""Permutations of n slots as int arrays, and their Lehmer-code ranks (DESIGN §2).

A permutation π of ``range(n)`` is a row ``(π[0], ..., π[n-1])``; applied to a node it moves the
child in slot i to slot π[i]. Composition ``a∘b`` applies b first: ``(a∘b)[i] = a[b[i]]``.

The Lehmer rank is the position of π among all n! permutations in lexicographic order of the
row: ``rank = Σ_i c_i·(n-1-i)!`` with ``c_i = #{j > i : π[j] < π[i]}``. Identity = 0, the
reversed row = n! - 1. Example (n = 3): 012→0, 021→1, 102→2, 120→3, 201→4, 210→5.
"""

from __future__ import annotations

import math

import numpy as np

from groups._errors import GroupError

MAX_N = 20  # 20! < 2^63: ranks fit int64


def factorial(n: int) -> int:
    return math.factorial(n)


def lehmer_rank(perms: np.ndarray) -> np.ndarray:
    """Lehmer ranks of permutations: int (..., n) -> int64 (...).

    Rows must be permutations of ``range(n)`` (not checked; see :func:`is_permutation`).
    """
    p = np.asarray(perms)
    n = p.shape[-1]
    if n > MAX_N:
        raise GroupError(f"permutations of {n} slots are too long to rank (at most {MAX_N})")
    rank = np.zeros(p.shape[:-1], dtype=np.int64)
    for i in range(n - 1):  # Horner: rank = (..(c_0·(n-1) + c_1)·(n-2) + ...) + c_{n-2}
        c = np.count_nonzero(p[..., i + 1 :] < p[..., i : i + 1], axis=-1)
        rank = rank * (n - i) + c
    return rank


def lehmer_unrank(ranks: np.ndarray, n: int) -> np.ndarray:
    """Permutations of the given Lehmer ranks: int (...) in [0, n!) -> int8 (..., n)."""
    if not 0 <= n <= MAX_N:
        raise GroupError(f"permutations of {n} slots are not supported (0..{MAX_N})")
    r = np.asarray(ranks, dtype=np.int64)
    if r.size and (r.min() < 0 or r.max() >= factorial(n)):
        bad = int(r.ravel()[np.flatnonzero((r.ravel() < 0) | (r.ravel() >= factorial(n)))[0]])
        raise GroupError(f"Lehmer rank {bad} is out of range for {n} slots: it must lie in [0, {factorial(n)})")
    available = np.ones(r.shape + (n,), dtype=bool)
    out = np.empty(r.shape + (n,), dtype=np.int8)
    for i in range(n):
        digit = (r // factorial(n - 1 - i)) % (n - i)  # c_i: pick the digit-th smallest unused value
        pick = np.argmax(np.cumsum(available, axis=-1) > digit[..., None], axis=-1)
        out[..., i] = pick
        np.put_along_axis(available, pick[..., None], False, axis=-1)
    return out


def is_permutation(perms: np.ndarray) -> np.ndarray:
    """Whether each row of an int (..., n) array is a permutation of ``range(n)``: bool (...)."""
    p = np.asarray(perms)
    n = p.shape[-1]
    return np.all(np.sort(p, axis=-1) == np.arange(n), axis=-1)


def compose_perms(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows of a∘b (b first) for broadcastable int (..., n) arrays."""
    a, b = np.broadcast_arrays(np.asarray(a), np.asarray(b))
    return np.take_along_axis(a, b.astype(np.intp), axis=-1)


def invert_perms(perms: np.ndarray) -> np.ndarray:
    """Inverse rows, same dtype: ``inv[π[i]] = i``."""
    p = np.asarray(perms)
    return np.argsort(p, axis=-1).astype(p.dtype)


def format_perm(perm) -> str:
    """A permutation as the CLI writes it: ``2,0,1,3,4,5,6,7``."""
    return ",".join(str(int(v)) for v in perm)
