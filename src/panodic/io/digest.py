"""Content digests of files: what decides whether a stored result may be reused.

A result is reused only when the files it was made from have the same *content*: a copied,
re-exported or renamed image with the same size and modification time as before is still seen as
changed when its bytes differ. The digest is XXH3-128 (the :mod:`xxhash` package) of the file's
bytes: a non-cryptographic hash built for change detection (accidental collision 2^-128) that
runs at memory speed, so hashing an image costs little more than reading it
(``python benchmarks/content_hash.py`` prints the cost per 8 MP image).
"""

from __future__ import annotations

import pathlib

import xxhash

from panodic.errors import InputError

__all__ = ["file_digest", "bytes_digest"]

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
