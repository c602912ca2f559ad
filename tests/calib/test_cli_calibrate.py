"""``panodic calibrate intrinsics`` and ``panodic calibrate compare`` end to end."""

import json

import numpy as np
import pytest

from panodic.camera.io import load_camera_json
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.cli.main import main
from panodic.io.calibration_files import RigCalibration, save_rig_calibration
from panodic.io.calibration_formats import load_calibration


def test_intrinsics_json_summary(shared_data, tmp_path, capsys):
    images = sorted(shared_data("calibration", "opencv-chessboards").glob("left*.jpg"))
    out = tmp_path / "left.json"
    rc = main(
        [
            "calibrate",
            "intrinsics",
            *map(str, images),
            "--checkerboard",
            "9x6",
            "--square-mm",
            "1",
            "--k3",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) >= {"rms_px", "K", "dist", "views_used", "views_rejected"}
    assert len(summary["views_used"]) == 13 and summary["rms_px"] < 0.3
    assert summary["K"][0][0] == pytest.approx(536.07, rel=0.01)  # OpenCV reference fx, 1 %
    assert load_camera_json(out).K[0, 0] == pytest.approx(summary["K"][0][0])


def test_intrinsics_bad_input_is_one_line(shared_data, capsys):
    images = sorted(shared_data("calibration", "opencv-chessboards").glob("left0[12].jpg"))
    rc = main(
        ["calibrate", "intrinsics", *map(str, images), "--checkerboard", "7x7", "--square-mm", "1"]
    )
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "left01.jpg" in err[-1] and "7 x 7 inner corners" in err[-1]


def test_compare_reports_known_motion(tmp_path, capsys):
    k = intrinsic_matrix(5000.0, 5000.0, 1000.0, 750.0)
    old = {
        "c0": Camera.look_at(k, [-100, -300, 0], [0, 0, 0], image_size=(2000, 1500), name="c0"),
        "c1": Camera.look_at(k, [100, -300, 0], [0, 0, 0], image_size=(2000, 1500), name="c1"),
    }
    c1 = old["c1"]
    new = dict(
        old, c1=c1.with_pose(c1.R, c1.t - c1.R @ np.array([0.0, 0.0, 0.8]))
    )  # centre +0.8 mm z
    save_rig_calibration(tmp_path / "a.json", RigCalibration(old))
    save_rig_calibration(tmp_path / "b.json", RigCalibration(new))
    rc = main(
        [
            "calibrate",
            "compare",
            str(tmp_path / "a.json"),
            str(tmp_path / "b.json"),
            "--threshold-mm",
            "0.01",
            "--json",
        ]
    )
    assert rc == 0
    captured = capsys.readouterr()
    res = json.loads(captured.out)
    assert res["cameras"][1]["translation_mm"] == pytest.approx(0.8, rel=0.01)
    assert res["exceeds_threshold"] and "recalibrate" in captured.err


def test_stereo_writes_a_rig_calibration(shared_data, tmp_path, capsys):
    folder = shared_data("calibration", "opencv-chessboards")
    left, right = sorted(folder.glob("left*.jpg")), sorted(folder.glob("right*.jpg"))
    out = tmp_path / "rig.json"
    rc = main(
        [
            "calibrate",
            "stereo",
            "--left",
            *map(str, left),
            "--right",
            *map(str, right),
            "--checkerboard",
            "9x6",
            "--square-mm",
            "1",
            "--k3",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    # OpenCV reference |T| = 3.344 squares; within 1 % (adaptive window + view rejection)
    assert np.linalg.norm(summary["t_mm"]) == pytest.approx(3.3448, rel=0.01)
    rig = load_calibration(out)
    assert list(rig.cameras) == ["left", "right"] and rig.report["stereo_rms_px"] < 0.3
    assert np.allclose(rig.cameras["right"].t, summary["t_mm"])
    rc = main(
        [
            "calibrate",
            "stereo",
            "--left",
            str(left[0]),
            "--right",
            *map(str, right[:2]),
            "--checkerboard",
            "9x6",
            "--square-mm",
            "1",
        ]
    )
    assert rc == 2 and "same order" in capsys.readouterr().err


def test_import_prints_the_file_numbers_and_writes_panodic_json(tmp_path, capsys):
    import pathlib

    data = pathlib.Path(__file__).resolve().parents[1] / "data" / "calibration_files" / "opencv"
    args = ["calibrate", "import", str(data / "elektronik_intrinsics.yml"), "--extrinsics",
            str(data / "elektronik_extrinsics.yml")]
    assert main(args) == 2  # stereo_calib stores no image size: one line naming the flag
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "elektronik_intrinsics.yml" in err[0] and "--image-size" in err[0]
    out = tmp_path / "rig.json"
    assert main(args + ["--image-size", "752x480", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["cameras"][0]["fx_px"] == 7.1692044306224375e002
    assert summary["baseline_mm"] == pytest.approx(60.1181, abs=1e-4)  # |T| of extrinsics.yml
    back = load_calibration(out)
    assert back.cameras["cam1"].t[0] == -6.0117850936771532e001


def _advised_flags(message: str) -> list[str]:
    import re

    return re.findall(r"(--[a-z][a-z-]+)", message)


def test_compare_errors_advise_options_that_exist(tmp_path, capsys):
    # one camera has no convergence point (the working volume's centre must be given), and
    # calibrations naming their cameras differently share none: each message advises a flag of
    # `panodic calibrate compare`, and following its advice works
    k = intrinsic_matrix(5000.0, 5000.0, 1000.0, 750.0)
    cam = Camera.look_at(k, [0, -300, 0], [0, 0, 0], image_size=(2000, 1500), name="c0")
    save_rig_calibration(tmp_path / "one.json", RigCalibration({"c0": cam}))
    moved = cam.with_pose(cam.R, cam.t - cam.R @ np.array([0.5, 0.0, 0.0]))  # centre +0.5 mm x
    save_rig_calibration(tmp_path / "other_name.json", RigCalibration({"left": moved}))
    args = ["calibrate", "compare", str(tmp_path / "one.json")]

    assert main([*args, str(tmp_path / "one.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and _advised_flags(err[0]) == ["--volume-center-mm"]
    assert main([*args, str(tmp_path / "one.json"), "--volume-center-mm", "0", "0", "0",
                 "--json"]) == 0
    res = json.loads(capsys.readouterr().out)  # one camera: image motion, no 3-D error
    assert res["cameras"][0]["image_shift_px"] == pytest.approx(0.0, abs=1e-9)

    assert main([*args, str(tmp_path / "other_name.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and _advised_flags(err[0]) == ["--by-order"]
    assert main([*args, str(tmp_path / "other_name.json"), "--by-order",
                 "--volume-center-mm", "0", "0", "0", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["cameras"][0]["translation_mm"] == pytest.approx(0.5, rel=1e-6)

    assert main([*args, str(tmp_path / "one.json"), "--relative-to", "c9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--relative-to" in err[0] and "c9" in err[0]
