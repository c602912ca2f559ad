"""Noise Monte Carlo on noisy cylinders: E1 bias, unbiased trace and smoothed strain, seams (METHODS
§10).

Figures printed with ``pytest -s tests/surface/test_noise.py``.
"""

import numpy as np
import pytest
from scipy.integrate import trapezoid

from panodic.recon.cylinder import fit_cylinder
from panodic.surface.merge import apply_merge, merge_point_clouds
from panodic.surface.mesh import triangle_quality, tube_mesh
from panodic.surface.strain import smoothed_strain, triangle_strain
from panodic.surface.uncertainty import nodal_sigma, position_sigma, triangle_strain_sigma

AXIS = ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
SIGMA = 0.002  # mm position noise per point and state (METHODS §10 [sim]: triangle ~0.3 mm, 2 um)


def _grid_tube(radius=3.0, step=0.3, n_z=11):
    n_psi = int(round(2 * np.pi * radius / step))
    psi = np.linspace(-np.pi, np.pi, n_psi, endpoint=False)
    P, Z = np.meshgrid(psi, np.arange(n_z) * step)
    return np.column_stack([radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()])


def _expected_E1_linear(cov):
    """Mean of the larger eigenvalue of a zero-mean Gaussian 2x2 strain with covariance of (E11,
    E22, E12).

    E1 = tr/2 + |(a, b)| with a = (E11 - E22)/2, b = E12 independent here (Cov(a, b) = 0 for these
    covariances); E|(a, b)| = sqrt(pi/2) / (2 pi sa sb) * int_0^2pi q(th)^(-3/2) dth,
    q = cos^2/sa^2 + sin^2/sb^2 (polar integration of the bivariate normal).
    """
    sa2 = (cov[:, 0, 0] + cov[:, 1, 1]) / 4.0
    sb2 = cov[:, 2, 2]
    th = np.linspace(0.0, 2.0 * np.pi, 2001)
    q = np.cos(th)[None] ** 2 / sa2[:, None] + np.sin(th)[None] ** 2 / sb2[:, None]
    return np.sqrt(np.pi / 2) / (2 * np.pi * np.sqrt(sa2 * sb2)) * trapezoid(q**-1.5, th, axis=1)


def test_pure_noise_bias_of_E1_trace_and_smoothed_strain():
    X = _grid_tube(n_z=16)
    tri = tube_mesh(X, *AXIS)
    interior = (X[:, 2] > 0.9) & (X[:, 2] < X[:, 2].max() - 0.9)
    rng = np.random.default_rng(0)
    e1, e2, tr, se1, scc, saa, str_ = [], [], [], [], [], [], []
    n_trials = 40
    for _ in range(n_trials):
        ref = X + rng.normal(0, SIGMA, X.shape)
        cur = X + rng.normal(0, SIGMA, X.shape)
        s = triangle_strain(ref, cur, tri, axis=AXIS)
        e1.append(s.E1), e2.append(s.E2), tr.append(s.trace)
        sm = smoothed_strain(ref, cur, 1.5, axis=AXIS, sigma_mm=np.sqrt(2) * SIGMA)
        se1.append(sm.E1[interior]), scc.append(sm.E_cc[interior]), saa.append(sm.E_aa[interior])
        str_.append(sm.trace[interior])
    e1, e2, tr, se1, scc, saa, str_ = map(np.concatenate, (e1, e2, tr, se1, scc, saa, str_))
    sig = triangle_strain_sigma(X, tri, SIGMA)
    pred_e1 = _expected_E1_linear(sig.covariance).mean()
    print(
        f"\ntriangles 0.3 mm, sigma 2 um: E1 {e1.mean():+.5f} +- {e1.std():.5f} "
        f"(linear-Gaussian prediction "
        f"{pred_e1:+.5f}), E2 {e2.mean():+.5f}, trace {tr.mean():+.6f} +- {tr.std():.5f} "
        f"(predicted sd {sig.sigma_trace.mean():.5f})"
    )
    print(
        f"smoothed, gauge 1.5 mm: E_cc {scc.mean():+.6f} +- {scc.std():.5f}, "
        f"E_aa {saa.mean():+.6f} +- "
        f"{saa.std():.5f} (predicted sd {np.nanmean(sm.sigma_E[interior]):.5f}), "
        f"trace {str_.mean():+.6f}, "
        f"E1 {se1.mean():+.5f}"
    )
    # E1 of pure noise is positive, E2 negative, as predicted (5 %: MC error ~0.5 %, + 2nd-order
    # terms)
    assert e1.mean() > 0.008 and e2.mean() < -0.008  # METHODS [sim]: +0.012 / -0.012
    assert e1.mean() == pytest.approx(pred_e1, rel=0.05)
    assert -e2.mean() == pytest.approx(pred_e1, rel=0.05)
    assert tr.std() == pytest.approx(sig.sigma_trace.mean(), rel=0.05)
    # trace: only the second-order bias (~1/2 E|H|^2), under 10 % of the E1 bias
    assert abs(tr.mean()) < 0.1 * e1.mean()
    # smoothed components: unbiased within 4 standard errors (from the spread of the per-trial
    # means,
    # since overlapping windows correlate neighbouring nodes), sd as predicted (10 %)
    for comp in (scc, saa, str_):
        trial_means = comp.reshape(n_trials, -1).mean(axis=1)
        assert abs(comp.mean()) < 4 * trial_means.std(ddof=1) / np.sqrt(n_trials)
    pred = np.nanmean(sm.sigma_E[interior])
    assert scc.std() == pytest.approx(pred, rel=0.1) and saa.std() == pytest.approx(pred, rel=0.1)
    # the smoothed E1 keeps an eigenvalue bias, but far smaller than the triangles'
    assert 0 < se1.mean() < 0.25 * e1.mean()


