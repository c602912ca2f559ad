"""Zhang calibration against OpenCV's reference values and DICe's simulated stereo rig (GT)."""

import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.zhang import (
    Pattern,
    calibrate_intrinsics,
    calibrate_intrinsics_from_images,
    calibrate_stereo,
    detect_in_images,
    detect_pattern,
    sensor_coverage,
)
from panodic.errors import CalibrationError, InputError

REF_LEFT_RMS_PX = 0.409  # OpenCV 5.1 calibrateCamera on left*.jpg (MANIFEST, a reference result)
REF_LEFT_FX_PX = 536.07
REF_STEREO_T = np.array([-3.344, 0.042, 0.053])  # squares


def _chessboards(shared_data, side):
    folder = shared_data("calibration", "opencv-chessboards")
    return sorted(folder.glob(f"{side}*.jpg"))


def _keys(result, tag):
    return [n.replace(tag, "") for n in result.views_used]


def test_opencv_reference_reproduced(shared_data):
    """OpenCV's sample recipe (11 px sub-pixel window, k3 free, all views) gives its own numbers."""
    pattern = Pattern("checkerboard", 9, 6, 1.0)
    opts = dict(subpix_window_px=11, fix_k3=False, reject_factor=None)
    left = calibrate_intrinsics_from_images(_chessboards(shared_data, "left"), pattern, **opts)
    right = calibrate_intrinsics_from_images(_chessboards(shared_data, "right"), pattern, **opts)
    assert len(left.views_used) == 13
    assert abs(left.rms_px - REF_LEFT_RMS_PX) <= 0.10 * REF_LEFT_RMS_PX  # issue #5: within 10 %
    assert abs(left.camera.K[0, 0] - REF_LEFT_FX_PX) <= 0.01 * REF_LEFT_FX_PX  # within 1 %
    stereo = calibrate_stereo(left, right, (_keys(left, "left"), _keys(right, "right")))
    # within 1 % of the reference translation (relative to its length)
    assert np.linalg.norm(stereo.t - REF_STEREO_T) <= 0.01 * np.linalg.norm(REF_STEREO_T)
    assert np.degrees(Rotation.from_matrix(stereo.R).magnitude()) < 1.0  # R ~ identity (0.3 deg)
    assert stereo.camera_b.t == pytest.approx(stereo.t)


def test_default_rejects_the_bad_view_and_improves_rms(shared_data):
    """Adaptive sub-pixel window + outlier rejection: left02 (1.2 px) dropped, RMS below 0.409."""
    pattern = Pattern("checkerboard", 9, 6, 1.0)
    left = calibrate_intrinsics_from_images(
        _chessboards(shared_data, "left"), pattern, subpix_window_px=11, fix_k3=False
    )
    assert [n for n, _ in left.views_rejected] == ["left02.jpg"]
    assert "outlier" in left.views_rejected[0][1]
    assert left.rms_px < 0.7 * REF_LEFT_RMS_PX
    assert np.all(left.per_view_rms_px <= 3.0 * np.median(left.per_view_rms_px))
    best = calibrate_intrinsics_from_images(
        _chessboards(shared_data, "left"), pattern, fix_k3=False
    )
    assert best.rms_px < 0.5 * REF_LEFT_RMS_PX  # adaptive window: ~0.18 px
    assert abs(best.camera.K[0, 0] - REF_LEFT_FX_PX) <= 0.01 * REF_LEFT_FX_PX
    assert 0.5 < best.coverage <= 1.0
    summary = best.summary()
    assert set(summary) >= {"rms_px", "K", "dist", "views_used", "views_rejected"}


def _dice_gold(path):
    root = ET.parse(path).getroot()
    cams = {}
    for plist in root.findall("ParameterList"):
        cams[plist.get("name")] = {
            p.get("name"): p.get("value") for p in plist.findall("Parameter")
        }
    return cams


