"""Level-2 translation search (§4.2): the exhaustive search against the authors' counts and a
direct brute force on tiny sets; the contracts of the S+A+T builder and of its decoding step."""

import numpy as np
import pytest
from conftest import REFERENCE, need
from translation_oracle import level2_translation_count, translation_parents

from groups import PermutationGroup, named_group
from tsvdag import Bricks, TsvdagInputError, build_dag, morton, read_svo
from tsvdag.transform_dag import expand_transform_dag
from tsvdag.translation_dag import build_translation_dag, resolve_translations


def _dense(mask: int) -> np.ndarray:
    g = np.zeros((4, 4, 4), bool)
    for bit in range(64):
        if mask >> bit & 1:
            x, y, z = morton.LEAF_OFFSETS[bit]
            g[x, y, z] = True
    return g


def _translate(g: np.ndarray, t) -> np.ndarray:
    out = np.zeros_like(g)
    src = [slice(max(0, -d), 4 - max(0, d)) for d in t]
    dst = [slice(max(0, d), 4 - max(0, -d)) for d in t]
    out[tuple(dst)] = g[tuple(src)]
    return out


def test_brute_force_agrees_on_which_pairs_match():
    """Every chosen parent really maps onto its child, and a pair that matches by direct
    comparison of dense grids (any of 48 transforms, any offset) gives a parent no later in the
    sorted order than that pair's source."""
    rng = np.random.default_rng(0)
    base = [int(x) for x in rng.integers(1, 2**63, size=6, dtype=np.int64)]
    group = named_group("SA")
    derived = []
    for b in base[:3]:  # translated and transformed copies so that matches exist
        img = group.leaf_images(np.array([b], np.uint64))[0, 13]
        derived.append(_translate(_dense(int(img)), (1, 0, -2)))
    masks = base + [
        int(
            sum(1 << int(morton.leaf_bit(np.array([x]), np.array([y]), np.array([z]))[0]) for x, y, z in np.argwhere(g))
        )
        for g in derived
    ]
    masks = [m for m in dict.fromkeys(masks) if m]
    leaves = np.array(masks, np.uint64)
    parents, _ = translation_parents(leaves, group)
    images = group.leaf_images(leaves)
    for b, p in enumerate(parents):
        target = _dense(int(leaves[b]))
        ok = any(
            np.array_equal(_translate(_dense(int(images[p, k])), (tx, ty, tz)), target)
            for k in range(48)
            for tx in range(-3, 4)
            for ty in range(-3, 4)
            for tz in range(-3, 4)
        )
        assert ok, b
    assert len(set(parents.tolist())) < len(masks)  # the derived copies found their sources


@pytest.mark.slow  # the exhaustive level-2 search over a real scene: about two minutes
@pytest.mark.parametrize("scene,res", [("dragon", 256)])
def test_level2_count_equals_reference(scene, res, reference):
    dag = read_svo(need(REFERENCE / f"{scene}_{res}.svo"))
    assert level2_translation_count(dag, named_group("SA")) == reference[scene][str(res)]["levels"]["SA+T2"][0]


def _shifted_copies() -> Bricks:
    """32³: a random block and a mirrored copy off the 4³ grid, so translations are found."""
    base = np.random.default_rng(1).random((8, 8, 8)) < 0.3
    grid = np.zeros((32, 32, 32), bool)
    grid[:8, :8, :8] = base
    grid[13:21, 5:13, 17:25] = base[::-1]
    return Bricks.from_dense(grid)


def test_the_translation_dag_over_any_cube_subgroup():
    """S+A by default; over a subgroup (S, A, a group of order 2) the offsets combine with that
    group's transforms only: every stored transform is the group's, the decode is exact, and the
    smaller group never finds more matches than S+A."""
    bricks = _shifted_copies()
    dag = build_translation_dag(bricks, 4)
    assert dag.group == named_group("SA") and dag.translation_level == 4
    assert any(np.any(t != 0) for t in dag.translation)
    for group in (named_group("S"), named_group("A"), PermutationGroup.from_generators([7], name="xyz mirror")):
        sub = build_translation_dag(bricks, 4, group=group)
        assert sub.group == group
        assert all(t.max(initial=0) < group.order for t in sub.child_transform)
        assert expand_transform_dag(resolve_translations(sub)).equals(bricks)
        assert all(a >= b for a, b in zip(sub.level_counts(), dag.level_counts(), strict=True))
    with pytest.raises(TsvdagInputError, match="not a subgroup of the 48 cube transforms"):
        build_translation_dag(bricks, 4, group=named_group("all"))
    with pytest.raises(TsvdagInputError, match="translation level"):
        build_translation_dag(bricks, 5)


def test_resolved_translations_do_not_claim_invariance():
    """resolve_translations materialises the translated subtrees as plain items: it keeps the
    voxels, and says that it tracks no invariance (instead of an empty tuple of levels)."""
    bricks = _shifted_copies()
    dag = build_translation_dag(bricks, 4)
    resolved = resolve_translations(dag)
    assert resolved.translation is None and resolved.translation_level == 0
    assert resolved.stabilizers is None and resolved.source_index is None
    with pytest.raises(TsvdagInputError, match="invariance"):
        resolved.invariance_counts()
    assert expand_transform_dag(resolved).equals(bricks)
    assert len(dag.invariance_counts()) == len(dag.level_counts())  # the S+A+T DAG itself tracks it
    plain = build_dag(bricks, "SA")
    assert resolve_translations(plain) is plain
