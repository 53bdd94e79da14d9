"""Vectorised canonicalisation, invariance bitmasks and matching kernels (paper §3.4, §4).

Planned (issues: transform groups and vectorised search; translation matching).
"""

__all__: list[str] = []
