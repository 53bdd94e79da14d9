"""Canonical forms under all 8! octant permutations, without enumerating the whole group (§4.1).

The generic kernel of :mod:`search.canonical` compares all |G| images of every item, which for
|G| = 40320 would be ~10^9 images per level. Two facts keep the full symmetric group tractable:

1. **Sort first.** Images are compared slot by slot with the child item (or, for leaves, the
   byte's popcount) as the leading key, and any permutation may reorder the slots, so the
   smallest image has its children sorted by item. Only the permutations that sort the
   children are candidates: for each item, the sorting permutation σ0 followed by any
   permutation within the runs of equal children. That is ∏ m! candidates for multiplicities
   m (e.g. 720 for a node with six empty children and two distinct ones), computed in batches
   of items sharing the same run structure. This is the "cluster by the multiset of child
   items" strategy: items with different multisets can never match.
2. **Coset representatives by a stabilizer chain.** Child transforms are reduced modulo the
   child's stabilizer H to the smallest-rank element of T·H, found greedily point by point
   with the orbits and transversals of the point stabilizers H ⊇ H_0 ⊇ H_01 ⊇ ... (Sims), in
   O(36) steps per T instead of |H|.

Element indices of the group ``all`` are Lehmer ranks (its elements are sorted by rank).
Cost per level: Σ over items of ∏ m! candidate images × 8 slots; memory bounded by the batch.
"""

from __future__ import annotations

import itertools
from functools import cache, lru_cache

import numpy as np

from groups import lehmer_rank as _lehmer_rank_slow
from groups import lehmer_unrank
from search.canonical import LevelCanon, empty_level
from search.distinct_rows import sorted_distinct

ORDER = 40320
BATCH_PAIRS = 1 << 18  # (item, candidate) pairs per batch
_RNG_HASH = np.random.default_rng(0x5EED).integers(1, 2**63, size=ORDER, dtype=np.int64)


@lru_cache(maxsize=1)
def _rank_lookup() -> np.ndarray:
    """Lehmer rank of every permutation of 8 by its 24-bit code Σ p[i] << 3i: int32 (2^24,)
    (64 MiB, built once), ten times faster than counting inversions."""
    perms = lehmer_unrank(np.arange(ORDER), 8).astype(np.int64)
    table = np.full(1 << 24, -1, np.int32)
    table[(perms << (3 * np.arange(8))).sum(axis=1)] = np.arange(ORDER, dtype=np.int32)
    return table


def lehmer_rank(perms: np.ndarray) -> np.ndarray:
    """Lehmer ranks of permutations of 8: int (..., 8) -> int32 (...).

    The 8 entries are packed as bytes into one uint64 and squeezed to 3 bits each."""
    p = np.asarray(perms)
    if p.shape[-1] != 8:
        return _lehmer_rank_slow(p)
    x = np.ascontiguousarray(p, dtype=np.uint8).view("<u8")[..., 0]
    code = x & np.uint64(0x7)
    for i in range(1, 8):
        code |= (x >> np.uint64(5 * i)) & np.uint64(0x7 << (3 * i))
    return _rank_lookup()[code.astype(np.int64)]


@cache
def _run_permutations(starts_mask: int) -> np.ndarray:
    """Permutations of 8 positions within runs: int8 (∏ m!, 8). Bit p of ``starts_mask`` set =
    a run starts at position p (bit 0 always)."""
    starts = [p for p in range(8) if starts_mask >> p & 1] + [8]
    runs = [range(a, b) for a, b in itertools.pairwise(starts)]
    rows = [
        sum((list(p) for p in combo), []) for combo in itertools.product(*(itertools.permutations(r) for r in runs))
    ]
    return np.array(rows, np.int8)


def _run_starts(sorted_keys: np.ndarray) -> np.ndarray:
    """Run-start bitmask of each row of sorted keys (n, 8) -> int64 (n,)."""
    change = np.ones(sorted_keys.shape, bool)
    change[:, 1:] = sorted_keys[:, 1:] != sorted_keys[:, :-1]
    return (change.astype(np.int64) << np.arange(8)).sum(axis=1)


def _candidates(sigma0: np.ndarray, betas: np.ndarray) -> np.ndarray:
    """π = β∘σ0 for every row and run permutation: int8 (r, b, 8), π[k] = β[σ0[k]]."""
    return betas[:, sigma0].transpose(1, 0, 2)


