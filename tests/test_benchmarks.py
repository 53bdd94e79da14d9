"""The render benchmark runs end to end on a bundled scene and a tiny image (a smoke test: the
numbers themselves come from the full runs in benchmarks/results)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_bench_render_smoke(tmp_path):
    out = tmp_path / "render.json"
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_render.py"), "--scene", "scene:gyroid:32"]
    cmd += ["--width", "32", "--height", "24", "--bounces", "2", "--repeats", "1", "--methods", "svdag", "SA"]
    cmd += ["--encodings", "svdag32", "tables+huffman", "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)
    data = json.loads(out.read_text())
    assert data["devices"] >= 1 and len(data["load_average"]) == len(data["load_average_before"]) == 3
    assert "others_cpu_s" in data and "steal_s" in data
    rows = {(r["method"], r["encoding"]): r for r in data["results"]}
    assert rows.keys() == {("svdag", "svdag32"), ("SA", "tables+huffman")}
    for r in rows.values():
        assert r["frame_time_s"] > 0 and r["primary_rays_per_s"] > 0 and 0 < r["hit_fraction"] < 1
        assert r["devices"] == data["devices"] and len(r["frame_runs_s"]) == len(r["primary_runs_s"]) == 1
    assert rows[("SA", "tables+huffman")]["frame_time_vs_svdag32"] > 0
