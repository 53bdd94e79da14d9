"""Our command line beside the authors' C++ tools, interleaved on the same inputs (issue 24).

    python benchmarks/bench_vs_authors.py --authors /path/to/their/build/tools [--baseline REV]
        [--authors-portable /path/to/a/second/build/tools] [--work DIR]
        [--rows NAME ...] [--repeats 3] [--out benchmarks/results/vs_authors.json]

Every row is one job a researcher runs, timed as a cold process from start to exit (wall time,
and the peak memory of the process tree: the sum over the tree, sampled every 10 ms, or the
kernel's peak of the largest process if higher), for the authors' tools (``--authors``: the
folder holding ``voxelizer/``, ``svdag_encoding/`` and ``transform_subset_comparison/`` of a
Release build, see ``../shared/authors-tools.md``; their rows are skipped without it), for this
checkout's ``tsvdag build`` with its default ``--stats`` output, and with ``--baseline REV`` for
the code of that git revision (checked out into a temporary worktree and run by this
environment's Python). Runs are interleaved (each repeat runs every row's tools in a rotating
order) and the medians reported. The per-level item counts and the 16-bit base size are checked
equal between our run and theirs in every row (an error aborts the run), and equal to the
baseline's. Our trees run with their bytecode compiled first, as an installed copy has it
(``pip install`` compiles it; an environment's ``PYTHONDONTWRITEBYTECODE`` is dropped for them).

A mesh job of the authors is two processes, their voxelizer writing an ``.svo`` and
``svdag_encoding`` reading it: its time is the sum, its memory the larger of the two.

``--authors-portable``: a second build of their tools with libmorton's portable Morton code in
place of BMI2's pdep/pext, which AMD's Zen 1 and 2 run in microcode: there their own flags
(``-mavx2 -mbmi2``, which select libmorton's BMI2 path) make their tools 4-6x slower (bunny 2048³
S+A from the .svo: 19.4 s against 3.0 s, 2026-12-25). The build: the recipe of
``../shared/authors-tools.md`` on a copy of their sources whose
``deps/libmorton/include/libmorton/morton.h`` has its three ``#if defined(__BMI2__) ||
defined(__AVX2__)`` lines turned into ``#if 0`` (nothing else uses pdep/pext; their own AVX2
code stays). The ratios are taken against the faster of the two builds, row by row.

``--work DIR``: every finished run is kept in ``DIR/runs.json`` (and the baseline's worktree in
``DIR``), so a run that was stopped resumes where it was, in the same interleaved order.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import SHARED, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MESHES = {
    "bunny": SHARED / "meshes" / "stanford_bunny_zipper.ply",
    "dragon": SHARED / "meshes" / "stanford_dragon_vrip.ply",
}
REFERENCE = SHARED / "reference"
# our method -> the flags of the authors' svdag_encoding
THEIR_FLAGS = {"svdag": [], "SA": ["--symmetry", "--axis"], "SA+T": ["--symmetry", "--axis", "--translation", "4"]}


@dataclass
class Row:
    """One job: ``source`` is a mesh name (voxelized at ``resolution``) or an ``.svo`` file of
    the references; ``bounded``: part of the issue's table (ours <= 0.8x theirs)."""

    name: str
    source: str
    resolution: int
    method: str
    bounded: bool = True
    runs: dict = field(default_factory=dict)


