"""Cylinder fitting and surface error metrics for quasi-cylindrical point clouds (METHODS §11).

The fit minimises the radial residuals ``r_i = ‖(X_i − p0) − ((X_i − p0)·a) a‖ − R`` over the axis
(4 DOF) and, unless it is imposed, the radius. The axis is parametrised about a guess ``a0`` as
``a = normalise(a0 + α b1 + β b2)`` and the axis point as ``p0 = c + u b1 + v b2`` in the plane
through the centroid ``c`` perpendicular to ``a0``: no gauge freedom, so ``least_squares`` is well
posed. Without a guess, each of the three principal axes of the cloud is tried and the best fit kept
(a long tube has its axis along the largest principal direction, a short ring along the smallest).

Frames: every point is in the world frame, mm. Cylindrical coordinates ``(r, ψ, z)`` are about an
axis ``(point, direction)`` with ``ψ = 0`` along a reference direction perpendicular to the axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import least_squares

from panodic._util import as_points, normalize, require_positive
from panodic.errors import ConvergenceError, DegenerateInputError, InputError

_LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")


@dataclass(frozen=True)
class CylinderFit:
    """Best-fit cylinder.

    Attributes
    ----------
    point : (3,) float64, mm
        Point on the axis closest to the centroid of the fitted points.
    axis : (3,) float64
        Unit axis direction (sign: positive component along the guess, else along the largest
        absolute world component).
    radius : float, mm
        Fitted (or imposed) radius.
    residuals_mm : (N,) float64
        Signed radial deviation ``r_i − R`` of every input point (outward positive).
    mean, sd : float, mm
        Mean and standard deviation (ddof=1) of the residuals.
    radius_fixed : bool
        True when the radius was imposed, not fitted.
    cost : float
        Final least-squares cost ½ Σ ρ(r_i²).
    """

    point: np.ndarray
    axis: np.ndarray
    radius: float
    residuals_mm: np.ndarray
    mean: float
    sd: float
    radius_fixed: bool = False
    cost: float = 0.0


@dataclass(frozen=True)
class RadiusProfile:
    """Radius along the axis in bins of axial position ``z`` (mm, measured from ``fit.point``)."""

    z_mm: np.ndarray
    radius_mm: np.ndarray
    sd_mm: np.ndarray
    count: np.ndarray


@dataclass(frozen=True)
class SurfaceComparison:
    """Signed distances (mm) of measured points to a ground-truth surface, with summary figures."""

    distance_mm: np.ndarray
    mean: float
    sd: float
    rms: float
    max_abs: float


def perpendicular_basis(axis) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(b1, b2)`` with ``(b1, b2, axis)`` right-handed and orthonormal."""
    a = normalize(np.asarray(axis, dtype=np.float64).reshape(3))
    if not np.any(a):
        raise InputError("axis direction must be a non-zero 3-vector")
    helper = np.eye(3)[np.argmin(np.abs(a))]
    b1 = normalize(np.cross(helper, a))
    b2 = np.cross(a, b1)
    return b1, b2


def cylindrical_coordinates(points, axis_point, axis_dir, reference_dir=None):
    """Cylindrical coordinates of world points about an axis.

    Parameters
    ----------
    points : (N, 3) float64 array, mm, world frame
    axis_point : (3,) point on the axis, mm
    axis_dir : (3,) axis direction (normalised here)
    reference_dir : (3,) optional direction of ψ = 0 (projected perpendicular to the axis);
        default: ``perpendicular_basis(axis_dir)[0]``.

    Returns
    -------
    r : (N,) radial distance, mm
    psi : (N,) angle in (−π, π], rad, right-handed about the axis
    z : (N,) axial coordinate from ``axis_point``, mm
    """
    pts = as_points(points, 3, "points")
    a = normalize(np.asarray(axis_dir, dtype=np.float64).reshape(3))
    b1, b2 = perpendicular_basis(a)
    if reference_dir is not None:
        ref = np.asarray(reference_dir, dtype=np.float64).reshape(3)
        ref = normalize(ref - (ref @ a) * a)
        if np.any(ref):
            b1, b2 = ref, np.cross(a, ref)
    d = pts - np.asarray(axis_point, dtype=np.float64).reshape(3)
    z = d @ a
    x, y = d @ b1, d @ b2
    return np.hypot(x, y), np.arctan2(y, x), z


