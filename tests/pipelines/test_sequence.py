"""Sequence runner: resumable after a kill, identical results, same on a 2-worker LocalCluster."""

import pathlib
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from panodic.pipelines.sequence import load_state, run_states, state_file

STATES = [f"s{i:03d}" for i in range(5)]


def measure(state: str) -> dict:
    """A deterministic stand-in for one state's measurement (seeded by the state name)."""
    rng = np.random.default_rng(int(state[1:]))
    return {"points": rng.normal(size=(50, 3)), "valid": rng.random(50) > 0.1}


class _Counting:
    def __init__(self, log: pathlib.Path):
        self.log = log

    def __call__(self, state):
        with open(self.log, "a") as fh:
            fh.write(state + "\n")
        return measure(state)


def _same(a, b):
    return set(a) == set(b) and all(
        set(a[s]) == set(b[s]) and all(np.array_equal(a[s][k], b[s][k]) for k in a[s]) for s in a
    )


def test_rerun_skips_finished_states(tmp_path):
    log = tmp_path / "calls.txt"
    first = run_states(STATES, _Counting(log), tmp_path / "out", progress=False)
    again = run_states(STATES, _Counting(log), tmp_path / "out", progress=False)
    assert log.read_text().split() == STATES  # the second run computed nothing
    assert _same(first, again)


def test_killed_run_resumes_with_identical_results(tmp_path):
    out = tmp_path / "out"
    script = textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})
        from test_sequence import STATES, measure
        from panodic.pipelines.sequence import run_states
        def dying(state):
            if state == "s002":
                os.kill(os.getpid(), signal.SIGKILL)  # killed during state 2
            return measure(state)
        run_states(STATES, dying, {str(out)!r}, progress=False)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -signal.SIGKILL
    assert load_state(out, "s000") is not None and load_state(out, "s001") is not None
    assert not state_file(out, "s002").exists()  # no partial file under the final name
    log = tmp_path / "calls.txt"
    resumed = run_states(STATES, _Counting(log), out, progress=False)
    assert log.read_text().split() == ["s002", "s003", "s004"]
    clean = run_states(STATES, measure, tmp_path / "clean", progress=False)
    assert _same(resumed, clean)


def test_unreadable_output_folder_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    from panodic.errors import PanodicError

    with pytest.raises(PanodicError, match="cannot write to the output folder"):
        run_states(["s000"], measure, blocker / "out", progress=False)


def test_two_worker_local_cluster_matches_the_local_run(tmp_path):
    cloudpickle = pytest.importorskip("cloudpickle")
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        local = run_states(STATES, measure, tmp_path / "local", progress=False)
        dist = run_states(STATES, measure, tmp_path / "dask", workers=2, progress=False)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert _same(local, dist)


def test_rig_calibrations_survive_pickling_for_workers():
    # Dask and process pools pickle the runner with its views; every optics object must survive.
    import pickle

    from panodic.optics.surfaces import Cone, Plane
    from panodic.rigs import ConicalRig

    rig = ConicalRig()
    p = Plane((0, 0, 16.0), (0, 0, 1.0))
    q = pickle.loads(pickle.dumps(p))
    assert np.array_equal(q.point, p.point) and np.array_equal(q.unit_normal, p.unit_normal)
    cone = pickle.loads(pickle.dumps(Cone((0, 0, 0), (0, 0, 1), np.pi / 4, (1.5, 12.0))))
    assert cone.half_angle_rad == pytest.approx(np.pi / 4)
    views = pickle.loads(pickle.dumps(rig.views()))
    pts = np.array([[0.5, 0.0, 7.0], [0.0, -0.5, 6.0]])
    for a, b in zip(rig.views(), views, strict=True):
        assert np.allclose(a[0].project(pts)[0], b[0].project(pts)[0], equal_nan=True)


def _keys(tag="a", images=None):
    from panodic.pipelines.run_key import StateKey

    images = images or {}
    return {s: StateKey(f"{tag}-{images.get(s, s)}", {"settings": tag, "reference_images": "r",
                                                      "images": images.get(s, s)})
            for s in STATES}


def test_stored_states_are_reused_only_under_their_run_key(tmp_path):
    from panodic.pipelines.sequence import plan_states

    log = tmp_path / "calls.txt"
    out = tmp_path / "out"
    run_states(STATES, _Counting(log), out, progress=False, keys=_keys())
    # the images of one state changed: that state only
    keys = _keys(images={"s003": "new"})
    plan = plan_states(STATES, out, keys)
    assert plan.todo == {"s003": "its images changed"} and len(plan.reused) == 4
    run_states(STATES, _Counting(log), out, progress=False, keys=keys, plan=plan)
    # the settings changed: every state
    plan = plan_states(STATES, out, _keys("b", images={"s003": "new"}))
    assert set(plan.todo) == set(STATES) and not plan.reused
    assert set(plan.todo.values()) == {"the configuration, calibration, masks or code changed"}
    assert log.read_text().split() == [*STATES, "s003"]


def test_a_damaged_stored_state_is_measured_again(tmp_path):
    # a flipped byte inside an array (the zip's CRC no longer matches) or a truncated file is
    # never read as a finished state
    from panodic.pipelines.sequence import plan_states

    out = tmp_path / "out"
    run_states(STATES, measure, out, progress=False, keys=_keys())
    f1, f2 = state_file(out, "s001"), state_file(out, "s002")
    data = bytearray(f1.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f1.write_bytes(bytes(data))
    f2.write_bytes(f2.read_bytes()[: len(data) // 3])
    plan = plan_states(STATES, out, _keys())
    assert plan.todo == {"s001": "its stored file is damaged", "s002": "its stored file is damaged"}
    log = tmp_path / "calls.txt"
    again = run_states(STATES, _Counting(log), out, progress=False, keys=_keys())
    assert sorted(log.read_text().split()) == ["s001", "s002"]
    assert _same(again, run_states(STATES, measure, tmp_path / "clean", progress=False))


def test_a_state_refused_by_its_check_is_not_stored(tmp_path):
    # check(state) runs after a state is measured and before it is stored (panodic run: its
    # input files changed meanwhile); the states stored before stay
    from panodic.errors import InputError

    def check(state):
        if state == "s002":
            raise InputError("s002's images changed while it was measured")

    with pytest.raises(InputError, match="s002"):
        run_states(STATES, measure, tmp_path, progress=False, check=check)
    assert [s for s in STATES if state_file(tmp_path, s).is_file()] == ["s000", "s001"]
    out = run_states(STATES, measure, tmp_path, progress=False, check=lambda s: None)
    assert np.array_equal(out["s002"]["points"], measure("s002")["points"])
