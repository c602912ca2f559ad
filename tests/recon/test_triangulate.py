"""Ray triangulation: exact rays, conditioning, invalid rays, weights; reprojection refinement."""

import numpy as np
import pytest

from panodic.camera import Camera, DLTCamera, intrinsic_matrix
from panodic.errors import InputError
from panodic.optics.rays import RayBundle
from panodic.recon import refine_reprojection, triangulate_rays, triangulate_views

SIZE = (3264, 2448)
K = intrinsic_matrix(2400.0, 2380.0, 1630.5, 1221.0)
DIST = np.array([-0.2, 0.08, 0.001, -0.001, -0.01])


def _rig(n_cams, dist=DIST):
    cams = []
    for j in range(n_cams):
        ang = 2 * np.pi * j / max(n_cams, 3) * 0.5
        c = 250.0 * np.array([np.cos(ang), np.sin(ang), 0.15])
        cams.append(Camera.look_at(K, c, [0, 0, 0], dist=dist, image_size=SIZE))
    return cams


def _bundles(cams, pts):
    out = []
    for cam in cams:
        xy, valid = cam.project(pts)
        out.append(RayBundle(np.tile(cam.center, (len(pts), 1)), cam.ray_directions(xy), valid))
    return out


@pytest.mark.parametrize("n_rays", [2, 3, 4])
@pytest.mark.parametrize("n_points", [0, 1, 500])
def test_exact_rays_return_the_point(n_rays, n_points):
    rng = np.random.default_rng(n_rays * 100 + n_points)
    pts = rng.uniform(-15, 15, (n_points, 3))
    cams = _rig(n_rays)
    tri = triangulate_rays(_bundles(cams, pts))
    assert tri.points.shape == (n_points, 3) and tri.valid.shape == (n_points,)
    assert tri.valid.all() and (tri.n_rays == n_rays).all()
    # 1e-9 mm (issue #2): noise-free rays through distortion round trip, 250 mm working distance
    assert np.abs(tri.points - pts).max(initial=0) < 1e-9
    assert tri.max_ray_distance_mm.max(initial=0) < 1e-9


