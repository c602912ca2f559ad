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

ROOT = pathlib.Path(__file__).resolve().parents[2]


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


def test_stereo_calibration_from_real_boards_matches_the_true_rig(tmp_path, shared_data):
    """21 pairs of DICe's simulated 12 x 8 board (5 mm squares, 1920 x 1200 px) through the
    stereo rig's board calibration, against the true rig of DICe's gold file (read as any
    imported calibration file)."""
    sim = shared_data("calibration", "sim-checkerboard")
    from panodic.calib.stereo_rig import measuring_cameras
    from panodic.io.calibration_formats import load_calibration
    from panodic.io.config import load_config
    from panodic.pipelines.run_stereo import StereoRunner

    cfg_path = tmp_path / "panodic.toml"
    cfg_path.write_text(f"""[rig]
type = "stereo"
[calibration]
intrinsics = "checkerboard"
checkerboard_pattern = "{sim}/0*_{{camera}}.jpeg"
checkerboard_inner_corners = [12, 8]
checkerboard_square_mm = 5.0
[images]
pattern = "images/{{state}}/{{camera}}.tif"
cameras = ["0", "1"]
states = ["ref"]
""")
    cal = StereoRunner.calibrate(load_config(cfg_path))
    gold = load_calibration(sim / "sim_checkerboard_cal_gold.xml")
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


@pytest.mark.slow
def test_stereo_run_of_a_stepped_plate_triangulates_its_speckled_roi(tmp_path):
    """The relief plate (a 3.7 mm step across it, a 4 mm boss) at 0.3 of the pixels (734 x 614
    px, 0.1 mm/px), calibrated from 7 rendered board pairs: the matcher crosses the depth edges
    from local feature starts, neighbour waves and edge subsets."""
    from panodic.twin.stereo_eval import stereo_twin_run

    r = stereo_twin_run(tmp_path, scale=0.3, sample="relief", states=("ref", "translate"),
                        board_poses=7, log=None, overrides={"output.report": "false"})
    acc = r["accuracy"]
    # of the points both cameras see (the step's wall and the strips the boss hides from
    # camera 2 cannot be triangulated): >= 95 % (measured 95.9 %; 93.1 % of all)
    assert acc["triangulated_fraction_of_both"] >= 0.95
    ref, tr = acc["states"]["ref"], acc["states"]["translate"]
    # 0.1 mm/px, 11 px subsets: shape within 0.025 mm after a rigid fit (measured 0.012 mm);
    # the 1.12 mm translation within 0.015 mm RMS (measured 0.0077 mm); strain of a rigid
    # motion below 1e-3 RMS (measured 3e-4)
    assert ref["shape_rms_mm"] < 0.025
    assert tr["displacement_rms_mm"] < 0.015
    assert tr["E_xx_rms_error"] < 1e-3 and tr["E_yy_rms_error"] < 1e-3


@pytest.mark.slow
def test_stereo_run_on_multidic_real_cylinder_moved_rigidly(shared_data, tmp_path):
    """MultiDIC's real pair (201, 202) through the stereo rig's ``panodic run``
    (benchmarks/stereo_multidic.py at a 20 px step, a third of the checkerboards): checkerboard
    intrinsics + DLT on the 3-D dot target, the speckled cylinder in configurations 1-3 (rigid
    motions: true strain 0)."""
    import importlib.util

    data = shared_data("multidic")
    spec = importlib.util.spec_from_file_location("stereo_multidic",
                                                  ROOT / "benchmarks" / "stereo_multidic.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    # a 20 px step: 2.6 mm triangles, a 10 mm gauge (4 triangles: the smoothed fit needs them)
    out = bench.main(["--data", str(data), "--out", str(tmp_path), "--step", "20",
                      "--gauge", "10", "--checkerboard-step", "3"])
    # MultiDIC's own reconstruction of its shared dots: 0.060 mm RMS; ours within 0.09 mm
    # (measured 0.062 mm; 0.059 mm with every checkerboard)
    assert out["dots_3d"]["multidic_columns_rms_mm"] < 0.09
    assert out["reference_points"] > 0.9 * out["grid_points"]
    # the speckled tube is the 57 mm calibration cylinder's size (not stated: 0.2 mm)
    assert abs(out["radius_mm"] - 57.0) < 0.2
    for name in ("2", "3"):
        floor = out["noise_floor"][name]
        # non-rigid displacement of a rigid motion: below 0.03 mm RMS (measured 0.0136 / 0.0139
        # mm)
        assert floor["displacement_rms_mm"] < 0.03
        st = out["strain"][name]
        # true strain 0: E_cc, E_aa within 0.003 RMS (measured <= 0.0013 over 5 mm at a 12 px
        # step with every checkerboard)
        for k in ("smoothed_E_cc", "smoothed_E_aa"):
            assert st[k]["rms"] < 0.003, (name, k, st[k])


@pytest.mark.slow
def test_stereo_target_calibration_on_multidic_dots(shared_data, tmp_path):
    """The stereo rig's 3-D target calibration on MultiDIC's real cylinder target (20 x 14
    dots, 201/202), intrinsics from 5 of each camera's real checkerboards (~20 s)."""
    import importlib.util

    from panodic.io.config import load_config
    from panodic.pipelines.run_stereo import StereoRunner

    data = shared_data("multidic")
    spec = importlib.util.spec_from_file_location("stereo_multidic",
                                                  ROOT / "benchmarks" / "stereo_multidic.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    cfg = bench.write_config(tmp_path, data, checkerboard_step=5)
    cal = StereoRunner.calibrate(load_config(cfg))
    for cam, dots in (("201", 180), ("202", 200)):  # the columns each camera sees whole
        e = cal.report["cameras"][cam]
        assert e["dots_used"] == dots
        assert e["rms_px"] < 0.5  # DLT on the undistorted dots (measured 0.345 / 0.347 px)
    err = bench.dot_errors(cal)
    # MultiDIC's shared dots (printed columns 5-9): 0.060 mm RMS by MultiDIC itself; measured
    # 0.057 mm here
    assert err["multidic_columns_dots"] == 100
    assert err["multidic_columns_rms_mm"] < 0.07
