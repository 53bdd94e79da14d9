"""The DAG construction methods by name, one entry point for the CLI, scripts and notebooks.

``svdag`` (Kämpe et al. 2013, no transforms), ``ssvdag-original`` / ``ssvdag`` (Villanueva et
al. 2016 with the 3-bit / fixed 7-bit invariance, §3.4), and the transform-aware DAGs of the
paper over a group: ``S`` (mirrors), ``A`` (axis permutations), ``SA`` (both, the 48 cube
symmetries), ``SA+T`` (S+A and destructive translations at levels 2..4, §4.2), ``all`` (all 8!
octant permutations), or any researcher-defined group.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from groups import PermutationGroup, as_group, named_group, parse_elements
from tsvdag.bricks import Bricks
from tsvdag.dag import SVDAG, build_svdag, expand, require_3d
from tsvdag.decoding import decode_encoded
from tsvdag.encoding import Encoded
from tsvdag.errors import TsvdagInputError
from tsvdag.transform_dag import TransformDAG, build_transform_dag, expand_transform_dag

if TYPE_CHECKING:
    from tsvdag.translation_search import SearchOptions

GROUP_METHODS = {"S": "S", "A": "A", "SA": "SA", "all": "all"}
METHODS = ("svdag", "ssvdag-original", "ssvdag", "S", "A", "SA", "SA+T", "all", "group")


def make_group(generators: str | None = None, elements: str | None = None, name: str | None = None):
    """A researcher-defined group from the CLI: a group name (``--group``: a named group such as
    "affine", or a subgroup name such as "SA:4.2"), or the syntax "E1;E2;..." (cube id 0..47 or
    p0,...,p7) of its generators or of all its elements."""
    if sum(bool(x) for x in (generators, elements, name)) > 1:
        raise TsvdagInputError("give one of --group, --group-generators or --group-elements")
    if name:
        return named_group(name)
    if generators:
        return PermutationGroup.from_generators(parse_elements(generators), name="custom")
    if elements:
        return PermutationGroup.from_elements(parse_elements(elements), name="custom")
    raise TsvdagInputError("method 'group' needs --group, --group-generators or --group-elements")


def build_dag(
    source: Bricks | SVDAG,
    method: str = "svdag",
    group=None,
    translation_level: int = 4,
    progress: bool = False,
    search: SearchOptions | None = None,
):
    """Build the structure of ``method`` for a voxel set or an SVDAG (whose node order is kept:
    the original SSVDAG and the translations depend on it). ``translation_level`` (2, 3 or 4)
    is the highest level searched for translations by ``SA+T``; ``search``: where and how the
    translation levels run (:class:`tsvdag.translation_search.SearchOptions`); ``progress``
    shows one bar per stage on stderr.

    Returns an :class:`SVDAG` for ``svdag``, else a :class:`TransformDAG`. ``group`` (a
    :class:`groups.PermutationGroup`, a group name such as ``"affine"`` or ``"SA:4.2"``, or a
    list of its elements as ``--group-elements`` takes them) overrides ``method`` with the
    transform-aware DAG over it; with ``SA+T`` it is the group whose transforms the
    translations combine with (a subgroup of the 48 cube transforms).
    """
    if group is not None:
        group = as_group(group)
    if method == "SA+T":
        # the translation search's compiled kernels (numba) load only for SA+T
        from tsvdag.translation_dag import build_translation_dag

        return build_translation_dag(source, translation_level, progress, group, search)
    if group is not None:
        return build_transform_dag(source, group, progress)
    if method not in METHODS or method == "group":
        raise TsvdagInputError(f"unknown method {method!r}; choose one of {', '.join(METHODS[:-1])}")
    svdag = build_svdag(source, progress) if isinstance(source, Bricks) else source
    if method == "svdag":
        return svdag if isinstance(source, Bricks) else build_svdag(expand(source), progress)
    if method.startswith("ssvdag"):
        from tsvdag.ssvdag import build_ssvdag

        return build_ssvdag(svdag, extended=method == "ssvdag", progress=progress)
    return build_transform_dag(svdag, named_group(GROUP_METHODS[method]), progress)


def decode(structure: SVDAG | TransformDAG | Encoded, progress: bool = False) -> Bricks:
    """Voxel set of any structure built here, or of an encoded one (:mod:`tsvdag.decoding`;
    ``progress``: a bar over its levels)."""
    require_3d(structure, "decode")
    if isinstance(structure, Encoded):
        return decode_encoded(structure, progress)
    if isinstance(structure, TransformDAG):
        if structure.translation_level:
            from tsvdag.translation_dag import resolve_translations

            structure = resolve_translations(structure)
        return expand_transform_dag(structure)
    return expand(structure)
