"""Lossless check of S+A+T (translations up to level 4) on every shared mesh at 256³ and 512³:
voxelize (6-separating), build, decode through the translated pointers, compare exactly.
Writes JSON (counts per level beside S+A, times, peak RSS).

    python benchmarks/verify_translations.py
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _results import shared_meshes, write_results

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    import tsvdag
    from tsvdag.stats import peak_rss_mb
    from tsvdag.translation_dag import build_translation_dag

    ap = argparse.ArgumentParser()
    ap.add_argument("--resolutions", type=int, nargs="*", default=[256, 512])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "verify_translations.json"))
    args = ap.parse_args()
    results = []
    for mesh in shared_meshes():
        for res in args.resolutions:
            bricks = tsvdag.load_input(str(mesh), res).bricks
            svdag = tsvdag.build_svdag(bricks)
            t0 = time.perf_counter()
            dag = build_translation_dag(svdag, 4)
            build_s = time.perf_counter() - t0
            ok = tsvdag.decode(dag).equals(bricks)
            sa = tsvdag.build_dag(svdag, "SA").level_counts()
            results.append(
                {
                    "mesh": mesh.name,
                    "resolution": res,
                    "num_voxels": bricks.num_voxels,
                    "levels": dag.level_counts(),
                    "sa_levels": sa,
                    "build_s": build_s,
                    "verified": ok,
                }
            )
            print(
                f"{mesh.name} {res}³: {sum(dag.level_counts()):,} items (S+A {sum(sa):,}), {build_s:.1f}s, exact {ok}",
                flush=True,
            )
    write_results(args.out, "verify_translations", results, peak_rss_mb=peak_rss_mb())


if __name__ == "__main__":
    main()
