"""Uniform B-spline interpolation of images (prefiltered coefficients, cubic or quintic).

The image is the interpolating spline ``f(x, y) = Σ c[j, i] β(x − i) β(y − j)`` whose coefficients
``c`` come from the recursive prefilter of Unser (1993) with whole-sample mirror boundaries (a
parallel numba version of ``scipy.ndimage.spline_filter(..., mode="mirror")``, equal to it to
round-off). The coefficients are padded by ``PAD`` mirrored samples so the
kernels can evaluate anywhere in ``[0, W − 1] × [0, H − 1]`` without boundary branches. The same
spline gives the reference gradients, so the Gauss–Newton model and the interpolant agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic.dic import _kernels_spline
from panodic.errors import InputError

PAD = _kernels_spline.PAD


def spline_coefficients(image: np.ndarray, degree: int = 5) -> np.ndarray:
    """Prefiltered B-spline coefficients of an image, padded by ``PAD`` mirrored samples.

    Parameters
    ----------
    image : (H, W) float array
    degree : {3, 5}

    Returns
    -------
    (H + 2 PAD, W + 2 PAD) float64 C-contiguous array
    """
    if degree not in (3, 5):
        raise InputError(f"B-spline degree must be 3 or 5; got {degree}")
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2 or min(img.shape) < 1:
        raise InputError(f"image must be a non-empty 2-D array; got shape {img.shape}")
    # padded by the whole-sample symmetric extension, the boundary condition the prefilter assumed
    return _kernels_spline.padded_coefficients(img, degree)


@dataclass(frozen=True)
class SplineImage:
    """An image with its B-spline coefficients and (optionally) spline gradients at the pixels.

    Attributes
    ----------
    values : (H, W) float64 array ; coef : padded coefficients ; degree : 3 or 5
    gx, gy : (H, W) float64 arrays or None
        d/dx, d/dy of the spline at the pixel centres (grey levels / px).
    """

    values: np.ndarray
    coef: np.ndarray
    degree: int
    gx: np.ndarray | None = None
    gy: np.ndarray | None = None

    @classmethod
    def from_image(
        cls, image: np.ndarray, degree: int = 5, gradients: bool = True
    ) -> "SplineImage":
        values = np.ascontiguousarray(image, dtype=np.float64)
        coef = spline_coefficients(values, degree)
        gx = gy = None
        if gradients:
            gx, gy = _kernels_spline.node_gradients(coef, values.shape[0], values.shape[1], degree)
        return cls(values, coef, degree, gx, gy)

    @property
    def shape(self) -> tuple[int, int]:
        return self.values.shape

    def with_gradients(self) -> "SplineImage":
        """This image with ``gx``/``gy`` filled (a new object when they were missing)."""
        if self.gx is not None:
            return self
        rows, cols = self.shape
        gx, gy = _kernels_spline.node_gradients(self.coef, rows, cols, self.degree)
        return SplineImage(self.values, self.coef, self.degree, gx, gy)

    def sample(self, xy, gradient: bool = False):
        """Spline values (and gradients) at points.

        Parameters
        ----------
        xy : (N, 2) float array, px
            Positions (x, y); must lie inside ``[0, W-1] × [0, H-1]``.
        gradient : bool

        Returns
        -------
        (N,) values, or ``(values, d/dx, d/dy)`` when ``gradient`` is True.
        """
        pts = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        rows, cols = self.shape
        inside = (
            (pts[:, 0] >= 0) & (pts[:, 0] <= cols - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= rows - 1)
        )
        if not np.all(inside):
            raise InputError(
                f"{int((~inside).sum())} sample points lie outside the {cols}x{rows} px image"
            )
        out = _kernels_spline.sample_points(self.coef, pts, self.degree, gradient)
        if gradient:
            return out[:, 0], out[:, 1], out[:, 2]
        return out[:, 0]
