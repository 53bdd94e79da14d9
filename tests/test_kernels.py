"""The ahead-of-time kernels (tsvdag.kernels) against numba's JIT of the same source: the same
voxels, first touches and sort permutations, bit for bit; and the loader's choice."""

import subprocess
import sys

import numpy as np
import pytest

from tsvdag import kernels, make_scene, voxelize_mesh
from tsvdag._stdsort import std_sort as jit_std_sort
from tsvdag.std_sort import std_sort_desc
from tsvdag.voxel_kernel import emit_voxels as jit_emit_voxels

aot = pytest.mark.skipif(not kernels.compiled_ahead(), reason="the ahead-of-time kernels are not built here")


def test_a_checkout_with_an_extension_serves_it_and_current():
    """An installed extension is current (built from the source on disk), else the loader falls
    back: a stale one would mean the install did not rebuild it."""
    try:
        import tsvdag._kernels as ext
    except ImportError:
        pytest.skip("no extension built in this checkout")
    assert ext.source_hash() == kernels.source_hash()
    assert kernels.compiled_ahead()


def test_jit_switch_and_no_numba_on_the_build_path():
    """TSVDAG_JIT=1 serves numba's JIT; without it, a voxelization, builds (the translation
    search included) and the encoder's sort never import numba when the extension is built."""
    code = (
        "import sys, numpy as np; from tsvdag import kernels, make_scene, voxelize_mesh, build_dag, encode;"
        "v, f = make_scene('primitives'); b = voxelize_mesh(v, f, 64); encode(build_dag(b, 'SA'), 'base');"
        "build_dag(voxelize_mesh(v, f, 32), 'SA+T');"
        "print(kernels.compiled_ahead(), 'numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    if out[0] == "True":
        assert out[1] == "False"
    env = {"TSVDAG_JIT": "1", "PATH": ""}
    jit = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert jit.stdout.split() == ["False", "True"]


@aot
def test_sort_kernels_agree():
    rng = np.random.default_rng(7)
    for n in (2, 17, 100, 5000, 70000):
        for high in (2, 50, 1 << 40):
            k = rng.integers(0, high, n).astype(np.int64)
            a, b = np.arange(n, dtype=np.int64), np.arange(n, dtype=np.int64)
            depth = 2 * (n.bit_length() - 1)
            kernels.kernel("std_sort")(a, k, depth)
            jit_std_sort(b, k, depth)
            assert np.array_equal(a, b)
            assert np.array_equal(std_sort_desc(k), a)


@aot
def test_voxel_kernels_agree_on_scenes():
    """The whole voxelizer through each kernel: bricks and first-touch times equal."""
    for scene, res, sep in (("primitives", 128, 6), ("gyroid", 64, 26), ("primitives", 256, 26)):
        v, f = make_scene(scene)
        got = voxelize_mesh(v, f, res, sep, times=True)
        kernels._loaded["emit_voxels"] = jit_emit_voxels
        try:
            want = voxelize_mesh(v, f, res, sep, times=True)
        finally:
            kernels._loaded.pop("emit_voxels")
        assert got[0].equals(want[0]) and np.array_equal(got[1], want[1])


def test_merge_entries_against_numpy():
    """Sorted distinct keys, OR-ed masks, lexicographically least (major, minor) per key, for
    keys narrow enough for the packed sort and wide ones (argsort)."""
    from tsvdag.voxelize import key_order, merge_entries

    rng = np.random.default_rng(3)
    for n, high in ((1, 5), (1000, 50), (50000, 1 << 27), (3000, 1 << 63)):
        keys = rng.integers(0, high, n, dtype=np.uint64)
        masks = np.uint64(1) << rng.integers(0, 64, n, dtype=np.uint64)
        major = rng.integers(0, 4, n, dtype=np.uint64)
        minor = rng.integers(0, 1 << 40, n, dtype=np.uint64)
        assert np.array_equal(np.sort(keys), keys[key_order(keys)])
        k, m, a, b = merge_entries(keys, masks, major, minor)
        want = np.unique(keys)
        assert np.array_equal(k, want)
        for j in rng.choice(len(want), min(len(want), 50), replace=False):
            sel = keys == want[j]
            assert m[j] == np.bitwise_or.reduce(masks[sel])
            assert (a[j], b[j]) == min(zip(major[sel], minor[sel], strict=True))
        k2, m2, a2, b2 = merge_entries(keys, masks, None, None, timed=False)
        assert np.array_equal(k2, k) and np.array_equal(m2, m) and a2.size == b2.size == 0


@aot
def test_ahead_of_time_kernels_release_the_gil():
    """While a compiled kernel runs on one thread, Python code runs on another (the AOT wrappers
    are built with numba's release_gil, as nogil=True does for the JIT): a GIL held for the
    whole sort would let the main thread count nothing until the kernel returned."""
    import threading

    keys = np.random.default_rng(0).integers(0, 1 << 40, 2_000_000).astype(np.int64)
    order = np.arange(keys.shape[0], dtype=np.int64)
    worker = threading.Thread(target=kernels.kernel("std_sort"), args=(order, keys, 2 * (keys.size.bit_length() - 1)))
    worker.start()
    counted = 0
    while worker.is_alive():
        counted += 1
    worker.join()
    assert counted > 10_000
    assert np.array_equal(keys[order], np.sort(keys)[::-1])


@aot
def test_translation_search_kernels_agree():
    """The translation search through the ahead-of-time kernels finds the parents numba's JIT
    finds, on random items with planted matches at every translation level's cell size."""
    from test_window_hash import _random_items

    from search.parent_search import find_parents

    rng = np.random.default_rng(11)
    for r, base, derived, density in ((4, 30, 60, 0.3), (8, 20, 60, 0.1), (16, 6, 20, 0.02)):
        grids = _random_items(rng, r, base, derived, density)
        want, got = find_parents(grids, chunk=7), find_parents(grids, chunk=7, kernels=kernels.kernel)
        assert all(np.array_equal(a, b) for a, b in zip(want.__dict__.values(), got.__dict__.values(), strict=True))


@aot
@pytest.mark.parametrize("tag", ["u4", "i8"])
def test_index_kernels_agree_for_both_entry_types(tag):
    """table_keys, compact_index, sort_index and query built for uint32 and int64 entries
    against the JIT: the same rows, the same kept rows, a sorted index, the same candidates."""
    from test_window_hash import _random_items

    from search import window_hash as wh
    from search import window_keys as wk

    dtype = np.uint32 if tag == "u4" else np.int64
    level, n_cube = 3, wk.N_CUBE
    items = wk.pack_grids(_random_items(np.random.default_rng(5), 8, 20, 80, 0.1))
    n, coords, (fwd, inv) = items.shape[0], wk.morton_coords(level), wk.powers(level)
    nvox, lo, hi = kernels.kernel("item_stats")(items, coords)
    allowed = wk.table_transforms(np.arange(n_cube))
    keys, entries = np.empty(n * n_cube, np.uint64), np.empty(n * n_cube, dtype)
    kernels.kernel(f"table_keys__{tag}")(items, 0, n, coords, lo, hi, allowed, fwd, level, keys, entries)
    k2, e2 = np.empty_like(keys), np.empty(keys.shape, np.int64)
    wh.table_keys(items, 0, n, coords, lo, hi, allowed, fwd, level, k2, e2)
    assert np.array_equal(keys, k2) and np.array_equal(entries, e2)
    open_ = np.random.default_rng(6).random(n) < 0.8
    m = kernels.kernel(f"compact_index__{tag}")(keys, entries, open_, 3)
    rank = e2 // n_cube
    keep = open_[rank] & (rank >= 3)
    assert m == keep.sum() and np.array_equal(keys[:m], k2[keep]) and np.array_equal(entries[:m], e2[keep])
    keys, entries = keys[:m], entries[:m]
    kernels.kernel(f"sort_index__{tag}")(keys, entries)
    assert np.all(keys[:-1] <= keys[1:])
    assert sorted(zip(keys.tolist(), entries.tolist(), strict=True)) == sorted(
        zip(k2[keep].tolist(), e2[keep].tolist(), strict=True)
    )
    bits = 8
    directory = np.append(np.searchsorted(keys, np.arange(1 << bits, dtype=np.uint64) << np.uint64(64 - bits)), m)
    outs = []
    for query, ents in ((kernels.kernel(f"query__{tag}"), entries), (wh.query, entries.astype(np.int64))):
        out_b, out_key = np.empty(1 << 16, np.int32), np.empty(1 << 16, np.int64)
        seen = np.zeros(n, np.int32)
        allowed_t = np.ones(n_cube, bool)
        count, a_next, dead = query(items, 0, n, coords, nvox, open_, seen, allowed_t, fwd, inv, level,
                                    keys, ents, directory.astype(np.int64), 64 - bits, out_b, out_key, 0)  # fmt: skip
        outs.append((count, a_next, dead, sorted(zip(out_b[:count].tolist(), out_key[:count].tolist(), strict=True))))
    assert outs[0] == outs[1] and outs[0][0] > 0


def test_build_kernels_against_numpy():
    """class_min: the lexicographically least (major, minor) per class; sorted_row_seeds:
    boost's hash_combine over each row sorted, with empty children as 0xFFFFFFFF (also where
    the child level is empty)."""
    rng = np.random.default_rng(5)
    classes = rng.integers(0, 300, 20000).astype(np.int32)
    classes[:300] = np.arange(300)
    times = np.stack([rng.integers(0, 4, 20000), rng.integers(0, 1 << 40, 20000)], axis=1).astype(np.uint64)
    got = kernels.kernel("class_min")(classes, times, 300)
    for c in rng.choice(300, 40, replace=False):
        assert tuple(got[c]) == min(map(tuple, times[classes == c]))

    def numpy_seeds(values):
        seed = np.zeros(values.shape[0], np.uint64)
        u = np.uint64
        with np.errstate(over="ignore"):
            for j in range(values.shape[1]):
                seed ^= values[:, j] + u(0x9E3779B9) + (seed << u(6)) + (seed >> u(2))
        return seed

    seeds = kernels.kernel("sorted_row_seeds")
    rows = rng.integers(-1, 50, (3000, 8))
    handle = rng.integers(0, 1 << 40, 50)
    mapped = np.where(rows < 0, np.uint64(0xFFFFFFFF), handle[np.maximum(rows, 0)].astype(np.uint64))
    assert np.array_equal(seeds(rows, handle, True), numpy_seeds(np.sort(mapped, axis=1)))
    leaf = rng.integers(0, 256, (3000, 8))
    assert np.array_equal(
        seeds(leaf, np.zeros(0, np.int64), False), numpy_seeds(np.sort(leaf.astype(np.uint64), axis=1))
    )
    empty = np.full((4, 8), -1, np.int64)
    assert np.array_equal(
        seeds(empty, np.zeros(0, np.int64), True), numpy_seeds(np.full((4, 8), 0xFFFFFFFF, np.uint64))
    )


@aot
def test_level_kernels_agree():
    """Transform-aware builds through the ahead-of-time level kernels (distinct rows, smallest
    images) equal those through numba's JIT of search.level_kernels, array for array."""
    import search.compiled
    from tsvdag import build_dag

    v, f = make_scene("primitives")
    bricks = voxelize_mesh(v, f, 64)
    got = {m: build_dag(bricks, m) for m in ("S", "SA", "A")}
    loader = search.compiled._loader
    search.compiled.use_loader(None)
    try:
        want = {m: build_dag(bricks, m) for m in got}
    finally:
        search.compiled.use_loader(loader)
    for m, a in got.items():
        b = want[m]
        for x, y in zip(a.child_item + a.child_transform, b.child_item + b.child_transform, strict=True):
            assert np.array_equal(x, y), m
        assert np.array_equal(a.leaves, b.leaves), m


def test_parent_rows_against_numpy():
    """Parents of sorted child keys: their keys, rows of child items by slot, and the least
    child time, lexicographic, for octants and quadrants."""
    from tsvdag.dag import group_children

    rng = np.random.default_rng(9)
    for slot_bits in (3, 2):
        keys = np.unique(rng.integers(0, 1 << 14, 3000).astype(np.uint64))
        ids = rng.integers(0, 500, keys.shape[0]).astype(np.int32)
        times = np.stack([rng.integers(0, 3, keys.shape[0]), rng.integers(0, 1 << 40, keys.shape[0])], axis=1)
        times = times.astype(np.uint64)
        parent, rows, t = group_children(keys, ids, slot_bits, times)
        want_parent = np.unique(keys >> np.uint64(slot_bits))
        assert np.array_equal(parent, want_parent)
        at = np.searchsorted(want_parent, keys >> np.uint64(slot_bits))
        want_rows = np.full((want_parent.shape[0], 1 << slot_bits), -1, np.int32)
        want_rows[at, (keys & np.uint64((1 << slot_bits) - 1)).astype(np.int64)] = ids
        assert np.array_equal(rows, want_rows)
        for p in rng.choice(want_parent.shape[0], 40, replace=False):
            assert tuple(t[p]) == min(map(tuple, times[at == p]))
        assert group_children(keys, ids, slot_bits)[2] is None
