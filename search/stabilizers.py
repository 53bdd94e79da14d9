"""Invariance of the items of a level under a transform group (§3.3: an item's stabilizer), the
structure the search kernels produce and the builders store."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stabilizers:
    """Invariance of the items of one level: item k is unchanged by the group elements
    ``sets[ids[k]]`` (sorted int32 element indices; a level has few distinct stabilizers).

    ids: int32 (n,); sets: tuple of int32 (size,) arrays.
    """

    ids: np.ndarray
    sets: tuple[np.ndarray, ...]

    @staticmethod
    def from_masks(masks: np.ndarray) -> Stabilizers:
        """From bool (n, |G|) membership masks."""
        uniq, ids = np.unique(np.packbits(masks, axis=1), axis=0, return_inverse=True)
        sets = tuple(np.flatnonzero(np.unpackbits(u)[: masks.shape[1]]).astype(np.int32) for u in uniq)
        return Stabilizers(ids.astype(np.int32).ravel(), sets)

    def sizes(self) -> np.ndarray:
        """Stabilizer order of each item, int64 (n,)."""
        return np.array([len(s) for s in self.sets], np.int64)[self.ids]

    def per_element(self, order: int) -> np.ndarray:
        """How many items each element leaves unchanged, int64 (order,)."""
        weight = np.bincount(self.ids, minlength=len(self.sets))
        out = np.zeros(order, np.int64)
        for members, w in zip(self.sets, weight, strict=True):  # few distinct stabilizers
            out[members] += w
        return out
