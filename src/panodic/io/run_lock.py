"""One run per output folder at a time.

``panodic run`` (and ``panodic calibrate rig``, on the folder it writes the calibration to)
holds an operating-system lock on ``<output folder>/.panodic.lock`` (``flock`` on
POSIX, ``LockFileEx`` on Windows, through the :mod:`filelock` package) for as long as it works
there. The operating system releases the lock when the process ends in any way (finished,
crashed, killed with SIGKILL, machine reset), so a dead run never leaves the folder locked. A
second run on the same folder fails at once with :class:`FolderInUseError`, naming the folder and
the run that holds it (pid, host and start time, which the holder writes to
``.panodic.lock.json`` once it has the lock).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import pathlib
import socket
import sys

import filelock

from panodic.errors import OutputError, PanodicError
from panodic.io.atomic import atomic_write_bytes, write_error

__all__ = ["LOCK_NAME", "INFO_NAME", "FolderInUseError", "output_lock", "holder"]

LOCK_NAME = ".panodic.lock"
INFO_NAME = ".panodic.lock.json"


class FolderInUseError(PanodicError):
    """Another panodic run is working in the output folder."""


def holder(folder) -> str:
    """Who holds the lock of ``folder``, as its holder recorded it ("pid 12 on host h, started
    ..."), or a note that it has not recorded itself yet."""
    try:
        info = json.loads((pathlib.Path(folder) / INFO_NAME).read_text())
        return (f"pid {info['pid']} on host {info['host']}, started {info['started_utc']}"
                + (f": {info['command']}" if info.get("command") else ""))
    except (OSError, ValueError, KeyError, TypeError):
        return "its pid is not recorded yet"


@contextlib.contextmanager
def output_lock(folder, *, key: str = "output.directory", subject: str | None = None):
    """Hold the lock of ``folder`` for the ``with`` block (the folder must exist).

    Raises :class:`FolderInUseError` (naming ``subject``, default ``"<key> <folder>"``, the
    holder, and ``key`` as what to change) when another process holds it,
    :class:`~panodic.errors.OutputError` when the lock file cannot be made.
    """
    folder = pathlib.Path(folder)
    lock = filelock.FileLock(str(folder / LOCK_NAME), timeout=0)
    try:
        lock.acquire()
    except filelock.Timeout:
        raise FolderInUseError(
            f"{subject or f'{key} {folder}'} is in use by another panodic run "
            f"({holder(folder)}); wait for it to finish or choose another {key}"
        ) from None
    except OSError as exc:
        raise write_error(folder / LOCK_NAME, exc) from None
    info = folder / INFO_NAME
    try:
        doc = {"pid": os.getpid(), "host": socket.gethostname(),
               "started_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
               "command": " ".join(os.path.basename(a) if i == 0 else a
                                   for i, a in enumerate(sys.argv))}
        try:
            atomic_write_bytes(info, (json.dumps(doc) + "\n").encode())
        except OutputError:
            pass  # who holds the lock is a courtesy for the next run; the lock itself is held
        yield folder
    finally:
        with contextlib.suppress(OSError):
            info.unlink()
        lock.release()
