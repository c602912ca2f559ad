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


def _conical_config(tmp_path, directory="out"):
    """A conical configuration with its calibration images and rig file present (any bytes:
    the tests stop before they are read as images)."""
    from panodic.io.config_templates import template

    for cam in ("cam1", "cam2", "cam3", "cam4"):
        (tmp_path / "calibration" / "cone_dots_water").mkdir(parents=True, exist_ok=True)
        (tmp_path / "calibration" / "cone_dots_water" / f"{cam}.tif").write_bytes(cam.encode())
    (tmp_path / "rig.json").write_text("{}")
    cfg = tmp_path / "run.toml"
    cfg.write_text(template("conical").replace('directory = "panodic-output"',
                                               f'directory = "{directory}"'))
    return cfg


TRY_LOCK = textwrap.dedent("""
    import sys
    from panodic.io.run_lock import FolderInUseError, output_lock
    try:
        with output_lock(sys.argv[1]):
            print("free")
    except FolderInUseError:
        print("in use")
""")


def test_calibrate_rig_on_a_folder_in_use_exits_2_with_one_line(tmp_path, capsys):
    # `panodic calibrate rig` wrote <output.directory>/calibration.json while a run there used
    # (or wrote) it
    from panodic.cli.main import main

    cfg = _conical_config(tmp_path, "busy")
    (tmp_path / "busy").mkdir()
    proc = _holder(tmp_path / "busy")
    try:
        assert main(["calibrate", "rig", str(cfg)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1
        assert "busy is in use by another panodic run" in err[0] and f"pid {proc.pid}" in err[0]
        assert not (tmp_path / "busy" / "calibration.json").exists()
        # --out elsewhere: the lock of that file's folder, named with the flag
        (tmp_path / "cal").mkdir()
        other = _holder(tmp_path / "cal")
        try:
            assert main(["calibrate", "rig", str(cfg), "--out",
                         str(tmp_path / "cal" / "rig.json")]) == 2
            err = capsys.readouterr().err.strip()
            assert f"the folder {tmp_path / 'cal'} of --out" in err
            assert "choose another --out" in err
        finally:
            other.kill()
            other.wait()
    finally:
        proc.kill()
        proc.wait()


def test_calibrate_rig_holds_the_lock_while_it_calibrates(tmp_path, monkeypatch, capsys):
    from panodic.cli.main import main
    from panodic.errors import CalibrationError
    from panodic.pipelines.run_conical import ConicalRunner

    cfg = _conical_config(tmp_path)
    seen = []

    def calibrate(cls, cfg, *, progress=None):
        out = subprocess.run([sys.executable, "-c", TRY_LOCK, str(tmp_path / "out")],
                             capture_output=True, text=True, env={**os.environ})
        seen.append(out.stdout.strip())
        raise CalibrationError("stopped by the test")

    monkeypatch.setattr(ConicalRunner, "calibrate", classmethod(calibrate))
    assert main(["calibrate", "rig", str(cfg)]) == 2
    assert "stopped by the test" in capsys.readouterr().err
    assert seen == ["in use"]  # a `panodic run` there would have been refused meanwhile
    with output_lock(tmp_path / "out"):  # and the lock is free again
        pass


def test_a_calibration_input_changed_while_calibrating_is_not_saved(tmp_path, monkeypatch,
                                                                    capsys):
    # the calibration was stamped with the digest of the images as they were before it read
    # them: one rewritten meanwhile gave a calibration.json a later run reused for the new
    # images without calibrating them
    from panodic.cli.main import main
    from panodic.io.calibration_files import RigCalibration
    from panodic.pipelines.run_conical import ConicalRunner

    cfg = _conical_config(tmp_path)
    image = tmp_path / "calibration" / "cone_dots_water" / "cam2.tif"

    def calibrate(cls, cfg, *, progress=None):
        image.write_bytes(b"other content")  # as a camera program rewriting its file
        return RigCalibration({}, {"model": "cone-mirror"}, "test")

    monkeypatch.setattr(ConicalRunner, "calibrate", classmethod(calibrate))
    assert main(["calibrate", "rig", str(cfg)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{image} changed while the rig was calibrated" in err[0]
    assert not (tmp_path / "out" / "calibration.json").exists()
    # the same through `panodic run`'s calibration (resolve_calibration)
    from panodic.errors import InputError
    from panodic.io.config import load_config
    from panodic.pipelines.run_calibration import resolve_calibration

    with pytest.raises(InputError, match="cam2.tif changed while the rig was calibrated"):
        resolve_calibration(load_config(cfg), ConicalRunner, tmp_path / "out")
    assert not (tmp_path / "out" / "calibration.json").exists()
