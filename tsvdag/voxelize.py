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

Instead of testing every voxel of a triangle's bounding box, the compiled kernel
(:mod:`tsvdag.voxel_kernel`) walks the columns of its box along the dominant normal axis, keeps
those that pass the (exact) 2D test in that plane, and tests only the 2–5 voxels per column
around the plane's depth, found in float64 with a generous margin. Because the float32 tests
decide, the result is the same as testing the whole box. The kernel fills buffers of
CHUNK_VOXELS voxels, each reduced to bricks at once, so memory is bounded by the buffer and the
output bricks.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from tsvdag import morton
from tsvdag.bricks import Bricks, check_resolution
from tsvdag.dag import level_bar
from tsvdag.errors import TsvdagInputError
from tsvdag.kernels import kernel
from tsvdag.meshio import check_mesh
from tsvdag.triangle_table import triangle_table

_F = np.float32
# 6-separating (the authors' default), 26-separating (conservative), SymVox's (tsvdag.symvox)
VOXELIZATIONS = (6, 26, "symvox")
CHUNK_COLUMNS = 1 << 20  # bounding boxes' columns per chunk when finding the triangles near boxes
CHUNK_VOXELS = 1 << 17  # brick entries emitted per kernel call (32 B each, and as much scratch)


def fit_to_grid(vertices: np.ndarray, resolution: int) -> np.ndarray:
    """Map mesh vertices into grid coordinates [0, R]³ exactly as the authors do, float32 (V, 3).

    scale = float32(R) / max extent; v' = (v - lower) * scale, all in float32.
    """
    v = np.asarray(vertices, dtype=_F)
    lower = v.min(axis=0)
    extent = v.max(axis=0) - lower
    scale = _F(resolution) / extent.max()
    return (v + (-lower)) * scale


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


def voxelizer_tile_size(resolution: int) -> int:
    """Width S of the authors' voxelizer tiles: R / 2^tile_depth(R) (R/2 up to R = 32768)."""
    resolution = check_resolution(resolution)
    return resolution >> tile_depth(resolution)


def _check_power_of_two(value, name: str, minimum: int, maximum: int) -> int:
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise TsvdagInputError(f"{name} must be an integer, got {value!r}") from None
    if v != value or v <= 0 or v & (v - 1) or not minimum <= v <= maximum:
        raise TsvdagInputError(f"{name} must be a power of two in [{minimum}, {maximum}], got {value!r}")
    return v


def _check_origins(origins, size: int, resolution: int | None = None) -> np.ndarray:
    """Box corners as int64 (n, 3): non-negative multiples of size (inside the grid if given)."""
    o = np.asarray(origins)
    if o.ndim == 1:
        o = o.reshape(1, -1)
    if o.ndim != 2 or o.shape[1] != 3:
        raise TsvdagInputError(f"box origins must have shape (3,) or (n, 3), got {np.shape(origins)}")
    if o.size and not np.issubdtype(o.dtype, np.integer):
        raise TsvdagInputError(f"box origins must be integers, got dtype {o.dtype}")
    o = o.astype(np.int64)
    if np.any(o < 0) or np.any(o % size):
        raise TsvdagInputError(f"box origins must be non-negative multiples of the box size {size}")
    if resolution is not None and np.any(o + size > resolution):
        raise TsvdagInputError(f"box [origin, origin + {size}) leaves the grid [0, {resolution})³")
    return o


def tile_origins(resolution: int, size: int) -> np.ndarray:
    """Lower corners of the tiles of width ``size`` of a resolution³ grid, int64 (n, 3).

    n = (resolution / size)³, in Morton order of the tiles: for size >= 4 the tiles' Bricks,
    concatenated in this order, are sorted like one Bricks of the whole grid.
    """
    resolution = check_resolution(resolution)
    size = _check_power_of_two(size, "tile size", 1, resolution)
    per_axis = resolution // size
    return morton.decode(np.arange(per_axis**3, dtype=np.uint64)) * size


DIRECT_BOXES = 16  # boxes tested face by face (a one-tile build's, the authors' 8 tiles of it)


