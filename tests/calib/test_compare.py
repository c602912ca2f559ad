"""Calibration comparison (issue #11): a camera moved by a known amount is reported to 1 %."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.compare import compare_calibrations, convergence_point
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import InputError

K = intrinsic_matrix(5000.0, 5000.0, 1000.0, 750.0)


def _rig():
    return {
        "c0": Camera.look_at(K, [-100, -300, 0], [0, 0, 0], image_size=(2000, 1500), name="c0"),
        "c1": Camera.look_at(K, [100, -300, 0], [0, 0, 0], image_size=(2000, 1500), name="c1"),
    }


def _moved(cam, shift_mm, rotvec_rad, focal_scale=1.0):
    rot = cam.R @ Rotation.from_rotvec(rotvec_rad).as_matrix().T  # rotate about the centre
    center = cam.center + np.asarray(shift_mm)
    k = cam.K.copy()
    k[0, 0] *= focal_scale
    k[1, 1] *= focal_scale
    return Camera(k, cam.dist, rot, -rot @ center, cam.image_size, cam.name)


def test_known_motion_is_reported():
    old = _rig()
    new = dict(
        old,
        c1=_moved(
            old["c1"],
            [0.3, -0.4, 0.0],
            np.radians(0.25) * np.array([0, 0.6, 0.8]),
            focal_scale=1.002,
        ),
    )
    res = compare_calibrations(old, new, threshold_mm=0.05)
    c0, c1 = res.cameras
    assert c0.translation_mm == 0 and c0.rotation_deg == 0
    assert c1.translation_mm == pytest.approx(0.5, rel=0.01)  # issue #11: to 1 %
    assert c1.rotation_deg == pytest.approx(0.25, rel=0.01)
    assert c1.focal_change_pct == pytest.approx(0.2, rel=0.01)
    assert res.error_3d_rms_mm > 0.05 and res.exceeds_threshold
    assert np.allclose(res.volume_center, [0, 0, 0], atol=1e-9)  # axes meet at the origin


def test_unchanged_rig_has_zero_error_and_relative_frame():
    old = _rig()
    res = compare_calibrations(old, old, threshold_mm=1e-6)
    assert res.error_3d_max_mm < 1e-9 and not res.exceeds_threshold
    # moving the whole rig rigidly changes nothing relative to camera c0
    shift = Rotation.from_rotvec([0.01, 0.02, -0.03]).as_matrix()
    moved = {
        n: c.with_pose(c.R @ shift.T, c.t - c.R @ shift.T @ [1.0, 2.0, 3.0]) for n, c in old.items()
    }
    rel = compare_calibrations(old, moved, relative_to="c0")
    assert all(c.translation_mm < 1e-9 and c.rotation_deg < 1e-7 for c in rel.cameras)
    assert rel.error_3d_max_mm < 1e-6


def test_errors():
    with pytest.raises(InputError, match="share no camera"):
        compare_calibrations({"a": _rig()["c0"]}, {"b": _rig()["c1"]})
    with pytest.raises(InputError):
        convergence_point([_rig()["c0"]])
