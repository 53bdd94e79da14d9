"""Writing benchmark results: one JSON file with the machine, Python version and every run."""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path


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
