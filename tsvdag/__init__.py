"""tsvdag: Transform-Aware Sparse Voxel DAGs (Molenaar & Eisemann, PACMCGIT 8(1), 2025) in JAX/numpy.

The public API: voxelize meshes, read and write voxel structures, build DAGs of any method,
encode them (§5), write and read ``.tsvdag`` files, decode, query voxels and verify.
Ray tracing is the ``render`` package (``render.render``), which builds on this one. The 2D
(quadtree) variant of the paper's figures: ``build_quad_svdag``, ``build_quad_ssvdag`` and
``build_quad_transform_dag`` on a bool (R, R) grid (:mod:`tsvdag.quadtree`); the 3D-only
functions refuse its structures by name.

>>> import tsvdag
>>> v, f = tsvdag.make_scene("gyroid")
>>> bricks = tsvdag.voxelize_mesh(v, f, resolution=128)
>>> dag = tsvdag.build_svdag(bricks)
>>> tsvdag.expand(dag).equals(bricks)
True
>>> tsdag = tsvdag.build_dag(bricks, "SA")          # transform-aware DAG over the 48 cube symmetries
>>> tsvdag.decode(tsdag).equals(bricks)
True
>>> enc = tsvdag.encode(tsdag, "tables+huffman")     # the paper's 16-bit encoding
>>> tsvdag.verify(enc, bricks) and bool(tsvdag.query(enc, bricks.to_voxels()[:10]).all())
True
"""

from importlib import import_module

import search.compiled

# Each public name and the module that defines it. Names load on first use, so that a command
# pays only for what it touches: `tsvdag build x.svo` never imports numba (the voxelizer's JIT),
# dask or trimesh, and only query/render import JAX (~0.5 s).
_HOMES = {
    "Bricks": "tsvdag.bricks",
    "build_dag": "tsvdag.methods",
    "build_quad_ssvdag": "tsvdag.quadtree",
    "build_quad_svdag": "tsvdag.quadtree",
    "build_quad_transform_dag": "tsvdag.quadtree",
    "build_svdag": "tsvdag.dag",
    "check_resolution": "tsvdag.bricks",
    "CONFIGS": "tsvdag.encoding",
    "decode": "tsvdag.methods",
    "EMPTY": "tsvdag.dag",
    "encode": "tsvdag.encoding",
    "encode_many": "tsvdag.encoding",
    "Encoded": "tsvdag.encoding",
    "encoded_sizes": "tsvdag.stats",
    "EncodedLevel": "tsvdag.encoding",
    "expand": "tsvdag.dag",
    "expand_quad_svdag": "tsvdag.quadtree",
    "expand_quad_transform_dag": "tsvdag.quadtree",
    "fit_to_grid": "tsvdag.voxelize",
    "load_input": "tsvdag.inputs",
    "load_mesh": "tsvdag.meshio",
    "make_group": "tsvdag.methods",
    "make_scene": "tsvdag.scenes",
    "METHODS": "tsvdag.methods",
    "PointerFormat": "tsvdag.pointer_format",
    "QuadDAG": "tsvdag.quadtree",
    "query": "tsvdag.random_access",
    "read_svo": "tsvdag.svo_io",
    "read_tsvdag": "tsvdag.fileformat",
    "structure_stats": "tsvdag.stats",
    "SVDAG": "tsvdag.dag",
    "TransformDAG": "tsvdag.transform_dag",
    "TsvdagInputError": "tsvdag.errors",
    "verify": "tsvdag.verification",
    "voxelize_mesh": "tsvdag.voxelize",
    "voxelize_triangles": "tsvdag.voxelize",
    "write_svo": "tsvdag.svo_io",
    "write_tsvdag": "tsvdag.fileformat",
}

__all__ = sorted(_HOMES)
__version__ = "0.1.0"


def _search_kernel(name: str):
    """The search's compiled kernels, from this library's ahead-of-time build (:mod:`tsvdag.kernels`)."""
    from tsvdag.kernels import kernel

    return kernel(name)


search.compiled.use_loader(_search_kernel)


def __getattr__(name: str):
    if name in _HOMES:
        value = getattr(import_module(_HOMES[name]), name)
        globals()[name] = value  # later lookups skip this hook
        return value
    raise AttributeError(f"module 'tsvdag' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
