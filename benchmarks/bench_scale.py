"""Benchmark: the paper's resolutions through the tiled build (tsvdag/pipeline.py), as a user
meets it: each configuration is one cold ``tsvdag build MESH --resolution R --method M
--work-dir DIR`` process (the default scheduler: one thread per core), its wall time, the
stage times and the peak resident memory of all its processes together (workers included,
from its stats JSON), beside the counts and the authors' counts where reference.json has them
(their times beside ours, in one run: bench_vs_authors.py).

Runs resume: each configuration keeps its work dir under ``--work-root`` (tiles, merged SVDAG),
so an interrupted benchmark run again continues where it stopped; a configuration whose stats
are already in the output JSON is not run again unless ``--again``. ``--rounds`` > 1 repeats
from an empty work dir (medians). Rows are marked ``measured``; nothing is extrapolated here.

    python benchmarks/bench_scale.py                                  # 8192³: svdag S A SA all
    python benchmarks/bench_scale.py --resolutions 16384 --methods svdag S A SA
    python benchmarks/bench_scale.py --resolutions 65536 --methods svdag ssvdag-original S A SA
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _results import SHARED, write_results

ROOT = Path(__file__).resolve().parents[1]
MESH = SHARED / "meshes" / "stanford_bunny_zipper.ply"
REFERENCE = SHARED / "reference" / "reference.json"
# The paper's Table 2 row of the bunny at 65536³ (nodes + leaves), for comparison only: its mesh
# and voxelizer may differ a little from ours.
PAPER_64K = {"svo": 1267.2e6, "svdag": 75.0e6, "ssvdag-original": 58.0e6, "S": 55.5e6, "A": 59.0e6, "SA": 45.0e6}


def run_config(resolution: int, method: str, work: Path, out: Path) -> dict:
    cmd = [
        str(Path(sys.executable).with_name("tsvdag")),
        "build",
        str(MESH),
        "--resolution",
        str(resolution),
        "--method",
        method,
        "--work-dir",
        str(work),
        "--stats",
        str(out),
        "--quiet",
    ]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - t0
    stats = json.loads(out.read_text())
    return {
        "resolution": resolution,
        "method": method,
        "wall_s": wall,
        "timings_s": stats["timings_s"],
        "peak_rss_mb": stats["peak_rss_mb"],
        "process_peak_rss_mb": stats.get("process_peak_rss_mb"),
        "tiles_total": stats["tiles_total"],
        "tiles_reused": stats["tiles_reused"],
        "tile_resolution": stats["tile_resolution"],
        "levels": stats["levels"],
        "total_items": stats["total_items"],
        "svo_total_items": stats["svo_total_items"],
        "svdag_total_items": sum(stats["svdag_levels"]),
        "size_bytes": stats["size_bytes"],
        "num_voxels": stats["num_voxels"],
        "measured": True,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolutions", type=int, nargs="+", default=[8192])
    ap.add_argument("--methods", nargs="+", default=["svdag", "S", "A", "SA", "all"])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--work-root", default=str(ROOT.parent / "bench_work"), help="work dirs (kept: runs resume)")
    ap.add_argument("--again", action="store_true", help="rerun configurations already in --out")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "scale.json"))
    args = ap.parse_args()
    out = Path(args.out)
    previous = json.loads(out.read_text())["results"] if out.exists() else []
    done = {(r["resolution"], r["method"]): r for r in previous}
    reference = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
    results = list(previous)
    for resolution in args.resolutions:
        for method in args.methods:
            if (resolution, method) in done and not args.again:
                continue
            runs = []
            for r in range(args.rounds):
                work = Path(args.work_root) / f"bunny_{resolution}_{method}"
                if r > 0 or args.again:  # cold: an interrupted first run (no --again) resumes instead
                    shutil.rmtree(work, ignore_errors=True)
                runs.append(
                    run_config(resolution, method, work, Path(args.work_root) / f"stats_{resolution}_{method}.json")
                )
            row = dict(runs[-1])
            row["wall_runs_s"] = [x["wall_s"] for x in runs]
            row["wall_s"] = statistics.median(row["wall_runs_s"])
            ref = reference.get("bunny", {}).get(str(resolution), {})
            if method in ref.get("levels", {}):
                row["reference_levels_equal"] = ref["levels"][method] == row["levels"]
            ref_bytes = ref.get("size_bytes", {}).get(method, {}).get("tdag16_base")
            if ref_bytes is not None:
                row["reference_tdag16_base"] = ref_bytes
            if resolution == 65536 and method in PAPER_64K:
                row["paper_total_items"] = PAPER_64K[method]
            results = [x for x in results if (x["resolution"], x["method"]) != (resolution, method)] + [row]
            write_results(out, "scale", results, mesh=MESH.name)
            print(
                f"{resolution}³ {method}: {row['wall_s']:.0f} s, peak {row['peak_rss_mb']:.0f} MiB (all processes), "
                f"{row['total_items']:,} items, tiles {row['tiles_total']} ({row['tiles_reused']} reused)"
            )


if __name__ == "__main__":
    main()
