"""The compiled kernels of a cold command, built ahead of time by the install.

Numba kernels sit on every build's path: the voxelizer's triangle tests and brick merge
(:func:`tsvdag.voxel_kernel.emit_voxels`, :func:`tsvdag.voxel_kernel.merge_bricks`), the
encoder's replay of ``std::sort`` (:func:`tsvdag._stdsort.std_sort`) and the translation
search's (:mod:`search.window_hash`). Through numba's JIT a cold process pays for them before
any work: ~0.5 s to import numba (which imports scipy) and ~65 MiB, then per kernel ~0.1 s and
memory to load it from numba's cache (the translation search's four: 1.2 s and ~75 MiB). So
``pip install`` compiles them ahead of time into the extension module ``tsvdag._kernels``
(``numba.pycc``, driven by ``setup.py`` through :func:`build_extension`), from the same Python
source, and :func:`kernel` hands out that build when it was made from the source on disk: the
extension carries a hash of the kernel modules (:func:`source_hash`). An edited kernel, a
checkout without a build, or ``TSVDAG_JIT=1`` get numba's JIT of the same function instead,
with the same results.

The ahead-of-time functions release the GIL while they run, as the JIT ones do (``nogil``), so
that threads voxelize tiles side by side: pycc has no such option, so the build compiles its
exports with numba's ``release_gil`` flag set (:func:`_nogil_exports`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
from importlib import import_module
from pathlib import Path

_ENTRIES = {"u4": "u4[::1]", "i8": "i8[::1]"}  # the translation index's entry types
_SEARCH = "search.window_hash"
# name -> (module holding the numba source, pycc signature); ``f__tag`` is the export of f for one
# signature (the translation index's entries are uint32 or int64)
KERNELS = {
    "emit_voxels": (
        "tsvdag.voxel_kernel",
        "UniTuple(i8, 3)(f4[:, ::1], f4[:, :, ::1], f4[:, ::1], f4[:, ::1], i8[::1], i8[::1], i8, i8[::1], "
        "i8[::1], i8[::1], i8, b1, i8[::1], u8[::1], u8[::1], u8[::1], u8[::1])",
    ),
    "merge_bricks": (
        "tsvdag.voxel_kernel",
        "i8(i8[::1], u8[::1], u8[::1], u8[::1], u8[::1], u8[::1], u8[::1], u8[::1], u8[::1])",
    ),
    "std_sort": ("tsvdag._stdsort", "void(i8[::1], i8[::1], i8)"),
    "class_min": ("tsvdag.build_kernels", "u8[:, ::1](i4[::1], u8[:, ::1], i8)"),
    "sorted_row_seeds": ("tsvdag.build_kernels", "u8[::1](i8[:, ::1], i8[::1], b1)"),
    "radix_order": ("tsvdag.build_kernels", "i8[::1](u8[::1], i8[::1])"),
    "parent_rows": (
        "tsvdag.build_kernels",
        "Tuple((u8[::1], i4[:, ::1], u8[:, ::1]))(u8[::1], i4[::1], u8[:, ::1], i8)",
    ),
    "emit_symvox": (
        "tsvdag.symvox_kernel",
        "UniTuple(i8, 2)(f8[:, :, ::1], i8[::1], f8[:, ::1], f8[::1], i8, i8, i8[::1], i8, "
        "u8[::1], u8[::1], u8[::1], u8[::1])",
    ),
    "distinct_rows": ("search.level_kernels", "Tuple((i8[::1], i4[::1]))(u8[:, ::1])"),
    "smallest_images": (
        "search.level_kernels",
        "void(u1[::1], i8[::1], i8[::1], i8[::1], i8[::1], i8[::1], i4[::1], i4[::1], i8[::1], i8[::1], i4[::1], "
        "i4[::1], i8[::1], i8[:, ::1], i4[::1], u1[:, ::1])",
    ),
    "item_stats": (_SEARCH, "Tuple((i4[::1], u1[:, ::1], u1[:, ::1]))(u8[:, ::1], i8[:, ::1])"),
    "best_verified": (
        _SEARCH,
        "Tuple((i4[::1], i8[::1], i4[::1]))(u8[:, ::1], i4[::1], i8[::1], i8[:, ::1], i4[::1], i8)",
    ),
}
for _tag, _e in _ENTRIES.items():
    KERNELS[f"table_keys__{_tag}"] = (
        _SEARCH,
        f"void(u8[:, ::1], i8, i8, i8[:, ::1], u1[:, ::1], u1[:, ::1], b1[::1], u8[:, ::1], i8, u8[::1], {_e})",
    )
    KERNELS[f"compact_index__{_tag}"] = (_SEARCH, f"i8(u8[::1], {_e}, b1[::1], i8)")
    KERNELS[f"sort_index__{_tag}"] = (_SEARCH, f"void(u8[::1], {_e})")
    KERNELS[f"query__{_tag}"] = (
        _SEARCH,
        "UniTuple(i8, 3)(u8[:, ::1], i8, i8, i8[:, ::1], i4[::1], b1[::1], i4[::1], b1[::1], u8[:, ::1], u8[:, ::1], "
        f"i8, u8[::1], {_e}, i8[::1], i8, i4[::1], i8[::1], i8)",
    )
# every file whose text the kernels are compiled from, from the project root (the tables they
# read as constants included)
SOURCES = (
    "tsvdag/voxel_kernel.py", "tsvdag/symvox_kernel.py", "tsvdag/_stdsort.py", "tsvdag/build_kernels.py",
    "tsvdag/triangle_table.py", "tsvdag/kernels.py",
    "search/level_kernels.py", "search/window_hash.py", "search/window_keys.py", "search/cube_maps.py",
    "groups/_cube.py",
)  # fmt: skip
EXTENSION = "tsvdag._kernels"

_loaded: dict[str, object] = {}


def source_hash() -> int:
    """A 63-bit hash of the kernels' source files, compiled into the extension."""
    h = hashlib.sha256()
    root = Path(__file__).parents[1]
    for name in SOURCES:
        h.update((root / name).read_bytes())
    return int.from_bytes(h.digest()[:8], "little") >> 1


