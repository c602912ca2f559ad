"""numba's cache of the kernels is keyed by the content of the package's kernel files."""

import pathlib

from panodic import _kernel_cache
from panodic._kernel_cache import KernelCacheLocator, cache_root, kernels_digest


def _package(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "_kernels.py").write_text("def solve(): return sample()\n")
    (pkg / "_kernels_sample.py").write_text("def sample(): return 1\n")
    (pkg / "api.py").write_text("x = 1\n")
    return pkg


def _digest(pkg):
    kernels_digest.cache_clear()
    return kernels_digest(str(pkg))


def test_only_kernel_files_change_the_key(tmp_path):
    pkg = _package(tmp_path)
    first = _digest(pkg)
    (pkg / "api.py").write_text("x = 2\n")  # an unrelated file: the compiled kernels are kept
    assert _digest(pkg) == first
    (pkg / "_kernels_sample.py").touch()  # a new time, the same content: kept
    assert _digest(pkg) == first
    # an edit of the callee's file: every kernel of the package (its caller too) recompiles
    (pkg / "_kernels_sample.py").write_text("def sample(): return 2\n")
    assert _digest(pkg) != first
    (pkg / "_kernels_sample.py").write_text("def sample(): return 1\n")
    assert _digest(pkg) == first  # the same sources again: the copy compiled before
    (pkg / "_kernels_new.py").write_text("")
    assert _digest(pkg) != first


def test_panodic_kernels_are_cached_by_content():
    from panodic.dic import _kernels_warp

    locator = _kernels_warp.compose_inverse1._cache._impl.locator
    assert isinstance(locator, KernelCacheLocator)
    dic_dir = pathlib.Path(_kernels_warp.__file__).parent
    kernels_digest.cache_clear()
    stamp = kernels_digest(str(dic_dir))
    assert locator.get_source_stamp() == stamp
    path = pathlib.Path(locator.get_cache_path())
    assert path.parent == cache_root() and path.name == f"dic-{stamp[:20]}"


def test_other_code_keeps_numbas_own_locators(tmp_path):
    def not_a_kernel():
        return 0

    assert KernelCacheLocator.from_function(not_a_kernel, __file__) is None
    assert _kernel_cache.KERNEL_FILES == "_kernels*.py"
