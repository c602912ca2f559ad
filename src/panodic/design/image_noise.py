"""Image noise and intensity gradients as DIC sees them: the quintic (or cubic) B-spline gradients,
their white-noise gain, and the grey-level noise of an image (one image, or a static pair).

Pixels are (x, y) = (column, row); grey levels of the image.
"""

from __future__ import annotations

from functools import lru_cache
from math import comb, factorial

import numpy as np
from scipy import ndimage

from panodic.dic.images import as_grey_float, as_mask
from panodic.errors import DegenerateInputError, InputError

__all__ = [
    "spline_gradients",
    "gradient_noise_gain",
    "estimate_noise_sigma",
    "noise_from_pair",
    "roi_mask",
]


def _bspline(x: np.ndarray, degree: int) -> np.ndarray:
    """Centred B-spline of ``degree`` evaluated at ``x`` (explicit truncated-power form)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros_like(x)
    for k in range(degree + 2):
        out += (-1) ** k * comb(degree + 1, k) * np.maximum(x + (degree + 1) / 2 - k, 0.0) ** degree
    return out / factorial(degree)


def spline_gradients(image, degree: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """d/dx and d/dy of the interpolating B-spline of ``image`` at the pixel centres.

    The spline coefficients come from ``scipy.ndimage.spline_filter`` (mirror boundary); the
    derivative at integer positions is the coefficients convolved with ``beta_n'(k) =
    beta_{n-1}(k + 1/2) - beta_{n-1}(k - 1/2)`` along the derivative's axis and with
    ``beta_n(k)`` (interpolation at the nodes) along the other.

    Returns
    -------
    gx, gy : (H, W) float64 arrays, grey levels / px
    """
    img = as_grey_float(image)
    coef = ndimage.spline_filter(img, order=degree, mode="mirror", output=np.float64)
    k = np.arange(-(degree // 2 + 1), degree // 2 + 2, dtype=np.float64)
    dk = _bspline(k + 0.5, degree - 1) - _bspline(k - 0.5, degree - 1)
    # convolve1d: out[i] = sum_k dk[k] c[i - k] = f'(i) for the spline f = sum_n c[n] beta(x - n)
    bk = _bspline(k, degree)  # interpolation at the nodes along the other axis
    gx = ndimage.convolve1d(
        ndimage.convolve1d(coef, dk, axis=1, mode="mirror"), bk, axis=0, mode="mirror"
    )
    gy = ndimage.convolve1d(
        ndimage.convolve1d(coef, dk, axis=0, mode="mirror"), bk, axis=1, mode="mirror"
    )
    return gx, gy


@lru_cache(maxsize=4)
def gradient_noise_gain(degree: int = 5) -> float:
    """Variance of :func:`spline_gradients` (either axis) applied to unit-variance white noise.

    Computed exactly as the energy of the gradient filter's impulse response (1.894 for quintic
    splines, against pi^2/3 for the ideal derivative).
    """
    size = 129
    delta = np.zeros((size, size))
    delta[size // 2, size // 2] = 1.0
    gx, _ = spline_gradients(delta, degree)
    return float(np.sum(gx * gx))


def estimate_noise_sigma(image, roi=None, quantile: float = 0.2) -> float:
    """Grey-level noise SD from one image: Immerkaer's estimator on its least-textured pixels.

    Immerkaer (1996), "Fast noise variance estimation", CVIU 64: ``sigma = sqrt(pi/2) / 6 *
    mean |I * L|`` with ``L = [[1,-2,1],[-2,4,-2],[1,-2,1]]``, which cancels any locally planar or
    quadratic intensity. Texture finer than ~3 px still leaks into ``I * L``; to limit that the mean
    is taken over the ``quantile`` fraction of ROI pixels with the smallest Sobel gradient. On a
    fine speckle pattern the result is still an upper bound: give ``--noise-sigma`` or a second
    image of the static scene (:func:`noise_from_pair`) when you know better.
    """
    img = as_grey_float(image)
    mask = roi_mask(roi, img.shape)
    lap = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
    resp = ndimage.correlate(img, lap, mode="reflect")
    grad = np.hypot(ndimage.sobel(img, 1), ndimage.sobel(img, 0))
    inner = np.zeros_like(mask)
    inner[1:-1, 1:-1] = ndimage.binary_erosion(mask, np.ones((3, 3)))[1:-1, 1:-1]
    if inner.sum() < 100:
        raise DegenerateInputError(
            "the ROI has fewer than 100 interior pixels; cannot estimate the noise"
        )
    g = grad[inner]
    keep = g <= np.quantile(g, quantile)
    return float(np.sqrt(np.pi / 2.0) / 6.0 * np.mean(np.abs(resp[inner][keep])))


def noise_from_pair(image_a, image_b, roi=None) -> float:
    """Per-image noise SD from two images of the same static scene: ``SD(I_a - I_b) / sqrt(2)``.

    This is the ``sigma`` of the SSSIG formula whatever the split of the noise between the two
    images (the formula needs the mean of their noise variances).
    """
    a, b = as_grey_float(image_a, "image"), as_grey_float(image_b, "second image")
    if a.shape != b.shape:
        raise InputError(f"the two images differ in size: {a.shape} and {b.shape} (rows, cols)")
    mask = roi_mask(roi, a.shape)
    return float(np.std((a - b)[mask]) / np.sqrt(2.0))


def roi_mask(roi, shape) -> np.ndarray:
    """The ROI as a bool mask of ``shape`` (all True when None); a bad mask raises InputError."""
    if roi is None:
        return np.ones(shape, dtype=bool)
    mask = as_mask(roi, shape, name="ROI")
    if not mask.any():
        raise InputError("the ROI mask is empty (no nonzero pixel); draw a region over the speckle")
    return mask
