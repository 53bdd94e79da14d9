"""The paper's 16-bit encoding of (transform-aware) DAGs (§5; DESIGN §5), as words.

Layout of one level (levels are stored bottom-up, 3 .. root; leaves are 8-byte uint64)::

    node    = header, pointer_0, pointer_1, ...      (uint16 words, children in octant order)
    header  = Σ_i code_i << 2i                        code: 00 empty, 01/10/11 = 1/2/3 words
    pointer = value in 1..3 words, least significant word first

The index in a pointer is the child's **word offset** in its level's stream (the leaf index for
pointers to leaves), so Algorithm 1 finds child n with two popcounts on the header.

Pointer value (``base``): v = index; when the pointer has a transform, v = v<<3 | perm (if axis
permutations are on), v = v<<3 | sym (if mirrors are on); when any transform type is on,
v = v<<1 | has_transform. Example: index 5, sym 3, S only -> ((5<<3 | 3)<<1 | 1) = 87, 1 word.

Translations (S+A+T, §4.2): a pointer to a child at level L <= the translation level N also
carries an offset t = (tx, ty, tz), each in [-(2^L-1), 2^L-1]: the child is translate(T(item), t)
in the parent's slot frame. In ``base`` the offset follows sym as tz, ty, tx in L+1 bits each,
stored as t + 2^L (tx least significant), and an offset alone sets has_transform. Example:
index 5, perm 1, sym 3, L = 2, t = (1, -2, 3) -> v = 339883 (19 bits, 2 words):

    ((((((5<<3 | 1)<<3 | 3)<<3 | 3+4)<<3 | -2+4)<<3 | 1+4)<<1 | 1)

In ``tables+huffman`` the type gains ``<<3 | nonzero-axis mask`` (bit 0 = x) at those levels,
the alphabet has 48·8 = 384 values at every level, and the non-zero components follow the
index, x first (most significant): v = (((index<<(L+1) | tx+2^L) ...)<<code_bits | code.
Levels above N carry no offset fields.

``tables`` (§5.2): per level, the distinct pointers are visited by descending reference count;
each is stored inline as ``v<<1`` in >= 2 words or as an index into a per-level table of 64-bit
entries (1 word while the table has <= 65535 entries, else ``index<<1 | 1``), whichever is
cheaper by ``refs·index_words + 4 < refs·inline_words``; a pointer of > 3 words inline must go
into the table. ``tables+huffman`` (§5.1) replaces the perm/sym bits and the flag by a
length-limited Huffman code of the pointer type (perm<<3 | sym) built per level over all type
values (zero frequencies included), frequencies counted over distinct pointers, stored LSB-first
below the index: v = index<<code_bits | code.

Before encoding, each level is ordered by descending reference count from the (already
ordered) parent level, top-down; unreferenced items are dropped. Ties matter (they move word
offsets across 16-bit boundaries): we replay the authors' unstable ``std::sort`` on their
construction order, so that sizes agree byte for byte (:func:`construction_order`,
:mod:`tsvdag._stdsort`).

Size = 2·words + 8·leaves + 8·table entries.

``ssvdag`` is the baseline encoding of Villanueva et al. 2016 for mirror-only structures: the
same 16-bit headers, pointers ``index<<3 | mirror`` in one word if they fit in 16 bits, else two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tsvdag.dag import EMPTY, SVDAG, level_bar
from tsvdag.errors import TsvdagInputError

CONFIGS = ("base", "tables", "tables+huffman", "ssvdag", "svdag32")
HUFFMAN_LIMIT = 16
TABLE_ENTRY_WORDS = 4
MAX_ONE_WORD_TABLE = 65535


def bit_width(v: np.ndarray) -> np.ndarray:
    """Number of significant bits of non-negative int64 values, int64 (...); 0 for 0."""
    x = np.asarray(v, np.int64).copy()
    n = np.zeros(x.shape, np.int64)
    for shift in (32, 16, 8, 4, 2, 1):
        high = x >> shift
        big = high > 0
        n += shift * big
        x = np.where(big, high, x)
    return n + (x > 0)


def words_of(v: np.ndarray, minimum: int = 1) -> np.ndarray:
    return np.maximum(minimum, (bit_width(v) + 15) // 16)


@dataclass(frozen=True)
class Pointers:
    """A structure to encode, as cube-transform pointers.

    leaves: uint64 (n_2,); child_item: per level 3..N int32 (n_L, 8) (EMPTY = -1);
    child_tid: per level int64 (n_L, 8) cube transform ids (sym | perm<<3), 0 where none;
    symmetry / axis: which transform types the structure uses; root_tid: the root's id.
    """

    resolution: int
    leaves: np.ndarray
    child_item: tuple[np.ndarray, ...]
    child_tid: tuple[np.ndarray, ...]
    symmetry: bool
    axis: bool
    root_tid: int = 0
    leaf_bytes: np.ndarray | None = None  # uint64 (n_2, 8): canonical 2³ byte of each octant
    perm8: bool = False  # transforms are any of the 8! octant permutations, ids = Lehmer ranks
    source_index: tuple[np.ndarray, ...] | None = None  # per level 2..N: input index of each item
    translation: tuple[np.ndarray, ...] | None = None  # per level 3..N: int64 (n_L, 8, 3) (x, y, z) offsets
    translation_level: int = 0  # pointers to children at levels <= this carry an offset (§4.2)

    def child_translation_level(self, li: int) -> int:
        """Child level of node level ``li + 3`` if its pointers carry offsets, else 0."""
        return li + 2 if self.translation_level and li + 2 <= self.translation_level else 0


def _leaf_bytes(leaves: np.ndarray) -> np.ndarray:
    return leaves.astype("<u8").view(np.uint8).reshape(-1, 8).astype(np.uint64)


def pointers_of(structure) -> Pointers:
    """Adapt an SVDAG or a TransformDAG over a group of cube transforms."""
    if isinstance(structure, SVDAG):
        zeros = tuple(np.zeros(n.shape, np.int64) for n in structure.nodes)
        return Pointers(
            structure.resolution,
            structure.leaves,
            structure.nodes,
            zeros,
            False,
            False,
            leaf_bytes=_leaf_bytes(structure.leaves),
        )
    group = structure.group
    if group.id_kind == "lehmer" and group.n == 8:
        return _perm8_pointers(structure)
    if group.id_kind != "cube":
        raise TsvdagInputError(
            f"the 16-bit encoding stores cube transforms or octant permutations; group {group.name!r} "
            f"of order {group.order} is neither"
        )
    ids = group.ids.astype(np.int64)
    tids = tuple(
        np.where(c == EMPTY, 0, ids[t]) for c, t in zip(structure.child_item, structure.child_transform, strict=True)
    )
    from search.bytes import byte_table

    canonical = byte_table(group).canonical.astype(np.uint64)
    n_t = int(getattr(structure, "translation_level", 0) or 0)
    offsets = None
    if n_t:
        if not (np.any(ids & 7) and np.any(ids >> 3)):
            raise TsvdagInputError("translation pointers are encoded together with mirrors and axis permutations (S+A)")
        offsets = tuple(
            np.where((c == EMPTY)[..., None], 0, np.asarray(t, np.int64))
            for c, t in zip(structure.child_item, structure.translation, strict=True)
        )
        for li, t in enumerate(offsets):
            lt = li + 2
            limit = (1 << lt) - 1 if lt <= n_t else 0
            if t.size and np.abs(t).max() > limit:
                raise TsvdagInputError(
                    f"level {li + 3}: a child offset {int(np.abs(t).max())} exceeds {limit} "
                    f"(offsets lie in [-(2^L-1), 2^L-1] at child levels L <= {n_t}, 0 above)"
                )
    return Pointers(
        structure.resolution,
        structure.leaves,
        structure.child_item,
        tids,
        symmetry=bool(np.any(ids & 7)),
        axis=bool(np.any(ids >> 3)),
        root_tid=int(ids[structure.root_transform]),
        leaf_bytes=canonical[_leaf_bytes(structure.leaves).astype(np.intp)],
        source_index=structure.source_index,
        translation=offsets,
        translation_level=n_t,
    )


def _perm8_pointers(structure) -> Pointers:
    """Pointers of a DAG over octant permutations (ids = Lehmer ranks, 16 bits). The root is
    stored already transformed so that the root id is always the identity."""
    from search.bytes import byte_table
    from search.transform_ops import transform_leaves

    group = structure.group
    ranks = group.ids.astype(np.int64)
    items = list(structure.child_item)
    trans = [np.asarray(t, np.int64) for t in structure.child_transform]
    leaves = structure.leaves
    g = int(structure.root_transform)
    if g and items:  # slot π(i) of the root takes (c_i, π∘T_i)
        row, t = items[-1][0], trans[-1][0]
        new_row = np.full(8, EMPTY, np.int32)
        new_t = np.zeros(8, np.int64)
        new_row[group.perms[g].astype(np.int64)] = row
        new_t[group.perms[g].astype(np.int64)] = group.compose(np.full(8, g), t)
        items[-1], trans[-1] = new_row[None], new_t[None]
    elif g:
        leaves = transform_leaves(group, leaves, np.array([g]))
    tids = tuple(np.where(c == EMPTY, 0, ranks[t]) for c, t in zip(items, trans, strict=True))
    canonical = byte_table(group).canonical.astype(np.uint64)
    return Pointers(
        structure.resolution,
        leaves,
        tuple(items),
        tids,
        symmetry=False,
        axis=False,
        root_tid=0,
        leaf_bytes=canonical[_leaf_bytes(leaves).astype(np.intp)],
        perm8=True,
    )


def _tie_break(n: int) -> np.ndarray:
    """A fixed pseudo-random key per input position (splitmix64), uint64 (n,)."""
    z = np.arange(n, dtype=np.uint64) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def _hash_combine_rows(values: np.ndarray) -> np.ndarray:
    """boost-style ``hash_combine`` over each row (std::hash of an integer is the integer):
    uint64 (n, k) -> uint64 (n,), wrapping arithmetic as size_t does."""
    u = np.uint64
    seed = np.zeros(values.shape[0], u)
    with np.errstate(over="ignore"):
        for j in range(values.shape[1]):
            seed ^= values[:, j] + u(0x9E3779B9) + (seed << u(6)) + (seed >> u(2))
    return seed


def construction_order(p: Pointers) -> list[np.ndarray]:
    """Per level 2..N, the items in the order the authors' construction outputs them.

    Their search clusters the items of a level by a hash of the sorted child pointers (canonical
    2³ bytes for leaves, child handles for nodes, 0xFFFFFFFF for empty children) and numbers the
    kept items in (hash, input index) order. Encoding sorts each level by reference count
    *starting from this order*, so ties follow it. With translations (DESIGN §4) the levels
    2..N come out of the translation search in ascending input index, which is the stored
    order; the hash clusters start again at level N+1."""
    levels = [p.leaf_bytes] + list(p.child_item)
    orders = []
    handle = None
    for li, rows in enumerate(levels):
        if li <= p.translation_level - 1:
            order = np.arange(rows.shape[0])
        else:
            if li == 0:
                ptr = rows
            else:
                padded = np.append(handle, 0)  # a level with no items still has empty children above it
                ptr = np.where(
                    rows == EMPTY, np.uint64(0xFFFFFFFF), padded[np.where(rows == EMPTY, -1, rows)].astype(np.uint64)
                )
            seeds = _hash_combine_rows(np.sort(ptr.astype(np.uint64), axis=1))
            source = p.source_index[li] if p.source_index is not None else np.arange(rows.shape[0])
            order = np.lexsort((source, seeds))
        handle = np.empty(order.shape[0], np.int64)
        handle[order] = np.arange(order.shape[0])
        orders.append(order)
    return orders


def reference_order(p: Pointers) -> tuple[np.ndarray, list[np.ndarray]]:
    """Top-down reference-count order: (leaf order, node order per level 3..N-1 + [root]).

    Each order lists the kept input items of a level, most referenced first; ties as the
    authors' ``std::sort`` leaves them on their construction order (see :mod:`tsvdag._stdsort`)."""
    from tsvdag._stdsort import std_sort_desc

    top = len(p.child_item)
    if top == 0:
        return np.arange(p.leaves.shape[0]), []
    built = construction_order(p)
    orders: list[np.ndarray] = [np.zeros(0, np.int64)] * top
    orders[top - 1] = np.zeros(1, np.int64)
    leaf_order = None
    for li in range(top - 1, -1, -1):
        rows = p.child_item[li][orders[li]]
        n_child = p.leaves.shape[0] if li == 0 else p.child_item[li - 1].shape[0]
        refs = np.bincount(rows[rows != EMPTY], minlength=n_child)
        start = built[li]
        order = start[std_sort_desc(refs[start])]
        order = order[refs[order] > 0]
        if li == 0:
            leaf_order = order
        else:
            orders[li - 1] = order
    return leaf_order, orders