def _radial_residuals(pts, point, axis, radius):
    d = pts - point
    along = d @ axis
    return np.linalg.norm(d - along[:, None] * axis, axis=1) - radius


def _fit_about(pts, a0, radius, loss, f_scale):
    b1, b2 = perpendicular_basis(a0)
    c = pts.mean(axis=0)

    def unpack(q):
        a = normalize(a0 + q[0] * b1 + q[1] * b2)
        p = c + q[2] * b1 + q[3] * b2
        return a, p, (q[4] if radius is None else radius)

    def fun(q):
        a, p, r = unpack(q)
        return _radial_residuals(pts, p, a, r)

    d = pts - c
    r0 = np.median(np.linalg.norm(d - np.outer(d @ a0, a0), axis=1))
    q0 = np.zeros(4 if radius is not None else 5)
    if radius is None:
        q0[4] = r0
    method = "lm" if loss == "linear" and pts.shape[0] >= q0.size else "trf"
    sol = least_squares(fun, q0, method=method, loss=loss, f_scale=f_scale, x_scale="jac")
    if not np.all(np.isfinite(sol.x)):
        raise ConvergenceError("cylinder fit diverged; pass axis_guess (the nominal rig axis)")
    a, p, r = unpack(sol.x)
    return a, p, float(r), float(sol.cost)


def fit_cylinder(
    points,
    radius=None,
    axis_guess=None,
    loss: str = "linear",
    f_scale_mm: float = 0.1,
    refine: int = 1,
) -> CylinderFit:
    """Least-squares cylinder through a point cloud (METHODS §11.1).

    Parameters
    ----------
    points : (N, 3) float64 array, mm, world frame; N ≥ 5 (≥ 4 with a fixed radius).
    radius : float, mm, optional
        Impose the radius (the paper's "best fitting cylinder of nominal diameter"); the mean of the
        residuals then measures the radius bias. ``None`` fits it.
    axis_guess : (3,) optional axis direction. Needed for short arc patches, where the principal
        axes of the cloud do not show the axis; default tries all three principal axes.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        ``scipy.optimize.least_squares`` loss; anything but "linear" is robust to outliers.
    f_scale_mm : float, mm
        Inlier scale of the robust loss.
    refine : int
        Re-linearisations about the last axis (keeps α, β small for far-off guesses).

    Raises
    ------
    DegenerateInputError for too few or collinear points; InputError for a bad option.
    """
    pts = as_points(points, 3, "points")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if loss not in _LOSSES:
        raise InputError(f"loss must be one of {_LOSSES}; got {loss!r}")
    if radius is not None:
        radius = require_positive(radius, "radius")
    need = 4 if radius is not None else 5
    if pts.shape[0] < need:
        raise DegenerateInputError(
            f"cylinder fit needs at least {need} finite points; got {pts.shape[0]}"
        )
    centred = pts - pts.mean(axis=0)
    evals, evecs = np.linalg.eigh(centred.T @ centred)
    if evals[1] <= 1e-12 * max(evals[2], 1e-300):
        raise DegenerateInputError("points are collinear; a cylinder needs a surface patch")
    guesses = (
        [np.asarray(axis_guess, float).reshape(3)] if axis_guess is not None else list(evecs.T)
    )
    best = None
    for a0 in guesses:
        a0 = normalize(a0)
        a, p, r, cost = _fit_about(pts, a0, radius, loss, f_scale_mm)
        for _ in range(refine):
            a, p, r, cost = _fit_about(pts, a, radius, loss, f_scale_mm)
        if best is None or cost < best[3]:
            best = (a, p, r, cost)
    a, p, r, cost = best
    ref = guesses[0] if axis_guess is not None else np.eye(3)[np.argmax(np.abs(a))]
    if a @ ref < 0:
        a = -a
    p = p + ((pts.mean(axis=0) - p) @ a) * a
    res = _radial_residuals(np.asarray(as_points(points, 3, "points")), p, a, r)
    ok = res[np.isfinite(res)]
    return CylinderFit(
        point=p,
        axis=a,
        radius=abs(r),
        residuals_mm=res,
        mean=float(ok.mean()),
        sd=float(ok.std(ddof=1)) if ok.size > 1 else 0.0,
        radius_fixed=radius is not None,
        cost=cost,
    )


