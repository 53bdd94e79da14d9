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

Size = 2·words + 8·leaves + 8·table entries. :func:`encoded_sizes_of` computes it without
laying out the words: the words of each pointer and their prefix sums over the nodes (the
children's offsets) by the encoder's own helpers, per level for all configs at once.

``ssvdag`` is the baseline encoding of Villanueva et al. 2016 for mirror-only structures and
``svdag32`` that of Kämpe et al. 2013 (a 32-bit child mask, then 32-bit offsets).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from groups import PermutationGroup, named_group
from search.bytes import byte_table
from search.distinct_rows import sorted_distinct
from tsvdag.construction_order import level_orders
from tsvdag.dag import EMPTY, SVDAG, level_bar, require_3d
from tsvdag.errors import TsvdagInputError
from tsvdag.huffman import canonical_codes, code_lengths
from tsvdag.pointer_format import CONFIGS, MAX_ONE_WORD_TABLE, MAX_WORDS, TABLED, PointerFormat, transform_bits

__all__ = [
    "CONFIGS",
    "Encoded",
    "EncodedLevel",
    "Pointers",
    "encode",
    "encode_each",
    "encode_many",
    "encoded_sizes_of",
    "pointers_of",
]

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
        c = p.child_item[li]
        # counts ignore the parents' order: a level kept whole needs no gather of its rows
        rows = (c if orders[li].shape[0] == c.shape[0] else np.take(c, orders[li], axis=0)).ravel()
        n_child = p.leaves.shape[0] if li == 0 else p.child_item[li - 1].shape[0]
        refs = np.bincount(np.compress(rows != EMPTY, rows), minlength=n_child)
        del rows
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


EMIT_POINTERS = 1 << 22  # pointers laid out at once (_emit, encoded_sizes_of)
_KEY_BITS = 31  # distinct-pointer key = child rank << 31 | transform id (16 bits) | 3 x 5 offset bits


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
    :func:`encode_many`: a caller that keeps only sizes holds one encoding at once (and one that
    needs only the sizes calls :func:`encoded_sizes_of`)."""
    p = _checked_pointers(structure, configs)
    with level_bar(progress, len(configs) * len(p.child_item) + 1, f"encode {'/'.join(configs)}") as bar:
        leaf_order, orders = reference_order(p)
        bar.update()  # the reference-count order costs about one level
        for config in configs:
            child_rank, child_offsets = _ranks(leaf_order, p.leaves.shape[0]), None
            levels = []
            for li, order in enumerate(orders):
                levels.append(_encode_level(p, li, order, child_rank, child_offsets, config))
                child_rank, child_offsets = _ranks(order, p.child_item[li].shape[0]), levels[-1].node_offsets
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


def encoded_sizes_of(structure, configs, progress: bool = False) -> dict[str, int]:
    """Bytes of ``structure`` in each of ``configs``: ``encode(structure, c).size_bytes``, the
    same numbers, without laying out the encoding (§5; ``progress``: a bar over the levels).

    A size is 2·words + 8·leaves + 8·table entries, and a level's words are its headers plus the
    words of its pointers, whose widths depend on the children's word offsets, which are the
    prefix sums of the child level's node lengths. So per level and config this computes the
    words of each pointer (by the encoder's own rules: :func:`_stored_values`, the one owner of
    the widths, the table choice and the Huffman lengths) and their prefix sums over the nodes
    (:func:`_layout`, the encoder's too). It skips what only the file needs: the stored value of
    each pointer, the uint16 words and headers it is written into (:func:`_emit`), the leaves in
    stored order, and every level's node offsets but the one below. (The tables' per distinct
    pointer work, entries included, is the encoder's whole: it is small beside the pointers.)

    Levels run in the outer loop, so that what the configs share is computed once per level: the
    pointers in stored order (:func:`_stored_pointers`) and, for the tabled configs, their
    distinct pointers (the level's sort, :func:`_distinct_pointers`); the reference-count order
    once for all. Memory: per level a few bytes per pointer (as the encoder's), per config the
    node offsets of the level below."""
    p = _checked_pointers(structure, configs)
    tabled = any(c in TABLED for c in configs)
    with level_bar(progress, len(p.child_item) + 1, f"sizes {'/'.join(configs)}") as bar:
        leaf_order, orders = reference_order(p)
        bar.update()
        sizes = dict.fromkeys(configs, 8 * int(leaf_order.shape[0]))
        child_offsets = dict.fromkeys(configs)  # per config: the child level's node offsets, None for leaves
        child_rank = _ranks(leaf_order, p.leaves.shape[0])
        for li, order in enumerate(orders):
            lp = _stored_pointers(p, li, order, child_rank)
            dist = _distinct_pointers(lp) if tabled else None
            blocks = _blocks(lp.first)
            for config in configs:
                stored = _stored_values(p, li, lp, dist, child_offsets[config], config)
                pointer_words = _pointer_words(stored, lp.first, blocks, li)
                child_offsets[config], words = _layout(lp.first, pointer_words, _header_words(config), blocks)
                sizes[config] += 2 * words + 8 * int(stored.table.shape[0])
            child_rank = _ranks(order, p.child_item[li].shape[0])
            bar.update()
    return sizes


def _checked_pointers(structure, configs) -> Pointers:
    """The pointers of ``structure``, refused for an unknown config or one that cannot hold them."""
    for config in configs:
        if config not in CONFIGS:
            raise TsvdagInputError(f"unknown encoding {config!r}; choose one of {', '.join(CONFIGS)}")
    p = pointers_of(structure)
    for config in configs:
        _check_config(p, config)
    return p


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


def _header_words(config: str) -> int:
    """Words of a node's header: 2-bit codes in one word, SVDAG32's 32-bit child mask in two."""
    return 2 if config == "svdag32" else 1


def _ranks(order: np.ndarray, n: int) -> np.ndarray:
    """Position of each of a level's ``n`` items in its stored ``order``, int32 (n,), -1 if dropped."""
    rank = np.full(n, -1, np.int32)
    rank[order] = np.arange(order.shape[0], dtype=np.int32)
    return rank


class _LevelPointers(NamedTuple):
    """The child pointers of one node level in its stored order, node-major and slot-ascending:
    what every config of the level shares (k pointers of n nodes).

    first int64 (n + 1,): each node's first pointer, then k; child int32 (k,): the child's rank
    in its level's stored order (the leaf index below level 3); tid uint16 (k,): transform ids;
    off int64 (k, 3): offsets, None without translations; slot uint8 (k,): octants, None where
    the headers' bits are not written (sizes)."""

    first: np.ndarray
    child: np.ndarray | None
    tid: np.ndarray | None
    off: np.ndarray | None
    slot: np.ndarray | None


def _stored_pointers(p: Pointers, li: int, order: np.ndarray, child_rank: np.ndarray, slots: bool = False):
    """:class:`_LevelPointers` of node level ``li + 3`` in its stored ``order`` (int64 (n,) input
    items), children ranked by ``child_rank`` (:func:`_ranks` of the child level); octants if ``slots``."""
    # np.take and np.compress: the same gathers as fancy and boolean indexing, several times faster
    rows = np.take(p.child_item[li], order, axis=0)
    present = rows != EMPTY
    first = np.zeros(order.shape[0] + 1, np.int64)
    np.cumsum(_row_counts(present), out=first[1:])
    present = present.ravel()
    child = np.take(child_rank, np.compress(present, rows.ravel()))
    del rows
    slot = (np.flatnonzero(present) & 7).astype(np.uint8) if slots else None
    tid = np.compress(present, np.take(p.child_tid[li], order, axis=0).ravel())
    off = None
    if p.translation is not None:
        off = np.compress(present, np.take(p.translation[li], order, axis=0).reshape(-1, 3), axis=0)
    return _LevelPointers(first, child, tid, off, slot)


def _row_counts(present: np.ndarray) -> np.ndarray:
    """True entries of each row of bool (n, 8), int64 (n,): the row's 8 bytes as one uint64, whose
    byte sum (at most 8, so without carries) the multiplication gathers in its top byte, 20 times
    faster than ``present.sum(axis=1)``."""
    word = np.ascontiguousarray(present).view(np.uint64).reshape(-1)
    return (word * np.uint64(0x0101010101010101) >> np.uint64(56)).astype(np.int64)


class _Distinct(NamedTuple):
    """A level's distinct pointers: uniq int64 (u,) their keys ascending, child rank << _KEY_BITS |
    :func:`_transform_key`; refs int64 (u,) their counts; inverse int32 (k,) each pointer's.

    Two pointers are the same iff they have the same key, and keys ascend as the children's word
    offsets do (which grow with their ranks), as the tie break of the table's visit needs
    (:func:`_tabled`): so the distinct pointers are the same for every config."""

    uniq: np.ndarray
    refs: np.ndarray
    inverse: np.ndarray


def _distinct_pointers(lp: _LevelPointers) -> _Distinct:
    """The distinct pointers of a level by (child, transform, offset), counted over slots (§5.2)."""
    tkey = _transform_key(lp.tid, lp.off)
    k = tkey.shape[0]
    span = int(tkey.max()) + 1 if k else 1
    key = lp.child.astype(np.int64) * span + tkey  # ascending as (child, transform key), below `pairs`
    del tkey
    pairs = (int(lp.child.max()) + 1 if k else 0) * span
    ids, inverse, refs = _distinct_keys(key, pairs)
    return _Distinct(((ids // span) << _KEY_BITS) | (ids % span), refs, inverse)


class _Stored(NamedTuple):
    """A level's pointers as one config stores them: ``words(a, b)`` and ``values(a, b)`` of
    pointers a..b-1 (int (b - a,) each), the level's table uint64 (E,) and Huffman code lengths
    int64 (K,) (both empty where the config has none)."""

    words: Callable[[int, int], np.ndarray]
    values: Callable[[int, int], np.ndarray]
    table: np.ndarray
    code_lengths: np.ndarray


def _stored_values(p: Pointers, li: int, lp: _LevelPointers, dist: _Distinct | None, child_offsets, config: str):
    """:class:`_Stored` of node level ``li + 3`` in ``config``: the one place that turns a level's
    pointers into stored values and widths, for the encoder and the sizes alike.

    ``child_offsets``: int64 (n_child,) word offsets of the child level's nodes in stored order
    (None for leaves: the index is the leaf's rank); ``dist``: the distinct pointers (tabled
    configs), else ``lp`` holds the pointers."""
    fmt = p.format.with_config(config)
    lt = p.child_translation_level(li)
    if config in TABLED:
        u_value, u_words, table, lengths = _tabled(
            dist, child_offsets, p.translation is not None, fmt, lt, fmt.alphabet(p.group.order)
        )
        inverse = dist.inverse
        return _Stored(
            lambda a, b: np.take(u_words, inverse[a:b]), lambda a, b: np.take(u_value, inverse[a:b]), table, lengths
        )
    halve = config == "svdag32" and li > 0  # Kämpe et al.: offsets count uint32s

    def values(a: int, b: int) -> np.ndarray:
        index = lp.child[a:b] if child_offsets is None else np.take(child_offsets, lp.child[a:b])
        if halve:
            index = index // 2
        return fmt.pack(index, lp.tid[a:b], None if lp.off is None else lp.off[a:b], lt)

    return _Stored(lambda a, b: fmt.stored_words(values(a, b)), values, np.zeros(0, np.uint64), np.zeros(0, np.int64))


def _encode_level(p: Pointers, li: int, order: np.ndarray, child_rank, child_offsets, config: str) -> EncodedLevel:
    """Node level ``li + 3`` in its stored order ``order`` (int64 (n,) input items), its children
    ranked by ``child_rank`` (int32 (n_child,), -1 if dropped) at word offsets ``child_offsets``
    (int64, None for leaves). Per pointer it holds a few bytes besides its value (the level's
    pointers are the largest arrays of an encoding): its octant uint8, words uint8, and its
    child int32 and transform, or in the tabled configs its distinct pointer int32."""
    lp = _stored_pointers(p, li, order, child_rank, slots=True)
    dist = None
    if config in TABLED:
        dist = _distinct_pointers(lp)
        lp = lp._replace(child=None, tid=None, off=None)  # the distinct pointers hold them
    stored = _stored_values(p, li, lp, dist, child_offsets, config)
    words, offsets = _emit(lp.first, lp.slot, stored, li, _header_words(config))
    return EncodedLevel(words, offsets, stored.table, stored.code_lengths)


def _tabled(dist: _Distinct, child_offsets, has_offsets: bool, fmt: PointerFormat, lt: int, alphabet: int):
    """Pointer values of one level in ``tables`` or ``tables+huffman`` (§5.1, §5.2).

    dist: the level's distinct pointers (:func:`_distinct_pointers`; their offsets in the key if
    ``has_offsets``); child_offsets: the children's word offsets by rank (None: leaves).
    Returns the value int64 and words uint8 of each distinct pointer, the table uint64 (E,),
    Huffman code lengths int64 (K,), K = ``alphabet`` (every pointer type of the group)."""
    uniq, refs = dist.uniq, dist.refs
    u_index, u_tid, u_off = uniq >> _KEY_BITS, uniq & 0xFFFF, None
    if child_offsets is not None:
        u_index = np.take(child_offsets, u_index)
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


def _distinct_keys(key: np.ndarray, bound: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """np.unique(key, return_inverse=True, return_counts=True) with an int32 inverse, in less
    memory and time (``key``: int64 (k,) in [0, bound), consumed).

    Keys that take at most k values (pointers to leaves, and to the nodes of a level without
    offsets, which most pointers share) are counted in a table of every value (O(k + bound));
    the others sorted, the position packed into the key's low bits where both fit 63 bits (a
    sort, twice as fast as an argsort)."""
    k = key.shape[0]
    if bound <= k:
        counts = np.bincount(key, minlength=bound)
        uniq = np.flatnonzero(counts)
        refs = counts[uniq]
        del counts
        number = np.zeros(bound, np.int32)
        number[uniq] = np.arange(uniq.shape[0], dtype=np.int32)
        return uniq, np.take(number, key), refs
    shift = max(k - 1, 0).bit_length()
    if max(bound - 1, 0).bit_length() + shift <= 63:
        key <<= shift
        key |= np.arange(k, dtype=np.int64)
        key.sort()
        perm = key & ((1 << shift) - 1)
        key >>= shift
    else:
        perm = np.argsort(key)
        key[:] = key[perm]
    start = np.empty(k, bool)
    start[:1] = True
    np.not_equal(key[1:], key[:-1], out=start[1:])
    uniq = key[start]
    refs = np.diff(np.append(np.flatnonzero(start), k))
    inverse = np.empty(k, np.int32)
    inverse[perm] = np.cumsum(start, dtype=np.int32) - 1
    return uniq, inverse, refs


def _blocks(first: np.ndarray) -> list[tuple[int, int]]:
    """The level's nodes in runs [n0, n1) of about EMIT_POINTERS pointers, covering all n nodes:
    the units in which pointers are valued and laid out, so that no per-pointer value array of
    the whole level is made. first: int64 (n + 1,) (:class:`_LevelPointers`)."""
    n, k = first.shape[0] - 1, int(first[-1])
    holding = np.searchsorted(first, np.arange(0, k, EMIT_POINTERS), side="right") - 1  # every E-th pointer's node
    bounds = sorted_distinct(np.r_[0, holding, n]).tolist() if n else []
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def _pointer_words(stored: _Stored, first: np.ndarray, blocks, li: int) -> np.ndarray:
    """Words of each pointer of a level, uint8 (k,), refused beyond 48 bits (MAX_WORDS)."""
    words = np.empty(int(first[-1]), np.uint8)
    for n0, n1 in blocks:
        a, b = int(first[n0]), int(first[n1])
        if b > a:
            nw = stored.words(a, b)
            if nw.max() > MAX_WORDS:
                raise TsvdagInputError(f"level {li + 3}: a pointer needs more than 48 bits; use --encoding tables")
            words[a:b] = nw
    return words


def _layout(first: np.ndarray, pointer_words: np.ndarray, head: int, blocks) -> tuple[np.ndarray, int]:
    """Word offset of each node of a level (a node = ``head`` header words, then its pointers'
    words), int64 (n,), and the level's words. Prefix sums by block, to keep the temporaries small."""
    n = first.shape[0] - 1
    offsets = np.empty(n, np.int64)
    done = 0  # pointer words of the blocks before
    for n0, n1 in blocks:
        a, b = int(first[n0]), int(first[n1])
        before = np.zeros(b - a + 1, np.int64)
        np.cumsum(pointer_words[a:b], dtype=np.int64, out=before[1:])
        offsets[n0:n1] = before[first[n0:n1] - a] + done + head * np.arange(n0, n1, dtype=np.int64)
        done += int(before[-1])
    return offsets, done + head * n


def _emit(first: np.ndarray, slot: np.ndarray, stored: _Stored, li: int, head: int = 1) -> tuple[np.ndarray, ...]:
    """Lay out headers and pointer words of one level: (uint16 words, node offsets int64 (n,)).

    first int64 (n + 1,), slot uint8 (k,): each node's first pointer and each pointer's octant,
    node-major and slot-ascending; ``stored``: the pointers' values and words. A header of two
    words (``head`` 2, SVDAG32) is a 32-bit child mask instead of the 2-bit codes. Done in
    blocks of whole nodes (:func:`_blocks`) in two passes (the words of each pointer, laid out
    by :func:`_layout` as the sizes are; then the words themselves)."""
    blocks = _blocks(first)
    pointer_words = _pointer_words(stored, first, blocks, li)
    offsets, total = _layout(first, pointer_words, head, blocks)
    words = np.zeros(total, np.uint16)
    for n0, n1 in blocks:
        a, b = int(first[n0]), int(first[n1])
        nw = pointer_words[a:b].astype(np.int64)
        octant = slot[a:b].astype(np.int64)
        local = np.repeat(np.arange(n1 - n0), np.diff(first[n0 : n1 + 1]))
        weights = (1 << octant) if head == 2 else nw << (2 * octant)
        header = np.bincount(local, weights=weights, minlength=n1 - n0)
        # a child mask fits the first of the two words; nodes without pointers keep header 0
        words[offsets[n0:n1]] = header.astype(np.uint16)
        # word position of each pointer: after the headers of its node and the nodes before it
        # and the words of the level's earlier pointers (offsets[n0] holds those before the block)
        start = offsets[n0] + head * (local + 1) + (np.cumsum(nw) - nw)
        val = stored.values(a, b)
        for w in range(3):
            m = nw > w
            words[start[m] + w] = ((val[m] >> (16 * w)) & 0xFFFF).astype(np.uint16)
    return words, offsets
