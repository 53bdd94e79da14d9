"""Canonical forms of a level under a group (search.canonical): leaves against images computed
bit by bit, coset representatives against the cosets themselves, the first-member rebase, node
classes closed under the group, and independence of the chunk size."""

import numpy as np
import pytest

from groups import named_group
from search import canonical
from tsvdag import Bricks
from tsvdag.methods import build_dag


def _leaf_images(perms: np.ndarray, leaves: np.ndarray) -> np.ndarray:
    """uint64 (n, order): bit 8k + j of a leaf goes to bit 8·π[k] + π[j] (DESIGN §2)."""
    bits = (leaves[:, None] >> np.arange(64, dtype=np.uint64)) & np.uint64(1)  # (n, 64)
    k, j = np.divmod(np.arange(64), 8)
    target = (8 * perms[:, k].astype(np.int64) + perms[:, j]).astype(np.uint64)  # (order, 64)
    return np.bitwise_or.reduce(bits[:, None, :] << target[None], axis=2)


def _symmetric_leaves(group, n: int, seed: int) -> np.ndarray:
    """n leaves: images of a few random base leaves under random elements (classes of several
    members), some symmetric ones (a full octant pattern) and the empty and full leaves."""
    rng = np.random.default_rng(seed)
    base = rng.integers(0, 2**63, 6, dtype=np.int64).astype(np.uint64) * np.uint64(2) + np.uint64(1)
    images = _leaf_images(group.perms, base)
    leaves = images[rng.integers(0, 6, n), rng.integers(0, group.order, n)]
    return np.concatenate([leaves, [np.uint64(0), ~np.uint64(0), np.uint64(0xFF00FF00FF00FF00)]])


@pytest.mark.parametrize("name", ["S", "SA", "rotations"])
def test_leaves_against_their_images(name):
    group = named_group(name)
    leaves = _symmetric_leaves(group, 200, 1)
    images = _leaf_images(group.perms, leaves)
    c = canonical.canonicalise_leaves(group, leaves)
    assert c.canon.dtype == np.uint64 and c.item.dtype == c.transform.dtype == np.int32
    np.testing.assert_array_equal(c.canon[c.item, 0], images.min(axis=1))  # the smallest image
    assert c.count == len(np.unique(images.min(axis=1))) == 6 + 3  # one class per base leaf, 3 apart
    # input = T(canonical)
    t_images = _leaf_images(group.perms, c.canon[c.item, 0])
    np.testing.assert_array_equal(t_images[np.arange(len(leaves)), c.transform], leaves)
    np.testing.assert_array_equal(c.item[c.first], np.arange(c.count))  # first: a member of each class
    # the stabilizer of each canonical leaf
    canon_images = _leaf_images(group.perms, c.canon[:, 0])
    np.testing.assert_array_equal(c.stabs[c.stab_id], canon_images == c.canon)
    assert c.stabs[c.stab_id[c.item[-3:-1]]].all()  # the empty and the full leaf: invariant under all


@pytest.mark.parametrize("name", ["S", "SA"])
def test_coset_representatives_are_constant_on_cosets(name):
    group = named_group(name)
    c = canonical.canonicalise_leaves(group, _symmetric_leaves(group, 100, 2))
    reps = canonical.coset_representatives(group, c.stabs)
    table = group.table
    assert reps.shape == (c.stabs.shape[0], group.order) and len(c.stabs) > 1
    for s, mask in enumerate(c.stabs):
        h = np.flatnonzero(mask)
        for p in range(group.order):
            coset = table[p, h]  # P·H
            assert np.all(reps[s, coset] == reps[s, p]) and reps[s, p] in coset, (s, p)
        assert np.all(reps[s, h] == 0)  # the identity is stored whenever the coset holds it


def test_rebase_keeps_the_first_member_as_it_is():
    group = named_group("SA")
    leaves = _symmetric_leaves(group, 150, 3)
    c = canonical.rebase_to_first(group, canonical.canonicalise_leaves(group, leaves))
    stored = leaves[c.first]  # each class is now stored as its first member
    np.testing.assert_array_equal(c.transform[c.first], np.zeros(c.count))
    images = _leaf_images(group.perms, stored[c.item])
    np.testing.assert_array_equal(images[np.arange(len(leaves)), c.transform], leaves)  # x = T(first)
    np.testing.assert_array_equal(c.stabs[c.stab_id], _leaf_images(group.perms, stored) == stored[:, None])


def test_empty_levels():
    group = named_group("SA")
    leaves = canonical.canonicalise_leaves(group, np.zeros(0, np.uint64))
    assert leaves.count == 0 and leaves.canon.shape == (0, 1) and leaves.stabs.shape == (1, 48)
    e = np.zeros((0, 8), np.int32)
    nodes = canonical.canonicalise_nodes(group, e, e, e, np.zeros((1, 48), np.int32))
    assert nodes.count == 0 and nodes.canon.shape == (0, 8)


def test_node_classes_are_closed_under_the_group():
    """A node and its image under any element (child in slot i moved to slot π[i], its
    transform composed with the element and reduced to its coset representative) share a class;
    distinct random nodes do not."""
    group = named_group("SA")
    rng = np.random.default_rng(4)
    lc = canonical.rebase_to_first(group, canonical.canonicalise_leaves(group, _symmetric_leaves(group, 60, 5)))
    reps = canonical.coset_representatives(group, lc.stabs)
    n = 40
    item = rng.integers(0, lc.count, (n, 8)).astype(np.int32)
    item[rng.random((n, 8)) < 0.3] = -1
    stab = np.where(item < 0, 0, lc.stab_id[np.maximum(item, 0)]).astype(np.int32)
    t = np.where(item < 0, 0, reps[stab, rng.integers(0, 48, (n, 8))]).astype(np.int32)
    g = rng.integers(0, 48, n)
    slots = group.perms[g].astype(np.int64)  # (n, 8): slot i goes to slots[:, i]
    rows = np.arange(n)[:, None]
    g_item, g_t, g_stab = (np.empty_like(a) for a in (item, t, stab))
    g_item[rows, slots], g_stab[rows, slots] = item, stab
    g_t[rows, slots] = np.where(item < 0, 0, reps[stab, group.table[g[:, None], t]])
    both = canonical.canonicalise_nodes(
        group, *(np.concatenate([a, b]) for a, b in ((item, g_item), (t, g_t), (stab, g_stab))), reps
    )
    np.testing.assert_array_equal(both.item[:n], both.item[n:])
    assert both.count == len(np.unique(item, axis=0)) == n


def test_canonical_kernel_does_not_depend_on_the_chunk_size(monkeypatch):
    """Chunks are independent: a build cut into chunks of one node equals the default one."""
    grid = np.random.default_rng(3).random((64,) * 3) < 0.03
    bricks = Bricks.from_dense(grid)
    whole = build_dag(bricks, "SA")
    monkeypatch.setattr(canonical, "CHUNK_ITEMS", 1)  # one node per chunk
    assert len(canonical._chunks(5)) == 5
    tiny = build_dag(bricks, "SA")
    assert tiny.level_counts() == whole.level_counts()
    for a, b in zip(tiny.child_item + tiny.child_transform, whole.child_item + whole.child_transform, strict=True):
        np.testing.assert_array_equal(a, b)
