"""Transform-aware DAGs: subtrees merged when equal under a group of octant permutations (§3).

A :class:`TransformDAG` stores per level the canonical items only. Every child pointer is a
pair (item, transform): the child subtree equals ``transform(item)``, with ``transform`` the
index of an element of the group (``group.perms[transform]`` maps slot i to slot π[i], applied
recursively at every level and inside the 2³ bytes of the leaves, DESIGN §2). The root is the
single item of the top level seen through ``root_transform``.

Construction (:func:`build_transform_dag`) is bottom-up over the levels of the plain SVDAG:
canonicalise the leaves, rewrite each level-3 node's children as canonical pointers,
canonicalise those nodes, and so on (:mod:`search.canonical`). Each class is stored as its
first member in input order (for an ``.svo`` file: file order), unchanged, as the authors'
tools do; the other members point to it with a transform.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from groups import check_supported
from search import canonical, symmetric
from search.stabilizers import Stabilizers
from search.transform_ops import transform_leaves
from tsvdag.bricks import Bricks
from tsvdag.dag import EMPTY, SVDAG, build_svdag, level_bar
from tsvdag.errors import TsvdagInputError


@dataclass(frozen=True)
class TransformDAG:
    """A DAG whose pointers carry group transforms.

    Attributes:
        resolution: grid size R = 2^N.
        group: the :class:`groups.PermutationGroup` the transforms index into.
        leaves: uint64 (n_2,) canonical leaf masks.
        child_item: tuple over levels 3..N of int32 (n_L, 8) child item indices (EMPTY = -1).
        child_transform: tuple over levels 3..N of (n_L, 8) group element indices, of
            :func:`transform_dtype` (uint8 up to order 256); int32 where built otherwise.
        root_transform: element index of the root pointer.
        stabilizers: tuple over levels 2..N of :class:`Stabilizers`, the invariance of each item
            under ``group``; None where it is not tracked (the decoding intermediate of
            :func:`tsvdag.translation_dag.resolve_translations`).
        source_index: tuple over levels 2..N of int64 (n_L,): the index in the input SVDAG level of
            each stored item (its class's first member), or None.
        class_of: tuple over levels 2..N of int32 (input n_L,): the stored item of each input item.
        translation: with translations (§4.2, :mod:`tsvdag.translation_dag`), a tuple over levels
            3..N of int8 (n_L, 8, 3) (x, y, z) offsets: child = translate(transform(item), offset),
            voxels shifted out of the child's cell dropped; else None.
        translation_level: the highest child level whose pointers may carry a translation (0: none).
    """

    resolution: int
    group: object
    leaves: np.ndarray
    child_item: tuple[np.ndarray, ...]
    child_transform: tuple[np.ndarray, ...]
    root_transform: int
    stabilizers: tuple[Stabilizers, ...] | None
    source_index: tuple[np.ndarray, ...] | None = None  # per level: input index of each stored item
    class_of: tuple[np.ndarray, ...] | None = None  # per level: stored item of each input item
    translation: tuple[np.ndarray, ...] | None = None  # per level 3..N: int8 (n_L, 8, 3) child offsets
    translation_level: int = 0  # children at levels <= this carry translations (§4.2)

    @property
    def dims(self) -> int:
        """3, or 2 for a quadtree DAG (:mod:`tsvdag.quadtree`: a group of quadrant permutations)."""
        return 2 if self.group.n == 4 else 3

    def level_counts(self) -> list[int]:
        """Items per level, index 0 = level 2, last = root level."""
        return [int(self.leaves.shape[0])] + [int(c.shape[0]) for c in self.child_item]

    def invariance_counts(self) -> list[np.ndarray]:
        """Per level, how many items are invariant under each group element: int64 (|G|,).
        Raises TsvdagInputError for a structure that does not track invariance."""
        if self.stabilizers is None:
            raise TsvdagInputError("this structure does not track the invariance of its items (stabilizers is None)")
        return [s.per_element(self.group.order) for s in self.stabilizers]


def build_transform_dag(source: Bricks | SVDAG, group, progress: bool = False) -> TransformDAG:
    """Transform-aware DAG of a voxel set (or of an SVDAG) under ``group``; ``progress``: a bar
    over the levels on stderr."""
    check_supported(group)
    if group.table is not None:
        leaves_fn, nodes_fn = canonical.canonicalise_leaves, canonical.canonicalise_nodes
        cosets = lambda c: canonical.coset_representatives(group, c.stabs)  # noqa: E731
    else:  # all 8! (check_supported admits no other group without a table)
        leaves_fn, nodes_fn = symmetric.canonicalise_leaves_symmetric, symmetric.canonicalise_nodes_symmetric
        cosets = lambda c: symmetric.coset_table(group, c.stab_sets)  # noqa: E731
    # Groups with tables keep the first member of each class as it is (the authors' choice);
    # for all 8! the stored item is the canonical image (conjugating 8! stabilizers is costly).
    keep_first = group.table is not None
    svdag = build_svdag(source, progress) if isinstance(source, Bricks) else source
    with level_bar(progress, len(svdag.nodes) + 1, f"build {group.name}") as bar:
        return _canonical_levels(svdag, group, leaves_fn, nodes_fn, cosets, keep_first, bar)


def _canonical_levels(svdag: SVDAG, group, leaves_fn, nodes_fn, cosets, keep_first: bool, bar) -> TransformDAG:
    """The level loop of :func:`build_transform_dag`, bottom-up: canonicalise the leaves, then
    each node level over the canonical pointers to the level below; ``bar`` ticks per level."""
    canon = leaves_fn(group, svdag.leaves)
    if keep_first:
        canon = canonical.rebase_to_first(group, canon)
        leaves = svdag.leaves[canon.first]
    else:
        leaves = canon.canon[:, 0]
    bar.update()
    stabilizers = [canon.stabilizers()]
    sources = [canon.first]
    classes = [canon.item]
    items, transforms = [], []
    for rows in svdag.nodes:
        reps = cosets(canon)
        children = _Children(canon, reps)
        if keep_first:  # in chunks of nodes: a level's temporaries stay a chunk's (canonical.merge_chunks)
            chunks = [rows[a : a + LEVEL_CHUNK] for a in range(0, len(rows), LEVEL_CHUNK)] or [rows]
            parts = [nodes_fn(group, *children(r), reps) for r in chunks]
            canon = canonical.rebase_to_first(group, canonical.merge_chunks(group, parts))
            del parts
            # the level's forms are not needed above it (its first members are stored)
            canon = dataclasses.replace(canon, canon=canon.canon[:0].copy())
            c_item, c_t = children.stored(rows, canon.first)
            items.append(c_item)
            transforms.append(c_t)
        else:
            canon = nodes_fn(group, *children(rows), reps)
            items.append(np.ascontiguousarray(canon.canon[:, 0::2]))
            transforms.append(canon.canon[:, 1::2].astype(transform_dtype(group.order)))
        stabilizers.append(canon.stabilizers())
        sources.append(canon.first)
        classes.append(canon.item)
        bar.update()
    root_transform = int(canon.transform[0])
    return TransformDAG(
        svdag.resolution,
        group,
        leaves,
        tuple(items),
        tuple(transforms),
        root_transform,
        tuple(stabilizers),
        tuple(sources) if keep_first else None,
        tuple(classes),
    )


def transform_dtype(order: int) -> np.dtype:
    """The dtype of stored transforms: the smallest unsigned integer holding element indices
    below ``order`` (uint8 for S+A: 8 bytes per node instead of 32)."""
    return np.dtype(np.uint8 if order <= 256 else np.uint16 if order <= 65536 else np.int32)


LEVEL_CHUNK = 1 << 19  # nodes canonicalised at once: ~100 MiB of temporaries for S+A, 2 % slower than 1 << 21


class _Children:
    """The canonical pointers of nodes' children: (item, stored transform, stabilizer class),
    int32 (n, k) each (k = 8 octants, or 4 quadrants), from the child level's canonical forms
    and coset table ``reps``."""

    def __init__(self, canon, reps: np.ndarray):
        # an EMPTY (-1) child reads the value appended to each array: EMPTY, stabilizer 0,
        # transform 0 (identity, which every coset table maps to itself): no masks to hold
        self.item = np.append(canon.item, EMPTY).astype(np.int32)
        self.stab = np.append(canon.stab_id, 0).astype(np.int32)
        self.transform = np.append(canon.transform, 0)
        self.reps = reps

    def __call__(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c_item = self.item[rows]
        c_stab = self.stab[c_item]
        return c_item, self.reps[c_stab, self.transform[rows]].astype(np.int32), c_stab

    def stored(self, rows: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(item int32, transform (m, 8) of :func:`transform_dtype`) of the nodes ``rows[first]``,
        gathered LEVEL_CHUNK / 8 nodes at a time: a level's stored pointers are its largest
        arrays, so their temporaries stay small beside them."""
        slots = rows.shape[1]  # 8 octants, or 4 quadrants in 2D (tsvdag.quadtree)
        item = np.empty((first.shape[0], slots), np.int32)
        transform = np.empty((first.shape[0], slots), transform_dtype(self.reps.shape[1]))
        step = max(1, LEVEL_CHUNK // slots)
        for a in range(0, first.shape[0], step):
            item[a : a + step], transform[a : a + step], _ = self(rows[first[a : a + step]])
        return item, transform


def walk_levels(dag: TransformDAG) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Every node instance of ``dag`` level by level, top-down from the root, composing
    transforms: per level (world Morton key uint64 (k,), stored item int64 (k,), accumulated
    element int64 (k,): the subtree at the key = element(item)), keys in the walk's order (not
    sorted). Slots per node are the group's (8 octants, or 4 quadrants for a 2D DAG,
    :mod:`tsvdag.quadtree`)."""
    group = dag.group
    slot_bits = np.uint64((group.n - 1).bit_length())
    keys = np.zeros(1, np.uint64)
    items = np.zeros(1, np.int64)
    acc = np.array([dag.root_transform], np.int64)
    yield keys, items, acc
    for c_item, c_t in zip(reversed(dag.child_item), reversed(dag.child_transform), strict=True):
        child = c_item[items]  # (k, slots) in stored slot order
        parent, slot = np.nonzero(child != EMPTY)
        a = acc[parent]
        world_slot = group.perms[a, slot].astype(np.uint64)
        keys = (keys[parent] << slot_bits) | world_slot
        acc = group.compose(a, c_t[items][parent, slot]).astype(np.int64)
        items = child[parent, slot].astype(np.int64)
        yield keys, items, acc


def expand_levels(dag: TransformDAG) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every leaf instance of ``dag`` (the last level of :func:`walk_levels`): (world Morton key
    uint64 (k,), stored leaf int64 (k,), accumulated element int64 (k,))."""
    return collections.deque(walk_levels(dag), maxlen=1)[0]


def expand_transform_dag(dag: TransformDAG) -> Bricks:
    """Decode to the voxel set: expand every pointer top-down, composing transforms."""
    group = dag.group
    keys, items, acc = expand_levels(dag)
    masks = transform_leaves(group, dag.leaves[items], acc) if dag.leaves.shape[0] else np.zeros(0, np.uint64)
    order = np.argsort(keys, kind="stable")
    keys, masks = keys[order], masks[order]
    keep = masks != 0
    return Bricks(dag.resolution, keys[keep], masks[keep])
