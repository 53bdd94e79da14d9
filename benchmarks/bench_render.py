"""Benchmark: path-traced frame time and primary rays/s per format (paper §6.4, Fig. 10; DESIGN §7).

The paper's measurement on the bunny at 2048³ (the authors' .svo): 1920x1080, 1 spp, up to 4
diffuse bounces, constant environment, no next-event estimation, one camera for all formats
(the oblique default view framing the occupied voxels). Per format: compile time (apart) and one
warm-up frame; then ``--repeats`` rounds, each timing every format's primary pass through the
pixel centres (same executable, no bounce) and one path-traced frame in turn, so that a slow
spell of a shared machine slows every format alike; medians are reported, the primary pass as
rays per second. All formats must give the same primary hits (checked).

Frames are spread over every CPU core (``configure_cpu``: one JAX device per core, set before
JAX starts); the device count, the machine's load average (before the run and at its end, where
this run's own threads count in it) and the CPU seconds that other processes and the hypervisor
took while the rounds ran (``others_cpu_s``, ``steal_s``: they slow every frame) are recorded.

    python benchmarks/bench_render.py                                   # bunny 2048³, 1080p
    python benchmarks/bench_render.py --scene bunny:512 --width 480 --height 270 --out /tmp/r.json
    python benchmarks/bench_render.py --scene scene:gyroid:32 --width 32 --height 24 --methods svdag SA \
        --encodings svdag32 tables+huffman --repeats 1 --out /tmp/r.json     # a smoke run
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import jax
import numpy as np
from _results import write_results

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "data" / "reference"
PLAN = {
    "svdag": ["svdag32"],
    "ssvdag": ["ssvdag"],
    "S": ["base", "tables+huffman"],
    "A": ["base", "tables+huffman"],
    "SA": ["base", "tables", "tables+huffman"],
    "SA+T": ["base", "tables+huffman"],
}


def _cpu_seconds() -> tuple[float, float, float] | None:
    """(CPU seconds all processes have used since boot, CPU seconds of this one, seconds the
    hypervisor stole from this machine's CPUs), or None off Linux."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except OSError:
        return None
    tick = os.sysconf("SC_CLK_TCK")
    busy = sum(fields[k] for k in (0, 1, 2, 5, 6))  # user nice system irq softirq
    own = os.times()
    return busy / tick, own.user + own.system, fields[7] / tick


def _others_cpu_s(before) -> tuple[float | None, float | None]:
    """(CPU seconds that other processes used since ``before`` (``_cpu_seconds()``), seconds
    stolen by the hypervisor since then): both 0 on a quiet machine."""
    after = _cpu_seconds()
    if before is None or after is None:
        return None, None
    others = max(0.0, (after[0] - before[0]) - (after[1] - before[1]))
    return round(others, 2), round(after[2] - before[2], 2)


def _seconds(fn, *args) -> float:
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    return time.perf_counter() - t0


def _load(scene: str):
    """(name, SVDAG) of NAME:RES (../shared/data/reference/NAME_RES.svo) or scene:NAME:RES (a
    bundled scene voxelized at RES), or None when the file is absent."""
    import tsvdag

    source, res = scene.rsplit(":", 1)
    if source.startswith("scene:"):
        return source.removeprefix("scene:"), tsvdag.build_svdag(tsvdag.load_input(source, int(res)).bricks)
    path = REFERENCE / f"{source}_{res}.svo"
    if not path.exists():
        print(f"skip: {path} not found")
        return None
    return source, tsvdag.read_svo(path)


def main() -> None:
    from render.traverse import configure_cpu

    configure_cpu()  # one device per core, before any JAX computation
    import tsvdag
    from render.camera import default_camera
    from render.pathtrace import FrameRenderer, sample_key, shading
    from render.traverse import intersect, prepare
    from tsvdag.encoding import encode

    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--scene",
        default="bunny:2048",
        help="NAME:RES of ../shared/data/reference/NAME_RES.svo, or scene:NAME:RES (bundled, voxelized)",
    )
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--bounces", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=list(PLAN), choices=list(PLAN))
    ap.add_argument("--encodings", nargs="+", help="run only these encodings of each method (default: all)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "render.json"))
    args = ap.parse_args()
    load_before = os.getloadavg()
    loaded = _load(args.scene)
    if loaded is None:
        return
    name, dag = loaded
    res = dag.resolution
    voxels = tsvdag.expand(dag).to_voxels()
    bounds = (voxels.min(axis=0), voxels.max(axis=0) + 1)
    camera = default_camera(dag.resolution, bounds=bounds, aspect=args.width / args.height)
    device = jax.devices()[0]
    n_rays = args.width * args.height
    runs, reference = [], None  # every format compiled and checked first, then timed in rounds
    for method in args.methods:
        t0 = time.perf_counter()
        built = dag if method == "svdag" else tsvdag.build_dag(dag, method)
        build_s = time.perf_counter() - t0
        for config in PLAN[method]:
            if args.encodings and config not in args.encodings:
                continue
            enc = encode(built, config)
            sh = shading(resolution=dag.resolution)
            fr = FrameRenderer(intersect, prepare(enc), args.width, args.height, args.bounces, shading=sh)
            compile_s = fr.compile(camera)
            voxel = np.asarray(fr.primary(camera).voxel)
            reference = voxel if reference is None else reference
            assert np.array_equal(voxel, reference), f"{method}/{config}: primary hits differ"
            fr.sample(camera, sample_key(0, 0)).block_until_ready()  # warm-up, dropped
            entry = {
                "scene": name,
                "resolution": dag.resolution,
                "method": method,
                "encoding": config,
                "size_bytes": enc.size_bytes,
                "width": args.width,
                "height": args.height,
                "spp": 1,
                "bounces": args.bounces,
                "build_s": build_s,
                "compile_s": compile_s,
                "hit_fraction": float(np.mean(voxel[..., 0] >= 0)),
                "devices": len(jax.devices()),
            }
            runs.append((entry, fr, [], []))
            print(
                f"{name} {res}³ {method:6s} {config:15s} {enc.size_bytes:>11,} B  compile {compile_s:.1f} s", flush=True
            )
    # Rounds: each format's primary pass and frame in turn, so that a slower spell of the shared
    # machine hits every format alike instead of the last ones.
    cpu = _cpu_seconds()
    for i in range(args.repeats):
        for _, fr, primary, frames in runs:
            primary.append(_seconds(fr.primary, camera))
            frames.append(_seconds(fr.sample, camera, sample_key(1, i)))
    others_cpu_s, steal_s = _others_cpu_s(cpu)  # what other processes (and the hypervisor) took meanwhile
    results = []
    for entry, _, primary, frames in runs:
        entry.update(
            frame_time_s=statistics.median(frames),
            frame_runs_s=frames,
            primary_time_s=statistics.median(primary),
            primary_runs_s=primary,
            primary_rays_per_s=n_rays / statistics.median(primary),
        )
        base = next((r["frame_time_s"] for r, *_ in runs if r["encoding"] == "svdag32"), None)
        entry["frame_time_vs_svdag32"] = None if base is None else entry["frame_time_s"] / base
        results.append(entry)
        ratio = "" if base is None else f" ({entry['frame_time_vs_svdag32']:.2f}x svdag32)"
        print(
            f"{name} {res}³ {entry['method']:6s} {entry['encoding']:15s} frame {entry['frame_time_s']:.3f} s{ratio}  "
            f"primary {entry['primary_rays_per_s'] / 1e6:.2f} M rays/s",
            flush=True,
        )
    print(f"{len(jax.devices())} devices; while timing: others' CPU {others_cpu_s} s, steal {steal_s} s")
    write_results(
        args.out,
        "render",
        results,
        device=f"{device.platform}:{device.device_kind} x{len(jax.devices())}",
        devices=len(jax.devices()),
        cpus=os.cpu_count(),
        camera={k: np.asarray(getattr(camera, k)).tolist() for k in ("eye", "target", "up", "fov")},
        repeats=args.repeats,
        load_average_before=load_before,  # the CPU is often shared: frame times scale with the load
        load_average=os.getloadavg(),  # at the end: this run's own threads count in it
        others_cpu_s=others_cpu_s,  # CPU seconds other processes used while the rounds ran (0: quiet)
        steal_s=steal_s,
    )


if __name__ == "__main__":
    main()