def radial_deviation(points, fit: CylinderFit) -> np.ndarray:
    """Signed radial deviation (mm, outward positive) of points from a fitted cylinder, (N,)."""
    return _radial_residuals(as_points(points, 3, "points"), fit.point, fit.axis, fit.radius)


def radius_profile(
    points, fit: CylinderFit, bin_width_mm: float | None = None, n_bins: int = 20
) -> RadiusProfile:
    """Mean radius (distance to the fitted axis) in bins along the axis.

    Bins of ``bin_width_mm`` (or ``n_bins`` equal bins) span the axial extent of the points;
    empty bins give NaN. ``z_mm`` are bin centres measured from ``fit.point`` along ``fit.axis``.
    """
    r, _, z = cylindrical_coordinates(points, fit.point, fit.axis)
    ok = np.isfinite(r) & np.isfinite(z)
    r, z = r[ok], z[ok]
    if r.size == 0:
        raise DegenerateInputError("radius_profile needs at least one finite point")
    lo, hi = z.min(), z.max()
    if bin_width_mm is not None:
        width = require_positive(bin_width_mm, "bin_width_mm")
        n_bins = max(1, int(np.ceil((hi - lo) / width)))
        edges = lo + width * np.arange(n_bins + 1)
    else:
        edges = np.linspace(lo, hi if hi > lo else lo + 1.0, int(n_bins) + 1)
    idx = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, len(edges) - 2)
    count = np.bincount(idx, minlength=len(edges) - 1)
    s1 = np.bincount(idx, r, minlength=len(edges) - 1)
    s2 = np.bincount(idx, r * r, minlength=len(edges) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, s1 / np.maximum(count, 1), np.nan)
        var = (s2 - count * mean**2) / np.maximum(count - 1, 1)
        sd = np.where(count > 1, np.sqrt(np.maximum(var, 0.0)), np.nan)
    return RadiusProfile(z_mm=0.5 * (edges[:-1] + edges[1:]), radius_mm=mean, sd_mm=sd, count=count)


def _summary(dist) -> SurfaceComparison:
    ok = dist[np.isfinite(dist)]
    if ok.size == 0:
        raise DegenerateInputError("no finite distance to compare")
    return SurfaceComparison(
        distance_mm=dist,
        mean=float(ok.mean()),
        sd=float(ok.std(ddof=1)) if ok.size > 1 else 0.0,
        rms=float(np.sqrt(np.mean(ok**2))),
        max_abs=float(np.abs(ok).max()),
    )


def compare_to_radius_function(
    points, radius_fn: Callable, axis_point, axis_dir, reference_dir=None
) -> SurfaceComparison:
    """Compare points with a ground-truth surface given as ``r = radius_fn(psi, z)`` about an axis.

    The distance is the radial difference ``r_i − radius_fn(ψ_i, z_i)`` (mm, outward positive),
    which equals the normal distance to first order for a surface of small slope (|∂r/∂z| ≪ 1).
    ``radius_fn`` takes and returns (N,) arrays (rad, mm) -> mm.
    """
    r, psi, z = cylindrical_coordinates(points, axis_point, axis_dir, reference_dir)
    truth = np.broadcast_to(np.asarray(radius_fn(psi, z), dtype=np.float64), r.shape)
    return _summary(r - truth)


def compare_to_implicit(points, signed_distance_fn: Callable) -> SurfaceComparison:
    """Compare points with a ground-truth surface given by its signed distance function (mm)."""
    pts = as_points(points, 3, "points")
    dist = np.asarray(signed_distance_fn(pts), dtype=np.float64).reshape(-1)
    if dist.shape[0] != pts.shape[0]:
        raise InputError("signed_distance_fn must return one distance per point")
    return _summary(dist)
