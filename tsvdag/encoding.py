"""The paper's 16-bit encoding of (transform-aware) DAGs (§5; DESIGN §5), as words.

Layout of one level (levels are stored bottom-up, 3 .. root; leaves are 8-byte uint64)::

    node    = header, pointer_0, pointer_1, ...      (uint16 words, children in octant order)
    header  = Σ_i code_i << 2i                        code: 00 empty, 01/10/11 = 1/2/3 words
    pointer = value in 1..3 words, least significant word first

The index in a pointer is the child's **word offset** in its level's stream (the leaf index for
pointers to leaves), so Algorithm 1 finds child n with two popcounts on the header.

The bits of a pointer value (transform fields, offsets of S+A+T, Huffman codes, inline or
table references) are defined once, in :mod:`tsvdag.pointer_format`.

``tables`` (§5.2): per level, the distinct pointers are visited by descending reference count;
each is stored inline or as a reference into a per-level table of 64-bit entries, whichever is
cheaper by ``refs·ref_words + 4 < refs·inline_words``; a pointer of > 3 words inline must go
into the table. ``tables+huffman`` (§5.1) replaces the transform fields by a length-limited
Huffman code of the pointer type, built per level over all type values (zero frequencies
included), frequencies counted over distinct pointers.

Before encoding, each level is ordered by descending reference count from the (already
ordered) parent level, top-down; unreferenced items are dropped. Ties matter (they move word
offsets across 16-bit boundaries): we replay the authors' unstable ``std::sort`` on their
construction order, so that sizes agree byte for byte (:func:`construction_order`,
:mod:`tsvdag._stdsort`).

Size = 2·words + 8·leaves + 8·table entries.

``ssvdag`` is the baseline encoding of Villanueva et al. 2016 for mirror-only structures and
``svdag32`` that of Kämpe et al. 2013 (a 32-bit child mask, then 32-bit offsets).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from groups import PermutationGroup, named_group
from search.bytes import byte_table
from tsvdag.construction_order import level_orders
from tsvdag.dag import EMPTY, SVDAG, level_bar, require_3d
from tsvdag.errors import TsvdagInputError
from tsvdag.huffman import canonical_codes, code_lengths
from tsvdag.pointer_format import CONFIGS, MAX_ONE_WORD_TABLE, MAX_WORDS, PointerFormat, transform_bits

__all__ = ["CONFIGS", "Encoded", "EncodedLevel", "Pointers", "encode", "encode_each", "encode_many", "pointers_of"]

HUFFMAN_LIMIT = 16
TABLE_ENTRY_WORDS = 4


@dataclass(frozen=True)
class Pointers:
    """A structure to encode, as transform pointers.

    leaves: uint64 (n_2,); child_item: per level 3..N int32 (n_L, 8) (EMPTY = -1);
    child_tid: per level uint16 (n_L, 8) transform ids (element indices of ``group``), 0 where
    none; ``format``: the width of those ids and the translation level (its config is set per
    encoding); root_tid: the root's id; group: the :class:`groups.PermutationGroup` the ids
    index (order 1 for an SVDAG).
    """

    resolution: int
    leaves: np.ndarray
    child_item: tuple[np.ndarray, ...]
    child_tid: tuple[np.ndarray, ...]
    group: PermutationGroup
    format: PointerFormat = PointerFormat()
    root_tid: int = 0
    leaf_bytes: np.ndarray | None = None  # uint64 (n_2, 8): canonical 2³ byte of each octant
    source_index: tuple[np.ndarray, ...] | None = None  # per level 2..N: input index of each item
    translation: tuple[np.ndarray, ...] | None = None  # per level 3..N: int64 (n_L, 8, 3) (x, y, z) offsets

    def child_translation_level(self, li: int) -> int:
        """Child level of node level ``li + 3`` if its pointers carry offsets, else 0."""
        return self.format.offset_level(li + 2)


def _leaf_bytes(leaves: np.ndarray) -> np.ndarray:
    return leaves.astype("<u8").view(np.uint8).reshape(-1, 8).astype(np.uint64)


def pointers_of(structure) -> Pointers:
    """Adapt an SVDAG or a TransformDAG over any supported group of octant permutations."""
    require_3d(structure, "encode")
    if isinstance(structure, SVDAG):
        zeros = tuple(np.zeros(n.shape, np.uint16) for n in structure.nodes)
        return Pointers(
            structure.resolution,
            structure.leaves,
            structure.nodes,
            zeros,
            named_group("identity"),
            leaf_bytes=_leaf_bytes(structure.leaves),
        )
    group = structure.group
    if group.n != 8:
        raise TsvdagInputError(
            f"the 16-bit encoding stores octant permutations; group {group.name!r} permutes {group.n} slots"
        )
    # element indices < 8! fit uint16, which keeps a level's pointers small
    tids = tuple(
        np.where(c == EMPTY, 0, t).astype(np.uint16)
        for c, t in zip(structure.child_item, structure.child_transform, strict=True)
    )
    canonical = byte_table(group).canonical.astype(np.uint64)
    n_t = int(getattr(structure, "translation_level", 0) or 0)
    offsets = None
    if n_t:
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
        group,
        PointerFormat(transform_bits=transform_bits(group.order), translation_level=n_t),
        root_tid=int(structure.root_transform),
        leaf_bytes=canonical[_leaf_bytes(structure.leaves).astype(np.intp)],
        source_index=structure.source_index,
        translation=offsets,
    )


def _tie_break(positions: np.ndarray) -> np.ndarray:
    """A fixed pseudo-random key per position (splitmix64), uint64 (k,)."""
    z = positions.astype(np.uint64) + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def construction_order(p: Pointers) -> list[np.ndarray]:
    """Per level 2..N, the items of ``p`` in the order the authors' construction outputs them
    (:func:`tsvdag.construction_order.level_orders`). Encoding sorts each level by reference
    count *starting from this order*, so ties follow it."""
    return level_orders(p.leaf_bytes, p.child_item, p.source_index, p.format.translation_level)


def reference_order(p: Pointers) -> tuple[np.ndarray, list[np.ndarray]]:
    """Top-down reference-count order: (leaf order, node order per level 3..N-1 + [root]).

    Each order lists the kept input items of a level, most referenced first; ties as the
    authors' ``std::sort`` leaves them on their construction order (see :mod:`tsvdag._stdsort`)."""
    top = len(p.child_item)
    if top == 0:
        return np.arange(p.leaves.shape[0]), []
    from tsvdag.std_sort import std_sort_desc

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
    levels 3..N (bottom-up); ``format`` says how their pointers are laid out (its config is one
    of CONFIGS); ``group``: the :class:`groups.PermutationGroup` whose element indices the
    transform ids are (order 1 without transforms); root_tid: the transform of the root."""

    resolution: int
    format: PointerFormat
    root_tid: int
    leaves: np.ndarray
    levels: tuple[EncodedLevel, ...]
    group: PermutationGroup

    @property
    def config(self) -> str:
        return self.format.config

    @property
    def size_bytes(self) -> int:
        words = sum(int(lv.words.shape[0]) for lv in self.levels)
        entries = sum(int(lv.table.shape[0]) for lv in self.levels)
        return 2 * words + 8 * int(self.leaves.shape[0]) + 8 * entries


EMIT_POINTERS = 1 << 22  # pointers laid out at once (_emit)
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
    """Encode an SVDAG or a TransformDAG over any supported group in the paper's 16-bit format;
    ``progress``: a bar over the levels on stderr."""
    return encode_many(structure, (config,), progress)[config]


def encode_many(structure, configs, progress: bool = False) -> dict[str, Encoded]:
    """:func:`encode` in each of ``configs``, sharing the work they have in common: the pointers
    and the reference-count order (a sequential sort, the costliest step) are computed once."""
    return dict(encode_each(structure, configs, progress))


def encode_each(structure, configs, progress: bool = False) -> Iterator[tuple[str, Encoded]]:
    """(config, :func:`encode` in it) for each of ``configs``, one at a time, sharing the work of
    :func:`encode_many`: a caller that keeps only sizes holds one encoding at once."""
    for config in configs:
        if config not in CONFIGS:
            raise TsvdagInputError(f"unknown encoding {config!r}; choose one of {', '.join(CONFIGS)}")
    p = pointers_of(structure)
    for config in configs:
        _check_config(p, config)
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
            yield (
                config,
                Encoded(
                    p.resolution,
                    p.format.with_config(config),
                    p.root_tid,
                    p.leaves[leaf_order],
                    tuple(levels),
                    p.group,
                ),
            )
            del levels


def _check_config(p: Pointers, config: str) -> None:
    """Refuse an encoding that cannot hold the structure's transforms."""
    group = p.group
    if config == "svdag32" and (group.order > 1 or p.format.translation_level):
        raise TsvdagInputError("the SVDAG32 encoding has no transforms: use --method svdag")
    mirrors_only = group.id_kind == "cube" and bool(np.all(group.ids < 8))
    if config == "ssvdag" and (not mirrors_only or p.format.translation_level):
        raise TsvdagInputError(
            f"the SSVDAG encoding stores mirrors only, not group {group.name!r}: use a mirror-only method (S, ssvdag)"
        )


