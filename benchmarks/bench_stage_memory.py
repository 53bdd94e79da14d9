"""Benchmark: time and peak memory of the method and encoding stages alone, on the merged SVDAG
that a tiled build left in its work dir (``svdag/``), so that the stages that decide the memory
of a 65536³ job can be measured and profiled without voxelizing again.

Each stage's peak is this process's high-water mark (VmHWM, reset before the stage through
/proc/self/clear_refs on Linux). ``--where`` also samples the resident memory every 20 ms and
prints the Python stack at the highest sample of each stage: the line that holds the peak.

    tsvdag build MESH --resolution 16384 --method svdag --work-dir W    # once: tiles and svdag/
    python benchmarks/bench_stage_memory.py W --methods SA --where
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
import traceback
from pathlib import Path

from _results import write_results

from tsvdag.methods import build_dag
from tsvdag.pipeline import stored_svdag
from tsvdag.stats import encoded_sizes

ROOT = Path(__file__).resolve().parents[1]


def _status_kb(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return 0


class Stage:
    """The peak resident memory (MiB) and seconds of the code inside ``with``; ``where``: also
    the stack at the highest sampled resident size."""

    def __init__(self, where: bool):
        self.where = where

    def __enter__(self):
        Path("/proc/self/clear_refs").write_text("5")  # reset VmHWM to the current RSS
        self.t0 = time.perf_counter()
        self.stack, self._best, self._stop = "", 0, threading.Event()
        if self.where:
            main = threading.main_thread().ident
            self._thread = threading.Thread(target=self._sample, args=(main,), daemon=True)
            self._thread.start()
        return self

    def _sample(self, main: int) -> None:
        while not self._stop.wait(0.02):
            rss = _status_kb("VmRSS")
            if rss > self._best:
                self._best = rss
                frame = sys._current_frames().get(main)
                self.stack = "".join(traceback.format_stack(frame)[-6:]) if frame else ""

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.t0
        self.peak_mb = _status_kb("VmHWM") / 1024
        if self.where:
            self._stop.set()
            self._thread.join()
        return False


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("work_dir", type=Path, help="work dir of a finished tiled build (holds svdag/)")
    ap.add_argument("--methods", nargs="+", default=["SA"])
    ap.add_argument("--no-encode", action="store_true", help="the method stage only")
    ap.add_argument("--where", action="store_true", help="print the stack at each stage's peak")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "stage_memory.json"))
    args = ap.parse_args()
    svdag = stored_svdag(args.work_dir, json.loads((args.work_dir / "job.json").read_text())["resolution"])
    if svdag is None:
        raise SystemExit(f"{args.work_dir}: no merged SVDAG (svdag/) in it; run a tiled build there first")
    held = _status_kb("VmRSS") / 1024
    print(f"SVDAG {svdag.resolution}³: {sum(svdag.level_counts()):,} items, {held:.0f} MiB resident")
    results = []
    for method in args.methods:
        row = {"resolution": svdag.resolution, "method": method, "svdag_resident_mb": held}
        with Stage(args.where) as build:
            structure = build_dag(svdag, method)
        row |= {"build_s": build.seconds, "build_peak_mb": build.peak_mb, "levels": structure.level_counts()}
        print(f"{method} build: {build.seconds:.1f} s, peak {build.peak_mb:.0f} MiB\n{build.stack}")
        if method == args.methods[-1]:
            svdag = None  # as `tsvdag build` does: the encodings need the structure alone
        if not args.no_encode:
            with Stage(args.where) as enc:
                sizes = encoded_sizes(structure)
            row |= {"encode_s": enc.seconds, "encode_peak_mb": enc.peak_mb, "size_bytes": sizes}
            print(f"{method} encode: {enc.seconds:.1f} s, peak {enc.peak_mb:.0f} MiB, {sizes}\n{enc.stack}")
        del structure
        results.append(row)
    write_results(args.out, "stage_memory", results, work_dir=str(args.work_dir))


if __name__ == "__main__":
    main()
