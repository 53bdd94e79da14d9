"""Exact verification of every kind of structure, and its failures: a structure that decodes to
other voxels, or that is malformed, is reported, never accepted."""

import dataclasses

import numpy as np
import pytest

from groups import named_group
from tsvdag import Bricks, TsvdagInputError, build_dag, build_svdag, make_scene, voxelize_mesh
from tsvdag.encoding import encode
from tsvdag.translation_dag import resolve_translations
from tsvdag.verification import malformed, mismatch, verify

METHODS = ["svdag", "ssvdag-original", "ssvdag", "S", "A", "SA", "SA+T", "all"]


@pytest.fixture(scope="module")
def bricks() -> Bricks:
    v, f = make_scene("gyroid")
    return voxelize_mesh(v, f, 32)


@pytest.fixture(scope="module")
def built(bricks) -> dict:
    svdag = build_svdag(bricks)
    out = {m: build_dag(svdag, m) for m in METHODS}
    out["group"] = build_dag(svdag, group=named_group("rotations"))
    out["SA+T level 2"] = build_dag(svdag, "SA+T", translation_level=2)
    return out


def _nodes_field(structure) -> str:
    return "nodes" if hasattr(structure, "nodes") else "child_item"


def _replace_level(structure, field: str, li: int, array):
    levels = list(getattr(structure, field))
    levels[li] = array
    return dataclasses.replace(structure, **{field: tuple(levels)})


@pytest.mark.parametrize("method", [*METHODS, "group", "SA+T level 2"])
def test_every_kind_verifies(bricks, built, method):
    structure = built[method]
    assert malformed(structure) is None
    assert mismatch(structure, bricks) is None
    assert verify(structure, bricks)


def test_the_translations_matter(built):
    """The S+A+T structures really carry offsets (so their verification covers them)."""
    for method in ("SA+T", "SA+T level 2"):
        assert any(np.any(t != 0) for t in built[method].translation), method


@pytest.mark.parametrize("method", ["svdag", "S", "SA", "SA+T", "all"])
def test_encoded_structures_verify(bricks, built, method):
    configs = ["base", "tables", "tables+huffman"] + (["ssvdag"] if method == "S" else [])
    for config in configs:
        enc = encode(built[method], config)
        assert verify(enc, bricks), config
        corrupt = dataclasses.replace(enc, leaves=enc.leaves ^ np.uint64(1))
        assert not verify(corrupt, bricks), config


@pytest.mark.parametrize("method", [*METHODS, "group", "SA+T level 2"])
def test_a_changed_leaf_is_reported(bricks, built, method):
    structure = built[method]
    leaves = structure.leaves.copy()
    leaves[0] = ~leaves[0]
    corrupt = dataclasses.replace(structure, leaves=leaves)
    assert malformed(corrupt) is None
    assert not verify(corrupt, bricks)
    assert "brick" in mismatch(corrupt, bricks)


@pytest.mark.parametrize("method", ["S", "SA", "SA+T", "all", "group"])
def test_a_changed_transform_is_reported(bricks, built, method):
    """The root seen through an element outside its stabilizer is other geometry."""
    structure = built[method]
    stab = structure.stabilizers[-1]
    outside = np.setdiff1d(np.arange(structure.group.order), stab.sets[stab.ids[0]])
    corrupt = dataclasses.replace(structure, root_transform=int(outside[0]))
    assert malformed(corrupt) is None
    assert not verify(corrupt, bricks)


@pytest.mark.parametrize("method", ["SA+T", "SA+T level 2"])
def test_a_changed_offset_is_reported(bricks, built, method):
    structure = built[method]
    li = structure.translation_level - 2  # the level-(N+1) pointers carry offsets to level N
    off = structure.translation[li].copy()
    node, slot = np.argwhere(structure.child_item[li] >= 0)[0]
    off[node, slot, 0] = 1 if off[node, slot, 0] != 1 else 0
    corrupt = _replace_level(structure, "translation", li, off)
    assert malformed(corrupt) is None
    assert not verify(corrupt, bricks)


def test_another_voxel_set_is_reported(bricks, built):
    more = Bricks.from_voxels(np.concatenate([bricks.to_voxels(), [[31, 31, 31]]]), 32)
    fewer = Bricks.from_voxels(bricks.to_voxels()[1:], 32)
    for structure in built.values():
        assert not verify(structure, more)
        assert not verify(structure, fewer)
        assert not verify(structure, Bricks.empty(32))
        assert "resolution" in mismatch(structure, Bricks.empty(64))


@pytest.mark.parametrize("method", ["svdag", "SA", "SA+T", "all"])
def test_malformed_structures_are_reported_not_raised(bricks, built, method):
    structure = built[method]
    field = _nodes_field(structure)
    rows = getattr(structure, field)
    node, slot = np.argwhere(rows[0] >= 0)[0]  # a child pointer to a leaf
    cases = {}
    bad = rows[0].copy()
    bad[node, slot] = structure.leaves.shape[0]  # one past the end
    cases["points to item"] = _replace_level(structure, field, 0, bad)
    cases["holds 2 items"] = _replace_level(structure, field, len(rows) - 1, np.concatenate([rows[-1], rows[-1]]))
    cases["node levels"] = dataclasses.replace(structure, **{field: rows[1:]})
    if field == "child_item":
        t = structure.child_transform[0].copy()
        t[node, slot] = structure.group.order
        cases["has transform"] = _replace_level(structure, "child_transform", 0, t)
        cases["root transform"] = dataclasses.replace(structure, root_transform=structure.group.order)
    if getattr(structure, "translation", None) is not None:
        off = structure.translation[0].copy()
        off[node, slot] = (4, 0, 0)  # level-2 children: offsets lie in [-3, 3]
        cases["has offset"] = _replace_level(structure, "translation", 0, off)
    for expected, corrupt in cases.items():
        problem = malformed(corrupt)
        assert problem is not None and expected in problem, (expected, problem)
        assert mismatch(corrupt, bricks) == problem
        assert not verify(corrupt, bricks)


def test_the_decoding_intermediate_verifies(bricks, built):
    resolved = resolve_translations(built["SA+T"])
    assert resolved.translation is None and verify(resolved, bricks)


def test_degenerate_grids_verify():
    for grid in (np.zeros((4,) * 3, bool), np.ones((4,) * 3, bool), np.zeros((16,) * 3, bool)):
        bricks = Bricks.from_dense(grid)
        for method in METHODS:
            assert verify(build_dag(bricks, method), bricks), (grid.shape, grid.any(), method)


def test_other_objects_are_refused(bricks):
    with pytest.raises(TsvdagInputError, match="cannot verify"):
        verify(bricks, bricks)