@functools.cache
def _ahead_of_time():
    """The extension module if it exists and was built from this source, else None (looked up
    once per process: the source hash reads the kernel files)."""
    if os.environ.get("TSVDAG_JIT"):
        return None
    try:
        module = import_module(EXTENSION)
    except (ImportError, RuntimeError):  # absent, or built against another numpy's C API
        return None
    return module if module.source_hash() == source_hash() else None


def kernel(name: str):
    """The compiled kernel ``name`` of :data:`KERNELS`: ahead of time if built from this source,
    else numba's JIT (``cache=True``: compiled once per machine)."""
    if name not in _loaded:
        aot = _ahead_of_time()
        source = aot if aot is not None else import_module(KERNELS[name][0])
        _loaded[name] = getattr(source, name if aot is not None else name.split("__")[0])
    return _loaded[name]


def compiled_ahead() -> bool:
    """Whether :func:`kernel` serves the ahead-of-time build (for statistics and tests)."""
    return _ahead_of_time() is not None


def _nogil_exports() -> None:
    """Make pycc compile its Python wrappers with the GIL released around the kernel: its
    compiler builds them from a fresh ``Flags()``, whose ``release_gil`` is what ``nogil=True``
    sets for the JIT (tests/test_kernels.py checks that Python runs while a kernel does)."""
    from numba.core.compiler import Flags
    from numba.pycc import compiler

    class NoGilFlags(Flags):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.release_gil = True

    compiler.Flags = NoGilFlags


def build_extension():
    """The setuptools Extension that compiles :data:`KERNELS` ahead of time (``setup.py``)."""
    from numba.pycc import CC

    _nogil_exports()

    cc = CC(EXTENSION.rsplit(".", 1)[1])
    cc.output_dir = str(Path(__file__).parent)
    if platform.machine().lower() in ("x86_64", "amd64"):
        # SSE4.1's roundsd turns the kernels' floor and ceil into one instruction instead of a call
        # into libm (~15 % of the voxelizer); every x86-64 CPU since 2009 has x86-64-v2
        cc.target_cpu = "x86-64-v2"
    for name, (module, signature) in KERNELS.items():
        cc.export(name, signature)(getattr(import_module(module), name.split("__")[0]).py_func)
    digest = source_hash()

    def source_hash_() -> int:
        return digest

    cc.export("source_hash", "i8()")(source_hash_)
    return cc.distutils_extension()
