"""Length-limited Huffman codes against independent oracles.

The oracles are a classic heapq Huffman (unlimited cost), a brute force over length multisets
(limited cost), a literal package-merge over nested items (the authors' tie rules), and the
examples of Moffat 2019 that the authors' own unit tests use.
"""

import heapq
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsvdag.huffman import canonical_codes, code_lengths, decode_table, reverse_bits

# Frequency vectors with many zeros and ties, of up to 6·8·8 = 384 symbols.
FREQ = st.one_of(st.just(0), st.integers(1, 4), st.integers(0, 10**6))
FREQS = st.integers(2, 384).flatmap(lambda k: st.lists(FREQ, min_size=k, max_size=k))


def huffman_cost(freqs) -> int:
    """Cost sum(f·len) of a classic (unlimited) Huffman code: the sum of all merged weights."""
    heap = [int(f) for f in freqs]
    heapq.heapify(heap)
    cost = 0
    while len(heap) > 1:
        w = heapq.heappop(heap) + heapq.heappop(heap)
        cost += w
        heapq.heappush(heap, w)
    return cost


def huffman_depth(freqs) -> int:
    """Maximum code length of one classic Huffman tree (heapq, ties by insertion order)."""
    heap = [(int(f), i, 0) for i, f in enumerate(freqs)]
    heapq.heapify(heap)
    n = len(heap)
    while len(heap) > 1:
        fa, _, da = heapq.heappop(heap)
        fb, _, db = heapq.heappop(heap)
        heapq.heappush(heap, (fa + fb, n, max(da, db) + 1))
        n += 1
    return heap[0][2]


def brute_force_cost(freqs, limit) -> int:
    """Minimum sum(f·len) over all complete codes with lengths in 1..limit (small K only)."""
    f = sorted(freqs, reverse=True)
    best = None
    for lens in itertools.combinations_with_replacement(range(1, limit + 1), len(f)):
        if sum(1 << (limit - n) for n in lens) == 1 << limit:
            cost = sum(a * b for a, b in zip(f, lens, strict=True))
            best = cost if best is None else min(best, cost)
    return best


def literal_package_merge(freqs, limit) -> list[int]:
    """Package-merge on explicit nested items, as the authors' C++ orders them.

    An item is ``(freq, 0, symbol)`` for a leaf or ``(freq, 1, (child, child))`` for a package, so
    Python's tuple order is theirs: frequency, then leaf before package, then symbol or the
    children compared item by item.
    """
    leaves = [(int(f), 0, s) for s, f in enumerate(freqs)]
    levels = [sorted(leaves)]
    for _ in range(1, limit):
        prev = levels[-1]
        # zip drops an unpaired last item
        pkgs = [(a[0] + b[0], 1, (a, b)) for a, b in zip(prev[0::2], prev[1::2], strict=False)]
        levels.append(sorted(pkgs + leaves))
    lengths = [0] * len(freqs)
    take = 2 * len(freqs) - 2
    for level in reversed(levels):
        chosen = level[:take]
        for item in chosen:
            if item[1] == 0:
                lengths[item[2]] += 1
        take = 2 * sum(item[1] for item in chosen)
    return lengths


def kraft_ok(lengths, limit) -> bool:
    return sum(1 << (limit - int(n)) for n in lengths) == 1 << limit


def encode_stream(symbols, lengths, codes) -> int:
    """Concatenate the LSB-first codes of ``symbols`` into one integer, first code lowest."""
    out, pos = 0, 0
    for s in symbols:
        out |= int(codes[s]) << pos
        pos += int(lengths[s])
    return out


def decode_stream(stream: int, count: int, table) -> list[int]:
    mask = (1 << table.max_len) - 1
    out = []
    for _ in range(count):
        x = stream & mask
        out.append(int(table.symbol[x]))
        stream >>= int(table.length[x])
    return out


# --- code_lengths -------------------------------------------------------------------------------


def test_moffat_fig6_limited_with_authors_ties():
    """Moffat 2019 Fig. 6, limit 5: the lengths the authors' own unit test expects (ties included)."""
    lengths = code_lengths([20, 17, 6, 3, 2, 2, 2, 1, 1, 1], limit=5)
    assert lengths.dtype == np.int64
    assert lengths.tolist() == [2, 2, 3, 4, 4, 4, 4, 5, 5, 4]


def test_docstring_example():
    assert code_lengths([1, 1, 2, 4, 8], limit=3).tolist() == [3, 3, 3, 3, 1]
    assert code_lengths([1, 1, 2, 4, 8], limit=16).tolist() == [4, 4, 3, 2, 1]


