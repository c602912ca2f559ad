"""11-parameter DLT: recovery on synthetic cameras, degeneracy refusal, decomposition, rays,
triangulation (METHODS §3 validation list)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.camera import (
    Camera,
    DLTCamera,
    decompose_projection,
    estimate_dlt,
    intrinsic_matrix,
    triangulate_dlt,
)
from panodic.errors import DegenerateInputError, InputError

SIZE = (3264, 2448)
K = intrinsic_matrix(2400.0, 2380.0, 1630.5, 1221.0, skew=0.0)
R = Rotation.from_rotvec([0.3, -0.5, 0.2]).as_matrix()
CENTER = np.array([-60.0, 40.0, -240.0])


def _camera(k=K, rot=R, center=CENTER):
    rot = np.asarray(rot)
    return Camera(k, None, rot, -rot @ np.asarray(center), SIZE)


def _target_points(cam, n, rng, half=25.0, around=None):
    """n random points in a cube of half-width ``half`` mm around ``around`` (default: origin)."""
    c = np.zeros(3) if around is None else around
    pts = c + rng.uniform(-half, half, (n, 3))
    assert cam.project(pts)[1].all()
    return pts


def _rel(a, b):
    return np.linalg.norm(np.asarray(a) - b) / np.linalg.norm(b)


@pytest.mark.parametrize("refine", [False, True])
def test_noise_free_recovers_K_R_center(refine):
    rng = np.random.default_rng(10)
    cam = _camera()
    pts = _target_points(cam, 60, rng)
    xy, _ = cam.project(pts)
    res = estimate_dlt(pts, xy, refine=refine)
    k, rot, t = decompose_projection(res.P)
    # 1e-9 relative (METHODS §3): exact data, Hartley normalisation keeps the SVD well conditioned
    assert _rel(k, K) < 1e-9
    assert _rel(rot, R) < 1e-9
    assert _rel(-rot.T @ t, CENTER) < 1e-9
    assert res.rms_px < 1e-8  # px; round-off only
    assert res.residuals_px.shape == (60, 2)
    dcam = res.camera(SIZE)
    assert _rel(dcam.center, CENTER) < 1e-9
    # L is P scaled so that P34 = 1
    np.testing.assert_allclose(res.L, (res.P / res.P[2, 3]).ravel()[:11], rtol=1e-12)


def _pose_jacobian_cov(cam, pts, sigma):
    """Predicted centre covariance sigma^2 (J^T J)^-1 over (fx fy s cx cy, rotvec, C)."""

    def proj(q):
        k = intrinsic_matrix(q[0], q[1], q[3], q[4], q[2])
        rot = Rotation.from_rotvec(q[5:8]).as_matrix()
        h = (pts - q[8:11]) @ rot.T @ k.T
        return (h[:, :2] / h[:, 2:]).ravel()

    q0 = np.r_[
        K[0, 0], K[1, 1], K[0, 1], K[0, 2], K[1, 2], Rotation.from_matrix(R).as_rotvec(), CENTER
    ]
    steps = np.r_[1e-3 * np.ones(5), 1e-7 * np.ones(3), 1e-5 * np.ones(3)]
    jac = np.column_stack(
        [
            (proj(q0 + np.eye(11)[i] * steps[i]) - proj(q0 - np.eye(11)[i] * steps[i]))
            / (2 * steps[i])
            for i in range(11)
        ]
    )
    return sigma**2 * np.linalg.inv(jac.T @ jac)[8:, 8:]


def test_noise_gives_expected_rms_and_center_within_covariance():
    rng = np.random.default_rng(11)
    cam = _camera()
    pts = _target_points(cam, 100, rng)
    xy, _ = cam.project(pts)
    sigma = 0.1 / np.sqrt(2)  # px per coordinate: 0.1 px RMS image-point error (2-D)
    cov = _pose_jacobian_cov(cam, pts, sigma)
    info = np.linalg.inv(cov)
    rms, d2 = [], []
    for _ in range(30):
        res = estimate_dlt(pts, xy + rng.normal(0, sigma, xy.shape))
        rms.append(res.rms_px)
        e = res.camera(SIZE).center - CENTER
        d2.append(e @ info @ e)
    # residual RMS of a least-squares fit: 0.1 px * sqrt((2N - 11) / 2N); 5 % covers 30 trials
    expect = 0.1 * np.sqrt((200 - 11) / 200)
    assert abs(np.mean(rms) - expect) < 0.05 * expect
    # Mahalanobis d^2 of the centre error ~ chi2(3): mean 3, sd of a 30-trial mean 0.45
    assert 1.5 < np.mean(d2) < 5.0


def test_refinement_never_worse_than_linear():
    rng = np.random.default_rng(12)
    cam = _camera()
    pts = _target_points(cam, 40, rng)
    xy = cam.project(pts)[0] + rng.normal(0, 0.5, (40, 2))
    res = estimate_dlt(pts, xy, refine=True)
    assert res.rms_px <= res.linear_rms_px + 1e-12


def test_coplanar_points_raise_clear_error():
    rng = np.random.default_rng(13)
    cam = _camera()
    pts = rng.uniform(-25, 25, (50, 3))
    pts[:, 2] = 0.3 * pts[:, 0] - 0.2 * pts[:, 1] + 5.0  # one tilted plane
    xy, _ = cam.project(pts)
    with pytest.raises(DegenerateInputError, match="coplanar.*two or more faces"):
        estimate_dlt(pts, xy)


def test_collinear_and_coincident_points_raise():
    cam = _camera()
    line = np.outer(np.linspace(-20, 20, 10), [1.0, 2.0, 0.5])
    with pytest.raises(DegenerateInputError):
        estimate_dlt(line, cam.project(line)[0])
    same = np.ones((8, 3))
    with pytest.raises(DegenerateInputError, match="coincide"):
        estimate_dlt(same, cam.project(same)[0])


def test_too_few_points_raise():
    rng = np.random.default_rng(14)
    cam = _camera()
    pts = _target_points(cam, 5, rng)
    with pytest.raises(DegenerateInputError, match="at least 6"):
        estimate_dlt(pts, cam.project(pts)[0])
    # six general points are enough for an exact solve
    pts6 = _target_points(cam, 6, rng)
    res = estimate_dlt(pts6, cam.project(pts6)[0], refine=False)
    assert _rel(res.camera(SIZE).center, CENTER) < 1e-6  # minimal set: less well conditioned


def test_bad_shapes_and_nan_raise():
    with pytest.raises(InputError):
        estimate_dlt(np.zeros((10, 3)), np.zeros((9, 2)))
    pts = np.random.default_rng(0).uniform(-1, 1, (10, 3))
    xy = np.zeros((10, 2))
    xy[3] = np.nan
    with pytest.raises(InputError, match="NaN"):
        estimate_dlt(pts, xy)


def _dlt_l12_fixed(pts, xy):
    """Reference: MultiDIC's unnormalised ordinary least squares with L12 = 1 (METHODS §3)."""
    n = len(pts)
    a = np.zeros((2 * n, 11))
    a[0::2, 0:3], a[0::2, 3] = pts, 1.0
    a[1::2, 4:7], a[1::2, 7] = pts, 1.0
    a[0::2, 8:11] = -xy[:, [0]] * pts
    a[1::2, 8:11] = -xy[:, [1]] * pts
    L = np.linalg.lstsq(a, xy.ravel(), rcond=None)[0]
    return np.append(L, 1.0).reshape(3, 4)