def test_dice_sim_checkerboard_against_ground_truth(shared_data):
    folder = shared_data("calibration", "sim-checkerboard")
    gold = _dice_gold(folder / "sim_checkerboard_cal_gold.xml")
    pattern = Pattern("checkerboard", 12, 8, 5.0)
    cam0 = calibrate_intrinsics_from_images(sorted(folder.glob("*_0.jpeg")), pattern, fix_k3=False)
    cam1 = calibrate_intrinsics_from_images(sorted(folder.glob("*_1.jpeg")), pattern, fix_k3=False)
    assert len(cam0.views_used) == 21 and len(cam1.views_used) == 21
    for result, key in ((cam0, "CAMERA 0"), (cam1, "CAMERA 1")):
        fx, fy = float(gold[key]["FX"]), float(gold[key]["FY"])
        # issue #5: focal lengths within 0.2 % of the simulated rig's truth
        assert result.camera.K[0, 0] == pytest.approx(fx, rel=2e-3)
        assert result.camera.K[1, 1] == pytest.approx(fy, rel=2e-3)
        assert result.rms_px < 0.05  # noise-free renders: OpenCV reaches ~0.022 px
    stereo = calibrate_stereo(
        cam0, cam1, ([n[:2] for n in cam0.views_used], [n[:2] for n in cam1.views_used])
    )
    g = gold["CAMERA 1"]
    t_true = np.array([float(g["TX"]), float(g["TY"]), float(g["TZ"])])
    # DICe's Euler convention: R = Rz(gamma) Ry(beta) Rx(alpha), degrees, cam1_from_cam0
    r_true = Rotation.from_euler(
        "xyz", [float(g["ALPHA"]), float(g["BETA"]), float(g["GAMMA"])], degrees=True
    )
    assert np.linalg.norm(stereo.t - t_true) < 0.1  # mm, issue #5
    assert np.degrees((Rotation.from_matrix(stereo.R) * r_true.inv()).magnitude()) < 0.1  # deg


def test_missing_pattern_is_named_and_skipped(shared_data):
    images = _chessboards(shared_data, "left")[:4]
    blank = np.full((480, 640), 128, np.uint8)
    det = detect_in_images(
        [*images, blank],
        Pattern("checkerboard", 9, 6, 1.0),
        names=[p.name for p in images] + ["blank.png"],
    )
    assert det.names == tuple(p.name for p in images)
    assert det.skipped[0][0] == "blank.png" and "9 x 6 inner corners" in det.skipped[0][1]
    wrong = detect_in_images(images[:2], Pattern("checkerboard", 8, 6, 1.0))
    with pytest.raises(CalibrationError, match=r"left01\.jpg.*8 x 6 inner corners"):
        calibrate_intrinsics(wrong)


def test_pattern_validation_and_coverage():
    with pytest.raises(InputError):
        Pattern("hexagons", 9, 6, 1.0)
    with pytest.raises(InputError):
        Pattern("checkerboard", 9, 6, -1.0)
    obj = Pattern("asymmetric_circles", 4, 3, 2.0).object_points()
    assert obj[4].tolist() == [2.0, 2.0, 0.0]  # row 1 is shifted by one spacing
    pts = [np.array([[1.0, 1.0], [639.0, 479.0]])]
    assert sensor_coverage(pts, (640, 480), cells=(2, 2)) == 0.5


def test_circle_grid_detected_in_order():
    """A rendered 7 x 5 dot grid (4x supersampled disks): centres found in object-point order."""
    pattern = Pattern("circles", 7, 5, 40.0)
    obj = pattern.object_points()
    truth = obj[:, :2] + [100.0, 80.0]
    big = np.full((480 * 4, 640 * 4), 255, np.uint8)
    for x, y in truth:
        # pixel centres at integer coordinates: supersampled pixel k covers [k/4 - 3/8, ...]
        cv2_center = (int(round((x + 0.375) * 4 * 16)), int(round((y + 0.375) * 4 * 16)))
        cv2.circle(big, cv2_center, 12 * 4 * 16, 0, -1, lineType=cv2.LINE_AA, shift=4)
    image = big.reshape(480, 4, 640, 4).mean(axis=(1, 3)).astype(np.uint8)
    xy = detect_pattern(image, pattern)
    assert xy is not None
    assert np.abs(xy - truth).max() < 0.1  # px; 8-bit quantised, supersampled edges
