"""The exceptions hazardval raises on purpose: one hierarchy, each error carrying its remedy as data.

- :class:`HazardvalError`: the base of every error the package raises on purpose. The command
  line prints it as one line (``str(error)``, then ``error.remedy`` when there is one) and exits
  with status 2; any other exception is a bug and keeps its traceback.
- :class:`InputError` (also a :class:`ValueError`): a bad parameter, named with what is allowed.
- :class:`OutputError` (also an :class:`OSError`): a file or folder that cannot be read or written
  safely (not a regular file, locked, damaged, a full disk).
- :class:`ClusterError` (also a :class:`ConnectionError`): a Dask scheduler that cannot be reached,
  does not answer, or has no workers.
- :class:`BuildError`: a notebook, book or PDF build that failed.

Messages quote the user's input through :func:`shown`: at most ~80 characters of it.
"""

from __future__ import annotations

#: The most characters of a user's input an error message quotes (:func:`shown`).
SHOWN_WIDTH = 80


def shown(value, width: int = SHOWN_WIDTH) -> str:
    """``repr(value)`` as an error message quotes it: on one line, at most ``width`` characters (a longer
    one keeps its start and its end around ``...``), so that a huge label or number never floods a line."""
    try:
        text = repr(value)
    except ValueError:  # an int of more digits than Python converts
        text = f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
    text = text.replace("\n", " ")
    if len(text) <= width:
        return text
    tail = max(width // 4, 1)
    return f"{text[:width - tail - 3]}...{text[-tail:]}"


class HazardvalError(Exception):
    """An error hazardval raises on purpose, said in one line; ``remedy`` says what to do, or is None."""

    def __init__(self, message: str = "", *args, remedy: str | None = None):
        super().__init__(message, *args)
        self.remedy = remedy

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""

    def one_line(self) -> str:
        """The message and, when there is one, its remedy, as the command line prints them."""
        return f"{self}; {self.remedy}" if self.remedy else str(self)


class InputError(HazardvalError, ValueError):
    """A bad input: the message names the parameter and what is allowed."""


class OutputError(HazardvalError, OSError):
    """A path that cannot be read or written safely: locked, not a regular file, damaged, or a full disk."""


class ClusterError(HazardvalError, ConnectionError):
    """A Dask scheduler that is unreachable, does not answer within the timeout, or has no workers."""


class BuildError(HazardvalError):
    """A notebook, the HTML book or the PDF failed to build."""
