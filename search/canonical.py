"""Canonical forms of a whole DAG level under a transform group (paper §3.3–§3.4, §4.1).

Notation (DESIGN §3): a pointer (c, T) denotes the subtree T(c) of canonical item c. Two
pointers (c, T1), (c, T2) are the same geometry iff T1 ∈ T2·Stab(c), so each pointer transform
is reduced to a fixed representative of its left coset T·Stab(c) (the smallest element index
in it). Applying g ∈ G to a node moves the child in slot i to slot g(i) with transform g∘T_i.
The canonical form of a node is the lexicographically smallest of its |G| images; two nodes
are equivalent iff their canonical forms are equal, so the node count of a level is the number
of G-orbits of its subtrees, independent of which member is kept.

Cost: one vectorised numpy pass over (nodes × 8 slots × |G|) per level, in chunks of about
16 MiB of int64 keys (CHUNK_ELEMENTS), so memory is bounded whatever the scene. Numpy and not a
jitted kernel: the work is gathers and row minima that XLA:CPU does no faster here (measured:
bunny 2048³ S+A, 1.3 s against 5.3 s with compilation), and a build that never imports JAX
starts in a fraction of a second and stays ~200 MiB smaller.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from search.distinct_rows import distinct_rows
from search.stabilizers import Stabilizers

CHUNK_ELEMENTS = 1 << 21  # nodes × 8 slots × |G| int64 keys per kernel call (16 MiB)


@dataclass(frozen=True)
class LevelCanon:
    """Result of canonicalising the items of one level.

    item: int32 (n,) canonical item of each input item; transform: int32 (n,) group element
    index T with input = T(canonical); canon: (m, w) the canonical forms, compared as rows
    (uint64 (m, 1) leaf masks; for nodes the pointer keys of :func:`_canonical_chunk`, uint32 or
    int64 (m, 8), or for all 8! int32 (m, 16) interleaved (child item, child transform) pairs);
    stab_id: int32 (m,) stabilizer class of each canonical item; stabs: bool (s, |G|) the
    distinct stabilizers; first: int64 (m,) an input item of each canonical item.
    """

    item: np.ndarray
    canon: np.ndarray
    transform: np.ndarray
    stab_id: np.ndarray
    stabs: np.ndarray | None
    first: np.ndarray
    stab_sets: tuple[np.ndarray, ...] | None = None  # instead of ``stabs`` for large groups

    @property
    def count(self) -> int:
        return int(self.stab_id.shape[0])

    def stabilizers(self):
        sets = self.stab_sets
        if sets is None:
            sets = tuple(np.flatnonzero(m).astype(np.int32) for m in self.stabs)
        return Stabilizers(self.stab_id, sets)


def coset_representatives(group, stabs: np.ndarray) -> np.ndarray:
    """rep[s, P]: the stored transform for every pointer transform P to an item with
    stabilizer H_s, int32 (s, |G|); constant on the coset P·H_s.

    Following the authors' search, which tries elements T in id order and stores T⁻¹ for the
    first T mapping the subtree onto the kept item, rep(P) = (min {T : T = h∘P⁻¹, h ∈ H})⁻¹.
    So the identity is stored whenever the coset holds it. Uses the composition table.
    """
    table = group.table
    order = group.order
    inv_p = group.inverse  # column P of table[:, inv_p] is h∘P⁻¹ over h
    out = np.empty((stabs.shape[0], order), np.int32)
    for s, mask in enumerate(stabs):  # one per distinct stabilizer
        first_t = np.where(mask[:, None], table[:, inv_p], order).min(axis=0)
        out[s] = group.inverse[first_t]
    return out


def _distinct_masks(masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Number the distinct rows of bool (m, |G|) masks: (first row of each, int64 (m,) ids)."""
    bits = np.packbits(masks, axis=1)
    _, first, ids = np.unique(
        bits.view(np.dtype((np.void, bits.shape[1]))).ravel(), return_index=True, return_inverse=True
    )
    return first, ids.ravel()


