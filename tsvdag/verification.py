"""Exact losslessness check: decode a structure and compare with the voxels it came from.

Every kind is checked the same way (DESIGN §1: any structure must decode to exactly the voxel
set it was built from): an :class:`~tsvdag.dag.SVDAG`, a
:class:`~tsvdag.transform_dag.TransformDAG` of any method (S, A, SA, all 8!, a custom group,
SSVDAG, S+A+T with translations) and an :class:`~tsvdag.encoding.Encoded` structure. Before
decoding, the arrays of a DAG are checked to be well formed (shapes, child indices, transform
indices and offsets in range), so that a corrupted structure is reported, not an IndexError.
"""

from __future__ import annotations

import numpy as np

from tsvdag import morton
from tsvdag.bricks import Bricks, check_resolution, root_level
from tsvdag.dag import EMPTY, SVDAG, require_3d
from tsvdag.decoding import decode_encoded
from tsvdag.encoding import Encoded
from tsvdag.errors import TsvdagInputError
from tsvdag.methods import decode
from tsvdag.transform_dag import TransformDAG


def verify(structure: SVDAG | TransformDAG | Encoded, bricks: Bricks) -> bool:
    """True iff ``structure`` decodes to exactly the voxel set ``bricks`` (same resolution)."""
    return mismatch(structure, bricks) is None


def mismatch(structure: SVDAG | TransformDAG | Encoded, bricks: Bricks) -> str | None:
    """None when ``structure`` decodes to exactly ``bricks``; else a one-line description of
    the first problem found: a malformed structure, or the first brick that differs."""
    require_3d(structure, "verify")
    if isinstance(structure, Encoded):
        try:
            decoded = decode_encoded(structure)
        except IndexError as e:  # a word offset, leaf or table index outside its array
            return f"the encoded structure does not decode: {e}"
    elif isinstance(structure, SVDAG | TransformDAG):
        if problem := malformed(structure):
            return problem
        decoded = decode(structure)
    else:
        raise TsvdagInputError(
            f"cannot verify a {type(structure).__name__}: expected an SVDAG, TransformDAG or Encoded"
        )
    return _difference(decoded, bricks)


def malformed(structure: SVDAG | TransformDAG) -> str | None:
    """None when the arrays of a DAG fit together; else what is wrong: the resolution, the
    number of levels, a single root, (n, 8) child rows with indices into the level below (or
    EMPTY), and for a TransformDAG transform indices of its group and offsets within
    [-(2^L-1), 2^L-1] at child levels L <= its translation level (0 above)."""
    try:
        top = root_level(check_resolution(structure.resolution))
    except TsvdagInputError as e:
        return str(e)
    rows_of = structure.nodes if isinstance(structure, SVDAG) else structure.child_item
    if len(rows_of) != top - 2:
        return f"{len(rows_of)} node levels for resolution {structure.resolution} (expected {top - 2})"
    counts = [int(structure.leaves.shape[0])] + [int(r.shape[0]) for r in rows_of]
    if counts[-1] != 1:
        return f"the root level {top} holds {counts[-1]} items (expected 1)"
    for li, rows in enumerate(rows_of):
        level = li + 3
        if rows.ndim != 2 or rows.shape[1] != 8:
            return f"level {level}: child rows have shape {rows.shape} (expected (n, 8))"
        bad = (rows != EMPTY) & ((rows < 0) | (rows >= counts[li]))
        if bad.any():
            node, slot = np.argwhere(bad)[0]
            return f"level {level}: node {node} child {slot} points to item {rows[node, slot]} of {counts[li]}"
    if isinstance(structure, TransformDAG):
        return _malformed_transforms(structure, top)
    return None


def _malformed_transforms(dag: TransformDAG, top: int) -> str | None:
    """The transform and offset part of :func:`malformed`."""
    order = dag.group.order
    if not 0 <= int(dag.root_transform) < order:
        return f"root transform {dag.root_transform} is not an element of the group (order {order})"
    if len(dag.child_transform) != top - 2:
        return f"{len(dag.child_transform)} transform levels for {top - 2} node levels"
    for li, (rows, t) in enumerate(zip(dag.child_item, dag.child_transform, strict=True)):
        level = li + 3
        if t.shape != rows.shape:
            return f"level {level}: transforms have shape {t.shape}, child rows {rows.shape}"
        bad = (rows != EMPTY) & ((t < 0) | (t >= order))
        if bad.any():
            node, slot = np.argwhere(bad)[0]
            return f"level {level}: node {node} child {slot} has transform {t[node, slot]} (group order {order})"
    if dag.translation is None:
        return None if not dag.translation_level else "translation_level is set but there are no offsets"
    if len(dag.translation) != top - 2:
        return f"{len(dag.translation)} offset levels for {top - 2} node levels"
    for li, (rows, off) in enumerate(zip(dag.child_item, dag.translation, strict=True)):
        level, child_level = li + 3, li + 2
        if off.shape != rows.shape + (3,):
            return f"level {level}: offsets have shape {off.shape} (expected {rows.shape + (3,)})"
        limit = (1 << child_level) - 1 if child_level <= dag.translation_level else 0
        bad = (rows != EMPTY)[..., None] & (np.abs(off.astype(np.int64)) > limit)
        if bad.any():
            node, slot, _ = np.argwhere(bad)[0]
            return f"level {level}: node {node} child {slot} has offset {off[node, slot].tolist()} (limit {limit})"
    return None


def _difference(decoded: Bricks, bricks: Bricks) -> str | None:
    """None when the voxel sets are equal; else the first difference, in words."""
    if decoded.resolution != bricks.resolution:
        return f"decodes at resolution {decoded.resolution}, the voxel set has {bricks.resolution}"
    if decoded.equals(bricks):
        return None
    only = np.setxor1d(decoded.keys, bricks.keys)
    if only.size:
        key = only[0]
        where = "decoded structure" if np.isin(key, decoded.keys) else "voxel set"
        corner = (morton.decode(np.array([key], np.uint64))[0] << 2).tolist()
        return f"the 4³ brick at {corner} is occupied only in the {where}"
    i = int(np.flatnonzero(decoded.masks != bricks.masks)[0])
    corner = (morton.decode(decoded.keys[i : i + 1])[0] << 2).tolist()
    differ = int(np.bitwise_count(decoded.masks[i] ^ bricks.masks[i]))
    return f"the 4³ brick at {corner} differs in {differ} voxels"
