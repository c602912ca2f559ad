"""`panodic run CONFIG --watch`: states measured as their images arrive in the image folders.

The inputs are the small conical twin of ``tests/pipelines/test_run_conical.py`` (``panodic synth
conical`` at 0.12 x the sensor, 392 x 294 px, states ``ref`` and ``inflate``). A feeder thread
plays the cameras: it writes the images into an empty image folder while the watch runs in the
main thread (where Ctrl-C arrives). What is checked: a state is measured once all its images are
complete and not before (a half-written file is not taken), results.h5 holds the states arrived
so far, Ctrl-C ends the watch cleanly, a second watch resumes and ends after the last configured
state, and its results are those of ``panodic run`` (every state reused under its run key).
"""

import dataclasses
import json
import os
import re
import shutil
import signal
import threading
import time

import pytest

from panodic.cli.main import main
from panodic.errors import ConfigError, PanodicError
from panodic.io.config import load_config
from panodic.io.results import load_results
from panodic.pipelines.run import run_config
from panodic.pipelines.watch import ImageArrivals, watch_config

SCALE = 0.12
# the grid and gauge of the fault suite's conical twin (tests/faults/_faults.py)
TUNED = {"step_px": "2", "gauge_length_mm": "0.6", "control_points": "[8, 16]",
         "formats": '["hdf5"]', "report": "true", "directory": '"out"'}
SETTLE_S = 0.3  # the live folder's run.watch_settle_s: local writes of 100 kB images
WAIT_S = 120.0  # longest wait for one update on the loaded 2-core machine (measured ~10 s)


@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    """The rendered inputs: images/<state>/<camera>.tif, calibration images, rig.json, toml."""
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.twin.dataset_config import write_dataset_config

    out = tmp_path_factory.mktemp("watch_twin")
    rig = ConicalRig().scaled(SCALE)
    write_dataset(rig, out, states=("ref", "inflate"), n_board_poses=0, supersample=1)
    write_dataset_config(rig, out, ["ref", "inflate"], (0.5, 3.4, 10.6), overrides=TUNED)
    return out


def _live_copy(twin, where):
    """The inputs without the sample images (the cameras have not written them yet)."""
    for name in ("calibration", "rig.json"):
        src = twin / name
        if src.is_dir():
            shutil.copytree(src, where / name)
        elif src.exists():
            shutil.copy2(src, where / name)
    text = (twin / "panodic.toml").read_text()
    text, n = re.subn(r"(?m)^watch_poll_s = .*$", "watch_poll_s = 0.05", text)
    text, m = re.subn(r"(?m)^watch_settle_s = .*$", f"watch_settle_s = {SETTLE_S}", text)
    assert n == m == 1, "the configuration template lists run.watch_poll_s and watch_settle_s"
    (where / "panodic.toml").write_text(text)
    (where / "images").mkdir()
    return where / "panodic.toml"


def _write_atomically(src, dst):
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_name("." + dst.name + ".part")  # not matched by images.pattern
    shutil.copyfile(src, tmp)
    os.replace(tmp, dst)


