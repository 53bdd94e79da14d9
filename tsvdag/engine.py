"""The Dask engine of the long stages: the tiled build's tiles (:mod:`tsvdag.pipeline`) and the
translation search's tasks (:mod:`tsvdag.translation_search`).

Schedulers: ``local`` (the default: this process's threads, one per core, through dask's
threaded scheduler; the same as ``threads``), ``processes`` (a ``dask.distributed.LocalCluster``,
one single-threaded worker process per core, memory limits from the machine, a dashboard on
127.0.0.1), ``synchronous`` (one thread, for debugging) or the address of a running scheduler
(``tcp://HOST:PORT``, started with ``dask scheduler`` / ``dask worker``).

Why threads by default: the long tasks' kernels release the GIL (numpy, and the compiled kernels
of :mod:`tsvdag.kernels` and :mod:`search.window_hash`), so threads use every core, and a task's
inputs and results stay where they are instead of being pickled between processes; measured on
bunny 8192³ (2 cores, 2026-12-22): tiles 6.4 s and 794 MiB in all on threads against 15.6 s and
885 MiB on a LocalCluster of two processes, which also takes 1.5 s to start.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable

from tsvdag.errors import TsvdagInputError

SCHEDULERS = ("local", "threads", "processes", "synchronous")
ADDRESSES = ("tcp://", "tls://", "inproc://", "ucx://")  # a running Dask scheduler's


def check_scheduler(scheduler: str) -> str:
    """``scheduler`` if it names one (module docstring), else one clear error."""
    if scheduler in SCHEDULERS or str(scheduler).startswith(ADDRESSES):
        return scheduler
    raise TsvdagInputError(
        f"unknown scheduler {scheduler!r}: use local, threads, processes, synchronous or a tcp://HOST:PORT address"
    )


def _worker_peak() -> tuple[int, float]:
    import resource

    return os.getpid(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Engine:
    """Runs tasks on the chosen Dask scheduler (module docstring); ``pids`` are the local
    processes whose memory counts (this one and a LocalCluster's workers); ``tasks``: how many
    the job has (one runs here, without a cluster)."""

    def __init__(self, scheduler: str, workers: int | None, tasks: int):
        self.scheduler = check_scheduler(scheduler)
        self.client = None
        self.cluster = None
        self.dashboard = None
        self.workers = workers or (os.cpu_count() or 1)
        self.pids = [os.getpid()]
        if scheduler == "local":
            scheduler = "threads"
        if tasks <= 1 or scheduler in ("synchronous", "threads"):
            self.kind = "synchronous" if tasks <= 1 else scheduler
            return
        from distributed import Client, LocalCluster  # dask.distributed starts in ~1 s; one-tile jobs skip it

        if scheduler == "processes":
            memory = machine_memory() / self.workers
            self.cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                memory_limit=int(memory * 0.9),
                dashboard_address="127.0.0.1:0",  # loopback only: nothing listens beyond this machine
                silence_logs=50,
            )
            self.client = Client(self.cluster)
            # the workers and their nanny processes (the scheduler runs in this process)
            self.pids += [pid for _, pid in sorted(self.client.run(os.getpid).items())]
            self.pids += sorted(set(self.client.run(os.getppid).values()) - {os.getpid()})
        else:  # an address (check_scheduler)
            try:
                self.client = Client(scheduler, timeout=30)
            except (OSError, TypeError, ValueError) as e:  # Dask says "TypeError" for a missing TLS setting
                hint = " (a tls:// scheduler needs Dask's TLS settings: README, cluster)" if "TLS" in str(e) else ""
                raise TsvdagInputError(f"cannot connect to the Dask scheduler {scheduler}: {e}{hint}") from None
        self.kind = scheduler
        self.dashboard = self.client.dashboard_link

    def map(self, fn: Callable, calls: list[tuple], on_done: Callable) -> list:
        """fn(*args) for each args of ``calls``; ``on_done(result)`` as each finishes."""
        if not calls:
            return []
        if self.kind == "synchronous" and self.client is None and len(calls) == 1:
            out = [fn(*calls[0])]
            on_done(out[0])
            return out
        if self.client is None:
            import dask
            from dask.callbacks import Callback

            class Progress(Callback):
                def _posttask(self, key, result, dsk, state, worker_id):
                    on_done(result)

            tasks = [dask.delayed(fn, pure=False)(*args) for args in calls]
            with Progress():
                return list(dask.compute(*tasks, scheduler=self.kind, num_workers=self.workers))
        from distributed import as_completed

        futures = [self.client.submit(fn, *args, pure=False) for args in calls]
        for fut in as_completed(futures):
            on_done(fut.result())
        return [f.result() for f in futures]

    def worker_peaks(self) -> list[float]:
        if self.client is None:
            return []
        return [mb for _, mb in sorted(self.client.run(_worker_peak).values())]

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def machine_memory() -> float:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


class MemorySampler:
    """Peak of the summed resident memory of local processes, sampled every 0.2 s."""

    def __init__(self, pids: list[int]):
        self.pids, self.peak = pids, 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(0.2):
            total = 0
            for pid in self.pids:
                try:
                    with open(f"/proc/{pid}/statm") as f:
                        total += int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
                except (OSError, ValueError, IndexError):
                    continue
            self.peak = max(self.peak, total / 2**20)

    def stop(self) -> float:
        self._stop.set()
        self._thread.join()
        return self.peak
