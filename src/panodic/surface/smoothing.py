"""Smoothed surface strain over a gauge length: a local quadratic fit of the displacement (METHODS
§10).

For every node i, the reference points within ``gauge_length_mm / 2`` of it are expressed in the
node's tangent plane (normal from the PCA of the neighbourhood): ``ξ, η`` along the tangent axes and
``w`` along the normal. Uniformly weighted least squares fits quadratics in (ξ, η)

    w(ξ, η)  = c · q,    u(ξ, η) = C · q,    q = [1, ξ, η, ξ², ξη, η²]

to the height ``w`` of the reference surface and to the 3-D displacement ``u = x − X``. At the node
the reference tangents are ``G_α = t_α + ∂w/∂ξ_α n`` and the current ones ``g_α = G_α + ∂u/∂ξ_α``,
from which ``E = ½(C − I)`` follows exactly as for a triangle (only lengths and angles of the
current
tangents enter). The fit is linear in the data, so F's noise has zero mean and E carries only the
second-order bias ≈ ½·E‖δ∇u‖², small for a gauge length of several grid steps.

Windows at the sample's edges (METHODS §10): where the neighbourhood is one-sided (the node at
the end rows of the sample, two close rows of points, a corner) the quadratic terms and the slopes
are nearly collinear and the slopes become noise amplified many times (0.64 strain error at one
end-row node of the conical twin, median 0.0006). Every node is therefore also fitted with the
linear model ``q = [1, ξ, η]`` and the quadratic one is kept only while its predicted slope SD
(from ``(QᵀQ)⁻¹``, below) is at most ``_MAX_SLOPE_INFLATION`` = 3 times the linear one's (1 for
a symmetric window, 3.9 for a half disc). Otherwise the node takes the linear fit, which
estimates the mean gradient of the window, i.e. the gradient at the window's centroid: a bias of
(∇E)·offset instead of the quadratic's noise. Where the linear slope SD is itself more than 3
times that of an ideal full window of as many points (uniform on the disc, ``E[ξ²] = 1/4``;
half disc 1.6), or either normal matrix has ``cond ≥ _MAX_COND``, the node is NaN and invalid.
``fit_order`` (N,) records the outcome per node: 2 quadratic, 1 linear fallback, 0 none (NaN).

Uncertainty: with independent isotropic position noise of variance σ_X² in each state, the slope
coefficients have variance σ² [(QᵀQ)⁻¹]_αα (σ² = σ_ref² + σ_cur², the neighbourhood mean), and
the standard deviation of a normal strain component, averaged over in-plane directions, is
``σ_E = σ·√(½([(QᵀQ)⁻¹]_ξξ + [(QᵀQ)⁻¹]_ηη))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from panodic._util import as_points, normalize, require_positive
from panodic.errors import InputError
from panodic.surface._tensors import (
    cylindrical_components,
    green_lagrange_from_tangents,
    parse_axis,
    principal,
)

_CHUNK = 2048
# Coordinates are scaled by the window radius, so a well-spread neighbourhood gives cond(QᵀQ) of
# order 10-100 (a P2 triangle of 6 points ~1e4). Two columns of points make ξ and ξ² collinear and
# cond ~1e8 and more: the quadratic's slope is then noise, so such nodes take the linear fit (or
# are invalid when that is ill-conditioned too).
_MAX_COND = 1e6
# Largest accepted slope-SD inflation: of the quadratic over the linear fit on the same window (a
# symmetric window gives 1, a half disc 3.9, a quarter disc 5.5), and of the linear fit over an
# ideal full window of as many points (half disc 1.6, quarter 2.1, two close rows far more).
_MAX_SLOPE_INFLATION = 3.0


@dataclass(frozen=True)
class SmoothedStrain:
    """Per-node strain from local quadratic fits (N nodes).

    Attributes
    ----------
    E : (N, 2, 2) Green–Lagrange strain in the node's reference tangent frame ``basis``.
    E1, E2 : (N,) principal values; dir1, dir2 : (N, 3) principal directions (world frame).
    basis : (N, 2, 3) tangent frame rows; normal : (N, 3) reference unit normal.
    n_neighbours : (N,) points used by each fit.
    fit_order : (N,) int8, the local model per node: 2 quadratic, 1 linear (one-sided window at
        the sample's edge, see the module docstring), 0 invalid (NaN).
    sigma_E : (N,) predicted SD of a normal strain component (NaN without ``sigma_mm``).
    E_cc, E_aa, E_ca : (N,) cylindrical components (None without an axis).
    valid : (N,) bool (``fit_order > 0``); nodes with too few neighbours, a singular fit or a
        window too one-sided even for the linear model are NaN.
    gauge_length_mm : float, the fitting window diameter.
    """

    E: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    dir1: np.ndarray
    dir2: np.ndarray
    basis: np.ndarray
    normal: np.ndarray
    n_neighbours: np.ndarray
    sigma_E: np.ndarray
    valid: np.ndarray
    gauge_length_mm: float
    E_cc: np.ndarray | None = None
    E_aa: np.ndarray | None = None
    E_ca: np.ndarray | None = None
    fit_order: np.ndarray | None = None

    @property
    def trace(self) -> np.ndarray:
        return self.E[:, 0, 0] + self.E[:, 1, 1]

    def fields(self) -> dict[str, np.ndarray]:
        out = {
            "E1_smooth": self.E1,
            "E2_smooth": self.E2,
            "E_trace_smooth": self.trace,
            "dir1_smooth": self.dir1,
            "sigma_E_smooth": self.sigma_E,
        }
        if self.fit_order is not None:
            out["fit_order_smooth"] = self.fit_order
        for name in ("E_cc", "E_aa", "E_ca"):
            if getattr(self, name) is not None:
                out[name + "_smooth"] = getattr(self, name)
        return out


def _fit_chunk(ref, disp, nodes, nbr, nmask, h):
    """Local fits for a chunk of nodes: tangent pairs, fit order (2, 1 or 0 = none), slope terms.

    Both the quadratic and the linear model are solved; the quadratic is kept unless its slope SD
    exceeds the linear one's by ``_MAX_SLOPE_INFLATION`` (a one-sided window), the linear one
    unless its own slope SD exceeds that of an ideal full window by the same factor.
    """
    X = ref[nbr]  # (M, K, 3), padded rows are masked
    wts = nmask.astype(float)
    cnt = wts.sum(axis=1)
    centre = ref[nodes]
    d = X - centre[:, None, :]
    mean = np.einsum("mk,mkc->mc", wts, d) / cnt[:, None]
    dc = (d - mean[:, None, :]) * wts[..., None]
    cov = np.einsum("mki,mkj->mij", dc, dc)
    _, vec = np.linalg.eigh(cov)
    n = vec[:, :, 0]
    helper = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t1 = normalize(np.cross(helper, n))
    t2 = np.cross(n, t1)
    xi = np.einsum("mkc,mc->mk", d, t1) / h
    eta = np.einsum("mkc,mc->mk", d, t2) / h
    w = np.einsum("mkc,mc->mk", d, n)
    Q = np.stack([np.ones_like(xi), xi, eta, xi * xi, xi * eta, eta * eta], axis=2) * wts[..., None]
    rhs = np.concatenate([w[..., None], disp[nbr]], axis=2) * wts[..., None]  # (M, K, 4)
    QtQ = np.einsum("mki,mkj->mij", Q, Q)
    Qtr = np.einsum("mki,mkj->mij", Q, rhs)  # (M, 6, 4)
    inv2, ok2 = _inverse(QtQ.copy(), cnt >= 6)
    inv1, ok1 = _inverse(QtQ[:, :3, :3].copy(), cnt >= 3)
    var2 = 0.5 * (inv2[:, 1, 1] + inv2[:, 2, 2])
    var1 = 0.5 * (inv1[:, 1, 1] + inv1[:, 2, 2])
    # ideal window: n points spread uniformly over the unit disc, E[ξ²] = 1/4
    ok1 &= var1 * cnt / 4.0 <= _MAX_SLOPE_INFLATION**2
    ok2 &= var2 <= _MAX_SLOPE_INFLATION**2 * var1
    order = np.where(ok2, 2, np.where(ok1, 1, 0)).astype(np.int8)
    slopes2 = (inv2 @ Qtr)[:, 1:3]  # (M, 2, 4): ∂/∂ξ, ∂/∂η of (w, u)
    slopes1 = (inv1 @ Qtr[:, :3])[:, 1:3]
    lin = (order == 1)[:, None, None]
    slopes = np.where(lin, slopes1, slopes2) / h
    dw = slopes[:, :, 0]  # ∂w/∂ξ, ∂w/∂η
    du = slopes[:, :, 1:]  # (M, 2, 3)
    G1 = t1 + dw[:, :1] * n
    G2 = t2 + dw[:, 1:] * n
    slope_var = np.where(order == 1, var1, var2) / h**2
    return G1, G2, G1 + du[:, 0], G2 + du[:, 1], order, slope_var


def _inverse(normal, enough):
    """Inverses (M, p, p) of normal matrices and a mask of those well conditioned (others: I)."""
    ok = enough & np.all(np.isfinite(normal), axis=(1, 2))
    normal[~ok] = np.eye(normal.shape[1])
    ok &= np.linalg.cond(normal) < _MAX_COND
    normal[~ok] = np.eye(normal.shape[1])
    return np.linalg.inv(normal), ok


def smoothed_strain(
    ref_points,
    cur_points,
    gauge_length_mm: float,
    axis=None,
    *,
    valid=None,
    sigma_mm=None,
    min_neighbours: int = 10,
) -> SmoothedStrain:
    """Strain at every point from a quadratic fit of the displacement within a gauge length.

    Parameters
    ----------
    ref_points, cur_points : (N, 3) float64 arrays, mm, the same material points in both states.
    gauge_length_mm : float, mm: diameter of the fitting window (points within half of it are used).
        Take several grid steps; larger windows lower noise and blur gradients.
    axis : CylinderFit, ``(point, direction)`` or direction, optional: adds E_cc, E_aa, E_ca.
        With an axis point the normals are oriented away from the axis.
    valid : (N,) bool, optional points to use (invalid ones get NaN and are not used by neighbours).
    sigma_mm : float or (N,) combined position noise SD per point, √(σ_ref² + σ_cur²), mm, optional:
        gives ``sigma_E`` (formula in the module docstring; of the model actually fitted).
    min_neighbours : int ≥ 6, fits with fewer points are invalid.

    Returns
    -------
    SmoothedStrain
        Nodes whose window is one-sided get the linear fit (``fit_order == 1``) or NaN
        (``fit_order == 0``, ``valid`` False); never a noise-amplified quadratic.
    """
    ref = as_points(ref_points, 3, "ref_points")
    cur = as_points(cur_points, 3, "cur_points")
    if ref.shape != cur.shape:
        raise InputError(
            f"ref_points and cur_points must have the same shape; got {ref.shape} and {cur.shape}"
        )
    h = 0.5 * require_positive(gauge_length_mm, "gauge_length_mm")
    if int(min_neighbours) < 6:
        raise InputError(
            f"min_neighbours must be >= 6 (a quadratic has 6 coefficients); got {min_neighbours}"
        )
    n_pts = ref.shape[0]
    ok_pt = np.all(np.isfinite(ref), axis=1) & np.all(np.isfinite(cur), axis=1)
    if valid is not None:
        ok_pt &= np.asarray(valid, bool).reshape(-1)
    sig2 = None
    if sigma_mm is not None:
        sig2 = np.broadcast_to(np.asarray(sigma_mm, dtype=np.float64) ** 2, (n_pts,))
    use = np.flatnonzero(ok_pt)
    E = np.full((n_pts, 2, 2), np.nan)
    basis = np.full((n_pts, 2, 3), np.nan)
    normal = np.full((n_pts, 3), np.nan)
    count = np.zeros(n_pts, np.int64)
    sigma_E = np.full(n_pts, np.nan)
    good = np.zeros(n_pts, bool)
    order = np.zeros(n_pts, np.int8)
    if use.size:
        sub_ref, sub_disp = ref[use], cur[use] - ref[use]
        tree = cKDTree(sub_ref)
        kmax = int(tree.query_ball_point(sub_ref, r=h, return_length=True).max())
        for start in range(0, use.size, _CHUNK):
            sl = slice(start, min(start + _CHUNK, use.size))
            dist, nbr = tree.query(
                sub_ref[sl], k=max(kmax, 1), distance_upper_bound=h * (1 + 1e-12)
            )
            dist, nbr = dist.reshape(len(dist), -1), nbr.reshape(len(nbr), -1)
            nmask = np.isfinite(dist)
            nbr = np.where(nmask, nbr, 0)
            nodes = np.arange(sl.start, sl.stop)
            G1, G2, g1, g2, fo, slope_var = _fit_chunk(sub_ref, sub_disp, nodes, nbr, nmask, h)
            e, b, nrm, _, ok_e = green_lagrange_from_tangents(G1, G2, g1, g2)
            cnt = nmask.sum(axis=1)
            ok = (fo > 0) & ok_e & (cnt >= int(min_neighbours))
            fo[~ok] = 0
            order[use[sl]] = fo
            idx = use[sl]
            E[idx] = np.where(ok[:, None, None], e, np.nan)
            basis[idx], normal[idx], count[idx], good[idx] = b, nrm, cnt, ok
            if sig2 is not None:
                s2 = np.where(nmask, sig2[use][nbr], 0.0).sum(axis=1) / np.maximum(cnt, 1)
                sigma_E[idx] = np.where(ok, np.sqrt(s2 * slope_var), np.nan)
    point, _ = parse_axis(axis)
    if point is not None:
        outward = np.einsum("ij,ij->i", normal, ref - point) < 0
        normal[outward] *= -1.0
        basis[outward, 1] *= -1.0  # keep (e1, e2, n) right-handed
        E[outward, 0, 1] *= -1.0
        E[outward, 1, 0] *= -1.0
    e1, e2, d1, d2 = principal(E, np.nan_to_num(basis))
    comps = (None, None, None)
    if axis is not None:
        comps = cylindrical_components(E, np.nan_to_num(basis), np.nan_to_num(normal), ref, axis)
    return SmoothedStrain(
        E=E,
        E1=e1,
        E2=e2,
        dir1=d1,
        dir2=d2,
        basis=basis,
        normal=normal,
        n_neighbours=count,
        sigma_E=sigma_E,
        valid=good,
        gauge_length_mm=2.0 * h,
        E_cc=comps[0],
        E_aa=comps[1],
        E_ca=comps[2],
        fit_order=order,
    )
