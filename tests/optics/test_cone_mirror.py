"""Conical-mirror view (METHODS §5): round trips, reflection law, annulus, stereo-angle table."""

import numpy as np
import pytest
from _optics_setups import camera, point_ray_distance

from panodic.optics.cone_mirror import ConeMirrorView
from panodic.optics.surfaces import Cone, Plane

ROUND_TRIP_PX = 1e-6  # issue #2 requirement (measured ~1e-9 px at f = 14300 px)
RAY_MM = 1e-9  # forward-then-backward point-to-ray distance

H_MM = 200.0  # pinhole height above the apex (METHODS §5 sim)
CONE = Cone([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.radians(45.0), (1.0, 14.0))
WATER = Plane([0.0, 0.0, 22.0], [0.0, 0.0, 1.0])  # ~10 mm of water above the mirror's top


def _cam(center, dist=None, tilt_target=(0.0, 0.0, 0.0)):
    return camera(center, tilt_target, focal_mm=20.0, up=(0, 1, 0), dist=dist)


def _mirror_pixels(view, rng, n):
    """Random pixels whose rays hit the mirror (sampled on the image of the annulus)."""
    h = rng.uniform(2.0, 13.0, n)
    psi = rng.uniform(-np.pi, np.pi, n)
    xy, ok = view.camera.project(CONE.point_at(h, psi))
    return xy[ok]


def _sample_points(rays, rng):
    """Points 0.3-1.5 mm from the axis along the reflected rays (the artery region)."""
    o, d = rays.origins, rays.directions
    rho_o = np.hypot(o[:, 0], o[:, 1])
    inward = -(o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]) / rho_o
    s = (rho_o - rng.uniform(0.3, 1.5, len(o))) / inward
    return rays.at(s)


