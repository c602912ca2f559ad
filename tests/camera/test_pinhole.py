"""Pinhole + Brown distortion camera: OpenCV agreement, round trips, rays, validation."""

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.camera import Camera, intrinsic_matrix
from panodic.errors import InputError

SIZE = (3264, 2448)
K = intrinsic_matrix(2400.0, 2380.0, 1630.5, 1221.0, skew=0.0)
DIST = np.array([-0.21, 0.09, 0.0012, -0.0015, -0.012])  # strong-ish barrel, typical 5-8 mm lens
R = Rotation.from_rotvec([0.1, -0.2, 0.05]).as_matrix()
T = np.array([5.0, -3.0, 250.0])


@pytest.fixture
def cam():
    return Camera(K, DIST, R, T, SIZE, name="cam0")


def _image_grid(n=41):
    xs, ys = np.meshgrid(np.linspace(0, SIZE[0] - 1, n), np.linspace(0, SIZE[1] - 1, n))
    return np.column_stack([xs.ravel(), ys.ravel()])


def _points_in_view(cam, n, rng):
    """World points whose projections fill the whole sensor, 150-400 mm in front of the camera."""
    xy = rng.uniform([0, 0], SIZE, (n, 2))
    depth = rng.uniform(150, 400, n)
    dirs = cam.ray_directions(xy)
    axis = cam.R[2]
    return cam.center + dirs * (depth / (dirs @ axis))[:, None]


def test_project_matches_cv2_projectPoints(cam):
    rng = np.random.default_rng(1)
    pts = _points_in_view(cam, 2000, rng)
    xy, valid = cam.project(pts)
    ref, _ = cv2.projectPoints(pts, cv2.Rodrigues(R)[0], T, K, DIST)
    # 1e-9 px: same closed-form polynomial in float64; differences are round-off (~1e-12 px)
    assert valid.all()
    np.testing.assert_allclose(xy, ref[:, 0], rtol=0, atol=1e-9)


def test_project_with_skew_matches_explicit_formula():
    k = intrinsic_matrix(1500.0, 1490.0, 320.0, 240.0, skew=3.5)
    c = Camera(k, DIST, R, T, (640, 480))
    pts = np.array([[1.0, 2.0, 3.0], [-10.0, 5.0, 0.0]])
    cam_pts = pts @ R.T + T
    xn = cam_pts[:, :2] / cam_pts[:, 2:]
    k1, k2, p1, p2, k3 = DIST
    r2 = (xn**2).sum(1)
    rad = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = xn[:, 0] * rad + 2 * p1 * xn[:, 0] * xn[:, 1] + p2 * (r2 + 2 * xn[:, 0] ** 2)
    yd = xn[:, 1] * rad + p1 * (r2 + 2 * xn[:, 1] ** 2) + 2 * p2 * xn[:, 0] * xn[:, 1]
    expect = np.column_stack([k[0, 0] * xd + k[0, 1] * yd + k[0, 2], k[1, 1] * yd + k[1, 2]])
    # 1e-9 px: identical arithmetic, round-off only
    np.testing.assert_allclose(c.project(pts)[0], expect, rtol=0, atol=1e-9)


LENSES = {
    "barrel 5-8 mm": (K, DIST, SIZE),
    # OpenCV's sample left camera, cv2.calibrateCamera fit (MANIFEST.md calibration/)
    "opencv left01": (
        intrinsic_matrix(536.07, 536.02, 342.37, 235.54),
        np.array([-0.265, -0.047, 0.0018, -0.0003, 0.252]),
        (640, 480),
    ),
    "pincushion + tangential": (K, np.array([0.08, 0.01, -0.002, 0.003, 0.0]), SIZE),
}


@pytest.mark.parametrize("lens", sorted(LENSES))
def test_undistort_matches_cv2_undistortPoints_converged(lens):
    k, dist, size = LENSES[lens]
    c = Camera(k, dist, np.eye(3), np.zeros(3), size)
    xs, ys = np.meshgrid(np.linspace(0, size[0] - 1, 41), np.linspace(0, size[1] - 1, 41))
    xy = np.column_stack([xs.ravel(), ys.ravel()])
    ours = c.undistort_points(xy)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 500, 1e-15)
    ref = cv2.undistortPoints(xy[:, None], k, dist, None, None, k, crit)[:, 0]
    # 1e-6 px: OpenCV's fixed-point iteration run to convergence; ours is Newton to ~1e-12 px
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-6)
    # and ours inverts the forward model exactly (round-off, 1e-9 px)
    np.testing.assert_allclose(c.distort_ideal(ours), xy, rtol=0, atol=1e-9)


def test_distort_undistort_round_trip_whole_sensor(cam):
    xy = _image_grid()
    back = cam.distort_ideal(cam.undistort_points(xy))
    # 1e-9 px: Newton converged to 1e-14 in normalised units (x 2400 px focal length)
    np.testing.assert_allclose(back, xy, rtol=0, atol=1e-9)


def test_rays_pass_through_projected_points(cam):
    rng = np.random.default_rng(2)
    pts = _points_in_view(cam, 500, rng)
    xy, _ = cam.project(pts)
    d = cam.ray_directions(xy)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    # distance of each point from its pixel's ray; 1e-9 mm: exact inverse up to round-off at 400 mm
    v = pts - cam.center
    off = v - (v * d).sum(1)[:, None] * d
    assert np.abs(off).max() < 1e-9


