"""Voxelizer behaviour that needs no reference data: formats, tiling, extreme resolutions."""

import numpy as np
import pytest
import trimesh

from tsvdag import Bricks, build_svdag, fit_to_grid, load_mesh, verify, voxelize_mesh, voxelize_triangles
from tsvdag.voxelize import tile_depth


def _voxel_set(b: Bricks) -> set:
    return set(map(tuple, b.to_voxels().tolist()))


def test_fit_to_grid_maps_largest_extent_to_resolution():
    v = np.array([[-1, 2, 0], [3, 2.5, 1], [0, 4, 0.5]], np.float32)
    g = fit_to_grid(v, 64)
    assert g.dtype == np.float32
    assert np.allclose(g.min(axis=0), 0) and np.isclose(g.max(), 64)


def test_scene_formats_are_flattened_with_transforms(tmp_path):
    """A glb scene with two transformed nodes voxelizes like the concatenated mesh."""
    box = trimesh.creation.box(extents=(1, 1, 1))
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    scene = trimesh.Scene()
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix((2, 0, 0)))
    scene.add_geometry(ball, transform=trimesh.transformations.rotation_matrix(0.3, (0, 0, 1)))
    scene.export(tmp_path / "scene.glb")
    v, f = load_mesh(tmp_path / "scene.glb")
    flat = trimesh.util.concatenate(
        [
            box.copy().apply_translation((2, 0, 0)),
            ball.copy().apply_transform(trimesh.transformations.rotation_matrix(0.3, (0, 0, 1))),
        ]
    )
    ours = voxelize_mesh(v, f, 64)
    expected = voxelize_mesh(np.asarray(flat.vertices, np.float32), np.asarray(flat.faces), 64)
    assert len(_voxel_set(ours) ^ _voxel_set(expected)) <= 0.001 * expected.num_voxels


@pytest.mark.parametrize("suffix", ["ply", "obj", "stl", "off"])
def test_mesh_formats_agree(tmp_path, suffix):
    mesh = trimesh.creation.icosphere(subdivisions=2)
    mesh.export(tmp_path / f"m.{suffix}")
    v, f = load_mesh(tmp_path / f"m.{suffix}")
    a = voxelize_mesh(v, f, 32)
    b = voxelize_mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces), 32)
    assert len(_voxel_set(a) ^ _voxel_set(b)) <= 0.001 * b.num_voxels
    assert verify(build_svdag(a), a)


def test_resolution_4():
    mesh = trimesh.creation.icosphere(subdivisions=1)
    b = voxelize_mesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces), 4)
    assert 0 < b.num_voxels < 64
    dag = build_svdag(b)
    assert dag.level_counts() == [1] and verify(dag, b)


def test_64k_grid_tiles_like_the_authors():
    """At 65536³ (tile depth 2) and 32768³ (depth 1) tiles are 16384 wide: a triangle at the same
    tile-local place gives the same voxels, shifted; and about the same voxels as in a small grid."""
    assert tile_depth(65536) == 2 and tile_depth(32768) == 1 and tile_depth(16384) == 1
    tri = np.array([[1.25, 2.5, 3.0], [20.75, 4.0, 9.5], [6.0, 18.25, 14.0]], np.float32)
    face = np.array([[0, 1, 2]])
    local = np.float32(16384 - 64)
    far = voxelize_triangles(tri + (3 * 16384 + local), face, 65536)
    mid = voxelize_triangles(tri + (16384 + local), face, 32768)
    small = voxelize_triangles(tri + 32, face, 128)
    assert far.num_voxels == mid.num_voxels > 0
    far_v = far.to_voxels().astype(np.int64) - int(3 * 16384 + local)
    mid_v = mid.to_voxels().astype(np.int64) - int(16384 + local)
    assert sorted(map(tuple, far_v.tolist())) == sorted(map(tuple, mid_v.tolist()))
    small_v = set(map(tuple, (small.to_voxels().astype(np.int64) - 32).tolist()))
    assert len(small_v ^ set(map(tuple, far_v.tolist()))) <= 0.05 * len(small_v)


def test_triangles_outside_the_grid_are_clipped():
    tri = np.array([[-10, 5, 5], [40, 5, 6], [5, 40, 7]], np.float32)
    b = voxelize_triangles(tri, np.array([[0, 1, 2]]), 32)
    v = b.to_voxels()
    assert len(v) and v.min() >= 0 and v.max() < 32


def test_degenerate_triangles_are_skipped():
    tri = np.array([[1, 1, 1], [5, 5, 5], [9, 9, 9], [1, 2, 3], [7, 2, 3], [1, 9, 3]], np.float32)
    b = voxelize_triangles(tri, np.array([[0, 1, 2], [3, 4, 5]]), 16)
    assert set(int(z) for z in b.to_voxels()[:, 2]) <= {2, 3}


def test_authors_loop_bound_drops_touching_voxel_at_large_integer_bounds():
    """The authors loop to ceil(hi + 1e-6) in float32; for an integer hi >= 32 the epsilon is
    lost, so the voxel that only touches the triangle's box face x = hi is not set (at hi = 8 it
    is). Coordinates are tile-local: tiles are 128 wide at 256³. This is what makes the dragon
    agree voxel for voxel with their files."""
    for hi, expect_touching in ((40.0, False), (8.0, True)):
        tri = np.array([[hi - 3, 1.5, 1.5], [hi, 1.5, 3.5], [hi - 3, 3.5, 1.5]], np.float32)  # x = hi on one vertex
        b = voxelize_triangles(tri, np.array([[0, 1, 2]]), 256, separability=26)  # tiles of 128
        xs = set(b.to_voxels()[:, 0].tolist())
        assert (int(hi) in xs) == expect_touching, (hi, sorted(xs))
        assert int(hi) - 1 in xs
