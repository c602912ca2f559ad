"""`panodic run` on a small conical digital twin: calibration file round trip, cache, resume.

The data set is ``panodic synth conical`` at 0.12 x the sensor (392 x 294 px, no supersampling:
the fast test only needs the pipeline's bookkeeping to be exact; accuracy against ground truth
is checked by the conical demo test).
"""

import json
import os
import re

import h5py
import numpy as np
import pytest

from panodic.errors import ConfigError
from panodic.io.calibration_files import RigCalibration, load_rig_calibration, save_rig_calibration
from panodic.io.config import load_config
from panodic.pipelines.run import run_config

SCALE = 0.12
TUNED = [  # the template's keys at this scale (subset ~ 31 px x scale, >= 15)
    (r"^subset_size_px = \d+", "subset_size_px = 15"),
    (r"^step_px = \d+", "step_px = 4"),
    (r"^control_points = \[[^\]]*\]", "control_points = [8, 16]"),
    (r"^max_iterations = \d+", "max_iterations = 6"),
    (r"^formats = \[[^\]]*\]", 'formats = ["hdf5"]'),
    (r"^report = true", "report = false"),
]


def make_conical_dataset(out, states=("ref", "inflate"), scale=SCALE):
    """A small conical twin data set with its (tuned) panodic.toml; returns the config path."""
    from panodic.cli.synth import _write_config
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset

    rig = ConicalRig().scaled(scale)
    write_dataset(rig, out, states=states, n_board_poses=0, supersample=1)
    cfg = _write_config(rig, out, list(states), (0.5, 3.4, 10.6))
    text = cfg.read_text()
    for pattern, repl in TUNED:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        assert n == 1, pattern
    cfg.write_text(text)
    return cfg


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_conical_dataset(tmp_path_factory.mktemp("conical_twin"))


def _calibrate(cfg_path, exact=False):
    from panodic.pipelines.conical_io import calibrate_cameras
    from panodic.pipelines.run import load_rig

    cfg = load_config(cfg_path)
    paths = [str(cfg.resolve(f"calibration/cone_dots_water/cam{k}.tif")) for k in range(1, 5)]
    return cfg, paths, calibrate_cameras(paths, load_rig(cfg), exact=exact)


def test_calibration_file_round_trip(dataset, tmp_path):
    # every view of the pipeline projects the same pixels after save + load (both models)
    from panodic.pipelines.run_conical import cone_calibrations, cone_rig_calibration

    cfg, _, cals = _calibrate(dataset, exact=True)
    names = ["cam1", "cam2", "cam3", "cam4"]
    save_rig_calibration(tmp_path / "c.json", cone_rig_calibration(cals, names, "exact"))
    back = cone_calibrations(load_rig_calibration(tmp_path / "c.json"), names)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.6, 0.6, (50, 2)), rng.uniform(4, 10, 50)])
    for a, b in zip(cals, back, strict=True):
        assert (a.index, a.flipped, a.n_dots) == (b.index, b.flipped, b.n_dots)
        assert b.rms_px == a.rms_px and b.exact_rms_px == a.exact_rms_px
        for model in ("dlt", "exact"):
            xa, oka = a.view(model).project(pts)
            xb, okb = b.view(model).project(pts)
            assert np.array_equal(oka, okb)
            assert np.allclose(xa[oka], xb[okb], atol=1e-9, rtol=0)  # JSON floats round-trip


def test_run_from_the_calibration_file_equals_the_in_memory_pipeline(dataset):
    from panodic.pipelines.conical import run_conical
    from panodic.pipelines.run_conical import conical_settings

    summary = run_config(dataset, progress=False)
    assert summary["calibration_source"] == "new"
    out = load_config(dataset).resolve("panodic-output")
    assert (out / "calibration.json").is_file()
    # the same images and settings through the pipeline with the in-memory calibrations
    cfg, _, cals = _calibrate(dataset)
    ref = [str(cfg.image_path(f"cam{k}", "ref")) for k in range(1, 5)]
    s = conical_settings(cfg, 392)
    mem = run_conical({"ref": ref}, cals, settings=s).states["ref"]
    with h5py.File(out / "results.h5") as h5:
        name = {h5["states"][g].attrs["name"]: g for g in h5["states"]}
        pts = h5[f"states/{name['ref']}/points"][()]
        valid = h5[f"states/{name['ref']}/valid"][()]
        inflated_valid = h5[f"states/{name['inflate']}/valid"][()]
    assert np.array_equal(valid, mem.valid) and valid.sum() > 300
    assert np.allclose(pts[valid], mem.points[valid], atol=1e-9, rtol=0)
    assert inflated_valid.sum() > 0.8 * valid.sum()  # the inflated state is measurable
    # the inflation is measured: mean circumferential stretch > 1 (truth lambda_theta = 1.10)
    assert 0.05 < summary["E1_mean"]["inflate"] < 0.2


def test_cached_calibration_is_reused_and_renewed_when_its_inputs_change(dataset):
    out = load_config(dataset).resolve("panodic-output")
    run_config(dataset, progress=False)  # finished states and calibration exist after this
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")}
    again = run_config(dataset, progress=False)
    assert again["calibration_source"] == "cached"
    assert {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")} == stamps
    # a calibration image rewritten (new mtime): recalibrated; same cameras, so states are kept
    img = dataset.parent / "calibration" / "cone_dots_water" / "cam2.tif"
    st = img.stat()
    os.utime(img, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    renewed = run_config(dataset, progress=False)
    assert renewed["calibration_source"] == "new"
    assert {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")} == stamps
    cal = json.loads((out / "calibration.json").read_text())
    assert cal["refraction"]["model"] == "cone-mirror" and len(cal["report"]["inputs_sha256"]) == 64


def test_a_calibration_file_of_another_rig_is_refused(dataset, tmp_path):
    from panodic.camera import Camera

    cam = Camera(np.diag([500.0, 500.0, 1.0]), None, np.eye(3), [0, 0, 100.0], (392, 294), "cam1")
    save_rig_calibration(tmp_path / "stereo.json", RigCalibration({"cam1": cam}))
    cfg = dataset.parent / "other_cal.toml"
    cfg.write_text(
        dataset.read_text().replace('file = ""', f'file = "{tmp_path / "stereo.json"}"', 1)
    )
    with pytest.raises(ConfigError, match="stereo.json.*not a conical-rig calibration"):
        run_config(cfg, progress=False)
