"""`.svo` reading and writing, and exact agreement with the authors' files and counts."""

import numpy as np
import pytest
from conftest import REFERENCE, need

from tsvdag import Bricks, build_svdag, expand, read_svo, write_svo
from tsvdag.stats import structure_stats

REFERENCE_FILES = [
    pytest.param(scene, res, marks=pytest.mark.slow) if res >= 2048 else (scene, res)
    for scene, top in (("bunny", 4096), ("dragon", 2048))
    for res in (256, 512, 1024, 2048, 4096)
    if res <= top
]


def test_round_trip_keeps_node_order(tmp_path):
    grid = np.random.default_rng(3).random((32, 32, 32)) < 0.1
    dag = build_svdag(Bricks.from_dense(grid))
    # Reverse the level-3 node order (fixing up parents) to check order is preserved as stored.
    n3 = dag.nodes[0].shape[0]
    perm = np.arange(n3)[::-1]
    inv = np.argsort(perm)
    level4 = np.where(dag.nodes[1] >= 0, inv[np.maximum(dag.nodes[1], 0)], -1).astype(np.int32)
    shuffled = type(dag)(dag.resolution, dag.leaves, (dag.nodes[0][perm], level4) + dag.nodes[2:])
    write_svo(shuffled, tmp_path / "a.svo")
    back = read_svo(tmp_path / "a.svo")
    assert back.resolution == 32
    assert np.array_equal(back.leaves, shuffled.leaves)
    assert all(np.array_equal(a, b) for a, b in zip(back.nodes, shuffled.nodes, strict=True))
    assert np.array_equal(expand(back).to_dense(), grid)


def test_resolution_4_file(tmp_path):
    bricks = Bricks.from_voxels(np.array([[0, 0, 0]]), 4)
    write_svo(build_svdag(bricks), tmp_path / "r4.svo")
    assert (tmp_path / "r4.svo").stat().st_size == 8 + 8 + 3 * 8 + 8 + 8 + 12
    assert expand(read_svo(tmp_path / "r4.svo")).equals(bricks)


@pytest.mark.parametrize("scene,res", REFERENCE_FILES)
def test_reference_svdag_counts_and_size(scene, res, reference):
    """Decode the authors' .svo, rebuild with our code: counts and SVDAG32 bytes equal theirs."""
    dag = read_svo(need(REFERENCE / f"{scene}_{res}.svo"))
    ref = reference[scene][str(res)]
    bricks = expand(dag)
    assert bricks.num_voxels == ref["num_voxels"]
    rebuilt = build_svdag(bricks)
    stats = structure_stats(bricks, rebuilt)
    assert stats["levels"] == ref["levels"]["svdag"]
    assert stats["size_bytes"]["svdag32"] == ref["size_bytes"]["svdag32"]
    assert expand(rebuilt).equals(bricks)
