"""One writer per results file: an exclusive advisory lock on ``<out>.lock`` for a whole run.

A second run on the same output (plain, ``--fresh`` or ``--resume``) would truncate or repeat
the first one's journal, so it is refused before it touches anything. The lock is
``fcntl.flock`` on an open file: the kernel drops it when the holder exits in any way, kill -9
included, so a lock is never stale and a journal whose lock is free is an interrupted run.
The lock file holds the holder's pid and start time, for the refusal message. (flock is local
to one machine; on network file systems two machines may not see each other's locks.)
"""
from __future__ import annotations

import fcntl
import os
import time
from contextlib import contextmanager
from pathlib import Path

from cpd_sweep.io import OutputError, is_no_space, no_space


def lock_path(out: str | Path) -> Path:
    """The lock file beside results file ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".lock")


def _holder(fd: int) -> str:
    """``pid N, started T`` from the lock file (the holder may be writing it right now)."""
    for _ in range(20):
        text = os.pread(fd, 200, 0).decode(errors="replace").split()
        if len(text) >= 2:
            return f"pid {text[0]}, started {text[1]}"
        time.sleep(0.01)
    return "pid unknown"


@contextmanager
def output_lock(out: str | Path):
    """Hold the lock of ``out`` for the ``with`` block, or raise :class:`OutputError`."""
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise OutputError(f"another run ({holder}) is writing {out}; wait for it to end "
                              "or stop it (then continue with --resume)") from None
        try:  # the previous holder removes the file on release: our lock may be on a dead inode
            alive = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            alive = False
        if alive:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {time.strftime('%Y-%m-%dT%H:%M:%S%z')}\n".encode(), 0)
    except OSError as exc:
        path.unlink(missing_ok=True)
        os.close(fd)
        if is_no_space(exc, path.parent):
            raise no_space(path) from exc
        raise
    try:
        yield path
    finally:
        path.unlink(missing_ok=True)  # while still held, so a waiter sees the inode change
        os.close(fd)