def test_origin_on_principal_plane_homogeneous_still_works():
    rng = np.random.default_rng(15)
    # world origin on the principal plane: t_z = 0 in cam_from_world
    t = np.array([5.0, -3.0, 0.0])
    cam = Camera(K, None, R, t, SIZE)
    target = cam.center + 250.0 * cam.R[2]
    pts = _target_points(cam, 60, rng, around=target)
    xy, _ = cam.project(pts)
    res = estimate_dlt(pts, xy)
    assert abs(res.P[2, 3]) < 1e-12 * np.linalg.norm(res.P)
    assert np.isnan(res.L).all()  # L = P / P34 does not exist here
    # 1e-9 relative: the homogeneous solution does not care where the origin is
    assert _rel(res.camera(SIZE).center, cam.center) < 1e-9
    assert res.rms_px < 1e-8
    # the L12 = 1 variant cannot represent this camera (measured: 0.65 px RMS, centre 19 mm off)
    bad = DLTCamera(_dlt_l12_fixed(pts, xy), SIZE)
    err = np.linalg.norm(bad.project(pts)[0] - xy, axis=1)
    assert np.sqrt(np.mean(err**2)) > 0.3  # px, vs ~1e-13 px for the homogeneous solution
    assert np.linalg.norm(bad.center - cam.center) > 5.0  # mm


def test_decomposition_round_trip():
    rng = np.random.default_rng(16)
    for _ in range(20):
        k = intrinsic_matrix(
            *rng.uniform([500, 500, -5, 100, 100], [5000, 5000, 5, 2000, 2000])[[0, 1, 3, 4, 2]]
        )
        rot = Rotation.random(random_state=rng).as_matrix()
        t = rng.uniform(-300, 300, 3)
        scale = rng.uniform(1e-3, 1e3) * rng.choice([-1.0, 1.0])
        P = scale * k @ np.column_stack([rot, t])
        k2, r2, t2 = decompose_projection(P)
        # 1e-10 relative: RQ of a well-conditioned 3x3, round-off only
        assert _rel(k2, k) < 1e-10 and _rel(r2, rot) < 1e-10 and _rel(t2, t) < 1e-10
        assert np.linalg.det(r2) > 0 and np.all(np.diag(k2) > 0) and k2[2, 2] == 1.0
        P2 = k2 @ np.column_stack([r2, t2])
        assert _rel(P2 * (P[2, 3] / P2[2, 3]), P) < 1e-10


def test_decomposition_rejects_singular():
    with pytest.raises(DegenerateInputError):
        decompose_projection(np.zeros((3, 4)))


