"""Tiled voxelization: the boxes of a tiling, voxelized one by one, give voxelize_triangles exactly.

The authors voxelize in tiles of width S = voxelizer_tile_size(R) (R/2 up to R = 32768), each in
its own float32 coordinates. A pipeline tile of width T is voxelized in the coordinates of the
authors' tile holding it (T < S), as that tile (T == S), or as the authors' tiles it holds
(T > S, here T = R); every case below covers all three.
"""

import time

import numpy as np
import pytest
from conftest import shared_mesh

import tsvdag
from tsvdag import Bricks, fit_to_grid
from tsvdag.errors import TsvdagInputError
from tsvdag.voxelize import (
    _tile_voxels,
    faces_near_boxes,
    tile_depth,
    tile_origins,
    voxelize_box,
    voxelize_triangles,
    voxelizer_tile_size,
)

_scenes: dict = {}
_references: dict = {}


def _mesh(name: str):
    if name not in _scenes:
        _scenes[name] = tsvdag.make_scene(name) if name in ("gyroid", "primitives") else shared_mesh(name)
    return _scenes[name]


def _reference(name: str, resolution: int, separability: int):
    """(grid vertices, faces, voxelize_triangles' Bricks), computed once per session."""
    key = (name, resolution, separability)
    if key not in _references:
        v, f = _mesh(name)
        g = fit_to_grid(v, resolution)
        _references[key] = (g, f, voxelize_triangles(g, f, resolution, separability))
    return _references[key]


def _tiled(g, f, resolution: int, size: int, separability: int) -> Bricks:
    """Union of voxelize_box over the tiling, concatenated in the Morton order of the tiles."""
    origins = tile_origins(resolution, size)
    near = faces_near_boxes(g, f, origins, size)
    parts = [
        voxelize_box(g, f, resolution, o, size, separability, triangles=n) for o, n in zip(origins, near, strict=True)
    ]
    for p in parts:
        assert np.all(p.keys[1:] > p.keys[:-1])  # each box's Bricks are sorted
    return Bricks(resolution, np.concatenate([p.keys for p in parts]), np.concatenate([p.masks for p in parts]))


def _check_tilings(name: str, resolution: int, sizes, separability: int) -> None:
    g, f, expected = _reference(name, resolution, separability)
    assert len(expected) > 0
    s = voxelizer_tile_size(resolution)
    assert {size < s for size in sizes} == {True, False} and s in sizes  # T < S, T == S, T > S
    for size in sizes:
        got = _tiled(g, f, resolution, size, separability)
        assert np.array_equal(got.keys, expected.keys), (name, resolution, size, separability)
        assert np.array_equal(got.masks, expected.masks), (name, resolution, size, separability)


CASES = [
    ("primitives", 64, (4, 8, 16, 32, 64), 6),
    ("primitives", 64, (4, 8, 16, 32, 64), 26),
    ("primitives", 256, (32, 64, 128, 256), 6),
    ("primitives", 256, (32, 64, 128, 256), 26),
    ("primitives", 512, (64, 256, 512), 6),
    ("primitives", 512, (64, 256, 512), 26),
    ("gyroid", 64, (16, 32, 64), 6),
    ("gyroid", 64, (8, 32, 64), 26),
    ("gyroid", 256, (64, 128, 256), 6),
    pytest.param("gyroid", 256, (32, 128, 256), 26, marks=pytest.mark.slow),
]


@pytest.mark.parametrize(("name", "resolution", "sizes", "separability"), CASES)
def test_tiles_union_is_voxelize_triangles(name, resolution, sizes, separability):
    _check_tilings(name, resolution, sizes, separability)


@pytest.mark.parametrize("separability", [6, 26])
def test_tiles_union_on_a_shared_mesh(separability):
    _check_tilings("bunny", 256, (32, 128, 256), separability)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "resolution", "sizes", "separability"),
    [
        ("bunny", 2048, (256, 1024, 2048), 6),
        ("bunny", 1024, (64, 512, 1024), 26),
        ("gyroid", 512, (64, 256, 512), 6),
        ("gyroid", 512, (32, 256, 512), 26),
    ],
)
def test_tiles_union_large(name, resolution, sizes, separability):
    _check_tilings(name, resolution, sizes, separability)


def test_the_authors_tile_coordinates_matter():
    """Voxelizing in whole-grid coordinates instead gives other voxels (primitives' axis-aligned
    faces lie on tile boundaries), so the tiling tests above do check the coordinates used."""
    g, f, expected = _reference("primitives", 64, 6)
    zero, top = np.zeros(3, np.int64), np.full(3, 63, np.int64)
    keys, masks, _ = _tile_voxels(g[f], zero, 64, zero, top, False, 64)
    assert not Bricks(64, keys, masks).equals(expected)


