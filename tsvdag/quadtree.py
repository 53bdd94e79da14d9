"""2D (quadtree) structures: the SVO, SVDAG and transform-aware DAG of a binary image, built by
the 3D code paths with 4 quadrants instead of 8 octants (issue 16: the paper's 2D figures).

A grid is a dense bool (R, R) array indexed [x, y], R = 2^N >= 2. Quadrant i of a cell is
``x | y<<1`` (the bit order of the square group, :func:`groups.named_group` "square:*"); a
leaf is a 2×2 cell as a 4-bit mask, bit i = quadrant i, stored uint8. Levels are numbered by
the side of their cells: level 1 = the 2×2 leaves, level L = cells of 2^L, level N = the root
(one item). An empty grid still has a root: a zero leaf (R = 2) or a node of EMPTY children.

* :func:`build_quad_svdag`: identical subtrees merged bottom-up (Kämpe et al.), items numbered
  by first occurrence in Morton order; :func:`expand_quad_svdag` decodes it.
* :func:`build_quad_transform_dag`: subtrees merged when equal under a group of quadrant
  permutations (any :class:`groups.PermutationGroup` with n = 4), through
  :func:`tsvdag.transform_dag._canonical_levels` and :mod:`search.canonical` (leaves:
  :func:`search.canonical.canonicalise_masks`); :func:`expand_quad_transform_dag` decodes it.
* :func:`build_quad_ssvdag`: the symmetry-aware SVDAG (Villanueva et al.) with the fixed or
  the original invariance, by the 3D code of :mod:`tsvdag.ssvdag` with 4 mirrors (x, y, xy);
  the fixed one's counts are those of the transform DAG over "square:S" (paper §3.4).
* :func:`quad_svo_counts`: the items per level of the unshared quadtree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from groups import check_supported, named_group
from search import canonical
from search.distinct_rows import distinct_rows
from search.stabilizers import Stabilizers
from tsvdag.dag import EMPTY, group_children, level_bar, walk_nodes
from tsvdag.errors import TsvdagInputError
from tsvdag.ssvdag import match_nodes, match_voxel_leaves
from tsvdag.transform_dag import TransformDAG, _canonical_levels, expand_levels

SLOTS = 4  # quadrants per node
SLOT_BITS = 2  # Morton key bits per level


@dataclass(frozen=True)
class QuadDAG:
    """A 2D sparse voxel DAG (quadtree with shared subtrees).

    Attributes:
        resolution: grid side R = 2^N.
        leaves: uint8 (n_1,) 2×2 leaf masks, bit i = quadrant i = x | y<<1.
        nodes: tuple over levels 2..N of int32 (n_L, 4) child indices into level L-1
            (``leaves`` for L = 2), EMPTY = -1. The root is item 0 of the last level.
    The attribute names are those of :class:`tsvdag.dag.SVDAG`, so the generic level loops take it.
    """

    resolution: int
    leaves: np.ndarray
    nodes: tuple[np.ndarray, ...]
    dims: ClassVar[int] = 2

    def level_counts(self) -> list[int]:
        """Items per level, index 0 = level 1 (leaves), last = root level."""
        return [int(self.leaves.shape[0])] + [int(n.shape[0]) for n in self.nodes]


def _check_grid(grid) -> tuple[np.ndarray, int]:
    """The grid as bool (R, R) and N = log2(R); TsvdagInputError if it is not square 2^N >= 2."""
    g = np.asarray(grid)
    if g.ndim != 2 or g.shape[0] != g.shape[1]:
        raise TsvdagInputError(f"a 2D grid must be a square (R, R) array, got shape {g.shape}")
    r = int(g.shape[0])
    if r < 2 or r & (r - 1):
        raise TsvdagInputError(f"the side of a 2D grid must be a power of two >= 2, got {r}")
    return g.astype(bool), r.bit_length() - 1


def morton2(x: np.ndarray, y: np.ndarray, bits: int) -> np.ndarray:
    """2D Morton keys of cell coordinates below 2^bits: bit b of x -> bit 2b, of y -> 2b+1;
    int (n,) each -> uint64 (n,)."""
    x, y = x.astype(np.uint64), y.astype(np.uint64)
    key = np.zeros(x.shape, np.uint64)
    for b in range(bits):  # over coordinate bits, not cells
        one, ub = np.uint64(1), np.uint64(b)
        key |= ((x >> ub) & one) << np.uint64(2 * b) | ((y >> ub) & one) << np.uint64(2 * b + 1)
    return key


def unmorton2(key: np.ndarray, bits: int) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`morton2`: uint64 (n,) -> (x, y) int64 (n,) each."""
    key = key.astype(np.uint64)
    x = np.zeros(key.shape, np.int64)
    y = np.zeros(key.shape, np.int64)
    for b in range(bits):
        x |= ((key >> np.uint64(2 * b)) & np.uint64(1)).astype(np.int64) << b
        y |= ((key >> np.uint64(2 * b + 1)) & np.uint64(1)).astype(np.int64) << b
    return x, y


