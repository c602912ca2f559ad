"""Direct (intensity-based) refinement of a similarity between two images.

After the SIFT estimate, Gauss–Newton on the grey levels of the textured pixels of image A:

    r(x) = B(c + [[a, -b], [b, a]] (x - c) + t) - (g A(x) + o)

over the similarity (a, b, t) and a photometric gain g and offset o, with B and its gradient
evaluated by cubic B-spline interpolation. It uses every textured pixel instead of a few hundred
keypoints, so it stays accurate where SIFT finds few distinctive features (the azimuthally
stretched speckle of a cone-mirror image). Pixels (x, y) = (column, row).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

#: Most pixels used per iteration (a regular subsample of the textured ones).
MAX_PIXELS = 200_000


def _textured_pixels(a: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """(N, 2) float (x, y) of pixels with a clear gradient in A (2 px border dropped)."""
    g = np.hypot(ndimage.sobel(a, 1), ndimage.sobel(a, 0))
    keep = g > 0.05 * np.percentile(g, 99.5)
    keep[:2, :] = keep[-2:, :] = keep[:, :2] = keep[:, -2:] = False
    if mask is not None:
        keep &= mask
    ys, xs = np.nonzero(keep)
    step = max(1, int(np.ceil(len(xs) / MAX_PIXELS)))
    return np.column_stack([xs[::step], ys[::step]]).astype(np.float64)


def refine_similarity(
    a, b, matrix, pivot_xy, *, mask=None, iterations: int = 30, tol_px: float = 1e-5
):
    """Refine ``matrix`` (2x3, B from A) by Gauss–Newton on the grey levels.

    Parameters
    ----------
    a, b : (H, W) float arrays
        Images A and B (grey, any scale).
    matrix : (2, 3) array
        Starting similarity, e.g. from SIFT.
    pivot_xy : (2,) float
        Pivot ``c`` of the parametrisation (improves conditioning).
    mask : (H, W) bool array, optional
        Pixels of A to use.

    Returns
    -------
    matrix : (2, 3) float array
        The refined similarity, or the start when the refinement did not lower the residual.
    rms : float
        RMS grey-level residual at the returned matrix (after gain/offset).
    converged : bool
    """
    c = np.asarray(pivot_xy, dtype=np.float64)
    pts = _textured_pixels(a, mask)
    if len(pts) < 50:
        return np.asarray(matrix, dtype=np.float64), float("nan"), False
    d = pts - c
    fa = ndimage.map_coordinates(a, [pts[:, 1], pts[:, 0]], order=0)
    coef = ndimage.spline_filter(b, order=3, mode="mirror")
    h, w = b.shape
    m0 = np.asarray(matrix, dtype=np.float64)
    # parameters about the pivot: x_b = c + [[p0, -p1], [p1, p0]] (x - c) + (p2, p3)
    t0 = m0[:, :2] @ c + m0[:, 2] - c
    p = np.array([m0[0, 0], m0[1, 0], t0[0], t0[1]])

    def residual(p, with_jac=False):
        xb = c[0] + p[0] * d[:, 0] - p[1] * d[:, 1] + p[2]
        yb = c[1] + p[1] * d[:, 0] + p[0] * d[:, 1] + p[3]
        inside = (xb >= 1) & (xb <= w - 2) & (yb >= 1) & (yb <= h - 2)
        xb, yb = xb[inside], yb[inside]
        fb = ndimage.map_coordinates(coef, [yb, xb], order=3, prefilter=False, mode="mirror")
        fa_in = fa[inside]
        # photometric gain and offset by linear least squares (eliminated, not iterated)
        amat = np.column_stack([fa_in, np.ones_like(fa_in)])
        go = np.linalg.lstsq(amat, fb, rcond=None)[0]
        r = fb - amat @ go
        if not with_jac:
            return r, None, inside
        e = 1e-3  # gradient of the interpolant by central differences of the spline
        bx = (
            ndimage.map_coordinates(coef, [yb, xb + e], order=3, prefilter=False, mode="mirror")
            - ndimage.map_coordinates(coef, [yb, xb - e], order=3, prefilter=False, mode="mirror")
        ) / (2 * e)
        by = (
            ndimage.map_coordinates(coef, [yb + e, xb], order=3, prefilter=False, mode="mirror")
            - ndimage.map_coordinates(coef, [yb - e, xb], order=3, prefilter=False, mode="mirror")
        ) / (2 * e)
        dx, dy = d[inside, 0], d[inside, 1]
        jac = np.column_stack(
            [bx * dx + by * dy, -bx * dy + by * dx, bx, by, -fa_in, -np.ones_like(fa_in)]
        )
        return r, jac, inside

    r0, _, _ = residual(p)
    rms0 = float(np.sqrt(np.mean(r0 * r0)))
    converged = False
    for _ in range(iterations):
        r, jac, _ = residual(p, with_jac=True)
        # the gain/offset columns keep the step orthogonal to photometric changes
        step = np.linalg.lstsq(jac, -r, rcond=None)[0][:4]
        p = p + step
        radius = np.max(np.hypot(d[:, 0], d[:, 1]))
        if abs(step[2]) + abs(step[3]) + radius * (abs(step[0]) + abs(step[1])) < tol_px:
            converged = True
            break
    r1, _, _ = residual(p)
    rms1 = float(np.sqrt(np.mean(r1 * r1)))
    if not np.isfinite(rms1) or rms1 > rms0:
        return m0, rms0, False
    a2 = np.array([[p[0], -p[1]], [p[1], p[0]]])
    return np.column_stack([a2, c + p[2:] - a2 @ c]), rms1, converged
