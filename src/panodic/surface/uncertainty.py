"""Strain uncertainty propagated from position noise (linearised, analytic; no Monte Carlo).

Position noise per point
------------------------
The lateral error of the rays can be measured after the fact from the triangulation residuals
(:func:`ray_residual_sigma`); ``panodic run`` reports ``position_sd_mm = σ_lat / √λ_min`` per point.

A point triangulated from k rays by least squares, each ray with lateral (perpendicular) error of SD
``σ_lat`` at the point, has covariance ``σ_lat² A⁻¹`` with ``A = Σ (I − d dᵀ)`` the normal matrix;
its largest SD is ``σ_X = σ_lat / √λ_min(A)`` (``λ_min`` = ``Triangulation.conditioning``). The
lateral
error of a ray is the DIC matching noise times the pixel footprint: ``σ_lat = σ_px · range / f_px``
(:func:`position_sigma`). This is a conservative isotropic σ_X (the worst direction).

Triangle strain
---------------
To first order ``E ≈ sym(H)`` with ``H = Σ_k δ_k ⊗ β_k``: ``δ_k`` the in-plane noise of vertex k
(variance ``σ_k² = σ_ref,k² + σ_cur,k²`` per component, independent) and ``β_k`` the gradients of
the
linear shape functions (``[β₂ β₃]ᵀ = G⁻¹``, ``β₁ = −β₂ − β₃``). Then, in the triangle's local frame,

    Var E11 = Σ σ_k² β_k1²,   Var E22 = Σ σ_k² β_k2²,   Var E12 = ¼ Σ σ_k² (β_k1² + β_k2²),
    Cov(E11, E22) = 0,        Cov(E11, E12) = ½ Σ σ_k² β_k1 β_k2 = Cov(E22, E12),

and the SD of a normal component averaged over in-plane directions is
``σ_E = √(½ Σ σ_k² ‖β_k‖²)``; for an equilateral triangle of edge ℓ and equal σ this is σ·√2/ℓ. The
SD of the trace is ``√(Σ σ_k² ‖β_k‖²) = √2 σ_E``. Slivers have large ‖β_k‖ (≈ 1/height): that is why
they spike. Principal strains add a positive (E1) / negative (E2) bias of the order of σ_E
(the mean of the largest eigenvalue of a noisy symmetric tensor), which this linear model does not
give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.surface._tensors import frame_from_tangents
from panodic.surface.strain import nodal_average


@dataclass(frozen=True)
class TriangleStrainSigma:
    """Predicted strain noise per triangle: SDs (T,), covariance of (E11, E22, E12) (T, 3, 3)."""

    sigma_E: np.ndarray
    sigma_trace: np.ndarray
    covariance: np.ndarray


def position_sigma(sigma_px, range_mm, focal_px, conditioning=None) -> np.ndarray:
    """Point position SD (mm) from DIC noise (px), viewing distance (mm), focal length (px),
    conditioning.

    ``σ_X = σ_px · range_mm / focal_px / √conditioning`` (conditioning defaults to 1; points with
    conditioning ≤ 0 get inf).
    """
    lat = np.asarray(sigma_px, float) * np.asarray(range_mm, float) / np.asarray(focal_px, float)
    if conditioning is None:
        return lat
    cond = np.asarray(conditioning, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cond > 0, lat / np.sqrt(np.where(cond > 0, cond, 1.0)), np.inf)


def ray_residual_sigma(max_ray_distance_mm, n_rays, valid=None) -> float:
    """Lateral SD of the rays at their points (mm), pooled from the triangulation residuals.

    A least-squares point of k rays whose lateral errors are independent and isotropic (SD σ per
    perpendicular component) leaves ``Σ d_i² ~ σ² χ²(2k − 3)`` (3 of the 2k components are
    absorbed by the point). The triangulation keeps the largest distance ``d_max``;
    ``k d_max²`` equals ``Σ d_i²`` for two rays (their distances are equal) and bounds it above
    for more, so the estimate is exact for two rays and conservative otherwise (1.3-1.4x for
    four rays of equal weight). Points whose ratio exceeds 25× the median (gross mismatches;
    a χ²(1) passes that 0.07 % of the time) are left out; the rest are pooled:
    ``σ² = Σ k d_max² / Σ (2k − 3)``. The residuals see the matching noise and any calibration
    inconsistency between the views, so σ covers both; it assumes the error is the same across
    and along the epipolar direction, which a real calibration's y-parallax breaks (for two rays
    the gap sees only the across component): on the real MultiDIC pair the resulting position SD
    is 1.7x the true 3-D error of the calibration dots, on the twins 0.8-1.6x the shape error.

    Parameters
    ----------
    max_ray_distance_mm, n_rays : (N,) arrays (:class:`panodic.recon.Triangulation`)
    valid : (N,) bool, optional

    Returns
    -------
    float, mm; NaN when no point has two rays.
    """
    d = np.asarray(max_ray_distance_mm, float).reshape(-1)
    k = np.asarray(n_rays, float).reshape(-1)
    if d.shape != k.shape:
        raise InputError(f"max_ray_distance_mm has {d.size} values, n_rays {k.size}")
    ok = np.isfinite(d) & (k >= 2)
    if valid is not None:
        ok &= np.asarray(valid, bool).reshape(-1)
    if not ok.any():
        return float("nan")
    ss, dof = k[ok] * d[ok] ** 2, 2.0 * k[ok] - 3.0
    ratio = ss / dof
    keep = ratio <= 25.0 * np.median(ratio)
    return float(np.sqrt(ss[keep].sum() / dof[keep].sum()))


def triangulation_position_sd(
    max_ray_distance_mm, n_rays, conditioning, valid=None
) -> tuple[np.ndarray, float]:
    """Position SD of triangulated points in their worst direction, from the data themselves.

    ``σ_X = σ_lat / √conditioning`` with the pooled ``σ_lat`` of :func:`ray_residual_sigma`.

    Returns
    -------
    sd : (N,) float64 array, mm; NaN where not valid, inf where conditioning <= 0
    sigma_lat : float, mm
    """
    ok = np.ones(np.size(n_rays), bool) if valid is None else np.asarray(valid, bool).reshape(-1)
    sigma_lat = ray_residual_sigma(max_ray_distance_mm, n_rays, ok)
    # σ_lat is already a length at the point (range / focal length = 1)
    sd = position_sigma(sigma_lat, 1.0, 1.0, np.asarray(conditioning, float).reshape(-1))
    return np.where(ok, sd, np.nan), sigma_lat


def shape_gradients(ref_points, triangles) -> np.ndarray:
    """Gradients β_k of the linear shape functions in the local frame, (T, 3, 2), 1/mm."""
    ref = as_points(ref_points, 3, "ref_points")
    P = ref[np.asarray(triangles, dtype=np.int64).reshape(-1, 3)]
    _, _, G = frame_from_tangents(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        Ginv = np.linalg.inv(np.where(np.abs(np.linalg.det(G))[:, None, None] > 0, G, np.nan))
    b23 = Ginv  # row 0 = β₂, row 1 = β₃ (H = D G⁻¹ with D = [δ₂ − δ₁, δ₃ − δ₁])
    b1 = -(b23[:, 0] + b23[:, 1])
    return np.stack([b1, b23[:, 0], b23[:, 1]], axis=1)


def triangle_strain_sigma(
    ref_points, triangles, sigma_ref_mm, sigma_cur_mm=None
) -> TriangleStrainSigma:
    """Linearised strain SD per triangle from per-point position SDs (formulas in the module
    docstring).

    Parameters
    ----------
    ref_points : (N, 3) mm; triangles : (T, 3) int
    sigma_ref_mm, sigma_cur_mm : float or (N,) position SD in the reference / current state, mm
        (``sigma_cur_mm`` defaults to ``sigma_ref_mm``: both states are measured the same way).
    """
    ref = as_points(ref_points, 3, "ref_points")
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n = ref.shape[0]
    s_ref = np.broadcast_to(np.asarray(sigma_ref_mm, float), (n,))
    s_cur = (
        s_ref if sigma_cur_mm is None else np.broadcast_to(np.asarray(sigma_cur_mm, float), (n,))
    )
    if np.any(s_ref < 0) or np.any(s_cur < 0):
        raise InputError("position SDs must be >= 0 mm")
    var = (s_ref**2 + s_cur**2)[tri]  # (T, 3)
    beta = shape_gradients(ref, tri)
    b1, b2 = beta[..., 0], beta[..., 1]
    v11 = np.sum(var * b1**2, axis=1)
    v22 = np.sum(var * b2**2, axis=1)
    v12 = 0.25 * np.sum(var * (b1**2 + b2**2), axis=1)
    c_112 = 0.5 * np.sum(var * b1 * b2, axis=1)
    cov = np.zeros((tri.shape[0], 3, 3))
    cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2] = v11, v22, v12
    cov[:, 0, 2] = cov[:, 2, 0] = cov[:, 1, 2] = cov[:, 2, 1] = c_112
    total = np.sum(var * (b1**2 + b2**2), axis=1)
    return TriangleStrainSigma(
        sigma_E=np.sqrt(0.5 * total), sigma_trace=np.sqrt(total), covariance=cov
    )


def nodal_sigma(sigma_per_triangle, triangles, areas, n_points: int) -> np.ndarray:
    """Nodal SD ``√(area-weighted mean of σ_T²)`` (N,): an upper bound (no averaging gain)."""
    return np.sqrt(
        nodal_average(np.asarray(sigma_per_triangle, float) ** 2, triangles, areas, n_points)
    )
