"""Benchmark: the command line as a user meets it, every command a cold process.

Each command runs as a new ``tsvdag`` process (a new interpreter: imports, JAX start-up, file
reads and compilation all count), twice over: with JAX's persistent compilation cache warm (one
earlier run of the same command filled it) and with an empty cache (a new directory each run).
Commands are interleaved round by round, so a noisy machine slows every command alike; the
medians of ``--repeats`` rounds are reported with each process's own peak RSS (``os.wait4``), the
issue's targets and the authors' times (``../shared/data/reference/README.md``) beside them.

    python benchmarks/bench_cli.py                 # -> benchmarks/results/cli.json
    python benchmarks/bench_cli.py --repeats 3 --skip-4096
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import SHARED, write_results

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = SHARED / "reference"
# Wall seconds and peak MiB of the authors' S+A hierarchical search (reference README, `sa`).
AUTHORS = {"build bunny_512 SA": (2.50, 10), "build bunny_2048 SA": (11.09, 55), "build bunny_4096 SA": (34.74, 138)}
# The issue's targets with a warm cache: wall seconds, peak MiB (None: no target).
TARGETS = {
    "query": (2.0, None),
    "build bunny_512 SA": (1.5 * 2.50, None),
    "build bunny_2048 SA": (0.8 * 11.09, 300),
    "build bunny_4096 SA": (None, 4 * 138),
    "render 320x180 4spp": (6.0, None),
}


def tsvdag() -> str:
    """The console script of this interpreter's environment."""
    exe = Path(sys.executable).with_name("tsvdag")
    return str(exe) if exe.exists() else shutil.which("tsvdag") or "tsvdag"


def run(argv: list[str], cache_dir: Path) -> tuple[float, float]:
    """Wall seconds and peak RSS (MiB) of one cold process."""
    env = dict(os.environ, TSVDAG_CACHE_DIR=str(cache_dir))
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({proc.returncode}):\n{err}")
    return wall, usage.ru_maxrss / 1024


def commands(work: Path, skip_4096: bool) -> dict[str, list[str]]:
    exe = tsvdag()
    scene = work / "bunny_1024_sa.tsvdag"
    subprocess.run(
        [exe, "encode", str(REFERENCE / "bunny_1024.svo"), "--method", "SA", "--out", str(scene), "--quiet"],
        check=True,
    )
    cmds = {
        "query": [exe, "query", str(scene), "512", "300", "153"],  # an occupied voxel
        "build bunny_512 SA": [exe, "build", str(REFERENCE / "bunny_512.svo"), "--method", "SA", "--quiet"],
        "build bunny_2048 SA": [exe, "build", str(REFERENCE / "bunny_2048.svo"), "--method", "SA", "--quiet"],
        "render 320x180 4spp": [exe, "render", str(scene), "--width", "320", "--height", "180", "--spp", "4"]
        + ["--out", str(work / "render.png"), "--quiet"],
    }
    if not skip_4096:
        cmds["build bunny_4096 SA"] = [exe, "build", str(REFERENCE / "bunny_4096.svo"), "--method", "SA", "--quiet"]
    return cmds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="rounds (default 5); medians are reported")
    ap.add_argument("--skip-4096", action="store_true", help="leave out the 4096³ build (memory target)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "cli.json"), help="output JSON")
    args = ap.parse_args()
    if not (REFERENCE / "bunny_2048.svo").exists():
        raise SystemExit(f"needs the shared reference files in {REFERENCE}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        cmds = commands(work, args.skip_4096)
        warm_dir = work / "warm-cache"
        for argv in cmds.values():  # fill the warm cache once
            run(argv, warm_dir)
        runs: dict[tuple[str, str], list[tuple[float, float]]] = {(n, c): [] for n in cmds for c in ("warm", "empty")}
        for r in range(args.repeats):
            for name, argv in cmds.items():
                runs[name, "warm"].append(run(argv, warm_dir))
                empty = work / f"empty-{r}-{len(runs[name, 'empty'])}-{name.replace(' ', '_')}"
                runs[name, "empty"].append(run(argv, empty))
                shutil.rmtree(empty, ignore_errors=True)
            print(f"round {r + 1}/{args.repeats} done", flush=True)
    results = []
    for (name, cache), values in runs.items():
        walls, rss = [v[0] for v in values], [v[1] for v in values]
        target_s, target_mb = TARGETS.get(name, (None, None))
        if cache == "empty" and target_s is not None:
            target_s *= 2  # the issue allows twice the warm target with an empty cache
        authors = AUTHORS.get(name)
        row = {
            "command": name,
            "cache": cache,
            "wall_s": statistics.median(walls),
            "wall_runs_s": walls,
            "peak_rss_mb": max(rss),
            "target_wall_s": target_s,
            "target_peak_rss_mb": target_mb,
            "authors_wall_s": authors[0] if authors else None,
            "authors_peak_rss_mb": authors[1] if authors else None,
            "argv": cmds[name][1:],
        }
        row["meets_targets"] = (target_s is None or row["wall_s"] <= target_s) and (
            target_mb is None or row["peak_rss_mb"] <= target_mb
        )
        results.append(row)
    print(f"{'command':<22} {'cache':<6} {'wall s':>7} {'target':>7} {'authors':>8} {'peak MiB':>9} {'target':>7}")
    for r in results:
        fmt = lambda v, spec: "–" if v is None else format(v, spec)  # noqa: E731
        print(
            f"{r['command']:<22} {r['cache']:<6} {r['wall_s']:>7.2f} {fmt(r['target_wall_s'], '>7.2f')} "
            f"{fmt(r['authors_wall_s'], '>8.2f')} {r['peak_rss_mb']:>9.0f} {fmt(r['target_peak_rss_mb'], '>7.0f')}"
            + ("" if r["meets_targets"] else "   MISSES TARGET")
        )
    write_results(args.out, "cli", results, repeats=args.repeats, load_average=os.getloadavg())


if __name__ == "__main__":
    main()
