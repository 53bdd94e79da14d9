"""Surface voxelization of triangle meshes into 4³ bricks (Schwarz & Seidel 2010; DESIGN §6).

Two modes, both decided per voxel by the triangle–box tests of Schwarz & Seidel:

* ``separability=6`` (default): 6-separating ("thin") surface voxelization. A voxel is set when
  the triangle plane passes within half a voxel of its centre along the dominant normal axis
  and the voxel's projections onto the three axis planes pass the 6-separating edge tests.
* ``separability=26``: conservative voxelization: every voxel the triangle touches.

To agree bit for bit with the authors' voxelizer, the tests are evaluated in float32 with the
same operation order, on the same mesh-to-grid mapping (uniform scale so the largest extent
of the bounds of all vertices maps to [0, R], offset at the lower bound), and in the same
tile-local coordinates: the authors split the grid into 2^d tiles per axis,
d = max(bit_width(R-1) - 14, 1), and voxelize each tile with the mesh translated by minus the
tile's corner, which changes float rounding. Degenerate triangles (zero cross product in tile
coordinates) are skipped.

Vectorisation: instead of testing every voxel of a triangle's bounding box, we enumerate the
columns of its box along the dominant normal axis, keep those that pass the (exact) 2D test in
that plane, and test only the 2–4 voxels per column around the plane's depth, found in float64
with a generous margin. Because the float32 tests decide, the result is the same as testing the
whole box. Work is chunked so memory is bounded by the chunk and the output bricks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from tsvdag import morton
from tsvdag.bricks import Bricks, check_resolution
from tsvdag.errors import TsvdagInputError

_F = np.float32
_HALF = _F(0.5)
_ONE = _F(1.0)
_ZERO = _F(0.0)
OTHER_AXES = ((1, 2), (2, 0), (0, 1))  # the two axes spanning the plane orthogonal to each axis
CHUNK_COLUMNS = 1 << 20  # bounding-box columns processed at once (memory ~ 100 B each)


def fit_to_grid(vertices: np.ndarray, resolution: int) -> np.ndarray:
    """Map mesh vertices into grid coordinates [0, R]³ exactly as the authors do, float32 (V, 3).

    scale = float32(R) / max extent; v' = (v - lower) * scale, all in float32.
    """
    v = np.asarray(vertices, dtype=_F)
    lower = v.min(axis=0)
    extent = v.max(axis=0) - lower
    scale = _F(resolution) / extent.max()
    return (v + (-lower)) * scale


@dataclass(frozen=True)
class _Triangles:
    """Per-triangle constants of the Schwarz–Seidel tests for one tile, float32 unless noted.

    v: (T, 3, 3) vertices; n: (T, 3) normal (unnormalised); d1, d2: (T,) plane offsets;
    lo, hi: (T, 3) bounding box; ne: (T, 3 axes, 3 edges, 2) edge normals in each axis plane;
    de: (T, 3, 3) edge offsets; has_plane: bool (T, 3) = |n[axis]| > 0; dominant: int (T,).
    """

    v: np.ndarray
    n: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    ne: np.ndarray
    de: np.ndarray
    has_plane: np.ndarray
    dominant: np.ndarray


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def _argmax_abs(abs_n: np.ndarray) -> np.ndarray:
    """Index of the largest component with the authors' tie rule, int (T,)."""
    x, y, z = abs_n[:, 0], abs_n[:, 1], abs_n[:, 2]
    return np.where(x > y, np.where(x > z, 0, 2), np.where(y > z, 1, 2))


def _triangle_tables(v: np.ndarray, conservative: bool) -> _Triangles:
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
    ne = np.empty((v.shape[0], 3, 3, 2), _F)
    de = np.empty((v.shape[0], 3, 3), _F)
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
        ne[:, axis, :, 0], ne[:, axis, :, 1], de[:, axis] = n0, n1, d
    return _Triangles(
        v=v, n=n, d1=d1, d2=d2, lo=v.min(axis=1), hi=v.max(axis=1), ne=ne, de=de,
        has_plane=abs_n > 0, dominant=dominant,
    )


