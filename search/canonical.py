"""Canonical forms of a whole DAG level under a transform group (paper §3.3–§3.4, §4.1).

Notation (DESIGN §3): a pointer (c, T) denotes the subtree T(c) of canonical item c. Two
pointers (c, T1), (c, T2) are the same geometry iff T1 ∈ T2·Stab(c), so each pointer transform
is reduced to a fixed representative of its left coset T·Stab(c) (the smallest element index
in it). Applying g ∈ G to a node moves the child in slot i to slot g(i) with transform g∘T_i.
The canonical form of a node is the lexicographically smallest of its |G| images; two nodes
are equivalent iff their canonical forms are equal, so the node count of a level is the number
of G-orbits of its subtrees, independent of which member is kept.

Cost: the images are compared slot by slot over (item, element) pairs, and only the elements
still reaching the smallest image so far stay (:func:`search.level_kernels.smallest_images`,
compiled). An empty child (or empty octant byte) has key 0 whatever the element, so the first
slots, where some image is empty, settle from the item's occupancy byte alone: a per-group table
of 256 entries gives the elements left after them (:func:`_empty_prefixes`). Those are few when
the group is large (for the affine group of order 1344 about 70 of the 1344 per node), and every
later slot keeps only the elements reaching that slot's minimum, usually a coset of a small
stabilizer; so the work per item is far below the 8·|G| keys of comparing every image whole.
Items go in chunks of CHUNK_ITEMS, so memory is bounded whatever the scene. A compiled kernel
and not numpy or JAX: per item the work is a few dozen keys and comparisons, which numpy pays
for in passes over whole arrays (bunny 2048³ S+A: 0.7 s in numpy form) and XLA:CPU no faster
(1.3 s against 5.3 s with compilation, measured when this was numpy); the ahead-of-time build
keeps a cold build free of numba's and JAX's imports.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from search.compiled import kernel
from search.distinct_rows import distinct_rows
from search.stabilizers import Stabilizers

CHUNK_ITEMS = 1 << 17  # items per kernel call (their keys' inputs: ~30 MiB)


@dataclass(frozen=True)
class LevelCanon:
    """Result of canonicalising the items of one level.

    item: int32 (n,) canonical item of each input item; transform: int32 (n,) group element
    index T with input = T(canonical); canon: (m, w) the canonical forms, compared as rows
    (uint64 (m, 1) leaf masks; for nodes the pointer keys of :func:`_node_keys`, uint32 or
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
    So the identity is stored whenever the coset holds it. Uses the composition table, rows of
    the members of H only: |H|·|G| per stabilizer, not |G|² (at order 1344 a level has ~150).
    """
    table = group.table
    inv_p = group.inverse  # column P of table[h][inv_p] is h∘P⁻¹
    out = np.empty((stabs.shape[0], group.order), np.int32)
    for s, mask in enumerate(stabs):  # one per distinct stabilizer
        first_t = table[np.flatnonzero(mask)][:, inv_p].min(axis=0)
        out[s] = group.inverse[first_t]
    return out


def _distinct_packed(bits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Number the distinct rows of uint8 (m, w) packed masks in the order of their bytes:
    (first row of each, int64 (m,) ids)."""
    m, w = bits.shape
    if w <= 8:  # up to 64 elements: as big-endian integers, which sort as their bytes, and fast
        words = np.zeros((m, 8), np.uint8)
        words[:, :w] = bits
        keys = words.view(">u8").ravel()
    else:
        keys = np.ascontiguousarray(bits).view(np.dtype((np.void, w))).ravel()
    _, first, ids = np.unique(keys, return_index=True, return_inverse=True)
    return first, ids.ravel()


def _distinct_masks(masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Number the distinct rows of bool (m, |G|) masks: (first row of each, int64 (m,) ids)."""
    return _distinct_packed(np.packbits(masks, axis=1))


def _ranges(start: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ranges start[k] .. start[k] + count[k] - 1 one after the other: (owner k, value),
    int64 (sum(count),) each."""
    owner = np.repeat(np.arange(count.shape[0]), count)
    value = np.arange(owner.shape[0]) + (start - (np.cumsum(count) - count))[owner]
    return owner, value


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
    # few), not per item, and only the members of Stab(K), not all |G| elements: (pairs, |G|)
    # index arrays would dwarf the level itself at order 1344
    pairs, pair_of = np.unique(canon.stab_id.astype(np.int64) * order + t_first, return_inverse=True)
    s_pair, t_pair = pairs // order, pairs % order
    s_of, h_of = np.nonzero(canon.stabs)  # the members of each stabilizer, ascending
    start = np.searchsorted(s_of, np.arange(canon.stabs.shape[0]))
    size = np.bincount(s_of, minlength=canon.stabs.shape[0])
    pair, at = _ranges(start[s_pair], size[s_pair])
    conj = table[table[t_pair[pair], h_of[at]], inv[t_pair[pair]]]  # T_f∘h∘T_f⁻¹
    masks = np.zeros((pairs.shape[0], order), bool)
    masks[pair, conj] = True
    stab_first, stab_of_pair = _distinct_masks(masks)
    return LevelCanon(
        item=canon.item,
        canon=canon.canon,
        transform=transform,
        stab_id=stab_of_pair[pair_of.ravel()].astype(np.int32),
        stabs=masks[stab_first],
        first=canon.first,
    )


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


class _ChunkStabilizers:
    """The stabilizers of a call's items, gathered chunk by chunk: each chunk's packed masks
    (as many as its items) are numbered there and only its distinct ones kept, so a call holds
    int32 (n,) ids and a few masks rather than |G| bits per item (168 bytes at order 1344)."""

    def __init__(self, n: int):
        self.of = np.empty(n, np.int32)  # per item: a row of ``masks()``
        self._masks: list[np.ndarray] = []
        self._count = 0

    def add(self, part: slice, bits: np.ndarray) -> None:
        """The stabilizers of items ``part``, packed uint8 (B, ceil(|G| / 8))."""
        first, local = _distinct_packed(bits)
        self.of[part] = local + self._count
        self._count += first.shape[0]
        self._masks.append(bits[first])

    def masks(self) -> np.ndarray:
        return np.concatenate(self._masks)


def _finish(group, canon_rows: np.ndarray, g_star: np.ndarray, stabs: _ChunkStabilizers) -> LevelCanon:
    """Number canonical forms (rows of any dtype) and their stabilizers; ``stabs``: the
    stabilizer of each row's canonical form."""
    rows = np.ascontiguousarray(canon_rows)
    first, item = distinct_rows(rows)
    # the forms' distinct stabilizers, numbered by their packed bits (the order of _distinct_masks)
    used, local = np.unique(stabs.of[first], return_inverse=True)
    bits = stabs.masks()[used]
    stab_first, stab_of_used = _distinct_packed(bits)
    return LevelCanon(
        item=item,
        canon=rows[first],
        transform=group.inverse[g_star].astype(np.int32),
        stab_id=stab_of_used[local.ravel()].astype(np.int32),
        stabs=np.unpackbits(bits[stab_first], axis=1, count=group.order).astype(bool),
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


def _chunks(n: int) -> list[slice]:
    """Consecutive slices of at most CHUNK_ITEMS of n items (one empty slice if n is 0)."""
    return [slice(a, min(a + CHUNK_ITEMS, n)) for a in range(0, max(n, 1), CHUNK_ITEMS)]


def _empty_prefixes(group, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the occupancy of an item alone settles of its smallest image: for each occupancy
    byte m (bit i set: slot i is not empty), compared at image ``positions`` in this order.

    An empty slot's key is 0 under every element and any other key is larger, so while some
    image of the item is empty at the next position the smallest image is too, and only the
    elements whose image is empty there stay. Returns ``depth`` int64 (256,): the positions so
    settled; ``start`` int64 (257,) and ``members`` int64 (start[256],): the elements left
    after them, members[start[m] : start[m + 1]] ascending. 256 × |G| work, once per call.
    """
    masks = 1 << group.n  # occupancy bytes: 256 for octants, 16 for quadrants
    values = np.arange(masks)
    run = np.zeros(masks, np.int64)  # leading empty positions of an image occupancy byte
    empty = np.ones(masks, bool)
    for p in positions:
        empty &= ((values >> p) & 1) == 0
        run += empty
    lead = run[group.byte_images()]  # (|G|, 2^n): byte_images[g, m] is the image occupancy
    depth = lead.max(axis=0)
    occ, members = np.nonzero((lead == depth).T)  # by occupancy, then element ascending
    start = np.zeros(masks + 1, np.int64)
    start[1:] = np.cumsum(np.bincount(occ, minlength=masks))
    return depth, start, members.astype(np.int64)


def _smallest_images(group, occupancy: np.ndarray, positions: np.ndarray, prefixes, keys: tuple):
    """Lexicographically smallest image of each item under every group element, comparing
    image positions in the order ``positions`` (int (S,)).

    occupancy: uint8 (n,) occupancy bytes; prefixes: :func:`_empty_prefixes` of ``positions``;
    keys: (values int64, base int64 (n·S,), steps int32, offset int32 (n·S,), extra int64
    (n·S,)), the image keys as :func:`search.level_kernels.smallest_images` reads them (0 for
    an empty slot, else positive). Returns the smallest image's keys int64 (n, S) by image
    position, g* int32 (n,) (the first element reaching it) and the stabilizer of that image,
    packed uint8 (n, ceil(|G| / 8)) as by ``np.packbits``: the elements reaching the minimum
    are A = Stab(K)∘g*, so Stab(K) = {a∘g*⁻¹ : a ∈ A}.
    """
    n, order, slots = occupancy.shape[0], group.order, group.n
    depth, start, members = prefixes
    best = np.zeros((n, slots), np.int64)
    g_star = np.zeros(n, np.int32)
    stab = np.zeros((n, (order + 7) // 8), np.uint8)
    kernel("smallest_images")(
        np.ascontiguousarray(occupancy, np.uint8), np.asarray(positions, np.int64), depth, start, members,
        *_group_tables(group), *keys, best, g_star, stab,
    )  # fmt: skip
    return best, g_star, stab


@functools.lru_cache(maxsize=8)
def _group_tables(group) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The group as the kernel reads it, made once per group (not per chunk): int64 (|G|·S,)
    [g·S + j] = g⁻¹(j), the source slot of image position j; the composition table int32
    (|G|·|G|,) [a·|G| + b] = a∘b; the inverses int32 (|G|,)."""
    inv_perm = np.argsort(group.perms, axis=1).astype(np.int64).ravel()
    return inv_perm, np.ascontiguousarray(group.table, np.int32).ravel(), np.ascontiguousarray(group.inverse, np.int32)


def _occupancy(nonempty: np.ndarray) -> np.ndarray:
    """Occupancy bytes of bool (n, k) non-empty slots, k <= 8: uint8 (n,), bit i = slot i."""
    return np.packbits(nonempty, axis=1, bitorder="little")[:, 0]


def canonicalise_leaves(group, leaves: np.ndarray) -> LevelCanon:
    """Canonical forms of 4³ leaves (uint64 (n,)): the smallest of their |G| images.

    The image under g holds at byte g(k) the byte k mapped by g; as a number its bytes compare
    from the highest, so images are compared position by position from 7 down to 0."""
    n = leaves.shape[0]
    if n == 0:
        return empty_level(group, 1, np.uint64)
    octants = np.ascontiguousarray(leaves, dtype="<u8").view(np.uint8).reshape(n, 8)
    positions = np.arange(7, -1, -1)
    prefixes = _empty_prefixes(group, positions)
    occupancy = _occupancy(octants != 0)
    best = np.empty(n, np.uint64)
    g_star = np.empty(n, np.int32)
    stabs = _ChunkStabilizers(n)
    for part in _chunks(n):
        keys_in = _leaf_keys(group, octants[part])
        keys, g_star[part], bits = _smallest_images(group, occupancy[part], positions, prefixes, keys_in)
        stabs.add(part, bits)
        # byte j of the image at bits 8j..8j+7
        best[part] = (keys.astype(np.uint64) << (np.uint64(8) * np.arange(8, dtype=np.uint64))).sum(
            axis=1, dtype=np.uint64
        )
    return _finish(group, best[:, None], g_star, stabs)


def canonicalise_masks(group, masks: np.ndarray) -> LevelCanon:
    """Canonical forms of leaves that are one slot mask each (bit i = slot i; uint8 (n,), the
    2×2 leaves of a quadtree under a group of n = 4 quadrant permutations, or 2³ bytes): the
    smallest of their |G| images ``group.byte_images()[g, mask]`` as numbers.

    The same search as the nodes (:func:`_smallest_images`), with a slot's key its bit (0 =
    empty, 1 = set) and image positions compared from the highest bit down; canon is uint8
    (m, 1) of the smallest images."""
    n, slots = masks.shape[0], group.n
    if n == 0:
        return empty_level(group, 1, np.uint8)
    masks = np.asarray(masks).astype(np.uint8)
    positions = np.arange(slots - 1, -1, -1)
    prefixes = _empty_prefixes(group, positions)
    best = np.empty(n, np.uint8)
    g_star = np.empty(n, np.int32)
    stabs = _ChunkStabilizers(n)
    values, steps = np.arange(2, dtype=np.int64), np.zeros(group.order, np.int32)  # a slot's key: its bit
    for part in _chunks(n):
        bit = ((masks[part, None].astype(np.int64) >> np.arange(slots)) & 1).ravel()
        zero = np.zeros(bit.shape[0], np.int32)
        keys_in = (values, bit, steps, zero, zero.astype(np.int64))
        keys, g_star[part], bits = _smallest_images(group, masks[part], positions, prefixes, keys_in)
        stabs.add(part, bits)
        best[part] = (keys << np.arange(slots)).sum(axis=1).astype(np.uint8)
    return _finish(group, best[:, None], g_star, stabs)


def _leaf_keys(group, octants: np.ndarray) -> tuple:
    """The image keys of leaves for :func:`_smallest_images`: at an image position the byte of
    the source octant mapped by the element (0 stays 0). octants: uint8 (B, 8) leaf bytes."""
    byte_images = group.byte_images().astype(np.int64).ravel()  # [g·256 + b]
    steps = np.arange(group.order, dtype=np.int32) * 256
    zero = np.zeros(octants.size, np.int32)
    return byte_images, octants.astype(np.int64).ravel(), steps, zero, zero.astype(np.int64)


def _node_keys(group, cid, t, stab, reps) -> tuple:
    """The image keys of nodes for :func:`_smallest_images`: the pointer of a slot under g, as
    one key ``(item + 1) << bits | transform`` (0 = empty), which orders pointers as the (item,
    transform) pairs, so an image is compared as 8 keys. cid, t, stab: int32 (B, 8) child
    canonical item (-1 = empty), transform index, stabilizer class; reps: int32 (S, |G|) coset
    representatives. The pointer (c, T) seen through g is (c, rep(g∘T)).
    """
    order = group.order
    bits = max(1, (order - 1).bit_length())
    cid = cid.ravel()
    empty = cid < 0
    item_key = np.where(empty, 0, (cid.astype(np.int64) + 1) << bits)  # int64 (B·slots,)
    # an empty slot reads an appended row of zeros instead of its stabilizer's: key 0, no mask
    values = np.concatenate([reps.ravel(), np.zeros(order, reps.dtype)]).astype(np.int64)
    row = np.where(empty, values.shape[0] - order, stab.ravel().astype(np.int64) * order)
    return values, row, _group_tables(group)[1], np.ascontiguousarray(t, np.int32).ravel(), item_key


def canonicalise_nodes(
    group, child_item: np.ndarray, child_transform: np.ndarray, child_stab: np.ndarray, reps: np.ndarray
) -> LevelCanon:
    """Canonical forms of inner nodes whose children are already canonical pointers.

    child_item: int32 (n, 8) canonical child item or -1; child_transform: int32 (n, 8) element
    index; child_stab: int32 (n, 8) stabilizer class of the child item (any value if empty);
    reps: int32 (S, |G|) coset representatives of the child level's stabilizers.
    """
    n, slots = child_item.shape[0], group.n
    if n == 0:
        return empty_level(group, slots, np.uint32)
    order = group.order
    positions = np.arange(slots)
    prefixes = _empty_prefixes(group, positions)
    occupancy = _occupancy(child_item >= 0)
    # keys of (item + 1) << bits | transform: 32 bits each where the items allow (half the bytes)
    narrow = (int(child_item.max()) + 1) << max(1, (order - 1).bit_length()) < 1 << 32
    rows = np.empty((n, slots), np.uint32 if narrow else np.int64)
    g_star = np.empty(n, np.int32)
    stabs = _ChunkStabilizers(n)
    for part in _chunks(n):
        keys_in = _node_keys(group, child_item[part], child_transform[part], child_stab[part], reps)
        rows[part], g_star[part], bits = _smallest_images(group, occupancy[part], positions, prefixes, keys_in)
        stabs.add(part, bits)
    return _finish(group, rows, g_star, stabs)
