"""Exact losslessness check: decode a structure and compare with the voxels it came from."""

from __future__ import annotations

from tsvdag.bricks import Bricks
from tsvdag.dag import SVDAG, expand


def verify(dag: SVDAG, bricks: Bricks) -> bool:
    """True iff ``dag`` decodes to exactly the voxel set ``bricks`` (same resolution)."""
    return expand(dag).equals(bricks)
