"""The tiled, resumable SVDAG build on Dask: one code path for every grid size (DESIGN §2, §6).

The grid is cut into T³ tiles (:mod:`tsvdag.tile_dag`). One task per non-empty tile voxelizes
only the triangles that touch its box, bit-exactly as the whole-grid voxelizer does
(:func:`tsvdag.voxelize.voxelize_box`, or :func:`tsvdag.symvox.symvox_box` for SymVox's
voxelization), or takes its part of a voxel array, and builds the tile's
SVDAG; the merge unifies the tiles' items level by level into exactly the SVDAG that
:func:`tsvdag.dag.build_svdag` builds of the whole voxel set. The methods (S, A, S+A, ...) then
run on that SVDAG, whose memory grows with the DAG, not with the grid.

Schedulers (``scheduler``): ``local`` (a ``dask.distributed.LocalCluster``, one single-threaded
worker process per core, memory limits from the machine), ``threads``, ``synchronous`` (one
thread, for debugging) or the address of a running scheduler (``tcp://HOST:PORT``, started with
``dask scheduler`` / ``dask worker``; the work dir must be on a file system the workers see). A
job of one tile runs in this process, without a cluster.

Work dir (``work_dir``): ``job.json`` says what the job is (input file size and SHA-256,
resolution, voxelization, tile size; not the method: tiles and SVDAG serve every method, and
the translation levels keep their own results under ``translate/``, named by a fingerprint of
their items); a work dir of another job is refused. Each
finished tile is a folder ``tiles/KKKKKKKK`` of ``.npy`` arrays (``leaves``, ``L3`` ..) and a
``summary.json``, written under a temporary name and renamed when complete, so a killed run
(even ``kill -9``) leaves only whole tiles and the same command resumes from them; the merged
SVDAG is kept in ``svdag/`` the same way. Plain ``.npy`` (no zarr): every array is written once,
whole, and read whole or memory-mapped, so chunked storage would buy nothing.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from search.distinct_rows import sorted_distinct
from tsvdag import morton
from tsvdag.bricks import Bricks, check_resolution, root_level
from tsvdag.dag import SVDAG, build_svdag, expand, is_reduced, level_bar, tree_counts
from tsvdag.engine import Engine, MemorySampler
from tsvdag.errors import TsvdagInputError
from tsvdag.inputs import ARRAY_SUFFIXES, DAG_SUFFIXES, SCENE_PREFIX, load_input, read_svo_input
from tsvdag.meshio import load_mesh
from tsvdag.scenes import make_scene
from tsvdag.stats import peak_rss_mb, svo_level_counts
from tsvdag.symvox import symvox_box, symvox_grid
from tsvdag.tile_dag import TileDAG, build_tile, check_tile_size, merge_tiles, on_tile_grid, tile_count
from tsvdag.voxelize import check_voxelization, faces_near_boxes, fit_to_grid, voxelize_box

FORMAT = 2  # of the work dir (2: tiles keep first-touch times)
IN_CORE_LIMIT = 2048  # grids up to this size are one tile by default


def default_tile_resolution(resolution: int) -> int:
    """One tile up to IN_CORE_LIMIT³; above, tiles of IN_CORE_LIMIT³ (at most 32³ of them)."""
    return min(resolution, max(IN_CORE_LIMIT, resolution // 32))


@dataclass
class TiledBuild:
    """What :func:`build_svdag_tiled` returns: the SVDAG of the whole grid; the number of
    voxels; SVO items per level (level 2 .. root); the tiling (``tiles_total`` non-empty tiles,
    ``tiles_reused`` of them found finished in the work dir); seconds per stage; the peak memory
    of all the job's processes together (MiB) and per process; the input kind; the bricks of the
    whole grid when the job was one tile (None otherwise)."""

    svdag: SVDAG
    num_voxels: int
    svo_levels: list[int]
    tile_resolution: int
    tiles_total: int
    tiles_reused: int
    timings_s: dict
    peak_rss_mb: float
    process_peaks_mb: list[float]
    kind: str
    bricks: Bricks | None = None
    input_dag: SVDAG | None = None  # an .svo input's DAG, in file order
    dashboard: str | None = None


# ---- the job and its work dir -------------------------------------------------------------------


def _fingerprint(source: str) -> dict:
    if source.startswith(SCENE_PREFIX):
        return {"scene": source[len(SCENE_PREFIX) :]}
    path = Path(source)
    if not path.is_file():
        raise TsvdagInputError(f"{path}: no such file")
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            h.update(block)
    return {"file": path.name, "bytes": path.stat().st_size, "sha256": h.hexdigest()}


def _open_work_dir(work_dir: Path, job: dict) -> None:
    """Create ``work_dir`` for ``job`` or check that it holds the same job."""
    work_dir.mkdir(parents=True, exist_ok=True)
    path = work_dir / "job.json"
    if path.exists():
        try:
            held = json.loads(path.read_text())
        except (OSError, ValueError):
            raise TsvdagInputError(
                f"{work_dir}: job.json is unreadable: remove the work dir or choose another"
            ) from None
        if held != job:
            what = [k for k in sorted(set(held) | set(job)) if held.get(k) != job.get(k)]
            raise TsvdagInputError(
                f"{work_dir} holds another job (it differs in {', '.join(what)}): "
                "choose another --work-dir or remove it"
            )
        return
    tmp = work_dir / f".job-{uuid.uuid4().hex}.json"
    tmp.write_text(json.dumps(job, indent=2) + "\n")
    os.replace(tmp, path)


def _save_arrays(folder: Path, arrays: dict[str, np.ndarray], summary: dict) -> None:
    """Write ``arrays`` (npy) and ``summary`` (JSON) as ``folder``, all or nothing."""
    tmp = folder.parent / f".tmp-{folder.name}-{uuid.uuid4().hex}"
    tmp.mkdir(parents=True)
    for name, a in arrays.items():
        np.save(tmp / f"{name}.npy", a)
    (tmp / "summary.json").write_text(json.dumps(summary) + "\n")
    try:
        os.rename(tmp, folder)
    except OSError:  # another task finished the same folder first: keep theirs
        shutil.rmtree(tmp, ignore_errors=True)


def _load_arrays(folder: Path, names: Sequence[str]) -> list[np.ndarray]:
    return [np.load(folder / f"{n}.npy") for n in names]


def _level_names(levels: int) -> list[str]:
    return ["leaves"] + [f"L{lv}" for lv in range(3, 3 + levels)]


def _time_names(levels: int) -> list[str]:
    return [f"T{lv}" for lv in range(2, 3 + levels)]  # first touch of the items of levels 2 .. top


# ---- tile tasks (module-level functions: they run in Dask workers) ------------------------------


def tile_folder(work_dir: str, index: int) -> Path:
    return Path(work_dir) / "tiles" / f"{index:010d}"


def _tile_result(index: int, size: int, bricks: Bricks, times: np.ndarray | None) -> tuple[TileDAG, dict]:
    tile = build_tile(index, bricks, times)
    svo = svo_level_counts(bricks)[:-1] + [1] if len(bricks) else []
    summary = {"index": index, "bricks": len(bricks), "voxels": bricks.num_voxels, "svo_levels": svo}
    return tile, summary


def _store_tile(work_dir: str | None, tile: TileDAG, summary: dict) -> dict:
    """Keep a finished tile in the work dir; an empty one (triangles near its box, no voxel in
    it) as its summary alone, so that a resumed run does not voxelize it again."""
    if work_dir is not None:
        arrays = {}
        if not tile.empty:
            arrays = dict(zip(_level_names(len(tile.nodes)), (tile.leaves, *tile.nodes), strict=True))
            if tile.times is not None:
                arrays |= dict(zip(_time_names(len(tile.nodes)), tile.times, strict=True))
        _save_arrays(tile_folder(work_dir, tile.index), arrays, summary)
    return summary


def mesh_tile_task(
    work_dir: str | None,
    mesh: tuple | None,
    resolution: int,
    size: int,
    separability: int,
    index: int,
    origin: np.ndarray,
    faces_near: np.ndarray,
    keep_bricks: bool = False,
    threads: int = 1,
):
    """Voxelize and build tile ``index`` (box [origin, origin + size)³) of a mesh; ``mesh``:
    (vertices float32 (V, 3), faces int64 (F, 3)), in grid coordinates (:func:`fit_to_grid`),
    or in the mesh's own for ``separability`` "symvox", or None to read them memory-mapped from
    the work dir. Returns (summary, the TileDAG unless it was stored, its bricks on the tile's
    grid if ``keep_bricks``); ``threads``: for the parts of the tile (the authors' tiles within
    it, :func:`tsvdag.voxelize.voxelize_box`, or its octants)."""
    if mesh is None:
        mesh = (
            np.load(Path(work_dir) / "vertices.npy", mmap_mode="r"),
            np.load(Path(work_dir) / "faces.npy", mmap_mode="r"),
        )
    vertices, faces = mesh
    # with first-touch times, so that every level is numbered as the authors' tools number it
    if separability == "symvox":
        bricks, times = symvox_box(vertices, faces, resolution, origin, size, faces_near, threads)
    else:
        bricks, times = voxelize_box(
            vertices, faces, resolution, origin, size, separability, faces_near, times=True, threads=threads
        )
    local = on_tile_grid(bricks, size)
    tile, summary = _tile_result(index, size, local, times)
    summary["peak_rss_mb"] = peak_rss_mb()
    return _store_tile(work_dir, tile, summary), (None if work_dir else tile), (local if keep_bricks else None)


# ---- the build ----------------------------------------------------------------------------------


def build_svdag_tiled(
    source: str,
    resolution: int | None = None,
    separability: int = 6,
    tile_resolution: int | None = None,
    work_dir: str | Path | None = None,
    scheduler: str = "local",
    workers: int | None = None,
    job: dict | None = None,
    progress: bool = False,
    on_cluster: Callable[[str], None] | None = None,
) -> TiledBuild:
    """The SVDAG of ``source`` (a mesh file, ``scene:NAME``, an ``.svo`` file or a voxel array)
    at ``resolution``, built tile by tile (module docstring). ``job``: what else identifies the
    job in the work dir (method, group, ...); ``on_cluster(dashboard)`` is called when a Dask
    cluster serves the tiles. ``.svo`` files and voxel arrays are read whole (one tile)."""
    source = str(source)
    if not source.startswith(SCENE_PREFIX) and Path(source).suffix.lower() in DAG_SUFFIXES + ARRAY_SUFFIXES:
        return _read_whole(source, resolution, separability, tile_resolution, progress)
    t_start = time.perf_counter()
    timings: dict = {}
    if resolution is None:
        raise TsvdagInputError(f"{source}: --resolution is required for mesh input")
    resolution = check_resolution(resolution)
    separability = check_voxelization(separability)
    size = check_tile_size(resolution, tile_resolution or default_tile_resolution(resolution))
    wd = Path(work_dir) if work_dir is not None else None
    if wd is not None:
        spec = {"format": FORMAT, "input": _fingerprint(source), "resolution": resolution}
        spec |= {"voxelization": separability, "tile_resolution": size, **(job or {})}
        _open_work_dir(wd, spec)

    t0 = time.perf_counter()
    name = source[len(SCENE_PREFIX) :] if source.startswith(SCENE_PREFIX) else None
    vertices, faces = make_scene(name) if name is not None else load_mesh(source)
    timings["load"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    symvox = separability == "symvox"
    grid = symvox_grid(vertices, resolution) if symvox else fit_to_grid(vertices, resolution)
    faces = np.asarray(faces, np.int64)
    origins = morton.decode(np.arange(tile_count(resolution, size), dtype=np.uint64)).astype(np.int64) * size
    near = faces_near_boxes(grid, faces, origins, size)
    if symvox:  # (the grid coordinates only chose the tiles: SymVox tests in the mesh's own)
        grid = np.asarray(vertices, np.float32)
    todo = [k for k in range(origins.shape[0]) if near[k].size]
    done: dict[int, dict] = {}
    if wd is not None:
        np.save(wd / "vertices.npy", grid)
        np.save(wd / "faces.npy", faces)
        for k in todo:
            f = tile_folder(str(wd), k) / "summary.json"
            if f.exists():
                done[k] = json.loads(f.read_text())
    reused = len(done)
    keep = size == resolution and wd is None  # the whole grid in one tile in memory: keep its bricks
    mesh = None if wd is not None else (grid, faces)
    common = (None if wd is None else str(wd), mesh, resolution, size, separability)
    engine = Engine(scheduler, workers, len(todo) - len(done))
    # a task that runs alone in this process has every core (but for --scheduler synchronous,
    # one thread by definition); tasks side by side have one each
    alone = len(todo) - len(done) <= 1 and scheduler != "synchronous"
    threads = engine.workers if alone else 1
    calls = [common + (k, origins[k], near[k], keep, threads) for k in todo if k not in done]
    timings["plan"] = time.perf_counter() - t0

    sampler = MemorySampler(engine.pids)
    in_memory: dict[int, tuple] = {}
    try:
        if engine.dashboard and on_cluster is not None:
            on_cluster(engine.dashboard)
        levels = root_level(size) - 2
        with level_bar(progress, len(todo) + 1, f"{len(todo)} tiles of {size}³ + merge", unit="step") as bar:
            bar.update(reused)

            def finished(result):
                summary, tile, bricks = result
                done[summary["index"]] = summary
                if tile is not None:
                    in_memory[tile.index] = (tile, bricks)
                bar.update()

            t0 = time.perf_counter()
            engine.map(mesh_tile_task, calls, finished)
            timings["tiles"] = time.perf_counter() - t0
            worker_peaks = engine.worker_peaks()
            t0 = time.perf_counter()
            kept = [k for k in sorted(done) if done[k]["bricks"]]
            tiles = [in_memory[k][0] if k in in_memory else _read_tile(wd, k, levels) for k in kept]
            svdag = _merged(wd, resolution, size, tiles)
            bar.update()
            timings["merge"] = time.perf_counter() - t0
    finally:
        together = sampler.stop()
        remote = engine.client is not None and engine.cluster is None
        engine.close()
    summaries = [done[k] for k in sorted(done)]
    peaks = [peak_rss_mb()] + worker_peaks
    timings["total"] = time.perf_counter() - t_start
    bricks = None
    if keep:  # the tile's own grid is the whole grid
        bricks = next(iter(in_memory.values()))[1] if in_memory else Bricks.empty(resolution)
    return TiledBuild(
        svdag=svdag,
        num_voxels=int(sum(s["voxels"] for s in summaries)),
        svo_levels=_svo_levels(resolution, size, summaries),
        tile_resolution=size,
        tiles_total=len(todo),
        tiles_reused=reused,
        timings_s=timings,
        # remote workers report their own peaks (summed: an upper bound); local ones are sampled together
        peak_rss_mb=sum(peaks) if remote else max(together, peaks[0]),
        process_peaks_mb=peaks,
        kind="scene" if name is not None else "mesh",
        bricks=bricks,
        dashboard=engine.dashboard,
    )


class _StoredArrays(Sequence):
    """Arrays of a finished tile, memory-mapped from its folder each time one is asked for: the
    merge takes one level of every tile at a time, and reads each tile's rows once, into the
    level's array."""

    def __init__(self, folder: Path, names: list[str]):
        self.folder, self.names = folder, names

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, i):
        return np.load(self.folder / f"{self.names[i]}.npy", mmap_mode="r")


