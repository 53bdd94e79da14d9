"""Compiled kernels of a level's canonicalisation (§3.3–§3.4): distinct rows, smallest images.

Both run once per item of every level of every build, so they sit on the cold command's path;
numpy needed several passes and a sort of the whole level for each (bunny 2048³ S+A: 0.7 s of
its 1.3 s build in :func:`smallest_images`' numpy form, 0.4 s in sorting rows to number them).

- :func:`distinct_rows`: classes of equal rows numbered by first occurrence, through an
  open-addressing hash table of the classes' first rows: one pass, rows compared exactly, so
  the result does not depend on the hash (a collision costs a comparison, never a wrong class).
- :func:`smallest_images`: the lexicographically smallest of an item's |G| images, comparing
  image positions one by one and keeping only the elements that still reach the minimum
  (:func:`search.canonical.canonicalise_nodes` explains the search and its keys).

This module is numba source only; its callers take the kernels from :mod:`search.compiled`
(compiled ahead of time at install, or numba's JIT of this module).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_EMPTY = -1


@njit(cache=True, nogil=True, inline="always")
def _row_hash(words, r):
    """64-bit hash of row r of uint64 (n, w) words (multiply-xorshift per word, splitmix64's end)."""
    h = np.uint64(0x9E3779B97F4A7C15)
    for j in range(words.shape[1]):
        h ^= words[r, j]
        h *= np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(31)
    h *= np.uint64(0x94D049BB133111EB)
    return h ^ (h >> np.uint64(29))


@njit(cache=True, nogil=True, inline="always")
def _same_row(words, a, b):
    for j in range(words.shape[1]):
        if words[a, j] != words[b, j]:
            return False
    return True


@njit(cache=True, nogil=True)
def distinct_rows(words):
    """Classes of equal rows of uint64 (n, w) ``words``, numbered by first occurrence:
    (first: int64 (m,) the first row of each class, ascending; inverse: int32 (n,) the class
    of each row). The table holds 2^k >= 4n/3 slots of (class, 32 hash bits)."""
    n = words.shape[0]
    size = 1
    while size * 3 < n * 4 + 3:
        size *= 2
    mask = np.uint64(size - 1)
    slot_class = np.full(size, _EMPTY, np.int32)
    slot_tag = np.zeros(size, np.uint32)
    first = np.empty(n, np.int64)
    inverse = np.empty(n, np.int32)
    m = 0
    for r in range(n):
        h = _row_hash(words, r)
        tag = np.uint32(h >> np.uint64(32))
        s = h & mask
        while True:
            c = slot_class[s]
            if c == _EMPTY:
                slot_class[s] = m
                slot_tag[s] = tag
                first[m] = r
                inverse[r] = m
                m += 1
                break
            if slot_tag[s] == tag and _same_row(words, r, first[c]):
                inverse[r] = c
                break
            s = (s + np.uint64(1)) & mask
    return first[:m].copy(), inverse


@njit(cache=True, nogil=True)
def smallest_images(
    occupancy, positions, depth, start, members, inv_perm, table, inverse, values, base, steps, offset, extra,
    best, g_star, stab,
):  # fmt: skip
    """The smallest image of each item under the group, in place.

    An image position holding source slot i of item k under element g has the key
    ``values[base[k·S + i] + steps[g·W + offset[k·S + i]]] | extra[k·S + i]`` (S slots, W =
    len(steps) / |G|; 0 for an empty slot, else positive): for nodes ``values`` are the coset
    representatives (by the child's stabilizer row ``base``, the element's composition with the
    child's transform ``offset``) and ``extra`` the child's item bits; for leaves ``values`` are
    the mapped bytes (``base`` the byte, ``steps[g]`` = 256·g).

    occupancy: uint8 (n,), bit i = slot i non-empty; positions: int64 (S,), the image
    positions in comparison order; depth int64 (2^S,), start int64 (2^S + 1,), members int64:
    what the occupancy alone settles (:func:`search.canonical._empty_prefixes`); inv_perm: int64
    (|G|·S,), [g·S + j] = g⁻¹(j); table: int32 (|G|·|G|,) composition, [a·|G| + b] = a∘b;
    inverse: int32 (|G|,). Writes ``best`` (n, S) the smallest image's keys by position,
    ``g_star`` int32 (n,) the first element reaching it, and ``stab`` uint8 (n, ⌈|G|/8⌉) its
    stabilizer as np.packbits bits: the elements a reaching the minimum give a∘g*⁻¹.
    """
    n = occupancy.shape[0]
    slots = positions.shape[0]
    order = inverse.shape[0]
    width = steps.shape[0] // order
    live = np.empty(order, np.int64)
    keys = np.empty(order, np.int64)
    for k in range(n):
        occ = occupancy[k]
        count = 0
        for a in range(start[occ], start[occ + 1]):
            live[count] = members[a]
            count += 1
        for step in range(depth[occ], slots):
            pos = positions[step]
            smallest = np.int64(-1)
            for a in range(count):
                g = live[a]
                i = k * slots + inv_perm[g * slots + pos]
                key = values[base[i] + steps[g * width + offset[i]]] | extra[i]
                keys[a] = key
                if smallest < 0 or key < smallest:
                    smallest = key
            best[k, pos] = smallest
            kept = 0
            for a in range(count):
                if keys[a] == smallest:
                    live[kept] = live[a]
                    kept += 1
            count = kept
        g0 = live[0]
        g_star[k] = g0
        undo = inverse[g0]
        for a in range(count):
            h = table[live[a] * order + undo]
            stab[k, h >> 3] |= np.uint8(128 >> (h & 7))