def _batches(starts: np.ndarray):
    """Yield (rows, run permutations) batches of items that share a run structure."""
    for mask in sorted_distinct(starts):
        rows = np.flatnonzero(starts == mask)
        betas = _run_permutations(int(mask))
        step = max(1, BATCH_PAIRS // betas.shape[0])
        for i in range(0, rows.shape[0], step):
            yield rows[i : i + step], betas


def _stabilizer_hashes(stab_rank: np.ndarray, owner: np.ndarray, n: int) -> np.ndarray:
    """Order-independent 64-bit hash of each item's stabilizer (set of ranks)."""
    out = np.zeros(n, np.int64)
    np.add.at(out, owner, _RNG_HASH[stab_rank])
    return out


class _Collector:
    """Gathers per-item results of the batches and numbers canonical forms and stabilizers."""

    def __init__(self, n: int, width: int, dtype):
        self.rows = np.zeros((n, width), dtype)
        self.g_star = np.zeros(n, np.int64)
        self.stab_hash = np.zeros(n, np.int64)
        self.stab_parts: list[tuple[np.ndarray, np.ndarray]] = []

    def add(self, rows: np.ndarray, canon: np.ndarray, pi: np.ndarray, alive: np.ndarray) -> None:
        """canon: (r, width) canonical rows; pi: int8 (r, b, 8) candidates; alive: bool (r, b)."""
        first = alive.argmax(axis=1)
        local = np.arange(rows.shape[0])
        star = pi[local, first].astype(np.int64)  # (r, 8)
        self.rows[rows] = canon
        self.g_star[rows] = lehmer_rank(star)
        # Stab(K) = {a∘π*⁻¹ : a alive}: (a∘π*⁻¹)[i] = a[π*⁻¹[i]].
        r_idx, b_idx = np.nonzero(alive)
        star_inv = np.argsort(star, axis=1)
        stab = np.take_along_axis(pi[r_idx, b_idx].astype(np.int64), star_inv[r_idx], axis=1)
        ranks = lehmer_rank(stab)
        self.stab_hash[rows] = _stabilizer_hashes(ranks, r_idx, rows.shape[0])
        self.stab_parts.append((rows[r_idx], ranks))

    def finish(self, group) -> LevelCanon:
        rows = np.ascontiguousarray(self.rows)
        packed = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
        _, first, item = np.unique(packed, return_index=True, return_inverse=True)
        _, stab_first, stab_id = np.unique(self.stab_hash[first], return_index=True, return_inverse=True)
        owners = np.concatenate([o for o, _ in self.stab_parts])
        ranks = np.concatenate([r for _, r in self.stab_parts])
        by_owner = np.argsort(owners, kind="stable")
        owners, ranks = owners[by_owner], ranks[by_owner]
        wanted = first[stab_first]
        lo, hi = np.searchsorted(owners, wanted), np.searchsorted(owners, wanted, side="right")
        sets = [np.sort(ranks[a:b]).astype(np.int32) for a, b in zip(lo, hi, strict=True)]  # per distinct stab
        return LevelCanon(
            item=item.astype(np.int32).ravel(),
            canon=rows[first],
            transform=group.inverse[self.g_star].astype(np.int32),
            stab_id=stab_id.astype(np.int32).ravel(),
            stabs=None,
            first=first.astype(np.int64),
            stab_sets=tuple(sets),
        )


def canonicalise_leaves_symmetric(group, leaves: np.ndarray) -> LevelCanon:
    """Canonical 4³ leaves under all 8! permutations: the image with the smallest bytes in
    position order, which has byte popcounts ascending. Returns LevelCanon with uint64 canon."""
    n = leaves.shape[0]
    if n == 0:
        return empty_level(group, 1, np.uint64)
    b = leaves.astype("<u8").view(np.uint8).reshape(n, 8)
    bits = np.unpackbits(b[:, :, None], axis=2, bitorder="little").astype(bool)  # (n, 8 bytes, 8 bits)
    pop = bits.sum(axis=2)
    order = np.argsort(pop, axis=1, kind="stable")
    sigma0 = np.argsort(order, axis=1).astype(np.int8)  # slot k -> sorted position
    starts = _run_starts(np.take_along_axis(pop, order, axis=1))
    out = _Collector(n, 1, np.uint64)
    weights = np.uint64(1) << (np.uint64(8) * (7 - np.arange(8, dtype=np.uint64)))
    for rows, betas in _batches(starts):
        pi = _candidates(sigma0[rows], betas)  # (r, c, 8)
        inv = np.argsort(pi, axis=2)  # image slot a holds source slot inv[a]
        r = np.arange(rows.shape[0])[:, None, None, None]
        img = bits[rows][r, inv[:, :, :, None], inv[:, :, None, :]]  # (r, c, 8, 8)
        img_bytes = np.packbits(img, axis=3, bitorder="little")[..., 0].astype(np.uint64)  # (r, c, 8)
        key = (img_bytes * weights).sum(axis=2, dtype=np.uint64)  # position 0 most significant
        best = key.min(axis=1)
        alive = key == best[:, None]
        canon_bytes = img_bytes[np.arange(rows.shape[0]), alive.argmax(axis=1)].astype(np.uint8)
        canon = np.ascontiguousarray(canon_bytes).view("<u8").astype(np.uint64)
        out.add(rows, canon, pi, alive)
    return out.finish(group)


class StabilizerChain:
    """Orbits and transversals of the point stabilizers of a subgroup H of S_8, for smallest-
    rank coset representatives of T·H (Sims). H is given by its elements (int (h, 8))."""

    def __init__(self, elements: np.ndarray):
        self.levels = []  # per base point i: (orbit points (k,), transversal perms (k, 8))
        h = np.asarray(elements, np.int64)
        for i in range(8):
            points, first = np.unique(h[:, i], return_index=True)
            self.levels.append((points, h[first]))
            h = h[h[:, i] == i]

    def representatives(self, t: np.ndarray) -> np.ndarray:
        """Smallest-rank element of t·H for each permutation t, int (m, 8) -> int64 (m, 8)."""
        m = t.shape[0]
        g = np.broadcast_to(np.arange(8), (m, 8)).copy()
        rows = np.arange(m)
        for points, trans in self.levels:
            if points.shape[0] == 1:
                continue
            key = t[rows[:, None], g[:, points]]  # (m, k): value T[g[x]] for each orbit point x
            choice = key.argmin(axis=1)
            g = np.take_along_axis(g, trans[choice], axis=1)  # g ∘ u_x
        return np.take_along_axis(t, g, axis=1)


def coset_table(group, stab_sets) -> np.ndarray:
    """rep[s, T] for all T (by rank) and each stabilizer (sorted rank arrays): int32 (s, 40320)."""
    all_perms = group.perms.astype(np.int64)
    out = np.empty((len(stab_sets), ORDER), np.int32)
    for s, members in enumerate(stab_sets):  # one per distinct stabilizer
        if members.shape[0] == 1:
            out[s] = np.arange(ORDER)
        else:
            out[s] = lehmer_rank(StabilizerChain(all_perms[members]).representatives(all_perms))
    return out


def canonicalise_nodes_symmetric(group, child_item, child_transform, child_stab, reps) -> LevelCanon:
    """Canonical inner nodes under all 8! permutations (children already canonical pointers).

    child_item: int32 (n, 8) (-1 = empty); child_transform: int32 (n, 8) ranks; child_stab:
    int32 (n, 8); reps: int32 (s, 40320) coset representatives of the child level."""
    n = child_item.shape[0]
    if n == 0:
        return empty_level(group, 16, np.int32)
    perms = group.perms
    order = np.argsort(child_item, axis=1, kind="stable")
    sigma0 = np.argsort(order, axis=1).astype(np.int8)
    sorted_items = np.take_along_axis(child_item, order, axis=1)
    starts = _run_starts(sorted_items)
    out = _Collector(n, 16, np.int32)
    for rows, betas in _batches(starts):
        pi = _candidates(sigma0[rows], betas)  # int8 (r, c, 8)
        r, c = pi.shape[:2]
        t_perm = perms[child_transform[rows]].astype(np.int32)  # (r, 8 slots, 8)
        # (π∘T_k)[i] = π[T_k[i]] for every candidate and slot, gathered from the flat π array.
        base = (np.arange(r * c, dtype=np.int32) * 8).reshape(r, c, 1, 1)
        composed = np.take(pi.reshape(-1), base + t_perm[:, None, :, :])  # int8 (r, c, 8, 8)
        rank = lehmer_rank(composed)
        rep = reps[child_stab[rows][:, None, :], rank]  # (r, c, 8)
        rep = np.where(child_item[rows][:, None, :] < 0, 0, rep)
        img = np.zeros((r, c, 8), np.int32)
        np.put_along_axis(img, pi.astype(np.intp), rep, axis=2)  # slot k's pointer lands at position π[k]
        alive = np.ones((r, c), bool)
        for pos in range(8):
            key = np.where(alive, img[:, :, pos], np.iinfo(np.int32).max)
            alive &= img[:, :, pos] == key.min(axis=1, keepdims=True)
        best = img[np.arange(r), alive.argmax(axis=1)]
        canon = np.empty((r, 16), np.int32)
        canon[:, 0::2] = sorted_items[rows]
        canon[:, 1::2] = best
        out.add(rows, canon, pi, alive)
    return out.finish(group)
