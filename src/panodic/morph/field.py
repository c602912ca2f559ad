"""Stiff smooth displacement fields: tensor-product uniform cubic B-splines (NURBS, unit weights).

The field ``w(p) = (u, v)`` is fitted by weighted least squares to scattered disparities with a
small second-difference penalty and robust re-weighting. The number of control points per axis
is the stiffness parameter (few control points = stiff). One axis may be periodic, which gives the
polar variant for the panoramic annulus of the cone rig (coordinates ``(rho, psi)``, ``psi``
periodic).

Mask awareness: when a mask of the fit domain is given, only control points whose support touches
the mask are unknowns, and the smoothness penalty only links control points that are all active, so
the fit never bridges a hole in the region of interest; the field is undefined (NaN) off the mask
support.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from panodic._util import as_points
from panodic.errors import DegenerateInputError, InputError


def _cardinal_cubic(t: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline with support [-2, 2] (integer knots centred on 0)."""
    a = np.abs(t)
    inner = 2.0 / 3.0 - a**2 + 0.5 * a**3
    outer = (2.0 - a) ** 3 / 6.0
    return np.where(a < 1, inner, np.where(a < 2, outer, 0.0))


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
        c_t = np.ascontiguousarray(self.coef.reshape(-1, self.coef.shape[2]).T)  # (C, n)
        out = np.zeros((c_t.shape[0], len(p)))
        tmp = np.empty_like(out)
        row = iy * self.axis_x.n
        for a in range(4):  # the same products and order as the design's columns (y-major)
            for b in range(4):
                np.take(c_t, row[:, a] + ix[:, b], axis=1, out=tmp)
                tmp *= by[:, a] * bx[:, b]
                out += tmp
        return out.T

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