def test_linear_sigma_formula_equilateral():
    ell = 0.4
    pts = np.array([[0, 0, 0], [ell, 0, 0], [ell / 2, ell * np.sqrt(3) / 2, 0]])
    sig = triangle_strain_sigma(pts, np.array([[0, 1, 2]]), 0.001, 0.0)
    assert sig.sigma_E[0] == pytest.approx(0.001 * np.sqrt(2) / ell, rel=1e-12)
    assert sig.sigma_trace[0] == pytest.approx(np.sqrt(2) * sig.sigma_E[0], rel=1e-12)
    nod = nodal_sigma(sig.sigma_E, np.array([[0, 1, 2]]), [1.0], 4)
    assert nod[0] == pytest.approx(sig.sigma_E[0]) and np.isnan(nod[3])
    assert position_sigma(0.02, 200.0, 4000.0) == pytest.approx(0.001)
    assert position_sigma(0.02, 200.0, 4000.0, conditioning=0.25) == pytest.approx(0.002)


def _patches(radius=6.0, step=0.3, length=6.0, n_views=4, half_deg=55.0, seed=0):
    """Four simulated views, each a regular (s, z) grid with its own phase, 20 deg overlaps."""
    rng = np.random.default_rng(seed)
    half = np.deg2rad(half_deg)
    pts, cond = [], []
    for v in range(n_views):
        phi = v * 2 * np.pi / n_views
        s = np.arange(-half * radius + rng.uniform(0, step), half * radius, step)
        z = np.arange(rng.uniform(0, step), length, step)
        S, Z = np.meshgrid(s, z)
        psi = phi + S.ravel() / radius
        pts.append(np.column_stack([radius * np.cos(psi), radius * np.sin(psi), Z.ravel()]))
        cond.append(np.cos(S.ravel() / radius))  # better conditioned near the view centre
    return pts, cond


def _seam_ratio(s, fit, seams, radius, length, name):
    c = s.centroid - fit.point
    psi = np.arctan2(c[:, 1], c[:, 0])
    dist = np.min(np.abs(np.angle(np.exp(1j * (psi[:, None] - seams[None])))), axis=1) * radius
    inner = (s.centroid[:, 2] > 0.5) & (s.centroid[:, 2] < length - 0.5)
    band = dist < 0.6  # +- 2 grid steps around each seam
    v = getattr(s, name)
    per_seam = []
    for k in range(len(seams)):
        near = np.abs(np.angle(np.exp(1j * (psi - seams[k])))) * radius < 0.6
        per_seam.append(np.std(v[near & inner]))
    return np.std(v[band & inner]), np.std(v[~band & inner]), per_seam


