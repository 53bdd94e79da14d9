"""Any group end to end (issue 15): every subgroup of the cube group and the overgroups of S+A
build, encode with ⌈log₂|G|⌉-bit transform ids, round-trip through the ``.tsvdag`` file (which
stores the group's generators), decode exactly and answer queries exactly; a list passed as
``group=`` gives the CLI's error; unsupported orders are refused by name."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from _grids import shifted_copies_grid, transformed_copies_grid

from groups import GroupError, named_group, subgroups
from tsvdag import Bricks, TsvdagInputError, build_dag, decode, encode, query
from tsvdag.fileformat import from_bytes, to_bytes
from tsvdag.pointer_format import transform_bits
from tsvdag_cli.main import main

SUBGROUPS = subgroups(named_group("SA"))
# one subgroup per width of the transform id: the query kernel is compiled once per width
QUERIED = {transform_bits(s.order): s.name for s in SUBGROUPS}
# the quick suite takes one subgroup per conjugacy class (33), the slow one the other 65
FIRST_OF_CLASS = {s.name for s in subgroups(named_group("SA"), up_to_conjugacy=True)} | set(QUERIED.values())
ROUND_TRIPS = [
    pytest.param(s, id=s.name, marks=() if s.name in FIRST_OF_CLASS else pytest.mark.slow) for s in SUBGROUPS
]


@cache
def grid(shifted: bool = False) -> np.ndarray:
    """Copies under S+A and AGL(3,2) (or, ``shifted``, under translations too)."""
    return shifted_copies_grid(32, 11) if shifted else transformed_copies_grid(32, 3)


def _round_trip(dag, config: str, queried: bool, shifted: bool = False):
    enc = encode(dag, config)
    assert enc.format.transform_bits == transform_bits(dag.group.order)
    back, meta = from_bytes(to_bytes(enc, method=dag.group.name))
    assert meta == {"method": dag.group.name, "group_order": dag.group.order}
    assert back.group == dag.group and np.array_equal(back.group.perms, dag.group.perms)  # same element order
    assert to_bytes(back, method=dag.group.name) == to_bytes(enc, method=dag.group.name)
    assert decode(back).equals(Bricks.from_dense(grid(shifted)))
    if queried:
        every = np.argwhere(np.ones(grid(shifted).shape, bool))
        assert np.array_equal(query(back, every), grid(shifted).reshape(-1))
    return enc


@pytest.mark.parametrize("sub", ROUND_TRIPS)
def test_every_subgroup_of_sa_round_trips(sub):
    dag = build_dag(Bricks.from_dense(grid()), group=sub)
    for config in ("base", "tables+huffman"):
        enc = _round_trip(dag, config, QUERIED[transform_bits(sub.order)] == sub.name)
        if config == "tables+huffman":  # one code length per element of the group, at every level
            assert all(lv.code_lengths.shape == (sub.order,) for lv in enc.levels)


@pytest.mark.parametrize("name", ["affine111", "affine", "all"])
def test_overgroups_round_trip(name):
    dag = build_dag(Bricks.from_dense(grid()), group=name)
    assert dag.group.order == {"affine111": 192, "affine": 1344, "all": 40320}[name]
    for config in ("base", "tables", "tables+huffman"):
        _round_trip(dag, config, queried=config != "tables")


@pytest.mark.parametrize("name", ["identity", "SA:2.3", "SA:8.5", "SA:16.1"])
def test_translations_with_any_cube_subgroup_round_trip(name):
    dag = build_dag(Bricks.from_dense(grid(True)), "SA+T", group=name, translation_level=3)
    assert dag.translation_level == 3 and any(np.any(t != 0) for t in dag.translation)
    for config in ("base", "tables+huffman"):
        enc = _round_trip(dag, config, queried=config == "base", shifted=True)
        if config == "tables+huffman":  # transform id, then the non-zero-axis mask
            assert all(lv.code_lengths.shape == (8 * dag.group.order,) for lv in enc.levels)


def test_a_list_as_group_gives_the_cli_error(capsys):
    bricks = Bricks.from_dense(grid())
    with pytest.raises(GroupError) as python_error:
        build_dag(bricks, group=[0, 1, 2])
    assert main(["build", "scene:gyroid", "--resolution", "16", "--method", "group", "--group-elements", "0;1;2"]) == 2
    assert capsys.readouterr().err.strip() == f"error: {python_error.value}"
    assert build_dag(bricks, group=[0, 1]).group == named_group("SA:2.0")  # a list that is a group builds
    assert build_dag(bricks, group="0;1").group == named_group("SA:2.0")  # the command line's syntax too
    with pytest.raises(GroupError) as text_error:
        build_dag(bricks, group="0;1;2")
    assert str(text_error.value) == str(python_error.value)
    with pytest.raises(TsvdagInputError, match="group= takes a PermutationGroup"):
        build_dag(bricks, group=3.5)


def test_unsupported_orders_are_refused_by_name():
    with pytest.raises(GroupError, match=r"order 20160 is not supported.*orders 2049\.\.40319"):
        build_dag(Bricks.from_dense(grid()), group="alternating")


def test_cli_subgroups_lists_names_orders_and_classes(capsys):
    import json

    assert main(["subgroups", "SA", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["subgroups"]
    assert len(listed) == 98 and len({s["conjugacy_class"] for s in listed}) == 33
    assert [s["name"] for s in listed] == [s.name for s in SUBGROUPS]
    assert all(named_group(s["name"]).order == s["order"] == len(s["elements"]) for s in listed[::7])
    assert main(["subgroups", "SA", "--classes"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "SA (order 48): 33 conjugacy classes" and len(out) == 2 + 33
    assert main(["subgroups", "square:SA"]) == 0
    assert capsys.readouterr().out.startswith("square:SA (order 8): 10 subgroups in 8 conjugacy classes")
    for bad, message in [("SA:4.99", "SA has no subgroup 'SA:4.99'"), ("all", "only groups up to order 2048")]:
        assert main(["subgroups", bad]) == 2
        assert message in capsys.readouterr().err


def test_cli_encodes_over_a_named_subgroup_and_info_shows_the_group(tmp_path, capsys):
    import json

    out = tmp_path / "sub.tsvdag"
    assert main(["encode", "scene:gyroid", "--resolution", "32", "--group", "SA:4.2", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("SA:4.2 / tables+huffman: encoded")
    assert main(["info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["method"] == "SA:4.2" and info["group_order"] == 4 and info["transform_bits"] == 2
    assert [tuple(g) for g in info["group_generators"]] == [tuple(g) for g in named_group("SA:4.2").generators]
    assert main(["info", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == "  group of order 4, 2 bits per transform id"
    assert main(["encode", "scene:gyroid", "--method", "SA", "--group", "affine", "--out", str(out)]) == 2
    assert "drop --method SA" in capsys.readouterr().err
