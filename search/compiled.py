"""Where the search's compiled kernels come from.

The kernels are numba source in this package (:mod:`search.level_kernels`); the install
compiles them ahead of time with the library's other kernels, which :mod:`tsvdag` owns
(:mod:`tsvdag.kernels`). The search sits below the library, so the library hands its loader
down when it is imported (:func:`use_loader`); without one (the search used on its own) a
kernel is numba's JIT of the same source, with the same results.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module

_SOURCE = "search.level_kernels"
_loader: Callable[[str], Callable] | None = None


def use_loader(loader: Callable[[str], Callable] | None) -> None:
    """Serve :func:`kernel` from ``loader`` (name -> compiled kernel); None: numba's JIT."""
    global _loader
    _loader = loader


def kernel(name: str) -> Callable:
    """The compiled kernel ``name`` of :mod:`search.level_kernels`."""
    if _loader is not None:
        return _loader(name)
    return getattr(import_module(_SOURCE), name)