def _encode_level(p: Pointers, li: int, order: np.ndarray, child_index: np.ndarray, config: str) -> EncodedLevel:
    """Node level ``li + 3`` in its stored order ``order`` (int64 (n,) input items), its
    children numbered by ``child_index`` (int64 (n_child,): word offset or leaf index, -1 if
    dropped). Per pointer it holds a few bytes besides its value (the level's pointers are the
    largest arrays of an encoding): its node int32, its octant uint8, and its index and
    transform, or in the tabled configs its distinct pointer int32."""
    rows = p.child_item[li][order]
    present = rows != EMPTY
    slot_node = np.repeat(np.arange(rows.shape[0], dtype=np.int32), present.sum(axis=1))
    slot = (np.flatnonzero(present) & 7).astype(np.uint8)  # node-major, slot-ascending
    index = child_index[rows[present]]
    del rows
    tid = p.child_tid[li][order][present]
    off = p.translation[li][order][present] if p.translation is not None else None
    del present
    lt = p.child_translation_level(li)
    lengths = np.zeros(0, np.int64)
    table = np.zeros(0, np.uint64)
    fmt = p.format.with_config(config)
    if config == "svdag32" and li > 0:  # Kämpe et al.: offsets count uint32s
        index //= 2
    if config in ("tables", "tables+huffman"):
        # distinct pointers of the level by (index, transform, offset), counted over slots
        key = (index << _KEY_BITS) | _transform_key(tid, off)
        del index, tid  # the key holds them: the level's largest temporaries go before the sort
        uniq, distinct, refs = _distinct_keys(key)
        del key
        u_value, u_words, table, lengths = _tabled(uniq, refs, off is not None, fmt, lt, fmt.alphabet(p.group.order))
        del uniq, refs

        def values(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
            return u_value[distinct[a:b]], u_words[distinct[a:b]].astype(np.int64)
    else:

        def values(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
            value = fmt.pack(index[a:b], tid[a:b], None if off is None else off[a:b], lt)
            return value, fmt.stored_words(value)

    words, offsets = _emit(order.shape[0], slot_node, slot, values, li, svdag32=config == "svdag32")
    return EncodedLevel(words, offsets, table, lengths)


def _tabled(uniq, refs, has_offsets: bool, fmt: PointerFormat, lt: int, alphabet: int):
    """Pointer values of one level in ``tables`` or ``tables+huffman`` (§5.1, §5.2).

    uniq: int64 (u,) the level's distinct pointers, each index << _KEY_BITS |
    :func:`_transform_key` (its offsets if ``has_offsets``); refs: int64 (u,) their counts.
    Returns the value int64 and words uint8 of each distinct pointer, the table uint64 (E,),
    Huffman code lengths int64 (K,), K = ``alphabet`` (every pointer type of the group)."""
    u_index, u_tid, u_off = uniq >> _KEY_BITS, uniq & 0xFFFF, None
    if has_offsets:
        u_off = ((uniq[:, None] >> (16 + 5 * np.arange(3))) & 31) - 16
    huffman = None
    lengths = np.zeros(0, np.int64)
    if fmt.config == "tables+huffman":
        sym = fmt.type_symbols(u_tid, u_off, lt)
        lengths = code_lengths(np.bincount(sym, minlength=alphabet), HUFFMAN_LIMIT).astype(np.int64)
        huffman = (lengths, canonical_codes(lengths))
        del sym
    e = fmt.pack(u_index, u_tid, u_off, lt, huffman)
    del u_index, u_tid, u_off
    inline, inline_words = fmt.inline(e)
    # only a pointer referenced more than twice, or too long to stay inline, can pay for a table
    # entry (_table_choice); the others never take one, so the visit need not order them
    candidates = np.flatnonzero((refs > 2) | (inline_words > 3))
    visit = candidates[np.lexsort((_tie_break(candidates), -refs[candidates]))]
    chosen_sorted = _table_choice(refs[visit], inline_words[visit])
    in_table = visit[chosen_sorted]
    t_val, t_words = fmt.table_ref(np.arange(in_table.shape[0]))
    inline[in_table], inline_words[in_table] = t_val, t_words  # the stored value and words
    return inline, inline_words.astype(np.uint8), e[in_table].astype(np.uint64), lengths


def _distinct_keys(key: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """np.unique(key, return_inverse=True, return_counts=True) with an int32 inverse, in less
    memory (``key`` is consumed: sorted in place)."""
    perm = np.argsort(key)
    key[:] = key[perm]
    start = np.empty(key.shape[0], bool)
    start[:1] = True
    np.not_equal(key[1:], key[:-1], out=start[1:])
    uniq = key[start]
    refs = np.diff(np.append(np.flatnonzero(start), key.shape[0]))
    inverse = np.empty(key.shape[0], np.int32)
    inverse[perm] = np.cumsum(start, dtype=np.int32) - 1
    return uniq, inverse, refs


def _emit(n_nodes: int, slot_node, slot, values, li: int, svdag32: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Lay out headers and pointer words of one level: (uint16 words, node offsets).

    slot_node int32, slot uint8 (k,): node and octant of each pointer, node-major and
    slot-ascending; ``values(a, b)``: value and words int64 of pointers a..b-1. SVDAG32 headers
    are a 32-bit child mask (two words) instead of the 2-bit codes. Done in blocks of whole
    nodes, about EMIT_POINTERS pointers each, in two passes (the words of each node, then the
    words themselves), so that no per-pointer value array of the whole level is made."""
    head = 2 if svdag32 else 1
    k = slot_node.shape[0]
    starts = np.unique(np.searchsorted(slot_node, slot_node[::EMIT_POINTERS]))  # a node's first pointer
    blocks = list(zip(starts.tolist(), (np.r_[starts[1:], k] if k else starts).tolist(), strict=True))
    node_words = np.full(n_nodes, head, np.int64)
    for a, b in blocks:
        first = int(slot_node[a])
        nw = values(a, b)[1]
        if nw.max() > MAX_WORDS:
            raise TsvdagInputError(f"level {li + 3}: a pointer needs more than 48 bits; use --encoding tables")
        per_node = np.bincount(slot_node[a:b] - first, weights=nw).astype(np.int64)
        node_words[first : first + per_node.shape[0]] += per_node
    offsets = (np.cumsum(node_words) - node_words).astype(np.int64)
    words = np.zeros(int(node_words.sum()), np.uint16)
    del node_words
    for a, b in blocks:
        node, octant = slot_node[a:b], slot[a:b].astype(np.int64)
        val, nw = values(a, b)
        first = int(node[0])
        local = node - first
        header = np.bincount(local, weights=(1 << octant) if svdag32 else nw << (2 * octant))
        # a child mask fits the first of the two words; nodes without pointers keep header 0
        words[offsets[first : first + header.shape[0]]] = header.astype(np.uint16)
        # word position of each pointer: after its node's header and the node's earlier pointers
        before = np.cumsum(nw) - nw
        start = offsets[node] + head + before - before[np.searchsorted(local, local)]
        for w in range(3):
            m = nw > w
            words[start[m] + w] = ((val[m] >> (16 * w)) & 0xFFFF).astype(np.uint16)
    return words, offsets
