"""Statistics of a built structure of any method: its per-level counts beside the SVO and
SVDAG columns of Tables 2 and 4, its group and invariance, and its encoded sizes.

Sizes follow DESIGN §5: SVO = 8 bytes per node (32-bit first-child pointer + child mask) and
8 per leaf; SVDAG32 (Kämpe et al. 2013) = 8 per leaf + 4 per node header + 4 per child pointer.
Both are baselines of the voxel set, whatever structure is measured.
"""

from __future__ import annotations

import resource
import sys
from dataclasses import dataclass

import numpy as np

from tsvdag.bricks import Bricks, root_level
from tsvdag.dag import SVDAG, build_svdag, require_3d
from tsvdag.encoding import encoded_sizes_of
from tsvdag.errors import TsvdagInputError
from tsvdag.methods import GROUP_METHODS
from tsvdag.transform_dag import TransformDAG


@dataclass(frozen=True)
class VoxelCounts:
    """What the statistics need of a voxel set that is not held whole (a tiled build):
    resolution, number of voxels, SVO items per level (level 2 .. root)."""

    resolution: int
    num_voxels: int
    svo_levels: list[int]

    @classmethod
    def of(cls, bricks: Bricks) -> VoxelCounts:
        return cls(bricks.resolution, bricks.num_voxels, svo_level_counts(bricks))


def svo_level_counts(bricks: Bricks) -> list[int]:
    """Items per level of the (unshared) SVO, index 0 = level 2, last = root (always 1)."""
    top = root_level(bricks.resolution)
    counts = []
    keys = bricks.keys
    for _ in range(2, top):
        counts.append(int(keys.shape[0]))
        parent = keys >> np.uint64(3)
        keys = parent[np.r_[True, parent[1:] != parent[:-1]]] if keys.shape[0] else keys
    return counts + [1]


def svo_bytes(svo_counts: list[int]) -> int:
    return 8 * sum(svo_counts)


def svdag32_bytes(dag: SVDAG) -> int:
    num_nodes = sum(int(n.shape[0]) for n in dag.nodes)
    return 8 * int(dag.leaves.shape[0]) + 4 * (num_nodes + dag.num_children)


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, MiB."""
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


def method_name(structure: SVDAG | TransformDAG) -> str:
    """The method a structure was most likely built with: ``svdag``, ``SA+T`` (translations),
    ``S``, ``A``, ``SA``, ``all`` by its group's name, else ``group``. An SSVDAG is over the
    group S and reads ``S``."""
    if isinstance(structure, SVDAG):
        return "svdag"
    if structure.translation_level:
        return "SA+T"
    return structure.group.name if structure.group.name in GROUP_METHODS else "group"


def structure_stats(
    bricks: Bricks | VoxelCounts, structure: SVDAG | TransformDAG, method: str | None = None, svdag: SVDAG | None = None
) -> dict:
    """The JSON-ready statistics of a built structure of any method (SVDAG, transform-aware,
    SSVDAG, S+A+T, all 8!) of the voxel set ``bricks`` (or its :class:`VoxelCounts`).

    ``levels`` / ``total_items`` are the structure's counts, ``svdag_levels`` and ``svo_levels``
    those of the plain SVDAG and SVO of the voxels, ``size_bytes`` the SVO and SVDAG32 bytes;
    the keys of :func:`method_stats` (group, invariance, translation level) follow. ``method``:
    the label (default :func:`method_name`); ``svdag``: the plain SVDAG of ``bricks`` when it is
    at hand (default: ``structure`` itself when it is an SVDAG, else built from ``bricks``).
    No encoding is run (see :func:`encoded_sizes`)."""
    require_3d(structure, "compute the statistics of")
    if structure.resolution != bricks.resolution:
        raise TsvdagInputError(
            f"the structure has resolution {structure.resolution}, the voxel set {bricks.resolution}"
        )
    if svdag is None:
        if not isinstance(structure, SVDAG) and isinstance(bricks, VoxelCounts):
            raise TsvdagInputError("statistics of a voxel set given by its counts need its SVDAG (svdag=...)")
        svdag = structure if isinstance(structure, SVDAG) else build_svdag(bricks)
    counts = bricks if isinstance(bricks, VoxelCounts) else VoxelCounts.of(bricks)
    svo = counts.svo_levels
    per_method = method_stats(structure)
    levels = per_method.pop("levels")
    return {
        "resolution": structure.resolution,
        "num_voxels": counts.num_voxels,
        "method": method_name(structure) if method is None else method,
        "levels": levels,
        "total_items": per_method.pop("total_items"),
        "svdag_levels": svdag.level_counts(),
        "svo_levels": svo,
        "svo_total_items": int(sum(svo)),
        "size_bytes": {"svo": svo_bytes(svo), "svdag32": svdag32_bytes(svdag)},
        **per_method,
    }


def size_configs(structure) -> list[str]:
    """The encodings :func:`encoded_sizes` reports for ``structure`` (DESIGN §5): the paper's
    16-bit encoding in its three configurations for any group of octant permutations (with or
    without translations), and Villanueva's SSVDAG encoding for mirror-only structures; none for
    groups of other slots (the square's)."""
    group = getattr(structure, "group", None)
    if group is not None and group.n != 8:
        return []
    configs = ["base", "tables", "tables+huffman"]
    mirrors_only = group is not None and group.id_kind == "cube" and not np.any(group.ids >> 3)
    if mirrors_only and not getattr(structure, "translation_level", 0):  # Villanueva's has no offsets
        configs.append("ssvdag")
    return configs


def encoded_sizes(structure, progress: bool = False, known: dict[str, int] | None = None) -> dict:
    """Bytes of ``structure`` under every encoding of :func:`size_configs`, keyed
    ``tdag16_base`` ... ``ssvdag``. ``known``: sizes already computed, by encoding name
    (``{"tables+huffman": 279390}``), reused instead of computing them again; ``progress``: a bar on
    stderr. The sizes are those of :func:`tsvdag.encoding.encode`, counted without laying out the
    words (:func:`tsvdag.encoding.encoded_sizes_of`)."""
    configs = size_configs(structure)
    return {_size_key(c): size for c, size in _sizes(structure, configs, progress, known or {}).items()}


def _size_key(config: str) -> str:
    """The ``size_bytes`` key of an encoding: ``tdag16_tables_huffman`` for ``tables+huffman``."""
    return config if config == "ssvdag" else f"tdag16_{config.replace('+', '_')}"


def _sizes(structure, configs: list[str], progress: bool, known: dict[str, int]) -> dict[str, int]:
    """Encoded bytes of ``structure`` per encoding in ``configs``, ``known`` ones reused."""
    sizes = dict(known)
    missing = [c for c in configs if c not in known]
    if missing:
        sizes.update(encoded_sizes_of(structure, missing, progress))
    return {c: sizes[c] for c in configs}


def method_stats(structure: SVDAG | TransformDAG) -> dict:
    """Per-level counts of the built structure, and for transform-aware DAGs the group and the
    invariance statistics (items per level with a non-trivial stabilizer; per element for
    groups of order <= 64), left out for a structure that does not track them."""
    require_3d(structure, "compute the statistics of")
    levels = structure.level_counts()
    out = {"levels": levels, "total_items": int(sum(levels))}
    if getattr(structure, "translation_level", 0):
        out["translation_level"] = int(structure.translation_level)
    group = getattr(structure, "group", None)
    if group is not None:
        out["group_order"] = int(group.order)
        out["group_name"] = group.name
        if structure.stabilizers is None:
            return out
        counts = structure.invariance_counts()
        out["invariance"] = {
            "symmetric_items": [int((s.sizes() > 1).sum()) for s in structure.stabilizers],
            **({"per_element": [c.tolist() for c in counts]} if group.order <= 64 else {}),
        }
    else:
        out["group_order"] = 1
    return out


def describe_method(stats: dict) -> str:
    """``SA (group SA, order 48)``: the method, its group and order, and for S+A+T the
    translation levels; just the name for methods without a group (svdag)."""
    method = stats["method"]
    if "group_name" not in stats:
        return method
    extra = f", translations at levels 2..{stats['translation_level']}" if stats.get("translation_level") else ""
    return f"{method} (group {stats['group_name']}, order {stats['group_order']:,}{extra})"


def format_table(stats: dict) -> str:
    """Human-readable per-level table of SVO vs. method item counts, then the sizes, timings
    and memory. The method's column is left out for ``svdag``, where it would repeat the
    SVDAG column; each column is as wide as its header, sizes are right-aligned in one column."""
    top = root_level(stats["resolution"])
    columns = [("SVO items", stats["svo_levels"]), ("SVDAG items", stats["svdag_levels"])]
    if stats["method"] != "svdag":
        columns.append((f"{stats['method']} items", stats["levels"]))
    widths = [max(14, len(name)) for name, _ in columns]
    lines = [
        f"resolution {stats['resolution']}³   voxels {stats['num_voxels']:,}   method {describe_method(stats)}",
        f"{'level':>5} " + " ".join(f"{name:>{w}}" for (name, _), w in zip(columns, widths, strict=True)),
    ]
    for i, level in enumerate(range(2, top + 1)):
        lines.append(f"{level:>5} " + " ".join(f"{c[i]:>{w},}" for (_, c), w in zip(columns, widths, strict=True)))
    lines.append(f"{'total':>5} " + " ".join(f"{sum(c):>{w},}" for (_, c), w in zip(columns, widths, strict=True)))
    lines += _size_lines(stats["size_bytes"])
    if "timings_s" in stats:
        lines.append("time  " + "  ".join(f"{k} {v:.2f}s" for k, v in stats["timings_s"].items()))
    if "peak_rss_mb" in stats:
        lines.append(f"peak memory {stats['peak_rss_mb']:.0f} MiB")
    return "\n".join(lines)


def _size_lines(sizes: dict[str, int]) -> list[str]:
    """``size NAME  BYTES bytes`` per encoding, names padded to the longest, bytes right-aligned."""
    if not sizes:
        return []
    name_w = max(len(name) for name in sizes)
    size_w = max(len(f"{size:,}") for size in sizes.values())
    return [f"size {name:<{name_w}}  {size:>{size_w},} bytes" for name, size in sizes.items()]
