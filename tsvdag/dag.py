"""Sparse voxel DAGs: the level-by-level pointer structure shared by every method (DESIGN §2).

An :class:`SVDAG` stores, bottom-up, the 4³ leaves (level 2, one ``uint64`` each) and, for
each level L = 3..N, the inner nodes as rows of 8 child indices into level L-1, in octant order
``x | y<<1 | z<<2``. :data:`EMPTY` marks an empty child. The root is the single item of level
N = log2(resolution). Node order matters to the encoded bytes (ties of the reference-count order, the member that
stands for a class): a DAG read from an ``.svo`` file keeps the file's order; one built by
:func:`build_svdag` numbers each level's items by **first touch** when the voxelizer's times are
given (the authors' order: an item's time is the earliest (voxelizer tile, triangle, z, y, x) of
the voxels inside it, a class's the earliest of its occurrences; :mod:`tsvdag.voxelize`), else in
the sorted order of ``np.unique``.

The SVDAG of Kämpe et al. (2013) merges identical subtrees; it is built bottom-up: unique the
leaves, point each level-3 node at the ids of its leaves, unique those rows, and so on.
"""

from __future__ import annotations

import collections
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from search.distinct_rows import distinct_rows, sorted_distinct
from tsvdag.bricks import Bricks, check_resolution, root_level
from tsvdag.errors import TsvdagInputError
from tsvdag.kernels import kernel

EMPTY = -1  # child index of an empty octant


@dataclass(frozen=True)
class SVDAG:
    """A sparse voxel DAG (or, without sharing, an SVO).

    Attributes:
        resolution: grid size R = 2^N.
        leaves: uint64 (n_2,), the level-2 leaf masks (DESIGN §2 bit order).
        nodes: tuple of int32 (n_L, 8) arrays for L = 3..N; entry [i, k] is the index of child
            octant k of node i in level L-1 (``leaves`` for L = 3), or EMPTY.
    The root is item 0 of the top level, which holds exactly one item.
    """

    resolution: int
    leaves: np.ndarray
    nodes: tuple[np.ndarray, ...]
    dims: ClassVar[int] = 3  # 2 for the quadtree structures (tsvdag.quadtree)

    @property
    def root_level(self) -> int:
        return root_level(self.resolution)

    def level_counts(self) -> list[int]:
        """Items per level, index 0 = level 2 (leaves), last = root level."""
        return [int(self.leaves.shape[0])] + [int(n.shape[0]) for n in self.nodes]

    @property
    def num_children(self) -> int:
        """Number of non-empty child pointers over all inner nodes."""
        return int(sum(np.count_nonzero(n != EMPTY) for n in self.nodes))


