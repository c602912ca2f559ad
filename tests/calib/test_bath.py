"""Square-bath (multi-biprism) calibration through the walls, exact Snell model (method (c))."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.bath import BathObservation, calibrate_square_bath
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import InputError
from panodic.optics.biprism import SquareBath, biprism_views

TRUE_BATH = SquareBath(
    center=[0.0, 0.0, 0.0],
    inner_half_width_mm=45.0,
    wall_thickness_mm=5.0,
    n_wall=1.49,
    n_liquid=1.333,
    height_range_mm=(-60.0, 60.0),
)


def _prism(half=12.5):
    s = np.linspace(-10.0, 10.0, 6)
    pts, normals = [], []
    for a in np.radians([0.0, 90.0, 180.0, 270.0]):
        n, tng = np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])
        pts += [half * n + u * tng + [0.0, 0.0, z] for u in s for z in np.linspace(-15.0, 15.0, 6)]
        normals += [n] * 36
    return np.array(pts), np.array(normals)


def _rig():
    k = intrinsic_matrix(3500.0, 3500.0, 1024.0, 768.0)
    cams = []
    for j, a in enumerate(np.radians([45.0, 135.0, 225.0, 315.0])):
        center = [260.0 * np.cos(a), 260.0 * np.sin(a), 8.0]
        cams.append(Camera.look_at(k, center, [0, 0, 0], image_size=(2048, 1536), name=f"c{j}"))
    return cams


def _observe(cams, target, normals):
    obs = []
    for j, cam in enumerate(cams):
        for view in biprism_views(cam, TRUE_BATH):
            xy, ok = view.project(target)
            facing = np.einsum("ij,ij->i", cam.center - target, normals) > 0
            ids = np.flatnonzero(ok & facing)
            if len(ids):
                obs.append(BathObservation(j, view.face, ids, xy[ids]))
    return obs


def test_bath_and_poses_recovered_from_nominal():
    target, normals = _prism()
    truth = _rig()
    obs = _observe(truth, target, normals)
    assert {o.face for o in obs} == {"+x", "-x", "+y", "-y"} and len(obs) >= 8
    rng = np.random.default_rng(2)
    start_cams = [
        c.with_pose(
            Rotation.from_rotvec(rng.normal(0, 0.003, 3)).as_matrix() @ c.R,
            c.t + rng.normal(0, 1.0, 3),
        )
        for c in truth
    ]
    nominal = SquareBath(
        center=[0.4, -0.3, 0.0],
        inner_half_width_mm=45.5,
        wall_thickness_mm=5.4,
        n_wall=1.49,
        n_liquid=1.34,
        height_range_mm=(-60.0, 60.0),
    )
    res = calibrate_square_bath(start_cams, target, obs, nominal)
    assert res.rms_px < 1e-9
    b = res.bath
    # issue #5 asks 0.01 mm / 0.01 deg on the twin; noise-free synthetic projections allow 1e-6
    assert np.abs(b.center[:2]).max() < 1e-6
    assert b.inner_half_width_mm == pytest.approx(45.0, abs=1e-6)
    assert b.wall_thickness_mm == pytest.approx(5.0, abs=1e-6)
    assert b.n_liquid == pytest.approx(1.333, abs=1e-8)
    for est, cam in zip(res.cameras, truth, strict=True):
        assert np.linalg.norm(est.center - cam.center) < 1e-6
        assert np.degrees(Rotation.from_matrix(est.R @ cam.R.T).magnitude()) < 1e-6


def test_bad_observations():
    with pytest.raises(InputError):
        BathObservation(0, "+z", [0], [[0.0, 0.0]])
    with pytest.raises(InputError, match="camera 3"):
        calibrate_square_bath(
            _rig()[:1], np.zeros((1, 3)), [BathObservation(3, "+x", [0], [[1, 2]])], TRUE_BATH
        )


@pytest.mark.slow
def test_bath_with_noise_and_measured_thickness():
    """0.05 px noise. The wall thickness trades against the half width (n_wall ~ n_liquid): with
    it refined both wander by ~0.1 mm; measured (fixed): centre and half width to 0.01 mm."""
    target, normals = _prism()
    truth = _rig()
    rng = np.random.default_rng(2)
    obs = [
        BathObservation(o.camera, o.face, o.point_ids, o.xy_px + rng.normal(0, 0.05, o.xy_px.shape))
        for o in _observe(truth, target, normals)
    ]
    nominal = SquareBath(
        center=[0.4, -0.3, 0.0],
        inner_half_width_mm=45.5,
        wall_thickness_mm=5.0,
        n_wall=1.49,
        n_liquid=1.34,
        height_range_mm=(-60.0, 60.0),
    )
    res = calibrate_square_bath(truth, target, obs, nominal, refine_thickness=False)
    assert 0.05 < res.rms_px < 0.09  # ~0.05 * sqrt(2)
    assert np.abs(res.bath.center[:2]).max() < 0.01  # mm
    assert abs(res.bath.inner_half_width_mm - 45.0) < 0.01  # mm
    assert abs(res.bath.n_liquid - 1.333) < 1e-3
