"""The named transform groups of the paper (§3.3) and the CLI syntax for custom subsets.

3D, on the 8 octants: "identity" (1), "S" (8 mirrors, perm_id 0), "A" (6 axis permutations,
sym 0), "SA" (all 48 cube transforms), "rotations" (the 24 with determinant +1), "all" (the
8! = 40320 permutations of the octants). 2D, on the 4 quadrants: "square:identity" (1),
"square:S" (4), "square:A" (2), "square:SA" (8), "square:all" (24).

The overgroups of S+A among the octant permutations, seeing octant i as the vector
v = (x, y, z) of its bits in F₂³ (S+A = the maps v ↦ Pv + s, P a permutation matrix):
"affine111" (192: v ↦ Pv + s with P ∈ GL(3,2) fixing (1,1,1)), "affine" (AGL(3,2), 1344:
every affine map v ↦ Pv + s, P ∈ GL(3,2)), "alternating" (A8, 20160: the even permutations),
and "all" (S8), so SA ⊂ affine111 ⊂ affine ⊂ alternating ⊂ all. Aliases: "S+A" for "SA",
"AGL(3,2)" for "affine", "A8" for "alternating", "S8" for "all".

Subgroups by name: ``"SA:4.2"`` is the subgroup of that name in :func:`groups.subgroups` of
a named group ("SA", "square:SA", ...): every one of them can be asked for wherever a group
name is taken.

CLI elements: ``"E1;E2;..."``, each a cube transform id 0..47 or an 8-permutation written
``p0,p1,...,p7``; e.g. ``"0;1;2,0,1,3,4,5,6,7"``.
"""

from __future__ import annotations

import re
from functools import cache

import numpy as np

from groups._cube import CUBE_PERMS, SQUARE_PERMS, cube_determinant
from groups._errors import GroupError
from groups._group import PermutationGroup
from groups._perm import factorial, lehmer_unrank
from groups._subgroups import subgroups

_CUBE_IDS = {
    "identity": [0],
    "S": list(range(8)),
    "A": list(range(0, 48, 8)),
    "SA": list(range(48)),
    "rotations": [int(i) for i in np.flatnonzero(cube_determinant(np.arange(48)) == 1)],
}
_SQUARE_IDS = {"identity": [0], "S": list(range(4)), "A": [0, 4], "SA": list(range(8))}
_ALIASES = {"S+A": "SA", "square:S+A": "square:SA", "AGL(3,2)": "affine", "A8": "alternating", "S8": "all"}


def _octant_map(f) -> tuple[int, ...]:
    """The octant permutation i -> f(i) of a map of the octant bits."""
    return tuple(f(i) for i in range(8))


# Generators over SA (cube ids 1: mirror x, 8: swap y z, 24: cycle the axes, which generate SA):
# a transvection fixing (1,1,1) (z += x + y) gives affine111; a shear (y += x) gives AGL(3,2);
# a 3-cycle of octants (AGL(3,2) is maximal in A8) gives A8.
_TRANSVECTION_111 = _octant_map(lambda i: i ^ (((i ^ i >> 1) & 1) << 2))
_SHEAR = _octant_map(lambda i: i ^ ((i & 1) << 1))
_THREE_CYCLE = (1, 2, 0, 3, 4, 5, 6, 7)
_OVERGROUP_GENERATORS = {
    "affine111": [1, 8, 24, _TRANSVECTION_111],
    "affine": [1, 8, 24, _SHEAR],
    "alternating": [1, 8, 24, _SHEAR, _THREE_CYCLE],
}

GROUP_NAMES = (
    *_CUBE_IDS,
    *_OVERGROUP_GENERATORS,
    "all",
    *(f"square:{k}" for k in _SQUARE_IDS),
    "square:all",
)


def named_group(name: str) -> PermutationGroup:
    """One of the named groups (``GROUP_NAMES``, or an alias: "S+A", "AGL(3,2)", "A8", "S8"), built once."""
    if not isinstance(name, str):
        raise GroupError(f"a transform group name must be a string, got {name!r}")
    return _named_group(_ALIASES.get(name, name))


@cache  # functools.lru_cache(maxsize=None): one object per group, so tables are built once
def _named_group(key: str) -> PermutationGroup:
    if key == "all":
        return PermutationGroup._trusted(lehmer_unrank(np.arange(factorial(8)), 8), "all")
    if key == "square:all":
        return PermutationGroup._trusted(lehmer_unrank(np.arange(factorial(4)), 4), "square:all")
    if key in _OVERGROUP_GENERATORS:
        return PermutationGroup.from_generators(_OVERGROUP_GENERATORS[key], name=key)
    if key in _CUBE_IDS:
        return PermutationGroup.from_elements(CUBE_PERMS[_CUBE_IDS[key]], n=8, name=key)
    if key.startswith("square:") and key[7:] in _SQUARE_IDS:
        return PermutationGroup.from_elements(SQUARE_PERMS[_SQUARE_IDS[key[7:]]], n=4, name=key)
    parent, _, tail = key.rpartition(":")
    if parent and re.fullmatch(r"\d+\.\d+", tail):
        return _subgroup(named_group(parent), key)
    raise GroupError(
        f"unknown transform group {key!r}: valid names are {', '.join(GROUP_NAMES)}, "
        "or a subgroup name such as SA:4.2 (tsvdag subgroups SA)"
    )


def _subgroup(parent: PermutationGroup, key: str) -> PermutationGroup:
    for sub in _subgroups_of(parent):
        if sub.name == key:
            return sub
    raise GroupError(f"{parent.name} has no subgroup {key!r}: `tsvdag subgroups {parent.name}` lists them")


@cache
def _subgroups_of(parent: PermutationGroup):
    return subgroups(parent)


def as_group(value, n: int = 8) -> PermutationGroup:
    """A group from what a Python caller may pass as ``group=``: a :class:`PermutationGroup`, a
    name (:func:`named_group`), or the group's elements (ids or permutation rows, as a list or
    as ``--group-elements`` writes them, ``"0;1;8"``; checked by
    :meth:`PermutationGroup.from_elements`, with its message)."""
    if isinstance(value, PermutationGroup):
        return value
    if isinstance(value, str):
        if re.fullmatch(r"[\d\s,;]+", value):  # no group name is digits alone
            return PermutationGroup.from_elements(parse_elements(value, n), n=n, name="custom")
        return named_group(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return PermutationGroup.from_elements(value, n=n, name="custom")
    raise GroupError(f"group= takes a PermutationGroup, a group name or a list of elements, got {type(value).__name__}")


def parse_elements(text: str, n: int = 8) -> list[int | tuple[int, ...]]:
    """Parse ``"E1;E2;..."``: each element a transform id or a permutation ``p0,...,p{n-1}``.

    Ids are cube transform ids 0..47 for n = 8 (square ids 0..7 for n = 4). Empty tokens (a
    trailing ``;``) are skipped; anything else malformed raises GroupError naming the token.
    The result feeds :meth:`PermutationGroup.from_elements` or ``from_generators``.
    """
    if not isinstance(text, str):
        raise GroupError(f"group elements must be given as text, got {type(text).__name__}")
    num_ids = {8: 48, 4: 8}.get(n)
    out: list[int | tuple[int, ...]] = []
    for raw in text.split(";"):
        token = raw.strip()
        if not token:
            continue
        parts = [p.strip() for p in token.split(",")]
        try:
            values = [int(p, 10) for p in parts]
        except ValueError:
            raise GroupError(f"malformed group element {token!r}: expected integers separated by ','") from None
        if len(values) == 1 and num_ids is not None:
            if not 0 <= values[0] < num_ids:
                raise GroupError(f"malformed group element {token!r}: transform ids lie in 0..{num_ids - 1}")
            out.append(values[0])
        elif len(values) != n or sorted(values) != list(range(n)):
            raise GroupError(f"malformed group element {token!r}: not a permutation of 0..{n - 1}")
        else:
            out.append(tuple(values))
    if not out:
        raise GroupError(f"no group elements in {text!r}: expected e.g. '0;1;2,0,1,3,4,5,6,7'")
    return out
