"""Benchmark: S+A+T (translations up to level 4, §4.2) as a user runs it, one cold ``tsvdag build``
per configuration (beside the authors' tools, measured in one run: bench_vs_authors.py).

Up to 2048³ the input is the authors' ``.svo`` file (their node order: the counts must equal
reference.json); above, the mesh through the tiled pipeline (``--work-dir``: an interrupted run
resumes, translation levels included). Per configuration: wall and CPU seconds, peak memory of
all the job's processes (the tile workers sampled together, then this one process: the
translation levels run on its threads), counts, sizes, and each translation level's report
(items, query tasks and their seconds, waves, driver seconds) from which ``--cluster`` computes
how larger grids would run on N workers (benchmarks/README.md). Writes JSON.

    python benchmarks/bench_translations.py --configs dragon:2048 bunny:2048
    python benchmarks/bench_translations.py --configs bunny:8192 dragon:8192 --work-root /data/work
    python benchmarks/bench_translations.py --cluster benchmarks/results/translations_8192.json
"""

from __future__ import annotations

import argparse
import json
import resource
import shlex
import subprocess
import sys
import time
from pathlib import Path

from _results import SHARED, write_results

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = SHARED / "reference"
MESHES = {"bunny": "stanford_bunny_zipper.ply", "dragon": "stanford_dragon_vrip.ply",
          "armadillo": "stanford_armadillo_86k.obj"}  # fmt: skip


def run_one(scene: str, res: int, work_root: Path, verify: bool, extra: list[str]) -> dict:
    svo = REFERENCE / f"{scene}_{res}.svo"
    stats = work_root / f"{scene}_{res}_stats.json"
    cmd = [sys.executable, "-m", "tsvdag_cli", "build", "--method", "SA+T", "--quiet", "--stats", str(stats), *extra]
    if svo.exists():
        cmd += [str(svo)]
    else:
        mesh = SHARED / "meshes" / MESHES[scene]  # the work dir named as the table scripts name it: they reuse it
        cmd += [str(mesh), "--resolution", str(res), "--work-dir", str(work_root / f"{mesh.stem}_{res}")]
    if verify:
        cmd.append("--verify")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    got = json.loads(stats.read_text())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"input": "svo" if svo.exists() else "mesh", "wall_s": wall, "cpu_s": cpu, "command": cmd[2:], **got}


def cluster_table(results: list[dict], workers=(1, 2, 8, 32, 128)) -> str:
    """How the translation levels of larger grids would run on N workers, from measured numbers:
    per level the seconds per item of the query tasks (parallel) and of the driver and index
    (serial here) at the largest run, times the items of that level at 16384³ and 65536³ (the
    measured SVDAG/S+A counts of benchmarks/results/scale.json, bunny)."""
    scale = json.loads((ROOT / "benchmarks" / "results" / "scale.json").read_text())["results"]
    counts = {}
    for r in scale:
        if r["resolution"] in (16384, 65536) and r["method"] in ("svdag", "SA"):
            counts.setdefault(r["resolution"], {})[r["method"]] = r["levels"]
    base = max((r for r in results if r.get("translation_levels")), key=lambda r: r["resolution"])
    per_level = {}
    for lv in base["translation_levels"]:
        n = lv["items"]
        per_level[lv["level"]] = (lv["query_task_s"] / n, (lv["index_s"] + lv["driver_s"]) / n)
    lines = [
        f"From {base['scene']} {base['resolution']}³ (measured on {base['translation_levels'][0]['workers']} threads): "
        "seconds per item of the query tasks / of the index and driver, per level: "
        + ", ".join(f"L{k} {p * 1e3:.3f} / {s * 1e3:.3f} ms" for k, (p, s) in sorted(per_level.items())),
        "",
        "| grid | items L4 / L3 / L2 (source) | " + " | ".join(f"{w} workers" for w in workers) + " |",
        "|---|---|" + "---|" * len(workers),
    ]
    for res in sorted(counts):
        src = "svdag" if "svdag" in counts[res] else "SA"
        levels = counts[res][src]
        items = {lv: levels[lv - 2] for lv in per_level}
        est = []
        for w in workers:
            seconds = sum(items[lv] * (p / w + s) for lv, (p, s) in per_level.items())
            est.append(f"{seconds / 60:.0f} min")
        shown = " / ".join(f"{items[lv]:,}" for lv in sorted(items, reverse=True))
        lines.append(f"| {res}³ | {shown} ({src} counts) | " + " | ".join(est) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configs", nargs="*", default=["dragon:2048", "bunny:2048"], help="scene:resolution ...")
    ap.add_argument("--work-root", default=str(ROOT / ".bench_work" / "translations"))
    ap.add_argument("--verify", action="store_true", help="decode and compare (default: up to 2048³)")
    ap.add_argument("--out", help="JSON (default benchmarks/results/translations_RES.json)")
    ap.add_argument("--cluster", help="print the cluster table of a results JSON and exit")
    ap.add_argument("--build-args", default="", help='more tsvdag build options, e.g. "--memory-limit 4GiB"')
    args = ap.parse_args()
    if args.cluster:
        print(cluster_table(json.loads(Path(args.cluster).read_text())["results"]))
        return
    reference = json.loads((REFERENCE / "reference.json").read_text())
    work_root = Path(args.work_root)
    work_root.mkdir(parents=True, exist_ok=True)
    results = []
    for item in args.configs:
        scene, res = item.split(":")[0], int(item.split(":")[1])
        run = run_one(scene, res, work_root, args.verify or res <= 2048, shlex.split(args.build_args))
        want = reference.get(scene, {}).get(str(res), {}).get("levels", {}).get("SA+T4")
        entry = {"scene": scene, "resolution": res, "method": "SA+T4", **run, "reference_levels": want,
                 "counts_equal_reference": None if want is None else run["levels"] == want}  # fmt: skip
        results.append(entry)
        print(
            f"{scene} {res}³ SA+T4: {entry['wall_s']:.1f}s (cpu {entry['cpu_s']:.1f}s)"
            f"  peak {entry['peak_rss_mb']:.0f} MiB"
            f"  counts {'=' if entry['counts_equal_reference'] else '?'} reference  verified {entry.get('verified')}",
            flush=True,
        )
        out = args.out or str(ROOT / "benchmarks" / "results" / f"translations_{res}.json")
        write_results(out, "translations", [r for r in results if r["resolution"] == res])


if __name__ == "__main__":
    main()
