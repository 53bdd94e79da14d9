"""Length-limited Huffman codes for the Transform IDs (paper §5.1, DESIGN §5).

The code lengths come from the package-merge algorithm as Moffat presents it ("Huffman Coding",
ACM Computing Surveys 52(4), 2019, Algorithm 3), with the tie rules of the authors' C++, so that
equal frequencies give the same lengths, and hence the same byte sizes, as theirs. Every symbol
gets a code, including those of frequency 0, because the authors build the code over all
`(6 if A)·(8 if S)·(8 if T)` type values.

**Package-merge.** An *item* is a leaf (a frequency and a symbol) or a package (two items of the
level below, frequency = their sum). Items are totally ordered by

1. frequency;
2. at equal frequency, a leaf before a package;
3. two leaves by symbol id; two packages by their child sequences, compared item by item in this
   same order. Packages are made from consecutive pairs of an already sorted level, so this rule
   reduces to the order in which the packages were made.

With K symbols and limit L:

- ``level[0]`` = the K leaves, sorted;
- ``level[l]`` (l = 1 .. L-1) = packages of the consecutive pairs of ``level[l-1]`` (an unpaired
  last item is dropped) together with all K leaves again, sorted;
- ``sol[L-1]`` = the smallest 2K-2 items of ``level[L-1]``; ``sol[l]`` (l = L-2 .. 0) = the
  smallest 2p items of ``level[l]``, p = the number of packages in ``sol[l+1]``. Those are exactly
  the children of the packages chosen one level up;
- the length of symbol s = the number of levels whose ``sol`` holds leaf s.

The levels hold at most 2K-1 items, and ``level[L-1]`` has at least 2K-2 of them exactly when
``2^L >= K``. The lengths satisfy Kraft's equality ``sum(2^-len) == 1`` (for K >= 2) and minimise
``sum(f·len)`` among codes with lengths at most L.

**The authors' tie rule.** A lower frequency, or an equal frequency and a lower symbol id, sorts
first at every level, and each ``sol`` is a prefix of its level. So if ``f[i] < f[j]``, or
``f[i] == f[j]`` and ``i < j``, then ``len[i] >= len[j]``: among equal frequencies the *lower*
symbol id gets the longer (or the same) code.

**Worked example.** Frequencies ``[1, 1, 2, 4, 8]`` (symbols s0..s4), limit 3, so 2K-2 = 8.
Brackets are packages:

    level[0]: s0:1  s1:1  s2:2  s3:4  s4:8
    level[1]: s0:1  s1:1  s2:2  [s0 s1]:2  s3:4  [s2 s3]:6  s4:8
    level[2]: s0:1  s1:1  s2:2  [s0 s1]:2  s3:4  [s2 [s0 s1]]:4  s4:8  [s3 [s2 s3]]:10

``sol[2]`` = all 8 items of ``level[2]`` (leaves s0..s4 and 3 packages), ``sol[1]`` = the first 6
items of ``level[1]`` (leaves s0..s3 and 2 packages), ``sol[0]`` = the first 4 leaves s0..s3.
Counting leaves gives lengths ``[3, 3, 3, 3, 1]``, cost 32. Plain Huffman would give
``[4, 4, 3, 2, 1]``, cost 30, which breaks the limit. At frequencies 2 and 4 the leaf sorts
before the package of the same frequency.

**Canonical codes, stored LSB-first.** Symbols are sorted by (length, symbol id); with
``M = max(len)`` and an accumulator ``A`` that starts at 0, each symbol gets the MSB-first code
``A >> (M - len)``, and then ``A += 1 << (M - len)``. The bits of each code are then reversed
within its length, so that the first code bit is bit 0 of the pointer (DESIGN §5). In the example
s4 = ``0`` and s0..s3 = ``100, 101, 110, 111``, stored as s4 = 0b0, s0 = 0b001, s1 = 0b101,
s2 = 0b011, s3 = 0b111. The authors sort by length alone, with an unstable sort. Which symbol of
a given length gets which codeword changes no size, only the bits.

**Decoding** uses a table of ``2^M`` entries indexed by the low M bits of the stream:
``symbol[x]`` and ``length[x]`` give the first code and how many bits it uses. In the example
every even x decodes to s4 (1 bit), and x = 1, 5, 3, 7 decode to s0, s1, s2, s3 (3 bits).

Edge cases: K = 0 gives no lengths. K = 1 gives length 0: the one symbol costs no bits, and its
decode table has a single entry. ``2^limit < K`` raises ``ValueError``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

_U64 = np.uint64
IntArray = Sequence[int] | np.ndarray  # any 1-D integer sequence
MAX_CODE_BITS = 63  # codes are uint64, and the accumulator 2^M must fit too


def _as_freqs(freqs: IntArray) -> np.ndarray:
    """Validated frequencies: any 1-D non-negative integer sequence -> int64 (K,)."""
    f = np.asarray(freqs)
    if f.ndim != 1:
        raise ValueError(f"frequencies must be 1-D, got shape {f.shape}")
    if f.size == 0:
        return np.zeros(0, np.int64)
    if f.dtype.kind not in "iub":
        raise TypeError(f"frequencies must be integers, got dtype {f.dtype}")
    if (f < 0).any():
        raise ValueError("frequencies must be non-negative")
    return f.astype(np.int64)


def _package_levels(freqs: np.ndarray, limit: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The sorted item lists ``level[0 .. limit-1]`` of package-merge.

    freqs: int64 (K,). Returns, per level, ``(freq, symbol)``, both int64 (n_l,) in item order,
    where ``symbol`` is the leaf's symbol id or -1 for a package. A stable sort of
    ``[sorted leaves, packages in creation order]`` gives exactly the item order of the module
    docstring: leaves first at equal frequency, then by symbol, and packages in creation order.
    """
    leaf_sym = np.argsort(freqs, kind="stable")  # by (frequency, symbol id)
    leaf_f = freqs[leaf_sym]
    levels = [(leaf_f, leaf_sym)]
    for _ in range(1, limit):
        f, _sym = levels[-1]
        n = f.shape[0] // 2 * 2
        pkg_f = f[0:n:2] + f[1:n:2]  # non-decreasing, since f is
        all_f = np.concatenate([leaf_f, pkg_f])
        all_sym = np.concatenate([leaf_sym, np.full(pkg_f.shape[0], -1, np.int64)])
        order = np.argsort(all_f, kind="stable")
        levels.append((all_f[order], all_sym[order]))
    return levels


