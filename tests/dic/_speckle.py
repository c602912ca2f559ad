"""Analytic speckle images under a known displacement field (test helper, no interpolation).

The pattern is a sum of isotropic Gaussians ``A_k exp(-|x - c_k|² / (2 s²))`` on a jittered
lattice (one speckle per ``cell`` px cell, so only the 5 × 5 neighbouring cells contribute to a
sample; contributions beyond ``2 cell`` px are below 1e-5 of a speckle for the default sizes). A
pixel records the mean of the pattern over ``ss × ss`` sample points of its unit square.

The current image at pixel X shows the material point x with ``X = x + u(x)``: x is found by
fixed-point iteration ``x ← X − u(x)`` and the pattern is evaluated there. The reference image is
never interpolated to make the current one.
"""

from __future__ import annotations

import numpy as np


class Speckle:
    """A random Gaussian speckle pattern, evaluable at any (x, y) (px)."""

    def __init__(self, shape, sigma_px=1.3, cell_px=3.0, seed=0, background=20.0, gain=110.0):
        rows, cols = shape
        self.cell = float(cell_px)
        self.sigma = float(sigma_px)
        self.background = background
        self.gain = gain
        rng = np.random.default_rng(seed)
        # cells cover the image plus a margin of 40 px (for displaced sample positions)
        self.origin = -40.0
        self.nx = int(np.ceil((cols + 80) / self.cell)) + 1
        self.ny = int(np.ceil((rows + 80) / self.cell)) + 1
        jitter = rng.random((self.ny, self.nx, 2))
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        self.cx = self.origin + (ix + jitter[..., 0]) * self.cell
        self.cy = self.origin + (iy + jitter[..., 1]) * self.cell
        self.amp = rng.uniform(0.3, 1.0, (self.ny, self.nx))

    def __call__(self, x, y):
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        jx = np.floor((x - self.origin) / self.cell).astype(np.int64)
        jy = np.floor((y - self.origin) / self.cell).astype(np.int64)
        inv2s2 = 1.0 / (2.0 * self.sigma**2)
        out = np.zeros_like(x)
        for oy in range(-2, 3):
            for ox in range(-2, 3):
                a = np.clip(jx + ox, 0, self.nx - 1)
                b = np.clip(jy + oy, 0, self.ny - 1)
                d2 = (x - self.cx[b, a]) ** 2 + (y - self.cy[b, a]) ** 2
                out += self.amp[b, a] * np.exp(-d2 * inv2s2)
        return self.background + self.gain * out


def material_points(X, Y, displacement, iterations=30):
    """Material points x with ``X = x + u(x)`` (fixed-point iteration; |∇u| << 1)."""
    x, y = X.copy(), Y.copy()
    for _ in range(iterations):
        u, v = displacement(x, y)
        x, y = X - u, Y - v
    return x, y


def render(pattern: Speckle, shape, displacement=None, ss=4, noise_sd=0.0, seed=None):
    """Render a (rows, cols) float64 image of ``pattern`` deformed by ``displacement``.

    Parameters
    ----------
    displacement : callable ``(x, y) -> (u, v)`` in px, Lagrangian (material coordinates), or None
    ss : sub-samples per pixel side (box integration over the pixel)
    noise_sd : standard deviation of added Gaussian noise, grey levels
    """
    rows, cols = shape
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    img = np.zeros(shape)
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float64)
    for oy in offs:
        for ox in offs:
            X, Y = xx + ox, yy + oy
            if displacement is not None:
                X, Y = material_points(X, Y, displacement)
            img += pattern(X, Y)
    img /= ss * ss
    if noise_sd:
        img = img + np.random.default_rng(seed).normal(0.0, noise_sd, shape)
    return img