def _write_slowly(src, dst, pause_s):
    """Half the file, a pause, the rest: what a slow camera link or share does."""
    data = src.read_bytes()
    dst.parent.mkdir(parents=True, exist_ok=True)
    with open(dst, "wb") as fh:
        fh.write(data[: len(data) // 2])
        fh.flush()
        time.sleep(pause_s)
        fh.write(data[len(data) // 2 :])


def _states_in(results_h5):
    """The state names in results.h5 (None while there is none)."""
    if not results_h5.is_file():
        return None
    try:
        return sorted(s.name for s in load_results(results_h5).states)
    except (OSError, PanodicError):  # replaced at this moment
        return None


def _wait_for(predicate, what):
    t_end = time.monotonic() + WAIT_S
    while time.monotonic() < t_end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_a_state_is_taken_only_when_all_its_images_are_complete(twin, tmp_path):
    cfg = load_config(_live_copy(twin, tmp_path))
    arrivals = ImageArrivals(cfg, ["ref", "inflate"], settle_s=1.0)
    cams = cfg["images"]["cameras"]
    for cam in cams[:-1]:
        _write_atomically(twin / "images" / "inflate" / f"{cam}.tif",
                          tmp_path / "images" / "inflate" / f"{cam}.tif")
    assert arrivals.poll(0.0) == [] and arrivals.poll(5.0) == []  # not before the reference
    for cam in cams:
        _write_atomically(twin / "images" / "ref" / f"{cam}.tif",
                          tmp_path / "images" / "ref" / f"{cam}.tif")
    assert arrivals.poll(10.0) == []  # just arrived: not yet settled
    assert arrivals.poll(11.5) == ["ref"]
    # the last camera's image of 'inflate': half of it, unchanged for a long time (a writer
    # that stalled) is not taken (its header is not a whole image), nor the state
    last = tmp_path / "images" / "inflate" / f"{cams[-1]}.tif"
    data = (twin / "images" / "inflate" / f"{cams[-1]}.tif").read_bytes()
    last.write_bytes(data[:200])
    assert arrivals.poll(12.0) == [] and arrivals.poll(30.0) == []
    last.write_bytes(data)  # written to the end: complete once it has settled
    assert arrivals.poll(30.5) == [] and arrivals.poll(32.0) == ["inflate"]
    assert arrivals.pending == []
    (tmp_path / "images" / "ref" / "cam1b.tif").write_bytes(data)
    cfg2 = dataclasses.replace(cfg, sections={**cfg.sections, "images": {
        **cfg["images"], "pattern": "images/{state}/{camera}*.tif"}})
    with pytest.raises(ConfigError, match="images.pattern: 2 files match"):
        ImageArrivals(cfg2, ["ref"], 0.0).poll(100.0)


def test_watch_measures_states_as_they_arrive_and_stops_on_ctrl_c(twin, tmp_path, capsys):
    cfg_path = _live_copy(twin, tmp_path)
    results_h5 = tmp_path / "out" / "results.h5"
    cams = load_config(cfg_path)["images"]["cameras"]
    watching = threading.Event()
    failures = []

    def cameras_then_ctrl_c():
        try:
            for cam in cams:
                _write_atomically(twin / "images" / "ref" / f"{cam}.tif",
                                  tmp_path / "images" / "ref" / f"{cam}.tif")
            stored = tmp_path / "out" / "states" / "ref.npz"
            _wait_for(lambda: stored.is_file() and results_h5.is_file()
                      and results_h5.stat().st_mtime_ns >= stored.stat().st_mtime_ns,
                      "the reference's results")  # two stat calls: the watch keeps the CPU
            assert _states_in(results_h5) == ["ref"]
        except BaseException as exc:  # noqa: BLE001 - reported by the test below
            failures.append(exc)
        finally:
            if watching.is_set():
                os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C in the watch's (main) thread

    feeder = threading.Thread(target=cameras_then_ctrl_c, daemon=True)
    watching.set()
    feeder.start()
    try:
        first = watch_config(cfg_path, progress=False)
    finally:
        watching.clear()
    feeder.join(WAIT_S)
    assert not failures, failures
    assert first["stopped"] and first["pending"] == ["inflate"]
    assert first["measured"] == ["ref"] and list(first["latency_s"]) == ["ref"]
    assert (tmp_path / "out" / "report" / "report.html").is_file()  # the report as it goes
    # latency (last image written -> results on disk) and the update it took, both s
    lat, upd = first["latency_s"]["ref"], first["update_s"]["ref"]
    print(f"ref: latency {lat:.2f} s, update {upd:.2f} s (settle {SETTLE_S} s)")
    assert SETTLE_S <= lat <= first["outputs_latency_s"]["ref"] < upd + SETTLE_S + 5.0

    # a second watch (the command line's): the reference reused; 'inflate' written slowly, in
    # place; the watch ends by itself after the last configured state
    def slow_cameras():
        try:
            for cam in cams:
                _write_slowly(twin / "images" / "inflate" / f"{cam}.tif",
                              tmp_path / "images" / "inflate" / f"{cam}.tif", SETTLE_S / 2)
        except BaseException as exc:  # noqa: BLE001
            failures.append(exc)

    assert main(["run", str(cfg_path), "--watch", "--workers", "2"]) == 2  # before any work
    assert "--watch measures the states one at a time" in capsys.readouterr().err
    feeder = threading.Thread(target=slow_cameras, daemon=True)
    feeder.start()
    assert main(["run", str(cfg_path), "--watch", "--quiet", "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    feeder.join(WAIT_S)
    assert not failures, failures
    assert not second["stopped"] and second["pending"] == []
    assert second["reused"] == ["ref"] and second["measured"] == ["inflate"]
    assert _states_in(results_h5) == ["inflate", "ref"]
    assert second["valid_points"]["inflate"] > 100
    assert "mechanics" in first and "mechanics" in second  # kinematics as it goes
    print(f"inflate: latency {second['latency_s']['inflate']:.2f} s, "
          f"update {second['update_s']['inflate']:.2f} s")
    # `panodic run` afterwards measures nothing: the watch stored every state under its run key
    batch = run_config(cfg_path, progress=False)
    assert batch["measured"] == [] and sorted(batch["reused"]) == ["inflate", "ref"]
    assert batch["valid_points"] == second["valid_points"]
