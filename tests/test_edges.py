"""The library's edges (issue 28): bad input at a public boundary is one clear error naming the
parameter, and the command line checks every file it will write before it starts the work."""

import re

import numpy as np
import pytest

from tsvdag import Bricks, TsvdagInputError
from tsvdag.dag import build_svdag
from tsvdag.engine import Engine
from tsvdag.scenes import make_scene
from tsvdag.tile_dag import check_tile_size
from tsvdag.voxelize import voxelize_mesh
from tsvdag_cli.main import main


def one_line_error(match: str):
    return pytest.raises(TsvdagInputError, match=match)


def test_build_svdag_takes_bricks_only():
    voxels = np.zeros((4, 3), np.int64)
    with one_line_error("bricks must be a tsvdag.Bricks .* got ndarray"):
        build_svdag(voxels)


def test_bricks_check_their_arrays():
    good = Bricks.from_voxels(np.array([[1, 2, 3]]), 16)
    with one_line_error("keys must be a uint64 array"):
        Bricks(16, good.keys.astype(np.int64), good.masks)
    with one_line_error("masks must be a uint64 array"):
        Bricks(16, good.keys, list(good.masks))
    with one_line_error("1 keys but 2 masks"):
        Bricks(16, good.keys, np.repeat(good.masks, 2))
    with one_line_error("resolution must be a power of two"):
        Bricks(12, good.keys, good.masks)


def test_meshes_need_integer_faces_in_range():
    vertices, faces = make_scene("primitives")
    with one_line_error("face indices must be integers, got dtype float64"):
        voxelize_mesh(vertices, faces.astype(float), 32)
    bad = faces.copy()
    bad[0, 0] = vertices.shape[0]
    with one_line_error("face index out of range"):
        voxelize_mesh(vertices, bad, 32)


def test_messages_name_what_is_wrong():
    with one_line_error("tile resolution must be a power of two, got 100"):
        check_tile_size(1024, 100)
    with one_line_error("unknown scheduler 'foo'"):
        Engine("foo", None, 1)  # refused even where one tile would never start a cluster


def test_the_command_line_refuses_before_working(tmp_path, capsys):
    """Each of these fails in well under a second, before any voxelization: the work a wrong
    path would otherwise throw away is the whole build."""
    job = ["build", "scene:gyroid", "--resolution", "64", "--quiet"]
    cases = {
        ("--out", str(tmp_path / "missing" / "x.svo")): "--out's folder .* does not exist",
        ("--stats", str(tmp_path)): "--stats is a folder, not a file",
        ("--work-dir", __file__): "--work-dir is a file, not a folder",
        ("--tile-resolution", "100"): "tile resolution must be a power of two, got 100",
        ("--group-elements", "0;1", "--method", "SA"): "--group-elements defines its own group: drop --method SA",
    }
    for extra, message in cases.items():
        assert main(job + list(extra)) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and re.search(message, err), err
    with pytest.raises(SystemExit):  # argparse: usage and one error line
        main(job + ["--scheduler", "foo"])
    assert "unknown scheduler 'foo'" in capsys.readouterr().err


def test_an_out_file_that_cannot_hold_the_method_is_refused_before_the_build(tmp_path, capsys, monkeypatch):
    import tsvdag_cli.main as cli

    def build(*args):
        raise AssertionError("the build started")

    monkeypatch.setattr(cli, "_load_and_build", build)
    for extra in (["--method", "SA"], ["--group-elements", "0;1"]):
        assert (
            main(["build", "scene:gyroid", "--resolution", "64", "--quiet", "--out", str(tmp_path / "x.svo"), *extra])
            == 2
        )
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--out writes .svo files, which hold plain SVDAGs" in err, err
    assert not (tmp_path / "x.svo").exists()


def test_a_scheduler_that_refuses_us_is_one_error_line(monkeypatch):
    """Dask raises TypeError for a tls:// scheduler without the client's TLS settings (and
    OSError for one that does not answer): one line naming the address, with the way out."""
    import distributed

    def refuse(address, timeout):
        raise TypeError("TLS expects a `ssl_context` argument of type ssl.SSLContext")

    monkeypatch.setattr(distributed, "Client", refuse)
    with one_line_error("cannot connect to the Dask scheduler tls://10.0.0.1:8786: TLS expects"):
        Engine("tls://10.0.0.1:8786", None, 2)  # (a one-task job would run here, without it)
