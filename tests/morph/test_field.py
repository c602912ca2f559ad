"""Stiff spline fields: exact reproduction, periodic axis, robustness, mask awareness."""

import numpy as np
import pytest

from panodic.errors import DegenerateInputError, InputError
from panodic.morph.field import Axis, active_from_mask, fit_field, robust_fit_field
from panodic.morph.matching import normalized_median_test

RNG = np.random.default_rng(7)


def _cubic(p):
    x, y = p[:, 0] / 100, p[:, 1] / 100
    return np.column_stack([0.3 + 0.02 * x**3 - 0.1 * x * y + y**2, -1 + 0.5 * x - 0.04 * y**3])


def test_uniform_cubic_bsplines_reproduce_cubic_polynomials_exactly():
    # Cubic B-splines span all cubics on their domain: with no penalty the fit is exact
    # (tolerance 1e-8 px: double-precision normal equations of a 7x7 basis).
    ax, ay = Axis(0, 400, 7), Axis(0, 300, 6)
    p = RNG.uniform([0, 0], [400, 300], (2000, 2))
    f = fit_field(p, _cubic(p), ax, ay, smoothing=0.0)
    q = RNG.uniform([0, 0], [400, 300], (500, 2))
    assert np.max(np.abs(f(q) - _cubic(q))) < 1e-8


def test_basis_is_a_partition_of_unity():
    for axis in (Axis(-3.0, 5.0, 5), Axis(-np.pi, np.pi, 8, periodic=True)):
        x = np.linspace(axis.lo, axis.hi, 1001)
        _, val = axis.basis(x)
        assert np.allclose(val.sum(axis=1), 1.0, atol=1e-14)


def test_periodic_axis_fits_across_the_seam():
    ax, ay = Axis(100, 200, 5), Axis(-np.pi, np.pi, 16, periodic=True)
    rho = RNG.uniform(100, 200, 4000)
    psi = RNG.uniform(-np.pi, np.pi, 4000)
    val = np.column_stack([2 * np.cos(psi), np.sin(psi) * rho / 100])
    f = fit_field(np.column_stack([rho, psi]), val, ax, ay, smoothing=0.0)
    # Values at psi = +pi and -pi are the same point: the field must agree there exactly.
    edge = np.array([[150.0, np.pi - 1e-12], [150.0, -np.pi]])
    v = f(edge)
    assert np.allclose(v[0], v[1], atol=1e-9)
    # 16 cubic pieces over one period approximate cos to ~1e-3 (h^4 error term): 0.005 px bound.
    q = np.column_stack([RNG.uniform(100, 200, 300), RNG.uniform(-np.pi, np.pi, 300)])
    truth = np.column_stack([2 * np.cos(q[:, 1]), np.sin(q[:, 1]) * q[:, 0] / 100])
    assert np.max(np.abs(f(q) - truth)) < 5e-3


def test_robust_fit_rejects_gross_outliers():
    ax, ay = Axis(0, 400, 6), Axis(0, 300, 6)
    p = RNG.uniform([0, 0], [400, 300], (1000, 2))
    v = _cubic(p) + RNG.normal(0, 0.02, (1000, 2))
    bad = RNG.choice(1000, 50, replace=False)
    v[bad] += RNG.uniform(5, 30, (50, 2)) * RNG.choice([-1, 1], (50, 2))
    f, inlier = robust_fit_field(p, v, ax, ay)
    assert not inlier[bad].any()
    # Rayleigh-distributed residual norms: ~1.5 % of good points fall beyond median + 3 MAD.
    assert inlier.sum() >= 0.97 * 950
    # Remaining error is at the noise level (0.02 px SD, 1000 points over 36 coefficients).
    assert np.sqrt(np.mean((f(p) - _cubic(p)) ** 2)) < 0.01


def test_mask_aware_fit_does_not_bridge_a_hole():
    # Two regions 200 px apart: with an active mask, the fit in region A must not depend on the
    # values measured in region B (same positions, unrelated values), because no control point and
    # no penalty term spans the hole.
    ax, ay = Axis(0, 500, 20), Axis(0, 100, 5)
    a = RNG.uniform([0, 0], [150, 100], (1500, 2))
    b = RNG.uniform([350, 0], [500, 100], (1500, 2))
    va = np.column_stack([a[:, 0] * 0.01, np.ones(len(a))])
    act = active_from_mask(ax, ay, np.vstack([a, b]))
    fits = []
    for vb in (np.column_stack([-50 + 0 * b[:, 0], b[:, 1] * 0.3]), RNG.normal(0, 5, (1500, 2))):
        fits.append(
            fit_field(np.vstack([a, b]), np.vstack([va, vb]), ax, ay, active=act, smoothing=1e-2)
        )
    q = RNG.uniform([0, 0], [150, 100], (200, 2))
    assert np.max(np.abs(fits[0](q) - fits[1](q))) < 1e-9
    assert np.isnan(fits[0].coef[:, 9:11, 0]).all()  # control columns in the middle of the hole


def test_too_few_points_is_a_clear_error():
    with pytest.raises(DegenerateInputError, match="consistent matches"):
        robust_fit_field(np.zeros((2, 2)), np.zeros((2, 2)), Axis(0, 1, 4), Axis(0, 1, 4))
    with pytest.raises(InputError, match="at least 4"):
        Axis(0, 1, 3)


def test_normalized_median_test_flags_isolated_outliers():
    xy = RNG.uniform(0, 500, (800, 2))
    d = np.column_stack([0.01 * xy[:, 0], -0.02 * xy[:, 1]]) + RNG.normal(0, 0.05, (800, 2))
    bad = np.arange(0, 800, 20)
    d[bad] += 8.0
    keep = normalized_median_test(xy, d)
    assert not keep[bad].any()
    assert keep.sum() > 0.97 * (800 - len(bad))
