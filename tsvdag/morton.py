"""Morton (Z-order) codes on the host, in numpy.

Conventions (DESIGN §2): the child (octant) index is ``x | y<<1 | z<<2``, so a Morton code
interleaves the bits of x, y, z with x in the lowest position. Codes are ``uint64`` and hold
up to 21 bits per axis (2^21 bricks per axis is far beyond the 64k³ = 2^14 bricks we need).

The bit index of voxel (x, y, z) inside a 4³ leaf is the 6-bit Morton code of (x&3, y&3, z&3),
so byte k of the uint64 leaf mask is octant k, and bit j of that byte is voxel
``(j&1, j>>1&1, j>>2&1)`` of the octant.
"""

from __future__ import annotations

import numpy as np

_U64 = np.uint64


def _spread3(v: np.ndarray) -> np.ndarray:
    """Insert two zero bits between the low 21 bits of ``v`` (uint64 -> uint64)."""
    v = v.astype(_U64) & _U64(0x1FFFFF)
    v = (v | (v << _U64(32))) & _U64(0x1F00000000FFFF)
    v = (v | (v << _U64(16))) & _U64(0x1F0000FF0000FF)
    v = (v | (v << _U64(8))) & _U64(0x100F00F00F00F00F)
    v = (v | (v << _U64(4))) & _U64(0x10C30C30C30C30C3)
    v = (v | (v << _U64(2))) & _U64(0x1249249249249249)
    return v


def _compact3(v: np.ndarray) -> np.ndarray:
    """Inverse of :func:`_spread3`: keep every third bit of ``v``."""
    v = v.astype(_U64) & _U64(0x1249249249249249)
    v = (v | (v >> _U64(2))) & _U64(0x10C30C30C30C30C3)
    v = (v | (v >> _U64(4))) & _U64(0x100F00F00F00F00F)
    v = (v | (v >> _U64(8))) & _U64(0x1F0000FF0000FF)
    v = (v | (v >> _U64(16))) & _U64(0x1F00000000FFFF)
    v = (v | (v >> _U64(32))) & _U64(0x1FFFFF)
    return v


def encode(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Morton codes of integer coordinates; each (n,) non-negative < 2^21 -> uint64 (n,)."""
    return _spread3(np.asarray(x)) | (_spread3(np.asarray(y)) << _U64(1)) | (_spread3(np.asarray(z)) << _U64(2))


def decode(code: np.ndarray) -> np.ndarray:
    """Coordinates of Morton codes: uint64 (n,) -> int64 (n, 3) as (x, y, z)."""
    code = np.asarray(code, dtype=_U64)
    return np.stack([_compact3(code), _compact3(code >> _U64(1)), _compact3(code >> _U64(2))], axis=-1).astype(np.int64)


def leaf_bit(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Bit index (0..63) of voxel (x, y, z) & 3 inside its 4³ leaf, as uint64 (n,)."""
    return encode(np.asarray(x) & 3, np.asarray(y) & 3, np.asarray(z) & 3)


# Offsets (x, y, z) of the 64 voxels of a leaf, indexed by bit: int64 (64, 3).
LEAF_OFFSETS = decode(np.arange(64, dtype=_U64))