def _count_selected_leaves(levels: list[tuple[np.ndarray, np.ndarray]], num_symbols: int) -> np.ndarray:
    """Code lengths from the solution prefixes: int64 (K,), leaf occurrences over all ``sol[l]``."""
    lengths = np.zeros(num_symbols, np.int64)
    take = 2 * num_symbols - 2
    for _f, sym in reversed(levels):
        if take > sym.shape[0]:
            raise RuntimeError(f"package-merge: need {take} items, level has {sym.shape[0]}")
        chosen = sym[:take]
        np.add.at(lengths, chosen[chosen >= 0], 1)
        take = 2 * int(np.count_nonzero(chosen < 0))
    return lengths


def _kraft_numerator(lengths: np.ndarray, bits: int) -> int:
    """``2^bits · sum(2^-len)`` over the non-zero lengths, exactly (a Python int); lengths <= bits.

    Summed per length (at most 64 terms), not per symbol: 8! symbols at every level of an
    encoding of the group of all octant permutations."""
    n = np.asarray(lengths, np.int64)
    per_length = np.bincount(n[n > 0], minlength=bits + 1)
    return sum(int(c) << (bits - b) for b, c in enumerate(per_length.tolist()) if b > 0 and c)


def code_lengths(freqs: IntArray, limit: int = 16) -> np.ndarray:
    """Optimal code lengths of at most ``limit`` bits with the authors' tie rules.

    freqs: (K,) non-negative integers, zeros allowed. Returns int64 (K,): all >= 1 for K >= 2,
    ``[0]`` for K = 1, empty for K = 0. Raises ``ValueError`` when ``2^limit < K``.
    """
    f = _as_freqs(freqs)
    k = f.shape[0]
    if limit < 0:
        raise ValueError(f"limit must be >= 0, got {limit}")
    if k > (1 << limit):
        raise ValueError(f"{k} symbols do not fit in codes of at most {limit} bits")
    if k <= 1:
        return np.zeros(k, np.int64)
    lengths = _count_selected_leaves(_package_levels(f, limit), k)
    if lengths.min() < 1 or lengths.max() > limit or _kraft_numerator(lengths, limit) != 1 << limit:
        raise RuntimeError(f"package-merge produced an invalid code: {lengths.tolist()}")
    return lengths


def _as_lengths(lengths: IntArray) -> np.ndarray:
    """Validated code lengths: 1-D integers in [0, MAX_CODE_BITS] -> int64 (K,)."""
    n = np.asarray(lengths)
    if n.ndim != 1 or (n.size and n.dtype.kind not in "iu"):
        raise ValueError(f"lengths must be a 1-D integer array, got shape {n.shape} dtype {n.dtype}")
    n = n.astype(np.int64)
    if n.size and (n.min() < 0 or n.max() > MAX_CODE_BITS):
        raise ValueError(f"lengths must lie in [0, {MAX_CODE_BITS}]")
    return n


