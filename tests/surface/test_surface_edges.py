"""Smoothed strain at the sample's ends: one-sided gauge windows (METHODS §10).

On the conical rig the camera's image rows are arcs on the artery, 0.16 mm apart near the ends of
the sample and 0.02 mm along a row. At the tip of an arc where the sample ends, the 0.3 mm gauge
window holds only that one curved row, the quadratic terms and the axial slope are then nearly
collinear, and the quadratic fit amplified the noise ~250x (0.64 strain error on one end node of the
conical twin, median error 0.0006). Such nodes must take the linear fit (or be NaN), never a wild
value.
"""

import numpy as np
import pytest

from panodic.surface import smoothing
from panodic.surface.smoothing import smoothed_strain

AXIS = ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
LAM_T, LAM_Z = 1.1, 1.05  # inflation: E_cc = 0.105, E_aa = 0.05125 exactly
GAUGE_MM = 0.3


def _arc_rows(R=1.5, ds=0.02, dz=0.16, a=5.6, n_rows=12, half=0.6):
    """Rows ``z = z_k + a s²`` on a cylinder of radius R (s: arc length, mm), cut by the sample's
    far end: the conical twin's end geometry."""
    s = np.arange(-half, half + 1e-9, ds)
    S, Zk = np.meshgrid(s, np.arange(n_rows) * dz)
    Z = Zk + a * S**2
    keep = Z <= (n_rows - 1) * dz
    S, Z = S[keep], Z[keep]
    return np.column_stack([R * np.cos(S / R), R * np.sin(S / R), Z])


def _errors(sm):
    e_cc = sm.E_cc - (LAM_T**2 - 1) / 2
    e_aa = sm.E_aa - (LAM_Z**2 - 1) / 2
    return np.maximum(np.abs(e_cc), np.abs(e_aa))


def _noisy(seed, sigma=0.0003):
    X = _arc_rows()
    rng = np.random.default_rng(seed)
    ref = X + rng.normal(0, sigma, X.shape)
    cur = X * [LAM_T, LAM_T, LAM_Z] + rng.normal(0, sigma, X.shape)
    return X, smoothed_strain(ref, cur, GAUGE_MM, axis=AXIS, sigma_mm=sigma * np.sqrt(2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_sided_windows_are_bounded_or_nan(seed):
    X, sm = _noisy(seed)
    ok = sm.valid
    assert np.array_equal(ok, sm.fit_order > 0) and np.all(np.isnan(sm.E1[~ok]))
    assert ok.mean() > 0.95  # NaN only where even the linear fit is ill-posed (3 of 434 nodes)
    tips = np.argsort(X[:, 2])[:5]  # the vertex of the first row: one curved row in the window
    assert np.all(sm.fit_order[tips] == 1)
    err = _errors(sm)[ok]
    med_sigma = np.median(sm.sigma_E[ok])
    # the guard bounds the noise amplification: the linear fit's slope SD is at most 3x that of a
    # full window of as many points (observed max/median 5.0; the quadratic-only fit gave 190-250)
    assert sm.sigma_E[ok].max() < 8 * med_sigma
    # and the predicted SD is right (Gaussian noise: 6 SDs over ~430 nodes, observed <= 5.2)
    assert np.all(err < 6 * sm.sigma_E[ok])
    # absolute: 0.3 um position noise, median error 0.002; old quadratic-only max 0.25-0.56
    assert err.max() < 0.05


def test_quadratic_only_fit_was_wild(monkeypatch):
    # the guard switched off reproduces the failure the tests above exclude
    monkeypatch.setattr(smoothing, "_MAX_SLOPE_INFLATION", np.inf)
    _, sm = _noisy(0)
    assert np.nanmax(_errors(sm)) > 0.1


def test_linear_fallback_bias_on_exact_data():
    # noise-free: the quadratic nodes are exact (1e-9); on a one-row window the linear fit reads
    # the row's circumferential curvature as an axial slope of the height, tilting the axial
    # tangent by ε = 1/(2 R a) = 0.06 rad: E_aa error ½(λθ² − λz²) ε² = 1.9e-4 (bound 5e-4)
    X = _arc_rows()
    sm = smoothed_strain(X, X * [LAM_T, LAM_T, LAM_Z], GAUGE_MM, axis=AXIS)
    err = _errors(sm)
    quad, lin = sm.fit_order == 2, sm.fit_order == 1
    assert lin.sum() > 20 and quad.sum() > 300
    assert err[quad].max() < 1e-9
    assert err[lin].max() < 5e-4
    assert "fit_order_smooth" in sm.fields()
