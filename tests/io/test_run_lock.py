"""One run per output folder: a second run is refused naming the holder; a killed holder leaves
nothing stuck."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from panodic.io.run_lock import INFO_NAME, FolderInUseError, output_lock

HOLD = textwrap.dedent("""
    import sys, time
    from panodic.io.run_lock import output_lock
    with output_lock(sys.argv[1]):
        print("held", flush=True)
        time.sleep(60)
""")


def _holder(folder):
    """A process holding the folder's lock (it prints 'held' once it has it)."""
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE,
                            text=True, env={**os.environ})
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_second_run_is_refused_naming_the_folder_and_the_holder(tmp_path):
    proc = _holder(tmp_path)
    try:
        with pytest.raises(FolderInUseError) as err:
            with output_lock(tmp_path):
                pass
        msg = str(err.value)
        assert str(tmp_path) in msg and f"pid {proc.pid} on host" in msg
        assert "\n" not in msg
    finally:
        proc.kill()
        proc.wait()


def test_a_killed_run_leaves_no_stuck_lock(tmp_path):
    proc = _holder(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (tmp_path / INFO_NAME).is_file()  # the dead run's note stays; the OS lock does not
    t0 = time.perf_counter()
    with output_lock(tmp_path):
        assert f"pid {os.getpid()}" in (tmp_path / INFO_NAME).read_text().replace('"pid": ',
                                                                                 "pid ")
    assert time.perf_counter() - t0 < 5.0
    assert not (tmp_path / INFO_NAME).exists()  # a finished run removes its note


def test_panodic_run_on_a_folder_in_use_exits_2_with_one_line(tmp_path, capsys):
    import numpy as np
    import tifffile

    from panodic.cli.main import main
    from panodic.io.config_templates import template

    for cam in ("cam1", "cam2", "cam3", "cam4"):
        for state in ("state000", "state001"):
            (tmp_path / "images" / cam).mkdir(parents=True, exist_ok=True)
            tifffile.imwrite(tmp_path / "images" / cam / f"{state}.tif", np.zeros((40, 60), "u1"))
    cfg = tmp_path / "run.toml"
    cfg.write_text(template("conical").replace('directory = "panodic-output"',
                                               'directory = "busy"'))
    (tmp_path / "busy").mkdir()
    proc = _holder(tmp_path / "busy")
    try:
        assert main(["run", str(cfg), "--quiet"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1
        assert "busy is in use by another panodic run" in err[0] and f"pid {proc.pid}" in err[0]
    finally:
        proc.kill()
        proc.wait()
