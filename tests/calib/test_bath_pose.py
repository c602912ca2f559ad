"""Square-bath calibration with the wall pose (yaw, tilt), the empty-bath protocol and priors."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.bath import BathObservation, calibrate_square_bath
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import InputError
from panodic.optics.biprism import SquareBath, biprism_views

TRUE = SquareBath([0.3, -0.2, 0.0], 45.0, 5.0, n_wall=1.49, n_liquid=1.333,
                  height_range_mm=(-60.0, 60.0), yaw_rad=math.radians(0.4),
                  tilt_rad=(math.radians(0.05), math.radians(-0.03)))
NOMINAL = SquareBath([0.0, 0.0, 0.0], 45.3, 5.2, n_wall=1.49, n_liquid=1.34,
                     height_range_mm=(-60.0, 60.0))


def _empty(b):
    return SquareBath(b.center, b.inner_half_width_mm, b.wall_thickness_mm, b.n_wall, 1.0, 1.0,
                      b.height_range_mm, b.yaw_rad, b.tilt_rad)


def _prism(half=12.5, n=8):
    s = np.linspace(-10.0, 10.0, n)
    pts, normals = [], []
    for a in np.radians([0.0, 90.0, 180.0, 270.0]):
        nrm, tng = np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])
        pts += [half * nrm + u * tng + [0.0, 0.0, z] for u in s for z in np.linspace(-30, 30, n)]
        normals += [nrm] * (n * n)
    return np.array(pts), np.array(normals)


def _rig():
    k = intrinsic_matrix(3500.0, 3500.0, 1024.0, 768.0)
    return [Camera.look_at(k, [260.0 * np.cos(a), 260.0 * np.sin(a), 8.0], [0, 0, 0],
                           image_size=(2048, 1536), name=f"c{j}")
            for j, a in enumerate(np.radians([45.0, 135.0, 225.0, 315.0]))]


def _observe(cams, target, normals, *, empty=True, air=True, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    obs = []
    for j, cam in enumerate(cams):
        facing = np.einsum("ij,ij->i", cam.center - target, normals) > 0
        views = [(v, True) for v in biprism_views(cam, TRUE)]
        views += [(v, False) for v in biprism_views(cam, _empty(TRUE))] if empty else []
        for view, filled in views:
            xy, ok = view.project(target)
            ids = np.flatnonzero(ok & facing)
            obs.append(BathObservation(j, view.face, ids,
                                       xy[ids] + rng.normal(0, noise, (len(ids), 2)),
                                       filled=filled))
        if air:
            xy, ok = cam.project(target)
            ids = np.flatnonzero(ok & facing)
            obs.append(BathObservation(j, "air", ids, xy[ids] + rng.normal(0, noise,
                                                                          (len(ids), 2))))
    return obs


def _start(cams, seed=3):
    rng = np.random.default_rng(seed)
    return [c.with_pose(Rotation.from_rotvec(rng.normal(0, 0.002, 3)).as_matrix() @ c.R,
                        c.t + rng.normal(0, 0.5, 3)) for c in cams]


def _pose_errors(b):
    tilt = math.degrees(math.acos(min(1.0, float(b.axis @ TRUE.axis))))
    return (float(np.abs(b.center[:2] - TRUE.center[:2]).max()),
            abs(math.degrees(b.yaw_rad - TRUE.yaw_rad)), tilt)


def test_pose_thickness_and_cameras_from_nominal_noise_free():
    target, normals = _prism()
    truth = _rig()
    res = calibrate_square_bath(_start(truth), target, _observe(truth, target, normals), NOMINAL,
                                refine_yaw=True, refine_tilt=True)
    assert res.rms_px < 1e-8
    centre, yaw, tilt = _pose_errors(res.bath)
    # exact synthetic projections: everything to the solver tolerance (1e-6 mm / deg)
    assert centre < 1e-6 and yaw < 1e-6 and tilt < 1e-6
    assert res.bath.wall_thickness_mm == pytest.approx(5.0, abs=1e-6)
    assert res.bath.inner_half_width_mm == pytest.approx(45.0, abs=1e-6)
    for est, cam in zip(res.cameras, truth, strict=True):
        assert np.linalg.norm(est.center - cam.center) < 1e-6


def test_empty_bath_images_fix_the_thickness_under_noise():
    """Issue #5: wall pose and thickness to 0.01 mm / 0.01 deg with 0.05 px detection noise. The
    protocol: in-air, empty-bath and filled-bath images of the unmoved target (256 dots)."""
    target, normals = _prism()
    truth = _rig()
    obs = _observe(truth, target, normals, noise=0.05, seed=1)
    res = calibrate_square_bath(_start(truth), target, obs, NOMINAL, refine_yaw=True,
                                refine_tilt=True, sigma_px=0.05)
    assert 0.05 < res.rms_px < 0.09  # ~0.05 * sqrt(2): the model fits to the noise
    centre, yaw, tilt = _pose_errors(res.bath)
    assert centre < 0.01 and yaw < 0.01 and tilt < 0.01  # mm, deg, deg (issue #5)
    assert abs(res.bath.wall_thickness_mm - 5.0) < 0.01  # mm (issue #5)
    assert abs(res.bath.inner_half_width_mm - 45.0) < 0.01  # mm
    # the reported 1-sigma is consistent with those errors and far below the goal
    assert res.std["wall_thickness_mm"] < 0.003 and res.std["yaw_deg"] < 0.003


def test_water_images_alone_leave_the_thickness_to_the_half_width():
    """Without the empty bath the thickness and the inner half width trade off (correlation ~ -1,
    1-sigma several times the empty-bath protocol's): what the covariance must show."""
    target, normals = _prism()
    truth = _rig()
    with_empty = calibrate_square_bath(truth, target, _observe(truth, target, normals), TRUE,
                                       refine_yaw=True, sigma_px=0.05, max_nfev=3)
    water = calibrate_square_bath(truth, target, _observe(truth, target, normals, empty=False),
                                  TRUE, refine_yaw=True, sigma_px=0.05, max_nfev=3)
    assert water.correlation < -0.99
    assert water.std["wall_thickness_mm"] > 10 * with_empty.std["wall_thickness_mm"]


def test_prior_and_bad_input():
    target, normals = _prism(n=4)
    truth = _rig()
    obs = _observe(truth, target, normals, empty=False)
    res = calibrate_square_bath(truth, target, obs, TRUE, refine_yaw=True, sigma_px=0.05,
                                priors={"wall_thickness_mm": (5.0, 0.002)}, max_nfev=3)
    assert res.std["wall_thickness_mm"] < 0.002  # the micrometer prior bounds it
    with pytest.raises(InputError, match="priors"):
        calibrate_square_bath(truth, target, obs, TRUE, priors={"width": (1.0, 0.1)},
                              sigma_px=0.05)
    with pytest.raises(InputError, match="sigma_px"):
        calibrate_square_bath(truth, target, obs, TRUE, priors={"n_liquid": (1.333, 1e-4)})
    with pytest.raises(InputError, match="target pose 2"):
        calibrate_square_bath(truth, target, [BathObservation(0, "+x", [0], [[1.0, 2.0]], 2)],
                              TRUE)
