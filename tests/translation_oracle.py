"""Test oracle: destructive translations of 4³ leaves combined with the 48 cube transforms (§4.2, level 2).

This is the exact, exhaustive search for translation level 2 (DESIGN §4 steps 1–4), also the
oracle for the fast separable-hash search that levels 3 and 4 need. For a set of leaves it finds,
for every leaf B, the parent (A, perm, sym, t) with B = translate(S(P(A)), t) that minimises the
authors' key ``((pos(A)<<3 | perm)<<3 | sym)`` then ``<<3 | tz+4``, ``<<3 | ty+4``, ``<<3 | tx+4``
(pos = position after a stable sort by voxel count, descending). Translating a 4³ grid by t
moves voxel q to q + t and drops what leaves the cell; offsets per axis lie in [-3, 3].

Cost: 48 × 343 images per leaf, computed as bit gathers over the whole set at once per offset,
then one sort of the images that equal some leaf: O(n · 48 · 343 · 64) bit operations.
"""

from __future__ import annotations

import numpy as np

from tsvdag import morton
from tsvdag.dag import EMPTY
from tsvdag.transform_dag import build_transform_dag

RESOLUTION = 4
LEVEL = 2


def _offset_gathers() -> list[tuple[tuple[int, int, int], np.ndarray, np.ndarray]]:
    """For each offset t: (t, source bit of every target bit, whether it exists)."""
    off = morton.LEAF_OFFSETS
    bit_of = np.zeros((4, 4, 4), np.int64)
    bit_of[off[:, 0], off[:, 1], off[:, 2]] = np.arange(64)
    out = []
    for tx in range(-3, 4):
        for ty in range(-3, 4):
            for tz in range(-3, 4):
                q = off - np.array([tx, ty, tz])
                valid = np.all((q >= 0) & (q < RESOLUTION), axis=1)
                qc = np.clip(q, 0, 3)
                out.append(((tx, ty, tz), np.where(valid, bit_of[qc[:, 0], qc[:, 1], qc[:, 2]], 0), valid))
    return out


def translation_parents(leaves: np.ndarray, group) -> tuple[np.ndarray, np.ndarray]:
    """Parent of every leaf under cube transforms + translations.

    leaves: uint64 (n,) distinct 4³ masks, in original index order; group: the cube group
    (usually S+A). Returns (parent int64 (n,) index into ``leaves``, key int64 (n,) of the
    chosen candidate). A leaf is always a candidate for itself (identity, t = 0)."""
    n = leaves.shape[0]
    count = np.bitwise_count(leaves).astype(np.int64)
    order = np.lexsort((np.arange(n), -count))
    pos = np.empty(n, np.int64)
    pos[order] = np.arange(n)
    images = group.leaf_images(leaves).reshape(-1)  # (n·|G|,) = T(A)
    bits = np.unpackbits(images.astype("<u8").view(np.uint8).reshape(-1, 8), axis=1, bitorder="little").astype(bool)
    a = np.repeat(np.arange(n), group.order)
    ids = np.tile(group.ids.astype(np.int64), n)
    base = ((pos[a] << 3) | (ids >> 3)) << 3 | (ids & 7)
    weights = np.uint64(1) << np.arange(64, dtype=np.uint64)
    targets = np.sort(leaves)
    found_img, found_key, found_a = [], [], []
    for (tx, ty, tz), src, valid in _offset_gathers():
        value = ((bits[:, src] & valid).astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)
        hit = np.isin(value, targets)
        shift = LEVEL + 1
        key = (((base[hit] << shift) | (tz + RESOLUTION)) << shift | (ty + RESOLUTION)) << shift | (tx + RESOLUTION)
        found_img.append(value[hit])
        found_key.append(key)
        found_a.append(a[hit])
    img, key, src_a = (np.concatenate(x) for x in (found_img, found_key, found_a))
    o = np.lexsort((key, img))
    img, key, src_a = img[o], key[o], src_a[o]
    first = np.r_[True, img[1:] != img[:-1]]
    where = np.searchsorted(img[first], leaves)
    return src_a[first][where], key[first][where]


def level2_translation_count(svdag, group) -> int:
    """Items at level 2 of the S+A+T2 DAG of an SVDAG read in file order (DESIGN §4): the leaves
    referenced by the kept S+A level-3 nodes (each class's lowest-index member), reduced to the
    distinct parents chosen by :func:`translation_parents`."""
    kept = build_transform_dag(svdag, group).source_index[1]
    rows = svdag.nodes[0][kept]
    items = np.unique(rows[rows != EMPTY])
    parents, _ = translation_parents(svdag.leaves[items], group)
    return int(np.unique(parents).shape[0])
