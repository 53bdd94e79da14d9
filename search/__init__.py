"""Kernels of the search (paper §3.3–§4.2), vectorised numpy and compiled numba
(:mod:`search.level_kernels`, :mod:`search.window_hash`, served by :mod:`search.compiled`):
canonical forms of a level under a group (:mod:`search.canonical`, :mod:`search.symmetric` for
all 8!), item stabilizers (:mod:`search.stabilizers`), the 2³ byte tables (:mod:`search.bytes`),
group elements applied to leaves (:mod:`search.transform_ops`), the cube transforms as
coordinate maps of r³ grids (:mod:`search.cube_maps`) and the translation search
(:mod:`search.window_hash`: compiled kernels; :mod:`search.window_keys`: keys and hash
weights; :mod:`search.parent_search`: a level's index and query waves). Imports only
:mod:`groups`; the builders that use these kernels live in :mod:`tsvdag`.
"""

__all__: list[str] = []
