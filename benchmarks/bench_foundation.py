"""Benchmark: mesh -> voxels -> SVDAG on the shared meshes (issue: the installable foundation).

Each run is a fresh subprocess so that its peak RSS is its own. Prints a table and writes JSON
with every run and the medians (beside the authors' tools, in one run: bench_vs_authors.py).

    python benchmarks/bench_foundation.py --scene bunny --resolutions 2048 4096 --repeats 3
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
MESHES = ROOT.parent / "shared" / "data" / "meshes"
FILES = {
    "bunny": "stanford_bunny_zipper.ply",
    "dragon": "stanford_dragon_vrip.ply",
    "armadillo": "stanford_armadillo_86k.obj",
    "tower": "artist_dragon_tower_holes.obj",
}


def one_run(scene: str, resolution: int) -> dict:
    from tsvdag import build_svdag, load_mesh, voxelize_mesh
    from tsvdag.stats import peak_rss_mb

    t0 = time.perf_counter()
    v, f = load_mesh(MESHES / FILES[scene])
    t1 = time.perf_counter()
    bricks = voxelize_mesh(v, f, resolution)
    t2 = time.perf_counter()
    dag = build_svdag(bricks)
    t3 = time.perf_counter()
    return {
        "load_s": t1 - t0,
        "voxelize_s": t2 - t1,
        "svdag_s": t3 - t2,
        "num_voxels": bricks.num_voxels,
        "levels": dag.level_counts(),
        "peak_rss_mb": peak_rss_mb(),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="bunny", choices=sorted(FILES))
    ap.add_argument("--resolutions", type=int, nargs="+", default=[2048, 4096])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "foundation.json"))
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one_run(args.scene, args.resolutions[0])))
        return
    results = []
    for res in args.resolutions:
        runs = []
        for _ in range(args.repeats):
            out = subprocess.run(
                [sys.executable, __file__, "--one", "--scene", args.scene, "--resolutions", str(res)],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            runs.append(json.loads(out.strip().splitlines()[-1]))
        med = {k: statistics.median(r[k] for r in runs) for k in ("load_s", "voxelize_s", "svdag_s", "peak_rss_mb")}
        entry = {
            "scene": args.scene,
            "resolution": res,
            "runs": runs,
            "median": med,
            "num_voxels": runs[0]["num_voxels"],
            "levels": runs[0]["levels"],
        }
        results.append(entry)
        print(
            f"{args.scene} {res}³: voxelize {med['voxelize_s']:.2f}s  svdag {med['svdag_s']:.2f}s  "
            f"peak {med['peak_rss_mb']:.0f} MiB  voxels {entry['num_voxels']:,}",
            flush=True,
        )
    write_results(args.out, "foundation", results, repeats=args.repeats)


if __name__ == "__main__":
    main()
