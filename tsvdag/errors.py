"""The one exception type that user-facing code raises for bad input.

``TsvdagInputError`` is :class:`groups.InputError`, defined in the lowest layer so that the
groups package needs nothing from this one and its :class:`groups.GroupError` is caught as a
``TsvdagInputError`` too. The CLI prints ``error: <message>`` on one line and exits with
status 2; library users catch it like any ``ValueError``.
"""

from groups import InputError as TsvdagInputError

__all__ = ["TsvdagInputError"]
