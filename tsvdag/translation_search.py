"""The translation search of one level at scale (§4.2): on Dask, in a memory budget, resumable.

:mod:`search.parent_search` defines the search (an index of the level's items, queries in waves)
and why its result does not depend on how it is run; this module runs it:

- **Where**: ``scheduler`` ``local`` or ``threads`` runs the tasks on this process's threads
  (the kernels release the GIL, so the level's arrays are shared, not copied); ``synchronous``
  on one thread; ``tcp://HOST:PORT`` on a running Dask cluster, whose workers memory-map the
  level's arrays from ``work_dir`` (:class:`tsvdag.shared_arrays.DirStore`).
- **Memory**: the index of a level holds 12 bytes per item and transform; when the level's
  arrays would not fit in ``memory_limit``, the items that receive parents are cut into *shards*
  of consecutive ranks, each with its own index, and the queries run once per shard.
- **Resumable**: with ``work_dir``, the state of a level is saved after a wave at most every
  ``CHECKPOINT_S`` seconds and its result when it ends (``translate/L{level}/``, named by a
  fingerprint of the level's items and group); the same job resumes from them.
- **Progress**: a bar per level, in voxels of the queried items (a query's cost follows its
  voxel count), so its rate and remaining time are honest from the first waves on.
"""

from __future__ import annotations

import hashlib
import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from search import parent_search as ps
from search.distinct_rows import sorted_distinct
from tsvdag import kernels
from tsvdag.dag import level_bar
from tsvdag.engine import ADDRESSES, Engine, machine_memory
from tsvdag.errors import TsvdagInputError
from tsvdag.shared_arrays import DirStore

CHECKPOINT_S = 30.0


@dataclass
class SearchOptions:
    """How the translation levels run (module docstring). ``memory_limit``: bytes (default: half
    of the machine's memory, or of a cluster worker's limit); ``chunk``: ranks per query task
    (default by level)."""

    scheduler: str = "local"
    workers: int | None = None
    work_dir: str | Path | None = None
    memory_limit: int | None = None
    chunk: int | None = None
    progress: bool = False
    report: list = field(default_factory=list)  # one dict per level searched: counts, seconds


class Runner:
    """The task runner of the translation levels: ``run(fn, calls)`` in call order."""

    def __init__(self, options: SearchOptions):
        scheduler = "threads" if options.scheduler in ("local", "processes") else options.scheduler
        self.remote = scheduler.startswith(ADDRESSES)
        if self.remote and options.work_dir is None:
            raise TsvdagInputError(
                f"scheduler {scheduler}: the translation search on a cluster needs --work-dir "
                "on a file system the workers see"
            )
        self.engine = Engine(scheduler, options.workers, 2)
        self.workers = self.engine.workers
        self.memory_limit = machine_memory() / 2
        if self.remote:  # the workers' own limit: each maps a level's index and items
            info = self.engine.client.scheduler_info()["workers"].values()
            self.workers = max(1, sum(w.get("nthreads", 1) for w in info))
            limits = [w["memory_limit"] for w in info if w.get("memory_limit")]
            self.memory_limit = min(limits) / 2 if limits else self.memory_limit

    def run(self, fn, calls: list[tuple]) -> list:
        if self.engine.kind == "synchronous":
            return ps.serial(fn, calls)
        return self.engine.map(fn, calls, lambda _: None)

    def store(self, folder: Path | None):
        return DirStore(folder) if self.remote else ps.MemoryStore()

    def close(self) -> None:
        self.engine.close()


def _fingerprint(items: np.ndarray, level: int, cube_ids: np.ndarray) -> str:
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray([level, items.shape[0]], np.int64).tobytes())
    h.update(np.sort(np.asarray(cube_ids, np.int64)).tobytes())
    h.update(np.ascontiguousarray(items).tobytes())
    return h.hexdigest()


def _save_npz(path: Path, **arrays) -> None:
    tmp = path.parent / f".{path.stem}-{uuid.uuid4().hex}.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, path)


def _load_npz(path: Path, fingerprint: str) -> dict | None:
    if not path.exists():
        return None
    with np.load(path) as f:
        if str(f["fingerprint"]) != fingerprint:
            return None
        return {k: f[k] for k in f.files}


