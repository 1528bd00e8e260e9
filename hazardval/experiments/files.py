"""Writing result files safely.

:func:`check_writable` refuses, before any work, an output that cannot be written or is not
a regular file (``/dev/null``, a FIFO, a symbolic link, a folder: writing "through" it would
replace a device or a link); :func:`atomic_write` never shows a reader a half-written file
and turns a full disk or another I/O error into one line (:class:`WriteError`);
:func:`output_lock` makes a second run onto the same output stop at once instead of racing.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import stat
import tempfile
from pathlib import Path

from ..errors import InputError, OutputError


class WriteError(OutputError):
    """A file could not be written (disk full, I/O error, permissions); nothing was left behind."""


class LockedError(OutputError):
    """Another process holds the lock of an output."""


_KINDS = {stat.S_IFREG: None, stat.S_IFLNK: "a symbolic link", stat.S_IFDIR: "a folder", stat.S_IFIFO: "a FIFO",
          stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device", stat.S_IFSOCK: "a socket"}


def sha256_of(path) -> str:
    """The hex SHA-256 of the file at ``path``, read in chunks."""
    with Path(path).open("rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


def describe(path) -> str | None:
    """What ``path`` is when it is not a regular file (``"a FIFO"``...), or None.

    None also for a path that does not exist. The path itself is inspected, never the
    target of a symbolic link.
    """
    try:
        kind = stat.S_IFMT(os.lstat(path).st_mode)
    except FileNotFoundError:
        return None
    return _KINDS.get(kind, "not a regular file")


def check_regular(path, name="out") -> Path:
    """``path`` must be a regular file or a new path (one-line error otherwise)."""
    path = Path(path)
    kind = describe(path)
    if kind is not None:
        raise OutputError(f"{name} must be a regular file or a new path; {path} is {kind}")
    return path


def check_writable(out, name="out") -> Path:
    """Fail before any work when ``out`` cannot be written or is not a regular file."""
    if str(out).strip() == "":
        raise InputError(f"{name} must be a file path; got an empty one")
    out = Path(out)
    parent = out.parent
    if not parent.is_dir():
        raise OutputError(f"{name} must be in an existing folder; {parent} is not an existing folder")
    check_regular(out, name)
    try:
        with tempfile.NamedTemporaryFile(dir=parent, prefix=f".{out.name}.", suffix=".probe"):
            pass
    except OSError as error:
        raise OutputError(f"{name} must be writable; cannot write in {parent} ({error.strerror or error})") from None
    return out


def atomic_write(path, data) -> None:
    """Write ``data`` to ``path`` atomically.

    A new hidden file in the target's folder is filled, flushed to disk and renamed over
    the target (``os.replace``), then the folder is flushed too: a reader sees the old file
    or the complete new one, never a part. The new file keeps the mode of the file it
    replaces (a 0444 output stays read-only: its owner chose that); a new file gets the
    usual ``0666 & ~umask``.

    Parameters
    ----------
    path : path-like
        The target; it must be a regular file or a new path, checked again just before
        the rename.
    data : bytes-like or callable
        The bytes to write, or (for writers that need a file name) a callable
        ``data(temporary name)`` that writes the file itself.

    Raises
    ------
    WriteError
        On a full disk (space or inodes) or any other I/O error; no temporary file is left.
    """
    path = Path(path)
    check_regular(path)
    temporary = None
    try:
        try:
            mode = stat.S_IMODE(os.stat(path).st_mode)
        except FileNotFoundError:
            mode = None  # os.open applies the umask to 0o666
        name = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
        fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        temporary = name
        with open(fd, "wb") as handle:
            if mode is not None:
                os.fchmod(fd, mode)
            if not callable(data):
                handle.write(data)
        if callable(data):
            data(temporary)
        with open(temporary, "rb+") as handle:
            os.fsync(handle.fileno())
        check_regular(path)
        os.replace(temporary, path)
        temporary = None
        with contextlib.suppress(OSError):  # the rename is durable only once the folder is flushed too
            folder = os.open(path.parent, os.O_RDONLY)
            try:
                os.fsync(folder)
            finally:
                os.close(folder)
    except OSError as error:
        raise WriteError(f"could not write {path}: {error.strerror or error}; nothing was written") from None
    finally:
        if temporary is not None:
            with contextlib.suppress(OSError):
                os.unlink(temporary)


def remove_stale_temporaries(path) -> None:
    """Remove the hidden temporary files a killed writer of ``path`` left (``.NAME.*.tmp``).

    Call it only while holding :func:`output_lock` of ``path``: then no live writer owns them.
    """
    path = Path(path)
    for leftover in path.parent.glob(f".{path.name}.*.tmp"):
        if describe(leftover) is None:  # a regular file
            leftover.unlink(missing_ok=True)


def lock_path(path) -> Path:
    """The lock file of an output: ``.NAME.lock`` beside it."""
    path = Path(path)
    return path.parent / f".{path.name}.lock"


@contextlib.contextmanager
def output_lock(path, name="out"):
    """Hold the lock of the output ``path`` (a ``filelock`` lock file beside it).

    Fails at once, with one line, when another process holds it. The lock file is
    removed when the lock is released; one left by a killed process is not held (the
    operating system releases the lock with the process) and is simply reused.

    Raises
    ------
    LockedError
    """
    from filelock import FileLock, Timeout

    where = lock_path(path)
    check_regular(where, f"the lock file of {name}")
    lock = FileLock(str(where), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise LockedError(f"{name} {path} is in use by another hazardval process (it holds the lock {where}); "
                          "wait for it to finish or choose another output") from None
    except OSError as error:
        raise WriteError(f"could not create the lock file {where}: {error.strerror or error}") from None
    try:
        yield where
    finally:
        # Unlink while holding the lock: a process that opened the old file retries on a new one.
        with contextlib.suppress(OSError):
            where.unlink()
        lock.release()