@settings(max_examples=150, deadline=None)
@given(FREQS, st.data())
def test_kraft_equality_and_limit(freqs, data):
    k = len(freqs)
    limit = data.draw(st.integers((k - 1).bit_length(), 16), label="limit")
    lengths = code_lengths(freqs, limit)
    assert lengths.shape == (k,) and lengths.dtype == np.int64
    assert lengths.min() >= 1 and lengths.max() <= limit
    assert kraft_ok(lengths, limit)


@settings(max_examples=150, deadline=None)
@given(FREQS, st.data())
def test_cost_against_classic_huffman(freqs, data):
    """Never cheaper than Huffman; exactly as cheap when a Huffman tree fits within the limit."""
    limit = data.draw(st.integers((len(freqs) - 1).bit_length(), 16), label="limit")
    cost = int(np.dot(code_lengths(freqs, limit), freqs))
    assert cost >= huffman_cost(freqs)
    if huffman_depth(freqs) <= limit:
        assert cost == huffman_cost(freqs)


@settings(max_examples=100, deadline=None)
@given(st.lists(FREQ, min_size=2, max_size=6), st.data())
def test_cost_is_optimal_under_the_limit(freqs, data):
    limit = data.draw(st.integers((len(freqs) - 1).bit_length(), 5), label="limit")
    assert int(np.dot(code_lengths(freqs, limit), freqs)) == brute_force_cost(freqs, limit)


@settings(max_examples=100, deadline=None)
@given(
    st.integers(2, 64).flatmap(lambda k: st.lists(st.sampled_from([0, 1, 1, 2, 3, 5, 50]), min_size=k, max_size=k)),
    st.data(),
)
def test_matches_literal_package_merge(freqs, data):
    """Same lengths (not just the same cost) as package-merge on explicit nested items."""
    limit = data.draw(st.integers((len(freqs) - 1).bit_length(), 16), label="limit")
    assert code_lengths(freqs, limit).tolist() == literal_package_merge(freqs, limit)


@pytest.mark.parametrize(("k", "limit"), [(20, 16), (30, 16), (12, 8), (10, 5), (17, 12)])
def test_limit_binds_on_fibonacci_frequencies(k, limit):
    """Fibonacci weights make Huffman a chain of depth K-1, so the limit must cut it."""
    fib = [1, 1]
    while len(fib) < k:
        fib.append(fib[-1] + fib[-2])
    assert huffman_depth(fib) == k - 1 > limit
    lengths = code_lengths(fib, limit)
    assert lengths.max() == limit and kraft_ok(lengths, limit)
    assert int(np.dot(lengths, fib)) > huffman_cost(fib)


def test_zero_frequencies_get_codes():
    lengths = code_lengths([0, 0, 0, 7, 0, 3, 0, 0], limit=16)
    assert (lengths >= 1).all() and kraft_ok(lengths, 16)
    assert code_lengths([0] * 384, limit=16).tolist() == code_lengths([5] * 384, limit=16).tolist()
    assert code_lengths([0, 0, 0]).tolist() == [2, 2, 1]


@settings(max_examples=150, deadline=None)
@given(FREQS)
def test_ties_give_lower_symbol_ids_longer_codes(freqs):
    """The authors' rule: f[i] < f[j], or f[i] == f[j] with i < j, implies len[i] >= len[j]."""
    f = np.array(freqs)
    lengths = code_lengths(f)
    i, j = np.triu_indices(len(f), k=1)
    first = f[i] <= f[j]
    assert (lengths[i][first] >= lengths[j][first]).all()
    later = f[i] > f[j]
    assert (lengths[i][later] <= lengths[j][later]).all()


def test_equal_frequencies_exact():
    assert code_lengths([3, 3, 3]).tolist() == [2, 2, 1]
    assert code_lengths([1] * 5).tolist() == [3, 3, 2, 2, 2]
    assert code_lengths([1] * 8, limit=3).tolist() == [3] * 8  # K = 2^limit: all at the limit


def test_small_alphabets():
    assert code_lengths([]).tolist() == []
    assert code_lengths([0]).tolist() == [0]
    assert code_lengths([9], limit=0).tolist() == [0]
    assert code_lengths([0, 100]).tolist() == [1, 1]
    assert code_lengths([100, 0], limit=1).tolist() == [1, 1]