def shards(n: int, level: int, per: int, budget: float) -> list[tuple[int, int]]:
    """Rank ranges of the items that receive parents, one index each: the index of a shard
    (12 bytes per row, about 28 while it is sorted) and the items (8^(L-2) words each) fit in
    ``budget`` bytes. One shard unless the level is that large."""
    items = n * 8 ** (level - 2) * 8
    room = max(budget - items, budget / 4)
    rows = max(1, int(room / 28 / per))
    count = max(1, -(-n // rows))
    return [(n * k // count, n * (k + 1) // count) for k in range(count)]


def level_parents(items: np.ndarray, level: int, cube_ids: np.ndarray, options: SearchOptions, runner: Runner):
    """Parents (:class:`search.parent_search.Parents`) of the packed items uint64 (n, 8^(L-2))
    of one level, in their original order, under the cube transforms ``cube_ids``."""
    t_start = time.perf_counter()
    n = items.shape[0]
    if n == 0:
        return ps.Parents.empty()
    order = ps.rank_order(items)
    ranked = items[order]
    fingerprint = _fingerprint(ranked, level, cube_ids)
    folder = Path(options.work_dir) / "translate" / f"L{level}" if options.work_dir is not None else None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        done = _load_npz(folder / "result.npz", fingerprint)
        if done is not None:
            state = ps.SearchState(done["best"], np.zeros(n, bool), n)
            options.report.append({"level": level, "items": n, "reused": True})
            return ps.parents_from_state(state, order, level)
    params = ps.params_for(level, n, cube_ids, kernels.kernel)
    per = int(params.allowed_w.sum())
    budget = options.memory_limit or runner.memory_limit
    cuts = shards(n, level, per, budget)
    state = ps.SearchState.start(n, level)
    shard = 0
    saved = _load_npz(folder / "state.npz", fingerprint) if folder is not None else None
    if saved is not None and int(saved["shards"]) == len(cuts):
        state = ps.SearchState(saved["best"], saved["open"], int(saved["next_rank"]))
        shard = int(saved["shard"])
    store = runner.store(folder / "shared" if folder is not None else None)
    search = ps.ParentSearch(store, params, runner.run, runner.workers, options.chunk)
    search.prepare(ranked)
    nvox = np.asarray(store.get("nvox"), np.int64)
    weight = np.concatenate([[0], np.cumsum(nvox)])
    total = int(sum(weight[hi] for _, hi in cuts))
    last_save = time.perf_counter()
    with level_bar(options.progress, total, f"translate L{level}", unit="vox") as bar:
        bar.update(int(sum(weight[hi] for _, hi in cuts[:shard]) + weight[state.next_rank]))
        for k in range(shard, len(cuts)):
            lo, hi = cuts[k]
            search.limit(lo, hi)
            search.build_index(state)
            before = state.next_rank
            for _ in search.waves(state):
                bar.update(int(weight[state.next_rank] - weight[before]))
                before = state.next_rank
                bar.set_postfix_str(f"{int((~state.open_).sum()):,} of {n:,} matched", refresh=False)
                if folder is not None and time.perf_counter() - last_save > CHECKPOINT_S:
                    _save_npz(folder / "state.npz", fingerprint=fingerprint, best=state.best, open=state.open_,
                              next_rank=state.next_rank, shard=k, shards=len(cuts))  # fmt: skip
                    last_save = time.perf_counter()
            if k + 1 < len(cuts):  # the next shard's items are queried from rank 0 again
                state.next_rank = 0
    search.close()
    if folder is not None:
        _save_npz(folder / "result.npz", fingerprint=fingerprint, best=state.best)
        (folder / "state.npz").unlink(missing_ok=True)
    parents = ps.parents_from_state(state, order, level)
    kept = int(sorted_distinct(parents.index).size)
    seconds = time.perf_counter() - t_start
    options.report.append(
        {"level": level, "items": n, "kept": kept, "seconds": seconds, "shards": len(cuts), "transforms": per,
         "chunk": search.chunk, "workers": runner.workers, **search.cost}
    )  # fmt: skip
    return parents