def unique_rows(rows: np.ndarray, any_order: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Unique rows of an int32 (n, 8) array and the inverse map (int32 (n,)), in sorted order,
    or with ``any_order`` (a caller that numbers them again, by first touch) in first-occurrence
    order, found in about a third of the memory (:mod:`search.distinct_rows`)."""
    rows = np.ascontiguousarray(rows, dtype=np.int32)
    if any_order:
        first, inverse = distinct_rows(rows)
        return rows[first], inverse
    packed = rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel()
    uniq, inverse = np.unique(packed, return_inverse=True)
    return uniq.view(np.int32).reshape(-1, rows.shape[1]), inverse.astype(np.int32).ravel()


def group_children(
    keys: np.ndarray, ids: np.ndarray, slot_bits: int = 3, times: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Gather sorted child items into parent rows (:func:`tsvdag.build_kernels.parent_rows`).

    Args:
        keys: uint64 (n,), strictly increasing Morton keys of the children at level L.
        ids: int32 (n,), the item index of each child.
        slot_bits: key bits per level, 3 for octants (8 children), 2 for quadrants (4, in 2D).
        times: uint64 (n, 2), the children's first touches (lexicographic), or None.
    Returns:
        parent_keys: uint64 (m,), increasing keys of the parents (key >> slot_bits).
        rows: int32 (m, 2^slot_bits), child ids in slot order, EMPTY where absent.
        parent_times: uint64 (m, 2), the earliest child's time (a node is touched with its
        first voxel), or None.
    """
    t = np.zeros((0, 2), np.uint64) if times is None else np.ascontiguousarray(times, np.uint64)
    parent, rows, parent_times = kernel("parent_rows")(
        np.ascontiguousarray(keys, np.uint64), np.ascontiguousarray(ids, np.int32), t, slot_bits
    )
    return parent, rows, None if times is None else parent_times


def level_bar(enabled: bool, total: float, desc: str, unit: str = "level", **options):
    """A tqdm bar on stderr for a stage that runs level by level (build, encode, decode): one
    update per level, so its cost is nothing beside the level's work. Hidden unless
    ``enabled`` and stderr is a terminal; it clears itself when the stage ends (as the
    voxelizer's bar, :mod:`tsvdag.voxelize`). Use it as a context manager; ``options`` go to
    tqdm (``unit_scale``)."""
    if not (enabled and sys.stderr.isatty()):  # what tqdm's disable=None decides, without its import
        return NoBar()
    from tqdm import tqdm  # ~50 ms to import, paid only where a bar is shown

    return tqdm(total=total, desc=desc, unit=unit, leave=False, **options)


class NoBar:
    """A progress bar that shows nothing: what :func:`level_bar` gives where no bar would be
    seen (``--quiet``, or stderr not a terminal), so that quiet runs never import tqdm."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None

    def update(self, n: float = 1) -> None:
        return None

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        return None

    def close(self) -> None:
        return None


def build_svdag(bricks: Bricks, progress: bool = False, times: np.ndarray | None = None) -> SVDAG:
    """SVDAG of a voxel set by bottom-up merging of identical subtrees.

    Cost: one sort per level over the SVO items of that level (n log n), memory O(bricks).
    An empty grid gives an empty root (a zero leaf at resolution 4, a node of EMPTY children
    above) so that every DAG has a root. ``progress``: a bar over the levels on stderr.
    ``times``: uint64 (n, 2), each brick's first-touch time (major, minor), compared
    lexicographically; items are then numbered by first touch (module docstring).
    """
    return build_levels(bricks, progress, times)[0]


def build_levels(
    bricks: Bricks, progress: bool = False, times: np.ndarray | None = None
) -> tuple[SVDAG, list[np.ndarray] | None]:
    """:func:`build_svdag`, and with ``times`` also each level's class times: uint64 (n_L, 2)
    per level 2..N, the first touch of each item (None without ``times``)."""
    if not isinstance(bricks, Bricks):
        raise TsvdagInputError(
            f"build_svdag: bricks must be a tsvdag.Bricks (Bricks.from_voxels, Bricks.from_dense), "
            f"got {type(bricks).__name__}"
        )
    resolution = check_resolution(bricks.resolution)
    top = root_level(resolution)
    if len(bricks) == 0:
        nodes = tuple(np.zeros((0, 8), np.int32) for _ in range(3, top))
        none = None if times is None else [np.zeros((0, 2), np.uint64)] * (top - 2) + [np.zeros((1, 2), np.uint64)]
        if top == 2:
            return SVDAG(resolution, np.zeros(1, np.uint64), ()), none
        return SVDAG(resolution, np.zeros(0, np.uint64), nodes + (np.full((1, 8), EMPTY, np.int32),)), none
    with level_bar(progress, top - 1, "build svdag") as bar:
        class_times = None
        if times is None:
            leaves, ids = np.unique(bricks.masks, return_inverse=True)
            ids = ids.astype(np.int32).ravel()
        else:  # numbered again by first touch: any numbering of the classes will do
            first, ids = distinct_rows(bricks.masks[:, None])
            leaves = bricks.masks[first]
            order, cls = by_first_touch(ids, times, leaves.shape[0])
            leaves, ids, class_times = leaves[order], renumber(ids, order), [cls]
        bar.update()
        levels, node_times = build_above(bricks.keys, ids, times, top - 2, bar)
    return SVDAG(resolution, leaves, tuple(levels)), None if times is None else class_times + node_times


def build_above(keys: np.ndarray, ids: np.ndarray, times: np.ndarray | None, count: int, bar=None):
    """``count`` node levels above items at sorted Morton ``keys`` (uint64 (n,)) with class ids
    ``ids`` (int32 (n,)) and, optionally, occurrence ``times`` (uint64 (n, 2)): returns the
    levels' rows (int32 (n_L, 8), numbered by first touch with ``times``, else in np.unique
    order) and, with ``times``, each level's class times (else None)."""
    levels, class_times = [], []
    for _ in range(count):
        keys, rows, times = group_children(keys, ids, times=times)
        uniq, ids = unique_rows(rows, any_order=times is not None)
        if times is not None:
            order, cls = by_first_touch(ids, times, uniq.shape[0])
            uniq, ids = uniq[order], renumber(ids, order)
            class_times.append(cls)
        levels.append(uniq)
        if bar is not None:
            bar.update()
    return levels, None if times is None else class_times


def class_min(classes: np.ndarray, times: np.ndarray, n: int) -> np.ndarray:
    """The earliest time (uint64 (n, 2), lexicographic) of each class 0..n-1 of int32 (k,)
    ``classes`` (every class occurs), in one pass (:func:`tsvdag.build_kernels.class_min`)."""
    return kernel("class_min")(np.ascontiguousarray(classes, np.int32), np.ascontiguousarray(times, np.uint64), n)


