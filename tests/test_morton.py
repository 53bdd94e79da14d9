import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from tsvdag import morton


def test_child_index_convention():
    """Octant index is x | y<<1 | z<<2 (DESIGN §2)."""
    codes = morton.encode(np.array([1, 0, 0, 1]), np.array([0, 1, 0, 1]), np.array([0, 0, 1, 1]))
    assert codes.tolist() == [1, 2, 4, 7]


def test_leaf_bit_convention():
    """Bit x0|y0<<1|z0<<2|x1<<3|y1<<4|z1<<5: byte k is octant k of the leaf."""
    assert morton.leaf_bit(np.array([3]), np.array([0]), np.array([2])).tolist() == [1 | 8 | 32]
    assert morton.LEAF_OFFSETS[9].tolist() == [3, 0, 0]


@given(st.lists(st.tuples(*[st.integers(0, 2**21 - 1)] * 3), min_size=1, max_size=50))
def test_round_trip(points):
    p = np.array(points, dtype=np.int64)
    assert np.array_equal(morton.decode(morton.encode(p[:, 0], p[:, 1], p[:, 2])), p)


def test_order_is_lexicographic_in_interleaved_bits():
    p = np.random.default_rng(0).integers(0, 1024, size=(1000, 3))
    codes = morton.encode(p[:, 0], p[:, 1], p[:, 2])
    slow = [
        sum(
            ((int(x) >> b & 1) << (3 * b)) | ((int(y) >> b & 1) << (3 * b + 1)) | ((int(z) >> b & 1) << (3 * b + 2))
            for b in range(10)
        )
        for x, y, z in p
    ]
    assert codes.tolist() == slow
