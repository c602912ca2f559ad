"""Two `panodic run` on one output folder: the second stops at once (exit 2, one line naming the
folder and the first run's pid) and touches nothing; the first finishes with the uninterrupted
run's results, bit for bit. (Both used to exit 0, the second reporting its own point count while
the files held the first run's results.)"""

import json
import os
import signal
import time

from _faults import assert_same_results, assert_same_states, panodic_run, start_run, work_copy


def test_second_run_on_a_busy_folder_is_refused(fault_data, baseline, tmp_path):
    cfg = work_copy(fault_data, tmp_path, calibration_from=baseline["out"])
    out = tmp_path / "out"
    first = start_run(cfg)
    t0 = time.perf_counter()
    while not (out / ".panodic.lock.json").is_file() and first.poll() is None:
        assert time.perf_counter() - t0 < 300, "the first run never took the folder's lock"
        time.sleep(0.05)
    # the first run is paused while the second starts (which takes longer than the tiny twin's
    # whole run), so the second meets a held lock whatever the machine's load
    os.kill(first.pid, signal.SIGSTOP)
    try:
        second = panodic_run(cfg)
    finally:
        os.kill(first.pid, signal.SIGCONT)
    stdout, stderr = first.communicate(timeout=900)
    assert first.returncode == 0, stderr[-2000:]
    assert second.returncode == 2
    err = second.stderr.strip().splitlines()
    assert len(err) == 1, err
    assert f"{out} is in use by another panodic run (pid {first.pid} on host" in err[0]
    assert json.loads(stdout)["measured"] == ["ref", "inflate"]
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")
