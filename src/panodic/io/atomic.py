"""Atomic file writes: a result either exists complete under its final name, or not at all."""

from __future__ import annotations

import contextlib
import os
import pathlib
import tempfile

from panodic.errors import PanodicError


@contextlib.contextmanager
def atomic_path(path, *, suffix: str | None = None):
    """Yield a temporary path in the destination folder; rename it to ``path`` on success.

    On any exception (or a killed process) the final name is never created, so a re-run sees the
    result as missing instead of trusting a partial file. Raises :class:`PanodicError` naming the
    folder when it cannot be written.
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
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise
