"""Permutation groups over the 8 octants (S, A, S+A, all 8!, researcher-defined subsets).

Planned (issue: transform groups and vectorised search, paper §3.3–§4.1): closure and inverse
checks, composition tables, cube transform ids ``sym | perm<<3``, Lehmer ranks for 8!.
"""

__all__: list[str] = []
