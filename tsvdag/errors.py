"""The one exception type that user-facing code raises for bad input."""


class TsvdagInputError(ValueError):
    """Input that cannot be processed: the message names the problem and the file.

    The CLI prints ``error: <message>`` on one line and exits with status 2; library users
    catch it like any ``ValueError``.
    """
