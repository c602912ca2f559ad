"""Bundle adjustment on synthetic projections of a prismatic dot target (no rendering)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.bundle import Observations, bundle_adjust, pnp_pose
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import InputError

K = intrinsic_matrix(3000.0, 3000.0, 1024.0, 768.0)
DIST = np.array([-0.08, 0.05, 2e-4, -1e-4, 0.0])


def _prism(half=12.5, n=7, z=(-10.0, 10.0, 5)):
    """Dots on the four faces of a square prism (axis z), face k has normal at 45 + 90 k deg."""
    s = np.linspace(-0.8 * half, 0.8 * half, n)
    zz = np.linspace(*z)
    pts, face = [], []
    for k in range(4):
        a = np.radians(45 + 90 * k)
        normal, tangent = np.array([np.cos(a), np.sin(a), 0]), np.array([-np.sin(a), np.cos(a), 0])
        for u in s:
            for w in zz:
                pts.append(half * normal + u * tangent + [0, 0, w])
                face.append(k)
    return np.array(pts), np.array(face)


def _rig(n_cams=4, distance=260.0):
    cams = []
    for k in range(n_cams):
        a = np.radians(90 * k)  # camera k looks at the corner between faces k-1 and k
        center = distance * np.array([np.cos(a), np.sin(a), 0.05])
        cams.append(
            Camera.look_at(K, center, [0, 0, 0], dist=DIST, image_size=(2048, 1536), name=f"c{k}")
        )
    return cams


def _observe(cams, pts, face, noise_px=0.0, seed=0):
    rng = np.random.default_rng(seed)
    obs = []
    for k, cam in enumerate(cams):
        ids = np.flatnonzero((face == k) | (face == (k - 1) % 4))  # two faces per camera
        xy, valid = cam.project(pts[ids])
        assert valid.all()
        obs.append(Observations(ids, xy + rng.normal(0, noise_px, xy.shape)))
    return obs


def _perturbed(cam, seed):
    rng = np.random.default_rng(seed)
    dr = Rotation.from_rotvec(rng.normal(0, np.radians(2.0), 3)).as_matrix()
    return cam.with_pose(dr @ cam.R, cam.t + rng.normal(0, 5.0, 3))


def _pose_error(a, b):
    rot = np.degrees(Rotation.from_matrix(a.R @ b.R.T).magnitude())
    return float(np.linalg.norm(a.center - b.center)), float(rot)


def test_noise_free_poses_recovered_to_1e9():
    pts, face = _prism()
    truth = _rig()
    obs = _observe(truth, pts, face)
    start = [_perturbed(c, k) for k, c in enumerate(truth)]
    res = bundle_adjust(start, pts, obs)
    assert res.rms_px < 1e-8
    for est, cam in zip(res.cameras, truth, strict=True):
        assert np.abs(est.R - cam.R).max() < 1e-9  # rotation matrix entries
        assert np.abs(est.t - cam.t).max() < 1e-9 * np.linalg.norm(cam.t)  # 1e-9 relative


def test_pnp_initialisation_then_bundle_with_noise():
    pts, face = _prism()
    truth = _rig()
    obs = _observe(truth, pts, face, noise_px=0.1, seed=4)
    start = [
        pnp_pose(c.with_pose(np.eye(3), [0, 0, 1.0]), pts, o)
        for c, o in zip(truth, obs, strict=True)
    ]
    res = bundle_adjust(start, pts, obs)
    assert 0.12 < res.rms_px < 0.15  # 0.1 px per coordinate: RMS distance ~0.1 * sqrt(2)
    for est, cam in zip(res.cameras, truth, strict=True):
        dc, dr = _pose_error(est, cam)
        # 0.1 px on 70 dots over a 25 mm target at 260 mm: a single-view pose is good to
        # ~0.1 mm (mostly along the view) and ~0.02 deg; bound at twice that
        assert dc < 0.2 and dr < 0.05


def test_intrinsics_and_distortion_refinement():
    """A closer rig (the target fills the image): K and distortion from 1 % / 20 % off."""
    pts, face = _prism(half=25.0, n=9, z=(-40.0, 40.0, 9))
    truth = _rig(distance=150.0)
    obs = _observe(truth, pts, face)
    k0 = K.copy()
    k0[0, 0] *= 1.01
    k0[1, 1] *= 0.99
    k0[0, 2] += 5.0
    start = [Camera(k0, 0.8 * DIST, c.R, c.t, c.image_size, c.name) for c in truth]
    start = [_perturbed(c, 10 + k) for k, c in enumerate(start)]
    res = bundle_adjust(start, pts, obs, refine_intrinsics=True, refine_distortion=True)
    assert res.rms_px < 1e-6  # noise-free: an exact fit exists
    for est, cam in zip(res.cameras, truth, strict=True):
        assert np.abs(est.K - cam.K).max() < 1e-5  # px
        assert np.abs(est.dist - cam.dist).max() < 1e-8


def test_target_refinement_absorbs_a_bent_target():
    """Fixed intrinsics, nominal target off by 20 um: refining it explains the images."""
    pts, face = _prism()
    truth = _rig()
    obs = _observe(truth, pts, face)
    bent = pts + np.random.default_rng(7).normal(0, 0.02, pts.shape)
    start = [_perturbed(c, k) for k, c in enumerate(truth)]
    rigid = bundle_adjust(start, bent, obs)
    refined = bundle_adjust(start, bent, obs, refine_target=True, target_sigma_mm=1.0)
    assert rigid.rms_px > 0.1  # 20 um ~ 0.23 px at this scale
    assert refined.rms_px < 0.1 * rigid.rms_px
    assert refined.target_points.shape == pts.shape


def test_robust_loss_ignores_outliers_and_input_errors():
    pts, face = _prism()
    truth = _rig()
    obs = _observe(truth, pts, face, noise_px=0.05, seed=1)
    xy = obs[0].xy_px.copy()
    xy[:5] += 25.0  # five gross mismatches
    obs[0] = Observations(obs[0].point_ids, xy)
    start = [_perturbed(c, k) for k, c in enumerate(truth)]
    res = bundle_adjust(start, pts, obs, reject_outliers_px=2.0)
    dc, dr = _pose_error(res.cameras[0], truth[0])
    assert dc < 0.1 and dr < 0.01
    assert res.inliers[0].sum() == len(xy) - 5 and not res.inliers[0][:5].any()
    with pytest.raises(InputError):
        bundle_adjust(start[:2], pts, obs)
    with pytest.raises(InputError):
        Observations([0, 1], np.zeros((3, 2)))
