"""The paper-table scripts run end to end on a bundled scene and write all their outputs."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "script,columns",
    [
        ("table1.py", ["S+A", "all 8!"]),
        ("table2.py", ["SSVDAG", "S+A", "S+A+T"]),
        ("table3.py", ["tables+huffman"]),
        ("table4.py", ["SVDAG32", "S+A (ours)"]),
    ],
)
def test_table_script_writes_markdown_csv_json(tmp_path, script, columns):
    cmd = [
        sys.executable,
        str(ROOT / "papers_figures" / script),
        "gyroid",
        "--resolution",
        "32",
        "--out",
        str(tmp_path),
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)
    name = script.removesuffix(".py")
    md = (tmp_path / f"{name}.md").read_text()
    assert all(c in md for c in columns)
    data = json.loads((tmp_path / f"{name}.json").read_text())
    assert data["config"]["resolution"] == 32 and data["rows"][0][0] == "gyroid"
    assert (tmp_path / f"{name}.csv").read_text().count("\n") >= 2


TINY = ["--resolution", "32", "--width", "32", "--height", "24"]  # a bundled scene, a tiny image


def _run(script: str, *argv: str) -> None:
    cmd = [sys.executable, str(ROOT / "papers_figures" / script), *argv]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)


def test_fig10_writes_frame_times_and_plot(tmp_path):
    _run("fig10.py", "gyroid", *TINY, "--repeats", "1", "--formats", "SVDAG32", "S+A t+h", "--out", str(tmp_path))
    data = json.loads((tmp_path / "fig10.json").read_text())
    assert data["config"]["width"] == 32 and data["config"]["formats"] == ["SVDAG32", "S+A t+h"]
    formats = data["raw"]["gyroid_32"]["formats"]
    assert formats.keys() == {"SVDAG32", "S+A t+h"}
    assert all(f["frame_time_s"] > 0 and 0 < f["hit_fraction"] < 1 for f in formats.values())
    assert (tmp_path / "fig10.png").stat().st_size > 0 and "S+A t+h" in (tmp_path / "fig10.md").read_text()


def test_render_meshes_writes_png_and_json(tmp_path):
    from matplotlib.image import imread

    _run("render_meshes.py", "gyroid", *TINY, "--spp", "2", "--bounces", "2", "--out", str(tmp_path))
    image = imread(tmp_path / "render_gyroid.png")
    assert image.shape == (24, 32, 3) and 0 < image.mean() < 1  # the model on a white page
    data = json.loads((tmp_path / "render_meshes.json").read_text())
    assert data["config"]["spp"] == 2 and data["raw"]["gyroid"]["resolution"] == 32
