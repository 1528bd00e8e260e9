"""Writing result files safely: atomic replacement and early checks of an output path."""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from ..errors import HazardvalError


def atomic_write(path, write) -> None:
    """``write(temporary name)`` next to ``path``, then rename it over ``path``.

    A reader never sees a half-written file and the temporary file is removed on any
    failure. The temporary file is created with mode ``0o666`` so that the process umask
    applies as for any new file (the umask itself is never changed: sweeps run threads).
    """
    path = Path(path)
    temporary = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
    os.close(os.open(temporary, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    try:
        write(str(temporary))
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def check_writable(out) -> Path:
    """Fail before any work when ``out`` cannot be written."""
    out = Path(out)
    parent = out.parent
    if not parent.is_dir():
        raise HazardvalError(f"out must be in an existing folder; {parent} is not an existing folder")
    if out.is_dir():
        raise HazardvalError(f"out must be a file path; {out} is a folder")
    probe = parent / f".{out.name}.{uuid.uuid4().hex[:12]}.probe"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
    except OSError as error:
        raise HazardvalError(f"out must be writable; cannot write in {parent} ({error.strerror})") from None
    probe.unlink()
    return out
