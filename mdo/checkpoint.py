"""Checkpoints: atomic state files, and the lock that gives each checkpoint one study.

:func:`save_checkpoint` pickles a state dict into a temporary file with a unique name in the
checkpoint's folder, fsyncs it and renames it over the checkpoint: a reader sees either the
previous checkpoint or the new one, never a torn file, whatever happens to the writer
(``kill -9`` included), and two writers never share a temporary file.

:class:`CheckpointLock` is held by a study for as long as it runs: a second study that tries
to take the same checkpoint is refused with the owner's PID and host. The lock is an
``flock`` on ``<checkpoint>.lock``, so the kernel releases it when its owner dies, however it
dies: a lock file left by a dead study is stale and is taken over.

Checkpoints are pickles: load only checkpoints your own studies wrote.
"""

from __future__ import annotations

import fcntl
import os
import pickle
import socket
import tempfile
import time
from pathlib import Path

FORMAT = 2

_ADVICE = (
    "delete it and call run() to start afresh (evaluations already in the store are read back, "
    "not recomputed), or give checkpoint= another file"
)


class CheckpointError(Exception):
    """A checkpoint that cannot be read, written or taken (the message names the file)."""


class CheckpointInUseError(CheckpointError):
    """Another running study holds the checkpoint."""


def save_checkpoint(path: str | Path, state: dict) -> None:
    """Write ``state`` atomically to ``path``."""
    path = Path(path)
    data = pickle.dumps({"format": FORMAT, "state": state}, protocol=pickle.HIGHEST_PROTOCOL)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise CheckpointError(
            f"checkpoint {path}: cannot create a file in its folder ({exc})"
        ) from exc
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise CheckpointError(
                f"checkpoint {path}: cannot be written ({exc}); free disk space or give "
                "checkpoint= a writable place, then resume"
            ) from exc
        raise
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:  # pragma: no cover - platform dependent
        pass


def load_checkpoint(path: str | Path) -> dict | None:
    """The saved state, or None if there is no checkpoint.

    Raises
    ------
    CheckpointError
        The path is a folder, or the file is empty, truncated or not a checkpoint.
    """
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(f"checkpoint {path}: is a folder, not a file; {_ADVICE}")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise CheckpointError(f"checkpoint {path}: cannot be read ({exc})") from exc
    if not data:
        raise CheckpointError(f"checkpoint {path}: is empty (0 bytes); {_ADVICE}")
    try:
        payload = pickle.loads(data)
    except Exception as exc:  # truncated, garbage, or classes that no longer exist
        raise CheckpointError(
            f"checkpoint {path}: cannot be read ({type(exc).__name__}: {exc}); it is truncated "
            f"or not a railmdo checkpoint: {_ADVICE}"
        ) from exc
    if not (isinstance(payload, dict) and "format" in payload and "state" in payload):
        raise CheckpointError(f"checkpoint {path}: not a railmdo checkpoint; {_ADVICE}")
    if payload["format"] != FORMAT:
        raise CheckpointError(
            f"checkpoint {path}: format {payload['format']!r} of another railmdo version "
            f"(this one reads format {FORMAT}); {_ADVICE}"
        )
    return payload["state"]


def remove_checkpoint(path: str | Path) -> None:
    Path(path).unlink(missing_ok=True)


class CheckpointLock:
    """Exclusive ownership of a checkpoint by one running study.

    Parameters
    ----------
    checkpoint
        The checkpoint file; the lock is ``<checkpoint>.lock`` beside it.

    Attributes
    ----------
    stale
        The owner recorded in a stale lock file this lock took over (``""`` if none).
    """

    def __init__(self, checkpoint: str | Path):
        self.checkpoint = Path(checkpoint)
        self.path = Path(str(checkpoint) + ".lock")
        self.stale = ""
        self._fd: int | None = None

    def acquire(self) -> CheckpointLock:
        """Take the lock or raise :class:`CheckpointInUseError` naming its owner."""
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise CheckpointError(
                    f"checkpoint {self.checkpoint}: cannot create its lock file {self.path} "
                    f"({exc}); give checkpoint= a writable place"
                ) from exc
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.pread(fd, 400, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise CheckpointInUseError(
                    f"checkpoint {self.checkpoint} is in use by another running study "
                    f"({owner}); wait for it to end or stop it, or give this study its own "
                    "checkpoint= (studies may share a store, not a checkpoint)"
                ) from None
            try:  # the owner we waited for may have removed the file: lock the current one
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            self.stale = os.pread(fd, 400, 0).decode(errors="replace").strip()
            os.ftruncate(fd, 0)
            os.pwrite(fd, self.owner().encode(), 0)
            self._fd = fd
            return self

    @staticmethod
    def owner() -> str:
        stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime())
        return f"pid {os.getpid()} on host {socket.gethostname()} since {stamp}"

    def release(self) -> None:
        if self._fd is not None:
            self.path.unlink(missing_ok=True)  # while locked: nobody else holds this file
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
