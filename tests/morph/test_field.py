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


# --- the fast normal equations (per-cell Gram blocks, sparse LU) against the definition ---------


def _dense_design(ax, ay, p):
    """The design matrix from its definition: B_y(p)_i · B_x(p)_j in column i * nx + j."""
    from panodic.morph.field import _dense_basis

    bx, by = _dense_basis(ax, p[:, 0]), _dense_basis(ay, p[:, 1])
    return (by[:, :, None] * bx[:, None, :]).reshape(len(p), -1)


def _reference_fit(p, v, ax, ay, w, smoothing, active):
    """Dense normal equations + penalty + ridge, numpy.linalg.solve (the fit's definition)."""
    from panodic.morph.field import _second_difference_rows

    D = _dense_design(ax, ay, p)
    normal = D.T @ (w[:, None] * D)
    rhs = D.T @ (w[:, None] * v)
    act = active.ravel()
    tri = _second_difference_rows(ax.n, ay.n, ax.periodic, ay.periodic)
    tri = tri[act[tri].all(axis=1)]
    scale = np.trace(normal) / act.sum()
    L = np.zeros((len(tri), ax.n * ay.n))
    for k, c in enumerate((1.0, -2.0, 1.0)):
        np.add.at(L, (np.arange(len(tri)), tri[:, k]), c)
    normal += smoothing * scale * L.T @ L
    idx = np.flatnonzero(act)
    sub = normal[np.ix_(idx, idx)]
    empty = np.diag(sub) < 1e-9 * scale
    sub[empty, empty] += scale * 1e-6
    coef = np.full((ax.n * ay.n, v.shape[1]), np.nan)
    coef[idx] = np.linalg.solve(sub, rhs[idx])
    return coef.reshape(ay.n, ax.n, -1)


@pytest.mark.parametrize("n_psi", [24, 3])  # 3: a cell's 4 rows wrap onto one control row twice
def test_fit_equals_the_dense_normal_equations(n_psi):
    # The conical rig's polar frame: psi periodic, a masked ring (inactive control points), zero
    # and fractional weights, the penalty on. Tolerance 1e-9 px: two exact solvers of a system of
    # condition ~1e6 in float64 (observed ~1e-13).
    ax, ay = Axis(100.0, 1200.0, 10), Axis(-np.pi, np.pi, n_psi, periodic=True)
    p = np.column_stack([RNG.uniform(300, 1100, 6000), RNG.uniform(-np.pi, np.pi, 6000)])
    v = np.column_stack([np.sin(p[:, 0] / 200) + p[:, 1], np.cos(p[:, 1]) * p[:, 0] / 500])
    w = RNG.uniform(0.2, 1.0, len(p)) * (RNG.random(len(p)) > 0.1)
    act = active_from_mask(ax, ay, p)
    assert not act.all()  # the ring leaves control points near rho = 100 inactive
    f = fit_field(p, v, ax, ay, weights=w, smoothing=1e-3, active=act)
    ref = _reference_fit(p, v, ax, ay, w, 1e-3, act)
    assert np.array_equal(np.isnan(f.coef), np.isnan(ref))
    q = p[:500]
    got = f(q)
    want = np.einsum("nk,kc->nc", _dense_design(ax, ay, q), np.nan_to_num(ref).reshape(-1, 2))
    assert np.max(np.abs(got - want)) < 1e-9


def test_field_evaluation_equals_its_definition():
    # __call__ (gathers per component) and the robust rounds' design evaluation against the dense
    # basis; the two fast paths must agree bit for bit (identical inlier decisions)
    from panodic.morph.field import SplineField, _Design, _design

    ax, ay = Axis(0.0, 800.0, 8), Axis(-np.pi, np.pi, 12, periodic=True)
    coef = RNG.normal(size=(12, 8, 2))
    p = np.column_stack([RNG.uniform(-50, 850, 3000), RNG.uniform(-4, 4, 3000)])
    f = SplineField(ax, ay, coef)
    want = _dense_design(ax, ay, p) @ coef.reshape(-1, 2)
    assert np.max(np.abs(f(p) - want)) < 1e-12  # float64 sums of 16 terms of order 1
    assert np.array_equal(_Design(ax, ay, p).evaluate(coef.reshape(-1, 2)), f(p))
    coef[3, 4] = np.nan  # inactive control point: NaN in the knot cells it belongs to
    f = SplineField(ax, ay, coef)
    cols, _ = _design(ax, ay, p)
    assert np.array_equal(np.isnan(f(p)[:, 0]), (cols == 3 * 8 + 4).any(axis=1))
    assert np.isnan(f(p)).any() and not np.isnan(f(p)).all()


def test_singular_fit_is_a_clear_error():
    # 3 points and no penalty for 49 coefficients: the normal matrix is singular
    p = np.array([[10.0, 10.0], [20.0, 30.0], [50.0, 40.0]])
    with pytest.raises(DegenerateInputError, match="too few matches"):
        fit_field(p, np.ones((3, 2)), Axis(0, 100, 7), Axis(0, 100, 7), smoothing=0.0)
