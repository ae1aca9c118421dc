"""The writer lock of a dataset: one process at a time changes ``FILE`` (``fcntl.flock`` on ``FILE.lock``).

A writer holds an exclusive lock for as long as it writes (a ``synth`` or ``validate`` run: until it exits); the
kernel drops it when the process dies, so a SIGKILL never leaves a stale lock. Readers take a shared lock for the
duration of one read, so they get a clear error instead of half-written rows while a writer is active. Within one
process the lock is counted, not re-taken: several store objects of one file share it.
"""

from __future__ import annotations

import errno
import fcntl
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from adfg_warp.errors import DatasetError

_HELD: dict[str, list[int]] = {}
"""Resolved lock-file path -> [file descriptor, holders in this process]."""

WRITER_WAIT_S = 5.0
"""How long a writer waits for readers' shared locks to go before it gives up."""


def lock_path(path: Path) -> Path:
    """The lock file of dataset ``path`` (kept next to it; never deleted, so no process can lock a stale inode)."""
    return path.with_name(path.name + ".lock")


def _key(path: Path) -> str:
    return str(lock_path(path).resolve())


def held(path: Path) -> bool:
    """Whether this process holds the writer lock of ``path``."""
    return _key(path) in _HELD


def _holder(key: str) -> str:
    try:
        text = Path(key).read_text().strip()
    except OSError:
        text = ""
    return text or "another process"


def _busy(path: Path, key: str) -> DatasetError:
    return DatasetError(f"{path}: in use by {_holder(key)}; wait for it to finish or stop it (nothing was changed)")


def _writer_active(key: str) -> bool:
    """Whether an exclusive holder exists (a shared probe fails only then)."""
    fd = os.open(key, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def acquire(path: Path) -> None:
    """Take (or count once more) the exclusive writer lock of ``path``; a second writer gets one clear error."""
    key = _key(path)
    if key in _HELD:
        _HELD[key][1] += 1
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(key, os.O_RDWR | os.O_CREAT, 0o644)
    deadline = time.monotonic() + WRITER_WAIT_S
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                os.close(fd)
                raise
            # A writer holds it for its whole run; a reader for one read. Wait out readers only.
            if time.monotonic() > deadline or _writer_active(key):
                os.close(fd)
                raise _busy(path, key) from None
            time.sleep(0.05)
    os.ftruncate(fd, 0)
    command = " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv else "python"
    os.write(fd, f"pid {os.getpid()} ({command})".encode())
    _HELD[key] = [fd, 1]


def release(path: Path) -> None:
    """Drop one hold of the writer lock; the last one unlocks."""
    key = _key(path)
    entry = _HELD.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] <= 0:
        del _HELD[key]
        os.close(entry[0])  # closing the descriptor releases the flock


@contextmanager
def reading(path: Path):
    """A shared lock for one read: refused with a clear error while another process writes ``path``."""
    key = _key(path)
    if key in _HELD or not Path(key).exists():
        yield
        return
    fd = os.open(key, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise
            raise _busy(path, key) from None
        yield
    finally:
        os.close(fd)