def _combine(cols_t: np.ndarray, vals_t: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """``Σ_k vals[k] · coef[cols[k]]`` (N, C) for cols, vals (16, N) and flat coef (n, C).

    Summed in k order (y-major, as the 4 x 4 loop it replaces: bit-identical values), gathering
    each component of the coefficients contiguously instead of (N, 2) rows.
    """
    c_t = np.ascontiguousarray(coef.T)
    out = np.zeros((coef.shape[1], cols_t.shape[1]))
    tmp = np.empty_like(out)
    for k in range(cols_t.shape[0]):
        np.take(c_t, cols_t[k], axis=1, out=tmp)
        tmp *= vals_t[k]
        out += tmp
    return out.T


def _design(axis_x: Axis, axis_y: Axis, points: np.ndarray):
    """Column indices (N, 16) and values (N, 16) of the tensor-product design matrix."""
    ix, bx = axis_x.basis(points[:, 0])
    iy, by = axis_y.basis(points[:, 1])
    cols = (iy[:, :, None] * axis_x.n + ix[:, None, :]).reshape(len(points), 16)
    vals = (by[:, :, None] * bx[:, None, :]).reshape(len(points), 16)
    return cols, vals


_RUN = 1000


class _Design:
    """The tensor-product design of fixed points, grouped by knot cell.

    Every point lies in one knot cell, whose 4 x 4 control points are its 16 non-zero columns,
    so the normal matrix is the sum of one 16 x 16 Gram block per cell (``V_cᵀ W_c V_c``, one
    small product per cell instead of a sparse ``Dᵀ W D``), scattered into the (few hundred)
    coefficients. Built once per point set: the robust rounds re-weight it only. Empty point
    sets give zero normal equations.
    """

    def __init__(self, axis_x: Axis, axis_y: Axis, points: np.ndarray):
        self.shape = (axis_y.n, axis_x.n)
        self.cols, self.vals = _design(axis_x, axis_y, points)
        cell = self.cols[:, 0]  # first control point of the cell: identifies its 16 columns
        self.order = np.argsort(cell, kind="stable")
        sorted_cell = cell[self.order]
        first = np.flatnonzero(np.r_[True, sorted_cell[1:] != sorted_cell[:-1]])
        # cells split into runs of <= _RUN points: each 16 x run x 16 product then stays below
        # OpenBLAS's threading threshold (m n k <= 2.6e5), no thread spin on a busy machine
        self.starts = np.concatenate(
            [np.arange(a, b, _RUN) for a, b in zip(first, np.r_[first[1:], len(cell)], strict=True)]
        ).astype(np.int64)
        self.stops = np.r_[self.starts[1:], len(cell)]
        self.block_cols = self.cols[self.order[self.starts]]  # (cells, 16)
        n = axis_x.n * axis_y.n
        bc = self.block_cols
        self.block_index = (bc[:, :, None] * n + bc[:, None, :]).ravel()
        self.sorted_vals = self.vals[self.order]
        self.cols_t = np.ascontiguousarray(self.cols.T)
        self.vals_t = np.ascontiguousarray(self.vals.T)

    @property
    def n_coef(self) -> int:
        return self.shape[0] * self.shape[1]

    def normal_equations(self, w: np.ndarray, values: np.ndarray):
        """Dense ``Dᵀ W D`` (n, n) and ``Dᵀ W y`` (n, C) for weights (N,) and values (N, C)."""
        n = self.n_coef
        V = self.sorted_vals
        WV = V * w[self.order, None]
        Y = values[self.order]
        blocks = np.empty((len(self.starts), 16, 16))
        rhs_blocks = np.empty((len(self.starts), 16, Y.shape[1]))
        for k, (a, b) in enumerate(zip(self.starts, self.stops, strict=True)):
            np.matmul(V[a:b].T, WV[a:b], out=blocks[k])
            np.matmul(WV[a:b].T, Y[a:b], out=rhs_blocks[k])
        normal = np.bincount(self.block_index, weights=blocks.ravel(), minlength=n * n)
        rhs = np.column_stack(
            [
                np.bincount(self.block_cols.ravel(), weights=r.ravel(), minlength=n)
                for r in np.moveaxis(rhs_blocks, 2, 0)
            ]
        )
        return normal.reshape(n, n), rhs

    def evaluate(self, coef: np.ndarray) -> np.ndarray:
        """Field values (N, C) at the design's points for flat coefficients (n, C); the same
        values as :meth:`SplineField.__call__`."""
        return _combine(self.cols_t, self.vals_t, coef)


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


def _solve_spd(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the (symmetric, banded up to the periodic wrap) normal equations.

    A sparse LU (SuperLU, symmetric mode, minimum-degree ordering of AᵀA + A) of the ~50 non-zeros
    per row: a few ms for 240 unknowns on any load. The dense ``numpy.linalg.solve`` it replaces
    took 0.15-0.3 s on a busy 2-core machine (OpenBLAS's threaded LU spinning against the other
    work), results equal to ~1e-13 relative. Raises ``LinAlgError`` when singular.
    """
    a = sparse.csc_matrix(matrix)
    try:
        lu = splinalg.splu(
            a,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise np.linalg.LinAlgError(str(exc)) from None
    sol = lu.solve(np.ascontiguousarray(rhs))
    if not np.all(np.isfinite(sol)):
        raise np.linalg.LinAlgError("singular normal matrix")
    return sol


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
    design = _Design(axis_x, axis_y, p)
    return _fit(design, vals, w, axis_x, axis_y, smoothing, active)


def _fit(design: _Design, vals, w, axis_x: Axis, axis_y: Axis, smoothing, active) -> SplineField:
    nx, ny = axis_x.n, axis_y.n
    act = np.ones((ny, nx), bool) if active is None else np.asarray(active, bool)
    normal, rhs = design.normal_equations(w, vals)
    ncoef = nx * ny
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
        sol = _solve_spd(sub, rhs[idx])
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
    design = _Design(axis_x, axis_y, p)  # once: the rounds only change the weights
    min_points = 4
    for _ in range(max_rounds):
        if inlier.sum() < min_points:
            raise DegenerateInputError(
                f"only {int(inlier.sum())} consistent matches remain for the smooth field fit; the "
                "images may not overlap or have too little texture"
            )
        field = _fit(design, vals, w0 * inlier, axis_x, axis_y, smoothing, active)
        resid = np.linalg.norm(
            design.evaluate(field.coef.reshape(-1, vals.shape[1])) - vals, axis=1
        )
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
