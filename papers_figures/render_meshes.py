"""Path-traced renders of every shared mesh, in the style of the paper's Figs. 1 and 9 (§6.4).

Each mesh is voxelized (6-separating, the authors' mapping, default 512³), built as the S+A DAG,
stored in the paper's encoding (tables+huffman) and path traced straight from the encoded words
(:mod:`render.pathtrace`: diffuse albedo 0.7, up to 4 bounces, a soft white environment, no
direct light, on a white page). Unlike the timing setup (constant environment), the sky here is
brighter above (GRADIENT), so that top faces outshine side faces and the shape reads. The
camera frames the occupied voxels' box from an oblique direction with y up (the scanned meshes
are y-up); a few meshes get their own view so that the model faces the camera.

    python papers_figures/render_meshes.py --quick          # 256³, 320x240, 8 spp
    python papers_figures/render_meshes.py bunny dragon --resolution 1024 --spp 64
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
from _common import ROOT, SCENES

import tsvdag
from render.camera import DEFAULT_UP, DEFAULT_VIEW, frame_bounds
from render.image import write_png
from render.pathtrace import FrameRenderer, shading, to_srgb
from render.traverse import configure_cpu, intersect, prepare
from tsvdag.encoding import encode

MESHES = ["bunny", "dragon", "armadillo", "tower", "bunny_watertight"]
# (view direction from the model towards the eye, up) where the default one shows its back or side
VIEWS = {"armadillo": ((0.35, 0.35, 1.0), DEFAULT_UP)}  # it faces +z: look at its front
BACKGROUND = 1.0
ALBEDO = 0.7
# sky radiance 1 at the zenith, 0.6 at the horizon, 0.2 at the nadir (render.pathtrace.Shading)
GRADIENT = 0.8


def main() -> None:
    configure_cpu()  # one JAX device per core (frames are spread over them), before any JAX computation
    ap = argparse.ArgumentParser(description="Path-traced renders of the shared meshes (Figs. 1, 9 style)")
    ap.add_argument("meshes", nargs="*", default=MESHES, help=f"names ({', '.join(MESHES)}) or mesh files")
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--bounces", type=int, default=4)
    ap.add_argument("--method", default="SA")
    ap.add_argument("--encoding", default="tables+huffman")
    ap.add_argument("--quick", action="store_true", help="256³, 320x240, 8 spp")
    ap.add_argument("--out", default=str(ROOT / "out"), help="output folder")
    args = ap.parse_args()
    if args.quick:
        args.resolution, args.width, args.height, args.spp = 256, 320, 240, 8
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records = {}
    for name in args.meshes:
        source = SCENES.get(name, name)
        if not str(source).startswith("scene:") and not Path(source).exists():
            print(f"skip {name}: {source} not found")
            continue
        t0 = time.perf_counter()
        bricks = tsvdag.load_input(str(source), args.resolution).bricks
        voxels = bricks.to_voxels()
        lo, hi = voxels.min(axis=0), voxels.max(axis=0) + 1
        enc = encode(tsvdag.build_dag(bricks, args.method), args.encoding)
        build_s = time.perf_counter() - t0
        view, up = VIEWS.get(name, (DEFAULT_VIEW, DEFAULT_UP))
        camera = frame_bounds(lo, hi, view=view, up=up, aspect=args.width / args.height)
        sh = shading(ALBEDO, background=BACKGROUND, gradient=GRADIENT, resolution=enc.resolution)
        renderer = FrameRenderer(intersect, prepare(enc), args.width, args.height, args.bounces, shading=sh)
        image, frame_s = renderer.render(camera, args.spp)
        label = Path(str(source)).stem if name not in SCENES else name
        path = out / f"render_{label}.png"
        write_png(path, to_srgb(image))
        records[label] = {
            "source": str(source),
            "resolution": enc.resolution,
            "num_voxels": bricks.num_voxels,
            "bounds": [lo.tolist(), hi.tolist()],
            "size_bytes": enc.size_bytes,
            "camera": {k: np.asarray(getattr(camera, k)).tolist() for k in ("eye", "target", "up", "fov")},
            "build_s": build_s,
            "compile_s": renderer.compile_time_s,
            "frame_s_median": float(np.median(frame_s)),
            "image": str(path),
        }
        seconds = sum(frame_s)
        print(f"{label}: {bricks.num_voxels:,} voxels, {enc.resolution}³, {args.spp} spp in {seconds:.1f} s -> {path}")
    config = {k: getattr(args, k) for k in ("resolution", "width", "height", "spp", "bounces", "method", "encoding")}
    payload = {
        "figure": "render_meshes",
        "config": {**config, "albedo": ALBEDO, "environment": 1.0, "sky_gradient": GRADIENT, "background": BACKGROUND},
        "raw": records,
        "machine": platform.platform(),
        "python": sys.version.split()[0],
        "argv": sys.argv,
    }
    (out / "render_meshes.json").write_text(json.dumps(payload, indent=2) + "\n")
    print(f"wrote {out / 'render_meshes.json'}")


if __name__ == "__main__":
    main()