def leaf_cells(grid) -> tuple[np.ndarray, np.ndarray]:
    """The non-empty 2×2 cells of a grid in Morton order: (keys uint64 (n,), masks uint8 (n,))."""
    g, top = _check_grid(grid)
    half = g.shape[0] // 2
    q = g.reshape(half, 2, half, 2)  # [cx, dx, cy, dy]
    masks = (q[:, 0, :, 0] | q[:, 1, :, 0] << 1 | q[:, 0, :, 1] << 2 | q[:, 1, :, 1] << 3).astype(np.uint8)
    cx, cy = np.nonzero(masks)
    keys = morton2(cx, cy, top - 1)
    order = np.argsort(keys, kind="stable")
    return keys[order], masks[cx, cy][order]


def build_quad_svdag(grid) -> QuadDAG:
    """2D SVDAG of a bool (R, R) grid [x, y]: equal subtrees merged bottom-up, each level's
    items numbered by first occurrence in Morton order (:func:`search.distinct_rows.distinct_rows`)."""
    g, top = _check_grid(grid)
    r = g.shape[0]
    keys, masks = leaf_cells(g)
    if keys.shape[0] == 0:
        if top == 1:
            return QuadDAG(r, np.zeros(1, np.uint8), ())
        nodes = tuple(np.zeros((0, SLOTS), np.int32) for _ in range(2, top))
        return QuadDAG(r, np.zeros(0, np.uint8), nodes + (np.full((1, SLOTS), EMPTY, np.int32),))
    first, ids = distinct_rows(masks[:, None])
    leaves = masks[first]
    levels = []
    for _ in range(2, top + 1):
        keys, rows, _ = group_children(keys, ids, SLOT_BITS)
        first, ids = distinct_rows(rows)
        levels.append(np.ascontiguousarray(rows[first]))
    return QuadDAG(r, leaves, tuple(levels))


def _leaves_to_grid(resolution: int, keys: np.ndarray, masks: np.ndarray) -> np.ndarray:
    """bool (R, R) grid from 2×2 leaves at Morton keys: uint64 (n,) keys, uint8 (n,) masks."""
    grid = np.zeros((resolution, resolution), bool)
    cx, cy = unmorton2(keys, resolution.bit_length() - 2)
    for bit in range(SLOTS):  # over the 4 cells of a leaf
        on = (masks >> bit) & 1 == 1
        grid[2 * cx[on] + (bit & 1), 2 * cy[on] + (bit >> 1)] = True
    return grid


