"""The translation search at scale (§4.2): the same parents and the same DAG whatever the chunking,
the number of workers, the order tasks run in, the shards of a memory budget, an interruption, or
a real Dask cluster."""

import json
import random
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import REFERENCE, need
from test_window_hash import _random_items

from search import parent_search as ps
from tsvdag import read_svo
from tsvdag import translation_search as tsearch
from tsvdag.encoding import encode
from tsvdag.translation_dag import build_translation_dag
from tsvdag.translation_search import SearchOptions


def _shuffled(seed: int):
    """A runner that runs a step's tasks in a random order (results still in call order)."""
    rng = random.Random(seed)

    def run(fn, calls):
        order = list(range(len(calls)))
        rng.shuffle(order)
        out = [None] * len(calls)
        for k in order:
            out[k] = fn(*calls[k])
        return out

    return run


@pytest.mark.parametrize("r,seed", [(4, 3), (8, 4)])
def test_parents_do_not_depend_on_chunks_workers_or_order(r, seed):
    grids = _random_items(np.random.default_rng(seed), r, 10, 40, 0.3 if r == 4 else 0.05)
    want = ps.find_parents(grids)
    assert np.unique(want.index).size < len(grids)  # matches exist: the check can fail
    for chunk, workers, order in [(1, 1, 0), (3, 2, 1), (7, 5, 2), (64, 3, 3)]:
        got = ps.find_parents(grids, chunk=chunk, workers=workers, run=_shuffled(order))
        assert np.array_equal(got.key, want.key), (chunk, workers)
        assert np.array_equal(got.index, want.index)


def _dag_arrays(dag) -> list[np.ndarray]:
    return [dag.leaves, *dag.child_item, *dag.child_transform, *dag.translation]


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(_dag_arrays(a), _dag_arrays(b), strict=True))


@pytest.fixture(scope="module")
def dragon():
    svdag = read_svo(need(REFERENCE / "dragon_256.svo"))
    return svdag, build_translation_dag(svdag, 4, options=SearchOptions(scheduler="synchronous"))


def test_schedulers_chunks_and_shards_give_the_same_dag(dragon, reference):
    svdag, want = dragon
    assert want.level_counts() == reference["dragon"]["256"]["levels"]["SA+T4"]
    for opts in [
        SearchOptions(scheduler="threads", workers=2),
        SearchOptions(scheduler="local", chunk=17),
        SearchOptions(scheduler="synchronous", memory_limit=200_000),  # several shards per level
    ]:
        got = build_translation_dag(svdag, 4, options=opts)
        assert _same(got, want), opts
        if opts.memory_limit:
            assert all(r["shards"] > 1 for r in opts.report if r["items"] > 500)
    assert encode(got, "tables+huffman").size_bytes == encode(want, "tables+huffman").size_bytes


def test_an_interrupted_level_resumes_to_the_same_dag(dragon, tmp_path, monkeypatch):
    svdag, want = dragon
    monkeypatch.setattr(tsearch, "CHECKPOINT_S", 0.0)  # a checkpoint after every wave
    calls = {"n": 0}
    real = ps.query_task

    def dies_after_a_while(*args):
        calls["n"] += 1
        if calls["n"] == 12:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(ps, "query_task", dies_after_a_while)
    opts = SearchOptions(scheduler="synchronous", work_dir=tmp_path, chunk=64)
    with pytest.raises(KeyboardInterrupt):
        build_translation_dag(svdag, 4, options=opts)
    assert list(tmp_path.glob("translate/L*/state.npz"))  # it stopped inside a level
    monkeypatch.setattr(ps, "query_task", real)
    again = SearchOptions(scheduler="synchronous", work_dir=tmp_path, chunk=64)
    assert _same(build_translation_dag(svdag, 4, options=again), want)
    assert not list(tmp_path.glob("translate/L*/state.npz"))
    reused = SearchOptions(scheduler="synchronous", work_dir=tmp_path)
    assert _same(build_translation_dag(svdag, 4, options=reused), want)
    assert all(r.get("reused") for r in reused.report)


@pytest.fixture
def cluster(tmp_path):
    """A real Dask scheduler and two single-threaded worker processes on 127.0.0.1."""
    dask = shutil.which("dask", path=str(sys.executable).rsplit("/", 1)[0]) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    info = tmp_path / "scheduler.json"
    common = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(info),
                               "--no-dashboard"], **common)]  # fmt: skip
    try:
        deadline = time.time() + 60
        while not info.exists() and time.time() < deadline:
            time.sleep(0.2)
        procs.append(subprocess.Popen([dask, "worker", "--scheduler-file", str(info), "--nworkers", "2", "--nthreads",
                                       "1", "--no-dashboard", "--host", "127.0.0.1"], **common))  # fmt: skip
        address = json.loads(info.read_text())["address"]
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def test_a_real_dask_cluster_gives_the_same_dag(dragon, cluster, tmp_path):
    svdag, want = dragon
    opts = SearchOptions(scheduler=cluster, work_dir=tmp_path / "work")
    assert _same(build_translation_dag(svdag, 4, options=opts), want)
    assert list((tmp_path / "work" / "translate").glob("L*/result.npz"))


def test_a_cluster_needs_a_work_dir(dragon):
    from tsvdag.errors import TsvdagInputError

    with pytest.raises(TsvdagInputError, match="needs --work-dir"):
        build_translation_dag(dragon[0], 4, options=SearchOptions(scheduler="tcp://127.0.0.1:1"))


def test_shards_cover_the_ranks_once():
    for n, budget in [(10, 1e9), (1000, 5e4), (12345, 1e6)]:
        cuts = tsearch.shards(n, 3, 48, budget)
        assert cuts[0][0] == 0 and cuts[-1][1] == n
        assert all(a[1] == b[0] for a, b in zip(cuts, cuts[1:], strict=False))
    assert len(tsearch.shards(1000, 3, 48, 1e9)) == 1 and len(tsearch.shards(1000, 3, 48, 5e4)) > 1