def test_closed_tube_from_patches_has_no_seam_spikes():
    X, cond = _patches()
    step, radius, length = 0.3, 6.0, 6.0
    seams = np.pi / 4 + np.arange(4) * np.pi / 2
    rng = np.random.default_rng(1)
    stats = {"E_cc": [], "E1": [], "trace": []}
    naive = []
    for _ in range(6):
        ref = [x + rng.normal(0, SIGMA, x.shape) for x in X]
        cur = [x * [1.05, 1.05, 1.02] + rng.normal(0, SIGMA, x.shape) for x in X]
        merge = merge_point_clouds(ref, 0.8 * step, quality=cond, across_clouds_only=False)
        ref_m, cur_m = apply_merge(merge, ref), apply_merge(merge, cur)
        fit = fit_cylinder(ref_m)
        tri = tube_mesh(ref_m, fit.point, fit.axis)
        s = triangle_strain(ref_m, cur_m, tri, axis=fit)
        for name in stats:
            stats[name].append(_seam_ratio(s, fit, seams, radius, length, name))
        # the same clouds without merging and without sliver rules: the seams must spike
        ref_all, cur_all = np.vstack(ref), np.vstack(cur)
        tri_n = tube_mesh(ref_all, fit.point, fit.axis, max_edge_factor=50.0, min_angle_deg=0.0)
        naive.append(
            _seam_ratio(
                triangle_strain(ref_all, cur_all, tri_n, axis=fit), fit, seams, radius, length, "E1"
            )
        )
    min_angle, _, _ = triangle_quality(ref_m, tri)
    assert min_angle.min() >= np.deg2rad(20)
    print()
    for name, vals in stats.items():
        seam_sd = np.mean([v[0] for v in vals])
        else_sd = np.mean([v[1] for v in vals])
        per = np.mean([v[2] for v in vals], axis=0)
        print(
            f"{name}: sd in +-0.6 mm seam bands {seam_sd:.5f}, elsewhere {else_sd:.5f}, "
            f"ratio {seam_sd / else_sd:.3f}; "
            f"per seam {np.round(per / else_sd, 3)}"
        )
        assert 0.8 < seam_sd / else_sd < 1.2  # the "within 20 %"
        assert np.all((per / else_sd > 0.8) & (per / else_sd < 1.2))
    naive_ratio = np.mean([v[0] for v in naive]) / np.mean([v[1] for v in naive])
    print(f"unmerged, no sliver rules: E1 seam / elsewhere sd ratio {naive_ratio:.2f}")
    assert naive_ratio > 1.5


@pytest.mark.parametrize("n_views, half_angle_deg", [(2, 15.0), (4, 15.0), (4, 0.5)])
def test_position_sd_from_the_triangulation_residuals(n_views, half_angle_deg):
    # rays through known points, each moved sideways by isotropic noise of SD 0.01 mm; the pooled
    # residual σ_lat is exact for two rays and an upper estimate for more (the stored largest
    # distance stands for all of them: measured 1.38x for 4); the predicted worst-direction SD
    # matches the largest principal SD of the real points for two rays (10 %) and bounds it for
    # four (measured 1.37x)
    from panodic.optics.rays import RayBundle
    from panodic.recon.triangulate import triangulate_rays
    from panodic.surface.uncertainty import ray_residual_sigma, triangulation_position_sd

    rng = np.random.default_rng(4)
    n, sigma = 4000, 0.01
    truth = rng.uniform(-5, 5, (n, 3))
    bundles = []
    for k in range(n_views):
        az = 2 * np.pi * k / n_views
        h = np.deg2rad(half_angle_deg)
        d = np.array([np.sin(h) * np.cos(az), np.sin(h) * np.sin(az), np.cos(h)])
        a = np.cross(d, [1.0, 0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(d, a)
        off = rng.normal(0, sigma, (n, 2))
        origins = truth - 100 * d + off[:, :1] * a + off[:, 1:] * b
        bundles.append(RayBundle(origins, np.tile(d, (n, 1)), np.ones(n, bool)))
    tri = triangulate_rays(bundles)
    lat = ray_residual_sigma(tri.max_ray_distance_mm, tri.n_rays, tri.valid)
    sd, lat2 = triangulation_position_sd(
        tri.max_ray_distance_mm, tri.n_rays, tri.conditioning, tri.valid
    )
    err = tri.points - truth
    worst = np.sqrt(np.linalg.eigvalsh(np.cov(err.T)).max())
    print(f"{n_views} views, {half_angle_deg} deg: σ_lat {lat:.5f} mm (truth {sigma}), predicted "
          f"SD {np.median(sd):.5f} mm, largest principal SD of the points {worst:.5f} mm")
    assert lat2 == lat
    if n_views == 2:
        assert lat == pytest.approx(sigma, rel=0.05)
        assert np.median(sd) == pytest.approx(worst, rel=0.1)
    else:
        assert sigma < lat < 1.5 * sigma
        assert worst < np.median(sd) < 1.6 * worst
    assert np.isnan(ray_residual_sigma([0.01], [1]))  # no point with two rays: no estimate
