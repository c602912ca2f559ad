"""Plane / cylinder / cone intersections: known answers, nappe, extent, degenerate coefficient."""

import numpy as np
import pytest

from panodic.errors import InputError
from panodic.optics import RayBundle
from panodic.optics.surfaces import Cone, Cylinder, Plane, solve_quadratic

TOL_MM = 1e-9  # double precision at 10-100 mm coordinates


def _bundle(origins, directions):
    return RayBundle.from_points(np.atleast_2d(origins), np.atleast_2d(directions))


def test_plane_intersection_known_answer():
    plane = Plane([0, 0, 10], [0, 0, 2])
    b = _bundle(
        [[1, 2, 0], [0, 0, 0], [0, 0, 20], [0, 0, 0]], [[0, 0, 1], [1, 0, 1], [0, 0, 1], [1, 0, 0]]
    )
    s, hit, ok = plane.intersect(b)
    assert ok.tolist() == [True, True, False, False]  # behind the origin; parallel
    assert np.allclose(s[:2], [10, 10 * np.sqrt(2)], atol=TOL_MM)
    assert np.allclose(hit[:2], [[1, 2, 10], [10, 0, 10]], atol=TOL_MM)
    assert np.isinf(s[2]) and np.isnan(hit[3]).all()
    assert np.allclose(plane.normal(hit[:2]), [[0, 0, 1]] * 2)
    assert np.allclose(plane.mirror_points([[3, 4, 12]]), [[3, 4, 8]])


def test_cylinder_outside_inside_and_extent():
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 2.0, z_range=(-5, 5))
    b = _bundle(
        [[10, 0, 0], [0, 0, 0], [10, 0, 6], [10, 0, 8]],
        [[-1, 0, 0], [0, 1, 0], [-1, 0, 0], [-1, 0, -0.3]],
    )
    s, hit, ok = cyl.intersect(b)
    assert ok.tolist() == [True, True, False, True]
    assert np.allclose(s[:2], [8.0, 2.0], atol=TOL_MM)
    # the last ray enters above the extent and leaves the far side inside it: far root taken
    assert np.isclose(hit[3, 0], -2.0, atol=TOL_MM) and -5 <= hit[3, 2] <= 5
    assert np.allclose(cyl.normal(hit[:1]), [[1, 0, 0]])
    # ray along the axis (leading coefficient exactly 0) never hits the side
    s, _, ok = cyl.intersect(_bundle([[1, 0, -10]], [[0, 0, 1]]))
    assert not ok[0]


def test_quadratic_roots_are_stable_and_degenerate_to_linear():
    r1, r2 = solve_quadratic(
        np.array([1.0, 0.0, 1e-20, 1.0]),
        np.array([-3.0, 2.0, 2.0, 0.0]),
        np.array([2.0, -4.0, -4.0, 1.0]),
    )
    assert sorted([r1[0], r2[0]]) == pytest.approx([1.0, 2.0], abs=1e-15)
    assert np.isnan(r1[1]) and r2[1] == pytest.approx(2.0)
    assert r2[2] == pytest.approx(2.0, rel=1e-15)  # tiny a: linear root exact, other root huge
    assert np.isnan(r1[3]) and np.isnan(r2[3])  # no real root


CONE = Cone([1.0, -2.0, 3.0], [0.2, 0.1, 1.0], np.radians(40.0), (2.0, 20.0))


def _cone_F(points, cone=CONE):
    w = points - cone.apex
    return (w @ cone.axis) ** 2 - np.cos(cone.half_angle_rad) ** 2 * np.sum(w * w, axis=1)


def test_cone_hits_lie_on_the_mirror_nappe_and_are_the_first_crossing():
    rng = np.random.default_rng(3)
    n = 4000
    origins = CONE.apex + 10 * CONE.axis + rng.uniform(-15, 15, size=(n, 3))
    dirs = rng.normal(size=(n, 3))
    b = RayBundle.from_points(origins, dirs)
    s, hit, ok = CONE.intersect(b)
    assert 0.2 < ok.mean() < 0.9  # a meaningful mix of hits and misses
    h, rho, _ = CONE.cylindrical(hit[ok])
    assert np.all((h >= 2.0 - 1e-9) & (h <= 20.0 + 1e-9))
    assert np.abs(rho - h * np.tan(CONE.half_angle_rad)).max() < TOL_MM
    # brute force: sample each ray densely; no crossing of the bounded nappe before the hit
    ts = np.linspace(0, 1, 400)[None, :]
    for i in np.flatnonzero(ok)[:300]:
        seg = b.origins[i] + (ts * s[i]).T * b.directions[i]
        hh = (seg - CONE.apex) @ CONE.axis
        f = _cone_F(seg)
        on = (hh > 2.0) & (hh < 20.0)
        sign_change = np.flatnonzero(on[:-2] & on[1:-1] & (np.sign(f[:-2]) != np.sign(f[1:-1])))
        assert sign_change.size == 0
    # rays that miss: no sampled crossing of the bounded nappe within 100 mm
    ts = np.linspace(1e-6, 100, 4000)
    for i in np.flatnonzero(~ok)[:200]:
        seg = b.origins[i] + ts[:, None] * b.directions[i]
        hh = (seg - CONE.apex) @ CONE.axis
        f = _cone_F(seg)
        on = (hh > 2.0) & (hh < 20.0)
        assert not np.any(on[:-1] & on[1:] & (np.sign(f[:-1]) != np.sign(f[1:])))


def test_cone_nappe_generatrix_parallel_and_normals():
    cone = Cone([0, 0, 0], [0, 0, 1], np.radians(45.0))
    # through the apex region from below: the negative nappe (h < 0) is never a hit
    s, hit, ok = cone.intersect(_bundle([[3, 0, -10]], [[0, 0, 1]]))
    assert ok[0] and np.allclose(hit[0], [3, 0, 3], atol=TOL_MM)
    s, hit, ok = cone.intersect(_bundle([[0, 0, -1]], [[1, 0, -1]]))
    assert not ok[0]  # would only meet the lower nappe
    # parallel to the generatrix at psi = 0 (leading coefficient 0): one linear root
    d = np.array([[1.0, 0.0, 1.0]]) / np.sqrt(2)
    s, hit, ok = cone.intersect(_bundle([[0, 0, 5]], -d))
    assert ok[0] and np.allclose(hit[0], [-2.5, 0, 2.5], atol=TOL_MM)
    m = cone.point_at([5.0, 5.0], [0.0, np.pi / 2])
    n = cone.normal(m)
    assert np.allclose(n, [[-np.sqrt(0.5), 0, np.sqrt(0.5)], [0, -np.sqrt(0.5), np.sqrt(0.5)]])
    # the normal is perpendicular to the generatrix through the point
    assert np.abs(np.sum(n * (m - cone.apex), axis=1)).max() < TOL_MM


def test_surface_input_errors():
    with pytest.raises(InputError):
        Plane([0, 0, 0], [0, 0, 0])
    with pytest.raises(InputError):
        Cone([0, 0, 0], [0, 0, 1], np.radians(95))
    with pytest.raises(InputError):
        Cone([0, 0, 0], [0, 0, 1], 0.5, (-1.0, 2.0))
    with pytest.raises(InputError):
        Cylinder([0, 0, 0], [0, 0, 1], -1.0)
    s, hit, ok = CONE.intersect(RayBundle.from_points(np.zeros((0, 3)), np.zeros((0, 3))))
    assert s.shape == (0,) and hit.shape == (0, 3) and ok.shape == (0,)
