"""Predicted displacement noise of DIC subsets from the reference image's intensity gradients.

Two predictions are given for a subset of ``n x n`` pixels:

* the textbook SSSIG formula (Pan et al., Opt. Express 16 (2008) 7037):
  ``sigma_u = sqrt(2) sigma / sqrt(SSSIG_x)`` with ``SSSIG_x = sum (dI/dx)^2`` over the subset,
  which assumes a translation-only subset and noise-free gradients;
* the first-order ZNSSD IC-GN model that :mod:`panodic.dic` solves: the Gauss–Newton normal
  matrix ``H = J^T J`` of the 8 parameters (u, ux, uy, v, vx, vy, intensity offset and scale)
  gives the covariance of the estimate. The reference gradients are computed from the noisy
  reference, so ``H_n`` (noisy) differs from the expected ``H_t = H_n - sigma_r^2 D``; the
  fixed point of IC-GN then has ``cov = sigma_c^2 H_t^-1 H_n H_t^-1 + sigma_r^2 H_t^-1``
  (``sigma_c``, ``sigma_r``: noise of the current and reference images). This matters when the noise
  is a sizeable part of the gradient energy (low-contrast patterns such as DIC Challenge Sample 4,
  where it doubles the noise), and the affine terms add 10-20 % for small subsets.

``sigma`` is the grey-level noise of each image (``sigma^2`` = the mean of ``sigma_r^2`` and
``sigma_c^2``); ``sigma_r`` that of the analysed (reference) image, by default ``sigma``.
Pixels (x, y) = (column, row); results in px.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy import ndimage

from panodic.design.image_noise import gradient_noise_gain, spline_gradients
from panodic.dic.grid import box_sums, integral_image
from panodic.dic.images import as_grey_float
from panodic.errors import InputError

#: Parameter order of the first-order ZNSSD model.
PARAMS = ("u", "ux", "uy", "v", "vx", "vy", "offset", "scale")


def _check_size(subset_size_px) -> int:
    n = int(subset_size_px)
    if n != subset_size_px or n < 5 or n % 2 == 0:
        raise InputError(
            f"subset size must be an odd number of pixels >= 5; got {subset_size_px!r}"
        )
    return n


def subset_fits(shape, subset_size_px: int, roi=None) -> np.ndarray:
    """(H, W) bool: True where a subset centred on the pixel lies inside the image and the ROI."""
    n = _check_size(subset_size_px)
    h, w = shape
    half = n // 2
    fits = np.zeros((h, w), dtype=bool)
    if h > 2 * half and w > 2 * half:
        fits[half : h - half, half : w - half] = True
    if roi is not None:
        fits &= ndimage.minimum_filter(roi.astype(np.uint8), size=n, mode="constant", cval=0) > 0
    return fits


def sssig_noise_maps(gx, gy, subset_size_px: int, noise_sigma: float, roi=None):
    """Textbook ``sqrt(2) sigma / sqrt(SSSIG)`` for a subset centred on every pixel, px.

    Parameters
    ----------
    gx, gy : (H, W) arrays
        Intensity gradients, grey levels / px.
    subset_size_px : int
        Odd subset width, px.
    noise_sigma : float
        Grey-level noise SD of each image.
    roi : (H, W) bool array, optional
        Subsets must lie entirely inside it.

    Returns
    -------
    sigma_u, sigma_v : (H, W) float arrays, px; NaN where the subset does not fit.
    """
    n = _check_size(subset_size_px)
    fits = subset_fits(gx.shape, n, roi)
    out = []
    for g in (gx, gy):
        # the running-sum filter can leave -1e-17 on blank regions: clip before the square root
        sssig = np.maximum(ndimage.uniform_filter(g * g, size=n, mode="constant") * (n * n), 0.0)
        with np.errstate(divide="ignore"):
            sigma = np.sqrt(2.0) * noise_sigma / np.sqrt(sssig)
        out.append(np.where(fits & (sssig > 0), sigma, np.nan))
    return out[0], out[1]


def grid_centres(fits: np.ndarray, max_subsets: int = 4000) -> np.ndarray:
    """(M, 2) int (x, y) centres on a regular grid over the ``fits`` mask, at most ~max_subsets."""
    count = int(np.count_nonzero(fits))
    if count == 0:
        return np.zeros((0, 2), dtype=np.int64)
    step = max(1, int(np.ceil(np.sqrt(count / max_subsets))))
    rows = np.flatnonzero(fits.any(axis=1))
    cols = np.flatnonzero(fits.any(axis=0))
    ys, xs = np.nonzero(fits[rows[0] :: step, cols[0] :: step])  # only the grid nodes are read
    return np.column_stack([cols[0] + step * xs, rows[0] + step * ys]).astype(np.int64)


def translation_limit(
    gx, gy, centres_xy, subset_size_px: int, noise_sigma: float, gain: float
) -> tuple[np.ndarray, np.ndarray]:
    """Cramér–Rao limit of a subset's translation, with the texture energy freed of its noise, px.

    ``sqrt(2) sigma / sqrt(SSSIG_clean)``, where ``SSSIG_clean = SSSIG - n^2 gain sigma^2`` removes
    the expected energy of the noise's own gradients from the gradients of the noisy reference
    (``gain``: :func:`panodic.design.image_noise.gradient_noise_gain`). This is the SD no unbiased
    estimator can beat on these images (translation only, the same noise in both images); on
    noisy images the textbook formula with the noisy gradients is far below it (DIC Challenge
    Sample2: 0.0019 px where the limit is 0.0050 px over the whole frame).

    Parameters
    ----------
    gx, gy : (H, W) arrays
        Gradients of the (noisy) reference, grey levels / px.
    centres_xy : (M, 2) int array
        Subset centres (x, y), each subset inside the image.
    subset_size_px : int
        Odd subset width, px.
    noise_sigma : float
        Grey-level noise SD of each image.
    gain : float
        Noise variance gain of the gradient operator.

    Returns
    -------
    sigma_u, sigma_v : (M,) float arrays, px; ``inf`` where the noise swamps the texture.
    """
    n = _check_size(subset_size_px)
    return tuple(
        limit_from_energy(box_sums(integral_image(g * g), centres_xy, n), n, noise_sigma, gain)
        for g in (gx, gy)
    )


def limit_from_energy(energy, subset_size_px: int, noise_sigma: float, gain: float) -> np.ndarray:
    """:func:`translation_limit` from the subsets' noisy gradient energies ``Σ g²`` (M,), px."""
    n = int(subset_size_px)
    clean = np.asarray(energy, float) - n * n * gain * float(noise_sigma) ** 2
    with np.errstate(divide="ignore"):
        return np.where(clean > 0, np.sqrt(2.0) * noise_sigma / np.sqrt(np.abs(clean)), np.inf)