@dataclass(frozen=True)
class EncodedLevel:
    """One node level: words uint16 (W,), node_offsets int64 (n,) of the kept nodes in order,
    table uint64 (E,) of its child pointers, Huffman code lengths int64 (K,) (empty if none)."""

    words: np.ndarray
    node_offsets: np.ndarray
    table: np.ndarray
    code_lengths: np.ndarray


@dataclass(frozen=True)
class Encoded:
    """A structure in the 16-bit encoding: leaves uint64 (S,) in stored order and the node
    levels 3..N (bottom-up). ``config`` is one of CONFIGS."""

    resolution: int
    config: str
    symmetry: bool
    axis: bool
    root_tid: int
    leaves: np.ndarray
    levels: tuple[EncodedLevel, ...]
    perm8: bool = False  # transform ids are Lehmer ranks of octant permutations (method "all")
    translation_level: int = 0  # pointers to children at levels <= this carry offsets (S+A+T), 0: none

    @property
    def size_bytes(self) -> int:
        words = sum(int(lv.words.shape[0]) for lv in self.levels)
        entries = sum(int(lv.table.shape[0]) for lv in self.levels)
        return 2 * words + 8 * int(self.leaves.shape[0]) + 8 * entries


def _type_symbols(
    tid: np.ndarray, symmetry: bool, axis: bool, perm8: bool = False, off: np.ndarray | None = None, lt: int = 0
) -> tuple[np.ndarray, int]:
    """Huffman symbol of each pointer type and the alphabet size (all values, DESIGN §5).

    tid: int64 (k,) cube ids; off: int64 (k, 3) offsets of a structure with translations (None
    without). Symbol = perm<<3 | sym, then ``<<3 | nonzero-axis mask`` (bit 0 = x) at child
    levels lt <= the translation level; the alphabet has 6·8·8 values at every level then."""
    if perm8:
        return tid.astype(np.int64), 40320
    s = np.zeros(tid.shape, np.int64)
    k = 1
    if axis:
        s, k = tid >> 3, 6
    if symmetry:
        s, k = (s << 3) | (tid & 7), k * 8
    if off is not None:
        k *= 8
        if lt:
            mask = ((off != 0).astype(np.int64) << np.arange(3)).sum(axis=1)  # bit 0 = x
            s = (s << 3) | mask
    return s, k


