"""Lookup tables of the 256 possible 2³ bytes under a group (§3.3): canonical form, the
transform that produces each byte from it, and its invariance mask."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from search.distinct_rows import sorted_distinct


@dataclass(frozen=True)
class ByteTable:
    """canonical: uint8 (256,) smallest image of each byte; transform: int32 (256,) element
    index T with byte = T(canonical); invariant: bool (256, |G|) byte's stabilizer."""

    canonical: np.ndarray
    transform: np.ndarray
    invariant: np.ndarray

    @property
    def num_classes(self) -> int:
        return int(sorted_distinct(self.canonical).shape[0])


def byte_table(group) -> ByteTable:
    """Byte tables of ``group`` (8 slots): 256 classes with no transforms, 22 under S+A, 9
    under all 8! (DESIGN §3)."""
    images = group.byte_images().T  # (256, |G|): image of byte b under element g
    g_star = images.argmin(axis=1)
    canonical = images[np.arange(256), g_star].astype(np.uint8)
    return ByteTable(canonical, group.inverse[g_star].astype(np.int32), images == np.arange(256)[:, None])
