"""Progress that stays readable: a tqdm bar on a terminal, plain tqdm lines in a log.

A tqdm bar redraws its line with carriage returns; written to a file or a pipe (a CI
log, ``nohup``) that becomes one garbled line per refresh, so there :func:`progress`
prints a complete line every tenth of the work instead (:class:`LineBar`).

Inside a notebook run by ``hazardval reproduce`` (the kernel's environment names the
notebook, :data:`NOTEBOOK_ENV`), progress goes to the terminal (or log) of the
``reproduce`` command, not into the page, named by notebook and cell.
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import sys

from tqdm import tqdm

#: Set by ``hazardval reproduce`` in its kernels' environment: the notebook's name.
NOTEBOOK_ENV = "HAZARDVAL_NOTEBOOK"


class LineBar(tqdm):
    """A tqdm bar that prints a complete line at each refresh (for logs)."""

    def __init__(self, *args, **kwargs):
        total = kwargs.get("total") or 0
        kwargs.setdefault("mininterval", 1.0)
        kwargs.setdefault("miniters", max(1, total // 10))
        kwargs["ascii"], kwargs["dynamic_ncols"], kwargs["leave"] = True, False, False  # no carriage returns; close() says the end
        self._printed = -1
        super().__init__(*args, **kwargs)

    def display(self, msg=None, pos=None):
        if msg is None and self.n != self._printed:  # msg: tqdm's clearing of the line
            self._printed = self.n
            self.fp.write(self.__str__().strip() + "\n")
            self.fp.flush()
        return True

    def close(self):
        if not self.disable and self.n and self.n != self._printed:
            self.display()
        self.fp = io.StringIO()  # what tqdm writes on closing: a carriage return
        super().close()


@functools.cache
def _command_stderr():
    """The command's stderr inside a kernel, opened once per process (one descriptor, not one per bar)."""
    try:
        return os.fdopen(os.dup(sys.stderr.fileno()), "w", buffering=1)
    except (OSError, ValueError, AttributeError):  # descriptors not captured (ipykernel under pytest)
        return sys.__stderr__


def progress(total, *, enabled=True, desc="", unit="it", stream=None):
    """A progress bar: tqdm on a terminal, :class:`LineBar` lines otherwise.

    Parameters
    ----------
    total : int
    enabled : bool, default True
        False: report nothing (except to a ``hazardval reproduce`` running this notebook).
    desc, unit : str
    stream : file, optional
        Default ``sys.stderr``.

    Returns
    -------
    tqdm.tqdm
    """
    shell = None
    if os.environ.get(NOTEBOOK_ENV):
        with contextlib.suppress(ImportError):
            from IPython import get_ipython

            shell = get_ipython()
    if shell is not None:
        # A kernel of ``reproduce``: ipykernel captures fd 2 into the notebook; the stream's fileno() is its
        # copy of the original one, the command's stderr.
        stream = _command_stderr()
        # The cell's number as the page shows it (ipykernel reports execution_count - 1 while it runs).
        desc = f"{os.environ[NOTEBOOK_ENV]} cell [{shell.execution_count - 1}] {desc}".strip()
    elif not enabled:
        return tqdm(total=total, disable=True)
    stream = stream or sys.stderr
    bar = tqdm if getattr(stream, "isatty", lambda: False)() else LineBar
    return bar(total=total, unit=unit, desc=desc, file=stream, smoothing=0.1)


def terminal_warning(message: str) -> None:
    """One warning line for the person running the command: inside a kernel of ``hazardval reproduce``
    on the command's stderr (named by notebook), else on this process's stderr."""
    notebook = os.environ.get(NOTEBOOK_ENV)
    stream = _command_stderr() if notebook else sys.stderr
    where = f"{notebook}: " if notebook else ""
    stream.write(f"hazardval: warning: {where}{' '.join(str(message).split())}\n")
    stream.flush()
