"""Rendered speckle images under a known smooth non-affine map (test helper; no interpolation)."""

import numpy as np

from panodic.synth.texture import SpeckleTexture


class SmoothMap:
    """phi(p) = c + R(rot) (d + quadratic terms) + t, d = p - c: ~8 % strain with a gradient."""

    def __init__(self, centre=(200.0, 200.0), rot_deg=4.0, shift=(3.0, -2.0)):
        self.c = np.asarray(centre, float)
        a = np.radians(rot_deg)
        self.R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        self.t = np.asarray(shift, float)

    def __call__(self, p):
        d = np.asarray(p, float) - self.c
        x, y = d[:, 0], d[:, 1]
        q = np.column_stack(
            [
                x + 0.08 * x + 0.03 * x * y / 200 + 0.05 * x**2 / 400,
                y + 0.04 * y + 0.06 * y**2 / 400,
            ]
        )
        R = self.R
        return np.column_stack(
            [
                self.c[0] + R[0, 0] * q[:, 0] + R[0, 1] * q[:, 1] + self.t[0],
                self.c[1] + R[1, 0] * q[:, 0] + R[1, 1] * q[:, 1] + self.t[1],
            ]
        )

    def inverse(self, X, iterations=12):
        x = np.array(X, float)
        for _ in range(iterations):  # Newton with a central-difference Jacobian
            f = self(x) - X
            if np.max(np.abs(f)) < 1e-11:
                break
            h = 1e-4
            jx = (self(x + [h, 0]) - self(x - [h, 0])) / (2 * h)
            jy = (self(x + [0, h]) - self(x - [0, h])) / (2 * h)
            det = jx[:, 0] * jy[:, 1] - jy[:, 0] * jx[:, 1]
            dx = (jy[:, 1] * f[:, 0] - jy[:, 0] * f[:, 1]) / det
            dy = (-jx[:, 1] * f[:, 0] + jx[:, 0] * f[:, 1]) / det
            x -= np.column_stack([dx, dy])
        return x


def render(shape, mapping=None, *, texture=None, supersample=3, noise=0.0, seed=1):
    """Image whose pixel X shows the material point mapping^-1(X) (identity without a mapping)."""
    tex = texture or SpeckleTexture(dot_size_mm=3.5, density=0.6, seed=seed, size_jitter=0.2)
    rows, cols = shape
    off = (np.arange(supersample) + 0.5) / supersample - 0.5
    yy, xx = np.mgrid[0:rows, 0:cols]
    acc = np.zeros(rows * cols)
    for oy in off:
        for ox in off:
            X = np.column_stack([xx.ravel() + ox, yy.ravel() + oy]).astype(float)
            x = X if mapping is None else mapping.inverse(X)
            acc += tex.value(x)
    img = 255 * acc.reshape(shape) / supersample**2
    if noise:
        img = img + np.random.default_rng(seed + 99).normal(0, noise, img.shape)
    return img