def _basis(n: int, order: int) -> np.ndarray:
    """Shape-function basis over an ``n x n`` subset: (n*n, 1) zero order (1), (n*n, 3) first
    order (1, ξ, η) or (n*n, 6) second order (1, ξ, η, ½ξ², ξη, ½η²): the columns each gradient
    multiplies in the Jacobian."""
    half = n // 2
    eta, xi = np.mgrid[-half : half + 1, -half : half + 1].astype(np.float64)
    xi, eta = xi.ravel(), eta.ravel()
    cols = [np.ones(n * n)] + ([xi, eta] if order >= 1 else [])
    if order == 2:
        cols += [0.5 * xi * xi, xi * eta, 0.5 * eta * eta]
    return np.stack(cols, axis=1)


def subset_weights(n: int, weight_sigma_px: float | None = None) -> np.ndarray:
    """(n*n,) pixel weights of an ``n x n`` subset, row-major: ones, or the Gaussian window of
    SD ``weight_sigma_px`` the engine uses (:meth:`panodic.dic.DICSettings.subset_weights`)."""
    if weight_sigma_px is None:
        return np.ones(n * n)
    d = np.arange(-(n // 2), n // 2 + 1, dtype=np.float64)
    g = np.exp(-0.5 * (d / float(weight_sigma_px)) ** 2)
    return np.outer(g, g).ravel()


def _noise_matrix(n: int, gain: float, order: int = 1, v=None, w=None) -> np.ndarray:
    """Expected ``J^T V J`` (V = diag(v), default ones) of pure unit white noise in the reference
    (gradient and value columns); ``w``: the weights of the mean the value column is centred on.

    The gradient noise of a pixel is uncorrelated with its own value noise (an antisymmetric
    filter) and the x- and y-gradient noises with each other; the centred value column carries
    ``E[(n_i − n̄_w)²] = 1 − 2 w_i / W + Σw² / W²`` (W = Σw).
    """
    phi = _basis(n, order)
    k = phi.shape[1]
    v = np.ones(n * n) if v is None else np.asarray(v, float)
    w = np.ones(n * n) if w is None else np.asarray(w, float)
    block = gain * phi.T @ (v[:, None] * phi)
    d = np.zeros((2 * k + 2, 2 * k + 2))
    d[0:k, 0:k] = block
    d[k : 2 * k, k : 2 * k] = block
    W = w.sum()
    d[-1, -1] = np.sum(v * (1.0 - 2.0 * w / W + np.sum(w * w) / W**2))
    return d


def icgn_noise(
    image,
    gx,
    gy,
    centres_xy,
    subset_size_px: int,
    noise_sigma: float,
    reference_noise_sigma: float | None = None,
    gain: float = 1.0,
    batch: int = 256,
    order: int = 1,
    weight_sigma_px: float | None = None,
):
    """Predicted SD of u and v of a ZNSSD IC-GN at each subset centre, px.

    Parameters
    ----------
    image, gx, gy : (H, W) float arrays
        Reference image and its gradients (:func:`panodic.design.image_noise.spline_gradients`).
    centres_xy : (M, 2) int array
        Subset centres (x, y), each with its subset inside the image.
    subset_size_px : int
    noise_sigma : float
        Grey-level noise SD of each image.
    reference_noise_sigma : float, optional
        Noise SD of ``image`` itself (default ``noise_sigma``); 0 when the reference is noise-free
        (then the current image has ``sqrt(2) * noise_sigma``).
    gain : float
        Noise variance gain of the gradient operator (:func:`gradient_noise_gain`).
    batch : int
        Subsets per vectorised block.
    order : {0, 1, 2}
        Shape-function order: 4 parameters (u v, offset, scale), 8 (u ux uy v vx vy, offset,
        scale) or 14 (with the second derivatives).
    weight_sigma_px : float, optional
        Gaussian window of the weighted ZNSSD (None: uniform). With weights w the fixed point
        gives ``cov = H_t⁻¹ (σ_c² J_nᵀW²J_n + σ_r² J_tᵀW²J_t) H_t⁻¹``, ``H_t = J_nᵀWJ_n − σ_r² D_w``
        (the uniform formula above when W = I).

    Returns
    -------
    sigma_u, sigma_v : (M,) float arrays, px
        NaN where the debiased normal matrix is not positive definite (noise swamps the texture).
    """
    n = _check_size(subset_size_px)
    if order not in (0, 1, 2):
        raise InputError(f"order must be 0, 1 or 2; got {order}")
    sr = noise_sigma if reference_noise_sigma is None else reference_noise_sigma
    half = n // 2
    phi = _basis(n, order)  # (n*n, k)
    k = phi.shape[1]
    if not 0.0 <= sr * sr <= 2.0 * noise_sigma**2:
        raise InputError(
            f"reference noise {sr:g} must lie in [0, sqrt(2) * noise sigma] "
            f"= [0, {np.sqrt(2) * noise_sigma:g}]"
        )
    sc2 = (
        2.0 * noise_sigma**2 - sr * sr
    )  # current-image noise variance: the mean of both is sigma^2
    w = subset_weights(n, weight_sigma_px)
    dmat = (sr * sr) * _noise_matrix(n, gain, order, v=w, w=w)
    dmat2 = (sr * sr) * _noise_matrix(n, gain, order, v=w * w, w=w)
    win = [sliding_window_view(a, (n, n)) for a in (image, gx, gy)]
    c = np.asarray(centres_xy, dtype=np.int64).reshape(-1, 2)
    out_u = np.full(len(c), np.nan)
    out_v = np.full(len(c), np.nan)
    for s in range(0, len(c), batch):
        cx, cy = c[s : s + batch, 0] - half, c[s : s + batch, 1] - half
        f, ax, ay = (w[cy, cx].reshape(len(cx), n * n) for w in win)
        f = f - (f @ w / w.sum())[:, None]
        # Jacobian transposed, (B, 2k + 2, n*n): contiguous rows make the product fast
        jac_t = np.concatenate(
            [ax[:, None, :] * phi.T, ay[:, None, :] * phi.T, np.ones_like(f)[:, None], f[:, None]],
            axis=1,
        )
        h_n = np.matmul(jac_t * w, jac_t.transpose(0, 2, 1))
        h_t = h_n - dmat
        g_n = h_n if weight_sigma_px is None else np.matmul(jac_t * (w * w),
                                                            jac_t.transpose(0, 2, 1))
        ok = np.all(
            np.linalg.eigvalsh(h_t) > 1e-9 * np.trace(h_n, axis1=1, axis2=2)[:, None], axis=1
        )
        h_t[~ok] = np.eye(2 * k + 2)
        inv = np.linalg.inv(h_t)
        # current-image noise enters through J_n^T n_c (cov sc^2 H_n); reference noise through
        # J_n^T n_r = J_t^T n_r + E^T n_r, where E^T n_r vanishes (an antisymmetric quadratic form)
        cov = inv @ (sc2 * g_n + (sr * sr) * (g_n - dmat2)) @ inv
        out_u[s : s + batch] = np.where(ok, np.sqrt(np.abs(cov[:, 0, 0])), np.nan)
        out_v[s : s + batch] = np.where(ok, np.sqrt(np.abs(cov[:, k, k])), np.nan)
    return out_u, out_v


def point_noise(
    image, centres_xy, subset_size_px: int, noise_sigma: float, degree: int = 5, order: int = 1,
    weight_sigma_px: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted SD of u and v of IC-GN (shape-function ``order`` 0, 1 or 2, uniform or Gaussian
    weights) at subset centres, px.

    The IC-GN model of :func:`panodic.design.subset_noise.icgn_noise` (the same noise in both
    images) at each point, e.g. the grid a DIC run measured. Centres are rounded to pixels.

    Returns
    -------
    sigma_u, sigma_v : (M,) float arrays, px; NaN where the subset leaves the image, inf where the
        noise swamps the texture.
    """
    grey = as_grey_float(image)
    n = int(subset_size_px)
    c = np.rint(np.asarray(centres_xy, dtype=np.float64).reshape(-1, 2)).astype(np.int64)
    h, w = grey.shape
    half = n // 2
    fits = (c[:, 0] >= half) & (c[:, 1] >= half) & (c[:, 0] < w - half) & (c[:, 1] < h - half)
    su = np.full(len(c), np.nan)
    sv = np.full(len(c), np.nan)
    if fits.any():
        gx, gy = spline_gradients(grey, degree)
        u, v = icgn_noise(
            grey, gx, gy, c[fits], n, float(noise_sigma), gain=gradient_noise_gain(degree),
            order=order, weight_sigma_px=weight_sigma_px,
        )
        su[fits] = np.where(np.isfinite(u), u, np.inf)
        sv[fits] = np.where(np.isfinite(v), v, np.inf)
    return su, sv
