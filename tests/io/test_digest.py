"""Content digests and file snapshots: a result is keyed by the bytes it was made from, and a
file modified while the work read it (changed, changed back, touched, replaced, removed) is
seen afterwards."""

import os
import shutil
import time

import pytest

from panodic.errors import InputError
from panodic.io.digest import FileSnapshot, bytes_digest, file_digest


def test_digest_follows_the_content_not_the_name_or_dates(tmp_path):
    a, b = tmp_path / "a.tif", tmp_path / "b.tif"
    a.write_bytes(b"pixels" * 1000)
    shutil.copy2(a, b)
    assert file_digest(a) == file_digest(b) == bytes_digest(b"pixels" * 1000)
    assert len(file_digest(a)) == 32  # XXH3-128, hex
    b.write_bytes(b"pixels" * 999 + b"pixelS")
    assert file_digest(b) != file_digest(a)
    with pytest.raises(InputError, match="missing.tif"):
        file_digest(tmp_path / "missing.tif")


@pytest.mark.parametrize("change", ["other bytes", "changed back", "touched", "replaced",
                                    "removed", "created"])
def test_a_snapshot_sees_every_modification(tmp_path, change):
    f, g = tmp_path / "img.tif", tmp_path / "late.tif"
    f.write_bytes(b"first")
    snap = FileSnapshot([f, g])
    assert snap.digest(f) == file_digest(f) and snap.digest(g) == "absent"
    assert snap.changed() == []
    if change == "other bytes":
        f.write_bytes(b"other")
    elif change == "changed back":  # what was read in between cannot be known
        time.sleep(0.05)  # past a tick of the file system's clock (Linux: 1-10 ms)
        f.write_bytes(b"other")
        f.write_bytes(b"first")
    elif change == "touched":
        st = f.stat()
        os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    elif change == "replaced":  # a new file renamed over the old one (same bytes)
        (tmp_path / "new").write_bytes(b"first")
        os.replace(tmp_path / "new", f)
    elif change == "removed":
        f.unlink()
    else:
        g.write_bytes(b"now here")
    assert snap.changed() == [g if change == "created" else f]


def test_a_snapshot_keeps_its_first_record(tmp_path):
    f = tmp_path / "img.tif"
    f.write_bytes(b"first")
    snap = FileSnapshot([f])
    first = snap.digest(f)
    f.write_bytes(b"second")
    snap.add([f])  # already recorded: still the content before the work
    assert snap.digest(f) == first and snap.changed([f]) == [f]
