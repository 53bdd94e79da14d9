"""tsvdag: Transform-Aware Sparse Voxel DAGs (Molenaar & Eisemann, PACMCGIT 8(1), 2025) in JAX/numpy.

The public API: voxelize meshes, read and write voxel structures, build DAGs, decode and verify.

>>> import tsvdag
>>> v, f = tsvdag.make_scene("gyroid")
>>> bricks = tsvdag.voxelize_mesh(v, f, resolution=128)
>>> dag = tsvdag.build_svdag(bricks)
>>> tsvdag.expand(dag).equals(bricks)
True
"""

from tsvdag.bricks import Bricks, check_resolution
from tsvdag.dag import EMPTY, SVDAG, build_svdag, expand
from tsvdag.errors import TsvdagInputError
from tsvdag.inputs import load_input
from tsvdag.meshio import load_mesh
from tsvdag.scenes import make_scene
from tsvdag.stats import structure_stats
from tsvdag.svo_io import read_svo, write_svo
from tsvdag.verify import verify
from tsvdag.voxelize import fit_to_grid, voxelize_mesh, voxelize_triangles

__all__ = [
    "Bricks",
    "EMPTY",
    "SVDAG",
    "TsvdagInputError",
    "build_svdag",
    "check_resolution",
    "expand",
    "fit_to_grid",
    "load_input",
    "load_mesh",
    "make_scene",
    "read_svo",
    "structure_stats",
    "verify",
    "voxelize_mesh",
    "voxelize_triangles",
    "write_svo",
]
__version__ = "0.1.0"
