"""`panodic run` on a stereo configuration: the twin end to end, and the calibration from a real
stereo set of boards against its true rig (DICe's simulated checkerboard pair, read through its
gold calibration file).

Twin: two 5 MP cameras 25 deg apart at 300 mm, at 0.12 of the pixels per side (294 x 246 px,
0.245 mm/px), one ray per pixel; a flat speckled plate stretched in its plane by 1.04 x 1.02
(E_xx = 0.0408, E_yy = 0.0202).
"""

import pathlib

import numpy as np
import pytest

from panodic.errors import ConfigError

SIM = pathlib.Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "calibration" / \
    "sim-checkerboard"


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    from panodic.twin.stereo_eval import stereo_twin_run

    out = tmp_path_factory.mktemp("stereo_run")
    return stereo_twin_run(out, scale=0.12, sample="plate", states=("ref", "stretch"),
                           board_poses=0, supersample=1, log=None,
                           overrides={"dic.step_px": "4", "output.report": "false",
                                      "output.formats": '["hdf5", "csv"]'})


def test_stereo_run_of_a_stretched_plate_against_ground_truth(plate_run):
    acc = plate_run["accuracy"]
    # the whole speckled plate is seen by both cameras: every lattice point should be measured
    # but those whose subset in camera 2 crosses the plate's edge (measured 97.7 %)
    assert acc["triangulated_fraction"] > 0.95
    ref, st = acc["states"]["ref"], acc["states"]["stretch"]
    # exact cameras (the twin's rig description), 0.245 mm/px, 11 px subsets: 0.03 mm = 0.12 px
    # of 3-D error (measured 0.0125 mm)
    assert ref["point_rms_mm"] < 0.03
    assert st["displacement_rms_mm"] < 0.035  # measured 0.017 mm of 0.61 mm
    # smoothed strain over 2.7 mm: bias < 5e-4, RMS < 1e-3 (measured -5e-5 / +1e-5, 2.9e-4)
    for key in ("E_xx", "E_yy"):
        assert abs(st[f"{key}_mean"] - st[f"{key}_true_mean"]) < 5e-4
        assert st[f"{key}_rms_error"] < 1e-3
    # the run predicts its own position SD within a factor 2 of the true error
    assert 0.5 < ref["position_sd_rms_mm"] / ref["point_rms_mm"] < 2.0


def test_stereo_results_are_in_the_plane_frame_with_nan_where_not_valid(plate_run):
    from panodic.io.results import load_results

    res = load_results(plate_run["run"]["files"]["hdf5"])
    assert res.metadata["surface"] == "plane"
    st = res.states[1]
    assert {"plane_x_mm", "plane_y_mm", "height_mm", "smoothed_E_xx"} <= set(st.point_fields)
    assert {"E_xx", "E_yy", "E_xy"} <= set(st.cell_fields)
    assert np.all(np.isnan(st.points[~st.valid]))
    assert np.all(np.isfinite(st.points[st.valid]))
    # the plate is flat: its heights over the fitted plane are the 3-D noise (< 0.05 mm)
    assert np.nanstd(res.states[0].point_fields["height_mm"]) < 0.05


def test_stereo_calibration_from_real_boards_matches_the_true_rig(tmp_path):
    """21 pairs of DICe's simulated 12 x 8 board (5 mm squares, 1920 x 1200 px) through the
    stereo rig's board calibration, against the true rig of DICe's gold file (read as any
    imported calibration file)."""
    if not SIM.is_dir():
        pytest.skip(f"{SIM} is absent (the shared real-data folder)")
    from panodic.io.calibration_formats import load_calibration
    from panodic.io.config import load_config
    from panodic.pipelines.run_stereo import StereoRunner
    from panodic.pipelines.stereo_calibration import measuring_cameras

    cfg_path = tmp_path / "panodic.toml"
    cfg_path.write_text(f"""[rig]
type = "stereo"
[calibration]
intrinsics = "checkerboard"
checkerboard_pattern = "{SIM}/0*_{{camera}}.jpeg"
checkerboard_inner_corners = [12, 8]
checkerboard_square_mm = 5.0
[images]
pattern = "images/{{state}}/{{camera}}.tif"
cameras = ["0", "1"]
states = ["ref"]
""")
    cal = StereoRunner.calibrate(load_config(cfg_path))
    gold = load_calibration(SIM / "sim_checkerboard_cal_gold.xml")
    true = measuring_cameras(gold, ["0", "1"])  # another tool's names, taken in its order
    got = measuring_cameras(cal, ["0", "1"])
    for g, c in zip(true, got, strict=True):
        # 10 poses: focal lengths within 0.1 %, principal point within 3 px (measured 0.02 %,
        # 1.4 px with all 21)
        assert np.allclose(np.diag(c.K)[:2], np.diag(g.K)[:2], rtol=1e-3)
        assert np.allclose(c.K[:2, 2], g.K[:2, 2], atol=3.0)
    rel = lambda a, b: (b.R @ a.R.T, b.t - b.R @ a.R.T @ a.t)  # noqa: E731
    (Rg, Tg), (Rc, Tc) = rel(*true), rel(*got)
    # baseline 123.5 mm: within 0.2 mm, the relative rotation within 0.05 deg (measured 0.07 mm,
    # 0.018 deg with all 21 pairs)
    assert np.linalg.norm(Tc - Tg) < 0.2
    angle = np.degrees(np.arccos(np.clip((np.trace(Rg @ Rc.T) - 1) / 2, -1, 1)))
    assert angle < 0.05


def test_stereo_target_keys_are_checked_before_any_work():
    import tomllib

    from panodic.io.config import validate
    from panodic.io.config_templates import template

    data = tomllib.loads(template("stereo"))
    data["calibration"]["target_file"] = "target.csv"
    with pytest.raises(ConfigError, match="calibration.target_file needs calibration.target_grid"):
        validate(data)
    data = tomllib.loads(template("surround"))
    data["calibration"]["target_file"] = "target.csv"  # the stereo rig's own key only
    with pytest.raises(ConfigError, match="unknown key calibration.target_file"):
        validate(data)
