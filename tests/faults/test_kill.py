"""`panodic run` killed (SIGKILL) at random moments, then run again: every state that was
finished before the kill is kept as it was, nothing stored under a final name is partial, and
the finished run's results equal an uninterrupted run's bit for bit.

The default test tries one kill (seed 0) on a run that starts from the cached calibration; the
slow one tries twelve, a third of them from a bare folder (the calibration may be killed too).
"""

import json
import random
import signal
import time

import numpy as np
import pytest
from _faults import (
    FIGURES,
    assert_same_results,
    assert_same_states,
    panodic_run,
    start_run,
    state_arrays,
    temporaries,
    work_copy,
)


def _kill_and_resume(fault_data, baseline, where, seed, *, cached_calibration=True):
    rng = random.Random(seed)
    cfg = work_copy(fault_data, where,
                    calibration_from=baseline["out"] if cached_calibration else None)
    out = where / "out"
    delay = rng.uniform(0.3, 1.1 * baseline["seconds"])
    proc = start_run(cfg)
    t0 = time.perf_counter()
    while proc.poll() is None and time.perf_counter() - t0 < delay:
        time.sleep(0.05)
    killed = proc.poll() is None
    if killed:
        proc.send_signal(signal.SIGKILL)
        FIGURES["kills tried"] += 1
    proc.communicate()
    # what the kill left: each stored state is whole and right, nothing partial by its name
    finished = sorted(p.stem for p in (out / "states").glob("*.npz")) if out.is_dir() else []
    assert_same_states(out, baseline["out"], finished)
    stamps = {s: (out / "states" / f"{s}.npz").read_bytes() for s in finished}
    if (out / "results.h5").is_file():  # complete when present (written last, atomically)
        assert_same_results(out / "results.h5", baseline["out"] / "results.h5")
    # run again: the finished states are reused untouched, the rest measured
    again = panodic_run(cfg)
    assert again.returncode == 0, again.stderr[-2000:]
    summary = json.loads(again.stdout)
    assert sorted(summary["reused"]) == finished
    assert sorted(summary["measured"]) == sorted({"ref", "inflate"} - set(finished))
    for s, data in stamps.items():
        assert (out / "states" / f"{s}.npz").read_bytes() == data
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")
    assert not temporaries(out), temporaries(out)  # the killed run's temporaries are gone
    return killed, finished


def test_killed_run_resumes_to_the_same_results(fault_data, baseline, tmp_path):
    _kill_and_resume(fault_data, baseline, tmp_path / "kill", 0)


@pytest.mark.slow
def test_many_kills_at_random_moments(fault_data, baseline, tmp_path):
    outcomes = []
    for seed in range(12):
        outcomes.append(_kill_and_resume(fault_data, baseline, tmp_path / f"kill{seed}",
                                         100 + seed, cached_calibration=seed % 3 != 0))
    kills = [f for killed, f in outcomes if killed]
    assert len(kills) >= 8  # most delays fall inside the run
    # kills landed before the first state, between states and after both (measured)
    print("kills:", len(kills), "finished states when killed:",
          {len(f): sum(len(g) == len(f) for g in kills) for f in kills})


@pytest.mark.slow
def test_uninterrupted_runs_agree_bit_for_bit(fault_data, baseline, tmp_path):
    # the premise of the comparisons: a second clean run in another folder gives the same bits
    cfg = work_copy(fault_data, tmp_path / "again", calibration_from=baseline["out"])
    proc = panodic_run(cfg)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = tmp_path / "again" / "out"
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")
    assert np.isfinite(state_arrays(out, "inflate")["points"]).any()
