"""numba kernels of the optics (private; the public functions validate and wrap them)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def invariant_newton(heights, indices, rho, s_start, max_iter, rel_tol):  # pragma: no cover
    """Bracketed Newton for ``G(s) = sum_i h_i s / sqrt(n_i^2 - s^2) - rho = 0`` per row.

    heights (N, k), indices (k,), rho (N,), s_start (N,) inside ``[0, min n_i)``.
    Returns ``s (N,)`` and ``converged (N,) bool``. The bracket ``[lo, hi]`` always holds the
    root (G(lo) <= 0 <= G(hi)); a Newton step leaving it is replaced by bisection.
    """
    n_pts, k = heights.shape
    s_out = np.empty(n_pts)
    conv = np.zeros(n_pts, dtype=np.bool_)
    for p in prange(n_pts):
        r = rho[p]
        hi = np.inf
        for i in range(k):
            if heights[p, i] > 0 and indices[i] < hi:
                hi = indices[i]
        if r <= 0.0 or not np.isfinite(hi):
            s_out[p] = 0.0
            conv[p] = np.isfinite(hi) and r == 0.0
            continue
        s_max = hi
        lo = 0.0
        s = s_start[p]
        for _ in range(max_iter):
            g = -r
            dg = 0.0
            for i in range(k):
                h = heights[p, i]
                if h > 0:
                    n2 = indices[i] * indices[i]
                    den = n2 - s * s
                    root = np.sqrt(den)
                    g += h * s / root
                    dg += h * n2 / (root * den)
            if g == 0.0:
                conv[p] = True
                break
            if g < 0.0:
                lo = s
            else:
                hi = s
            new = s - g / dg
            if not (new > lo and new < hi):
                new = 0.5 * (lo + hi)
            if abs(new - s) <= rel_tol * s_max:
                s = new
                conv[p] = True
                break
            s = new
        s_out[p] = s
    return s_out, conv