def by_first_touch(ids: np.ndarray, times: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Classes ``ids`` (n classes) ordered by their earliest occurrence: (old class of each new
    position int64 (n,), the class times in the new order uint64 (n, 2))."""
    cls = class_min(ids, times, n)
    order = lexicographic_order(cls[:, 1], cls[:, 0])
    return order, cls[order]


def lexicographic_order(*keys: np.ndarray) -> np.ndarray:
    """``np.lexsort(keys)`` for non-negative integer keys (the last one primary), int64 (n,):
    one stable radix sort per key (:func:`tsvdag.build_kernels.radix_order`)."""
    order = np.arange(keys[0].shape[0], dtype=np.int64)
    for k in keys:
        order = kernel("radix_order")(np.ascontiguousarray(k, np.uint64), order)
    return order


def renumber(ids: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Ids of the classes in the new order (``order[new] = old``), int32."""
    rank = np.empty(order.shape[0], np.int32)
    rank[order] = np.arange(order.shape[0], dtype=np.int32)
    return rank[ids]


def walk_nodes(nodes: tuple[np.ndarray, ...]) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Every node instance of a plain DAG level by level, top-down from the root: per level
    (Morton key uint64 (k,), item int64 (k,)), in key order (children in slot order under
    parents in key order). ``nodes``: the node levels, int32 (n_L, 2^d) child rows, root level
    last; the slot count (8 octants, 4 quadrants in 2D) sets the key bits per level."""
    keys = np.zeros(1, np.uint64)
    items = np.zeros(1, np.int64)
    yield keys, items
    for rows in reversed(nodes):
        children = rows[items]
        parent, slot = np.nonzero(children != EMPTY)
        keys = (keys[parent] << np.uint64((rows.shape[1] - 1).bit_length())) | slot.astype(np.uint64)
        items = children[parent, slot].astype(np.int64)
        yield keys, items


def is_reduced(dag: SVDAG) -> bool:
    """Whether ``dag`` is already the SVDAG of its voxels, up to the numbering of its items: no
    empty leaf or node, no two equal items on a level, every item below the root referenced.
    (Bottom up, distinct rows of distinct children are distinct subtrees.) An ``.svo`` file of
    the authors' tools is; then its counts are the SVDAG's without building it again."""
    leaves = dag.leaves
    if leaves.shape[0] == 0 or not np.all(leaves) or sorted_distinct(leaves).shape[0] != leaves.shape[0]:
        return False
    below = leaves.shape[0]
    for rows in dag.nodes:
        present = rows != EMPTY
        if rows.shape[0] == 0 or not present.any(axis=1).all():
            return False
        if distinct_rows(np.ascontiguousarray(rows, np.int32))[0].shape[0] != rows.shape[0]:
            return False
        referenced = np.zeros(below, bool)
        referenced[rows[present]] = True
        if not referenced.all():
            return False
        below = rows.shape[0]
    return below == 1


def tree_counts(dag: SVDAG) -> tuple[int, list[int]]:
    """(voxels, SVO items per level 2 .. root) of the tree a DAG without empty items encodes:
    each item counted once per path from the root (its multiplicity), without expanding it."""
    require_3d(dag, "count")
    mult = np.ones(1, np.int64)
    counts = [1]
    for li in range(len(dag.nodes) - 1, -1, -1):
        rows = dag.nodes[li]
        below = dag.nodes[li - 1].shape[0] if li else dag.leaves.shape[0]
        parent, slot = np.nonzero(rows != EMPTY)
        child = np.zeros(below, np.int64)
        np.add.at(child, rows[parent, slot], mult[parent])
        mult = child
        counts.append(int(mult.sum()))
    voxels = int(np.dot(mult, np.bitwise_count(dag.leaves).astype(np.int64))) if dag.leaves.shape[0] else 0
    return voxels, counts[::-1]


def require_3d(structure, action: str) -> None:
    """TsvdagInputError when a 2D (quadtree) structure reaches code that is 3D only."""
    if getattr(structure, "dims", 3) != 3:
        raise TsvdagInputError(
            f"cannot {action} a 2D (quadtree) {type(structure).__name__}: this is 3D only "
            "(2D structures are built and decoded by tsvdag.quadtree)"
        )


def expand(dag: SVDAG) -> Bricks:
    """Decode a DAG back to its voxel set (top-down expansion into SVO bricks).

    Memory is O(SVO items of the widest level); brick keys come out sorted because children
    are enumerated in octant order under parents that are themselves in key order.
    """
    require_3d(dag, "expand")
    keys, items = collections.deque(walk_nodes(dag.nodes), maxlen=1)[0]
    masks = dag.leaves[items] if dag.leaves.shape[0] else np.zeros(0, np.uint64)
    keep = masks != 0
    return Bricks(dag.resolution, keys[keep], masks[keep])
