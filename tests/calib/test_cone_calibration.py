"""DLT calibration of the pDIC cameras from rendered cone-dot images (METHODS §5, issue #7)."""

import numpy as np
import pytest

from panodic.calib.cone import calibrate_cone_camera, cone_dot_layout
from panodic.errors import CalibrationError
from panodic.rigs import ConicalRig
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, render
from panodic.synth.targets import cone_dot_band

SCALE = 0.2  # 653 x 490 px images (a fifth of the 3264 x 2448 sensor) keep the test fast


@pytest.fixture(scope="module")
def rig():
    return ConicalRig().scaled(SCALE)


@pytest.fixture(scope="module")
def band(rig):
    return cone_dot_band(rig.half_angle_rad, rig.dot_band_h_range_mm, rig.dot_rings,
                         rig.dots_per_ring, rig.dot_diameter_mm)


@pytest.fixture(scope="module")
def images(rig, band):
    views = rig.calibration_views(fast)
    return [render(views[k], Scene((band,)), supersample=2, noise_sigma=0.005, rng=k).image
            for k in range(4)]


def test_layout_is_the_rendered_dot_band(rig, band):
    # same machined part: the layout must equal the renderer's dots to round-off (1e-12 mm)
    assert np.abs(cone_dot_layout(rig).points - band.dot_points()).max() < 1e-12


@pytest.mark.parametrize("k", [0, 1])  # camera 1 is seen through the fold mirror (flipped)
def test_dlt_from_cone_dots(rig, images, k):
    cal = calibrate_cone_camera(images[k], rig, k, source=f"cam{k + 1}.tif", exact=True)
    assert cal.flipped == bool(rig.reflections[k] % 2)
    assert cal.n_dots == cal.n_expected == 108
    # sub-pixel dot centres on 8-bit noisy images: 0.1 px RMS is generous (measured ~0.03 px)
    assert cal.rms_px < 0.1
    # the exact model (in-air intrinsics, pose through the water) recovers the design camera
    # centre: 0.05 mm at 200 mm distance is ~1e-3 px of parallax per mm of depth
    true_c = rig.virtual_cameras()[k].center
    assert np.linalg.norm(cal.exact.center - true_c) < 0.05
    assert cal.exact_rms_px < 0.15
    # the DLT absorbs the water: its centre is far from the true one along the axis (apparent
    # depth), not across it
    d = np.asarray(cal.camera.center) - true_c
    assert abs(d[2]) > 10 and np.hypot(d[0], d[1]) < 1.0


def test_too_few_dots_names_camera_and_file(rig, images):
    blank = np.full_like(images[0], 200)
    with pytest.raises(CalibrationError, match=r"camera 2 \(blank\.tif\).*cone dots"):
        calibrate_cone_camera(blank, rig, 1, source="blank.tif")


def test_misordered_camera_is_detected(rig, images):
    # camera 2's image handed in as camera 4's: its centre is on the wrong side of the axis
    with pytest.raises(CalibrationError, match=r"camera 4 \(cam2\.tif\).*camera order"):
        calibrate_cone_camera(images[1], rig, 3, source="cam2.tif")


def test_wrong_handedness_is_explained(rig, images):
    # camera 1's image without the fold-mirror flip: no proper camera fits
    with pytest.raises(CalibrationError, match=r"camera 1 \(cam1\.tif\).*mirror-reversed"):
        calibrate_cone_camera(images[0], rig, 0, source="cam1.tif", flipped=False)