def test_infeasible_limit_raises():
    with pytest.raises(ValueError):
        code_lengths([1] * 5, limit=2)
    with pytest.raises(ValueError):
        code_lengths([1] * 385, limit=8)
    with pytest.raises(ValueError):
        code_lengths([1, 2], limit=0)
    with pytest.raises(ValueError):
        code_lengths([1, -2])
    assert code_lengths([1] * 4, limit=2).tolist() == [2, 2, 2, 2]


# --- canonical codes and decoding ---------------------------------------------------------------


def test_canonical_codes_moffat_table1():
    """Moffat 2019 Table 1 (MSB-first), and the same codes reversed as the authors store them."""
    lengths = [1, 2, 4, 5, 5, 5, 5, 5, 6, 6]
    msb = [0b0, 0b10, 0b1100, 0b11010, 0b11011, 0b11100, 0b11101, 0b11110, 0b111110, 0b111111]
    lsb = [0b0, 0b01, 0b0011, 0b01011, 0b11011, 0b00111, 0b10111, 0b01111, 0b011111, 0b111111]
    codes = canonical_codes(lengths)
    assert codes.dtype == np.uint64
    assert codes.tolist() == lsb
    assert reverse_bits(codes, np.array(lengths)).tolist() == msb


def test_decode_table_moffat_table1():
    lengths = [1, 2, 4, 5, 5, 5, 5, 5, 6, 6]
    table = decode_table(lengths, canonical_codes(lengths))
    assert table.symbol.shape == table.length.shape == (64,)
    assert table.symbol.dtype == table.length.dtype == np.int32
    assert table.decode(0b0) == (0, 1)
    assert table.decode(0b1101010) == (0, 1)
    assert table.decode(0b01) == (1, 2)
    assert table.decode(0b0011) == (2, 4)
    assert table.decode(0b1010011) == (2, 4)


@settings(max_examples=100, deadline=None)
@given(FREQS, st.data())
def test_codes_prefix_free_and_round_trip(freqs, data):
    k = len(freqs)
    limit = data.draw(st.integers((k - 1).bit_length(), 16), label="limit")
    lengths = code_lengths(freqs, limit)
    codes = canonical_codes(lengths)
    assert (codes >> lengths.astype(np.uint64) == 0).all()
    # No code is the low end (LSB-first prefix) of another.
    i, j = np.nonzero(lengths[:, None] <= lengths[None, :])
    other = i != j
    i, j = i[other], j[other]
    low = codes[j] & ((np.uint64(1) << lengths[i].astype(np.uint64)) - np.uint64(1))
    assert (low != codes[i]).all()
    table = decode_table(lengths, codes, limit)
    assert table.symbol.shape == (1 << int(lengths.max()),)
    assert (table.symbol >= 0).all()  # complete code: every bit pattern decodes
    symbols = data.draw(st.lists(st.integers(0, k - 1), max_size=200), label="symbols")
    stream = encode_stream(symbols, lengths, codes)
    assert decode_stream(stream, len(symbols), table) == symbols


def test_docstring_codes_and_table():
    lengths = code_lengths([1, 1, 2, 4, 8], limit=3)
    codes = canonical_codes(lengths)
    assert codes.tolist() == [0b001, 0b101, 0b011, 0b111, 0b0]
    table = decode_table(lengths, codes, limit=3)
    assert table.symbol.tolist() == [4, 0, 4, 2, 4, 1, 4, 3]
    assert table.length.tolist() == [1, 3, 1, 3, 1, 3, 1, 3]


def test_one_and_two_symbols():
    lengths = code_lengths([42])
    codes = canonical_codes(lengths)
    assert codes.tolist() == [0]
    table = decode_table(lengths, codes)
    assert table.symbol.tolist() == [0] and table.length.tolist() == [0] and table.max_len == 0
    assert decode_stream(0, 3, table) == [0, 0, 0]

    lengths = code_lengths([5, 0])
    codes = canonical_codes(lengths)
    assert lengths.tolist() == [1, 1] and codes.tolist() == [0, 1]
    table = decode_table(lengths, codes)
    assert table.symbol.tolist() == [0, 1] and table.length.tolist() == [1, 1]


def test_invalid_codes_rejected():
    with pytest.raises(ValueError):
        canonical_codes([1, 1, 1])  # Kraft sum 3/2
    with pytest.raises(ValueError):
        decode_table([1, 2], [0, 0])  # "0" is a prefix of "00"
    with pytest.raises(ValueError):
        decode_table([17, 1], [0, 1])  # above the limit
    with pytest.raises(ValueError):
        decode_table([], [])
