"""Arrays shared with Dask workers through a folder: written once by the driver, memory-mapped by
every task that reads them (the translation search's items and index, §4.2).

A :class:`DirStore` pickles as its path, so a task sent to a remote worker carries a few bytes;
the worker maps each array once (a per-process cache) and the pages are shared by every worker
process of a machine. The folder must be on a file system the workers see, as the tiled build's
work dir (:mod:`tsvdag.pipeline`). Files are written under a temporary name and renamed, so a
reader never sees half an array; a name is never rewritten with other contents (the index gets a
new version name when it shrinks).
"""

from __future__ import annotations

import os
import re
import uuid
from pathlib import Path

import numpy as np

_MAPPED: dict[tuple[str, str], tuple[str, np.ndarray]] = {}  # (folder, family) -> (name, array)


def _family(name: str) -> str:
    """``keys12`` -> ``keys``: versions of one array replace each other in the cache."""
    return re.sub(r"\d+$", "", name)


class DirStore:
    """Arrays by name as ``.npy`` files in ``folder``."""

    def __init__(self, folder: str | Path):
        self.folder = str(folder)
        Path(self.folder).mkdir(parents=True, exist_ok=True)

    def __reduce__(self):
        return (DirStore, (self.folder,))

    def _path(self, name: str) -> Path:
        return Path(self.folder) / f"{name}.npy"

    def put(self, name: str, array: np.ndarray) -> None:
        tmp = Path(self.folder) / f".{name}-{uuid.uuid4().hex}.npy"
        np.save(tmp, np.ascontiguousarray(array))
        os.replace(tmp, self._path(name))
        _MAPPED.pop((self.folder, _family(name)), None)

    def get(self, name: str) -> np.ndarray:
        key = (self.folder, _family(name))
        held = _MAPPED.get(key)
        if held is None or held[0] != name:
            held = (name, np.load(self._path(name), mmap_mode="r"))
            _MAPPED[key] = held
        return held[1]

    def drop(self, name: str) -> None:
        _MAPPED.pop((self.folder, _family(name)), None)
        self._path(name).unlink(missing_ok=True)

    def has(self, name: str) -> bool:
        return self._path(name).exists()