def reverse_bits(codes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Reverse each code within its own length (MSB-first <-> LSB-first).

    codes: uint64 (K,), each < 2^len; lengths: int64 (K,). Returns uint64 (K,).
    """
    codes = np.asarray(codes, _U64)
    out = np.zeros_like(codes)
    for b in range(int(lengths.max(initial=0))):
        live = lengths > b
        shift = np.where(live, lengths - 1 - b, 0).astype(_U64)
        bit = (codes >> _U64(b)) & _U64(1)
        out |= np.where(live, bit << shift, _U64(0))
    return out


def canonical_codes(lengths: IntArray) -> np.ndarray:
    """Canonical codewords, stored LSB-first (first code bit = bit 0).

    lengths: (K,) integers; 0 means no code, except for the single symbol of a 1-symbol
    alphabet. Returns uint64 (K,), with code 0 where the length is 0. Raises ``ValueError``
    if ``sum(2^-len) > 1``.
    """
    n = _as_lengths(lengths)
    codes = np.zeros(n.shape[0], _U64)
    m = int(n.max(initial=0))
    if _kraft_numerator(n, m) > 1 << m:
        raise ValueError(f"lengths violate Kraft's inequality: {n.tolist()}")
    order = np.lexsort((np.arange(n.shape[0]), n))  # by (length, symbol id)
    coded = order[n[order] > 0]
    # the accumulator before each symbol: the sum of the earlier steps 2^(M - len), at most 2^M
    # (Kraft, checked above), so exact in uint64 for M <= 63
    shift = (m - n[coded]).astype(_U64)
    step = _U64(1) << shift
    acc = np.cumsum(step, dtype=_U64) - step
    codes[coded] = acc >> shift
    return reverse_bits(codes, n)


class DecodeTable(NamedTuple):
    """Lookup table for LSB-first codes. Index with the low ``max_len`` bits of the stream.

    symbol: int32 (2^max_len,), the first symbol, or -1 where no code matches (only for
    incomplete codes). length: int32 (2^max_len,), its length in bits (0 where no code matches).
    """

    symbol: np.ndarray
    length: np.ndarray

    @property
    def max_len(self) -> int:
        """Bits the table looks at (log2 of its size)."""
        return int(self.symbol.shape[0]).bit_length() - 1

    def decode(self, bits: int) -> tuple[int, int]:
        """(symbol, length) of the code at the low end of ``bits`` (a non-negative int)."""
        x = bits & ((1 << self.max_len) - 1)
        return int(self.symbol[x]), int(self.length[x])


def decode_table(lengths: IntArray, codes: IntArray, limit: int = 16) -> DecodeTable:
    """The 2^max_len-entry decoding table of an LSB-first prefix code.

    lengths: (K,) integers <= limit; codes: (K,) LSB-first codewords, each < 2^len. For
    max_len = 0 (a single symbol of length 0) the table has one entry. Symbols of length 0 are
    otherwise skipped. Raises ``ValueError`` for an empty alphabet, a length above ``limit``,
    or codes that are not prefix-free.
    """
    n = _as_lengths(lengths)
    c = np.asarray(codes).astype(_U64)
    if c.shape != n.shape:
        raise ValueError(f"lengths {n.shape} and codes {c.shape} differ in shape")
    if n.shape[0] == 0:
        raise ValueError("no symbols to decode")
    m = int(n.max())
    if m > limit:
        raise ValueError(f"code length {m} exceeds limit {limit}")
    if (c >> n.astype(_U64)).any():
        raise ValueError("a code has bits above its length")
    symbol = np.full(1 << m, -1, np.int32)
    length = np.zeros(1 << m, np.int32)
    if m == 0:
        if n.shape[0] > 1:
            raise ValueError("several symbols with no code bits")
        symbol[0] = 0
        return DecodeTable(symbol, length)
    # every table entry whose low bits are a symbol's code: code | k << bits, k < 2^(m - bits)
    syms = np.flatnonzero(n)
    bits = n[syms].astype(np.int64)
    span = np.int64(1) << (m - bits)
    if int(span.sum()) > 1 << m:  # more entries claimed than the table has (also bounds the arrays)
        raise ValueError("the codes are not prefix-free: their Kraft sum exceeds 1")
    owner = np.repeat(np.arange(syms.shape[0]), span)
    k = np.arange(owner.shape[0], dtype=np.int64) - np.repeat(np.cumsum(span) - span, span)
    idx = c[syms].astype(np.int64)[owner] | (k << bits[owner])
    first = np.full(1 << m, syms.shape[0], np.int64)
    np.minimum.at(first, idx, owner)
    clash = owner > first[idx]  # an entry another (earlier) symbol's code covers already
    if clash.any():
        raise ValueError(f"code of symbol {syms[owner[clash].min()]} is not prefix-free")
    symbol[idx] = syms[owner]
    length[idx] = bits[owner]
    return DecodeTable(symbol, length)
