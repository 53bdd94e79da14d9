"""Benchmark: primary rays per second of the traversal kernel (render.traverse, paper §5.3) on
the bunny at 2048³, 1920x1080, for SVDAG32, SSVDAG, and the paper's encoding of S+A and S+A+T
(base and tables+Huffman). One pinhole camera outside the grid looks at the centre (fov 40°);
every format must return the same hits. The structures are built and encoded once (into a
temporary directory); each device count then runs in its own process (JAX fixes the CPU device
count at start-up). Compile time (first call) is reported apart; run times are the median of
--repeats rounds after it, every format once per round (interleaved). The machine's 1-minute
load average is recorded with every format: other processes on the 2 cores slow the 2-device
runs most.

    python benchmarks/bench_traverse.py --repeats 5 --devices 1 2
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _results import write_results

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "data" / "reference"
FORMATS = [
    ("svdag", "svdag32"),
    ("ssvdag", "ssvdag"),
    ("SA", "base"),
    ("SA", "tables+huffman"),
    ("SA+T", "base"),
    ("SA+T", "tables+huffman"),
]
VIEW = (0.75, 0.55, 1.0)  # from +x, +y, +z, slightly above (y is up)


def camera_rays(resolution: int, width: int, height: int, fov: float = 40.0, distance: float = 1.6):
    """Pinhole rays, row-major from the top-left pixel: origin, direction float32 (W·H, 3), eye.
    The eye is ``distance`` grid sizes from the centre along VIEW (outside the grid)."""
    centre = np.full(3, resolution / 2)
    view = np.asarray(VIEW) / np.linalg.norm(VIEW)
    eye = centre + distance * resolution * view
    forward = -view
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan = np.tan(np.radians(fov) / 2)
    j, i = np.meshgrid(np.arange(width), np.arange(height))
    u = ((2 * (j + 0.5) / width - 1) * tan * width / height).reshape(-1, 1)
    v = ((1 - 2 * (i + 0.5) / height) * tan).reshape(-1, 1)
    d = forward + u * right + v * up
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.broadcast_to(eye, d.shape).astype(np.float32), d.astype(np.float32), eye


def _file(directory: str, method: str, config: str) -> Path:
    return Path(directory) / f"{method.replace('+', '')}_{config.replace('+', '_')}.tsvdag"


def build_files(scene: str, res: int, formats: list, directory: str) -> None:
    """Build and encode every format once, as .tsvdag files in ``directory``."""
    import tsvdag
    from tsvdag.encoding import encode
    from tsvdag.fileformat import write_tsvdag

    dag = tsvdag.read_svo(REFERENCE / f"{scene}_{res}.svo")
    built = {"svdag": dag}
    for method, config in formats:
        if method not in built:
            t0 = time.perf_counter()
            built[method] = tsvdag.build_dag(dag, method)
            print(f"built {method} in {time.perf_counter() - t0:.1f}s", flush=True)
        write_tsvdag(_file(directory, method, config), encode(built[method], config), method=method, group_order=48)


def measure(args) -> dict:
    """One process, ``args.devices`` CPU devices: every format on the same frame."""
    from render.traverse import configure_cpu

    configure_cpu(args.devices)  # before any JAX computation
    import jax

    from render.traverse import LANES, devices_for_trace, prepare, trace
    from tsvdag.fileformat import read_tsvdag

    scene, res = args.scene.split(":")
    res = int(res)
    origin, direction, eye = camera_rays(res, args.width, args.height)
    n = origin.shape[0]
    # compile and check every format first, then time them in interleaved rounds, so that slow
    # drift of the machine's load spreads over all formats alike
    scenes, first, hits = [], [], []
    for method, config in args.formats:
        enc = read_tsvdag(_file(args.files, method, config))[0]
        scenes.append((enc, prepare(enc)))
        t0 = time.perf_counter()
        hits.append(trace(scenes[-1][1], origin, direction)[1])
        first.append(time.perf_counter() - t0)
    runs = [[] for _ in scenes]
    for _ in range(args.repeats):
        for k, (_, sc) in enumerate(scenes):
            t0 = time.perf_counter()
            trace(sc, origin, direction)
            runs[k].append(time.perf_counter() - t0)
    results = []
    for (method, config), (enc, _), voxel, first_s, times in zip(args.formats, scenes, hits, first, runs, strict=True):
        frame_s = statistics.median(times)
        results.append(
            {
                "scene": scene,
                "resolution": res,
                "method": method,
                "encoding": config,
                "size_bytes": enc.size_bytes,
                "devices": devices_for_trace(),
                "rays": n,
                "hit_fraction": float((voxel[:, 0] >= 0).mean()),
                "first_call_s": first_s,
                "compile_s": first_s - frame_s,
                "frame_s": frame_s,
                "best_frame_s": min(times),
                "runs_s": times,
                "rays_per_s": n / frame_s,
                "same_hits_as_svdag32": bool(np.array_equal(voxel, hits[0])),
                "load_average_1min": os.getloadavg()[0],
            }
        )
    return {
        "results": results,
        "camera": {"eye": eye.tolist(), "target": [res / 2] * 3, "up": [0, 1, 0], "fov": 40.0},
        "lanes": LANES,
        "device_kind": jax.devices()[0].device_kind,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="bunny:2048")
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--devices", type=int, nargs="+", default=[1, 2], help="CPU device counts to run")
    ap.add_argument("--formats", nargs="+", default=[f"{m}:{c}" for m, c in FORMATS], help="METHOD:ENCODING")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--files", help=argparse.SUPPRESS)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "traverse.json"))
    args = ap.parse_args()
    args.formats = [tuple(f.split(":")) for f in args.formats]
    if args.child:
        args.devices = args.devices[0]
        print("RESULT " + json.dumps(measure(args)))
        return
    results, info = [], {}
    files = tempfile.TemporaryDirectory()
    scene, res = args.scene.split(":")
    build_files(scene, int(res), args.formats, files.name)
    for devices in args.devices:
        cmd = [sys.executable, __file__, "--child", "--devices", str(devices), "--scene", args.scene]
        cmd += ["--width", str(args.width), "--height", str(args.height), "--repeats", str(args.repeats)]
        cmd += ["--files", files.name, "--formats", *(f"{m}:{c}" for m, c in args.formats)]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        info = json.loads(next(line for line in out.splitlines() if line.startswith("RESULT "))[7:])
        base = next(r for r in info["results"] if r["encoding"] == "svdag32")["frame_s"]
        for r in info["results"]:
            r["frame_time_vs_svdag32"] = r["frame_s"] / base
            results.append(r)
            print(
                f"{devices} dev  {r['method']:6s} {r['encoding']:15s} {r['size_bytes']:>10,} B  "
                f"{r['rays_per_s'] / 1e6:.2f} M rays/s  frame {r['frame_s'] * 1e3:.0f} ms (best "
                f"{r['best_frame_s'] * 1e3:.0f})  {r['frame_time_vs_svdag32']:.2f}x svdag32  compile "
                f"{r['compile_s']:.1f}s  load {r['load_average_1min']:.1f}"
                f"{'' if r['same_hits_as_svdag32'] else '  HITS DIFFER'}",
                flush=True,
            )
    write_results(
        args.out,
        "traverse",
        results,
        width=args.width,
        height=args.height,
        camera=info.get("camera"),
        lanes=info.get("lanes"),
        device_kind=info.get("device_kind"),
        cpus=os.cpu_count(),
    )


if __name__ == "__main__":
    main()