def quad_svdag_levels(dag: QuadDAG) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every node of the unshared quadtree with the DAG item that stores it, by a top-down walk
    (:func:`tsvdag.dag.walk_nodes`).

    Returns per level 1..N (index 0 = the 2×2 leaves, last = the root): Morton keys uint64
    (n_L,) of the non-empty cells of side 2^L, in Morton order, and the item int64 (n_L,) of
    each (an index into ``dag.leaves`` for level 1, else into that level's rows of ``dag.nodes``).
    SVO nodes sharing an item are the ones the DAG merged (the paper's Fig. 2)."""
    return list(walk_nodes(dag.nodes))[::-1]


def expand_quad_svdag(dag: QuadDAG) -> np.ndarray:
    """Decode a 2D SVDAG to its bool (R, R) grid [x, y] (top-down expansion)."""
    keys, items = quad_svdag_levels(dag)[0]
    masks = dag.leaves[items] if dag.leaves.shape[0] else np.zeros(0, np.uint8)
    return _leaves_to_grid(dag.resolution, keys, masks)


def quad_svo_counts(grid) -> list[int]:
    """Items per level of the unshared quadtree (non-empty cells of side 2^L), index 0 = level 1
    (2×2 leaves), last = root (always 1)."""
    g, top = _check_grid(grid)
    counts = []
    occ = g
    for _ in range(top):
        s = occ.shape[0] // 2
        occ = occ.reshape(s, 2, s, 2).any(axis=(1, 3))
        counts.append(int(occ.sum()))
    counts[-1] = 1
    return counts


def build_quad_transform_dag(source, group="square:SA") -> TransformDAG:
    """Transform-aware 2D DAG of a grid (or of a :class:`QuadDAG`) under a group of quadrant
    permutations (a name such as "square:SA", or a :class:`groups.PermutationGroup`, n = 4).

    Returns a :class:`tsvdag.transform_dag.TransformDAG` whose levels are the quadtree's: leaves
    uint8 (n_1,) 2×2 masks (each class's first member, as in 3D), child_item int32 (n_L, 4) and
    child_transform (n_L, 4) element indices for levels 2..N; stabilizers / source_index /
    class_of per level 1..N. Subtree = transform(item), applied recursively: slot i -> perms[t, i]
    at every level and within the leaf masks (``group.byte_images()``).
    """
    group = named_group(group) if isinstance(group, str) else group
    if group.n != SLOTS:
        raise TsvdagInputError(
            f"a 2D DAG needs a group of quadrant permutations (n = 4), {group.name!r} has n = {group.n}"
        )
    check_supported(group)
    svdag = source if isinstance(source, QuadDAG) else build_quad_svdag(source)
    cosets = lambda c: canonical.coset_representatives(group, c.stabs)  # noqa: E731
    with level_bar(False, len(svdag.nodes) + 1, f"build {group.name}") as bar:
        return _canonical_levels(
            svdag, group, canonical.canonicalise_masks, canonical.canonicalise_nodes, cosets, True, bar
        )


def expand_quad_transform_dag(dag: TransformDAG) -> np.ndarray:
    """Decode a 2D transform-aware DAG (:func:`build_quad_transform_dag`) to its bool (R, R)
    grid: every pointer expanded top-down, composing transforms."""
    group = dag.group
    keys, items, acc = expand_levels(dag)
    if dag.leaves.shape[0]:
        masks = group.byte_images()[acc, dag.leaves[items]]
    else:
        masks = np.zeros(0, np.uint8)
    return _leaves_to_grid(dag.resolution, keys, masks)


def build_quad_ssvdag(source, extended: bool = True) -> TransformDAG:
    """2D SSVDAG of a grid (or of a :class:`QuadDAG`, read in its stored order) over "square:S"
    (element t = mirror t: x = 1, y = 2, xy = 3; subtree = mirror_t(item)).

    ``extended``: the paper's fixed invariance (every mirror of an item's stabilizer tracked, so
    the counts are the square:S orbits); False: the original, which tracks only invariance under
    the single-axis mirrors x and y and misses matches through items invariant under xy alone.
    As in 3D, items are matched in input order, the first of each class is stored, a later one
    points to it with the first mirror in 1..3 that maps it there. A 2×2 leaf is matched as a
    node of four voxels (a voxel is invariant under every mirror). Returns a
    :class:`tsvdag.transform_dag.TransformDAG` (leaves uint8 masks, as
    :func:`build_quad_transform_dag`); decode with :func:`expand_quad_transform_dag`.
    """
    svdag = source if isinstance(source, QuadDAG) else build_quad_svdag(source)
    handle, mirror, reps, stab = match_voxel_leaves(svdag.leaves, extended)
    name = "ssvdag" if extended else "ssvdag-original"
    with level_bar(False, len(svdag.nodes) + 1, f"build 2D {name}") as bar:
        bar.update()
        items, transforms, node_stabs, root = match_nodes(handle, mirror, stab, svdag.nodes, extended, bar)
    stabilizers = (Stabilizers.from_masks(stab), *node_stabs)
    leaves = svdag.leaves[reps]
    return TransformDAG(svdag.resolution, named_group("square:S"), leaves, items, transforms, root, stabilizers)