def _near_boxes(lo: np.ndarray, hi: np.ndarray, origins: np.ndarray, size: int) -> list[np.ndarray]:
    """For each box [o, o + size)³ (origins int64 (n, 3), multiples of a power-of-two size), the
    increasing indices, int64, of the bounding boxes lo, hi (float (F, 3)) that touch it with the
    1-voxel margin of the authors' tiles: hi >= o - 1 and lo <= o + size + 1 on every axis.

    Binned rather than tested box by box: with o = k * size, a bounding box meets the cells
    k in [ceil((lo - 1) / size) - 1, floor((hi + 1) / size)] per axis, exactly the comparisons
    above (float32 bounds are exact in float64 and so are these steps for a power-of-two size),
    so the work is the number of (face, box) pairs. NaN bounds touch nothing. Up to
    DIRECT_BOXES boxes the comparisons themselves are cheaper (one pass per box).
    """
    n = origins.shape[0]
    if n == 0:
        return []
    if n <= DIRECT_BOXES:
        return [np.flatnonzero(np.all((hi >= o - 1) & (lo <= o + size + 1), axis=1)) for o in origins]
    cells = origins // size
    cmin, cmax = cells.min(axis=0), cells.max(axis=0)
    lo64, hi64 = lo.astype(np.float64), hi.astype(np.float64)
    with np.errstate(invalid="ignore"):
        k0 = np.clip(np.ceil((lo64 - 1) / size) - 1, cmin, cmax + 1)
        k1 = np.clip(np.floor((hi64 + 1) / size), cmin - 1, cmax)
    bad = np.isnan(k0).any(axis=1) | np.isnan(k1).any(axis=1)
    k0, k1 = np.where(bad[:, None], 1, k0).astype(np.int64), np.where(bad[:, None], 0, k1).astype(np.int64)
    ext = np.maximum(k1 - k0 + 1, 0)
    counts = ext[:, 0] * ext[:, 1] * ext[:, 2]
    box_keys = morton.encode(*(cells - cmin).T)
    box_order = np.argsort(box_keys)
    sorted_keys = box_keys[box_order]
    boxes, faces = [], []
    for part in _chunks(counts, CHUNK_COLUMNS):
        c = counts[part]
        idx = np.repeat(np.arange(c.shape[0]), c)
        local = np.arange(idx.shape[0]) - np.repeat(np.cumsum(c) - c, c)
        e, base = ext[part][idx], k0[part][idx] - cmin
        kx, rest = base[:, 0] + local % e[:, 0], local // e[:, 0]
        key = morton.encode(kx, base[:, 1] + rest % e[:, 1], base[:, 2] + rest // e[:, 1])
        pos = np.minimum(np.searchsorted(sorted_keys, key), n - 1)
        hit = sorted_keys[pos] == key
        boxes.append(box_order[pos[hit]])
        faces.append(part.start + idx[hit])
    box = np.concatenate(boxes) if boxes else np.zeros(0, np.int64)
    face = np.concatenate(faces) if faces else np.zeros(0, np.int64)
    small = np.uint16 if n <= 1 << 16 else np.uint32 if n <= 1 << 32 else np.int64  # radix sort
    face = face[np.argsort(box.astype(small), kind="stable")]  # stable: faces stay increasing
    return np.split(face, np.cumsum(np.bincount(box, minlength=n))[:-1])


def faces_near_boxes(grid_vertices: np.ndarray, faces: np.ndarray, origins, size: int) -> list[np.ndarray]:
    """Indices of the faces whose bounding box touches each box [origin, origin + size)³.

    With the same 1-voxel margin as the authors' tiles, so that ``voxelize_box(...,
    triangles=faces_near_boxes(...)[i])`` equals the box's part of :func:`voxelize_triangles`.

    Args:
        grid_vertices: float32 (V, 3) grid coordinates; faces: int (F, 3).
        origins: int (n, 3) (or (3,)) box corners, non-negative multiples of ``size``.
        size: box width, a power of two.
    Returns: a list of n increasing int64 arrays of face indices. Vectorised over faces (the
    work is the number of (face, box) pairs), so select once for all the boxes of a tiling.
    """
    size = _check_power_of_two(size, "box size", 1, 1 << 21)
    origins = _check_origins(origins, size)
    gv = np.asarray(grid_vertices, dtype=_F)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    v0, v1, v2 = gv[f[:, 0]], gv[f[:, 1]], gv[f[:, 2]]
    return _near_boxes(np.minimum(np.minimum(v0, v1), v2), np.maximum(np.maximum(v0, v1), v2), origins, size)


def check_voxelization(voxelization) -> int | str:
    """One of :data:`VOXELIZATIONS` (6 and 26 also as text, as the command line gives them)."""
    v = voxelization
    if isinstance(v, str) and v.isdigit():
        v = int(v)
    if isinstance(v, bool) or v not in VOXELIZATIONS:
        raise TsvdagInputError(f"voxelization must be 6, 26 or symvox, got {voxelization!r}")
    return v


def _check_separability(separability: int) -> bool:
    """True for conservative (26-separating) voxelization."""
    if separability not in (6, 26):
        hint = " (SymVox's voxelization: tsvdag.symvox)" if separability == "symvox" else ""
        raise TsvdagInputError(f"separability must be 6 or 26, got {separability!r}{hint}")
    return separability == 26


def _region_pieces(
    lo: np.ndarray, hi: np.ndarray, resolution: int, origin: np.ndarray, size: int
) -> tuple[int, list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]]:
    """How to voxelize the region [origin, origin + size)³ in the authors' tile coordinates.

    Returns the authors' tile width S and, in Morton order, pieces (corner, lower, upper, near):
    the authors' tile at ``corner`` and the part [lower, upper] (inclusive, tile coordinates) of
    it to keep, and the indices into lo, hi of the triangles near that part. A region no wider
    than S lies in one authors' tile (both are aligned powers of two); a wider one is the union
    of the whole authors' tiles it contains.
    """
    s = voxelizer_tile_size(resolution)
    if size <= s:
        corner = origin // s * s
        lower = origin - corner
        near = _near_boxes(lo, hi, origin[None], size)[0]
        return s, [(corner, lower, lower + (size - 1), near)]
    corners = origin + morton.decode(np.arange((size // s) ** 3, dtype=np.uint64)) * s
    lower, upper = np.zeros(3, np.int64), np.full(3, s - 1, np.int64)
    return s, [(c, lower, upper, near) for c, near in zip(corners, _near_boxes(lo, hi, corners, s), strict=True)]


def _tile_voxels(
    verts: np.ndarray,
    corner: np.ndarray,
    size: int,
    lower: np.ndarray,
    upper: np.ndarray,
    conservative: bool,
    resolution: int,
    face_ids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Sorted brick keys and masks of the voxels that triangles ``verts`` (float32 (k, 3, 3), grid
    coordinates) set in the authors' tile of width ``size`` at ``corner``, in its part [lower,
    upper] (tile coordinates, inclusive). Tested in the tile's float32 coordinates, as they do.
    With ``face_ids`` (int64 (k,), each triangle's index in the mesh) also each brick's first
    touch, uint64 (n, 2) (:func:`first_touch`), else None."""
    parts = []
    tile = _voxelizer_tile_index(corner, size, resolution)
    timed = face_ids is not None
    if verts.shape[0]:
        emit_voxels = kernel("emit_voxels")
        tri = triangle_table(verts + (-corner.astype(_F)), conservative)
        faces = face_ids[tri.kept] if timed else np.zeros(tri.kept.shape[0], np.int64)
        args = (tri.table, tri.v, tri.lo, tri.hi, tri.dominant, faces, tile, corner.astype(np.int64))
        args += (np.asarray(lower, np.int64), np.asarray(upper, np.int64), size, conservative)
        out = tuple(np.empty(CHUNK_VOXELS, np.uint64) for _ in range(4))
        start = np.zeros(2, np.int64)
        while start[0] < tri.table.shape[0]:
            n, start[0], start[1] = emit_voxels(*args, start, *out)
            parts.append(merge_entries(*(a[:n] for a in out), timed))
        del out
    if not parts:
        return np.zeros(0, np.uint64), np.zeros(0, np.uint64), np.zeros((0, 2), np.uint64) if timed else None
    if len(parts) == 1:  # one chunk: sorted and merged already
        keys, masks, major, minor = parts[0]
    else:
        keys, masks, major, minor = merge_entries(*(np.concatenate(a) for a in zip(*parts, strict=True)), timed)
    return keys, masks, np.stack([major, minor], axis=1) if timed else None


def key_order(keys: np.ndarray) -> np.ndarray:
    """int64 (n,): a permutation that sorts the uint64 ``keys``. Where the keys' spread and their
    indices fit one 64-bit word together (always within a tile), numpy sorts those words (its
    vectorised sort, ~3x faster than ``argsort``); ties in either order."""
    n = keys.shape[0]
    if n == 0:
        return np.zeros(0, np.int64)
    lo = keys.min()
    index_bits = max(int(n - 1).bit_length(), 1)
    if int(keys.max() - lo).bit_length() + index_bits > 64:
        return np.argsort(keys)
    words = (keys - lo) << np.uint64(index_bits)
    words |= np.arange(n, dtype=np.uint64)
    words.sort()
    words &= np.uint64((1 << index_bits) - 1)
    return words.view(np.int64)


def merge_entries(keys, masks, major, minor, timed: bool = True) -> tuple:
    """Sorted distinct brick keys of the entries, each with the OR of its masks and (if
    ``timed``) its earliest first touch: (keys, masks, major, minor) uint64, each (m,); the
    time arrays are (0,) when not ``timed``. The entries' arrays are uint64 (n,), left as they
    are (the kernel :func:`tsvdag.voxel_kernel.merge_bricks` writes new ones)."""
    n = keys.shape[0]
    none = np.zeros(0, np.uint64)
    out = [np.empty(n, np.uint64), np.empty(n, np.uint64)]
    out += [np.empty(n, np.uint64), np.empty(n, np.uint64)] if timed else [none, none]
    times = (np.ascontiguousarray(major), np.ascontiguousarray(minor)) if timed else (none, none)
    m = kernel("merge_bricks")(key_order(keys), np.ascontiguousarray(keys), np.ascontiguousarray(masks), *times, *out)
    return tuple(a[:m].copy() if a.shape[0] else a for a in out)  # copies: free the n-size buffers


def first_touch(tile: int, face: np.ndarray, vox: np.ndarray) -> np.ndarray:
    """When the authors' voxelizer first sets each voxel (``vox`` int64 (k, 3) in the coordinates
    of its voxelizer tile ``tile``, set by triangle ``face`` int64 (k,)): uint64 (k, 2), compared
    lexicographically. Their loops run over tiles (z, y, x), then the mesh's triangles in order,
    then each triangle's box z, y, x; the order in which their SVDAG numbers its items follows
    (:func:`tsvdag.dag.build_svdag`)."""
    major = (np.uint64(tile) << np.uint64(40)) | face.astype(np.uint64)
    v = vox.astype(np.uint64)
    minor = (v[:, 2] << np.uint64(32)) | (v[:, 1] << np.uint64(16)) | v[:, 0]
    return np.stack([major, minor], axis=1)


def _voxelizer_tile_index(corner: np.ndarray, size: int, resolution: int) -> int:
    """Position of the authors' voxelizer tile at ``corner`` in their z, y, x loop."""
    n = resolution // size
    c = np.asarray(corner, np.int64) // size
    return int((c[2] * n + c[1]) * n + c[0])


def _reduce_bricks(keys: np.ndarray, bits: np.ndarray, times: np.ndarray | None):
    """Sorted distinct brick keys with their OR-ed masks and, with ``times`` (uint64 (n, 2)),
    the earliest time per brick: (keys, masks, times or None)."""
    if keys.size == 0:
        return keys, bits, times
    timed = times is not None
    major, minor = (times[:, 0], times[:, 1]) if timed else (None, None)
    k, m, a, b = merge_entries(keys.astype(np.uint64), bits.astype(np.uint64), major, minor, timed)
    return k, m, np.stack([a, b], axis=1) if timed else None


def _assemble(resolution: int, parts: list[tuple], tile_size: int, with_times: bool = False):
    """One sorted Bricks (and its first-touch times if ``with_times``) of the pieces' bricks.
    Consumes ``parts``: each piece is released once copied, so that the copy and the pieces
    together take little more than one copy of the bricks."""
    total = sum(p[0].shape[0] for p in parts)
    keys, masks = np.empty(total, np.uint64), np.empty(total, np.uint64)
    times = np.empty((total, 2), np.uint64) if with_times else None
    at = 0
    for i, (k, m, t) in enumerate(parts):
        keys[at : at + k.shape[0]], masks[at : at + k.shape[0]] = k, m
        if with_times:
            times[at : at + k.shape[0]] = t
        at += k.shape[0]
        parts[i] = None
    if not (tile_size >= 4 or len(parts) == 1):  # tiles of whole bricks in Morton order are sorted already
        keys, masks, times = _reduce_bricks(keys, masks, times)
    bricks = Bricks(resolution, keys, masks)
    return (bricks, times) if with_times else bricks


def voxelize_triangles(
    grid_vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int,
    separability: int = 6,
    progress: bool = False,
    times: bool = False,
):
    """Voxelize triangles already in grid coordinates (see :func:`fit_to_grid`).

    Args:
        grid_vertices: float32 (V, 3) in [0, R]³ (parts outside the grid are clipped).
        faces: int (F, 3) vertex indices.
        resolution: R, a power of two in [4, 65536].
        separability: 6 (default, thin surface) or 26 (conservative).
        times: also return each brick's first touch (:func:`first_touch`), uint64 (n, 2).
    Returns: the voxel set as :class:`Bricks` (and the times).
    """
    resolution = check_resolution(resolution)
    conservative = _check_separability(separability)
    verts = np.asarray(grid_vertices, dtype=_F)[np.asarray(faces, dtype=np.int64)]  # (F, 3, 3)
    lo_all, hi_all = verts.min(axis=1), verts.max(axis=1)
    s, pieces = _region_pieces(lo_all, hi_all, resolution, np.zeros(3, np.int64), resolution)
    bar = _progress(progress, float(sum(len(p[3]) for p in pieces)))

    def one_tile(piece) -> tuple:
        corner, lower, upper, near = piece
        out = _tile_voxels(verts[near], corner, s, lower, upper, conservative, resolution, near if times else None)
        bar.update(len(near))
        return out

    parts = _map_pieces(one_tile, pieces, os.cpu_count() or 1)
    bar.close()
    return _assemble(resolution, parts, s, times)


def voxelize_box(
    grid_vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int,
    origin,
    size: int,
    separability: int = 6,
    triangles: np.ndarray | None = None,
    times: bool = False,
    threads: int = 1,
):
    """The voxels of :func:`voxelize_triangles` inside the box [origin, origin + size)³, bit-exact,
    computed from the triangles near the box only (the unit of work of a tiled build).

    Args:
        grid_vertices, faces, resolution, separability: as for :func:`voxelize_triangles`.
        origin: int (3,), a multiple of ``size``; size: a power of two in [4, resolution].
        triangles: optional int indices into ``faces`` that include every face near the box
            (as :func:`faces_near_boxes` gives; extra faces are harmless, missing ones are lost).
            Without it every face's bounding box is checked, O(F) per call.
        times: also return each brick's first touch (:func:`first_touch`), uint64 (n, 2).
        threads: the authors' tiles of a wide box are voxelized on this many threads (the
            kernel and numpy release the GIL); 1 where the caller runs boxes in parallel.
    Returns: sorted :class:`Bricks` of the whole grid holding only the box's voxels (and the
    times); the boxes of :func:`tile_origins`, concatenated in that order, give
    ``voxelize_triangles``' arrays.

    A box no wider than the authors' voxelizer tile (:func:`voxelizer_tile_size`) is voxelized
    in the coordinates of the authors' tile holding it, with columns and depths clipped to the
    box; a wider one as the authors' tiles it contains, one after the other.
    """
    resolution = check_resolution(resolution)
    conservative = _check_separability(separability)
    size = _check_power_of_two(size, "box size", 4, resolution)
    origin = _check_origins(origin, size, resolution)
    if origin.shape[0] != 1:
        raise TsvdagInputError(f"box origin must have shape (3,), got {np.shape(origin)}")
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    ids = np.arange(f.shape[0]) if triangles is None else np.asarray(triangles, dtype=np.int64).ravel()
    f = f[ids]
    if f.shape[0] == 0:
        empty = Bricks.empty(resolution)
        return (empty, np.zeros((0, 2), np.uint64)) if times else empty
    verts = np.asarray(grid_vertices, dtype=_F)[f]
    s, pieces = _region_pieces(verts.min(axis=1), verts.max(axis=1), resolution, origin[0], size)

    def one_tile(piece) -> tuple:
        corner, lower, upper, near = piece
        return _tile_voxels(
            verts[near], corner, s, lower, upper, conservative, resolution, ids[near] if times else None
        )

    return _assemble(resolution, _map_pieces(one_tile, pieces, threads), s, times)


def _map_pieces(fn, pieces: list, threads: int) -> list:
    """``[fn(p) for p in pieces]`` on up to ``threads`` threads: the kernel and numpy release the
    GIL, so threads over the authors' tiles use every core."""
    if threads <= 1 or len(pieces) <= 1:
        return [fn(piece) for piece in pieces]
    with ThreadPoolExecutor(max_workers=min(threads, len(pieces))) as pool:
        return list(pool.map(fn, pieces))


def _progress(enabled: bool, total: float):
    return level_bar(enabled, total, "voxelize", unit="tri", unit_scale=True)


def voxelize_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int,
    separability: int = 6,
    progress: bool = False,
    times: bool = False,
):
    """Voxelize a mesh given in its own units: fit to the grid (DESIGN §6), then voxelize;
    ``times``: also each brick's first touch (:func:`voxelize_triangles`). SymVox's grid and
    test: :func:`tsvdag.symvox.voxelize_symvox`."""
    resolution = check_resolution(resolution)
    _check_separability(separability)
    vertices, faces = check_mesh(vertices, faces)
    return voxelize_triangles(fit_to_grid(vertices, resolution), faces, resolution, separability, progress, times)
