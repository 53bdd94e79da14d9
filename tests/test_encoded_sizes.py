"""The sizes without the encoding (tsvdag.encoding.encoded_sizes_of, behind stats.encoded_sizes):
byte for byte ``encode(structure, config).size_bytes``, in every configuration, for every method."""

import numpy as np
import pytest
from conftest import REFERENCE, need
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dag import EDGE_CASES, _grid
from test_encoding import REFERENCE_FILES
from test_stats import METHODS, bricks, built  # noqa: F401 (fixtures: the 32³ voxels of every transform type)
from test_translation_encoding import built as translation_built

from groups import PermutationGroup, parse_elements
from tsvdag import Bricks, TsvdagInputError, build_dag, read_svo
from tsvdag import encoding as encoding_module
from tsvdag.dag import SVDAG
from tsvdag.encoding import encode, encoded_sizes_of
from tsvdag.inputs import load_input
from tsvdag.stats import encoded_sizes, size_configs

SMALL_METHODS = ("svdag", "S", "A", "SA", "ssvdag", "ssvdag-original", "SA+T", "all")


def configs_of(structure) -> list[str]:
    """The configs of the statistics table, and SVDAG32 for a plain SVDAG."""
    return size_configs(structure) + (["svdag32"] if isinstance(structure, SVDAG) else [])


def check_sizes(structure) -> dict[str, int]:
    """The size path against the encoder, config by config, and alone against all at once (what
    the configs share per level must not leak from one into another)."""
    configs = configs_of(structure)
    sizes = encoded_sizes_of(structure, configs)
    assert list(sizes) == configs
    for config in configs:
        assert sizes[config] == encode(structure, config).size_bytes, config
        assert encoded_sizes_of(structure, [config]) == {config: sizes[config]}, config
    assert encoded_sizes_of(structure, configs[::-1]) == sizes
    assert list(encoded_sizes(structure).values()) == [sizes[c] for c in size_configs(structure)]
    return sizes


# ---- every method on the 32³ voxels of tests/test_stats.py --------------------------------------


@pytest.mark.parametrize("method", [*METHODS, "group"])
def test_every_method(built, method):  # noqa: F811 (the fixture)
    check_sizes(built[method])


def test_a_custom_group(bricks):  # noqa: F811 (the fixture)
    """A researcher-defined group from generators (a mirror and a 3-cycle of the axes)."""
    group = PermutationGroup.from_generators(parse_elements("1;8"), name="custom")
    check_sizes(build_dag(bricks, group=group))


@pytest.mark.parametrize("level", [2, 3, 4])
def test_translations_on_a_scene(level):
    dag = build_dag(load_input("scene:gyroid", 64).bricks, "SA+T", translation_level=level)
    assert dag.translation_level == level and any((t != 0).any() for t in dag.translation)
    check_sizes(dag)


# ---- the reference scenes at 256³ and the authors' sizes ----------------------------------------


@pytest.mark.parametrize("scene", ["bunny", "dragon"])
def test_reference_scenes(scene, reference):
    """Every method at 256³, and every recorded size of the authors reproduced by the size path."""
    svdag = read_svo(need(REFERENCE / f"{scene}_256.svo"))
    recorded = reference[scene]["256"]["size_bytes"]
    for method in ("svdag", "S", "A", "SA", "ssvdag", "ssvdag-original", "all"):
        structure = svdag if method == "svdag" else build_dag(svdag, method)
        sizes = check_sizes(structure)
        for key, size in recorded.get(method, {}).items():
            assert encoded_sizes(structure)[key] == size, (method, key)
        if method == "svdag":
            assert sizes["svdag32"] == recorded["svdag32"]


@pytest.mark.parametrize("scene,res", REFERENCE_FILES)
def test_authors_sizes_at_every_resolution(scene, res, reference):
    """The recorded sizes of the authors up to 4096³ (1024³ and above: -m slow), by the size path."""
    svdag = read_svo(need(REFERENCE / f"{scene}_{res}.svo"))
    for method, recorded in reference[scene][str(res)]["size_bytes"].items():
        if method == "svdag32" or "+T" in method:  # not in the table / test_reference_translations
            continue
        sizes = encoded_sizes(svdag if method == "svdag" else build_dag(svdag, method))
        assert {key: sizes[key] for key in recorded} == recorded, method


