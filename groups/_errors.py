"""The error the groups package raises for a subset that is not a group, or any malformed input."""

from __future__ import annotations

from tsvdag.errors import TsvdagInputError


class GroupError(TsvdagInputError):
    """Invalid group input: the message names the offending element, token or name."""
