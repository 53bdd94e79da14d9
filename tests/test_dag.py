"""SVDAG construction and decoding against the dense-grid oracle, including degenerate grids."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsvdag import Bricks, build_svdag, expand, verify
from tsvdag.dag import EMPTY
from tsvdag.stats import structure_stats, svo_level_counts


def _grid(res, fill):
    g = np.zeros((res,) * 3, bool)
    fill(g)
    return g


EDGE_CASES = {
    "empty_64": (64, lambda g: None),
    "one_voxel_64": (64, lambda g: g.__setitem__((5, 17, 63), True)),
    "full_4": (4, lambda g: g.fill(True)),
    "full_64": (64, lambda g: g.fill(True)),
    "empty_4": (4, lambda g: None),
    "one_voxel_4": (4, lambda g: g.__setitem__((3, 0, 2), True)),
    "corner_voxels_16": (16, lambda g: g.__setitem__((slice(None, None, 15),) * 3, True)),
}


@pytest.mark.parametrize("name", sorted(EDGE_CASES))
def test_edge_cases_round_trip(name):
    res, fill = EDGE_CASES[name]
    grid = _grid(res, fill)
    bricks = Bricks.from_dense(grid)
    dag = build_svdag(bricks)
    assert verify(dag, bricks)
    assert np.array_equal(expand(dag).to_dense(), grid)
    assert dag.level_counts()[-1] == 1  # a root always exists


def test_full_cube_collapses_to_one_item_per_level():
    dag = build_svdag(Bricks.from_dense(np.ones((64, 64, 64), bool)))
    assert dag.level_counts() == [1, 1, 1, 1, 1]
    assert dag.leaves.tolist() == [2**64 - 1]
    assert all((n == 0).all() for n in dag.nodes)
    stats = structure_stats(Bricks.from_dense(np.ones((64, 64, 64), bool)), dag)
    assert stats["svo_levels"] == [4096, 512, 64, 8, 1]
    assert stats["size_bytes"]["svdag32"] == 8 * 1 + 4 * (4 + 4 * 8)


def test_one_voxel_structure():
    grid = np.zeros((16, 16, 16), bool)
    grid[5, 9, 14] = True  # brick (1, 2, 3): octant (0, 1, 1) of the root, (1, 0, 1) below
    dag = build_svdag(Bricks.from_dense(grid))
    assert dag.level_counts() == [1, 1, 1]
    (root,) = dag.nodes[-1]
    assert np.flatnonzero(root != EMPTY).tolist() == [0 | 1 << 1 | 1 << 2]
    assert np.flatnonzero(dag.nodes[0][0] != EMPTY).tolist() == [1 | 0 << 1 | 1 << 2]
    assert dag.leaves[0] == np.uint64(1) << np.uint64(1 | 1 << 1 | 0 << 2 | 0 << 3 | 0 << 4 | 1 << 5)


def test_identical_subtrees_are_shared():
    """Repeating a pattern in all 8 octants leaves one child per level."""
    rng = np.random.default_rng(1)
    tile = rng.random((16, 16, 16)) < 0.2
    grid = np.tile(tile, (2, 2, 2))
    dag = build_svdag(Bricks.from_dense(grid))
    assert dag.nodes[-1].tolist() == [[0] * 8]
    assert dag.level_counts()[:-1] == build_svdag(Bricks.from_dense(np.pad(tile, ((0, 16),) * 3))).level_counts()[:-1]


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_random_grids_round_trip(log_res, density, seed):
    res = 2**log_res
    grid = np.random.default_rng(seed).random((res,) * 3) < density
    bricks = Bricks.from_dense(grid)
    dag = build_svdag(bricks)
    assert np.array_equal(expand(dag).to_dense(), grid)
    # Each level's items are distinct: the DAG is fully reduced.
    assert len(np.unique(dag.leaves)) == len(dag.leaves)
    for rows in dag.nodes:
        assert len(np.unique(rows, axis=0)) == len(rows)
    svo = svo_level_counts(bricks)
    assert all(d <= s for d, s in zip(dag.level_counts(), svo, strict=True))


def test_is_reduced_and_tree_counts_without_expanding():
    """An SVDAG is reduced and its tree counts are those of its voxels; a DAG with a repeated
    leaf, an unreferenced item or an empty leaf is not reduced (its file is expanded and built)."""
    from tsvdag.dag import SVDAG, is_reduced, tree_counts
    from tsvdag.stats import svo_level_counts

    rng = np.random.default_rng(5)
    for density in (0.001, 0.05, 0.5):
        bricks = Bricks.from_dense(rng.random((32,) * 3) < density)
        dag = build_svdag(bricks)
        assert is_reduced(dag)
        assert tree_counts(dag) == (bricks.num_voxels, svo_level_counts(bricks))
    dag = build_svdag(Bricks.from_dense(rng.random((16,) * 3) < 0.3))
    twice = SVDAG(dag.resolution, np.append(dag.leaves, dag.leaves[:1]), dag.nodes)  # a leaf repeated, unreferenced
    assert not is_reduced(twice)
    rows = dag.nodes[0].copy()
    rows[rows == 0] = dag.leaves.shape[0]  # leaf 0's references moved to a copy of it
    copy = SVDAG(dag.resolution, np.append(dag.leaves, dag.leaves[0]), (rows, *dag.nodes[1:]))
    assert not is_reduced(copy) and tree_counts(copy) == tree_counts(dag)
    empty_leaf = SVDAG(dag.resolution, np.where(np.arange(dag.leaves.shape[0]) == 0, 0, dag.leaves), dag.nodes)
    assert not is_reduced(empty_leaf)


def test_level_bar_only_where_it_is_seen(monkeypatch):
    """A bar on a terminal when asked (tqdm's own rule), else a silent stand-in that never imports tqdm."""
    import io

    from tsvdag.dag import NoBar, level_bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.setattr("sys.stderr", Terminal())
    with level_bar(True, 3, "build") as bar:
        assert type(bar).__name__ == "tqdm"
        bar.update()
    assert isinstance(level_bar(False, 3, "build"), NoBar)
    monkeypatch.setattr("sys.stderr", io.StringIO())  # not a terminal
    with level_bar(True, 3, "build") as bar:
        assert isinstance(bar, NoBar)
        bar.update()
        bar.set_postfix_str("x")
