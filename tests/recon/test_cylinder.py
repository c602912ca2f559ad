"""Cylinder fit, radius profile and ground-truth comparisons on synthetic clouds (METHODS §11)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.errors import DegenerateInputError, InputError
from panodic.recon.cylinder import (
    compare_to_implicit,
    compare_to_radius_function,
    cylindrical_coordinates,
    fit_cylinder,
    radial_deviation,
    radius_profile,
)

R_TRUE = 6.35
SIGMA = 0.01  # mm, Gaussian radial noise


def _cloud(n=4000, radius=R_TRUE, length=20.0, sigma=SIGMA, arc=2 * np.pi, seed=0, outliers=0):
    rng = np.random.default_rng(seed)
    psi = rng.uniform(-arc / 2, arc / 2, n)
    z = rng.uniform(-length / 2, length / 2, n)
    r = radius + sigma * rng.standard_normal(n)
    if outliers:
        r[:outliers] += rng.uniform(0.5, 2.0, outliers)
    local = np.column_stack([r * np.cos(psi), r * np.sin(psi), z])
    rot = Rotation.from_rotvec([0.3, -0.2, 0.1])
    point = np.array([1.0, -2.0, 3.0])
    return rot.apply(local) + point, point, rot.apply([0.0, 0.0, 1.0])


def _axis_error_rad(a, b):
    return np.arccos(min(1.0, abs(float(a @ b))))


def _axis_offset_mm(fit, point, axis):
    d = fit.point - point
    return np.linalg.norm(d - (d @ axis) * axis)


def test_free_fit_recovers_axis_radius_and_noise():
    pts, point, axis = _cloud()
    fit = fit_cylinder(pts)
    # 4000 points with sd 10 um: standard errors ~0.2 um on R, ~1e-5 rad on the axis
    assert abs(fit.radius - R_TRUE) < 1e-3  # mm
    assert _axis_error_rad(fit.axis, axis) < 1e-4  # rad
    assert _axis_offset_mm(fit, point, axis) < 1e-3  # mm
    assert abs(fit.sd - SIGMA) < 0.05 * SIGMA  # sd of residuals = noise sd (5 % for N = 4000)
    assert abs(fit.mean) < 1e-3
    assert not fit.radius_fixed


def test_short_ring_uses_the_right_principal_axis():
    # length 4 mm < diameter: the axis is the smallest principal direction
    pts, point, axis = _cloud(length=4.0)
    fit = fit_cylinder(pts)
    assert _axis_error_rad(fit.axis, axis) < 1e-3
    assert abs(fit.radius - R_TRUE) < 1e-3


def test_fixed_radius_mean_equals_imposed_bias():
    pts, _, _ = _cloud()
    bias = 0.05  # mm: impose R_TRUE - bias, the residual mean must be +bias
    fit = fit_cylinder(pts, radius=R_TRUE - bias)
    assert fit.radius_fixed and fit.radius == pytest.approx(R_TRUE - bias)
    assert fit.mean == pytest.approx(bias, abs=1e-3)  # mm
    assert abs(fit.sd - SIGMA) < 0.05 * SIGMA


def test_arc_patch_with_axis_guess():
    pts, point, axis = _cloud(arc=np.deg2rad(120), n=3000)
    guess = axis + np.array([0.05, -0.03, 0.0])
    fit = fit_cylinder(pts, axis_guess=guess)
    # a 120 deg arc constrains the axis less well: tolerance 1e-2 mm on R
    assert abs(fit.radius - R_TRUE) < 1e-2
    assert _axis_error_rad(fit.axis, axis) < 2e-3
    assert fit.axis @ guess > 0


def test_robust_loss_resists_outliers():
    pts, _, axis = _cloud(outliers=200)
    plain = fit_cylinder(pts)
    robust = fit_cylinder(pts, loss="soft_l1", f_scale_mm=0.02)
    assert abs(robust.radius - R_TRUE) < 2e-3  # mm, 5 % outliers of 0.5-2 mm
    assert abs(plain.radius - R_TRUE) > abs(robust.radius - R_TRUE)
    assert np.median(np.abs(robust.residuals_mm)) < 1.5 * SIGMA


def test_radial_deviation_and_profile():
    pts, point, axis = _cloud(n=8000)
    fit = fit_cylinder(pts)
    np.testing.assert_allclose(radial_deviation(pts, fit), fit.residuals_mm, atol=1e-12)
    prof = radius_profile(pts, fit, bin_width_mm=2.0)
    assert prof.z_mm.shape == prof.radius_mm.shape and prof.count.sum() == len(pts)
    # each bin has ~800 points: standard error 0.35 um; allow 2 um
    np.testing.assert_allclose(prof.radius_mm, R_TRUE, atol=2e-3)


def test_profile_of_tapered_tube():
    rng = np.random.default_rng(3)
    z = rng.uniform(0, 10, 5000)
    psi = rng.uniform(-np.pi, np.pi, 5000)
    r = 5.0 + 0.1 * z
    pts = np.column_stack([r * np.cos(psi), r * np.sin(psi), z])
    fit = fit_cylinder(pts, axis_guess=[0, 0, 1])
    prof = radius_profile(pts, fit, n_bins=10)
    truth = 5.0 + 0.1 * (prof.z_mm + fit.point[2])
    np.testing.assert_allclose(prof.radius_mm, truth, atol=0.01)  # bin width 1 mm: mean of linear r


def test_compare_to_ground_truth_surfaces():
    pts, point, axis = _cloud()
    comp = compare_to_radius_function(pts, lambda psi, z: np.full_like(psi, R_TRUE), point, axis)
    assert abs(comp.mean) < 1e-3 and abs(comp.sd - SIGMA) < 0.05 * SIGMA
    assert comp.rms >= comp.sd * 0.99 and comp.max_abs > 3 * SIGMA

    def sdf(p):
        r, _, _ = cylindrical_coordinates(p, point, axis)
        return r - (R_TRUE + 0.02)

    comp2 = compare_to_implicit(pts, sdf)
    assert comp2.mean == pytest.approx(-0.02, abs=1e-3)


def test_cylindrical_coordinates_reference_direction():
    pts = np.array([[1.0, 0, 5], [0, 2.0, -1]])
    r, psi, z = cylindrical_coordinates(pts, [0, 0, 0], [0, 0, 2], reference_dir=[1, 0, 0])
    np.testing.assert_allclose(r, [1, 2]) and np.testing.assert_allclose(psi, [0, np.pi / 2])
    np.testing.assert_allclose(z, [5, -1])


def test_errors():
    with pytest.raises(DegenerateInputError):
        fit_cylinder(np.zeros((3, 3)))
    with pytest.raises(DegenerateInputError):
        fit_cylinder(np.outer(np.arange(10.0), [1, 1, 1]))
    with pytest.raises(InputError):
        fit_cylinder(_cloud(n=50)[0], loss="l2")
    with pytest.raises(InputError):
        fit_cylinder(_cloud(n=50)[0], radius=-1)