def _values(index, tid, p: Pointers, config: str, lengths_codes=None, off=None, lt: int = 0) -> np.ndarray:
    """Pointer values before the table decision (int64 (k,)), DESIGN §5.

    off: int64 (k, 3) (x, y, z) child offsets (None without translations); lt: the child level
    when this level's pointers carry offsets, else 0. An offset component t is stored as
    t + 2^lt in lt + 1 bits."""
    v = index.astype(np.int64)
    if config == "tables+huffman":
        if lengths_codes is None:
            return v
        if lt:  # the non-zero components, x first (most significant)
            for a in range(3):
                nz = off[:, a] != 0
                v = np.where(nz, (v << (lt + 1)) | (off[:, a] + (1 << lt)), v)
        sym, (lengths, codes) = lengths_codes
        return (v << lengths[sym]) | codes[sym].astype(np.int64)
    if p.perm8:  # a 16-bit Lehmer rank instead of perm and mirror bits
        has = tid != 0
        return (np.where(has, (v << 16) | tid, v) << 1) | has
    if not (p.symmetry or p.axis or p.translation_level):
        return v
    has = tid != 0
    if lt:
        has = has | np.any(off != 0, axis=1)
    t = v.copy()
    if p.axis:
        t = (t << 3) | (tid >> 3)
    if p.symmetry:
        t = (t << 3) | (tid & 7)
    if lt:  # tz, ty, tx: x in the least significant field
        for a in (2, 1, 0):
            t = (t << (lt + 1)) | (off[:, a] + (1 << lt))
    return (np.where(has, t, v) << 1) | has


