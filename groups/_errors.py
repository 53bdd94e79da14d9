"""The errors of bad input, defined here at the bottom of the stack (groups imports no other
package of the project) so that every layer above raises and catches the same base class."""

from __future__ import annotations


class InputError(ValueError):
    """Input that cannot be processed: the message names the problem and the file.

    Re-exported as :class:`tsvdag.errors.TsvdagInputError`: the CLI prints ``error: <message>``
    on one line and exits with status 2; library users catch it like any ``ValueError``.
    """


class GroupError(InputError):
    """Invalid group input: the message names the offending element, token or name."""