@pytest.mark.parametrize("scene,level", [("dragon", 2), ("dragon", 3), ("dragon", 4), ("bunny", 4)])
def test_reference_translations(scene, level, reference):
    """SA+T as built and in the authors' form (tests/test_translation_encoding.py), whose sizes
    are the recorded ones."""
    _, dag, authors = translation_built(scene, 256, level)
    check_sizes(dag)
    check_sizes(authors)
    sizes = encoded_sizes(authors)
    for key, size in reference[scene]["256"]["size_bytes"].get(f"SA+T{level}", {}).items():
        assert sizes[key] == size, key


# ---- random and degenerate voxel sets -----------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 5), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1), st.sampled_from(SMALL_METHODS))
def test_random_grids(log_res, density, seed, method):
    grid = np.random.default_rng(seed).random((2**log_res,) * 3) < density
    check_sizes(build_dag(Bricks.from_dense(grid), method))


@pytest.mark.parametrize("name", sorted(EDGE_CASES))
@pytest.mark.parametrize("method", ["svdag", "S", "SA", "SA+T", "all", "ssvdag"])
def test_degenerate_grids(name, method):
    """Empty, single-voxel, full and corner grids at 4³, 16³ and 64³ (tests/test_dag.py)."""
    check_sizes(build_dag(Bricks.from_dense(_grid(*EDGE_CASES[name])), method))


@pytest.mark.parametrize("res", [4, 8])
def test_tiny_resolutions(res):
    """4³ has no node level (a leaf is the root), 8³ one; single voxels, the full grid, empty."""
    one = np.zeros((res,) * 3, bool)
    one[res - 1, 0, res // 2] = True
    for voxels in (Bricks.from_dense(one), Bricks.from_dense(np.ones((res,) * 3, bool)), Bricks.empty(res)):
        for method in SMALL_METHODS:
            check_sizes(build_dag(voxels, method))


# ---- the shared pieces: blocks, distinct pointers, errors -------------------------------------------


def test_levels_in_blocks_give_the_same_sizes(monkeypatch, built):  # noqa: F811 (the fixture)
    """Pointers are valued and laid out in blocks of EMIT_POINTERS (whole nodes): blocks of 7
    give the same sizes as one block."""
    whole = {m: encoded_sizes_of(built[m], configs_of(built[m])) for m in ("svdag", "S", "SA+T")}
    monkeypatch.setattr(encoding_module, "EMIT_POINTERS", 7)
    for method, sizes in whole.items():
        assert encoded_sizes_of(built[method], configs_of(built[method])) == sizes, method


@pytest.mark.parametrize("bound", [50, 5000, 1 << 40, 1 << 62])
def test_distinct_keys_as_numpy_unique(bound):
    """Counted in a table (bound <= k), sorted with the position packed in (fits 63 bits) or
    argsorted (does not): np.unique's values, inverse and counts each time."""
    rng = np.random.default_rng(bound % 1000)
    key = rng.integers(0, bound, 2000, dtype=np.int64)
    uniq, inverse, refs = encoding_module._distinct_keys(key.copy(), bound)
    expected = np.unique(key, return_inverse=True, return_counts=True)
    assert inverse.dtype == np.int32
    for got, want in zip((uniq, inverse, refs), expected, strict=True):
        assert np.array_equal(got, want)


def test_the_same_errors(monkeypatch, built):  # noqa: F811 (the fixture)
    """The size path refuses what the encoder refuses, with the same message."""
    for structure, config in ((built["SA"], "ssvdag"), (built["SA"], "svdag32"), (built["svdag"], "nope")):
        with pytest.raises(TsvdagInputError) as full:
            encode(structure, config)
        with pytest.raises(TsvdagInputError) as sized:
            encoded_sizes_of(structure, [config])
        assert str(full.value) == str(sized.value)
    monkeypatch.setattr(encoding_module, "MAX_WORDS", 0)  # every pointer is now too long
    with pytest.raises(TsvdagInputError, match="needs more than 48 bits") as full:
        encode(built["SA"], "base")
    with pytest.raises(TsvdagInputError) as sized:
        encoded_sizes_of(built["SA"], ["base"])
    assert str(full.value) == str(sized.value)