_KEY_BITS = 31  # distinct-pointer key = index << 31 | transform id (16 bits) | 3 x 5 offset bits


def _transform_key(tid: np.ndarray, off: np.ndarray | None) -> np.ndarray:
    """tid | (t + 16) << (16 + 5a) for the offset components a = x, y, z: int64 (k,)."""
    key = tid.astype(np.int64)
    if off is not None:
        for a in range(3):
            key = key | ((off[:, a] + 16) << (16 + 5 * a))
    return key


def _table_choice(refs: np.ndarray, inline_words: np.ndarray) -> np.ndarray:
    """Which distinct pointers (in visiting order) go into the table, bool (k,)."""
    must = inline_words > 3
    cost = np.where(must, np.iinfo(np.int64).max // 2, refs * inline_words)
    one_word = refs * 1 + TABLE_ENTRY_WORDS < cost
    in_first = np.cumsum(one_word) <= MAX_ONE_WORD_TABLE + 1
    two_word = refs * 2 + TABLE_ENTRY_WORDS < cost
    return np.where(in_first, one_word, two_word)


def encode(structure, config: str = "base", progress: bool = False) -> Encoded:
    """Encode an SVDAG or cube-group TransformDAG in the paper's 16-bit format; ``progress``:
    a bar over the levels on stderr."""
    return encode_many(structure, (config,), progress)[config]


def encode_many(structure, configs, progress: bool = False) -> dict[str, Encoded]:
    """:func:`encode` in each of ``configs``, sharing the work they have in common: the pointers
    and the reference-count order (a sequential sort, the costliest step) are computed once."""
    for config in configs:
        if config not in CONFIGS:
            raise TsvdagInputError(f"unknown encoding {config!r}; choose one of {', '.join(CONFIGS)}")
    p = pointers_of(structure)
    for config in configs:
        _check_config(p, config)
    out = {}
    with level_bar(progress, len(configs) * len(p.child_item) + 1, f"encode {'/'.join(configs)}") as bar:
        leaf_order, orders = reference_order(p)
        bar.update()  # the reference-count order costs about one level
        for config in configs:
            child_index = np.full(p.leaves.shape[0], -1, np.int64)
            child_index[leaf_order] = np.arange(leaf_order.shape[0])
            levels = []
            for li, order in enumerate(orders):
                levels.append(_encode_level(p, li, order, child_index, config))
                child_index = np.full(p.child_item[li].shape[0], -1, np.int64)
                child_index[order] = levels[-1].node_offsets
                bar.update()
            out[config] = Encoded(
                p.resolution,
                config,
                p.symmetry,
                p.axis,
                p.root_tid,
                p.leaves[leaf_order],
                tuple(levels),
                p.perm8,
                p.translation_level,
            )
    return out


def _check_config(p: Pointers, config: str) -> None:
    """Refuse an encoding that cannot hold the structure's transforms."""
    if config in ("ssvdag", "svdag32") and p.perm8:
        raise TsvdagInputError(
            f"the {config} encoding cannot store octant permutations: use base, tables or tables+huffman"
        )
    if config == "ssvdag" and p.axis:
        raise TsvdagInputError("the SSVDAG encoding stores mirrors only: use a mirror-only method (S, ssvdag)")
    if config == "svdag32" and (p.symmetry or p.axis):
        raise TsvdagInputError("the SVDAG32 encoding has no transforms: use --method svdag")


def _encode_level(p: Pointers, li: int, order: np.ndarray, child_index: np.ndarray, config: str) -> EncodedLevel:
    """Node level ``li + 3`` in its stored order ``order`` (int64 (n,) input items), its
    children numbered by ``child_index`` (int64 (n_child,): word offset or leaf index, -1 if
    dropped)."""
    rows = p.child_item[li][order]
    tids = p.child_tid[li][order]
    slot_node, slot = np.nonzero(rows != EMPTY)
    index = child_index[rows[slot_node, slot]]
    tid = tids[slot_node, slot]
    off = p.translation[li][order][slot_node, slot] if p.translation is not None else None
    lt = p.child_translation_level(li)
    lengths = np.zeros(0, np.int64)
    table = np.zeros(0, np.uint64)
    if config == "svdag32":  # Kämpe et al.: uint32 child mask, then uint32 offsets (in uint32s)
        value = index if li == 0 else index // 2
        nwords = np.full(index.shape, 2, np.int64)
    elif config == "ssvdag":  # Villanueva et al.: index<<3 | mirror in 16 or 32 bits
        value = (index << 3) | (tid & 7)
        nwords = np.where(value <= 0xFFFF, 1, 2)
    elif config == "base":
        value = _values(index, tid, p, config, off=off, lt=lt)
        nwords = words_of(value)
    else:
        value, nwords, table, lengths = _tabled(index, tid, off, p, config, lt)
    if nwords.size and nwords.max() > 3:
        raise TsvdagInputError(f"level {li + 3}: a pointer needs more than 48 bits; use --encoding tables")
    words, offsets = _emit(rows.shape[0], slot_node, slot, value, nwords, svdag32=config == "svdag32")
    return EncodedLevel(words, offsets, table, lengths)


def _tabled(index, tid, off, p: Pointers, config: str, lt: int):
    """Pointer values of one level in ``tables`` or ``tables+huffman`` (§5.1, §5.2).

    index, tid: int64 (k,) child index and cube id per pointer; off: int64 (k, 3) or None.
    Returns value, nwords int64 (k,), the table uint64 (E,), Huffman code lengths int64 (K,)."""
    # distinct pointers of the level by (index, transform, offset), counted over slots
    key = (index << _KEY_BITS) | _transform_key(tid, off)
    uniq, inverse, refs = np.unique(key, return_inverse=True, return_counts=True)
    u_index, u_tid, u_off = uniq >> _KEY_BITS, uniq & 0xFFFF, None
    if off is not None:
        u_off = ((uniq[:, None] >> (16 + 5 * np.arange(3))) & 31) - 16
    lc = None
    lengths = np.zeros(0, np.int64)
    if config == "tables+huffman":
        from tsvdag.huffman import canonical_codes, code_lengths

        sym, k = _type_symbols(u_tid, p.symmetry, p.axis, p.perm8, u_off, lt)
        lengths = code_lengths(np.bincount(sym, minlength=k), HUFFMAN_LIMIT).astype(np.int64)
        lc = (sym, (lengths, canonical_codes(lengths)))
    e = _values(u_index, u_tid, p, config, lc, u_off, lt)
    inline = e << 1
    inline_words = words_of(inline, minimum=2)
    visit = np.lexsort((_tie_break(uniq.shape[0]), -refs))
    chosen_sorted = _table_choice(refs[visit], inline_words[visit])
    chosen = np.zeros(uniq.shape[0], bool)
    chosen[visit] = chosen_sorted
    t_pos = np.full(uniq.shape[0], -1, np.int64)
    t_pos[visit[chosen_sorted]] = np.arange(int(chosen_sorted.sum()))
    t_val = np.where(t_pos <= MAX_ONE_WORD_TABLE, t_pos, (t_pos << 1) | 1)
    t_words = np.where(t_pos <= MAX_ONE_WORD_TABLE, 1, words_of(t_val))
    u_value = np.where(chosen, t_val, inline)
    u_words = np.where(chosen, t_words, inline_words)
    table = e[visit[chosen_sorted]].astype(np.uint64)
    return u_value[inverse], u_words[inverse], table, lengths


def _emit(n_nodes: int, slot_node, slot, value, nwords, svdag32: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Lay out headers and pointer words of one level: (uint16 words, node offsets).

    slot_node, slot: int (k,) node and octant of each pointer, node-major and slot-ascending
    (as np.nonzero gives them); value, nwords: int64 (k,). SVDAG32 headers are a 32-bit child
    mask (two words) instead of the 2-bit codes."""
    head = 2 if svdag32 else 1
    node_words = head + np.bincount(slot_node, weights=nwords, minlength=n_nodes).astype(np.int64)
    offsets = (np.cumsum(node_words) - node_words).astype(np.int64)
    words = np.zeros(int(node_words.sum()), np.uint16)
    header = np.zeros(n_nodes, np.int64)
    np.add.at(header, slot_node, (1 << slot) if svdag32 else nwords << (2 * slot))
    words[offsets] = header.astype(np.uint16)  # a child mask fits the first of the two words
    # word position of each pointer: after its node's header and the node's earlier pointers
    before = np.cumsum(nwords) - nwords
    node_first = np.searchsorted(slot_node, slot_node)  # first pointer of the same node
    start = offsets[slot_node] + head + before - before[node_first]
    for k in range(3):
        m = nwords > k
        words[start[m] + k] = ((value[m] >> (16 * k)) & 0xFFFF).astype(np.uint16)
    return words, offsets
