"""Jitted stack-based DAG traversal and path tracer (paper §5.3, §6.4).

Planned (issue: jitted ray tracing of every format on CPU and GPU).
"""

__all__: list[str] = []
