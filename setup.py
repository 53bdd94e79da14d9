"""Builds the ahead-of-time kernels (tsvdag/kernels.py): numba.pycc compiles the voxelizer's
and the encoder's numba kernels into the extension ``tsvdag._kernels``, so a cold command
neither imports numba nor loads JIT code. Everything else is in pyproject.toml. Without numba's
pycc (or if the compile fails) the package installs without the extension and runs the same
kernels through numba's JIT."""

import sys
from pathlib import Path

from setuptools import setup
from setuptools.errors import CompileError

sys.path.insert(0, str(Path(__file__).parent))


def extensions():
    try:
        from tsvdag.kernels import build_extension

        ext = build_extension()
    except Exception as e:  # no pycc in this numba: the JIT serves the same kernels
        print(f"tsvdag: ahead-of-time kernels not built ({type(e).__name__}: {e}); the JIT serves", file=sys.stderr)
        return []
    # a failed compile leaves the JIT path, not a failed install: setuptools skips an optional
    # extension on a CompileError, and pycc raises numba's own errors
    ext.optional = True
    prepare = ext._prepare_object_files

    def guarded(build_ext):
        try:
            prepare(build_ext)
        except Exception as e:
            raise CompileError(f"tsvdag: ahead-of-time kernels not built ({type(e).__name__}: {e})") from e

    ext._prepare_object_files = guarded
    return [ext]


setup(ext_modules=extensions())
