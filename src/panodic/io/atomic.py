"""Atomic file writes: a result either exists complete under its final name, or not at all.

:func:`atomic_path` yields a temporary path in the destination folder (from
:func:`tempfile.mkstemp`); when the writer returns, the file is flushed to the disk (``fsync``)
and renamed to its final name (``os.replace``, atomic on POSIX and Windows), and the folder entry
is flushed too. On any failure the temporary file is removed and the final name is left as it
was. A write error of the operating system (disk full ``ENOSPC``, quota ``EDQUOT``, ``EIO``,
``EACCES``, ``EROFS``, ...) inside the writer becomes one :class:`~panodic.errors.OutputError`
naming the file and the reason, so the command line prints one line and exits with status 2.

The temporary file is given the mode an ordinary ``open(path, "w")`` would give
(``0o666 & ~umask``; mkstemp creates it 0600) before the writer runs, so results are as readable
by the group / others as any other file the user writes.
"""

from __future__ import annotations

import contextlib
import errno
import os
import pathlib
import re
import tempfile

from panodic.errors import OutputError, PanodicError

__all__ = ["atomic_path", "atomic_write_bytes", "current_umask", "write_error",
           "remove_stale_temporaries"]

#: the temporary names atomic_path makes: ".<final name>.<8 random characters><suffix>"
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.[A-Za-z0-9]+$")

#: errno -> what the user can do about it
_ADVICE = {
    errno.ENOSPC: "free disk space",
    errno.EDQUOT: "free space within your disk quota",
    errno.EACCES: "make the folder writable or choose another output directory",
    errno.EPERM: "make the folder writable or choose another output directory",
    errno.EROFS: "choose an output directory on a writable disk",
    errno.EIO: "check the disk (an input/output error)",
    errno.EFBIG: "choose an output directory on a file system that takes larger files",
}


def current_umask() -> int:
    """The process umask, read without changing it (``/proc/self/status`` on Linux).

    Elsewhere it falls back to setting and restoring it (``os.umask``), which is not thread-safe
    for the instant between the two calls.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_error(path, exc: OSError) -> OutputError:
    """The one-line :class:`OutputError` of a failed write of ``path``."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    advice = _ADVICE.get(exc.errno, "check the output folder")
    return _output_error(
        exc.errno,
        f"cannot write {path}: {reason}; {advice} and run again (finished states are kept)",
    )


def _output_error(code, message: str) -> OutputError:
    err = OutputError(message)
    err.errno = code  # as an OSError of the operating system would carry it
    return err


def _fsync_dir(folder: pathlib.Path) -> None:
    """Flush the folder entry of a renamed file (where the OS allows opening a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems (and Windows) cannot fsync a folder
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path, *, suffix: str | None = None):
    """Yield a temporary path in the destination folder; rename it to ``path`` on success.

    On any exception (or a killed process) the final name is never created, so a re-run sees the
    result as missing instead of trusting a partial file. The file gets mode ``0o666 & ~umask``
    (not mkstemp's 0600). Raises :class:`~panodic.errors.OutputError` naming the folder when it
    cannot be written, or the file when writing it fails (disk full, I/O error).
    """
    final = pathlib.Path(path)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{final.name}.", suffix=suffix or ".part", dir=final.parent
        )
    except OSError as exc:
        raise _output_error(
            exc.errno,
            f"cannot write to the output folder {final.parent}: {exc.strerror}; "
            "choose a writable output directory",
        ) from None
    os.close(fd)
    tmp_path = pathlib.Path(tmp)
    # mkstemp's 0600 -> what open() would give; set before the writer runs, so a mode the writer
    # sets itself is kept
    with contextlib.suppress(OSError):  # a file system without modes (FAT, some shares)
        os.chmod(tmp_path, 0o666 & ~current_umask())
    try:
        yield tmp_path
        _fsync_file(tmp_path)
        os.replace(tmp_path, final)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        if isinstance(exc, OSError) and not isinstance(exc, PanodicError):
            raise write_error(final, exc) from None
        raise
    _fsync_dir(final.parent)


def _fsync_file(path: pathlib.Path) -> None:
    """Flush a written file's data to the disk (a rename must never expose an empty file after a
    power cut); a write error reported only now (NFS, a full disk) is raised here."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(path, data: bytes, *, suffix: str | None = None) -> pathlib.Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`); returns the path."""
    final = pathlib.Path(path)
    with atomic_path(final, suffix=suffix) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
    return final


def remove_stale_temporaries(folder) -> list[pathlib.Path]:
    """Remove the temporary files that killed writers left in ``folder`` (not its subfolders;
    a process killed with SIGKILL cannot remove its own); returns them. Call it only while no
    other process writes there (``panodic run`` holds the folder's lock)."""
    removed = []
    for path in pathlib.Path(folder).glob(".*"):
        if path.is_file() and _TEMPORARY.match(path.name) and not path.name.startswith(
                ".panodic.lock"):
            with contextlib.suppress(OSError):
                path.unlink()
                removed.append(path)
    return removed
