"""ZNSSD inverse-compositional Gauss–Newton (IC-GN) at many subset centres at once.

The criterion is the zero-normalised sum of squared differences
``C = Σ [(f_i − f̄)/Δf − (g_i − ḡ)/Δg]²`` (``ZNCC = 1 − C/2``). The reference gradient, the
steepest-descent images and the Hessian are computed once per subset; each iteration samples the
current image at the warped subset, solves ``dp = −H⁻¹ Σ SDᵀ[(f − f̄) − (Δf/Δg)(g − ḡ)]`` and
updates ``W(p) ← W(p) ∘ W(dp)⁻¹`` (Pan, Li & Tong 2013; METHODS §9). Convergence is declared when
the increment, with gradient terms scaled by the half subset h and second-order terms by h², is
below ``convergence_px``. The kernel runs in parallel over points (numba ``prange``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from panodic.dic import _kernels
from panodic.dic.interpolation import SplineImage
from panodic.dic.settings import DICSettings
from panodic.dic.shape import to_order
from panodic.dic.status import Status
from panodic.errors import InputError

#: Subsets whose smallest eigenvalue of Σ∇f∇fᵀ per pixel is below (TEXTURE_MIN × grey range)² are
#: LOW_TEXTURE: a mean gradient of 0.1 % of the image range per pixel (0.26 grey levels on 8 bit).
TEXTURE_MIN = 1e-3
#: Points per parallel task (workspace reuse; small enough to balance two cores).
CHUNK = 16


@dataclass(frozen=True)
class ICGNOutput:
    """Raw per-point arrays of :func:`solve`: params (N, npar), zncc, iterations, status."""

    params: np.ndarray
    zncc: np.ndarray
    iterations: np.ndarray
    status: np.ndarray


def texture_threshold(reference: SplineImage) -> float:
    """The LOW_TEXTURE limit on the smallest gradient eigenvalue per pixel, grey²/px²."""
    span = float(np.ptp(reference.values))
    return (TEXTURE_MIN * (span if span > 0 else 1.0)) ** 2


def solve(
    reference: SplineImage,
    current: SplineImage,
    xy: np.ndarray,
    start: np.ndarray,
    settings: DICSettings,
    todo: np.ndarray | None = None,
    tex_min: float | None = None,
) -> ICGNOutput:
    """Run IC-GN at subset centres ``xy`` from start parameters ``start``.

    Parameters
    ----------
    reference : SplineImage with gradients ; current : SplineImage (same shape and degree)
    xy : (N, 2) float array, px
        Subset centres in the reference; off-grid centres use the reference spline.
    start : (N, 2) uv, (N, 6) or (N, 12) float array
        Start values, converted to ``settings.order``.
    settings : DICSettings
    todo : (N,) bool array, optional
        Points to solve; the others get ``NOT_COMPUTED``.
    tex_min : float, optional
        Override of :func:`texture_threshold`.

    Returns
    -------
    ICGNOutput
    """
    if reference.gx is None:
        raise InputError("the reference SplineImage needs gradients (SplineImage.with_gradients())")
    if reference.shape != current.shape or reference.degree != current.degree:
        raise InputError("reference and current spline images differ in shape or degree")
    pts = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
    n = len(pts)
    s = np.asarray(start, dtype=np.float64)
    if s.ndim == 2 and s.shape[1] == 2:
        p0 = np.zeros((n, settings.n_params))
        p0[:, 0] = s[:, 0]
        p0[:, settings.n_params // 2] = s[:, 1]
    else:
        p0 = to_order(s, settings.order)
    if settings.order == 0:
        p0[:, [1, 2, 4, 5]] = 0.0  # translation only: the gradients stay zero
    if p0.shape[0] != n:
        raise InputError(f"start has {p0.shape[0]} rows but there are {n} points")
    mask = np.ones(n, dtype=bool) if todo is None else np.asarray(todo, dtype=bool).reshape(n)
    out_p = np.full((n, settings.n_params), np.nan)
    out_z = np.full(n, np.nan)
    out_i = np.zeros(n, dtype=np.int32)
    out_s = np.full(n, int(Status.NOT_COMPUTED), dtype=np.int8)
    if n:
        # dynamic scheduling in chunks of 4 tasks: a core slowed by other work, or points that
        # need many iterations, do not leave the other core idle at the end of the loop
        previous = numba.set_parallel_chunksize(4)
        try:
            _kernels.icgn_batch(
                pts, np.ascontiguousarray(p0), mask, reference.values, reference.gx,
                reference.gy, reference.coef, current.coef, reference.degree, settings.half_px,
                settings.max_iterations, float(settings.convergence_px),
                texture_threshold(reference) if tex_min is None else float(tex_min),
                out_p, out_z, out_i, out_s, CHUNK, settings.subset_weights(),
                settings.weight_sigma_px is not None, settings.order == 0,
            )
        finally:
            numba.set_parallel_chunksize(previous)
    return ICGNOutput(out_p, out_z, out_i, out_s)