def rebase_to_first(group, canon: LevelCanon) -> LevelCanon:
    """Keep the first member (input order) of each class, as it is, instead of the canonical
    image: as the authors do, so that stored transforms, and hence encoded sizes, agree.

    A member x = T_x(K) and the first x_f = T_f(K) give x = (T_x∘T_f⁻¹)(x_f), and
    Stab(x_f) = T_f·Stab(K)·T_f⁻¹.
    """
    if canon.first.shape[0] == 0:
        return canon
    table, inv, order = group.table, group.inverse, group.order
    t_first = canon.transform[canon.first]
    transform = table[canon.transform, inv[t_first[canon.item]]].astype(np.int32)
    # Stab(x_f) depends only on (Stab(K), T_f): conjugate once per distinct pair (a level has
    # few), not per item, whose (m, |G|) index arrays would dwarf the level itself
    pairs, pair_of = np.unique(canon.stab_id.astype(np.int64) * order + t_first, return_inverse=True)
    t_pair = pairs % order
    h = np.arange(order)
    conj = table[table[t_pair[:, None], h[None, :]], inv[t_pair][:, None]]  # T_f∘h∘T_f⁻¹
    masks = np.zeros((pairs.shape[0], order), bool)
    np.put_along_axis(masks, conj, canon.stabs[pairs // order], axis=1)
    stab_first, stab_of_pair = _distinct_masks(masks)
    return LevelCanon(
        item=canon.item,
        canon=canon.canon,
        transform=transform,
        stab_id=stab_of_pair[pair_of.ravel()].astype(np.int32),
        stabs=masks[stab_first],
        first=canon.first,
    )


def _stabilizers(group, alive: np.ndarray, g_star: np.ndarray) -> np.ndarray:
    """Stab(K) from the set A = {g : g(x) = K} of an item x with K = g*(x): h ∈ Stab(K) iff
    h∘g* ∈ A. alive: bool (m, |G|); g_star: int (m,). Returns bool (m, |G|)."""
    index = group.table[:, g_star].T  # [b, h] = h∘g*_b
    return np.take_along_axis(alive, index, axis=1)


def empty_level(group, width: int, dtype) -> LevelCanon:
    """The canonical forms of a level with no items (an empty grid). One trivial stabilizer is
    kept so that parents can still index a coset table."""
    identity_only = np.zeros((1, group.order), bool)
    identity_only[0, 0] = True
    e = np.zeros(0, np.int32)
    return LevelCanon(
        item=e,
        canon=np.zeros((0, width), dtype),
        transform=e,
        stab_id=e,
        stabs=identity_only,
        first=np.zeros(0, np.int64),
        stab_sets=(np.zeros(1, np.int32),),
    )


def _finish(group, canon_rows: np.ndarray, g_star: np.ndarray, alive: np.ndarray) -> LevelCanon:
    """Number canonical forms (rows of any dtype) and collect their stabilizers; ``alive``: the
    elements reaching each row's minimum, bool (n, |G|) or packed by :func:`pack_alive`."""
    rows = np.ascontiguousarray(canon_rows)
    first, item = distinct_rows(rows)
    alive = alive if alive.dtype == np.uint8 else pack_alive(alive)
    # Stab(K) depends only on (A, g*): computed once per distinct pair (a level has few)
    pair_rows = np.concatenate([alive[first], g_star[first].astype(np.int32)[:, None].view(np.uint8)], axis=1)
    pairs, pair_of = np.unique(pair_rows, axis=0, return_inverse=True)
    pair_alive = np.unpackbits(pairs[:, :-4], axis=1, count=group.order).astype(bool)
    stab = _stabilizers(group, pair_alive, pairs[:, -4:].copy().view(np.int32).ravel())
    stab_first, stab_of_pair = _distinct_masks(stab)
    return LevelCanon(
        item=item,
        canon=rows[first],
        transform=group.inverse[g_star].astype(np.int32),
        stab_id=stab_of_pair[pair_of.ravel()].astype(np.int32),
        stabs=stab[stab_first],
        first=first.astype(np.int64),
    )


def merge_chunks(group, parts: list[LevelCanon]) -> LevelCanon:
    """The canonical forms of a level canonicalised in consecutive chunks of its items (``parts``
    in input order, each from :func:`canonicalise_nodes`): equal, array for array, to
    canonicalising the whole level at once. The distinct forms of all chunks are numbered
    again by first occurrence (:func:`search.distinct_rows.distinct_rows`), the first
    occurrence of a form lies in the first chunk holding it, and a form's stabilizer is the
    same in every chunk, so only the chunks' forms, not every item's, meet in memory at once. The parts'
    forms are released as they are gathered (``parts`` is updated in place)."""
    if len(parts) == 1:
        return parts[0]
    width = parts[0].canon.shape[1]
    # chunks whose keys all fit 32 bits stored them so; the level compares them at one width
    rows = np.empty((sum(p.count for p in parts), width), np.result_type(*(p.canon for p in parts)))
    at = 0
    for i, p in enumerate(parts):  # each part's forms are released as they are gathered
        rows[at : at + p.count] = p.canon
        at += p.count
        parts[i] = dataclasses.replace(p, canon=p.canon[:0].copy())
    first_u, inverse = distinct_rows(rows)
    sizes = np.cumsum([0] + [p.count for p in parts])
    starts = np.cumsum([0] + [p.item.shape[0] for p in parts])
    item = np.concatenate([inverse[a + p.item] for a, p in zip(sizes[:-1], parts, strict=True)])
    first = np.concatenate([p.first + b for b, p in zip(starts[:-1], parts, strict=True)])[first_u]
    # the chunks' distinct stabilizers, numbered over the level as _finish numbers them
    masks = np.concatenate([p.stabs for p in parts])
    stab_first, stab_of_mask = _distinct_masks(masks)
    mask_starts = np.cumsum([0] + [p.stabs.shape[0] for p in parts])
    stab_id = np.concatenate([stab_of_mask[m + p.stab_id] for m, p in zip(mask_starts[:-1], parts, strict=True)])
    return LevelCanon(
        item=item,
        canon=rows[first_u],
        transform=np.concatenate([p.transform for p in parts]),
        stab_id=stab_id[first_u].astype(np.int32),
        stabs=masks[stab_first],
        first=first.astype(np.int64),
    )


def pack_alive(alive: np.ndarray) -> np.ndarray:
    """bool (n, |G|) element masks as bits, uint8 (n, ceil(|G| / 8)): 8x less to hold per node."""
    return np.packbits(alive, axis=1)


def canonicalise_leaves(group, leaves: np.ndarray) -> LevelCanon:
    """Canonical forms of 4³ leaves (uint64 (n,)): the smallest of their |G| images."""
    if leaves.shape[0] == 0:
        return empty_level(group, 1, np.uint64)
    images = group.leaf_images(leaves)  # (n, |G|) uint64
    g_star = images.argmin(axis=1)
    best = images[np.arange(images.shape[0]), g_star]
    alive = images == best[:, None]
    return _finish(group, best[:, None], g_star, alive)


def _rep_table(group, reps: np.ndarray) -> np.ndarray:
    """rep_of[s·|G| + T, g] = reps[s, g∘T]: the stored transform of pointer (item with
    stabilizer s, transform T) seen through element g, int64 (S·|G|, |G|). One row gather per
    child then gives its representatives under every element at once."""
    return reps[:, group.table.T].reshape(-1, group.order).astype(np.int64)


def _slot_sources(group) -> np.ndarray:
    """src[j, g] = inv_perm_g[j]·|G| + g, int64 (8, |G|): in the image under g, slot j holds the
    child of slot inv_perm_g[j], whose key under g sits at that flat position of a (8, |G|) row."""
    inv_perms = np.argsort(group.perms, axis=1)
    return inv_perms.T.astype(np.int64) * group.order + np.arange(group.order)[None, :]


def _canonical_chunk(cid, t, stab, rep_of, src, order: int):
    """Lexicographically smallest image of each node under every group element.

    cid, t, stab: int32 (B, 8) child canonical item (-1 = empty), transform index, stabilizer
    class. rep_of: int64 (S·|G|, |G|) from :func:`_rep_table`; src: int64 (8, |G|) from
    :func:`_slot_sources`. Returns the canonical form as pointer keys int64 (B, 8) (below), g*
    int32 (B,) (the first element reaching the minimum), and the elements reaching it, bool (B, G).

    Each slot's pointer is one int64 key ``(item + 1) << bits | transform`` (0 = empty), which
    orders pointers as the (item, transform) pairs, so an image is compared as 8 keys.
    """
    bits = max(1, (order - 1).bit_length())
    b = cid.shape[0]
    key = rep_of[stab.astype(np.int64) * order + t]  # (B, 8, G): transform of slot i under g
    key |= (cid.astype(np.int64) + 1)[:, :, None] << bits
    key[cid < 0] = 0
    flat = key.reshape(b, 8 * order)
    alive = np.ones((b, order), bool)
    best = np.empty((b, 8), np.int64)
    top = np.iinfo(np.int64).max
    for j in range(8):  # lexicographic: narrow the elements reaching the minimum slot by slot
        col = flat[:, src[j]]  # (B, G): key at image slot j
        smallest = np.where(alive, col, top).min(axis=1)
        alive &= col == smallest[:, None]
        best[:, j] = smallest
    return best, alive.argmax(axis=1).astype(np.int32), alive


def _chunk_rows(order: int) -> int:
    """Nodes per kernel call: (B, 8, |G|) int64 keys of about 16 MiB, so memory stays bounded."""
    return max(1, CHUNK_ELEMENTS // (8 * order))


def canonicalise_nodes(
    group, child_item: np.ndarray, child_transform: np.ndarray, child_stab: np.ndarray, reps: np.ndarray
) -> LevelCanon:
    """Canonical forms of inner nodes whose children are already canonical pointers.

    child_item: int32 (n, 8) canonical child item or -1; child_transform: int32 (n, 8) element
    index; child_stab: int32 (n, 8) stabilizer class of the child item (any value if empty);
    reps: int32 (S, |G|) coset representatives of the child level's stabilizers.
    """
    n = child_item.shape[0]
    if n == 0:
        return empty_level(group, 8, np.uint32)
    order = group.order
    rep_of, src = _rep_table(group, reps), _slot_sources(group)
    chunk = _chunk_rows(order)
    # keys of (item + 1) << bits | transform: 32 bits each where the items allow (half the bytes)
    narrow = (int(child_item.max()) + 1) << max(1, (order - 1).bit_length()) < 1 << 32
    rows = np.empty((n, 8), np.uint32 if narrow else np.int64)
    g_star = np.empty(n, np.int32)
    alive = np.empty((n, (order + 7) // 8), np.uint8)
    for start in range(0, n, chunk):
        part = slice(start, min(start + chunk, n))
        rows[part], g_star[part], al = _canonical_chunk(
            child_item[part], child_transform[part], child_stab[part], rep_of, src, order
        )
        alive[part] = pack_alive(al)
    return _finish(group, rows, g_star, alive)
