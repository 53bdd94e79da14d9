"""The ``tsvdag`` command line: build, voxelize, verify, encode, info, decode, query, demo,
render (:mod:`tsvdag_cli.render_command`).

Every command prints one ``error: ...`` line and exits with status 2 on bad input; ``verify``
exits 1 when the decoded structure differs from the input voxels, ``query --quiet`` when the
voxel is empty. Long stages show a progress bar on stderr (a terminal only) unless ``--quiet``.
Only ``query`` and ``render`` import JAX, after their input is checked; every command first
points JAX at its persistent compilation cache (:mod:`tsvdag.compile_cache`) unless ``--no-cache``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from render.devices import configure_cpu
from tsvdag import compile_cache
from tsvdag.dag import expand
from tsvdag.engine import check_scheduler
from tsvdag.errors import TsvdagInputError
from tsvdag.inputs import load_input
from tsvdag.methods import METHODS, build_dag, decode, make_group
from tsvdag.pipeline import build_svdag_tiled
from tsvdag.scenes import DEFAULT_SCENE
from tsvdag.stats import (
    VoxelCounts,
    encoded_sizes,
    format_table,
    method_stats,
    peak_rss_mb,
    size_configs,
    structure_stats,
)
from tsvdag.voxelize import VOXELIZATIONS, check_voxelization
from tsvdag_cli import render_command

ENCODINGS = ("base", "tables", "tables+huffman", "svdag32", "ssvdag")
NO_CACHE_HELP = "do not use JAX's persistent compilation cache; it lives in $TSVDAG_CACHE_DIR or ~/.cache/tsvdag/jax"


def _scheduler(text: str) -> str:
    try:
        return check_scheduler(text)
    except TsvdagInputError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _voxelization(text: str):
    try:
        return check_voxelization(text)
    except TsvdagInputError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _add_input_args(p: argparse.ArgumentParser, method: bool = True) -> None:
    p.add_argument(
        "input",
        help="mesh file, scene:NAME, .svo file (the authors'), .svdag file (SymVox's) or .npy/.npz voxels (N, 3)",
    )
    p.add_argument(
        "--resolution", type=int, help="grid resolution (power of two, 4..65536); required for meshes and arrays"
    )
    p.add_argument(
        "--voxelization",
        type=_voxelization,
        choices=VOXELIZATIONS,
        default=6,
        help="6-separating (default, the authors' voxelizer), 26-separating (conservative), or symvox "
        "(SymVox's svbuilder: the paper's inputs)",
    )
    if method:
        p.add_argument(
            "--method",
            choices=METHODS,
            default="svdag",
            help="DAG construction method (default svdag); 'group' with --group-*",
        )
        p.add_argument(
            "--translation-level",
            type=int,
            choices=(2, 3, 4),
            default=4,
            help="SA+T: translations searched at levels 2 up to this one (default 4, §4.2)",
        )
        p.add_argument(
            "--group",
            dest="group_name",
            help="a group by name: a named group (S, A, SA, rotations, affine111, affine, all) or a subgroup "
            "name from `tsvdag subgroups` (SA:4.2)",
        )
        p.add_argument("--group-generators", help='custom group by generators "G1;G2;...": cube ids 0..47 or p0,...,p7')
        p.add_argument("--group-elements", help='custom group by all its elements "E1;E2;..." (checked to be a group)')
    p.add_argument("--quiet", action="store_true", help="no progress bars, tables or summary line")


def _add_tile_args(p: argparse.ArgumentParser) -> None:
    t = p.add_argument_group("tiled build (meshes and scenes; tsvdag/pipeline.py)")
    t.add_argument(
        "--tile-resolution",
        type=int,
        help="tiles of T³ voxels (power of two); default: one tile up to 2048³, 2048³ tiles above",
    )
    t.add_argument("--work-dir", help="keep finished tiles here; the same command again resumes from them")
    t.add_argument(
        "--scheduler",
        type=_scheduler,
        default="local",
        help="local (default: this process's threads, one per core; the same as threads), processes (a Dask "
        "LocalCluster of one worker process per core), synchronous, or tcp://HOST:PORT",
    )
    t.add_argument("--workers", type=int, help="threads or worker processes (default: one per core)")
    t.add_argument(
        "--memory-limit",
        help="SA+T: memory for a translation level's search, e.g. 4GiB (default: half of the machine's); "
        "a larger level is searched in shards",
    )


def parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tsvdag", description="Transform-aware sparse voxel DAGs")
    sub = parser.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="voxelize or load INPUT, build a DAG, print statistics")
    _add_input_args(b)
    b.add_argument("--out", help="write the DAG as an .svo file")
    b.add_argument("--stats", help="write statistics as JSON")
    b.add_argument("--verify", action="store_true", help="also decode and compare with the input voxels")
    _add_tile_args(b)

    v = sub.add_parser("voxelize", help="voxelize a mesh into .npy coordinates or an .svo file")
    _add_input_args(v, method=False)
    v.add_argument("--out", required=True, help="output FILE.npy (int32 (N, 3) coordinates) or FILE.svo")

    c = sub.add_parser("verify", help="build, decode and compare exactly with the input; exit 0 only if equal")
    _add_input_args(c)
    c.add_argument("--stats", help="write statistics as JSON")
    _add_tile_args(c)

    e = sub.add_parser("encode", help="build a DAG and store it encoded in a .tsvdag file")
    _add_input_args(e)
    e.add_argument(
        "--encoding",
        default="tables+huffman",
        choices=ENCODINGS,
        help="the paper's 16-bit encoding (base, tables, tables+huffman; default tables+huffman) or a baseline "
        "(svdag32: Kämpe et al., --method svdag only; ssvdag: Villanueva et al., mirror-only methods)",
    )
    e.add_argument("--out", required=True, help="output FILE.tsvdag")
    e.add_argument("--stats", help="write statistics as JSON")
    _add_tile_args(e)

    i = sub.add_parser("info", help="header and per-level sizes of a .tsvdag file")
    i.add_argument("file", help="input FILE.tsvdag")
    i.add_argument("--json", action="store_true", help="print JSON")
    i.add_argument("--quiet", action="store_true", help="print nothing: only check that the file reads (exit 0)")

    x = sub.add_parser("decode", help="decode a .tsvdag file to voxel coordinates")
    x.add_argument("file", help="input FILE.tsvdag")
    x.add_argument("--out", required=True, help="output FILE.npy, int32 (N, 3)")
    x.add_argument("--quiet", action="store_true", help="no progress bar or summary line")

    q = sub.add_parser("query", help="occupancy of one voxel, read straight from the encoded words")
    q.add_argument("file", help="input FILE.tsvdag")
    for axis in "xyz":  # three positionals: argparse's help cannot print a tuple metavar for nargs=3
        q.add_argument(axis, type=int, help=f"voxel {axis} coordinate")
    q.add_argument(
        "--quiet", action="store_true", help="print nothing; exit 0 if the voxel is set, 1 if it is empty (as grep -q)"
    )

    g = sub.add_parser("subgroups", help="every subgroup of a transform group, with names, orders and classes")
    g.add_argument("group", help="a group name: SA (the 48 cube transforms; 98 subgroups), S, A, rotations, square:SA")
    g.add_argument("--classes", action="store_true", help="one subgroup per conjugacy class")
    g.add_argument("--json", action="store_true", help="print JSON")

    d = sub.add_parser("demo", help="build and verify the bundled default scene")
    d.add_argument("--scene", default=None, help="bundled scene name (default: gyroid)")
    d.add_argument("--resolution", type=int, default=256, help="grid resolution (default 256)")
    d.add_argument("--stats", help="write statistics as JSON")
    d.add_argument("--quiet", action="store_true", help="no progress bars or tables")
    render_command.add_parser(sub)
    for command in sub.choices.values():  # render's parser included (render_command.py)
        command.add_argument("--no-cache", action="store_true", help=NO_CACHE_HELP)
    return parser


def _custom_group(args):
    """The group of ``--group-generators``/``--group-elements`` or ``--method group``, else None."""
    method = getattr(args, "method", "svdag")
    names = ("group_generators", "group_elements", "group_name")
    given = [k for k in names if getattr(args, k, None)]
    if given and method not in ("svdag", "group", "SA+T"):
        flag = "--" + given[0].replace("_", "-")
        raise TsvdagInputError(f"{flag} defines its own group: drop --method {method}")
    custom = bool(given)
    if not (custom or method == "group"):
        return None
    return make_group(*(getattr(args, k, None) for k in names))


def _load_and_build(args, method: str, group, timings: dict):
    """Load ``args.input``, build its SVDAG (tile by tile, :mod:`tsvdag.pipeline`) and the
    structure of ``method``; stage times go to ``timings``. Returns (the tiled build, SVDAG,
    structure); the structure is the SVDAG itself for plain ``svdag``."""
    progress = not args.quiet

    def announce(dashboard: str) -> None:
        if not args.quiet:
            print(f"Dask dashboard: {dashboard}", file=sys.stderr)

    tb = build_svdag_tiled(
        args.input,
        args.resolution,
        args.voxelization,
        getattr(args, "tile_resolution", None),
        getattr(args, "work_dir", None),
        getattr(args, "scheduler", "local"),
        getattr(args, "workers", None),
        None,  # the tiles and the merged SVDAG do not depend on the method: one work dir serves all
        progress,
        announce,
    )
    timings.update(tb.timings_s)
    svdag = tb.svdag
    if method == "svdag" and group is None:
        return tb, svdag, svdag
    t0 = time.perf_counter()
    source = tb.input_dag if tb.input_dag is not None else svdag  # an .svo file keeps its node order
    search = None
    if method == "SA+T":
        from tsvdag.translation_search import SearchOptions  # dask and numba: SA+T alone needs them

        search = SearchOptions(
            scheduler=getattr(args, "scheduler", "local"),
            workers=getattr(args, "workers", None),
            work_dir=getattr(args, "work_dir", None),
            memory_limit=_bytes(getattr(args, "memory_limit", None)),
            progress=progress,
        )
    structure = build_dag(source, method, group, args.translation_level, progress, search)
    if search is not None:
        args.translation_report = search.report  # per level: items, kept, seconds, shards
    timings["build"] = time.perf_counter() - t0
    return tb, svdag, structure


def _bytes(text: str | None) -> int | None:
    """``4GiB``, ``500MB``, ``2e9`` -> bytes (dask's parser), or None."""
    if text is None:
        return None
    from dask.utils import parse_bytes

    try:
        value = int(parse_bytes(text))
    except (ValueError, TypeError):
        raise TsvdagInputError(f"--memory-limit {text!r}: give a size such as 4GiB or 500MB") from None
    if value <= 0:
        raise TsvdagInputError(f"--memory-limit {text!r}: must be positive")
    return value


def _build(args, check: bool) -> tuple[dict, bool]:
    method = getattr(args, "method", "svdag")
    group = _custom_group(args)
    timings: dict = {}
    tb, svdag, structure = _load_and_build(args, method, group, timings)
    voxels = VoxelCounts(svdag.resolution, tb.num_voxels, tb.svo_levels)
    stats = structure_stats(voxels, svdag, "group" if group is not None else method)
    stats.update(method_stats(structure))
    if structure is not svdag and not check and not getattr(args, "out", None):
        tb.svdag = svdag = None  # the encodings need the structure alone (the SVDAG: 2 GiB at 65536³)
    t0 = time.perf_counter()
    stats["size_bytes"].update(encoded_sizes(structure, progress=not args.quiet))
    timings["encode"] = time.perf_counter() - t0
    stats["input"] = str(args.input)
    stats["input_kind"] = tb.kind
    if tb.kind in ("mesh", "scene"):
        stats["voxelization"] = args.voxelization
    stats |= {"tile_resolution": tb.tile_resolution, "tiles_total": tb.tiles_total, "tiles_reused": tb.tiles_reused}
    ok = True
    if check:
        t0 = time.perf_counter()
        # a tiled build holds no whole voxel set: its SVDAG is exact by construction (the merge
        # equals the in-core build), so the structure is compared with the SVDAG's voxels
        ok = decode(structure).equals(tb.bricks if tb.bricks is not None else expand(svdag))
        timings["verify"] = time.perf_counter() - t0
        stats["verified"] = ok
    stats["timings_s"] = timings
    if getattr(args, "translation_report", None):
        stats["translation_levels"] = args.translation_report
    stats["peak_rss_mb"] = max(peak_rss_mb(), tb.peak_rss_mb)
    stats["process_peak_rss_mb"] = tb.process_peaks_mb
    if getattr(args, "out", None):  # (a plain SVDAG: :func:`_check_outputs` refused the others)
        from tsvdag.svo_io import write_svo

        write_svo(svdag, args.out)
    return stats, ok


def _emit(stats: dict, args) -> None:
    if getattr(args, "stats", None):
        Path(args.stats).write_text(json.dumps(stats, indent=2) + "\n")
    if not args.quiet:
        print(format_table(stats))


def _voxelize(args) -> None:
    from tsvdag.dag import build_svdag
    from tsvdag.svo_io import write_svo

    out = Path(args.out)
    if out.suffix.lower() not in (".npy", ".svo"):
        raise TsvdagInputError(f"{out}: output must end in .npy or .svo")
    loaded = load_input(args.input, args.resolution, args.voxelization, progress=not args.quiet)
    if out.suffix.lower() == ".npy":
        np.save(out, loaded.bricks.to_voxels())
    else:
        write_svo(build_svdag(loaded.bricks, not args.quiet, loaded.times), out)  # the authors' node order
    if not args.quiet:
        print(f"{loaded.bricks.num_voxels:,} voxels -> {out}")


def _encode(args) -> None:
    from tsvdag.decoding import decode_encoded
    from tsvdag.encoding import encode_each
    from tsvdag.fileformat import write_tsvdag

    if args.encoding == "svdag32" and args.method != "svdag":
        raise TsvdagInputError("--encoding svdag32 stores plain SVDAGs: use --method svdag")
    progress = not args.quiet
    group = _custom_group(args)
    timings: dict = {}
    tb, svdag, structure = _load_and_build(args, args.method, group, timings)
    voxels = tb.bricks if tb.bricks is not None else expand(svdag)  # see _build: the tiled SVDAG is exact
    t0 = time.perf_counter()
    # one reference-count order serves the file's encoding and the size table's (encode_each)
    known, enc = {}, None
    for config, e in encode_each(structure, list(dict.fromkeys([args.encoding, *size_configs(structure)])), progress):
        known[config] = e.size_bytes
        if config == args.encoding:
            enc = e
        del e  # only the file's encoding stays alive
    timings["encode"] = time.perf_counter() - t0
    order = enc.group.order
    args.label = group.name if group is not None and args.method != "SA+T" else args.method
    write_tsvdag(args.out, enc, method=args.label[:64])
    t0 = time.perf_counter()
    ok = decode_encoded(enc, progress).equals(voxels)
    timings["verify"] = time.perf_counter() - t0
    if not ok:
        raise RuntimeError("encoded structure does not decode to the input voxels")  # a bug, not bad input
    t0 = time.perf_counter()
    sizes = structure_stats(VoxelCounts(svdag.resolution, tb.num_voxels, tb.svo_levels), svdag)["size_bytes"]
    sizes.update(encoded_sizes(structure, progress, known=known))
    sizes["encoded"] = enc.size_bytes
    timings["sizes"] = time.perf_counter() - t0
    stats = {
        "input": str(args.input),
        "resolution": enc.resolution,
        "num_voxels": tb.num_voxels,
        "method": args.method,
        "encoding": args.encoding,
        "levels": structure.level_counts(),
        "size_bytes": sizes,
        "file_bytes": Path(args.out).stat().st_size,
        "group_order": int(order),
        "verified": ok,
        "tile_resolution": tb.tile_resolution,
        "tiles_total": tb.tiles_total,
        "tiles_reused": tb.tiles_reused,
        "timings_s": timings,
        "translation_levels": getattr(args, "translation_report", None),
        "peak_rss_mb": max(peak_rss_mb(), tb.peak_rss_mb),
    }
    if args.stats:
        Path(args.stats).write_text(json.dumps(stats, indent=2) + "\n")
    if not args.quiet:
        print(_encode_line(args, stats))


def _encode_line(args, stats: dict) -> str:
    """The summary of ``tsvdag encode``: the payload (the paper's size: words, leaves and
    tables) and the file on disk, which adds the header and the per-level node offsets."""
    return (
        f"{args.label} / {args.encoding}: encoded {stats['size_bytes']['encoded']:,} bytes (payload, the paper's "
        f"measure), file {stats['file_bytes']:,} bytes (with header and node index) -> {args.out} (verified)"
    )


def _info(args) -> None:
    from tsvdag.fileformat import read_tsvdag

    enc, meta = read_tsvdag(args.file)
    if args.quiet:  # the file read and checked: that is the answer
        return
    levels = [
        {
            "level": 3 + i,
            "nodes": int(lv.node_offsets.shape[0]),
            "words": int(lv.words.shape[0]),
            "table_entries": int(lv.table.shape[0]),
            "bytes": 2 * int(lv.words.shape[0]) + 8 * int(lv.table.shape[0]),
        }
        for i, lv in enumerate(enc.levels)
    ]
    info = {
        "file": args.file,
        **{k: v for k, v in meta.items()},
        "resolution": enc.resolution,
        "encoding": enc.config,
        "transform_bits": enc.format.transform_bits,
        "translation_level": enc.format.translation_level,
        "group_generators": [list(map(int, g)) for g in enc.group.generators],
        "leaves": int(enc.leaves.shape[0]),
        "leaf_bytes": 8 * int(enc.leaves.shape[0]),
        "levels": levels,
        "size_bytes": enc.size_bytes,
    }
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return
    print(f"{args.file}: {enc.resolution}³ {info.get('method', '?')} / {enc.config}, {enc.size_bytes:,} bytes")
    t = f", translations to level {enc.format.translation_level}" if enc.format.translation_level else ""
    print(f"  group of order {enc.group.order:,}, {enc.format.transform_bits} bits per transform id{t}")
    print(f"  level 2: {info['leaves']:,} leaves, {info['leaf_bytes']:,} bytes")
    for lv in levels:
        print(
            f"  level {lv['level']}: {lv['nodes']:,} nodes, {lv['words']:,} words, "
            f"{lv['table_entries']:,} table entries, {lv['bytes']:,} bytes"
        )


def _subgroups(args) -> None:
    from groups import named_group, subgroups
    from tsvdag.pointer_format import transform_bits

    group = named_group(args.group)
    found = subgroups(group, up_to_conjugacy=args.classes)
    rows = [
        {
            "name": sub.name,
            "order": sub.order,
            "conjugacy_class": sub.conjugacy_class,
            "transform_bits": transform_bits(sub.order),
            "generators": list(sub.generator_ids),
            "elements": [int(i) for i in sub.ids] if sub.id_kind != "lehmer" else None,
        }
        for sub in found
    ]
    if args.json:
        print(json.dumps({"group": group.name, "order": group.order, "subgroups": rows}, indent=2))
        return
    classes = len({r["conjugacy_class"] for r in rows})
    what = "conjugacy classes" if args.classes else f"subgroups in {classes} conjugacy classes"
    print(f"{group.name} (order {group.order}): {len(rows)} {what}")
    w = max(len(r["name"]) for r in rows)
    print(f"{'name':<{w}} {'order':>5} {'class':>5} {'bits':>4}  generators (element ids)")
    for r in rows:
        gens = " ".join(map(str, r["generators"])) or "-"
        print(f"{r['name']:<{w}} {r['order']:>5} {r['conjugacy_class']:>5} {r['transform_bits']:>4}  {gens}")


def _decode(args) -> None:
    from tsvdag.decoding import decode_encoded
    from tsvdag.fileformat import read_tsvdag

    if not str(args.out).endswith(".npy"):
        raise TsvdagInputError(f"{args.out}: output must end in .npy")
    voxels = decode_encoded(read_tsvdag(args.file)[0], progress=not args.quiet).to_voxels()
    np.save(args.out, voxels)
    if not args.quiet:
        print(f"{voxels.shape[0]:,} voxels -> {args.out}")


def _query(args) -> int:
    """``tsvdag query``: 1 or 0. The file and the coordinates are checked before JAX is
    imported (seconds), so bad input fails at once."""
    from tsvdag.fileformat import read_tsvdag

    enc, _ = read_tsvdag(args.file)
    xyz = (args.x, args.y, args.z)
    if min(xyz) < 0 or max(xyz) >= enc.resolution:
        raise TsvdagInputError(f"voxel {xyz} lies outside the grid [0, {enc.resolution})³")
    # tsvdag.random_access imports JAX (~0.5 s and more); every other command runs without it
    from tsvdag.random_access import query

    occupied = bool(query(enc, np.array([xyz]), batch=64)[0])
    if args.quiet:
        return 0 if occupied else 1
    print(int(occupied))
    return 0


def _check_outputs(args) -> None:
    """Every file and folder a command will write can be written, before any work starts (a
    wrong --out at 65536³ would otherwise cost the hours of the build before it failed)."""
    if args.command == "build" and getattr(args, "out", None):
        groups = ("group_generators", "group_elements", "group_name")
        if args.method != "svdag" or any(getattr(args, k, None) for k in groups):
            raise TsvdagInputError("--out writes .svo files, which hold plain SVDAGs: use --method svdag")
    for flag in ("out", "stats", "work_dir"):
        value = getattr(args, flag, None)
        if value is None:
            continue
        option = "--" + flag.replace("_", "-")
        path = Path(value)
        if flag == "work_dir":
            if path.exists() and not path.is_dir():
                raise TsvdagInputError(f"{path}: {option} is a file, not a folder")
            folder = next((p for p in [path, *path.parents] if p.exists()), Path("."))  # the first that exists
        else:
            if path.is_dir():
                raise TsvdagInputError(f"{path}: {option} is a folder, not a file")
            folder = path.parent
            if not folder.is_dir():
                raise TsvdagInputError(f"{path}: {option}'s folder {folder} does not exist")
        try:  # a file there, and gone at once (permissions alone miss read-only and odd file systems)
            tempfile.TemporaryFile(dir=folder).close()
        except OSError as e:
            raise TsvdagInputError(f"{path}: {option}: cannot write in {folder} ({e.strerror or e})") from None


def _run(args) -> int:
    """Dispatch a parsed command line; bad input raises TsvdagInputError."""
    _check_outputs(args)
    if args.command == "render":
        return render_command.run(args)
    if args.command == "query":
        return _query(args)
    commands = {"voxelize": _voxelize, "encode": _encode, "info": _info, "decode": _decode, "subgroups": _subgroups}
    if args.command in commands:
        commands[args.command](args)
        return 0
    if args.command == "demo":
        args.input = "scene:" + (args.scene or DEFAULT_SCENE)
        args.voxelization, args.method, args.out = 6, "svdag", None
        args.group_generators = args.group_elements = args.group_name = None
    stats, ok = _build(args, check=args.command in ("verify", "demo") or getattr(args, "verify", False))
    _emit(stats, args)
    if not ok:
        print("error: decoded structure differs from the input voxels", file=sys.stderr)
        return 1
    if args.command in ("verify", "demo") and not args.quiet:
        print("verify: exact")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    # before any command imports JAX: environment variables, or jax.config where JAX is loaded
    # already (render's console(), a notebook); it never imports JAX itself
    compile_cache.configure(enabled=not args.no_cache)
    try:
        return _run(args)
    except TsvdagInputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`tsvdag build ... | head`): nothing left to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # Python's documented idiom
        return 0
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""  # a closed pipe names no file
        print(f"error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


def console() -> int:
    """The ``tsvdag`` console script: :func:`main` on the command line. ``tsvdag render`` first
    asks JAX for one CPU device per core (``render.devices.configure_cpu``), so that frames run
    on both cores; this happens here and not in :func:`main`, because JAX fixes its device count
    when it starts and in-process callers of :func:`main` (tests, notebooks) must not depend on
    which command ran first."""
    argv = sys.argv[1:]
    if argv[:1] == ["render"]:
        configure_cpu()
    _tune_malloc()
    return main(argv)


M_ARENA_MAX, M_MMAP_THRESHOLD = -8, -3  # glibc's mallopt parameters
MMAP_THRESHOLD = 1 << 20  # held fixed (glibc starts at 128 KiB and raises it up to 32 MiB)


def _tune_malloc() -> None:
    """Two glibc settings that keep freed memory from staying resident (a command-line setting:
    the library leaves its host process's allocator alone):

    - one arena for every thread: the tile and search threads free large temporaries that
      another thread's arena would never reuse, so each thread's arena grew its own high-water
      mark (bunny 2048³: 136 -> 121 MiB, same speed: the threads spend their time in kernels);
    - a fixed mmap threshold: glibc raises it to the size of each mmapped block freed (up to
      32 MiB), after which arrays of that size come from the heap, whose pages stay resident
      once freed; held at 1 MiB, every large array is unmapped when freed (bunny 2048³:
      122-127 -> 102 MiB). Not lower: each mmapped block is fresh pages the kernel zeroes, and
      at glibc's initial 128 KiB the many mid-sized arrays of the size table paid for that
      (bunny 2048³: its 0.28 s took 0.33-0.43 s, for 2 MiB less)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        libc = ctypes.CDLL(None)
        libc.mallopt(M_ARENA_MAX, 1)
        libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)
    except (OSError, AttributeError):  # not glibc (musl has no mallopt): nothing to tune
        pass


if __name__ == "__main__":
    sys.exit(console())
