"""The CLI turns bad input into one ``error: ...`` line on stderr and a non-zero exit, never a traceback.

Contract (tsvdag/errors.py, tsvdag_cli/main.py): on bad input every command prints exactly one
non-empty stderr line starting with ``error:`` and exits with status 2. Most cases run
in-process through :func:`tsvdag_cli.main.main`; there, warnings and log records of level WARNING
or above are also forbidden, since in a real run they would add lines to stderr. A
representative subset runs in a real subprocess (``python -m tsvdag_cli`` and the installed
``tsvdag`` script), where warnings, logging and uncaught exceptions reach stderr for real.
Every input is created in ``tmp_path``.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import tsvdag
from tsvdag_cli.main import main

REPO = Path(__file__).resolve().parents[1]
EXIT_INPUT_ERROR = 2

TETRAHEDRON_OBJ = """\
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
f 1 2 4
f 1 4 3
f 2 3 4
"""

# A few voxels spread over a 16³ grid: several leaves, several level-3 nodes, one root.
SVO_VOXELS = np.array([[0, 0, 0], [1, 2, 3], [15, 15, 15], [7, 8, 9], [3, 12, 5], [9, 1, 14]])


# ----------------------------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------------------------


def rendered_lines(err: str) -> list[str]:
    """Non-empty stderr lines as a terminal shows them: text before a carriage return is overwritten.

    (Progress bars redraw themselves with '\r' and, with ``leave=False``, blank themselves out
    the same way, so a cleared bar followed by the error line renders as that one line.)
    """
    lines = [line.rsplit("\r", 1)[-1] for line in err.split("\n")]
    return [line for line in lines if line.strip()]


def assert_one_error_line(rc: int, err: str) -> str:
    """Exit status 2, and stderr renders as exactly one non-empty line starting with 'error:'."""
    assert "Traceback" not in err, err
    lines = rendered_lines(err)
    assert len(lines) == 1, f"expected one stderr line, got {len(lines)}:\n{err}"
    assert lines[0].startswith("error:"), lines[0]
    assert rc == EXIT_INPUT_ERROR, f"exit status {rc}, expected {EXIT_INPUT_ERROR}; stderr: {err}"
    return lines[0]


def run_main(argv: list[str], capsys, caplog) -> tuple[int, str, str]:
    """``main(argv)`` in-process; fails if it emitted any warning or WARNING+ log record."""
    caplog.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with caplog.at_level(logging.WARNING):
            rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert not caught, f"warnings would reach stderr: {[str(w.message) for w in caught]}"
    noisy = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert not noisy, f"log records would reach stderr: {noisy}"
    return rc, out, err


def run_subprocess(argv: list[str], cwd: Path, script: bool = False) -> subprocess.CompletedProcess:
    """The CLI in a fresh interpreter: ``python -m tsvdag_cli`` or the installed ``tsvdag`` script."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("PYTHONWARNINGS", None)
    if script:
        exe = Path(sys.executable).parent / "tsvdag"
        if not exe.exists():
            pytest.skip(f"console script not installed at {exe} (pip install -e .)")
        cmd = [str(exe)]
    else:
        cmd = [sys.executable, "-m", "tsvdag_cli"]
    return subprocess.run(cmd + [str(a) for a in argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def write_text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def valid_svo_bytes(tmp_path: Path) -> tuple[bytes, tsvdag.SVDAG]:
    """A valid 16³ .svo written by the library, and its DAG."""
    dag = tsvdag.build_svdag(tsvdag.Bricks.from_voxels(SVO_VOXELS, 16))
    path = tmp_path / "valid.svo"
    tsvdag.write_svo(dag, path)
    return path.read_bytes(), dag


def svo_offsets(dag: tsvdag.SVDAG) -> dict[str, int]:
    """Byte offsets of the sections of an .svo file written by ``write_svo`` (see svo_io)."""
    off = {"header": 0, "levels": 16}
    pos = 16 + 3 * 8  # magic, version, level count; three empty levels 0..2
    for level, rows in zip(range(3, dag.root_level + 1), dag.nodes, strict=True):
        off[f"count{level}"] = pos
        off[f"nodes{level}"] = pos + 8
        pos += 8 + 32 * rows.shape[0]
    off["leaf_count"] = pos
    off["leaves"] = pos + 8
    off["trailer"] = pos + 8 + 8 * dag.leaves.shape[0]
    off["end"] = off["trailer"] + 12
    return off


# ----------------------------------------------------------------------------------------------
# Bad inputs: each builder writes its files under tmp_path and returns the argv
# ----------------------------------------------------------------------------------------------


def _garbage(path: Path, seed: int = 0, size: int = 600) -> Path:
    path.write_bytes(np.random.default_rng(seed).integers(0, 256, size, dtype=np.uint8).tobytes())
    return path


def _svo_patched(tmp_path: Path, offset_of, value: bytes) -> Path:
    """The valid .svo with ``value`` written over the bytes at ``offset_of(section offsets)``."""
    data, dag = valid_svo_bytes(tmp_path)
    at = offset_of(svo_offsets(dag))
    data = data[:at] + value + data[at + len(value) :]
    path = tmp_path / "patched.svo"
    path.write_bytes(data)
    return path


def _svo_child_past_leaves(tmp_path: Path) -> Path:
    """Level-3 node 0, child slot 0 set to num_leaves (one past the last leaf)."""
    _, dag = valid_svo_bytes(tmp_path)
    value = np.array([dag.leaves.shape[0]], "<u4").tobytes()
    return _svo_patched(tmp_path, lambda off: off["nodes3"], value)


def _svo_child_past_nodes(tmp_path: Path) -> Path:
    """Root (level 4) child slot 7 set to a huge index (but not the empty marker)."""
    value = np.array([123456], "<u4").tobytes()
    return _svo_patched(tmp_path, lambda off: off["nodes4"] + 4 * 7, value)


def _valid_svo(tmp_path: Path) -> Path:
    return _svo_patched(tmp_path, lambda off: 0, b"")


def _npy(tmp_path: Path, array: np.ndarray, name: str = "v.npy", allow_pickle: bool = False) -> Path:
    path = tmp_path / name
    np.save(path, array, allow_pickle=allow_pickle)
    return path


def _npz(tmp_path: Path, name: str, **arrays: np.ndarray) -> Path:
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


def _truncated(path: Path, cut: int) -> Path:
    """Drop the last ``cut`` bytes of ``path``."""
    path.write_bytes(path.read_bytes()[:-cut])
    return path


def _directory(path: Path) -> Path:
    path.mkdir()
    return path


def _translations(*options) -> list:
    """``tsvdag build`` of a small scene with SA+T and the given options."""
    return ["build", "scene:gyroid", "--resolution", 16, "--method", "SA+T", *options]


BAD_INPUTS = {
    # missing files
    "missing_mesh": lambda p: ["build", p / "missing.obj", "--resolution", 16],
    "missing_npy": lambda p: ["build", p / "missing.npy", "--resolution", 16],
    "missing_svo": lambda p: ["build", p / "missing.svo"],
    "missing_no_suffix": lambda p: ["build", p / "missing", "--resolution", 16],
    "verify_missing": lambda p: ["verify", p / "missing.ply", "--resolution", 16],
    "voxelize_missing": lambda p: ["voxelize", p / "missing.stl", "--resolution", 16, "--out", p / "o.npy"],
    # unreadable meshes and formats
    "garbage_ply": lambda p: ["build", _garbage(p / "x.ply"), "--resolution", 16],
    "garbage_obj": lambda p: ["build", _garbage(p / "x.obj", 1), "--resolution", 16],
    "garbage_stl": lambda p: ["build", _garbage(p / "x.stl", 2), "--resolution", 16],
    "garbage_off": lambda p: ["build", _garbage(p / "x.off", 3), "--resolution", 16],
    "garbage_glb": lambda p: ["build", _garbage(p / "x.glb", 4), "--resolution", 16],
    "text_garbage_obj": lambda p: ["build", write_text(p / "t.obj", "hello\nworld 1 2\n"), "--resolution", 16],
    "ply_header_only": lambda p: [
        "build",
        write_text(
            p / "h.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        ),
        "--resolution",
        16,
    ],
    "unknown_suffix": lambda p: ["build", write_text(p / "x.xyz123", TETRAHEDRON_OBJ), "--resolution", 16],
    "directory_as_mesh": lambda p: ["build", _directory(p / "dir.obj"), "--resolution", 16],
    # .svo files
    "svo_empty_file": lambda p: ["build", write_text(p / "e.svo", "")],
    "svo_wrong_magic": lambda p: ["build", _svo_patched(p, lambda off: 0, b"\x00\x01\x02\x03")],
    "svo_text_file": lambda p: ["build", write_text(p / "t.svo", TETRAHEDRON_OBJ)],
    "svo_wrong_version": lambda p: ["build", _svo_patched(p, lambda off: 4, np.array([3], "<u4").tobytes())],
    "svo_level_count_huge": lambda p: ["build", _svo_patched(p, lambda off: 8, np.array([2**40], "<u8").tobytes())],
    "svo_node_count_huge": lambda p: [
        "build",
        _svo_patched(p, lambda off: off["count3"], np.array([2**60], "<u8").tobytes()),
    ],
    "svo_leaf_count_huge": lambda p: [
        "build",
        _svo_patched(p, lambda off: off["leaf_count"], np.array([2**61], "<u8").tobytes()),
    ],
    "svo_bad_resolution": lambda p: [
        "build",
        _svo_patched(p, lambda off: off["trailer"], np.array([100], "<u4").tobytes()),
    ],
    "svo_root_level_mismatch": lambda p: [
        "build",
        _svo_patched(p, lambda off: off["trailer"] + 4, np.array([7], "<u4").tobytes()),
    ],
    "svo_trailing_bytes": lambda p: ["build", _svo_patched(p, lambda off: off["end"], b"\x00")],
    "svo_child_past_leaves": lambda p: ["build", _svo_child_past_leaves(p)],
    "svo_child_past_nodes": lambda p: ["build", _svo_child_past_nodes(p)],
    "verify_svo_child_past_leaves": lambda p: ["verify", _svo_child_past_leaves(p)],
    "svo_resolution_mismatch": lambda p: ["build", _valid_svo(p), "--resolution", 32],
    # resolutions
    "resolution_100_mesh": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ), "--resolution", 100],
    "resolution_2_mesh": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ), "--resolution", 2],
    "resolution_131072_mesh": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ), "--resolution", 131072],
    "resolution_0_mesh": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ), "--resolution", 0],
    "resolution_negative_mesh": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ), "--resolution=-16"],
    "resolution_100_npy": lambda p: ["build", _npy(p, np.zeros((1, 3), np.int32)), "--resolution", 100],
    "resolution_100_svo": lambda p: ["build", _valid_svo(p), "--resolution", 100],
    "resolution_100_voxelize": lambda p: [
        "voxelize",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        100,
        "--out",
        p / "o.npy",
    ],
    "mesh_without_resolution": lambda p: ["build", write_text(p / "t.obj", TETRAHEDRON_OBJ)],
    "npy_without_resolution": lambda p: ["build", _npy(p, np.zeros((1, 3), np.int32))],
    "voxelize_without_resolution": lambda p: [
        "voxelize",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--out",
        p / "o.npy",
    ],
    # empty / invalid meshes
    "obj_vertices_only": lambda p: [
        "build",
        write_text(p / "v.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        "--resolution",
        16,
    ],
    "obj_empty_file": lambda p: ["build", write_text(p / "e.obj", ""), "--resolution", 16],
    "obj_nan_vertex": lambda p: [
        "build",
        write_text(p / "n.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"),
        "--resolution",
        16,
    ],
    "obj_inf_vertex": lambda p: [
        "build",
        write_text(p / "i.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"),
        "--resolution",
        16,
    ],
    "obj_minus_inf_vertex": lambda p: [
        "build",
        write_text(p / "i.obj", TETRAHEDRON_OBJ.replace("v 0 0 1", "v 0 0 -inf")),
        "--resolution",
        16,
    ],
    "obj_all_collinear": lambda p: [
        "build",
        write_text(p / "c.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nv 3 3 3\nf 1 2 3\nf 2 3 4\nf 1 2 4\n"),
        "--resolution",
        16,
    ],
    "obj_repeated_vertex_faces": lambda p: [
        "build",
        write_text(p / "r.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 2 3 3\n"),
        "--resolution",
        16,
    ],
    "obj_all_vertices_coincide": lambda p: [
        "build",
        write_text(p / "s.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n"),
        "--resolution",
        16,
    ],
    "obj_face_index_out_of_range": lambda p: [
        "build",
        write_text(p / "o.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        "--resolution",
        16,
    ],
    # voxel arrays
    "npy_shape_n2": lambda p: ["build", _npy(p, np.zeros((5, 2), np.int32)), "--resolution", 16],
    "npy_shape_n31": lambda p: ["build", _npy(p, np.zeros((5, 3, 1), np.int32)), "--resolution", 16],
    "npy_shape_1d": lambda p: ["build", _npy(p, np.arange(6)), "--resolution", 16],
    "npy_negative": lambda p: ["build", _npy(p, np.array([[1, 2, 3], [0, -1, 0]])), "--resolution", 16],
    "npy_equal_resolution": lambda p: ["build", _npy(p, np.array([[1, 2, 3], [0, 16, 0]])), "--resolution", 16],
    "npy_far_outside": lambda p: ["build", _npy(p, np.array([[1, 2, 10**9]])), "--resolution", 16],
    "npy_float_fraction": lambda p: ["build", _npy(p, np.array([[1.0, 2.5, 3.0]])), "--resolution", 16],
    "npy_float_nan": lambda p: ["build", _npy(p, np.array([[1.0, np.nan, 3.0]])), "--resolution", 16],
    "npy_bool": lambda p: ["build", _npy(p, np.ones((2, 3), bool)), "--resolution", 16],
    "npy_object": lambda p: [
        "build",
        _npy(p, np.array([[1, 2, 3]], dtype=object), allow_pickle=True),
        "--resolution",
        16,
    ],
    "npy_garbage": lambda p: ["build", _garbage(p / "g.npy"), "--resolution", 16],
    "npy_truncated": lambda p: ["build", _truncated(_npy(p, np.ones((4, 3), np.int64)), 5), "--resolution", 16],
    "npz_two_arrays": lambda p: [
        "build",
        _npz(p, "two.npz", a=np.zeros((1, 3), int), b=np.ones((1, 3), int)),
        "--resolution",
        16,
    ],
    "npz_no_arrays": lambda p: ["build", _npz(p, "none.npz"), "--resolution", 16],
    # options
    "memory_limit_words": lambda p: _translations("--memory-limit", "lots"),
    "memory_limit_zero": lambda p: _translations("--memory-limit", "0"),
    "translations_over_8_factorial": lambda p: _translations("--group-generators", "1,0,2,3,4,5,6,7"),
    # outputs
    "voxelize_out_txt": lambda p: [
        "voxelize",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        16,
        "--out",
        p / "o.txt",
    ],
    "voxelize_out_ply": lambda p: [
        "voxelize",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        16,
        "--out",
        p / "o.ply",
    ],
    "voxelize_out_missing_dir": lambda p: [
        "voxelize",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        16,
        "--out",
        p / "no" / "o.npy",
    ],
    "build_out_is_directory": lambda p: [
        "build",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        16,
        "--quiet",
        "--out",
        p,
    ],
    "build_stats_missing_dir": lambda p: [
        "build",
        write_text(p / "t.obj", TETRAHEDRON_OBJ),
        "--resolution",
        16,
        "--quiet",
        "--stats",
        p / "no" / "s.json",
    ],
}

# Bad inputs the CLI does not yet turn into one error line (library bugs, see the reasons).
KNOWN_BUGS = {
    "npz_corrupt": (
        lambda p: ["build", _truncated(_npz(p, "c.npz", voxels=np.zeros((4, 3), np.int32)), 30), "--resolution", 16],
        "inputs.load_voxel_array catches OSError/ValueError/EOFError only; a truncated or "
        "corrupt .npz raises zipfile.BadZipFile -> traceback, exit 1",
    ),
    "npz_object_member": (
        lambda p: ["build", _npz(p, "o.npz", voxels=np.array([[1, 2, 3]], dtype=object)), "--resolution", 16],
        "inputs.load_voxel_array reads the .npz member data['voxels'] outside its try block; the "
        "lazy ValueError (object array, allow_pickle=False) escapes -> traceback, exit 1",
    ),
    "obj_vertex_overflows_float32": (
        lambda p: ["build", write_text(p / "b.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n"), "--resolution", 16],
        "meshio.check_mesh tests isfinite on float64 before the float32 cast: 1e39 becomes inf, "
        "fit_to_grid gives NaN, RuntimeWarnings on stderr and exit 0 with an empty voxel set",
    ),
    "obj_extent_overflows_float32": (
        lambda p: ["build", write_text(p / "b.obj", "v -3e38 0 0\nv 3e38 0 0\nv 0 1 0\nf 1 2 3\n"), "--resolution", 16],
        "finite float32 vertices whose extent (max - min) overflows: fit_to_grid gives NaN, "
        "RuntimeWarnings on stderr and exit 0 with an empty voxel set",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_gives_one_error_line(case, tmp_path, capsys, caplog):
    """main() on each bad input: exit 2, exactly one 'error:' line on stderr, no warnings or logs."""
    argv = BAD_INPUTS[case](tmp_path)
    rc, _, err = run_main(argv, capsys, caplog)
    assert_one_error_line(rc, err)


@pytest.mark.parametrize("case", sorted(KNOWN_BUGS))
def test_known_bad_inputs_give_one_error_line(case, tmp_path, capsys, caplog):
    """Same contract for inputs that once escaped it (regressions; the reason says how)."""
    argv = KNOWN_BUGS[case][0](tmp_path)
    rc, _, err = run_main(argv, capsys, caplog)
    assert_one_error_line(rc, err)


def test_error_messages_name_the_problem(tmp_path, capsys, caplog):
    """A few messages are specific: the file name, and what is wrong with it."""
    expectations = {
        "missing_mesh": ["missing.obj", "no such file"],
        "unknown_suffix": ["x.xyz123"],
        "svo_wrong_magic": ["magic"],
        "svo_wrong_version": ["version"],
        "svo_child_past_leaves": ["child"],
        "resolution_100_mesh": ["power of two"],
        "resolution_131072_mesh": ["out of range"],
        "mesh_without_resolution": ["--resolution"],
        "obj_nan_vertex": ["NaN"],
        "obj_all_collinear": ["degenerate"],
        "npy_negative": ["outside the grid"],
        "npy_float_fraction": ["integers"],
        "npz_two_arrays": ["voxels"],
        "voxelize_out_txt": [".npy", ".svo"],
        "memory_limit_words": ["--memory-limit", "4GiB"],
        "memory_limit_zero": ["positive"],
        "translations_over_8_factorial": ["not a subgroup of the 48 cube transforms"],
    }
    for case, words in expectations.items():
        case_dir = tmp_path / case
        case_dir.mkdir()
        rc, _, err = run_main(BAD_INPUTS[case](case_dir), capsys, caplog)
        line = assert_one_error_line(rc, err)
        for word in words:
            assert word in line, f"{case}: {word!r} not in {line!r}"


def _truncation_lengths(data: bytes, dag: tsvdag.SVDAG) -> list[int]:
    """About 20 truncation lengths: 0, inside the header, at and inside every section, len - 1."""
    off = svo_offsets(dag)
    mid = lambda a, b: (a + b) // 2  # noqa: E731
    lengths = {
        0, 1, 3, 4, 7, 8, 12, 15, 16, 20, 24, 39,
        off["count3"] + 4, off["nodes3"], off["nodes3"] + 13, mid(off["nodes3"], off["count4"]),
        off["count4"] + 5, off["nodes4"] + 31, off["leaf_count"], off["leaf_count"] + 3,
        mid(off["leaves"], off["trailer"]), off["trailer"] - 1, off["trailer"], off["trailer"] + 4,
        off["trailer"] + 8, len(data) - 1,
    }  # fmt: skip
    assert off["end"] == len(data)
    return sorted(n for n in lengths if n < len(data))


def test_truncated_svo_gives_one_error_line(tmp_path, capsys, caplog):
    """A valid .svo cut at ~25 lengths (0, 3, 8, mid-level, mid-leaves, ..., len-1) always errors cleanly."""
    data, dag = valid_svo_bytes(tmp_path)
    assert dag.root_level == 4 and dag.nodes[0].shape[0] > 1 and dag.leaves.shape[0] > 1
    lengths = _truncation_lengths(data, dag)
    assert len(lengths) >= 20
    for n in lengths:
        path = tmp_path / f"cut{n}.svo"
        path.write_bytes(data[:n])
        rc, _, err = run_main(["build", path, "--quiet"], capsys, caplog)
        line = assert_one_error_line(rc, err)
        assert f"cut{n}.svo" in line


def test_valid_svo_fixture_is_accepted(tmp_path, capsys, caplog):
    """Control for the .svo cases: the untouched file builds and verifies (exit 0, nothing on stderr)."""
    path = _valid_svo(tmp_path)
    for command in ("build", "verify"):
        rc, _, err = run_main([command, path, "--quiet"], capsys, caplog)
        assert rc == 0 and err == ""


# ----------------------------------------------------------------------------------------------
# Real processes
# ----------------------------------------------------------------------------------------------

SUBPROCESS_CASES = [
    "missing_mesh",
    "garbage_ply",
    "garbage_obj",
    "unknown_suffix",
    "svo_wrong_magic",
    "svo_child_past_leaves",
    "resolution_100_mesh",
    "mesh_without_resolution",
    "obj_nan_vertex",
    "obj_all_collinear",
    "npy_shape_n2",
    "npz_two_arrays",
    "voxelize_out_txt",
]


@pytest.mark.parametrize("case", SUBPROCESS_CASES)
def test_bad_input_in_subprocess(case, tmp_path):
    """``python -m tsvdag_cli``: one 'error:' line on the real stderr (warnings and logs included), exit 2."""
    argv = BAD_INPUTS[case](tmp_path)
    proc = run_subprocess(argv, tmp_path)
    assert_one_error_line(proc.returncode, proc.stderr)


def test_truncated_svo_via_console_script(tmp_path):
    """The installed ``tsvdag`` script on a truncated .svo: one error line, exit 2."""
    data, _ = valid_svo_bytes(tmp_path)
    path = tmp_path / "cut.svo"
    path.write_bytes(data[: len(data) // 2])
    proc = run_subprocess(["verify", path], tmp_path, script=True)
    assert_one_error_line(proc.returncode, proc.stderr)


@pytest.mark.parametrize("case", ["npz_corrupt", "obj_vertex_overflows_float32"])
def test_known_bugs_in_subprocess(case, tmp_path, request):
    """The fixed bugs as a user would see them: once a traceback, or warnings and exit 0."""
    proc = run_subprocess(KNOWN_BUGS[case][0](tmp_path), tmp_path)
    assert_one_error_line(proc.returncode, proc.stderr)


# ----------------------------------------------------------------------------------------------
# Positive controls
# ----------------------------------------------------------------------------------------------


def test_build_tetrahedron_writes_stats(tmp_path, capsys, caplog):
    """A valid tetrahedron .obj: ``build --resolution 16 --quiet --stats`` exits 0 with complete JSON."""
    obj = write_text(tmp_path / "tet.obj", TETRAHEDRON_OBJ)
    stats_path = tmp_path / "out.json"
    rc, out, err = run_main(["build", obj, "--resolution", 16, "--quiet", "--stats", stats_path], capsys, caplog)
    assert rc == 0 and err == "" and out == ""
    stats = json.loads(stats_path.read_text())
    for key in (
        "resolution",
        "num_voxels",
        "method",
        "levels",
        "total_items",
        "size_bytes",
        "timings_s",
        "peak_rss_mb",
    ):
        assert key in stats, key
    assert stats["resolution"] == 16
    assert stats["num_voxels"] > 0
    assert stats["method"] == "svdag"
    assert len(stats["levels"]) == 3 and stats["levels"][-1] == 1  # levels 2, 3, 4 (root)
    assert stats["total_items"] == sum(stats["levels"])
    assert set(stats["size_bytes"]) >= {"svo", "svdag32"}
    assert all(isinstance(v, int) and v > 0 for v in stats["size_bytes"].values())
    assert isinstance(stats["timings_s"], dict) and stats["timings_s"]
    assert stats["peak_rss_mb"] > 0


def test_verify_tetrahedron(tmp_path, capsys, caplog):
    """``verify`` on the tetrahedron (both voxelization modes) exits 0 and reports an exact match."""
    obj = write_text(tmp_path / "tet.obj", TETRAHEDRON_OBJ)
    for mode in ("6", "26"):
        rc, out, err = run_main(["verify", obj, "--resolution", 16, "--voxelization", mode], capsys, caplog)
        assert rc == 0 and rendered_lines(err) == []  # only a progress bar that blanks itself
        assert "verify: exact" in out


def test_voxelize_npy_round_trip(tmp_path, capsys, caplog):
    """``voxelize --out v.npy`` then ``build v.npy --resolution 16``: same voxels; .svo output too."""
    obj = write_text(tmp_path / "tet.obj", TETRAHEDRON_OBJ)
    npy, svo = tmp_path / "v.npy", tmp_path / "v.svo"
    s_mesh, s_npy, s_svo = tmp_path / "mesh.json", tmp_path / "npy.json", tmp_path / "svo.json"
    assert run_main(["build", obj, "--resolution", 16, "--quiet", "--stats", s_mesh], capsys, caplog)[0] == 0
    assert run_main(["voxelize", obj, "--resolution", 16, "--quiet", "--out", npy], capsys, caplog)[0] == 0
    voxels = np.load(npy)
    assert voxels.ndim == 2 and voxels.shape[1] == 3 and np.issubdtype(voxels.dtype, np.integer)
    assert voxels.min() >= 0 and voxels.max() < 16
    assert run_main(["build", npy, "--resolution", 16, "--quiet", "--stats", s_npy], capsys, caplog)[0] == 0
    assert run_main(["voxelize", obj, "--resolution", 16, "--quiet", "--out", svo], capsys, caplog)[0] == 0
    assert run_main(["build", svo, "--quiet", "--stats", s_svo], capsys, caplog)[0] == 0
    n = [json.loads(p.read_text())["num_voxels"] for p in (s_mesh, s_npy, s_svo)]
    assert n[0] == n[1] == n[2] == len(voxels) > 0
    assert json.loads(s_npy.read_text())["levels"] == json.loads(s_mesh.read_text())["levels"]


def test_build_tetrahedron_in_subprocess(tmp_path):
    """The installed script builds the tetrahedron: exit 0, nothing on stderr."""
    obj = write_text(tmp_path / "tet.obj", TETRAHEDRON_OBJ)
    proc = run_subprocess(["build", obj, "--resolution", 16, "--quiet"], tmp_path, script=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_build_verifies_only_when_asked(tmp_path, capsys, caplog):
    """``build`` decodes and compares only with ``--verify`` (regression: the flag was shadowed)."""
    obj = write_text(tmp_path / "tet.obj", TETRAHEDRON_OBJ)
    stats_path = tmp_path / "s.json"
    assert run_main(["build", obj, "--resolution", 16, "--quiet", "--stats", stats_path], capsys, caplog)[0] == 0
    stats = json.loads(stats_path.read_text())
    assert "verified" not in stats and "verify" not in stats["timings_s"]
    assert (
        run_main(["build", obj, "--resolution", 16, "--quiet", "--verify", "--stats", stats_path], capsys, caplog)[0]
        == 0
    )
    stats = json.loads(stats_path.read_text())
    assert stats["verified"] is True and "verify" in stats["timings_s"]
