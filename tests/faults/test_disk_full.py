"""A full disk while `panodic run` writes: one clear line, exit status 2, no file under a final
name that is not whole, no temporary file left, every finished state kept; once space is freed
the run completes with the uninterrupted run's results, bit for bit.

The disk is a real one: a 400 KiB tmpfs mounted in a private mount namespace (``unshare -m``,
the test runs as root or with user namespaces), which fills while results.h5 is written, and
(slow) a 150 KiB one, which fills while the first state is stored. Where no such file system can be
mounted, an injected ``ENOSPC`` from the writes themselves stands in for it (always run).
"""

import errno
import json
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
from _faults import (
    FIGURES,
    assert_same_results,
    assert_same_states,
    temporaries,
    work_copy,
)

SCRIPT = """
set -e
mount -t tmpfs -o size={size} tmpfs {mnt}
mkdir -p {mnt}/out
cp {calibration} {mnt}/out/
set +e
{python} -m panodic run {cfg} --quiet --json > {log}/full.out 2> {log}/full.err
echo $? > {log}/full.rc
cp -a {mnt}/out {log}/after_full
mount -o remount,size=16m {mnt}
{python} -m panodic run {cfg} --quiet --json > {log}/freed.out 2> {log}/freed.err
echo $? > {log}/freed.rc
cp -a {mnt}/out {log}/after_freed
"""


def _can_mount_tmpfs() -> bool:
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-m", "sh", "-c",
                            "mount -t tmpfs -o size=64k tmpfs /mnt && umount /mnt"],
                           capture_output=True)
    return probe.returncode == 0


def _full_disk_run(fault_data, baseline, where: pathlib.Path, size: str) -> pathlib.Path:
    cfg = work_copy(fault_data, where)
    mnt = where / "mnt"
    mnt.mkdir()
    text = cfg.read_text().replace('directory = "out"', f'directory = "{mnt / "out"}"')
    cfg.write_text(text)
    log = where / "log"
    log.mkdir()
    script = SCRIPT.format(size=size, mnt=mnt, calibration=baseline["out"] / "calibration.json",
                           python=sys.executable, cfg=cfg, log=log)
    proc = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True,
                          timeout=1800)
    assert proc.returncode == 0, proc.stderr
    return log


@pytest.mark.skipif(not _can_mount_tmpfs(), reason="cannot mount a small tmpfs here (unshare -m)")
@pytest.mark.parametrize("size, fills_at", [
    ("400k", "results.h5"),
    pytest.param("150k", "states/ref.npz", marks=pytest.mark.slow),
])
def test_full_disk_ends_with_one_line_and_loses_nothing(fault_data, baseline, tmp_path, size,
                                                        fills_at):
    log = _full_disk_run(fault_data, baseline, tmp_path, size)
    assert (log / "full.rc").read_text().strip() == "2"
    err = (log / "full.err").read_text().strip().splitlines()
    assert len(err) == 1, err
    assert f"cannot write {tmp_path / 'mnt' / 'out' / fills_at}: No space left on device" in err[0]
    assert "free disk space" in err[0]
    full = log / "after_full"
    assert not temporaries(full), temporaries(full)
    assert not (full / fills_at).exists() and not (full / "results.h5").exists()
    done = sorted(p.stem for p in (full / "states").glob("*.npz"))
    assert_same_states(full, baseline["out"], done)  # what was stored is whole and right
    # space freed: the run completes, reusing what was stored, with the same results
    assert (log / "freed.rc").read_text().strip() == "0", (log / "freed.err").read_text()
    summary = json.loads((log / "freed.out").read_text())
    assert sorted(summary["reused"]) == done
    freed = log / "after_freed"
    assert_same_states(freed, baseline["out"], ["ref", "inflate"])
    assert_same_results(freed / "results.h5", baseline["out"] / "results.h5", config_text=False)
    assert not temporaries(freed)


class _FillingFile:
    """A file whose writes fail with ENOSPC once ``room`` bytes are written (a full disk)."""

    def __init__(self, fh, room: int):
        self._fh, self._room = fh, room

    def write(self, data):
        if len(data) > self._room:
            self._fh.write(bytes(data[: self._room]))
            raise OSError(errno.ENOSPC, "No space left on device")
        self._room -= len(data)
        return self._fh.write(data)

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()


def test_injected_enospc_while_writing_results(fault_data, baseline, tmp_path, monkeypatch,
                                               capsys):
    import builtins

    import panodic.io.atomic as atomic
    from panodic.cli.main import main

    cfg = work_copy(fault_data, tmp_path, calibration_from=baseline["out"])
    out = tmp_path / "out"
    shutil.copytree(baseline["out"] / "states", out / "states")
    real_open = builtins.open

    def filling_open(path, mode="r", *args, **kw):
        fh = real_open(path, mode, *args, **kw)
        return _FillingFile(fh, 4096) if "w" in mode and ".results.h5." in str(path) else fh

    monkeypatch.setattr(atomic, "open", filling_open, raising=False)
    assert main(["run", str(cfg), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot write {out / 'results.h5'}: No space left" in err[0]
    assert not (out / "results.h5").exists() and not temporaries(out)
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    monkeypatch.undo()
    assert main(["run", str(cfg), "--quiet"]) == 0
    capsys.readouterr()
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")
    FIGURES["files checked"] += 1
    assert np.isfinite(np.genfromtxt(out / "csv" / "inflate.csv", delimiter=",",
                                     skip_header=1)).any()
