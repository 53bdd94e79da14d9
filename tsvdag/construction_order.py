"""The order in which the authors' construction outputs the items of each level (DESIGN §4, §5).

Their hierarchical search clusters the items of a level by a hash of the sorted child pointers
(the canonical 2³ bytes for leaves, the children's handles in this order for nodes,
0xFFFFFFFF for empty children) and numbers the kept items in (hash, input index) order. Two
stages start from that order, so it sits below both: the translation search keeps its S+A
level N+1 in it (:mod:`tsvdag.translation_dag`), and the encoder sorts each level by reference
count starting from it, so that ties fall as in the authors' tools (:mod:`tsvdag.encoding`).
It works from the structure's arrays alone (:func:`level_orders`); the encoder's
:func:`tsvdag.encoding.construction_order` applies it to the pointers it encodes.
"""

from __future__ import annotations

import numpy as np

from search.bytes import byte_table
from tsvdag.dag import lexicographic_order
from tsvdag.kernels import kernel


def canonical_leaf_bytes(group, leaves: np.ndarray) -> np.ndarray:
    """Canonical 2³ byte (smallest image under ``group``) of each octant of each leaf: uint64
    (n, 8), byte k = octant k (DESIGN §2); the bytes themselves for ``group`` None."""
    octants = np.asarray(leaves, np.uint64).astype("<u8").view(np.uint8).reshape(-1, 8)
    if group is None:
        return octants.astype(np.uint64)
    return byte_table(group).canonical.astype(np.uint64)[octants.astype(np.intp)]


SEED_ROWS = 1 << 20  # items hashed at once (their pointers as int64: 64 bytes each)


def _seeds(rows: np.ndarray, handle: np.ndarray | None) -> np.ndarray:
    """The boost-style hash of each item's sorted child pointers, uint64 (n,) (std::hash of an
    integer is the integer): ``rows`` are the leaves' canonical bytes (``handle`` None) or
    int32 child items numbered by ``handle`` (EMPTY as the authors' 0xFFFFFFFF)."""
    seeds = np.empty(rows.shape[0], np.uint64)
    mapped = handle is not None
    handle = np.zeros(0, np.int64) if handle is None else np.ascontiguousarray(handle, np.int64)
    hash_rows = kernel("sorted_row_seeds")
    for a in range(0, rows.shape[0], SEED_ROWS):
        seeds[a : a + SEED_ROWS] = hash_rows(np.ascontiguousarray(rows[a : a + SEED_ROWS], np.int64), handle, mapped)
    return seeds


def level_orders(
    leaf_bytes: np.ndarray,
    child_item: tuple[np.ndarray, ...] | list[np.ndarray],
    source_index: tuple[np.ndarray, ...] | list[np.ndarray] | None = None,
    translation_level: int = 0,
) -> list[np.ndarray]:
    """Per level 2..N, the item indices in construction order: int64 (n_L,) each.

    Args:
        leaf_bytes: uint64 (n_2, 8), the canonical 2³ byte of each octant of each leaf
            (:func:`canonical_leaf_bytes`).
        child_item: per level 3..N, int32 (n_L, 8) child item indices (EMPTY = -1).
        source_index: per level 2..N, the input (SVDAG) index of each item, the tie-break
            within a hash; None: the item index itself.
        translation_level: with translations (DESIGN §4) the levels 2..N come out of the
            translation search in ascending input index, which is the stored order; the hash
            clusters start again at level N+1. 0: no translations.
    """
    levels = [leaf_bytes] + list(child_item)
    orders = []
    handle = None
    for li, rows in enumerate(levels):
        if li <= translation_level - 1:
            order = np.arange(rows.shape[0])
        else:
            seeds = _seeds(rows, None if li == 0 else handle)
            # (hash, input index) order; without source_index the index is the position
            order = lexicographic_order(seeds) if source_index is None else lexicographic_order(source_index[li], seeds)
        handle = np.empty(order.shape[0], np.int64)
        handle[order] = np.arange(order.shape[0])
        orders.append(order)
    return orders