def test_exact_rays_with_origins_along_the_rays():
    """Origins anywhere on the ray (e.g. refracted rays leaving an interface): same point."""
    rng = np.random.default_rng(3)
    pts = rng.uniform(-15, 15, (50, 3))
    bundles = []
    for _ in range(3):
        d = rng.normal(size=(50, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        s = rng.uniform(-300, 300, (50, 1))
        bundles.append(RayBundle(pts - s * d, d, np.ones(50, bool)))
    tri = triangulate_rays(bundles)
    assert np.abs(tri.points - pts).max() < 1e-9  # mm; origins 300 mm away, round-off


@pytest.mark.parametrize("phi_deg", [1.0, 10.0, 45.0, 90.0])
def test_conditioning_two_rays_is_one_minus_cos(phi_deg):
    phi = np.radians(phi_deg)
    d1 = np.array([1.0, 0.0, 0.0])
    d2 = np.array([np.cos(phi), np.sin(phi), 0.0])
    b1 = RayBundle([[0.0, 0.0, 0.0]], [d1], [True])
    b2 = RayBundle([[0.0, 0.0, 0.0]], [d2], [True])
    tri = triangulate_rays([b1, b2])
    # eigenvalues of 2I - d1 d1^T - d2 d2^T are 1 - cos, 1 + cos, 2: closed form to round-off
    np.testing.assert_allclose(tri.conditioning, 1 - np.cos(phi), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(tri.points, [[0.0, 0.0, 0.0]], atol=1e-12)


def test_skew_rays_midpoint_and_distance():
    # x axis and a line parallel to y at z = 2: closest point (0, 0, 1), 1 mm from each
    b1 = RayBundle([[-5.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], [True])
    b2 = RayBundle([[0.0, 7.0, 2.0]], [[0.0, -1.0, 0.0]], [True])
    tri = triangulate_rays([b1, b2])
    np.testing.assert_allclose(tri.points[0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(tri.max_ray_distance_mm, [1.0], atol=1e-12)
    # weights pull the point toward the heavier ray: z = w2 * 2 / (w1 + w2)
    tri = triangulate_rays([b1, b2], weights=[1.0, 3.0])
    np.testing.assert_allclose(tri.points[0], [0.0, 0.0, 1.5], atol=1e-12)
    np.testing.assert_allclose(tri.max_ray_distance_mm, [1.5], atol=1e-12)


def test_invalid_rays_are_excluded():
    rng = np.random.default_rng(4)
    pts = rng.uniform(-10, 10, (6, 3))
    bundles = _bundles(_rig(3), pts)
    # corrupt the ray of view 0 for points 0, 1 and mark it invalid: must not affect them
    o = bundles[0].origins.copy()
    o[:2] += 50.0
    valid0 = np.ones(6, bool)
    valid0[:2] = False
    bundles[0] = RayBundle(o, bundles[0].directions, valid0)
    # point 2: only one valid ray left
    bundles[1] = bundles[1].with_valid(np.arange(6) != 2)
    bundles[2] = bundles[2].with_valid(np.arange(6) != 2)
    tri = triangulate_rays(bundles)
    assert tri.n_rays.tolist() == [2, 2, 1, 3, 3, 3]
    assert tri.valid.tolist() == [True, True, False, True, True, True]
    assert np.abs(tri.points[tri.valid] - pts[tri.valid]).max() < 1e-9  # mm
    assert np.isnan(tri.points[2]).all() and np.isnan(tri.max_ray_distance_mm[2])
    # min_rays = 3 drops the two-ray points too
    assert triangulate_rays(bundles, min_rays=3).valid.tolist() == [False] * 3 + [True] * 3
    # a zero weight is the same as an invalid ray
    w = np.ones((3, 6))
    w[1, 3] = 0.0
    assert triangulate_rays(bundles, weights=w).n_rays[3] == 2


def test_parallel_rays_are_singular():
    b1 = RayBundle([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [True])
    b2 = RayBundle([[1.0, 0.0, 0.0]], [[0.0, 0.0, -1.0]], [True])
    tri = triangulate_rays([b1, b2])
    assert not tri.valid[0] and tri.conditioning[0] < 1e-12 and np.isnan(tri.points[0]).all()


def test_bad_input():
    b = RayBundle([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [True])
    b2 = RayBundle(np.zeros((2, 3)), np.tile([0.0, 0.0, 1.0], (2, 1)), [True, True])
    with pytest.raises(InputError, match="same length"):
        triangulate_rays([b, b2])
    with pytest.raises(InputError, match="min_rays"):
        triangulate_rays([b, b], min_rays=1)
    with pytest.raises(InputError, match="weights"):
        triangulate_rays([b, b], weights=[1.0, -1.0])
    with pytest.raises(InputError):
        triangulate_rays([])


def test_refine_reprojection_finds_max_likelihood_point():
    rng = np.random.default_rng(5)
    cams = _rig(4)
    pts = rng.uniform(-10, 10, (200, 3))
    obs = [c.project(pts)[0] + rng.normal(0, 0.2, (200, 2)) for c in cams]
    bundles = [
        RayBundle(np.tile(c.center, (200, 1)), c.ray_directions(xy), np.ones(200, bool))
        for c, xy in zip(cams, obs, strict=True)
    ]
    tri = triangulate_rays(bundles)
    ref = refine_reprojection(tri.points, cams, obs)
    assert ref.valid.all() and (ref.n_views == 4).all()

    def rms(p):
        e = [np.sum((c.project(p)[0] - xy) ** 2, axis=1) for c, xy in zip(cams, obs, strict=True)]
        return np.sqrt(np.mean(e, axis=0))

    before, after = rms(tri.points), rms(ref.points)
    assert np.all(after <= before + 1e-12)
    np.testing.assert_allclose(ref.rms_px, after, rtol=1e-9)
    # at the optimum the gradient vanishes: a small move in any direction cannot lower the cost
    for e in np.eye(3) * 1e-4:
        assert np.all(rms(ref.points + e) >= after - 1e-9)
        assert np.all(rms(ref.points - e) >= after - 1e-9)


def test_refine_reprojection_exact_and_missing_views():
    rng = np.random.default_rng(6)
    cams = [DLTCamera(c.projection_matrix, SIZE) for c in _rig(3, dist=None)]
    pts = rng.uniform(-10, 10, (20, 3))
    obs = [c.project(pts)[0] for c in cams]
    valid = np.ones((3, 20), bool)
    valid[0, :5] = False
    valid[1, :2] = False  # points 0, 1 seen in one view only
    start = pts + rng.normal(0, 0.05, pts.shape)
    ref = refine_reprojection(start, cams, obs, valid)
    assert ref.valid.tolist() == [False] * 2 + [True] * 18
    np.testing.assert_array_equal(ref.points[:2], start[:2])
    # 1e-7 mm: noise-free data; GN converges from 0.05 mm to round-off of the numeric Jacobian
    assert np.abs(ref.points[2:] - pts[2:]).max() < 1e-7
    assert ref.n_views[2:5].tolist() == [2, 2, 2]


class _Central:
    """Minimal central view over a camera (the test must not depend on optics' view classes)."""

    def __init__(self, cam):
        self.cam, self.image_size = cam, cam.image_size

    def rays(self, xy):
        d = self.cam.ray_directions(xy)
        return RayBundle(np.tile(self.cam.center, (len(d), 1)), d, np.isfinite(d).all(axis=1))

    def project(self, pts):
        return self.cam.project(pts)


def test_triangulate_views_exact_noisy_and_missing():
    rng = np.random.default_rng(7)
    cams = _rig(3)
    views = [_Central(c) for c in cams]
    pts = rng.uniform(-10, 10, (100, 3))
    xys = [c.project(pts)[0] for c in cams]
    xys[0][:10] = np.nan  # not measured in view 0
    tri = triangulate_views(views, xys)
    assert tri.valid.all() and tri.n_rays[:10].tolist() == [2] * 10
    assert np.abs(tri.points - pts).max() < 1e-9  # mm, exact pixels
    noisy = [x + rng.normal(0, 0.3, x.shape) for x in xys]
    lin = triangulate_views(views, noisy)
    ref = triangulate_views(views, noisy, refine=True)
    assert np.array_equal(ref.valid, lin.valid)

    def cost(p):
        return sum(
            np.nansum((c.project(p)[0] - x) ** 2, axis=1) for c, x in zip(cams, noisy, strict=True)
        )

    assert np.all(cost(ref.points) <= cost(lin.points) + 1e-12)
    # refined point: 3-D error is of the order of the linear one (both ~0.01 mm here)
    assert np.sqrt(np.mean(np.sum((ref.points - pts) ** 2, 1))) < 0.05
    mask = [np.arange(100) >= 50] * 3
    assert triangulate_views(views, xys, mask).valid.tolist() == [False] * 50 + [True] * 50


def test_triangulate_views_with_optics_central_view():
    views_mod = pytest.importorskip("panodic.optics.views")
    cams = _rig(2)
    pts = np.array([[1.0, 2.0, 3.0], [-4.0, 0.5, 2.0]])
    views = [views_mod.CentralView(c) for c in cams]
    tri = triangulate_views(views, [c.project(pts)[0] for c in cams], refine=True)
    assert np.abs(tri.points - pts).max() < 1e-9  # mm


def test_rays_on_real_multidic_pair(shared_data):
    """Real data: MultiDIC's two-camera ring on its cylindrical dot target (0.0598 mm reference)."""
    from panodic.camera import estimate_dlt

    d = shared_data("multidic", "exported_text")
    grid = np.loadtxt(d / "calibrationObject_P3d_20x14x3.csv", delimiter=",").reshape(20, 14, 3)
    views, shared_xy = [], []
    for cam, first, last in ((201, 3, 9), (202, 5, 12)):
        xy = np.loadtxt(d / f"DLT_cam{cam}_imageCentroids.csv", delimiter=",")
        xy = xy.reshape(last - first + 1, 20, 2)
        pts = np.concatenate([grid[:, c - 1] for c in range(first, last + 1)])
        views.append(_Central(estimate_dlt(pts, xy.reshape(-1, 2)).camera((2464, 3280))))
        shared_xy.append(np.concatenate([xy[c - first] for c in range(5, 10)]))
    gt = np.concatenate([grid[:, c - 1] for c in range(5, 10)])
    tri = triangulate_views(views, shared_xy)
    rms = np.sqrt(np.mean(np.sum((tri.points - gt) ** 2, axis=1)))
    # measured 0.0596 mm vs MultiDIC's 0.0598 mm (its linear DLT triangulation of the same dots)
    assert rms < 0.0599
    assert tri.max_ray_distance_mm.max() < 0.05  # mm; two rays 0.37 px RMS apart at ~300 mm
