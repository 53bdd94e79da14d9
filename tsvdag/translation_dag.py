"""The full TSVDAG: S+A transforms plus destructive translations at levels 2..N (§4.2).

Pipeline of the authors' tools (DESIGN §4), which fixes the counts exactly for a given input
node order (an ``.svo`` file's order is kept):

1. Build the S+A DAG; at level N+1 (N = the translation level) keep each class's
   lowest-index original SVDAG member (``TransformDAG.source_index``).
2. Top-down for L = N..2: the items are the original level-L SVDAG items that the kept
   level-(L+1) nodes reference, in ascending original index.
3. Every item points to its parent (:mod:`search.parent_search`, run by
   :mod:`tsvdag.translation_search`): the smallest key
   among all (A, T, t) with ``item == translate(T(A), t)``; the kept set U = the distinct
   parents, numbered in ascending original index; the kept items' children form level L-1.

The result is a :class:`~tsvdag.transform_dag.TransformDAG` whose pointers at child levels
<= N carry an offset (``translation``) beside the transform; above N+1 it is the S+A DAG.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from groups import named_group
from search.cube_maps import transform_grids
from search.distinct_rows import sorted_distinct
from search.stabilizers import Stabilizers
from search.window_keys import morton_coords
from tsvdag.bricks import Bricks
from tsvdag.construction_order import canonical_leaf_bytes, level_orders
from tsvdag.dag import EMPTY, SVDAG, build_svdag
from tsvdag.errors import TsvdagInputError
from tsvdag.transform_dag import TransformDAG, build_transform_dag
from tsvdag.translation_search import Runner, SearchOptions, level_parents

MAX_TRANSLATION_LEVEL = 4


def _leaf_paths(svdag: SVDAG, level: int, items: np.ndarray) -> np.ndarray:
    """Leaf index of every 4³ block of the level-``level`` items, int64 (n, 8^(level-2)) in
    child-path order (top octant first); -1 where empty."""
    idx = np.asarray(items, np.int64)[:, None]
    for lv in range(level, 2, -1):
        rows = svdag.nodes[lv - 3]
        safe = np.where(idx < 0, 0, idx)
        child = np.where(idx[..., None] < 0, EMPTY, rows[safe]).astype(np.int64)
        idx = child.reshape(idx.shape[0], 8 * idx.shape[1])
    return idx


def item_masks(svdag: SVDAG, level: int, items: np.ndarray, step: int = 1 << 16) -> np.ndarray:
    """The level-``level`` items packed: uint64 (n, 8^(level-2)), their leaf masks in child-path
    order (bit m of an item = the voxel of Morton code m in its cell; zero where empty), built
    ``step`` items at a time."""
    out = np.zeros((items.shape[0], 8 ** (level - 2)), np.uint64)
    leaves = np.append(svdag.leaves, np.uint64(0))  # EMPTY (-1) reads the appended zero
    for a in range(0, items.shape[0], step):
        out[a : a + step] = leaves[_leaf_paths(svdag, level, items[a : a + step])]
    return out


def _block_layout(level: int) -> np.ndarray:
    """Flat voxel index (x·r² + y·r + z) of bit m of a packed item, int64 (8^level,)."""
    q, r = morton_coords(level), 1 << level
    return (q[:, 0] * r + q[:, 1]) * r + q[:, 2]


def _grids_of_blocks(masks: np.ndarray, level: int) -> np.ndarray:
    """Packed items uint64 (n, 8^(level-2)) (leaf masks in child-path order) -> bool
    (n, r, r, r) [x, y, z]."""
    r = 1 << level
    as_bytes = masks.astype("<u8").view(np.uint8).reshape(masks.shape[0], 8 * masks.shape[1])
    bits = np.unpackbits(as_bytes, axis=1, bitorder="little")
    out = np.zeros((masks.shape[0], r**3), bool)
    out[:, _block_layout(level)] = bits.astype(bool)
    return out.reshape(-1, r, r, r)


def build_translation_dag(
    source: Bricks | SVDAG,
    translation_level: int = MAX_TRANSLATION_LEVEL,
    progress: bool = False,
    group=None,
    options: SearchOptions | None = None,
) -> TransformDAG:
    """The transform-aware DAG with translations (module docstring) of a voxel set or an SVDAG
    (whose node order is kept) over ``group``, any subgroup of the 48 cube transforms (default
    S+A, the paper's): the translation search combines each offset with the group's transforms.
    ``translation_level`` N (2, 3 or 4): the highest level searched. ``progress``: bars on
    stderr, over the group's levels, then per translation level. ``options``: where and how the
    translation levels run (:class:`tsvdag.translation_search.SearchOptions`: scheduler, work
    dir to resume from, memory limit); default this process's threads."""
    if translation_level not in (2, 3, 4):
        raise TsvdagInputError(f"translation level must be 2, 3 or 4 (got {translation_level})")
    group = named_group("SA") if group is None else group
    if getattr(group, "id_kind", None) != "cube":
        raise TsvdagInputError(
            f"translations combine offsets with cube transforms: group {getattr(group, 'name', group)!r} "
            "is not a subgroup of the 48 cube transforms"
        )
    # the bars follow ``progress`` too (the same report list: dataclasses.replace keeps it)
    options = (
        dataclasses.replace(options, progress=options.progress or progress)
        if options
        else SearchOptions(progress=progress)
    )
    svdag = build_svdag(source, progress) if isinstance(source, Bricks) else source
    sa = build_transform_dag(svdag, group, progress)
    top = svdag.root_level
    n_t = min(translation_level, top - 1)
    if n_t < 2:  # a 4³ grid: nothing above the leaves to point with a translation
        return sa
    index_of = np.maximum(group.index_of(np.arange(48)), 0)  # cube id -> group element index

    items_up = list(sa.child_item)
    trans_up = list(sa.child_transform)
    offsets = [np.zeros(c.shape + (3,), np.int8) for c in sa.child_item]
    stabs = list(sa.stabilizers)
    sources = list(sa.source_index)
    kept = sa.source_index[n_t + 1 - 2]  # original level-(N+1) nodes kept by S+A
    leaves = sa.leaves
    runner = Runner(options)
    try:
        for level in range(n_t, 1, -1):
            rows = svdag.nodes[level + 1 - 3][kept]
            items = sorted_distinct(rows[rows != EMPTY])
            parents = level_parents(item_masks(svdag, level, items), level, group.ids, options, runner)
            kept_local = sorted_distinct(parents.index)  # U, ascending original index
            # a kept item is its own pointer (identity, no offset), as in the authors' tools
            own = np.zeros(items.size, bool)
            own[kept_local] = True
            p_index = np.where(own, np.arange(items.size), parents.index)
            p_tid = np.where(own, 0, parents.tid)
            p_t = np.where(own[:, None], 0, parents.translation)
            empty = rows == EMPTY
            child_pos = np.searchsorted(items, np.where(empty, items[0] if items.size else 0, rows))
            # one padding entry: an empty grid has no items, and empty slots read it
            u_of = np.append(np.searchsorted(kept_local, p_index), 0)
            p_tid, p_t = np.append(p_tid, 0), np.concatenate([p_t, np.zeros((1, 3), np.int64)])
            li = level + 1 - 3
            items_up[li] = np.where(empty, EMPTY, u_of[child_pos]).astype(np.int32)
            trans_up[li] = np.where(empty, 0, index_of[p_tid[child_pos]]).astype(np.int32)
            offsets[li] = np.where(empty[..., None], 0, p_t[child_pos]).astype(np.int8)
            kept = items[kept_local]
            cls = sa.class_of[level - 2][kept]
            stabs[level - 2] = Stabilizers(sa.stabilizers[level - 2].ids[cls], sa.stabilizers[level - 2].sets)
            sources[level - 2] = kept
            if level == 2:
                leaves = svdag.leaves[kept]
    finally:
        runner.close()
    # level N+1 in the S+A construction order: the authors keep their S+A level N+1 as it is,
    # and the encoding's reference-count ties start from that order
    perm = level_orders(canonical_leaf_bytes(group, sa.leaves), sa.child_item, sa.source_index)[n_t - 1]
    inverse = np.argsort(perm)
    for arrays in (items_up, trans_up, offsets):
        arrays[n_t - 2] = arrays[n_t - 2][perm]
    stabs[n_t - 1] = Stabilizers(stabs[n_t - 1].ids[perm], stabs[n_t - 1].sets)
    sources[n_t - 1] = sources[n_t - 1][perm]
    if n_t - 1 < len(items_up):  # the level-(N+2) parents
        c = items_up[n_t - 1]
        moved = np.append(inverse, 0)[np.where(c == EMPTY, -1, c)]
        items_up[n_t - 1] = np.where(c == EMPTY, EMPTY, moved).astype(np.int32)
    return TransformDAG(
        sa.resolution,
        group,
        leaves,
        tuple(items_up),
        tuple(trans_up),
        sa.root_transform,
        tuple(stabs),
        tuple(sources),
        None,
        tuple(offsets),
        n_t,
    )


def translate_grids(grids: np.ndarray, tid: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``translate(T_k(grids[k]), t_k)`` for bool grids (m, r, r, r), cube ids (m,), offsets
    int (m, 3): voxels shifted out of the cell are dropped. Returns bool (m, r, r, r)."""
    m, r = grids.shape[0], grids.shape[1]
    out = np.empty_like(grids)
    for w in sorted_distinct(tid):
        sel = np.flatnonzero(tid == w)
        out[sel] = transform_grids(grids[sel], int(w))
    src = np.arange(r)[None, :] - np.asarray(t, np.int64)[:, None, :].transpose(0, 2, 1)  # (m, 3, r)
    valid = (src >= 0) & (src < r)
    src = np.clip(src, 0, r - 1)
    k = np.arange(m)[:, None, None, None]
    moved = out[k, src[:, 0, :, None, None], src[:, 1, None, :, None], src[:, 2, None, None, :]]
    return moved & valid[:, 0, :, None, None] & valid[:, 1, None, :, None] & valid[:, 2, None, None, :]


def _children(grids: np.ndarray) -> np.ndarray:
    """Octants of bool grids (k, r, r, r) -> (k, 8, r/2, r/2, r/2), child index x | y<<1 | z<<2."""
    k, r = grids.shape[0], grids.shape[1]
    h = r // 2
    g = grids.reshape(k, 2, h, 2, h, 2, h).transpose(0, 5, 3, 1, 2, 4, 6)
    return g.reshape(k, 8, h, h, h)


def _leaf_masks(grids: np.ndarray) -> np.ndarray:
    """4³ bool grids (k, 4, 4, 4) -> uint64 (k,) leaf masks (DESIGN §2 bit order)."""
    bits = grids.reshape(-1, 64)[:, _block_layout(2)]
    packed = np.ascontiguousarray(np.packbits(bits, axis=1, bitorder="little"))
    return packed.view("<u8").reshape(-1).astype(np.uint64)


def plain_levels(grids: np.ndarray) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Deduplicated SVDAG levels of bool grids (k, r, r, r), r = 2^L >= 4: (leaves uint64,
    node rows int32 (n, 8) for levels 3..L bottom-up, index int64 (k,) of each grid at level L;
    EMPTY for an empty grid)."""
    r = grids.shape[1]
    stack = [grids]
    while stack[-1].shape[1] > 4:
        stack.append(_children(stack[-1]).reshape(-1, *(stack[-1].shape[1] // 2,) * 3))
    masks = _leaf_masks(stack[-1])
    nonzero = masks != 0
    leaves, inv = np.unique(masks[nonzero], return_inverse=True)
    ids = np.full(masks.shape[0], EMPTY, np.int64)
    ids[nonzero] = inv.ravel()
    nodes = []
    for _ in range(r.bit_length() - 3):
        rows = ids.reshape(-1, 8)
        full = np.any(rows != EMPTY, axis=1)
        uniq, inv = np.unique(rows[full], axis=0, return_inverse=True)
        nodes.append(uniq.astype(np.int32))
        ids = np.full(rows.shape[0], EMPTY, np.int64)
        ids[full] = inv.ravel()
    return leaves, nodes, ids


def resolve_translations(dag: TransformDAG) -> TransformDAG:
    """A TransformDAG of the same voxels without translations, for decoding: the pointers of
    the level-(N+1) nodes become plain items (each distinct translated subtree materialised and
    deduplicated into plain SVDAG levels 2..N, identity pointers), so
    :func:`~tsvdag.transform_dag.expand_transform_dag` decodes it. Exact. ``dag`` itself when
    it has no translations.

    The result does not track invariance (``stabilizers`` is None, as are ``source_index`` and
    ``class_of``): its levels 2..N are deduplicated exactly, not under the group, so its counts
    are not those of any method; it is meant to be expanded."""
    n_t = dag.translation_level
    if not n_t:
        return dag
    ids = dag.group.ids.astype(np.int64)
    grids = item_grids_of_leaves(dag.leaves)
    for li in range(n_t - 2):  # levels 3..N: assemble from translated children
        grids = _assemble(grids, dag.child_item[li], ids[dag.child_transform[li]], dag.translation[li])
    li = n_t - 2  # the level-(N+1) nodes: their children become plain level-N items
    c_item, c_tid, c_off = dag.child_item[li], ids[dag.child_transform[li]], dag.translation[li]
    full = c_item != EMPTY
    triples = np.concatenate([c_item[full][:, None], c_tid[full][:, None], c_off[full].astype(np.int64)], 1)
    uniq, inv = np.unique(triples, axis=0, return_inverse=True)
    subtrees = np.concatenate(
        [translate_grids(grids[u[:, 0]], u[:, 1], u[:, 2:]) for u in np.array_split(uniq, max(1, len(uniq) // 4096))]
    )
    leaves, nodes, top = plain_levels(subtrees)
    new_item = np.full(c_item.shape, EMPTY, np.int32)
    new_item[full] = top[inv.ravel()]
    identity = int(dag.group.index_of(np.array([0]))[0])
    new_t = np.where(full, identity, 0).astype(np.int32)
    items = [*nodes, new_item, *dag.child_item[li + 1 :]]
    trans = [np.full(n.shape, identity, np.int32) for n in nodes] + [new_t, *dag.child_transform[li + 1 :]]
    return TransformDAG(dag.resolution, dag.group, leaves, tuple(items), tuple(trans), dag.root_transform, None)


def item_grids_of_leaves(leaves: np.ndarray) -> np.ndarray:
    """Leaf masks uint64 (n,) -> bool (n, 4, 4, 4) [x, y, z]."""
    return _grids_of_blocks(np.asarray(leaves, np.uint64)[:, None], 2)


def _assemble(child_grids, c_item, c_tid, c_off) -> np.ndarray:
    """Grids of nodes (n, 2r, 2r, 2r) from their pointers to children grids (m, r, r, r)."""
    n, r = c_item.shape[0], child_grids.shape[1]
    out = np.zeros((n, 8, r, r, r), bool)
    node, slot = np.nonzero(c_item != EMPTY)
    out[node, slot] = translate_grids(child_grids[c_item[node, slot]], c_tid[node, slot], c_off[node, slot])
    # inverse of _children: (n, z, y, x, r, r, r) -> (n, x, r, y, r, z, r)
    g = out.reshape(n, 2, 2, 2, r, r, r).transpose(0, 3, 4, 2, 5, 1, 6)
    return g.reshape(n, 2 * r, 2 * r, 2 * r)