ROWS = [
    Row("bunny mesh -> SVDAG 2048", "bunny", 2048, "svdag"),
    Row("S+A from bunny_2048.svo", "bunny_2048.svo", 2048, "SA"),
    Row("S+A+T4 from dragon_1024.svo", "dragon_1024.svo", 1024, "SA+T"),
    Row("S+A+T4 from dragon_2048.svo", "dragon_2048.svo", 2048, "SA+T"),
    Row("bunny mesh -> SVDAG 8192", "bunny", 8192, "svdag"),
    Row("bunny mesh -> S+A 8192", "bunny", 8192, "SA"),
    Row("bunny mesh -> SVDAG 16384", "bunny", 16384, "svdag"),
    Row("bunny mesh -> S+A 16384", "bunny", 16384, "SA"),
    Row("all 8! from dragon_1024.svo", "dragon_1024.svo", 1024, "all"),
    Row("bunny mesh -> SVDAG 512", "bunny", 512, "svdag", bounded=False),
    Row("S+A from bunny_512.svo", "bunny_512.svo", 512, "SA", bounded=False),
    Row("bunny mesh -> SVDAG 1024", "bunny", 1024, "svdag", bounded=False),
    Row("S+A from bunny_1024.svo", "bunny_1024.svo", 1024, "SA", bounded=False),
]
AUTHORS = ("authors", "authors-portable")  # their tools as their flags build them, and with portable Morton codes
FLOOR = {
    "python -c 'import tsvdag'": [sys.executable, "-c", "import tsvdag"],
    "tsvdag --help": [sys.executable, "-m", "tsvdag_cli.main", "--help"],  # as our rows start it
}


def measure(cmd: list[str], cwd: Path, env: dict | None = None, log: Path | None = None) -> dict:
    """Run ``cmd`` to its end: wall seconds and peak MiB of its process tree."""
    out = open(log, "w") if log else subprocess.DEVNULL  # noqa: SIM115 (closed below)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT)
    peak = [0]
    done = threading.Event()

    def sample() -> None:
        root = psutil.Process(proc.pid)
        while not done.is_set():
            try:
                procs = [root, *root.children(recursive=True)]
                peak[0] = max(peak[0], sum(p.memory_info().rss for p in procs if p.is_running()))
            except psutil.Error:
                pass
            done.wait(0.01)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    done.set()
    sampler.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if log:
        out.close()
    if proc.returncode != 0:
        tail = log.read_text()[-2000:] if log else ""
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{tail}")
    return {"wall_s": wall, "peak_mib": max(peak[0] / 2**20, usage.ru_maxrss / 1024)}


class Authors:
    """Runs of the authors' tools; counts and base bytes from their stats and log."""

    def __init__(self, tools: Path, work: Path, label: str = "authors"):
        self.tools, self.work = tools, work / label
        self.work.mkdir(parents=True, exist_ok=True)

    def run(self, row: Row) -> dict:
        svo = REFERENCE / row.source if row.source.endswith(".svo") else None
        steps = []
        if svo is None:  # their voxelizer writes the .svo first
            svo = self.work / f"{row.source}_{row.resolution}.svo"
            exponent = row.resolution.bit_length() - 1
            cmd = [self.tools / "voxelizer" / "voxelizer", MESHES[row.source], str(exponent), "--out", svo]
            steps.append(measure(list(map(str, cmd)), self.work))
        log = self.work / "authors.log"
        if row.method == "all":
            cmd = [self.tools / "transform_subset_comparison" / "transform_subset_comparison", svo]
        else:
            cmd = [self.tools / "svdag_encoding" / "svdag_encoding", svo, *THEIR_FLAGS[row.method]]
            cmd += ["--stats", self.work / "authors.json", "--noverify"]
        steps.append(measure(list(map(str, cmd)), self.work, log=log))
        result = {
            "wall_s": sum(s["wall_s"] for s in steps),
            "peak_mib": max(s["peak_mib"] for s in steps),
            "steps_s": [s["wall_s"] for s in steps],
        }
        result |= self._outputs(row, log)
        if not row.source.endswith(".svo"):
            svo.unlink()
        return result

    def _outputs(self, row: Row, log: Path) -> dict:
        text = log.read_text()
        if row.method == "all":  # "[L] Reduced SVO nodes from A to B using all permutations"
            found = re.findall(r"\[(\d+)\] Reduced SVO (?:leaves|nodes) from \d+ to (\d+) using all permutations", text)
            return {"levels": [int(n) for _, n in sorted(found, key=lambda m: int(m[0]))]}
        stats = json.loads((self.work / "authors.json").read_text())
        levels = [lv["num_nodes"] for lv in stats["encoding_stats"]["levels"]][2:]
        size = re.findall(r"Size in bytes: (\d+)", text)
        return {"levels": levels, "base_bytes": int(size[-1]) if size else None}


