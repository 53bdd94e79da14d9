"""Benchmark: transform-aware DAG construction from the authors' .svo files (issue: groups and
vectorised search). S+A at 2048³/4096³ and all 8! at 1024³ (beside the authors' tools, measured in
one run: bench_vs_authors.py).

Each configuration runs in a fresh process: the first build includes JAX compilation, the
following ones reuse it; compile time is reported as first minus the warm median. Writes JSON.

    python benchmarks/bench_transforms.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _results import write_results

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "data" / "reference"
CONFIGS = [
    ("bunny", 2048, "SA"),
    ("bunny", 4096, "SA"),
    ("dragon", 2048, "SA"),
    ("bunny", 1024, "all"),
    ("dragon", 1024, "all"),
]


def one(scene: str, res: int, method: str, repeats: int) -> dict:
    import tsvdag
    from tsvdag.stats import peak_rss_mb

    dag = tsvdag.read_svo(REFERENCE / f"{scene}_{res}.svo")
    times, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        built = tsvdag.build_dag(dag, method)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    t0 = time.perf_counter()
    ok = tsvdag.decode(built).equals(tsvdag.expand(dag))
    verify_s = time.perf_counter() - t0
    return {
        "times_s": times,
        "cpu_s": cpu,  # all threads
        "levels": built.level_counts(),
        "verified": ok,
        "verify_s": verify_s,
        "peak_rss_mb": peak_rss_mb(),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="subset like bunny:2048:SA")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "transforms.json"))
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        scene, res, method = args.one
        print(json.dumps(one(scene, int(res), method, args.repeats)))
        return
    configs = [c for c in CONFIGS if not args.only or f"{c[0]}:{c[1]}:{c[2]}" in args.only]
    results = []
    for scene, res, method in configs:
        repeats = args.repeats if method != "all" else 1
        out = subprocess.run(
            [sys.executable, __file__, "--repeats", str(repeats + (method != "all")), "--one", scene, str(res), method],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        run = json.loads(out.strip().splitlines()[-1])
        first, rest = run["times_s"][0], run["times_s"][1:] or run["times_s"]
        warm = statistics.median(rest)
        entry = {
            "scene": scene,
            "resolution": res,
            "method": method,
            **run,
            "first_s": first,
            "warm_median_s": warm,
            "compile_s": max(0.0, first - warm),
        }
        results.append(entry)
        print(
            f"{scene} {res}³ {method}: warm {warm:.2f}s  compile {entry['compile_s']:.2f}s  "
            f"peak {run['peak_rss_mb']:.0f} MiB  verified {run['verified']}",
            flush=True,
        )
    write_results(args.out, "transforms", results)


if __name__ == "__main__":
    main()
