"""atomic_path: complete-or-absent files with the ordinary file mode (0o666 & ~umask)."""

import os
import stat

import pytest

from panodic.io.atomic import atomic_path, current_umask


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def umask():
    """Set the process umask for a test and restore it afterwards."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda m: os.umask(m)
    os.umask(old)


@pytest.mark.skipif(os.name != "posix", reason="POSIX file modes")
@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077, 0o027])
def test_atomic_file_gets_the_mode_open_would_give(tmp_path, umask, mask):
    umask(mask)
    assert current_umask() == mask
    with atomic_path(tmp_path / "result.h5") as tmp:
        tmp.write_bytes(b"data")
    plain = tmp_path / "plain.txt"
    plain.write_bytes(b"data")  # what an ordinary write gives under this umask
    assert _mode(tmp_path / "result.h5") == 0o666 & ~mask == _mode(plain)
    assert (tmp_path / "result.h5").read_bytes() == b"data"


@pytest.mark.skipif(os.name != "posix", reason="POSIX file modes")
def test_mode_the_writer_sets_is_kept(tmp_path, umask):
    umask(0o022)
    with atomic_path(tmp_path / "run.sh") as tmp:
        tmp.write_text("#!/bin/sh\n")
        os.chmod(tmp, 0o750)
    assert _mode(tmp_path / "run.sh") == 0o750


def test_failed_write_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "out.npz") as tmp:
        tmp.write_bytes(b"partial")
        raise RuntimeError("writer failed")
    assert list(tmp_path.iterdir()) == []