class Ours:
    """Cold runs of ``tsvdag build`` from a source tree (this checkout or a baseline worktree)."""

    def __init__(self, tree: Path, work: Path, label: str):
        self.tree, self.work, self.label = tree, work, label
        self.env = dict(os.environ, PYTHONPATH=str(tree))  # the tree's packages before the installed ones
        # as an installed copy runs: pip compiles the bytecode at install (and a checkout writes it
        # on its first run), so a cold command loads it instead of compiling the sources
        self.env.pop("PYTHONDONTWRITEBYTECODE", None)
        packages = [str(tree / p) for p in ("groups", "search", "tsvdag", "render", "tsvdag_cli")]
        subprocess.run([sys.executable, "-m", "compileall", "-q", *packages], check=True, capture_output=True)

    def command(self, row: Row, stats: Path) -> list[str]:
        source = REFERENCE / row.source if row.source.endswith(".svo") else MESHES[row.source]
        cmd = [sys.executable, "-m", "tsvdag_cli.main", "build", str(source), "--method", row.method]
        if not row.source.endswith(".svo"):
            cmd += ["--resolution", str(row.resolution)]
        return cmd + ["--stats", str(stats), "--quiet"]

    def run(self, row: Row) -> dict:
        stats = self.work / f"{self.label}.json"
        result = measure(self.command(row, stats), self.tree, self.env, log=self.work / f"{self.label}.log")
        s = json.loads(stats.read_text())
        result |= {"levels": s["levels"], "base_bytes": s["size_bytes"].get("tdag16_base")}
        result["timings_s"] = s.get("timings_s")
        return result


def baseline_tree(rev: str, work: Path) -> Path:
    """A worktree of ``rev`` with its ahead-of-time kernels left out (the JIT serves them)."""
    tree = work / f"baseline-{rev}"
    if not (tree / ".git").exists():  # (a resumed run keeps its worktree)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], check=True)
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], check=True, capture_output=True
        )
    return tree


def check_equal(row: Row, runs: dict) -> None:
    """Counts and base bytes equal across the tools of a row (the authors' 8! tool prints no size)."""
    ours = runs["ours"][-1]
    for tool, results in runs.items():
        got = results[-1]
        if got["levels"] != ours["levels"]:
            raise SystemExit(f"{row.name}: {tool} counts {got['levels']} != ours {ours['levels']}")
        if got.get("base_bytes") is not None and got["base_bytes"] != ours["base_bytes"]:
            raise SystemExit(f"{row.name}: {tool} base bytes {got['base_bytes']} != ours {ours['base_bytes']}")


def floor_runs(repeats: int, work: Path, env: dict) -> dict:
    out = {}
    for name, cmd in FLOOR.items():
        runs = [measure(cmd, work, env) for _ in range(repeats)]
        out[name] = {
            "wall_s": statistics.median(r["wall_s"] for r in runs),
            "peak_mib": max(r["peak_mib"] for r in runs),
        }
    return out


def summarise(row: Row) -> dict:
    entry = {"row": row.name, "bounded": row.bounded, "source": row.source, "resolution": row.resolution}
    entry["method"] = row.method
    for tool, results in row.runs.items():
        entry[tool] = {
            "wall_s": statistics.median(r["wall_s"] for r in results),
            "peak_mib": statistics.median(r["peak_mib"] for r in results),
            "runs": results,
        }
    entry["levels"] = row.runs["ours"][-1]["levels"]
    entry["base_bytes"] = row.runs["ours"][-1]["base_bytes"]
    builds = [t for t in AUTHORS if t in entry]
    if builds:  # against their faster build on this machine
        best = min(builds, key=lambda t: entry[t]["wall_s"])
        entry["authors_best"] = best
        for tool in ("ours", "baseline"):
            if tool in entry:
                entry[f"{tool}_time_ratio"] = entry[tool]["wall_s"] / entry[best]["wall_s"]
                entry[f"{tool}_memory_ratio"] = entry[tool]["peak_mib"] / entry[best]["peak_mib"]
    return entry


