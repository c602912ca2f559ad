"""Helpers of the fault-injection suite (tests/faults): `panodic run` on a tiny conical digital
twin, run as a user runs it: copies of the inputs, runs in a subprocess, bit-for-bit comparisons,
and the suite's figures.

The data set (session fixture, rendered once) is ``panodic synth conical`` at 0.12 x the sensor
(392 x 294 px, two states: ``ref`` and ``inflate``, no supersampling), with the coarse grid of
``tests/pipelines/test_run_conical.py``. The baseline is one uninterrupted ``panodic run`` in a
subprocess; every faulty run is compared with it bit for bit (:func:`assert_same_results`,
:func:`assert_same_states`). The suite's figures (kills tried, runs compared bit for bit, files
checked) are printed at the end of the test session.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys

import h5py
import numpy as np

#: what the fault suite did in this session (printed by pytest_terminal_summary)
FIGURES = {"kills tried": 0, "runs compared bit for bit": 0, "files checked": 0}
# a 2 px grid and a 0.6 mm strain gauge: at 0.12 scale a chart px is ~0.04 mm, so a 4 px grid
# gave 91 points and a 0.3 mm gauge no smoothed strain at all (350 points, E1 ~0.107 now)
TUNED = {"step_px": "2", "gauge_length_mm": "0.6", "control_points": "[8, 16]",
         "formats": '["hdf5", "csv", "vtk"]', "report": "false", "directory": '"out"'}
INPUTS = ("images", "calibration", "twin.json", "panodic.toml")


def work_copy(data: pathlib.Path, where: pathlib.Path, *, calibration_from=None) -> pathlib.Path:
    """A fresh copy of the inputs in ``where`` (its output folder ``where/out``); returns the
    configuration path. ``calibration_from``: an output folder whose calibration.json is copied
    (the run then starts from the cached calibration)."""
    where.mkdir(parents=True, exist_ok=True)
    for name in INPUTS:
        src = data / name
        if src.is_dir():
            shutil.copytree(src, where / name)
        else:
            shutil.copy2(src, where / name)
    if calibration_from is not None:
        (where / "out").mkdir(exist_ok=True)
        shutil.copy2(pathlib.Path(calibration_from) / "calibration.json", where / "out")
    return where / "panodic.toml"


def panodic_run(cfg, *extra, timeout=900) -> subprocess.CompletedProcess:
    """``python -m panodic run CONFIG --quiet --json`` in a subprocess (this tree's panodic)."""
    return subprocess.run([sys.executable, "-m", "panodic", "run", str(cfg), "--quiet", "--json",
                           *extra], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ))


def start_run(cfg) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "panodic", "run", str(cfg), "--quiet",
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ))


# ------------------------------------------------------------------------- bit-for-bit checks
def _h5_items(path) -> dict:
    """Every dataset and attribute of a results file (the provenance's creation time and the
    calibration file's path left out: they name the run, not its result)."""
    items = {}

    def visit(name, obj):
        for k, v in obj.attrs.items():
            items[f"{name}@{k}"] = v
        if isinstance(obj, h5py.Dataset):
            items[name] = obj[()]

    with h5py.File(path, "r") as f:
        for k, v in f.attrs.items():
            items[f"@{k}"] = v
        f.visititems(visit)
    items.pop("provenance@created_utc", None)
    cal = json.loads(items.pop("provenance/calibration_json"))
    cal.pop("source", None)
    items["provenance/calibration_json"] = json.dumps(cal, sort_keys=True)
    return items


def _same_value(a, b) -> bool:
    if isinstance(a, bytes | str) or isinstance(b, bytes | str):
        return a == b
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "O" or b.dtype.kind == "O":  # strings (h5py gives them as objects)
        return a.shape == b.shape and a.tolist() == b.tolist()
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_results(path, reference, *, config_text=True) -> None:
    """``path`` holds bit for bit the results of ``reference`` (two results.h5 files);
    ``config_text=False`` where the test changed the configuration's output.directory."""
    a, b = _h5_items(path), _h5_items(reference)
    if not config_text:
        a.pop("provenance/config_text"), b.pop("provenance/config_text")
    assert set(a) == set(b), sorted(set(a) ^ set(b))
    differ = [k for k in a if not _same_value(a[k], b[k])]
    assert not differ, f"{path}: differs from the uninterrupted run in {differ[:5]}"
    FIGURES["runs compared bit for bit"] += 1
    FIGURES["files checked"] += 1


def state_arrays(out_dir, state) -> dict:
    with np.load(pathlib.Path(out_dir) / "states" / f"{state}.npz", allow_pickle=False) as d:
        return {k: d[k] for k in d.files}


def assert_same_states(out_dir, reference_dir, states=None) -> None:
    """Every stored state of ``out_dir`` (or those named) equals the reference's bit for bit
    (but its timings: arrays named ``seconds`` / ``*_seconds``, wall-clock times, not results)."""
    folder = pathlib.Path(out_dir) / "states"
    names = states if states is not None else [p.stem for p in folder.glob("*.npz")]
    for s in names:
        a, b = state_arrays(out_dir, s), state_arrays(reference_dir, s)
        assert set(a) == set(b)
        differ = [k for k in a if not k.endswith("seconds") and not _same_value(a[k], b[k])]
        assert not differ, f"state {s}: {differ}"
        FIGURES["files checked"] += 1


def temporaries(out_dir) -> list[pathlib.Path]:
    """Temporary files of atomic writes left in an output folder (hidden, random middle)."""
    return [p for p in pathlib.Path(out_dir).rglob(".*") if p.is_file()
            and not p.name.startswith(".panodic.lock")]
