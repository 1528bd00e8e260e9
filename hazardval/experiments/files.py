"""Writing result files safely.

* :func:`check_writable` refuses, before any work, an output that cannot be written or
  that is not a regular file (``/dev/null``, a FIFO, a symbolic link, a folder): writing
  "through" such a path would replace a device or a link instead of making a file.
* :func:`atomic_write` writes bytes into an unnamed file of the target's folder
  (``O_TMPFILE`` on Linux) and gives it the target's name only once it is complete, so a
  reader never sees a half-written file and a process killed while writing leaves
  nothing behind. Where ``O_TMPFILE`` is unavailable a hidden ``.NAME.*.tmp`` file is
  used, removed on any error and by :func:`remove_stale_temporaries` on the next run.
* Disk-full and other I/O errors become one-line :class:`WriteError` messages; space is
  reserved with ``posix_fallocate`` before writing, so a full disk is found before any
  byte is written.
* :func:`output_lock` holds a lock on an output for the whole of a run, so a second run
  onto the same output stops at once with a clear message instead of racing the first.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import uuid
from pathlib import Path

from ..errors import OutputError

#: errno values of ``posix_fallocate`` that mean "not supported here" (then plain writes).
_NO_FALLOCATE = {errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS, getattr(errno, "ENOTSUP", errno.EOPNOTSUPP)}


#: Unnamed files (``O_TMPFILE``) need Linux and ``/proc`` to be given a name afterwards.
_UNNAMED_FILES = hasattr(os, "O_TMPFILE") and os.path.isdir("/proc/self/fd")


class WriteError(OutputError):
    """A file could not be written (disk full, I/O error, permissions); nothing was left behind."""


class LockedError(OutputError):
    """Another process holds the lock of an output."""


def describe(path) -> str | None:
    """What ``path`` is when it is not a regular file (``"a FIFO"``...), or None.

    None also for a path that does not exist. The path itself is inspected, never the
    target of a symbolic link.
    """
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    for test, kind in ((stat.S_ISREG, None), (stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def check_regular(path, name="out") -> Path:
    """``path`` must be a regular file or a new path (one-line error otherwise)."""
    path = Path(path)
    kind = describe(path)
    if kind is not None:
        raise OutputError(f"{name} must be a regular file or a new path; {path} is {kind}")
    return path


def check_writable(out, name="out") -> Path:
    """Fail before any work when ``out`` cannot be written or is not a regular file."""
    out = Path(out)
    parent = out.parent
    if not parent.is_dir():
        raise OutputError(f"{name} must be in an existing folder; {parent} is not an existing folder")
    check_regular(out, name)
    probe = parent / f".{out.name}.{uuid.uuid4().hex[:12]}.probe"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
    except OSError as error:
        raise OutputError(f"{name} must be writable; cannot write in {parent} ({error.strerror})") from None
    probe.unlink()
    return out


def atomic_write(path, data) -> None:
    """Write ``data`` to ``path`` atomically.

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
        On a full disk or any other I/O error; no temporary file is left behind.
    """
    path = Path(path)
    check_regular(path)
    try:
        if callable(data):
            _write_named(path, data)
        elif _UNNAMED_FILES:
            _write_unnamed(path, memoryview(data).cast("B"))
        else:  # pragma: no cover - not Linux
            _write_named(path, lambda name: _write_into(name, memoryview(data).cast("B")))
    except OSError as error:
        raise WriteError(f"could not write {path}: {error.strerror or error}; nothing was written") from None


def _write_unnamed(path: Path, view) -> None:
    folder = path.parent
    device = os.stat(folder).st_dev
    if device in _NO_UNNAMED:
        _write_named(path, lambda name: _write_into(name, view))
        return
    try:
        fd = os.open(folder, os.O_TMPFILE | os.O_WRONLY, 0o666)
    except OSError as error:
        if error.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
            raise
        _NO_UNNAMED.add(device)  # a filesystem without O_TMPFILE
        _write_named(path, lambda name: _write_into(name, view))
        return
    temporary = None
    try:
        _fill(fd, view)
        # The complete unnamed file gets a hidden name for an instant, then the target's.
        temporary = folder / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
        if not _link_unnamed(fd, temporary):
            temporary = None
            _NO_UNNAMED.add(device)
            _write_named(path, lambda name: _write_into(name, view))
            return
        check_regular(path)
        os.replace(temporary, path)
        temporary = None
        _sync_folder(folder)
    finally:
        os.close(fd)
        if temporary is not None:
            temporary.unlink(missing_ok=True)


#: Devices where an unnamed file cannot be given a name (then named temporaries are used).
_NO_UNNAMED: set = set()


def _link_unnamed(fd: int, name: Path) -> bool:
    """Give the ``O_TMPFILE`` file ``fd`` the name ``name``; False where the system refuses."""
    try:
        os.link(f"/proc/self/fd/{fd}", name, follow_symlinks=True)
        return True
    except OSError:
        pass
    try:  # linkat(fd, "", ..., AT_EMPTY_PATH): works where /proc links do not (needs privileges before Linux 6.10)
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        AT_FDCWD, AT_EMPTY_PATH = -100, 0x1000
        return libc.linkat(fd, b"", AT_FDCWD, os.fsencode(name), AT_EMPTY_PATH) == 0
    except (OSError, AttributeError):  # pragma: no cover - no libc linkat
        return False


def _write_named(path: Path, write) -> None:
    temporary = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
    # Mode 0o666: the process umask applies as for any new file (the umask itself is
    # never changed: sweeps run threads).
    os.close(os.open(temporary, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    try:
        write(str(temporary))
        check_regular(path)
        os.replace(temporary, path)
        _sync_folder(path.parent)
    finally:
        temporary.unlink(missing_ok=True)


def _write_into(name, view) -> None:
    fd = os.open(name, os.O_WRONLY | os.O_TRUNC)
    try:
        _fill(fd, view)
    finally:
        os.close(fd)


def _fill(fd: int, view) -> None:
    """Reserve the space, write every byte, flush to disk."""
    if len(view):
        try:
            os.posix_fallocate(fd, 0, len(view))
        except OSError as error:
            if error.errno not in _NO_FALLOCATE:
                raise
    while len(view):
        written = os.write(fd, view)
        view = view[written:]
    os.fsync(fd)


def _sync_folder(folder: Path) -> None:
    # The rename is durable only once the folder is flushed too.
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def remove_stale_temporaries(path) -> list:
    """Remove the hidden temporary files a killed writer of ``path`` left (``.NAME.*.tmp``).

    Call it only while holding :func:`output_lock` of ``path``: then no live writer owns them.
    """
    path = Path(path)
    removed = []
    for leftover in path.parent.glob(f".{path.name}.*.tmp"):
        if describe(leftover) is None:  # a regular file
            leftover.unlink(missing_ok=True)
            removed.append(leftover)
    return removed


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