def test_voxelizer_tile_sizes():
    for r in (4, 64, 512, 16384, 32768, 65536):
        assert voxelizer_tile_size(r) == r >> tile_depth(r)
    assert (
        voxelizer_tile_size(256) == 128 and voxelizer_tile_size(32768) == 16384 and voxelizer_tile_size(65536) == 16384
    )


def test_tile_origins_are_in_morton_order():
    o = tile_origins(64, 16)
    assert o.dtype == np.int64 and o.shape == (64, 3)
    grid = np.stack(np.meshgrid(*[np.arange(0, 64, 16)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    assert np.array_equal(np.unique(o, axis=0), np.unique(grid, axis=0))
    assert np.array_equal(tsvdag.morton.encode(*(o // 16).T), np.arange(64, dtype=np.uint64))
    assert np.array_equal(tile_origins(8, 8), np.zeros((1, 3), np.int64))
    with pytest.raises(TsvdagInputError):
        tile_origins(64, 12)
    with pytest.raises(TsvdagInputError):
        tile_origins(64, 128)


@pytest.mark.parametrize("direct_boxes", [0, 16])
def test_faces_near_boxes_matches_the_direct_test(monkeypatch, direct_boxes):
    """Binned (no box tested directly) and, for few boxes, direct: the same faces."""
    from tsvdag import voxelize

    monkeypatch.setattr(voxelize, "DIRECT_BOXES", direct_boxes)
    g, f, _ = _reference("primitives", 64, 6)
    lo, hi = g[f].min(axis=1), g[f].max(axis=1)
    for size in (4, 16, 32, 64):
        origins = tile_origins(64, size)
        near = faces_near_boxes(g, f, origins, size)
        assert len(near) == len(origins)
        for o, n in zip(origins[:: max(1, len(origins) // 50)], near[:: max(1, len(origins) // 50)], strict=True):
            direct = np.flatnonzero(np.all((hi >= o - 1) & (lo <= o + size + 1), axis=1))
            assert np.array_equal(n, direct)
    some = tile_origins(64, 16)[[5, 0, 40]]  # any subset, any order
    full = faces_near_boxes(g, f, tile_origins(64, 16), 16)
    for n, i in zip(faces_near_boxes(g, f, some, 16), (5, 0, 40), strict=True):
        assert np.array_equal(n, full[i])


def test_triangles_argument_is_optional_and_supersets_are_harmless():
    g, f, expected = _reference("primitives", 64, 26)
    for origin, size in (((16, 32, 0), 16), ((32, 32, 32), 32), ((0, 0, 0), 64)):
        a = voxelize_box(g, f, 64, origin, size, 26)
        b = voxelize_box(g, f, 64, origin, size, 26, triangles=np.arange(len(f)))
        c = voxelize_box(g, f, 64, origin, size, 26, triangles=faces_near_boxes(g, f, origin, size)[0])
        assert a.equals(b) and a.equals(c) and a.num_voxels > 0
        v = expected.to_voxels()
        inside = np.all((v >= origin) & (v < np.asarray(origin) + size), axis=1)
        assert a.equals(Bricks.from_voxels(v[inside], 64))


def test_a_box_without_triangles_is_empty_and_quick():
    v, f = _mesh("gyroid")  # 240k triangles, all inside a sphere: the grid's corner boxes are empty
    g = fit_to_grid(v, 1024)
    start = time.perf_counter()
    empty = voxelize_box(g, f, 1024, (0, 0, 0), 64)
    assert len(empty) == 0 and empty.resolution == 1024
    near = faces_near_boxes(g, f, [(0, 0, 0), (960, 960, 960)], 64)
    assert [len(n) for n in near] == [0, 0]
    assert len(voxelize_box(g, f, 1024, (960, 960, 960), 64, 26, triangles=near[1])) == 0
    assert len(voxelize_box(g, f, 1024, (0, 0, 0), 64, triangles=np.zeros(0, np.int64))) == 0
    assert time.perf_counter() - start < 5.0  # no voxelization: a few O(F) passes at most


def test_box_arguments_are_checked():
    g, f, _ = _reference("primitives", 64, 6)
    for origin, size in (((0, 0, 0), 2), ((0, 0, 0), 12), ((8, 0, 0), 16), ((0, 0, 64), 16), ((0, 0, 0), 128)):
        with pytest.raises(TsvdagInputError):
            voxelize_box(g, f, 64, origin, size)
    with pytest.raises(TsvdagInputError):
        voxelize_box(g, f, 64, (0.5, 0, 0), 16)
    with pytest.raises(TsvdagInputError):
        voxelize_box(g, f, 64, (0, 0, 0), 16, separability=18)
