"""Writing benchmark results: one JSON file with the machine, Python version and every run; and
the shared inputs the benchmarks read."""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"


def shared_meshes() -> list[Path]:
    """Every mesh file (.ply, .obj) of ../shared/data/meshes, sorted by name."""
    return sorted(p for p in (SHARED / "meshes").iterdir() if p.suffix in (".ply", ".obj"))


def write_results(out: str | Path, benchmark: str, results: list, **extra) -> None:
    payload = {
        "benchmark": benchmark,
        "machine": platform.platform(),
        "python": sys.version.split()[0],
        **extra,
        "results": results,
    }
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps(payload, indent=2) + "\n")
    print(f"wrote {out}")