def _read_tile(wd: Path, index: int, levels: int) -> TileDAG:
    folder = tile_folder(str(wd), index)
    names = _level_names(levels)
    leaves = np.load(folder / f"{names[0]}.npy", mmap_mode="r")
    nodes, times = _StoredArrays(folder, names[1:]), _StoredArrays(folder, _time_names(levels))
    return TileDAG(index, 1 << (levels + 2), leaves, nodes, times)  # type: ignore[arg-type]


def stored_svdag(work_dir: str | Path, resolution: int) -> SVDAG | None:
    """The merged SVDAG that a finished run kept in ``work_dir/svdag``, or None."""
    folder = Path(work_dir) / "svdag"
    if not (folder / "summary.json").exists():
        return None
    arrays = _load_arrays(folder, _level_names(root_level(resolution) - 2))
    return SVDAG(resolution, arrays[0], tuple(arrays[1:]))


def _merged(wd: Path | None, resolution: int, size: int, tiles: list[TileDAG]) -> SVDAG:
    """The merged SVDAG, read back from ``svdag/`` when a previous run finished it."""
    if wd is not None and (svdag := stored_svdag(wd, resolution)) is not None:
        return svdag
    svdag = merge_tiles(resolution, size, tiles)
    if wd is not None:
        _save_arrays(
            wd / "svdag",
            dict(zip(_level_names(root_level(resolution) - 2), (svdag.leaves, *svdag.nodes), strict=True)),
            {"levels": svdag.level_counts()},
        )
    return svdag


