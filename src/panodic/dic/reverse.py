"""Forward–backward (reverse) consistency check of subset DIC results.

Each forward solution maps the reference centre x to x' = x + (u, v). The check solves the other
way, current → reference, with the subset centred at the non-integer x' (the current image's spline
gives its values and gradients there), starting from the inverse of the forward warp, and accepts
the point when the backward solution returns to within ``reverse_check_px`` of x. This is the
"reverse correlation" of Genovese et al. (2021); it rejects occluded and decorrelated subsets that
a ZNCC threshold alone can miss.
"""

from __future__ import annotations

import numpy as np

from panodic.dic import icgn
from panodic.dic.interpolation import SplineImage
from panodic.dic.settings import DICSettings
from panodic.dic.status import Status


def inverse_start(params: np.ndarray) -> np.ndarray:
    """Start parameters of the backward solve: the inverse of each forward warp.

    The affine part is inverted exactly; second-order terms, when present, are mapped through
    the inverse Jacobian (their first-order inverse), which is enough for a start value.

    Parameters
    ----------
    params : (N, 6) or (N, 12) float array

    Returns
    -------
    (N, 6) or (N, 12) float array
    """
    p = np.asarray(params, dtype=np.float64)
    m = p.shape[1] // 2
    F = np.empty((len(p), 2, 2))
    F[:, 0, 0] = 1 + p[:, 1]
    F[:, 0, 1] = p[:, 2]
    F[:, 1, 0] = p[:, m + 1]
    F[:, 1, 1] = 1 + p[:, m + 2]
    det = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
    det = np.where(np.abs(det) > 1e-12, det, np.nan)
    Fi = np.empty_like(F)
    Fi[:, 0, 0] = F[:, 1, 1] / det
    Fi[:, 0, 1] = -F[:, 0, 1] / det
    Fi[:, 1, 0] = -F[:, 1, 0] / det
    Fi[:, 1, 1] = F[:, 0, 0] / det
    t = -np.einsum("nij,nj->ni", Fi, np.column_stack([p[:, 0], p[:, m]]))
    out = np.zeros_like(p)
    out[:, 0], out[:, m] = t[:, 0], t[:, 1]
    out[:, 1], out[:, 2] = Fi[:, 0, 0] - 1, Fi[:, 0, 1]
    out[:, m + 1], out[:, m + 2] = Fi[:, 1, 0], Fi[:, 1, 1] - 1
    if m == 6:
        # second derivatives of the inverse map, to first order: -Fi · (second derivatives of W)
        for k in range(3):
            d2 = np.column_stack([p[:, 3 + k], p[:, 9 + k]])
            inv = -np.einsum("nij,nj->ni", Fi, d2)
            out[:, 3 + k], out[:, 9 + k] = inv[:, 0], inv[:, 1]
    return out


def reverse_check(
    reference: SplineImage,
    current: SplineImage,
    xy: np.ndarray,
    params: np.ndarray,
    settings: DICSettings,
    todo: np.ndarray,
    tex_min: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Backward solve at the displaced centres of ``todo`` points.

    Parameters
    ----------
    reference, current : SplineImage (both with gradients)
    xy : (N, 2) reference centres, px ; params : (N, npar) forward solutions
    settings : DICSettings (``reverse_check_px`` must be set)
    todo : (N,) bool, the points to check (forward-converged ones)

    Returns
    -------
    ok : (N,) bool
        True for checked points that came back within ``reverse_check_px``; False for checked
        points that did not (including backward solves that failed); False where not checked.
    out_of_bounds : (N,) bool
        The backward subset, centred at the displaced point, leaves the current image: the
        check cannot be made (callers report OUT_OF_BOUNDS, not a failed check).
    error_px : (N,) float64
        Distance between the start point and the backward solution (NaN where not checked).
    """
    n = len(xy)
    todo = np.asarray(todo, dtype=bool)
    ok = np.zeros(n, dtype=bool)
    oob = np.zeros(n, dtype=bool)
    err = np.full(n, np.nan)
    idx = np.flatnonzero(todo)
    if idx.size == 0:
        return ok, oob, err
    p = params[idx]
    m = p.shape[1] // 2
    x1 = xy[idx] + np.column_stack([p[:, 0], p[:, m]])
    back = icgn.solve(current, reference, x1, inverse_start(p), settings, tex_min=tex_min)
    x2 = x1 + np.column_stack([back.params[:, 0], back.params[:, m]])
    e = np.linalg.norm(x2 - xy[idx], axis=1)
    err[idx] = e
    ok[idx] = (back.status == Status.CONVERGED) & (e <= float(settings.reverse_check_px))
    oob[idx] = back.status == Status.OUT_OF_BOUNDS
    return ok, oob, err