def _passes_plane_2d(tri: _Triangles, t: np.ndarray, axis: int, p: np.ndarray) -> np.ndarray:
    """Schwarz–Seidel 2D test in the plane orthogonal to ``axis``.

    t: int (k,) triangle indices; p: float32 (k, 3) voxel corners. Returns bool (k,).
    """
    a1, a2 = OTHER_AXES[axis]
    q1, q2 = p[:, a1], p[:, a2]
    lo, hi = tri.lo[t], tri.hi[t]
    ok = ~((q1 + _ONE < lo[:, a1]) | (q2 + _ONE < lo[:, a2]) | (q1 > hi[:, a1]) | (q2 > hi[:, a2]))
    ne, de = tri.ne[t, axis], tri.de[t, axis]
    inside = np.ones_like(ok)
    for i in range(3):
        inside &= (q1 * ne[:, i, 0] + q2 * ne[:, i, 1]) + de[:, i] >= 0
    return ok & (inside | ~tri.has_plane[t, axis])


def _passes_plane_3d(tri: _Triangles, t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Triangle-plane test: the plane crosses the voxel's critical segment. bool (k,)."""
    d = _dot3(tri.n[t], p)
    return (d + tri.d1[t]) * (d + tri.d2[t]) <= 0


def _columns(tri: _Triangles, t: np.ndarray, axis: int, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Columns along ``axis`` of the clamped bounding boxes of triangles t (all dominant on axis).

    Returns (triangle index, u, v) of every column, int64 (k,), with u, v the coordinates on
    OTHER_AXES[axis].
    """
    a1, a2 = OTHER_AXES[axis]
    u0 = np.clip(np.floor(tri.lo[t, a1]).astype(np.int64) - 1, 0, size - 1)
    u1 = np.clip(np.floor(tri.hi[t, a1]).astype(np.int64) + 1, 0, size - 1)
    w0 = np.clip(np.floor(tri.lo[t, a2]).astype(np.int64) - 1, 0, size - 1)
    w1 = np.clip(np.floor(tri.hi[t, a2]).astype(np.int64) + 1, 0, size - 1)
    nu = u1 - u0 + 1
    count = nu * (w1 - w0 + 1)
    idx = np.repeat(np.arange(t.shape[0]), count)
    local = np.arange(idx.shape[0]) - np.repeat(np.cumsum(count) - count, count)
    return t[idx], u0[idx] + local % nu[idx], w0[idx] + local // nu[idx]


def _column_voxels(
    tri: _Triangles, t: np.ndarray, axis: int, u: np.ndarray, w: np.ndarray, size: int, conservative: bool
) -> np.ndarray:
    """Voxels (k, 3) int64 in tile coordinates of triangle t that pass every test."""
    a1, a2 = OTHER_AXES[axis]
    p = np.zeros((t.shape[0], 3), _F)
    p[:, a1], p[:, a2] = u, w
    keep = _passes_plane_2d(tri, t, axis, p)
    t, u, w = t[keep], u[keep], w[keep]
    # Depth of the triangle plane at the column centre, float64: only to pick candidates.
    n = tri.n[t].astype(np.float64)
    offset = _dot3(n, tri.v[t, 0].astype(np.float64))
    depth = (offset - n[:, a1] * (u + 0.5) - n[:, a2] * (w + 0.5)) / n[:, axis]
    spread = 0.5 * (np.abs(n[:, a1]) + np.abs(n[:, a2])) / np.abs(n[:, axis]) if conservative else 0.0
    margin = 0.05 + 1e-5 * size
    first = np.clip(np.ceil(depth - spread - 1.0 - margin), 0, size - 1).astype(np.int64)
    last = np.clip(np.floor(depth + spread + margin), 0, size - 1).astype(np.int64)
    count = np.maximum(last - first + 1, 0)
    idx = np.repeat(np.arange(t.shape[0]), count)
    depth_idx = first[idx] + np.arange(idx.shape[0]) - np.repeat(np.cumsum(count) - count, count)
    t = t[idx]
    vox = np.empty((t.shape[0], 3), np.int64)
    vox[:, a1], vox[:, a2], vox[:, axis] = u[idx], w[idx], depth_idx
    p = vox.astype(_F)
    keep = _passes_plane_3d(tri, t, p)
    keep &= _passes_plane_2d(tri, t, a1, p)
    keep &= _passes_plane_2d(tri, t, a2, p)
    return vox[keep]


def tile_depth(resolution: int) -> int:
    """Tiles per axis = 2^tile_depth, as in the authors' hierarchical voxelizer."""
    return max((resolution - 1).bit_length() - 14, 1)


def _chunks(counts: np.ndarray, budget: int) -> Iterator[slice]:
    """Consecutive slices whose summed counts stay near ``budget`` (at least one item each)."""
    ends = np.cumsum(counts)
    start = 0
    while start < counts.shape[0]:
        base = ends[start - 1] if start else 0
        stop = max(int(np.searchsorted(ends, base + budget, side="right")), start + 1)
        yield slice(start, stop)
        start = stop


def voxelize_triangles(
    grid_vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int,
    separability: int = 6,
    progress: bool = False,
) -> Bricks:
    """Voxelize triangles already in grid coordinates (see :func:`fit_to_grid`).

    Args:
        grid_vertices: float32 (V, 3) in [0, R]³ (parts outside the grid are clipped).
        faces: int (F, 3) vertex indices.
        resolution: R, a power of two in [4, 65536].
        separability: 6 (default, thin surface) or 26 (conservative).
    Returns: the voxel set as :class:`Bricks`.
    """
    resolution = check_resolution(resolution)
    if separability not in (6, 26):
        raise TsvdagInputError(f"separability must be 6 or 26, got {separability!r}")
    conservative = separability == 26
    verts = np.asarray(grid_vertices, dtype=_F)[np.asarray(faces, dtype=np.int64)]  # (F, 3, 3)
    per_axis = 1 << tile_depth(resolution)
    size = resolution // per_axis
    lo_all, hi_all = verts.min(axis=1), verts.max(axis=1)
    tiles = morton.decode(np.arange(per_axis**3, dtype=np.uint64))
    keys_out, masks_out = [], []
    bar = _progress(progress, len(faces) * 1.0)
    for tile in tiles:
        start = (tile * size).astype(_F)
        near = np.all((hi_all >= start - 1) & (lo_all <= start + size + 1), axis=1)
        if not near.any():
            continue
        tri = _triangle_tables(verts[near] + (-start), conservative)
        tile_keys, tile_masks = [], []
        for axis in range(3):
            t_axis = np.flatnonzero(tri.dominant == axis)
            if t_axis.size == 0:
                continue
            a1, a2 = OTHER_AXES[axis]
            ext1 = np.clip(tri.hi[t_axis, a1], 0, size) - np.clip(tri.lo[t_axis, a1], 0, size) + 3
            ext2 = np.clip(tri.hi[t_axis, a2], 0, size) - np.clip(tri.lo[t_axis, a2], 0, size) + 3
            for part in _chunks((ext1 * ext2).astype(np.int64), CHUNK_COLUMNS):
                t, u, w = _columns(tri, t_axis[part], axis, size)
                vox = _column_voxels(tri, t, axis, u, w, size, conservative) + (tile * size)
                if vox.shape[0]:
                    b = Bricks.from_voxels_unchecked(vox, resolution)
                    tile_keys.append(b.keys)
                    tile_masks.append(b.masks)
                bar.update(part.stop - part.start)
        if tile_keys:
            merged = Bricks.from_keys_and_bits(resolution, np.concatenate(tile_keys), np.concatenate(tile_masks))
            keys_out.append(merged.keys)
            masks_out.append(merged.masks)
    bar.close()
    if not keys_out:
        return Bricks.empty(resolution)
    keys, masks = np.concatenate(keys_out), np.concatenate(masks_out)
    if size >= 4:  # tiles are whole bricks in Morton order: already sorted and disjoint
        return Bricks(resolution, keys, masks)
    return Bricks.from_keys_and_bits(resolution, keys, masks)


def _progress(enabled: bool, total: float):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, desc="voxelize", unit="tri", unit_scale=True, leave=False)


def voxelize_mesh(
    vertices: np.ndarray, faces: np.ndarray, resolution: int, separability: int = 6, progress: bool = False
) -> Bricks:
    """Voxelize a mesh given in its own units: fit to the grid (DESIGN §6), then voxelize."""
    resolution = check_resolution(resolution)
    return voxelize_triangles(fit_to_grid(vertices, resolution), faces, resolution, separability, progress)
