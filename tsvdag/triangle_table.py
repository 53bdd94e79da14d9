"""The voxelizer's per-triangle constants, packed one row per triangle (Schwarz & Seidel 2010;
DESIGN §6): the plane and the three edge tests of each axis plane, in float32, computed as the
authors compute them. :mod:`tsvdag.voxel_kernel` evaluates them per voxel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_F = np.float32
_HALF = _F(0.5)
_ONE = _F(1.0)
_ZERO = _F(0.0)
OTHER_AXES = ((1, 2), (2, 0), (0, 1))  # the two axes spanning the plane orthogonal to each axis

# Columns of the packed table: the normal, the two plane offsets, for each axis plane the three
# edge normals (2 each) and offsets, and whether that plane's edge tests apply.
NRM, D1, D2, EDGES, HAS_PLANE = 0, 3, 4, 5, 32
TABLE_WIDTH = 35


@dataclass(frozen=True)
class TriangleTable:
    """Non-degenerate triangles of one tile with their test constants, float32 unless noted.

    v: (T, 3, 3) vertices; n: (T, 3) unnormalised normal; lo, hi: (T, 3) bounding box;
    dominant: int (T,) axis of the largest |n|; table: (T, TABLE_WIDTH) the constants of the
    plane and edge tests packed per triangle, so that a candidate voxel gathers one row;
    kept: int64 (T,) the row of each triangle in the input of :func:`triangle_table`.
    """

    v: np.ndarray
    n: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    dominant: np.ndarray
    table: np.ndarray
    kept: np.ndarray


def _edge_cols(axis: int, edge: int) -> tuple[int, int, int]:
    base = EDGES + 9 * axis + 3 * edge
    return base, base + 1, base + 2


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def _argmax_abs(abs_n: np.ndarray) -> np.ndarray:
    """Index of the largest component with the authors' tie rule, int (T,)."""
    x, y, z = abs_n[:, 0], abs_n[:, 1], abs_n[:, 2]
    return np.where(x > y, np.where(x > z, 0, 2), np.where(y > z, 1, 2))


def triangle_table(v: np.ndarray, conservative: bool) -> TriangleTable:
    """Constants for triangles with vertices v, float32 (T, 3, 3), degenerate ones removed."""
    e = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)
    a, b = e[:, 0], e[:, 1]
    n = np.stack(
        [
            a[:, 1] * b[:, 2] - b[:, 1] * a[:, 2],
            a[:, 2] * b[:, 0] - b[:, 2] * a[:, 0],
            a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1],
        ],
        axis=-1,
    )
    keep = np.any(n != 0, axis=1)
    kept = np.flatnonzero(keep)
    v, e, n = v[keep], e[keep], n[keep]
    abs_n = np.abs(n)
    dominant = _argmax_abs(abs_n)
    v0 = v[:, 0]
    if conservative:
        c = np.where(n > 0, _ONE, _ZERO)
        d1 = _dot3(n, c - v0)
        d2 = _dot3(n, (_ONE - c) - v0)
    else:
        half_n = _HALF * np.take_along_axis(abs_n, dominant[:, None], axis=1)[:, 0]
        base = _dot3(n, _HALF - v0)
        d1 = base + half_n
        d2 = base - half_n
    table = np.empty((v.shape[0], TABLE_WIDTH), _F)
    table[:, NRM : NRM + 3], table[:, D1], table[:, D2] = n, d1, d2
    table[:, HAS_PLANE : HAS_PLANE + 3] = abs_n > 0
    for axis, (a1, a2) in enumerate(OTHER_AXES):
        sign = np.where(n[:, axis] >= 0, _ONE, -_ONE)[:, None]
        n0 = -e[:, :, a2] * sign  # (T, 3 edges)
        n1 = e[:, :, a1] * sign
        p0, p1 = v[:, :, a1], v[:, :, a2]
        if conservative:
            d = (-(n0 * p0 + n1 * p1) + np.maximum(_ZERO, n0)) + np.maximum(_ZERO, n1)
        else:
            a0, a1_ = np.abs(n0), np.abs(n1)
            d = (n0 * (_HALF - p0) + n1 * (_HALF - p1)) + _HALF * np.where(a0 > a1_, a0, a1_)
        for edge in range(3):
            c0, c1, c2 = _edge_cols(axis, edge)
            table[:, c0], table[:, c1], table[:, c2] = n0[:, edge], n1[:, edge], d[:, edge]
    return TriangleTable(v=v, n=n, lo=v.min(axis=1), hi=v.max(axis=1), dominant=dominant, table=table, kept=kept)