def test_normalized_is_ideal_pinhole(cam):
    pts = np.array([[3.0, -4.0, 20.0], [0.0, 0.0, 0.0]])
    c = pts @ R.T + T
    # 1e-12: normalised units, Newton tolerance 1e-14
    np.testing.assert_allclose(cam.normalized(cam.project(pts)[0]), c[:, :2] / c[:, 2:], atol=1e-12)


def test_center_projection_matrix_and_pose(cam):
    np.testing.assert_allclose(cam.center, -R.T @ T, atol=1e-12)
    p = cam.projection_matrix
    h = p @ np.append(cam.center, 1.0)
    assert np.abs(h).max() < 1e-9  # the centre is P's null vector
    ideal = Camera(K, None, R, T, SIZE)
    pts = np.array([[1.0, 2.0, 3.0]])
    hp = p @ np.append(pts[0], 1.0)
    np.testing.assert_allclose(ideal.project(pts)[0][0], hp[:2] / hp[2], atol=1e-9)
    moved = cam.with_pose(np.eye(3), [0.0, 0.0, 10.0])
    np.testing.assert_allclose(moved.center, [0, 0, -10], atol=1e-12)
    np.testing.assert_array_equal(moved.K, cam.K)


def test_look_at_points_the_axis_at_the_target():
    c = Camera.look_at(K, center=[100.0, 0, 0], target=[0, 0, 0], up=[0, 0, 1], image_size=SIZE)
    xy, valid = c.project([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0]])
    assert valid.all()
    np.testing.assert_allclose(xy[0], K[:2, 2], atol=1e-9)
    assert xy[1, 1] < xy[0, 1]  # world up appears up in the image (smaller row)


def test_points_behind_are_invalid():
    cam = Camera(K, DIST, np.eye(3), np.zeros(3), SIZE)
    pts = np.array([[0.0, 0.0, -10.0], [1.0, 2.0, 10.0], [5.0, 0.0, 0.0]])  # behind, front, Z = 0
    xy, valid = cam.project(pts)
    assert valid.tolist() == [False, True, False]
    assert np.isnan(xy[0]).all() and np.isnan(xy[2]).all()


def test_shapes_zero_and_one(cam):
    xy, valid = cam.project(np.zeros((0, 3)))
    assert xy.shape == (0, 2) and valid.shape == (0,)
    assert cam.undistort_points(np.zeros((0, 2))).shape == (0, 2)
    assert cam.ray_directions(np.zeros((0, 2))).shape == (0, 3)
    assert cam.ray_directions([10.0, 20.0]).shape == (1, 3)


def test_dict_round_trip(cam):
    back = Camera.from_dict(cam.to_dict())
    for name in ("K", "dist", "R", "t"):
        np.testing.assert_array_equal(getattr(back, name), getattr(cam, name))
    assert back.image_size == cam.image_size and back.name == "cam0"


def test_frozen_arrays(cam):
    with pytest.raises(ValueError):
        cam.K[0, 0] = 1.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"K": np.eye(2)},
        {"K": intrinsic_matrix(-1, 1, 0, 0)},
        {"dist": [0.1, 0.2]},
        {"R": np.diag([1.0, 1.0, -1.0])},
        {"R": np.ones((3, 3))},
        {"t": [1.0, 2.0]},
        {"image_size": (0, 480)},
    ],
)
def test_bad_input_raises(kwargs):
    args = {"K": K, "dist": DIST, "R": R, "t": T, "image_size": SIZE} | kwargs
    with pytest.raises(InputError):
        Camera(**args)


def test_points_beyond_the_distortion_fold_are_invalid():
    # k1 = -0.2: r_d = r (1 - 0.2 r^2) peaks at r^2 = 1 / (3 * 0.2); beyond it the model folds back
    cam = Camera(K, [-0.2, 0, 0, 0, 0], np.eye(3), np.zeros(3), SIZE)
    assert np.isclose(cam.max_radius2, 1 / 0.6, rtol=1e-12)
    pts = np.array([[1.0, 0.0, 1.0], [np.sqrt(3.0), 0.0, 1.0]])  # r^2 = 1 (fine), 3 (folded)
    xy, valid = cam.project(pts)
    assert valid.tolist() == [True, False] and np.isnan(xy[1]).all()
    # a pixel beyond the largest distorted radius has no undistorted position at all
    r_d_max = np.sqrt(1 / 0.6) * (1 - 0.2 / 0.6)
    far = [[K[0, 2] + 1.01 * r_d_max * K[0, 0], K[1, 2]]]
    assert np.isnan(cam.undistort_points(far)).all()
    assert np.isnan(cam.ray_directions(far)).all()
    assert Camera(K, DIST, R, T, SIZE).max_radius2 > 4.0  # the test lens never folds on the sensor


def test_rays_of_nan_pixels_are_nan(cam):
    d = cam.ray_directions([[np.nan, 5.0], [100.0, 200.0]])
    assert np.isnan(d[0]).all() and np.isfinite(d[1]).all()
