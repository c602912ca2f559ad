"""Fixtures of the fault-injection suite: the tiny conical twin (rendered once per session) and
one uninterrupted baseline run; the suite's figures are printed at the end of the session
(helpers in ``_faults.py``)."""

from __future__ import annotations

import json
import pathlib
import time

import pytest
from _faults import FIGURES, TUNED, panodic_run, work_copy


def pytest_terminal_summary(terminalreporter):
    if any(FIGURES.values()):
        terminalreporter.write_line("fault suite: " + ", ".join(f"{k} {v}"
                                                                for k, v in FIGURES.items()))


@pytest.fixture(scope="session")
def fault_data(tmp_path_factory) -> pathlib.Path:
    """The rendered inputs (images, calibration images, twin.json, panodic.toml)."""
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.twin.dataset_config import write_dataset_config

    out = tmp_path_factory.mktemp("fault_twin")
    rig = ConicalRig().scaled(0.12)
    write_dataset(rig, out, states=("ref", "inflate"), n_board_poses=0, supersample=1)
    write_dataset_config(rig, out, ["ref", "inflate"], (0.5, 3.4, 10.6), overrides=TUNED)
    return out


@pytest.fixture(scope="session")
def baseline(fault_data, tmp_path_factory) -> dict:
    """One uninterrupted run: its output folder, summary and wall time (s)."""
    cfg = work_copy(fault_data, tmp_path_factory.mktemp("baseline"))
    t0 = time.perf_counter()
    proc = panodic_run(cfg)
    seconds = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {"out": cfg.parent / "out", "summary": json.loads(proc.stdout), "seconds": seconds,
            "config": cfg}
