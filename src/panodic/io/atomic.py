"""Atomic file writes: a result either exists complete under its final name, or not at all.

The temporary file comes from :func:`tempfile.mkstemp`, which creates it with mode 0600; it is
given the mode an ordinary ``open(path, "w")`` would give (``0o666 & ~umask``) before it is renamed,
so results are as readable by the group / others as any other file the user writes.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile

from panodic.errors import PanodicError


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


@contextlib.contextmanager
def atomic_path(path, *, suffix: str | None = None):
    """Yield a temporary path in the destination folder; rename it to ``path`` on success.

    On any exception (or a killed process) the final name is never created, so a re-run sees the
    result as missing instead of trusting a partial file. The file gets mode ``0o666 & ~umask``
    (not mkstemp's 0600). Raises :class:`PanodicError` naming the folder when it cannot be
    written.
    """
    final = pathlib.Path(path)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{final.name}.", suffix=suffix or ".part", dir=final.parent
        )
    except OSError as exc:
        raise PanodicError(
            f"cannot write to the output folder {final.parent}: {exc.strerror}; "
            "choose a writable output directory"
        ) from None
    os.close(fd)
    tmp_path = pathlib.Path(tmp)
    # mkstemp's 0600 -> what open() would give; set before the writer runs, so a mode the writer
    # sets itself is kept
    with contextlib.suppress(OSError):  # a file system without modes (FAT, some shares)
        os.chmod(tmp_path, 0o666 & ~current_umask())
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise
