"""Cost of the run key's content digest per 8 MP image (XXH3-128 of the file's bytes).

Writes an 8-bit and a 16-bit 3264 x 2448 px TIFF of random noise (incompressible: the largest
file an 8 MP camera gives) to a temporary folder and times :func:`panodic.io.digest.file_digest`
on each, with the file in the page cache (a re-run) and, where the OS allows dropping it
(``posix_fadvise DONTNEED``), read from the disk. For comparison the same bytes through SHA-256
and BLAKE2b (hashlib).

    python benchmarks/content_hash.py
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import tempfile
import time

import numpy as np
import tifffile

from panodic.io.digest import file_digest

SHAPE = (2448, 3264)  # 8.0 MP


def _best(fn, repeats=9) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _uncached(path: pathlib.Path) -> float | None:
    if not hasattr(os, "posix_fadvise"):
        return None
    times = []
    for _ in range(5):
        fd = os.open(path, os.O_RDONLY)
        os.fsync(fd)
        os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
        os.close(fd)
        t0 = time.perf_counter()
        file_digest(path)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        for dtype, top in ((np.uint8, 255), (np.uint16, 65535)):
            path = pathlib.Path(tmp) / f"image_{np.dtype(dtype).itemsize * 8}bit.tif"
            tifffile.imwrite(path, rng.integers(0, top, SHAPE, dtype=dtype))
            data = path.read_bytes()
            mb = len(data) / 1e6
            cached = _best(lambda p=path: file_digest(p))
            sha = _best(lambda d=data: hashlib.sha256(d).digest())
            blake = _best(lambda d=data: hashlib.blake2b(d).digest())
            cold = _uncached(path)
            print(f"8 MP {np.dtype(dtype).itemsize * 8}-bit TIFF ({mb:.1f} MB): file_digest "
                  f"{cached * 1e3:.2f} ms from the page cache"
                  + (f", {cold * 1e3:.1f} ms read from the disk" if cold is not None else "")
                  + f"; in memory SHA-256 {sha * 1e3:.1f} ms, BLAKE2b {blake * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
