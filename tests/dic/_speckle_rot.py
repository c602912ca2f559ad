"""Analytic speckle images under a rigid (or affine-free) motion, exactly pixel-integrated.

A speckle pattern is a sum of isotropic Gaussians ``A_k exp(-|x - c_k|² / (2 s²))``. A rigid
motion maps it to a sum of the same Gaussians at moved centres, so the current image is rendered
from the analytic function (never by interpolating the reference). Each pixel value is the exact
integral of the pattern over the pixel's unit square (a product of erf differences), which is
what a sensor with 100 % fill factor records.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erf


def speckle_centres(shape, density=0.03, seed=0, margin=0.5):
    """Random speckle centres (K, 2) covering the image and a ``margin`` (fraction) around it."""
    rows, cols = shape
    rng = np.random.default_rng(seed)
    lo = -margin * np.array([cols, rows])
    hi = (1 + margin) * np.array([cols, rows])
    area = np.prod(hi - lo)
    k = int(density * area)
    centres = lo + rng.random((k, 2)) * (hi - lo)
    amps = 0.5 + rng.random(k)
    return centres, amps


def render(shape, centres, amps, sigma_px=1.5, background=25.0, gain=50.0):
    """Render ``(rows, cols)`` float64 image of the Gaussian speckles, pixel-integrated."""
    rows, cols = shape
    keep = (
        (centres[:, 0] > -6 * sigma_px)
        & (centres[:, 0] < cols + 6 * sigma_px)
        & (centres[:, 1] > -6 * sigma_px)
        & (centres[:, 1] < rows + 6 * sigma_px)
    )
    c, a = centres[keep], amps[keep]
    s = sigma_px * np.sqrt(2.0)

    def box(coord, n):
        edges = np.arange(n + 1) - 0.5
        cdf = 0.5 * erf((edges[None, :] - coord[:, None]) / s)
        return np.diff(cdf, axis=1) * (sigma_px * np.sqrt(2 * np.pi))  # (K, n)

    ex = box(c[:, 0], cols)
    ey = box(c[:, 1], rows)
    img = ey.T @ (a[:, None] * ex)
    return background + gain * img


def rotation_pair(shape=(384, 384), angle_deg=90.0, shift=(0.0, 0.0), seed=0, noise=0.0):
    """Reference and current images of a speckle pattern rotated by ``angle_deg`` about the centre.

    Returns ``(reference, current, A, t)`` with the true mapping ``x_cur = A @ x_ref + t``.
    """
    centres, amps = speckle_centres(shape, seed=seed)
    th = np.deg2rad(angle_deg)
    A = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    c = (np.array([shape[1], shape[0]]) - 1) / 2.0
    t = c - A @ c + np.asarray(shift, dtype=float)
    ref = render(shape, centres, amps)
    cur = render(shape, centres @ A.T + t, amps)
    if noise:
        rng = np.random.default_rng(seed + 1)
        ref = ref + rng.normal(0, noise, ref.shape)
        cur = cur + rng.normal(0, noise, cur.shape)
    return ref, cur, A, t
