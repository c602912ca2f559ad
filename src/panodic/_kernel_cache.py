"""numba's on-disk cache of panodic's kernels, keyed by the content of the kernel files.

numba alone keys a cached kernel by the content of its own source file and keeps it in the
``__pycache__`` beside that file. Two consequences for panodic: a kernel that calls one of another
file (``dic/_kernels.py`` calls the sampling of ``dic/_kernels_sample.py``) keeps its compiled
code when only the callee's file is edited (stale machine code), and every checkout (a worktree,
a CI copy) compiles every kernel again (about 3 minutes for the DIC kernels on the 2 loaded cores).

:class:`KernelCacheLocator` keys every kernel of a package by the content of all the package's
``_kernels*.py`` files (a kernel calls only kernels of its own package's kernel files), in a
folder named after that digest:

- edits of any other file (the rest of panodic, tests, benchmarks) keep every compiled kernel;
- an edit of one kernel file recompiles the kernels of its package, callers included;
- checkouts with the same kernel sources share one compiled copy.

The folder is ``$NUMBA_CACHE_DIR/panodic`` when numba's cache folder is set, else
``$XDG_CACHE_HOME/panodic/numba`` (``~/.cache/panodic/numba``). Importing this module (first
thing in every ``_kernels*.py``) registers the locator ahead of numba's own; where its folder
cannot be written, numba's locators take over.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pathlib

from numba.core import caching, config

#: how the kernel files of a package are named (numba code lives only in them)
KERNEL_FILES = "_kernels*.py"


def cache_root() -> pathlib.Path:
    """The folder under which every package's compiled kernels are kept."""
    if config.CACHE_DIR:
        return pathlib.Path(config.CACHE_DIR) / "panodic"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "panodic" / "numba"


@functools.lru_cache(maxsize=None)
def kernels_digest(package_dir: str) -> str:
    """SHA-256 (hex) of the names and contents of the kernel files in ``package_dir``."""
    h = hashlib.sha256()
    for path in sorted(pathlib.Path(package_dir).glob(KERNEL_FILES)):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


class KernelCacheLocator(caching._CacheLocator):
    """Cache location and freshness of a kernel in a panodic ``_kernels*.py`` file."""

    def __init__(self, py_func, py_file):
        package_dir = pathlib.Path(py_file).resolve().parent
        self._lineno = py_func.__code__.co_firstlineno
        self._stamp = kernels_digest(str(package_dir))
        self._path = cache_root() / f"{package_dir.name}-{self._stamp[:20]}"

    def get_cache_path(self) -> str:
        return str(self._path)

    def get_source_stamp(self) -> str:
        return self._stamp

    def get_disambiguator(self) -> str:
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        path = pathlib.Path(py_file)
        module = getattr(py_func, "__module__", "") or ""
        if not (module.startswith("panodic.") and path.match(KERNEL_FILES) and path.is_file()):
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


# recent numba names the class CacheImpl, earlier versions _CacheImpl
_LOCATORS = getattr(caching, "CacheImpl", None) or caching._CacheImpl
if KernelCacheLocator not in _LOCATORS._locator_classes:
    _LOCATORS._locator_classes.insert(0, KernelCacheLocator)
