"""Progress that stays readable: a bar on a terminal, plain lines in a log.

A ``tqdm`` bar redraws its line with carriage returns; written to a file or a pipe (a CI
log, ``nohup``) that becomes one garbled line per refresh. :func:`progress` gives a bar
only when the stream is a terminal and otherwise :class:`LogProgress`, which prints a
complete line every tenth of the work (and at least every minute).
"""

from __future__ import annotations

import sys
import time


class LogProgress:
    """The ``update``/``close``/``set_postfix_str`` subset of a tqdm bar, as plain lines."""

    def __init__(self, total, *, desc="", unit="it", stream=None, every=0.1, seconds=60.0):
        self.total, self.desc, self.unit = total, desc, unit
        self.stream = stream or sys.stderr
        self.n = 0
        self.start = time.monotonic()
        self._every, self._seconds = every, seconds
        self._next_fraction = every
        self._last = self.start
        self._closed = False

    def update(self, n=1):
        self.n += n
        now = time.monotonic()
        fraction = self.n / self.total if self.total else 1.0
        if fraction >= self._next_fraction or now - self._last >= self._seconds:
            self._line(now)
            while self._next_fraction <= fraction:
                self._next_fraction += self._every

    def set_postfix_str(self, text):
        pass

    def _line(self, now):
        self._last = now
        elapsed = now - self.start
        done = self.n / self.total if self.total else 1.0
        left = f", ~{elapsed / done - elapsed:.1f} s left" if 0 < done < 1 else ""
        print(f"{self.desc}: {self.n:,}/{self.total:,} {self.unit}s ({done:.0%}), {elapsed:.1f} s elapsed{left}",
              file=self.stream, flush=True)

    def close(self):
        if not self._closed and self.n and self._last == self.start:
            self._line(time.monotonic())  # short jobs still say that they finished
        self._closed = True


class _Silent:
    n = 0

    def update(self, n=1):
        pass

    def set_postfix_str(self, text):
        pass

    def close(self):
        pass


def progress(total, *, enabled=True, desc="", unit="it", stream=None):
    """A progress reporter: a tqdm bar on a terminal, :class:`LogProgress` lines otherwise.

    Parameters
    ----------
    total : int
    enabled : bool, default True
        False: report nothing.
    desc, unit : str
    stream : file, optional
        Default ``sys.stderr``.
    """
    if not enabled:
        return _Silent()
    stream = stream or sys.stderr
    if getattr(stream, "isatty", lambda: False)():
        from tqdm import tqdm

        return tqdm(total=total, unit=unit, desc=desc, file=stream, smoothing=0.1, dynamic_ncols=True)
    return LogProgress(total, desc=desc, unit=unit, stream=stream)