def test_dlt_camera_matches_pinhole_projection_and_rays():
    rng = np.random.default_rng(17)
    cam = _camera(k=intrinsic_matrix(2400.0, 2380.0, 1630.5, 1221.0, skew=2.0))
    dcam = DLTCamera(-3.7 * cam.projection_matrix, SIZE, name="d")  # arbitrary scale and sign
    pts = _target_points(cam, 200, rng)
    xy, valid = dcam.project(pts)
    assert valid.all()
    np.testing.assert_allclose(xy, cam.project(pts)[0], atol=1e-9)  # px, round-off
    np.testing.assert_allclose(dcam.center, cam.center, atol=1e-9)  # mm
    np.testing.assert_allclose(dcam.ray_directions(xy), cam.ray_directions(xy), atol=1e-12)
    behind = 2 * cam.center - pts[:3]
    assert not dcam.project(behind)[1].any()
    np.testing.assert_allclose(dcam.K, cam.K, atol=1e-9)
    np.testing.assert_allclose(dcam.R, cam.R, atol=1e-12)


def test_dlt_camera_dict_round_trip_and_from_L():
    dcam = DLTCamera(_camera().projection_matrix, SIZE, name="d")
    back = DLTCamera.from_dict(dcam.to_dict())
    np.testing.assert_array_equal(back.P, dcam.P)
    assert back.name == "d" and back.image_size == SIZE
    via_L = DLTCamera.from_L(dcam.L, SIZE)
    pts = np.array([[1.0, 2.0, 3.0], [-4.0, 0.0, 9.0]])
    np.testing.assert_allclose(via_L.project(pts)[0], dcam.project(pts)[0], atol=1e-9)


def _rig(n_cams):
    cams = []
    for j in range(n_cams):
        ang = 2 * np.pi * j / n_cams
        c = 250.0 * np.array([np.cos(ang), np.sin(ang), 0.2])
        cams.append(Camera.look_at(K, c, [0, 0, 0], up=[0, 0, 1], image_size=SIZE))
    return cams


@pytest.mark.parametrize("n_cams", [2, 3, 4])
def test_triangulate_dlt_exact(n_cams):
    rng = np.random.default_rng(18)
    cams = [DLTCamera(c.projection_matrix, SIZE) for c in _rig(n_cams)]
    pts = rng.uniform(-10, 10, (300, 3))
    xys = [c.project(pts)[0] for c in cams]
    out = triangulate_dlt(cams, xys)
    # 1e-9 mm: noise-free projections, linear system exact up to round-off
    assert np.abs(out - pts).max() < 1e-9


def test_triangulate_dlt_missing_views_and_shapes():
    cams = _rig(3)
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [3.0, -1.0, 2.0]])
    xys = [c.project(pts)[0] for c in cams]
    xys[0][1] = np.nan  # point 1 seen by 2 cameras
    xys[1][2] = np.nan
    xys[2][2] = np.nan  # point 2 seen by 1 camera only
    out = triangulate_dlt(cams, xys)
    assert np.abs(out[:2] - pts[:2]).max() < 1e-9  # mm
    assert np.isnan(out[2]).all()
    assert triangulate_dlt(cams, [np.zeros((0, 2))] * 3).shape == (0, 3)
    with pytest.raises(InputError):
        triangulate_dlt(cams[:1], xys[:1])


def test_dlt_rays_of_nan_pixels_are_nan():
    d = DLTCamera(_camera().projection_matrix, SIZE).ray_directions([[np.nan, 1.0], [10.0, 20.0]])
    assert np.isnan(d[0]).all() and np.isfinite(d[1]).all()


def test_mirror_reversed_target_is_refused_with_advice():
    rng = np.random.default_rng(19)
    cam = _camera()
    pts = _target_points(cam, 50, rng)
    xy, _ = cam.project(pts)
    mirrored = pts * [-1.0, 1.0, 1.0]  # the same images of the mirror image of the target
    with pytest.raises(InputError, match="mirror-reversed.*Flip the image x axis"):
        estimate_dlt(mirrored, xy)
    # flipping the image x axis makes it a proper camera again
    flipped = xy * [-1.0, 1.0] + [SIZE[0] - 1, 0.0]
    res = estimate_dlt(mirrored, flipped)
    assert res.rms_px < 1e-8  # px, exact data
    assert res.camera(SIZE).project(mirrored)[1].all()


def test_to_camera_is_the_same_projection():
    rng = np.random.default_rng(20)
    k = intrinsic_matrix(2400.0, 2380.0, 1630.5, 1221.0, skew=1.5)
    cam = _camera(k=k)
    dcam = DLTCamera(cam.projection_matrix * -2.0, SIZE, name="x")
    pin = dcam.to_camera()
    assert isinstance(pin, Camera) and pin.name == "x"
    pts = _target_points(cam, 20, rng)
    np.testing.assert_allclose(pin.project(pts)[0], dcam.project(pts)[0], atol=1e-9)  # px
