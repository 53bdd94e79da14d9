"""The default voxelizer agrees with the authors' voxelizer, and every shared mesh round-trips."""

import numpy as np
import pytest
from conftest import MESH_FILES, REFERENCE, need, shared_mesh

from tsvdag import build_svdag, expand, read_svo, verify, voxelize_mesh

MESH_OF = {"bunny": "bunny", "dragon": "dragon"}


def _symmetric_difference(a, b) -> int:
    ka = a.astype(np.int64) @ np.array([1 << 32, 1 << 16, 1])
    kb = b.astype(np.int64) @ np.array([1 << 32, 1 << 16, 1])
    return len(np.setxor1d(ka, kb))


@pytest.mark.parametrize(
    "scene,res",
    [("bunny", 256), ("bunny", 512), ("dragon", 256), ("dragon", 512)]
    + [pytest.param(s, r, marks=pytest.mark.slow) for r in (1024, 2048) for s in ("bunny", "dragon")],
)
def test_matches_authors_voxelizer(scene, res):
    ref = expand(read_svo(need(REFERENCE / f"{scene}_{res}.svo")))
    v, f = shared_mesh(MESH_OF[scene])
    ours = voxelize_mesh(v, f, res)
    diff = 0 if ours.equals(ref) else _symmetric_difference(ours.to_voxels(), ref.to_voxels())
    assert diff <= 1e-4 * ref.num_voxels, f"{diff} voxels differ of {ref.num_voxels}"
    assert diff == 0, f"not bit-exact: {diff} voxels differ"  # stronger than required, and true


@pytest.mark.parametrize("name", sorted(MESH_FILES))
@pytest.mark.parametrize(
    "res", [64, 128, 256, pytest.param(512, marks=pytest.mark.slow), pytest.param(1024, marks=pytest.mark.slow)]
)
def test_every_shared_mesh_is_lossless(name, res):
    v, f = shared_mesh(name)
    bricks = voxelize_mesh(v, f, res)
    assert bricks.num_voxels > 0
    assert verify(build_svdag(bricks), bricks)
