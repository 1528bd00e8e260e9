"""The exceptions hazardval raises on purpose: one hierarchy, each error carrying its remedy as data.

- :class:`HazardvalError`: the base of every error the package raises on purpose, a
  :class:`click.ClickException`: the command line prints it as one line (:meth:`~HazardvalError.show`:
  the message's first line, then its remedy when there is one) and exits with status 2; any other
  exception is a bug and keeps its traceback.
- :class:`InputError` (also a :class:`ValueError`): a bad parameter, named with what is allowed.
- :class:`OutputError` (also an :class:`OSError`): a file or folder that cannot be read or written
  safely (not a regular file, locked, damaged, a full disk).
- :class:`ClusterError` (also a :class:`ConnectionError`): a Dask scheduler that cannot be reached,
  does not answer, or has no workers.
- :class:`BuildError`: a notebook, book or PDF build that failed.

Messages quote the user's input through :func:`shown`: at most ~80 characters of it.
"""

from __future__ import annotations

import click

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


class HazardvalError(click.ClickException):
    """An error hazardval raises on purpose, said in one line; ``remedy`` says what to do, or is None.

    A ``cli_remedy`` attribute, when an error sets one, is the remedy as the command line says it.
    """

    #: The command line's exit status for every error hazardval raises on purpose.
    exit_code = 2

    def __init__(self, message: str = "", *args, remedy: str | None = None):
        super().__init__(message)
        self.args = (message, *args)
        self.remedy = remedy

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""

    def one_line(self) -> str:
        """The message and, when there is one, its remedy, as the command line prints them."""
        return f"{self}; {self.remedy}" if self.remedy else str(self)

    def show(self, file=None) -> None:
        """Print the message's first line and the command line's remedy as one ``hazardval: error:`` line
        (what the command line does with every error hazardval raises on purpose)."""
        first = str(self).splitlines()[0] if str(self) else ""
        remedy = getattr(self, "cli_remedy", None) or self.remedy
        click.echo(f"hazardval: error: {first}; {remedy}" if remedy else f"hazardval: error: {first}",
                   file=file, err=file is None)


class InputError(HazardvalError, ValueError):
    """A bad input: the message names the parameter and what is allowed."""


class OutputError(HazardvalError, OSError):
    """A path that cannot be read or written safely: locked, not a regular file, damaged, or a full disk."""


class ClusterError(HazardvalError, ConnectionError):
    """A Dask scheduler that is unreachable, does not answer within the timeout, or has no workers."""


class BuildError(HazardvalError):
    """A notebook, the HTML book or the PDF failed to build."""

    def show(self, file=None) -> None:
        """The one line, then the rest of the message (the build's warnings and the tail of its log)."""
        super().show(file)
        click.echo(str(self).strip().partition("\n")[2], file=file, err=file is None)
