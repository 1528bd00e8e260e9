"""The one checkpoint store of long computations (sweeps and calibrations).

A computation writing ``<out>`` keeps its finished pieces (sweep chunks, calibration trials)
in ``<out>.partial/``, one ``.npy`` file each, and a ``manifest.json`` with its fingerprint
and every piece's checksum; :func:`checkpointed` opens it under the output lock of ``<out>``.
A store of other parameters is refused (unless it holds no piece: then it is replaced); a
piece that does not match its checksum, shape or type is refused in one line, never merged;
a piece file without a recorded checksum (a kill between the two writes) is computed again.
The folder is made with the first piece, so a run that finishes none leaves nothing, nor does
one whose first piece cannot be written (a full disk); an empty folder is replaced.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import shutil
import time
from pathlib import Path

import numpy as np

from ..errors import OutputError
from .files import atomic_write, describe, output_lock, remove_stale_temporaries

#: The manifest is rewritten after every piece up to this many pieces; beyond, only when the rewrite
#: costs at most MANIFEST_OVERHEAD of the time since the last one (and always at the end).
MANIFEST_EVERY_PIECE = 2000
MANIFEST_OVERHEAD = 0.1


class CheckpointError(OutputError):
    """A checkpoint of other parameters, or damaged; the remedy is to discard it."""

    def __init__(self, message):
        super().__init__(message, remedy="delete it or pass fresh=True")
        self.cli_remedy = "delete it or pass --fresh"


@contextlib.contextmanager
def checkpointed(out, key: str, *, fresh: bool = False):
    """Hold the lock of ``out`` (a checked output path) and yield the :class:`CheckpointStore` of
    ``<out>.partial/`` for the computation ``key``; ``fresh`` discards it first, once the lock is
    held (never another process's live checkpoint).

    Raises
    ------
    LockedError
        When another process holds the lock of ``out``.
    CheckpointError
    """
    with output_lock(out):
        remove_stale_temporaries(out)
        yield CheckpointStore(out.with_name(out.name + ".partial"), key, fresh=fresh)


class CheckpointStore:
    """Finished pieces of one computation (use it through :func:`checkpointed`, which holds the output lock)."""

    def __init__(self, folder: Path, key: str, *, fresh: bool = False):
        self.folder = Path(folder)
        self.key = key
        self.manifest = self.folder / "manifest.json"
        self.pieces, self.meta = {}, {}
        self._flushed, self._flush_seconds = time.monotonic(), 0.0
        kind = describe(self.folder) or ("a regular file" if self.folder.exists() else None)
        if kind not in (None, "a folder"):
            raise OutputError(f"checkpoint {self.folder} must be a folder; it is {kind}",
                              remedy="move it away or choose another output")
        if kind is None or fresh or self._holds_nothing():
            return self.discard()
        try:
            manifest = json.loads(self.manifest.read_text())
            found, pieces, meta = manifest["fingerprint"], manifest.get("chunks") or {}, manifest.get("meta") or {}
            if not isinstance(pieces, dict) or not isinstance(meta, dict):
                raise TypeError("chunks")
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            raise CheckpointError(f"checkpoint {self.folder} has no readable manifest") from None
        if found != key:
            if not pieces and not any(self.folder.glob("*.npy")):  # a foreign store holding nothing: nothing lost
                return self.discard()
            raise CheckpointError(f"checkpoint {self.folder} was made with different parameters")
        self.pieces, self.meta = dict(pieces), dict(meta)
        for leftover in self.folder.glob(".*.tmp"):  # of a killed writer (the output is locked)
            leftover.unlink(missing_ok=True)

    def _holds_nothing(self) -> bool:
        """The folder holds no manifest and no piece, at most the temporaries of a killed writer
        (a kill, or a full disk in an earlier version, between making it and its first manifest)."""
        return all(entry.name.startswith(".") and entry.name.endswith(".tmp") for entry in self.folder.iterdir())

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.npy"

    def load(self, name: str, shape: tuple):
        """The float64 array of piece ``name`` (of ``shape``), or None when it must be computed.

        Raises
        ------
        CheckpointError
            When its bytes do not match their checksum, or it is not float64 of ``shape``.
        """
        path = self.path(name)
        recorded = self.pieces.get(name)
        if recorded is None or not path.exists():
            return None
        try:
            data = path.read_bytes()
        except OSError as error:
            raise CheckpointError(f"checkpoint file {path} cannot be read ({error.strerror})") from None
        if hashlib.blake2b(data, digest_size=16).hexdigest() != recorded:
            raise CheckpointError(f"checkpoint file {path} does not match the checksum in the manifest (it changed "
                                  "after it was written)")
        try:
            array = np.load(io.BytesIO(data), allow_pickle=False)
        except (OSError, ValueError, EOFError) as error:  # an empty file raises EOFError
            raise CheckpointError(f"checkpoint file {path} is damaged ({error})") from None
        if array.shape != tuple(shape) or array.dtype != np.float64:
            raise CheckpointError(f"checkpoint file {path} holds a {array.dtype} array of shape {array.shape}, "
                                  f"not float64 of shape {tuple(shape)}")
        return array

    def save(self, name: str, array, meta=None) -> None:
        """Write piece ``name`` atomically and record its checksum (and JSON ``meta``) in the manifest."""
        buffer = io.BytesIO()
        np.save(buffer, np.ascontiguousarray(array, dtype=np.float64), allow_pickle=False)
        data = buffer.getvalue()
        made = self._make_folder()
        try:
            self._record(name, data, meta)
        except BaseException:
            if made:  # the first piece failed (a full disk): leave no store that would block the next run
                shutil.rmtree(self.folder, ignore_errors=True)
                self.pieces, self.meta = {}, {}
            raise

    def _make_folder(self) -> bool:
        """Make the store's folder when it does not exist yet; whether it was made now."""
        if describe(self.folder) is not None:
            return False
        try:
            self.folder.mkdir()
        except OSError as error:
            raise OutputError(f"could not make the checkpoint folder {self.folder}: "
                              f"{error.strerror or error}") from None
        return True

    def _record(self, name, data, meta) -> None:
        # Checksum first: a recorded piece that never got its file, or a file whose checksum
        # was never written, is computed again.
        self.pieces[name] = hashlib.blake2b(data, digest_size=16).hexdigest()
        if meta is not None:
            self.meta[name] = meta
        if (len(self.pieces) <= MANIFEST_EVERY_PIECE
                or self._flush_seconds <= MANIFEST_OVERHEAD * (time.monotonic() - self._flushed)):
            self.flush()
        atomic_write(self.path(name), data)

    def flush(self) -> None:
        """Rewrite the manifest (atomically) with every checksum recorded so far (nothing before a piece)."""
        if describe(self.folder) != "a folder":
            return
        start = time.monotonic()
        text = json.dumps({"fingerprint": self.key, "chunks": self.pieces, "meta": self.meta}, sort_keys=True)
        atomic_write(self.manifest, text.encode())
        self._flushed = time.monotonic()
        self._flush_seconds = self._flushed - start

    def discard(self) -> None:
        """Remove the store's folder (after the final output is written, or for a fresh start)."""
        if describe(self.folder) == "a folder":
            shutil.rmtree(self.folder)
        self.pieces, self.meta = {}, {}
