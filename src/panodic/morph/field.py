"""Stiff smooth displacement fields: tensor-product uniform cubic B-splines (NURBS, unit weights).

The field ``w(p) = (u, v)`` is fitted by weighted least squares to scattered disparities with a
small second-difference penalty and robust re-weighting. The number of control points per axis is
the stiffness parameter (few control points = stiff). One axis may be periodic, which gives the polar
variant for the panoramic annulus of the cone rig (coordinates ``(rho, psi)``, ``psi`` periodic).

Mask awareness: when a mask of the fit domain is given, only control points whose support touches
the mask are unknowns, and the smoothness penalty only links control points that are all active, so
the fit never bridges a hole in the region of interest; the field is undefined (NaN) off the mask
support.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from panodic._util import as_points
from panodic.errors import DegenerateInputError, InputError


def _cardinal_cubic(t: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline with support [-2, 2] (integer knots centred on 0)."""
    a = np.abs(t)
    out = np.zeros_like(a)
    inner = a < 1
    outer = (a >= 1) & (a < 2)
    out[inner] = 2.0 / 3.0 - a[inner] ** 2 + 0.5 * a[inner] ** 3
    out[outer] = (2.0 - a[outer]) ** 3 / 6.0
    return out


@dataclass(frozen=True)
class Axis:
    """One axis of the tensor basis: ``n`` uniform cubic B-splines over ``[lo, hi]``.

    Non-periodic: centres at ``lo + (j - 1) h``, ``h = (hi - lo) / (n - 3)``, so the functions form
    a partition of unity on the whole interval. Periodic: centres ``lo + j h``,
    ``h = (hi - lo) / n``, indices taken modulo ``n``.
    """

    lo: float
    hi: float
    n: int
    periodic: bool = False

    def __post_init__(self):
        if self.n < (3 if self.periodic else 4):
            raise InputError(f"a cubic spline axis needs at least 4 control points; got {self.n}")
        if not self.hi > self.lo:
            raise InputError(f"spline axis range must be increasing; got [{self.lo}, {self.hi}]")

    @property
    def spacing(self) -> float:
        return (self.hi - self.lo) / (self.n if self.periodic else self.n - 3)

    def basis(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices (N, 4) and values (N, 4) of the non-zero basis functions at ``x``."""
        h = self.spacing
        if self.periodic:
            t = (np.asarray(x, float) - self.lo) / h
        else:
            t = (np.clip(np.asarray(x, float), self.lo, self.hi) - self.lo) / h + 1.0
        # non-finite inputs: any valid index (their values stay NaN through ``t``)
        first = np.floor(np.where(np.isfinite(t), t, 0.0)).astype(np.int64) - 1
        if not self.periodic:
            first = np.clip(first, 0, self.n - 4)
        idx = first[:, None] + np.arange(4)[None, :]
        val = _cardinal_cubic(t[:, None] - idx)
        if self.periodic:
            idx = np.mod(idx, self.n)
        return idx, val


@dataclass(frozen=True)
class SplineField:
    """A fitted smooth 2-D vector field; call it with (N, 2) points to get (N, 2) values.

    ``coef`` has shape (ny, nx, 2) (NaN for inactive control points).
    """

    axis_x: Axis
    axis_y: Axis
    coef: np.ndarray

    def __call__(self, points) -> np.ndarray:
        p = as_points(points, 2, "points")
        ix, bx = self.axis_x.basis(p[:, 0])
        iy, by = self.axis_y.basis(p[:, 1])
        out = np.zeros((len(p), self.coef.shape[2]))
        for a in range(4):
            for b in range(4):
                out += (by[:, a] * bx[:, b])[:, None] * self.coef[iy[:, a], ix[:, b]]
        return out

    def on_grid(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Field on the grid ``xs × ys`` as (len(ys), len(xs), 2), by separable products."""
        bx = _dense_basis(self.axis_x, xs)
        by = _dense_basis(self.axis_y, ys)
        c = np.nan_to_num(self.coef, nan=0.0)
        out = np.einsum("yj,jic,xi->yxc", by, c, bx, optimize=True)
        inactive = np.isnan(self.coef[..., 0])
        if inactive.any():
            touched = (by @ inactive.astype(float) @ bx.T) > 0
            out[touched] = np.nan
        return out


def _dense_basis(axis: Axis, x: np.ndarray) -> np.ndarray:
    idx, val = axis.basis(np.asarray(x, float))
    dense = np.zeros((len(x), axis.n))
    np.add.at(dense, (np.repeat(np.arange(len(x)), 4), idx.ravel()), val.ravel())
    return dense


def _design(axis_x: Axis, axis_y: Axis, points: np.ndarray):
    """Column indices (N, 16) and values (N, 16) of the tensor-product design matrix."""
    ix, bx = axis_x.basis(points[:, 0])
    iy, by = axis_y.basis(points[:, 1])
    cols = (iy[:, :, None] * axis_x.n + ix[:, None, :]).reshape(len(points), 16)
    vals = (by[:, :, None] * bx[:, None, :]).reshape(len(points), 16)
    return cols, vals


def _second_difference_rows(nx: int, ny: int, px: bool, py: bool):
    """Triples (i0, i1, i2) of flat control indices forming second differences along x and y."""
    rows = []
    grid = np.arange(nx * ny).reshape(ny, nx)
    for axis, n, periodic in ((1, nx, px), (0, ny, py)):
        g = np.moveaxis(grid, axis, 0)
        last = n if periodic else n - 2
        for k in range(last):
            rows.append(
                np.stack([g[k % n], g[(k + 1) % n], g[(k + 2) % n]], axis=-1).reshape(-1, 3)
            )
    return np.concatenate(rows) if rows else np.zeros((0, 3), int)


def fit_field(
    points,
    values,
    axis_x: Axis,
    axis_y: Axis,
    *,
    weights=None,
    smoothing: float = 1e-4,
    active=None,
) -> SplineField:
    """Weighted least-squares fit of a vector field with a second-difference penalty.

    Parameters
    ----------
    points : (N, 2) float array
        Where the values were measured (same units as the axes).
    values : (N, C) float array
        The field components at the points (px for disparities).
    weights : (N,) float array, optional
        Non-negative weights (0 excludes a point).
    smoothing : float
        Penalty weight relative to the mean data weight per control point; small values keep the
        fit close to least squares while making it well posed where data are sparse.
    active : (ny, nx) bool array, optional
        Control points that are unknowns; the others are NaN in the result.
    """
    p = as_points(points, 2, "points")
    vals = np.asarray(values, float).reshape(len(p), -1)
    w = np.ones(len(p)) if weights is None else np.asarray(weights, float).reshape(len(p))
    nx, ny = axis_x.n, axis_y.n
    act = np.ones((ny, nx), bool) if active is None else np.asarray(active, bool)
    cols, bvals = _design(axis_x, axis_y, p)
    ncoef = nx * ny
    rows = np.repeat(np.arange(len(p)), 16)
    design = sparse.csr_matrix((bvals.ravel(), (rows, cols.ravel())), shape=(len(p), ncoef))
    weighted = sparse.diags(w) @ design
    normal = (design.T @ weighted).toarray()
    rhs = weighted.T @ vals
    flat_act = act.ravel()
    triples = _second_difference_rows(nx, ny, axis_x.periodic, axis_y.periodic)
    triples = triples[flat_act[triples].all(axis=1)]
    data_scale = max(np.trace(normal) / max(flat_act.sum(), 1), 1e-12)
    lam = smoothing * data_scale
    coeffs = np.array([1.0, -2.0, 1.0])
    for a in range(3):
        for b in range(3):
            np.add.at(normal, (triples[:, a], triples[:, b]), lam * coeffs[a] * coeffs[b])
    idx = np.flatnonzero(flat_act)
    sub = normal[np.ix_(idx, idx)]
    # A ridge on control points that no datum touches keeps them determined (they then follow the
    # penalty, or stay at 0 without it); control points with data are left untouched.
    empty = np.diag(sub) < 1e-9 * data_scale
    sub[empty, empty] += data_scale * 1e-6
    try:
        sol = np.linalg.solve(sub, rhs[idx])
    except np.linalg.LinAlgError:
        raise DegenerateInputError(
            "the smooth field cannot be fitted: too few matches for the number of control points; "
            "lower the number of control points or supply more matches"
        ) from None
    coef = np.full((ncoef, vals.shape[1]), np.nan)
    coef[idx] = sol
    return SplineField(axis_x, axis_y, coef.reshape(ny, nx, vals.shape[1]))


def robust_fit_field(
    points,
    values,
    axis_x: Axis,
    axis_y: Axis,
    *,
    weights=None,
    smoothing: float = 1e-4,
    active=None,
    reject_mad: float = 3.0,
    floor_px: float = 0.05,
    max_rounds: int = 10,
) -> tuple[SplineField, np.ndarray]:
    """Fit, reject residuals above ``reject_mad`` robust SDs (never below ``floor_px``), refit.

    Returns the field and the inlier mask (N,). Stops when the inlier set no longer changes.
    """
    p = as_points(points, 2, "points")
    vals = np.asarray(values, float).reshape(len(p), -1)
    w0 = np.ones(len(p)) if weights is None else np.asarray(weights, float).reshape(len(p))
    inlier = w0 > 0
    min_points = 4
    for _ in range(max_rounds):
        if inlier.sum() < min_points:
            raise DegenerateInputError(
                f"only {int(inlier.sum())} consistent matches remain for the smooth field fit; the "
                "images may not overlap or have too little texture"
            )
        field = fit_field(
            p, vals, axis_x, axis_y, weights=w0 * inlier, smoothing=smoothing, active=active
        )
        resid = np.linalg.norm(field(p) - vals, axis=1)
        good = np.isfinite(resid)
        med = np.median(resid[inlier & good])
        mad = np.median(np.abs(resid[inlier & good] - med)) * 1.4826
        limit = max(med + reject_mad * mad, floor_px)
        new = (w0 > 0) & good & (resid <= limit)
        if np.array_equal(new, inlier):
            break
        inlier = new
    return field, inlier


def active_from_mask(axis_x: Axis, axis_y: Axis, mask_points) -> np.ndarray:
    """Control points whose support contains at least one of ``mask_points`` (M, 2)."""
    p = as_points(mask_points, 2, "mask_points")
    cols, vals = _design(axis_x, axis_y, p)
    act = np.zeros(axis_x.n * axis_y.n, bool)
    act[cols[vals > 0]] = True
    return act.reshape(axis_y.n, axis_x.n)