CASES = {
    "on-axis": dict(center=[0.0, 0.0, H_MM], water=None),
    "tilted 1 deg": dict(center=[3.49, 0.0, H_MM], water=None),
    "on-axis + water": dict(center=[0.0, 0.0, H_MM], water=WATER),
    "tilted + distortion + water": dict(
        center=[0.0, -3.49, H_MM], water=WATER, dist=[-0.08, 0.01, 0.0005, -0.0003, 0.0]
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_pixel_ray_pixel_round_trip(case):
    cfg = CASES[case]
    view = ConeMirrorView(_cam(cfg["center"], cfg.get("dist")), CONE, cfg["water"])
    rng = np.random.default_rng(0)
    xy = _mirror_pixels(view, rng, 3000)
    rays = view.rays(xy)
    assert rays.valid.mean() > 0.99  # pixels on the annulus image hit the mirror
    xy, rays = xy[rays.valid], rays.subset(rays.valid)
    points = _sample_points(rays, rng)
    xy2, ok = view.project(points)
    assert ok.all()
    assert np.abs(xy2 - xy).max() <= ROUND_TRIP_PX
    # forward then backward: the pixel's ray passes through the point
    assert point_ray_distance(points, view.rays(xy2)).max() <= RAY_MM


def test_reflection_law_at_the_mirror():
    view = ConeMirrorView(_cam([3.49, 0.0, H_MM]), CONE, WATER)
    rng = np.random.default_rng(1)
    xy = _mirror_pixels(view, rng, 1000)
    inc = view.incident_rays(xy)
    out = view.rays(xy)
    n = CONE.normal(out.origins)
    d, r = inc.directions, out.directions
    assert np.abs(np.sum(d * n, axis=1) + np.sum(r * n, axis=1)).max() < 1e-12
    assert np.abs(np.einsum("ij,ij->i", np.cross(d, n), r)).max() < 1e-12  # coplanar


def test_points_off_the_mirror_are_rejected():
    view = ConeMirrorView(_cam([0.0, 0.0, H_MM]), CONE)
    # z = 20 would need a mirror point at h ~ 20 > h_max; a point behind the apex has none
    points = np.array([[0.5, 0.0, 20.0], [0.5, 0.0, -3.0], [0.6, 0.2, 6.0]])
    _, ok = view.project(points)
    assert ok.tolist() == [False, False, True]


def test_on_axis_camera_sees_a_coaxial_circle_as_a_centred_circle():
    view = ConeMirrorView(_cam([0.0, 0.0, H_MM]), CONE, WATER)
    psi = np.linspace(-np.pi, np.pi, 73)[:-1]
    circle = np.column_stack([0.8 * np.cos(psi), 0.8 * np.sin(psi), np.full_like(psi, 7.0)])
    xy, ok = view.project(circle)
    assert ok.all()
    k = view.camera.K
    rel = xy - k[:2, 2]
    radius = np.hypot(rel[:, 0], rel[:, 1])
    assert radius.std() < 1e-7 * radius.mean()  # a circle ...
    assert np.abs(rel.mean(axis=0)).max() < 1e-6  # ... centred on the principal point (px)
    # image angle follows the azimuth one to one (up to the camera's axis convention)
    ang = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    assert np.abs(np.abs(np.diff(ang)) - np.diff(psi)[0]).max() < 1e-9


def test_stereo_angle_table_of_methods_section_5():
    """phi13 / phi24 of METHODS §5 [sim]: beta 45, H 200 mm, theta 1 deg, r_s 0.5, z 6 mm."""
    table13 = np.array([2.0, 6.7, 12.4, 17.3, 20.9, 23.1, 23.9])
    b = H_MM * np.tan(np.radians(1.0))
    cone = Cone([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.radians(45.0), (0.5, 15.0))
    views = {
        k: ConeMirrorView(_cam([b * dx, b * dy, H_MM]), cone)
        for k, (dx, dy) in {1: (1, 0), 3: (-1, 0), 2: (0, 1), 4: (0, -1)}.items()
    }
    psi = np.radians(np.arange(0, 91, 15))
    p = np.column_stack([0.5 * np.cos(psi), 0.5 * np.sin(psi), np.full_like(psi, 6.0)])
    dirs = {}
    for k, v in views.items():
        xy, ok = v.project(p)
        assert ok.all()
        dirs[k] = v.rays(xy).directions

    def angle(a, c):
        return np.degrees(np.arccos(np.clip(np.sum(a * c, axis=1), -1, 1)))

    # the table is printed to 0.1 deg; measured max deviation 0.05 deg
    assert np.abs(angle(dirs[1], dirs[3]) - table13).max() < 0.5
    assert np.abs(angle(dirs[2], dirs[4]) - table13[::-1]).max() < 0.5


def test_cone_mirror_via_a_fold_mirror_and_with_a_dlt_camera():
    """A horizontal camera + 45 deg fold mirror equals the virtual camera above the cone."""
    from panodic.camera import DLTCamera
    from panodic.optics.views import MirroredCamera

    fold = Plane([0.0, 0.0, H_MM], [1.0, 0.0, -1.0])  # mirror at the virtual camera height
    real = camera([120.0, 0.0, H_MM], [0.0, 0.0, H_MM], focal_mm=20.0, up=(0, 0, 1))
    virtual = MirroredCamera(real, fold)
    assert np.allclose(virtual.center, [0.0, 0.0, H_MM + 120.0]) and virtual.mirrored
    assert not ConeMirrorView(virtual, CONE).mirrored  # fold + cone: two reflections
    assert ConeMirrorView(real, CONE).mirrored
    # the virtual camera sits 320 mm above the apex, looking down the cone axis
    rng = np.random.default_rng(4)
    for cam in (virtual, DLTCamera(_cam([2.0, 1.0, H_MM]).projection_matrix, (3264, 2448))):
        view = ConeMirrorView(cam, CONE, WATER)
        h = rng.uniform(2.0, 13.0, 500)
        psi = rng.uniform(-np.pi, np.pi, 500)
        xy, ok = cam.project(CONE.point_at(h, psi))
        rays = view.rays(xy[ok])
        xy, rays = xy[ok][rays.valid], rays.subset(rays.valid)
        assert len(xy) > 400
        points = _sample_points(rays, rng)
        xy2, ok = view.project(points)
        assert ok.all() and np.abs(xy2 - xy).max() <= ROUND_TRIP_PX


def test_kernel_matches_numpy_reference_solve():
    view = ConeMirrorView(_cam([0.0, -3.49, H_MM]), CONE, WATER)
    rng = np.random.default_rng(6)
    psi = rng.uniform(-np.pi, np.pi, 300)
    points = np.column_stack([0.9 * np.cos(psi), 0.9 * np.sin(psi), rng.uniform(3, 12, 300)])
    hk, pk, qk, okk = view.solve_mirror_points(points)
    hn, pn, qn, okn = view.solve_mirror_points(points, use_kernel=False)
    assert okk.all() and okn.all()
    assert np.abs(hk - hn).max() < 1e-9 and np.abs(pk - pn).max() < 1e-9  # mm, rad
    assert np.abs(qk - qn).max() < 1e-9


def test_strongly_tilted_camera_projects_onto_true_images():
    """theta = 10 deg (the 2-camera MIM rig): points beyond the axis can have two images.

    Every valid projection must be a true image (its pixel's ray passes through the point); the
    pixel the point came from is recovered except where the other image is found first.
    """
    b = H_MM * np.tan(np.radians(10.0))
    view = ConeMirrorView(_cam([b, 0.0, H_MM]), CONE, WATER)
    rng = np.random.default_rng(7)
    xy = _mirror_pixels(view, rng, 5000)
    rays = view.rays(xy)
    xy, rays = xy[rays.valid], rays.subset(rays.valid)
    points = _sample_points(rays, rng)
    xy2, ok = view.project(points)
    assert ok.mean() > 0.995  # measured 0.9995; misses are points ~on the mirror at h ~ 1.3 mm
    assert point_ray_distance(points[ok], view.rays(xy2[ok])).max() <= RAY_MM
    same = np.abs(xy2[ok] - xy[ok]).max(axis=1) <= ROUND_TRIP_PX
    assert same.mean() > 0.9  # measured 0.956: the rest are the second image of a fold point
