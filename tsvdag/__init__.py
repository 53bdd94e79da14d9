"""tsvdag: Transform-Aware Sparse Voxel DAGs (Molenaar & Eisemann, PACMCGIT 8(1), 2025) in JAX/numpy.

The public API: voxelize meshes, read and write voxel structures, build DAGs, decode and verify.

>>> import tsvdag
>>> v, f = tsvdag.make_scene("gyroid")
>>> bricks = tsvdag.voxelize_mesh(v, f, resolution=128)
>>> dag = tsvdag.build_svdag(bricks)
>>> tsvdag.expand(dag).equals(bricks)
True
>>> tsdag = tsvdag.build_dag(bricks, "SA")          # transform-aware DAG over the 48 cube symmetries
>>> tsvdag.decode(tsdag).equals(bricks)
True
"""

from tsvdag.bricks import Bricks, check_resolution
from tsvdag.dag import EMPTY, SVDAG, build_svdag, expand
from tsvdag.errors import TsvdagInputError
from tsvdag.inputs import load_input
from tsvdag.meshio import load_mesh
from tsvdag.methods import METHODS, build_dag, decode, make_group
from tsvdag.scenes import make_scene
from tsvdag.stats import structure_stats
from tsvdag.svo_io import read_svo, write_svo
from tsvdag.transform_dag import TransformDAG
from tsvdag.verify import verify
from tsvdag.voxelize import fit_to_grid, voxelize_mesh, voxelize_triangles

__all__ = [
    "Bricks",
    "EMPTY",
    "METHODS",
    "SVDAG",
    "TransformDAG",
    "TsvdagInputError",
    "build_dag",
    "build_svdag",
    "check_resolution",
    "decode",
    "expand",
    "fit_to_grid",
    "load_input",
    "load_mesh",
    "make_group",
    "make_scene",
    "read_svo",
    "structure_stats",
    "verify",
    "voxelize_mesh",
    "voxelize_triangles",
    "write_svo",
]
__version__ = "0.1.0"