def _svo_levels(resolution: int, size: int, summaries: list[dict]) -> list[int]:
    """SVO items per level 2..root from the tiles' own counts and the tiles' keys above them."""
    top, t = root_level(resolution), root_level(size)
    within = np.zeros(t - 1, np.int64)
    for s in summaries:
        if s["bricks"]:
            within += np.asarray(s["svo_levels"], np.int64)
    keys = np.array([s["index"] for s in summaries if s["bricks"]], np.uint64)
    above = []
    for _ in range(t, top):
        keys = sorted_distinct(keys >> np.uint64(3))
        above.append(int(keys.shape[0]))
    counts = [int(c) for c in within] + above
    return counts if summaries else svo_level_counts(Bricks(resolution, np.zeros(0, np.uint64), np.zeros(0, np.uint64)))


def _read_whole(source, resolution, separability, tile_resolution, progress) -> TiledBuild:
    """An ``.svo`` file (its DAG, in file order) or a voxel array, read in this process. An
    ``.svo`` file whose DAG is already its SVDAG (:func:`tsvdag.dag.is_reduced`, as the authors'
    files are) serves as the SVDAG, its counts from the DAG (:func:`tsvdag.dag.tree_counts`),
    without expanding it to bricks and building it again (half the input stage's time and memory)."""
    t_start = time.perf_counter()
    suffix = Path(source).suffix.lower()
    if suffix in DAG_SUFFIXES:
        dag = read_svo_input(source, resolution)
        timings = {"load": time.perf_counter() - t_start}
        kind, bricks = suffix[1:], None
        t0 = time.perf_counter()
        if is_reduced(dag):
            svdag = dag
            num_voxels, svo_levels = tree_counts(dag)
            timings["svdag"] = time.perf_counter() - t0  # the stage that gives the SVDAG: checking it is one
        else:
            bricks = expand(dag)
            timings["decode_input"] = time.perf_counter() - t0
    else:
        loaded = load_input(source, resolution, separability, progress)
        timings, kind, bricks, dag = dict(loaded.timings_s), loaded.kind, loaded.bricks, None
    if tile_resolution is not None:
        check_tile_size((dag if bricks is None else bricks).resolution, tile_resolution)
    if bricks is not None:
        t0 = time.perf_counter()
        svdag = build_svdag(bricks, progress)
        timings["svdag"] = time.perf_counter() - t0
        num_voxels, svo_levels = bricks.num_voxels, svo_level_counts(bricks)
    timings["total"] = time.perf_counter() - t_start
    peak = peak_rss_mb()
    return TiledBuild(
        svdag=svdag,
        num_voxels=num_voxels,
        svo_levels=svo_levels,
        tile_resolution=svdag.resolution,
        tiles_total=1,
        tiles_reused=0,
        timings_s=timings,
        peak_rss_mb=peak,
        process_peaks_mb=[peak],
        kind=kind,
        bricks=bricks,
        input_dag=dag,
    )