def table(entries: list[dict]) -> str:
    lines = [
        "| job | authors (their flags) | authors (portable Morton) | ours | ours ÷ faster authors (time, memory) "
        "| baseline |",
        "|---|---|---|---|---|---|",
    ]

    def cell(e, tool):
        return f"{e[tool]['wall_s']:.2f} s, {e[tool]['peak_mib']:.0f} MiB" if tool in e else "–"

    for e in entries:
        ratio = f"{e['ours_time_ratio']:.2f}, {e['ours_memory_ratio']:.2f}" if "ours_time_ratio" in e else "–"
        their = " | ".join(cell(e, t) for t in AUTHORS)
        lines.append(f"| {e['row']} | {their} | {cell(e, 'ours')} | {ratio} | {cell(e, 'baseline')} |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--authors", type=Path, help="the authors' build/tools folder (their rows are skipped without it)")
    p.add_argument("--authors-portable", type=Path, help="a second build of their tools (module docstring)")
    p.add_argument("--baseline", help="a git revision run beside this checkout, e.g. 8f81ff4")
    p.add_argument("--rows", nargs="*", help="row names (substrings) to run; default all")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--work", type=Path, help="keep finished runs here and resume from them")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "vs_authors.json"))
    args = p.parse_args()
    rows = [r for r in ROWS if not args.rows or any(s in r.name for s in args.rows)]
    if not MESHES["bunny"].exists():
        raise SystemExit(f"{SHARED}: the shared meshes and references are needed")
    with tempfile.TemporaryDirectory(prefix="vs-authors-") as tmp:
        work = args.work.resolve() if args.work else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        kept = work / "runs.json"
        done = json.loads(kept.read_text()) if kept.exists() else {}
        tools = {"ours": Ours(ROOT, work, "ours")}
        for name, folder in (("authors", args.authors), ("authors-portable", args.authors_portable)):
            if folder:
                tools[name] = Authors(folder.resolve(), work, name)
        if args.baseline:
            tools["baseline"] = Ours(baseline_tree(args.baseline, work), work, "baseline")
        try:
            for repeat in range(args.repeats):
                for i, row in enumerate(rows):
                    names = list(tools)
                    k = (repeat + i) % len(names)  # rotate who runs first
                    for name in names[k:] + names[:k]:
                        runs = row.runs.setdefault(name, [])
                        previous = done.get(row.name, {}).get(name, [])
                        last = previous[repeat] if len(previous) > repeat else tools[name].run(row)
                        runs.append(last)
                        done.setdefault(row.name, {})[name] = runs
                        kept.write_text(json.dumps(done))
                        took = f"{last['wall_s']:.2f} s, {last['peak_mib']:.0f} MiB"
                        print(f"[{repeat + 1}/{args.repeats}] {row.name}: {name} {took}", flush=True)
                    check_equal(row, row.runs)
            floor = floor_runs(args.repeats, work, tools["ours"].env)
        finally:
            if args.baseline and not args.work:
                subprocess.run(
                    ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tools["baseline"].tree)], check=False
                )
    entries = [summarise(r) for r in rows]
    print(table(entries))
    for name, f in floor.items():
        print(f"floor: {name}: {f['wall_s']:.2f} s, {f['peak_mib']:.0f} MiB")
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    write_results(
        args.out,
        "vs_authors",
        entries,
        date=time.strftime("%Y-%m-%d"),
        commit=commit.stdout.strip(),
        baseline=args.baseline,
        repeats=args.repeats,
        cpus=os.cpu_count(),
        floor=floor,
    )


if __name__ == "__main__":
    main()
