"""Applying group elements to stored items: leaves (uint64 4³ masks) with one element each."""

from __future__ import annotations

import numpy as np


def transform_leaves(group, leaves: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Apply element ``elements[k]`` to leaf ``leaves[k]``: uint64 (k,), int (k,) -> uint64 (k,).

    A leaf is 8 bytes, byte j = octant j (DESIGN §2); element π moves byte j to position π[j]
    and maps the byte itself voxel by voxel with the same π.
    """
    leaves = np.ascontiguousarray(leaves, dtype=np.uint64)
    elements = np.asarray(elements, dtype=np.int64)
    bytes_in = leaves.astype("<u8").view(np.uint8).reshape(-1, 8)  # byte j = bits 8j..8j+7
    mapped = group.byte_images()[elements[:, None], bytes_in]  # (k, 8)
    out = np.zeros_like(bytes_in)
    rows = np.arange(leaves.shape[0])[:, None]
    out[rows, group.perms[elements].astype(np.int64)] = mapped
    return out.reshape(-1).view("<u8").astype(np.uint64)
