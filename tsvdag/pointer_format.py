"""The §5 pointer layout (DESIGN §5): one definition of the bits of a child pointer, for the
encoder (:meth:`PointerFormat.pack`, numpy) and every reader: the numpy decoder and file
validator (:meth:`PointerFormat.unpack`) and the JAX kernels of the query and the tracer
(:meth:`PointerFormat.unpack_halves`, traced, one pointer per call, ``vmap``-ped by them).
Both readers run the same code (:func:`_unpack`) over two representations of a value: one
int64 per pointer (numpy) or two uint32 halves (JAX runs in 32 bits).

A pointer is a value of 1..3 little-endian 16-bit words. Its fields, **least significant
first**; the Transform ID is the element's index in the group's fixed element order
(:class:`groups.PermutationGroup`: sorted by cube id, or by Lehmer rank for groups beyond the
cube's), in ``transform_bits`` = ⌈log₂|G|⌉ bits:

``base``::

    has_transform (1) | tx, ty, tz (lt+1 each) | transform id (transform_bits) | index   if has_transform
    has_transform (1) | index                                                           otherwise

  The offset fields exist only where the child level lt <= the translation level N (S+A+T,
  §4.2), each component t in [-(2^lt - 1), 2^lt - 1] stored as t + 2^lt; an offset alone sets
  has_transform. Without transforms (a group of order 1, no translations) the value is the
  index alone. For the paper's groups this is the paper's layout bit for bit: S+A's element
  index is its cube id ``sym | perm << 3`` (6 bits: sym, then perm), S's is ``sym``, A's is
  ``perm``, all 8!'s the 16-bit Lehmer rank.
  Example (S+A): index 5, perm 1, sym 3 (element 11), lt = 2, t = (1, -2, 3):
  ``(((((5<<6 | 11)<<3 | 3+4)<<3 | -2+4)<<3 | 1+4)<<1 | 1) = 339883`` (2 words).

``tables+huffman`` (§5.1): a canonical, length-limited Huffman code of the pointer type (the
transform id) replaces the flag and the transform field; at translated levels the type gains
``<< 3 | nonzero-axis mask`` (bit 0 = x) and only the non-zero offset components follow the code, z first::

    code (its length) | tz?, ty?, tx? (lt+1 each) | index

``tables`` / ``tables+huffman`` store the value above (the *entry*) either inline, as
``entry << 1`` in >= 2 words, or as a position p in the level's table of 64-bit entries:
``p`` in one word while p <= 65535, else ``p << 1 | 1`` (:meth:`PointerFormat.table_ref`).

``ssvdag`` (Villanueva et al. 2016): ``mirror (3) | index`` in one word if it fits, else two
(groups of mirrors only; for S the transform id is the mirror bits).
``svdag32`` (Kämpe et al. 2013): the index alone, in two words.

The index is the child's word offset in its level (the leaf index for pointers to leaves).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from tsvdag.huffman import canonical_codes, decode_table

CONFIGS = ("base", "tables", "tables+huffman", "ssvdag", "svdag32")
TABLED = ("tables", "tables+huffman")
FLAG_BITS = 1  # has_transform, and the inline/table bit of the tabled configs
SYM_BITS = 3  # the ssvdag config's mirror bits (x, y, z)
MAX_TRANSFORM_BITS = 16  # ⌈log₂ 8!⌉: a transform id of any group of octant permutations
MAX_WORDS = 3  # a pointer holds at most 48 bits
MAX_ONE_WORD_TABLE = 65535  # table positions stored in one word without a flag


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


def transform_bits(order: int) -> int:
    """Bits of a transform id of a group of ``order`` elements: ⌈log₂ order⌉ (0 for one element)."""
    return (int(order) - 1).bit_length()


def words_of(v: np.ndarray, minimum: int = 1) -> np.ndarray:
    """16-bit words that hold each value, int64 (...), at least ``minimum``: ⌈bit_width(v) / 16⌉.

    Counted as the word boundaries the value reaches (v >= 1, 2^16, 2^32, 2^48), the same number
    as from :func:`bit_width` for every int64 (0 for v <= 0) in a few byte-wide passes instead
    of 24 wide ones: it is the width rule of every pointer of an encoding (§5), on the hot path
    of the sizes."""
    v = np.asarray(v, np.int64)
    words = np.zeros(v.shape, np.uint8)
    for boundary in (1, 1 << 16, 1 << 32, 1 << 48):
        words += v >= boundary
    return np.maximum(words, minimum).astype(np.int64)


@dataclass(frozen=True)
class PointerFormat:
    """How the pointers of one encoded structure are laid out (hashable: a static value of the
    JAX kernels). ``config``: one of :data:`CONFIGS`; ``transform_bits``: width of the transform
    id, ⌈log₂|G|⌉ for the structure's group G (:func:`transform_bits`; 0: no transforms);
    ``translation_level`` N: pointers to children at levels 2..N carry an offset (S+A+T, §4.2),
    0 for none. The group itself travels with the structure (:class:`tsvdag.encoding.Encoded`),
    so that groups whose ids have equal widths share the compiled kernels."""

    config: str = "base"
    transform_bits: int = 0
    translation_level: int = 0

    def with_config(self, config: str) -> PointerFormat:
        return dataclasses.replace(self, config=config)

    @property
    def flagged(self) -> bool:
        """Whether a ``base`` pointer starts with has_transform."""
        return bool(self.transform_bits) or bool(self.translation_level)

    def alphabet(self, order: int) -> int:
        """Number of pointer types (Huffman symbols) at every level (zero frequencies included)
        for a group of ``order`` elements."""
        return int(order) * (8 if self.translation_level else 1)

    def offset_level(self, child_level: int) -> int:
        """``child_level`` when pointers to children at that level carry offsets, else 0."""
        return child_level if self.translation_level and 2 <= child_level <= self.translation_level else 0

    # -- writing (numpy) --------------------------------------------------------------------

    def type_symbols(self, tid: np.ndarray, off: np.ndarray | None = None, lt: int = 0) -> np.ndarray:
        """Huffman symbol of each pointer type, int64 (k,): the transform id, then ``<< 3 |
        nonzero-axis mask`` at offset levels."""
        s = np.asarray(tid, np.int64)
        if lt:
            s = (s << 3) | ((off != 0).astype(np.int64) << np.arange(3)).sum(axis=1)  # bit 0 = x
        return s

    def pack(self, index, tid, off=None, lt: int = 0, huffman=None) -> np.ndarray:
        """The pointer value (the *entry* of the tabled configs), int64 (k,).

        index, tid int64 (k,); off int64 (k, 3) (x, y, z) offsets where ``lt`` (the child
        level, :meth:`offset_level`) is non-zero; ``huffman``: (lengths, codes) int64 per
        symbol (``tables+huffman`` only)."""
        v = np.asarray(index, np.int64)
        tid = np.asarray(tid, np.int64)
        if self.config == "svdag32":
            return v
        if self.config == "ssvdag":
            return (v << SYM_BITS) | (tid & 7)  # the mirror bits of the id
        if self.config == "tables+huffman":
            if lt:  # the non-zero components, x first (most significant)
                for a in range(3):
                    nz = off[:, a] != 0
                    v = np.where(nz, (v << (lt + 1)) | (off[:, a] + (1 << lt)), v)
            lengths, codes = huffman
            sym = self.type_symbols(tid, off, lt)
            return (v << lengths[sym]) | np.asarray(codes, np.int64)[sym]
        if not self.flagged:
            return v
        has = tid != 0
        if lt:
            has = has | np.any(off != 0, axis=1)
        t = (v << self.transform_bits) | tid
        if lt:  # tz, ty, tx: x in the least significant field
            for a in (2, 1, 0):
                t = (t << (lt + 1)) | (off[:, a] + (1 << lt))
        return (np.where(has, t, v) << FLAG_BITS) | has

    def stored_words(self, value: np.ndarray) -> np.ndarray:
        """Words of the stored values of an untabled config, int64 (k,)."""
        if self.config == "svdag32":
            return np.full(np.shape(value), 2, np.int64)
        if self.config == "ssvdag":
            return np.where(np.asarray(value) <= 0xFFFF, 1, 2)
        return words_of(value)

    @staticmethod
    def inline(entry: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A tabled config's entry stored in the pointer: (value, words) int64 (k,)."""
        value = np.asarray(entry, np.int64) << FLAG_BITS
        return value, words_of(value, minimum=2)

    @staticmethod
    def table_ref(position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A reference to table entry ``position``: (value, words) int64 (k,)."""
        p = np.asarray(position, np.int64)
        one = p <= MAX_ONE_WORD_TABLE
        value = np.where(one, p, (p << FLAG_BITS) | 1)
        return value, np.where(one, 1, words_of(value))

    @staticmethod
    def table_position(value: np.ndarray, nwords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`table_ref` on stored values: (in table bool (k,), position int64 (k,))."""
        one = nwords == 1
        return one | ((value & 1) == 1), np.where(one, value, value >> FLAG_BITS)

    # -- reading ----------------------------------------------------------------------------

    def unpack(self, value, nwords, lt: int = 0, table=None, code_lengths=None):
        """Stored values (int64 (k,)) of ``nwords`` words each -> (index int64 (k,), transform
        id int64 (k,), offset int64 (k, 3) in the parent's slot frame).

        ``lt``: the child level where the level's pointers carry offsets, else 0; ``table``:
        the level's entries uint64 (E,) and ``code_lengths`` its Huffman code lengths int64 (K,)
        (tabled configs)."""
        value = np.asarray(value, np.int64)
        entries = np.append(np.asarray(table if table is not None else [], np.uint64), np.uint64(0))

        def entry(t_idx):
            return entries[np.minimum(t_idx, entries.shape[0] - 1)].astype(np.int64)

        huffman = None
        if self.config == "tables+huffman":
            huffman = _huffman_reader(np.asarray(code_lengths if code_lengths is not None else [], np.int64))
        index, tid, off = _unpack(self, _NUMPY, value, np.asarray(nwords), lt, entry, huffman)
        shape = value.shape
        return (
            np.broadcast_to(index, shape).astype(np.int64),
            np.broadcast_to(tid, shape).astype(np.int64),
            np.stack([np.broadcast_to(c, shape).astype(np.int64) for c in off], axis=-1),
        )

    def unpack_halves(self, lo, hi, nwords, lt, table, huffman):
        """:meth:`unpack` of one pointer in a JAX kernel (traced): a value of uint32 halves
        ``lo``, ``hi`` and ``nwords`` words -> (index uint32, transform id int32, offset: 3 int32).

        ``lt`` int32 (traced) or 0 without translations; ``table(position int32)`` returns the
        entry's (lo, hi) uint32 halves; ``huffman(lo)`` the (symbol, code length) int32 of the
        code in the low bits of ``lo`` ((0, 0) at levels with a single type)."""
        index, tid, off = _unpack(self, _halves_ops(), (lo, hi), nwords, lt, table, huffman)
        return index[0], tid, tuple(off)


def _huffman_reader(lengths: np.ndarray):
    """(symbol, length) of the code in the low bits of int64 values, for numpy reading."""
    if not lengths.size or lengths.max() == 0:
        return lambda v: (np.zeros(np.shape(v), np.int64), np.zeros(np.shape(v), np.int64))
    symbol, length = decode_table(lengths, canonical_codes(lengths))
    low = (1 << int(lengths.max())) - 1
    return lambda v: (symbol[v & low].astype(np.int64), length[v & low].astype(np.int64))


class _Int64Ops:
    """Values as one int64 per pointer (numpy)."""

    where = staticmethod(np.where)

    @staticmethod
    def field(v, at, width):
        return (v >> at) & ((np.int64(1) << width) - 1)

    @staticmethod
    def rest(v, at):
        return v >> at

    @staticmethod
    def low(v):
        return v

    @staticmethod
    def int(x):
        return np.int64(x)


_NUMPY = _Int64Ops()


def _halves_ops():
    """Values as (lo, hi) uint32 halves of up to 48 bits (JAX, 32-bit); built on first use so
    that the numpy readers never import JAX."""
    global _HALVES
    if _HALVES is None:
        import jax.numpy as jnp  # here, not at the top: the numpy readers (decode, info) never load JAX

        u32 = jnp.uint32

        def shr(v, k):  # (lo, hi) >> k, 0 <= k < 32 (k traced or static)
            lo, hi = v
            if isinstance(k, int):
                return v if k == 0 else ((lo >> k) | (hi << (32 - k)), hi >> k)
            k = k.astype(u32)
            carry = jnp.where(k == 0, u32(0), hi << ((u32(32) - k) & u32(31)))
            return (lo >> k) | carry, hi >> k

        class HalvesOps:
            @staticmethod
            def where(c, a, b):
                if isinstance(a, tuple):
                    return jnp.where(c, a[0], b[0]), jnp.where(c, a[1], b[1])
                return jnp.where(c, a, b)

            @staticmethod
            def field(v, at, width):
                # every field lies in the low word (at most a 16-bit code and 15 offset bits, or
                # 1 + 15 + 6 bits of S+A+T, or 1 + 16 of 8!), so only the index needs the carry
                # of a 48-bit shift
                low = v[0] if isinstance(at, int) and at == 0 else v[0] >> jnp.asarray(at, u32)
                if isinstance(width, int):
                    return (low if width >= 32 else low & ((1 << width) - 1)).astype(jnp.int32)
                return (low & ((u32(1) << width.astype(u32)) - u32(1))).astype(jnp.int32)

            rest = staticmethod(shr)

            @staticmethod
            def low(v):
                return v[0]

            @staticmethod
            def int(x):
                return jnp.int32(x)

        _HALVES = HalvesOps()
    return _HALVES


_HALVES = None


def _take(ops, v, at, width, present):
    """Field of ``width`` bits at bit ``at`` where ``present`` (0 elsewhere), and the next position."""
    if present is True:
        return ops.field(v, at, width), at + width
    return ops.where(present, ops.field(v, at, width), 0), at + ops.where(present, width, 0)


def _unpack(fmt: PointerFormat, ops, v, nwords, lt, table, huffman):
    """The one reader of the layout in the module docstring, for either value representation:
    returns (index value, transform id, [ox, oy, oz])."""
    zero = ops.int(0)
    off = [zero, zero, zero]
    if fmt.config == "svdag32":
        return v, zero, off
    if fmt.config == "ssvdag":
        return ops.rest(v, SYM_BITS), ops.field(v, 0, SYM_BITS), off
    if fmt.config in TABLED:
        one = nwords == 1
        in_table = one | (ops.field(v, 0, FLAG_BITS) == 1)
        position = ops.where(one, ops.field(v, 0, 32), ops.field(ops.rest(v, FLAG_BITS), 0, 32))
        v = ops.where(in_table, table(ops.where(in_table, position, 0)), ops.rest(v, FLAG_BITS))
    translated = bool(fmt.translation_level) and not (isinstance(lt, int) and lt == 0)
    if translated:
        bias = ops.int(1) << lt
        width = lt + 1
    if fmt.config == "tables+huffman":
        sym, at = huffman(ops.low(v))
        if translated:  # the symbol's low 3 bits: which components follow the code, z first
            shifted = lt > 0
            mask = ops.where(shifted, sym & 7, 0)
            sym = ops.where(shifted, sym >> 3, sym)
            for a in (2, 1, 0):
                nz = ((mask >> a) & 1) == 1
                c, at = _take(ops, v, at, width, nz)
                off[a] = ops.where(nz, c - bias, 0)
        return ops.rest(v, at), sym, off
    if not fmt.flagged:
        return v, zero, off
    has = ops.field(v, 0, FLAG_BITS) == 1
    at = FLAG_BITS
    if translated:
        moved = has & (lt > 0)
        for a in range(3):
            c, at = _take(ops, v, at, width, moved)
            off[a] = ops.where(moved, c - bias, 0)
    tid = zero
    if fmt.transform_bits:
        tid, at = _take(ops, v, at, fmt.transform_bits, has)
    return ops.rest(v, at), tid, off
