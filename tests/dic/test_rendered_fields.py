"""Subset DIC on rendered speckle with known displacement fields (tests/dic/_speckle.py).

Each current image is rendered from the analytic pattern at the inverse-deformed positions with
4 × 4 supersampling; the reference image is never interpolated.
"""

import numpy as np
import pytest
from _speckle import Speckle, render

from panodic.dic import DICSettings, Status, correlate
from panodic.dic.interpolation import SplineImage

SHAPE = (160, 160)
CENTRE = 80.0


@pytest.fixture(scope="module")
def pattern():
    return Speckle(SHAPE, seed=2)


@pytest.fixture(scope="module")
def reference(pattern):
    return render(pattern, SHAPE)


def _valid(r):
    """Valid points; every point whose displaced subset stays in the image must be valid."""
    inside = r.status != Status.OUT_OF_BOUNDS
    assert inside.mean() > 0.8 and r.valid[inside].mean() > 0.99, r.status_counts()
    return r.valid


def test_subpixel_and_large_translation(pattern, reference):
    # noise-free, float images, quintic spline: the interpolation bias is ~2e-4 px
    ATOL_PX = 1e-3
    for shift in ((0.3, -0.45), (6.6, -3.2)):
        cur = render(pattern, SHAPE, lambda x, y, s=shift: (s[0] + 0 * x, s[1] + 0 * y))
        r = correlate(reference, cur, settings=DICSettings(step_px=10))  # automatic seed (FFT)
        ok = _valid(r)
        assert abs(np.mean(r.u[ok]) - shift[0]) < ATOL_PX
        assert abs(np.mean(r.v[ok]) - shift[1]) < ATOL_PX
        assert np.std(r.u[ok]) < ATOL_PX and np.std(r.v[ok]) < ATOL_PX


def test_biaxial_strain_one_percent(pattern, reference):
    # issue #3: strain error <= 5e-5 for 1 % biaxial strain (first order, 31 px, no noise)
    STRAIN_ATOL = 5e-5
    e = 0.01
    cur = render(pattern, SHAPE, lambda x, y: (e * (x - CENTRE), e * (y - CENTRE)))
    r = correlate(reference, cur, settings=DICSettings(step_px=10))
    ok = _valid(r)
    for name, want in (("ux", e), ("vy", e), ("uy", 0.0), ("vx", 0.0)):
        err = r.param(name)[ok] - want
        assert abs(err.mean()) < STRAIN_ATOL, (name, err.mean())
        assert err.std() < 4 * STRAIN_ATOL, (name, err.std())
    u_true = e * (r.xy[ok, 0] - CENTRE)
    assert np.abs(r.u[ok] - u_true).max() < 2e-3  # px


def test_quadratic_field_second_order_unbiased_first_order_biased(pattern, reference):
    # u = ½ k (x − c)², v = ½ k (y − c)²: over a 31 px subset a first-order fit mis-reads the
    # centre displacement by about ½ k ⟨Δx²⟩_weighted ≈ ½ k h²/3 = 7.5e-3 px for k = 2e-4 / px;
    # the second-order shape function represents the field exactly
    k = 2e-4
    cur = render(pattern, SHAPE, lambda x, y: (0.5 * k * (x - CENTRE) ** 2,
                                               0.5 * k * (y - CENTRE) ** 2))
    bias = {}
    for order in (1, 2):
        r = correlate(reference, cur, settings=DICSettings(step_px=10, order=order))
        ok = _valid(r)
        u_true = 0.5 * k * (r.xy[ok, 0] - CENTRE) ** 2
        v_true = 0.5 * k * (r.xy[ok, 1] - CENTRE) ** 2
        bias[order] = (np.mean(r.u[ok] - u_true), np.mean(r.v[ok] - v_true))
        if order == 2:
            np.testing.assert_allclose(r.param("uxx")[ok].mean(), k, rtol=0.02)
            np.testing.assert_allclose(r.param("vyy")[ok].mean(), k, rtol=0.02)
    print(f"quadratic field: mean u, v error first order {bias[1]}, second order {bias[2]} px")
    assert all(abs(b) < 1e-3 for b in bias[2])  # second order: unbiased (interpolation only)
    assert all(b > 4e-3 for b in bias[1])  # first order: biased toward the subset-mean curvature


def test_noise_limit_first_order(pattern, reference):
    # issue #3: SD of u within 1.15 × √2 σ / √(Σ f_x²) (Wang et al. 2007) with σ = 2 grey levels,
    # 31 px subsets; 6 noise realisations × 64 points give the SD to about ±4 %
    sigma, shift = 2.0, (0.4, 0.25)
    clean = render(pattern, SHAPE, lambda x, y: (shift[0] + 0 * x, shift[1] + 0 * y))
    st = DICSettings(step_px=16)
    gx = SplineImage.from_image(reference, 5).gx
    rng = np.random.default_rng(5)
    errs, bounds = [], None
    for _ in range(6):
        f = reference + rng.normal(0, sigma, SHAPE)
        g = clean + rng.normal(0, sigma, SHAPE)
        r = correlate(f, g, settings=st)
        ok = _valid(r)
        errs.append((r.u - shift[0])[ok])
        if bounds is None:
            h = st.half_px
            bounds = np.array([np.sqrt(2) * sigma / np.sqrt(np.sum(
                gx[int(y) - h : int(y) + h + 1, int(x) - h : int(x) + h + 1] ** 2))
                for x, y in r.xy[ok]])
    sd = np.std(np.concatenate(errs))
    bound = np.sqrt(np.mean(bounds**2))
    print(f"noise limit: SD(u) = {sd:.5f} px, bound = {bound:.5f} px, ratio = {sd / bound:.3f}")
    assert sd <= 1.15 * bound


def test_s_curve_amplitude_quintic_vs_cubic(pattern, reference):
    # issue #3: S-curve (mean error over sub-pixel shifts 0–1 px) amplitude <= 0.001 px with the
    # quintic B-spline; the cubic one is printed (about 0.002 px) and must be clearly worse
    shifts = np.linspace(0.0, 1.0, 11)
    curs = [render(pattern, SHAPE, lambda x, y, s=s: (s + 0 * x, 0 * y)) for s in shifts]
    amp = {}
    for interp in ("bspline5", "bspline3"):
        st = DICSettings(step_px=8, interpolation=interp)
        errs = np.array([np.mean((r := correlate(reference, c, settings=st)).u[_valid(r)]) - s
                         for s, c in zip(shifts, curs, strict=True)])
        amp[interp] = (errs.max() - errs.min()) / 2
    print(f"S-curve amplitude: quintic {amp['bspline5']:.5f} px, cubic {amp['bspline3']:.5f} px")
    assert amp["bspline5"] <= 1e-3
    assert amp["bspline3"] > 2 * amp["bspline5"]
