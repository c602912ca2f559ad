"""Content digests of files: what decides whether a stored result may be reused.

A result is reused only when the files it was made from have the same *content*: a copied,
re-exported or renamed image with the same size and modification time as before is still seen as
changed when its bytes differ. The digest is XXH3-128 (the :mod:`xxhash` package) of the file's
bytes: a non-cryptographic hash built for change detection (accidental collision 2^-128) that
runs at memory speed, so hashing an image costs little more than reading it
(``python benchmarks/content_hash.py`` prints the cost per 8 MP image).

:class:`FileSnapshot` records files as they were before a computation read them (digest, and
the identity and times of the operating system: device, inode, size, modification and change
time), so that its result is stored under the digest of the bytes it actually read: a file
that is modified while the computation runs (even when it is changed back, or only touched) is
:meth:`FileSnapshot.changed` afterwards. (The times are as fine as the file system keeps
them: Linux stamps a write with a clock of 1-10 ms ticks, so a file changed and changed back
within one tick of the snapshot is not seen; a change of content always is.)
"""

from __future__ import annotations

import os
import pathlib

import xxhash

from panodic.errors import InputError

__all__ = ["file_digest", "bytes_digest", "FileSnapshot"]

_CHUNK = 1 << 23  # 8 MiB: one read for most images


def file_digest(path) -> str:
    """XXH3-128 of the bytes of the file ``path`` (32 hex digits)."""
    h = xxhash.xxh3_128()
    buf = bytearray(_CHUNK)
    view = memoryview(buf)
    try:
        with open(path, "rb", buffering=0) as fh:
            while n := fh.readinto(buf):
                h.update(view[:n])
    except OSError as exc:
        raise InputError(f"cannot read {pathlib.Path(path)}: {exc.strerror or exc}") from None
    return h.hexdigest()


def bytes_digest(data: bytes | str) -> str:
    """XXH3-128 of ``data`` (a str is encoded as UTF-8)."""
    return xxhash.xxh3_128_hexdigest(data.encode() if isinstance(data, str) else data)


def _stamp(path: pathlib.Path) -> tuple | None:
    """What the operating system says of a file: any write, replacement or ``touch`` changes it
    (the change time is set by the kernel, not by the writer)."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns


class FileSnapshot:
    """Files as they were when the snapshot was taken: digest and stamp of each (``"absent"`` /
    None for a missing file).

    Take it before the work reads the files, key the result with :meth:`digest`, and store the
    result only when :meth:`changed` is empty after the work: then every byte the work read is
    the content the key names. Raises :class:`InputError` when a file exists but cannot be read.
    """

    def __init__(self, paths=()):
        self._files: dict[pathlib.Path, tuple] = {}
        self.add(paths)

    def add(self, paths) -> None:
        """Record ``paths`` too (those already recorded keep their first record)."""
        for p in paths:
            p = pathlib.Path(p)
            if p in self._files:
                continue
            stamp = _stamp(p)  # before the digest: a write during the hashing changes it
            self._files[p] = (file_digest(p) if stamp is not None else "absent", stamp)

    def __contains__(self, path) -> bool:
        return pathlib.Path(path) in self._files

    def digest(self, path) -> str:
        """The recorded digest of ``path`` (``"absent"``: it did not exist)."""
        return self._files[pathlib.Path(path)][0]

    def changed(self, paths=None) -> list[pathlib.Path]:
        """The recorded files (or those of ``paths``) that are not what they were: another
        stamp (written, replaced, touched, removed or created) or other content."""
        out = []
        for p in self._files if paths is None else (pathlib.Path(q) for q in paths):
            digest, stamp = self._files[p]
            now = _stamp(p)
            if now != stamp:
                out.append(p)
            elif now is not None:
                try:
                    if file_digest(p) != digest:  # a file system with coarse times
                        out.append(p)
                except InputError:
                    out.append(p)
        return out
