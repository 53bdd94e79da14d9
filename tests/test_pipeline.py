"""The tiled build (tsvdag/pipeline.py): the same counts and bytes as the in-core build for every
method and tile size, on every scheduler (a real ``dask scheduler`` + ``dask worker`` cluster
included), resumable after ``kill -9``, and a work dir of another job refused."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import MESH_FILES, MESHES, REFERENCE, need

from tsvdag import TsvdagInputError, build_svdag, make_scene, read_svo, voxelize_mesh
from tsvdag.pipeline import build_svdag_tiled
from tsvdag_cli.main import main

SCENE = "scene:gyroid"


def _same(a, b) -> bool:
    return np.array_equal(a.leaves, b.leaves) and all(
        np.array_equal(x, y) for x, y in zip(a.nodes, b.nodes, strict=True)
    )


def _stats(tmp_path: Path, name: str, *argv: str) -> dict:
    out = tmp_path / f"{name}.json"
    assert main(["build", *argv, "--quiet", "--stats", str(out)]) == 0
    return json.loads(out.read_text())


@pytest.mark.parametrize("res,size", [(64, 8), (128, 32), (128, 64)])
def test_tiled_svdag_is_the_in_core_svdag(res, size):
    bricks, times = voxelize_mesh(*make_scene("gyroid"), res, times=True)
    tb = build_svdag_tiled(SCENE, res, 6, size, scheduler="synchronous")
    assert _same(tb.svdag, build_svdag(bricks, times=times))
    assert tb.num_voxels == bricks.num_voxels and tb.tiles_total > 1 and tb.bricks is None
    assert tb.svo_levels == [int(c) for c in _svo(bricks)]


@pytest.mark.parametrize("scene,res,sizes", [("bunny", 256, (32, 128, 256)), ("dragon", 512, (64, 256))])
def test_tiled_mesh_build_is_the_authors_svdag(scene, res, sizes):
    """Numbered by the voxelizer's first touch, the SVDAG of a mesh is the authors' .svo, array
    for array, whatever the tiles."""
    ref = read_svo(need(REFERENCE / f"{scene}_{res}.svo"))
    for size in sizes:
        tb = build_svdag_tiled(str(need(MESHES / MESH_FILES[scene])), res, 6, size, scheduler="synchronous")
        assert _same(tb.svdag, ref), size


def _svo(bricks):
    from tsvdag.stats import svo_level_counts

    return svo_level_counts(bricks)


@pytest.mark.parametrize("method", ["svdag", "ssvdag", "S", "A", "SA", "all", "SA+T"])
def test_every_method_counts_and_bytes_equal_in_core(tmp_path, method):
    args = [SCENE, "--resolution", "64", "--method", method, "--translation-level", "3"]
    whole = _stats(tmp_path, "whole", *args)
    tiled = _stats(tmp_path, "tiled", *args, "--tile-resolution", "16", "--scheduler", "synchronous")
    assert whole["tiles_total"] == 1 and tiled["tiles_total"] > 1
    for key in ("levels", "svdag_levels", "svo_levels", "num_voxels", "size_bytes"):
        assert tiled[key] == whole[key], key


def test_conservative_voxelization_and_threads(tmp_path):
    args = [SCENE, "--resolution", "128", "--voxelization", "26", "--method", "SA"]
    whole = _stats(tmp_path, "whole", *args)
    tiled = _stats(tmp_path, "tiled", *args, "--tile-resolution", "32", "--scheduler", "threads", "--workers", "2")
    assert tiled["levels"] == whole["levels"] and tiled["size_bytes"] == whole["size_bytes"]


def test_local_is_threads_and_processes_is_a_loopback_local_cluster(tmp_path):
    """The default scheduler runs tiles on this process's threads (no cluster, nothing listens);
    ``processes`` starts a LocalCluster whose dashboard listens on 127.0.0.1 only; same result."""
    from tsvdag.engine import Engine

    threaded = Engine("local", 2, 4)
    assert threaded.kind == "threads" and threaded.client is None and threaded.dashboard is None
    args = [SCENE, "--resolution", "64", "--tile-resolution", "16", "--method", "SA"]
    local = _stats(tmp_path, "local", *args)
    cluster = Engine("processes", 2, 4)
    try:
        assert cluster.dashboard.startswith("http://127.0.0.1:")
        import psutil  # distributed's own dependency

        listening = [c.laddr.ip for c in psutil.Process().net_connections("tcp") if c.status == psutil.CONN_LISTEN]
        assert listening and set(listening) == {"127.0.0.1"}  # the scheduler and its dashboard run here
    finally:
        cluster.close()
    procs = _stats(tmp_path, "procs", *args, "--scheduler", "processes", "--workers", "2")
    assert procs["levels"] == local["levels"] and procs["size_bytes"] == local["size_bytes"]


def test_resume_reuses_finished_tiles(tmp_path):
    wd = tmp_path / "work"
    args = [
        SCENE,
        "--resolution",
        "128",
        "--tile-resolution",
        "32",
        "--work-dir",
        str(wd),
        "--scheduler",
        "synchronous",
    ]
    first = _stats(tmp_path, "first", *args)
    assert first["tiles_reused"] == 0
    tiles = sorted((wd / "tiles").iterdir())
    for t in tiles[::2]:  # as if the run had died before these
        for f in t.iterdir():
            f.unlink()
        t.rmdir()
    (wd / "svdag" / "summary.json").unlink()
    again = _stats(tmp_path, "again", *args)
    assert again["tiles_reused"] == len(tiles) - len(tiles[::2]) and again["levels"] == first["levels"]
    assert again["size_bytes"] == first["size_bytes"]
    done = _stats(tmp_path, "done", *args)  # every tile finished, empty ones included: none built again
    assert done["tiles_reused"] == done["tiles_total"] and done["levels"] == first["levels"]


def test_a_work_dir_of_another_job_is_refused(tmp_path, capsys):
    wd = str(tmp_path / "work")
    base = [SCENE, "--tile-resolution", "16", "--work-dir", wd, "--scheduler", "synchronous", "--quiet"]
    assert main(["build", *base, "--resolution", "64"]) == 0
    capsys.readouterr()
    assert main(["build", *base, "--resolution", "64", "--method", "SA"]) == 0  # another method: same tiles
    capsys.readouterr()
    for extra in (
        ["--resolution", "32"],
        ["--resolution", "64", "--voxelization", "26"],
    ):
        assert main(["build", *base, *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "holds another job" in err[0], err
    with pytest.raises(TsvdagInputError, match="another job"):
        build_svdag_tiled("scene:primitives", 64, 6, 16, wd, "synchronous")


def _cli(*argv: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tsvdag_cli", *argv], **kw)


@pytest.mark.slow
def test_kill_9_mid_run_then_resume(tmp_path):
    wd = tmp_path / "work"
    out = tmp_path / "s.json"
    args = ["build", SCENE, "--resolution", "512", "--tile-resolution", "32", "--scheduler", "synchronous", "--quiet"]
    run = _cli(*args, "--work-dir", str(wd), "--stats", str(out))
    deadline = time.time() + 120
    while time.time() < deadline and _tiles_written(wd) < 5 and run.poll() is None:
        time.sleep(0.05)
    assert run.poll() is None, "the run ended before it could be killed"
    os.kill(run.pid, signal.SIGKILL)
    run.wait()
    assert not out.exists()
    assert _cli(*args, "--work-dir", str(wd), "--stats", str(out)).wait() == 0
    resumed = json.loads(out.read_text())
    assert resumed["tiles_reused"] >= 5
    ref = _stats(tmp_path, "ref", SCENE, "--resolution", "512", "--tile-resolution", "512")
    assert resumed["levels"] == ref["levels"] and resumed["size_bytes"] == ref["size_bytes"]


def _tiles_written(wd: Path) -> int:
    return len(list((wd / "tiles").glob("0*"))) if (wd / "tiles").exists() else 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_real_cluster_gives_the_same_counts(tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = ["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"]
    worker = ["dask", "worker", address, "--nthreads", "1", "--no-dashboard"]
    bin_dir = Path(sys.executable).parent  # the environment's `dask` command
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}")
    procs = [subprocess.Popen(scheduler, env=env, stderr=subprocess.DEVNULL)]
    try:
        procs += [subprocess.Popen(worker, env=env, stderr=subprocess.DEVNULL) for _ in range(2)]
        args = [SCENE, "--resolution", "128", "--method", "SA", "--tile-resolution", "32"]
        ref = _stats(tmp_path, "local", *args, "--scheduler", "synchronous")
        on_cluster = _stats(tmp_path, "cluster", *args, "--scheduler", address, "--work-dir", str(tmp_path / "w"))
        assert on_cluster["levels"] == ref["levels"] and on_cluster["size_bytes"] == ref["size_bytes"]
        assert on_cluster["tiles_total"] == ref["tiles_total"] > 1
        assert len(on_cluster["process_peak_rss_mb"]) == 3  # this process and the two workers
    finally:
        for p in procs[::-1]:
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_tile_with_triangles_near_but_no_voxels_is_kept_as_finished(tmp_path):
    """A long diagonal sliver touches the bounding boxes of tiles it never enters: those tiles
    are stored as finished (their summary alone), so a rerun builds nothing again."""
    mesh = tmp_path / "sliver.obj"
    mesh.write_text("v 0 0 0\nv 1 1 0.02\nv 1 1 0.04\nf 1 2 3\n")
    wd = tmp_path / "work"
    first = build_svdag_tiled(str(mesh), 64, tile_resolution=16, work_dir=wd, scheduler="synchronous")
    summaries = [json.loads((f / "summary.json").read_text()) for f in (wd / "tiles").iterdir()]
    assert len(summaries) == first.tiles_total and any(s["bricks"] == 0 for s in summaries)
    again = build_svdag_tiled(str(mesh), 64, tile_resolution=16, work_dir=wd, scheduler="synchronous")
    assert again.tiles_reused == again.tiles_total == first.tiles_total
    assert again.svdag.level_counts() == first.svdag.level_counts() and again.num_voxels == first.num_voxels > 0
