"""Surface textures in material coordinates (mm): random speckle, dot grids, checkerboards.

Every texture is a deterministic analytic function ``value(uv) -> (N,)`` of material coordinates
``uv`` (N, 2) in mm — ``(s, z)`` = (arc length, axial position) on a tube or a prism, ``(x, y)``
on a plate — returning a reflectance in [0, 1]. Nothing is stored as an image, so a texture can be
sampled anywhere without interpolation, and the renderer's supersampling is its only filter.

Speckle model
-------------
A sum of Gaussian dots ``S(u, v) = sum_k exp(-|x - c_k|^2 / (2 sigma_k^2))`` with one dot per cell
of a square lattice of pitch ``cell`` (a procedural spatial hash grid: the centre of the dot of cell
(i, j) is a hash of (i, j, seed)), present with probability ``fill``. The reflectance is
``bright - contrast * (1 - exp(-1.5 S))`` (dark dots on a bright ground; overlaps saturate
smoothly).
``dot_size_mm`` is the full width at half maximum of one Gaussian, ``sigma = FWHM / 2.3548``; dots
are truncated at 4 sigma of the largest dot (relative amplitude 3.4e-4, a tenth of one 8-bit
grey level). ``density`` is the expected fraction of area
covered by discs of diameter ``dot_size_mm``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panodic._util import as_points, require_positive
from panodic.errors import InputError
from panodic.synth import _kernels

FWHM_PER_SIGMA = 2.0 * math.sqrt(2.0 * math.log(2.0))


def speckle_size_mm(size_px: float, magnification: float, pixel_pitch_mm: float) -> float:
    """Dot size on the object (mm) that images to ``size_px`` pixels at ``magnification``.

    ``magnification`` = image size / object size (e.g. f / D = 0.18); ``pixel_pitch_mm`` e.g.
    0.0014.
    """
    require_positive(size_px, "size_px")
    require_positive(magnification, "magnification")
    require_positive(pixel_pitch_mm, "pixel_pitch_mm")
    return float(size_px) * float(pixel_pitch_mm) / float(magnification)


def _check_range(value, lo, hi, name):
    v = float(value)
    if not (lo <= v <= hi):
        raise InputError(f"{name} must lie in [{lo}, {hi}]; got {value!r}")
    return v


@dataclass(frozen=True)
class SpeckleTexture:
    """Random Gaussian-dot speckle (see the module docstring for the model).

    Parameters
    ----------
    dot_size_mm : float
        FWHM diameter of each dot, mm on the surface. Choose it with :func:`speckle_size_mm`
        (3–6 px in the image is the usual target).
    density : float
        Expected area fraction covered by discs of diameter ``dot_size_mm`` (0 < density <= 1.5).
    contrast : float
        Depth of a fully dark dot, in reflectance units (0..bright).
    bright : float
        Reflectance of the ground between dots.
    seed : int
        Any integer; the same seed gives the same pattern everywhere.
    period_u_mm : float or None
        Make the pattern periodic in u with this period (the circumference of a closed surface);
        the cell is adjusted so a whole number of cells fits in one period.
    size_jitter : float
        Relative random variation of the dot size (0 = all equal).
    """

    dot_size_mm: float
    density: float = 0.5
    contrast: float = 0.8
    bright: float = 0.9
    seed: int = 0
    period_u_mm: float | None = None
    size_jitter: float = 0.2

    def __post_init__(self):
        require_positive(self.dot_size_mm, "dot_size_mm")
        _check_range(self.density, 1e-3, 1.5, "density")
        _check_range(self.bright, 0.0, 1.0, "bright")
        _check_range(self.contrast, 0.0, self.bright, "contrast")
        _check_range(self.size_jitter, 0.0, 0.9, "size_jitter")
        if self.period_u_mm is not None:
            require_positive(self.period_u_mm, "period_u_mm")

    @property
    def sigma_mm(self) -> float:
        return self.dot_size_mm / FWHM_PER_SIGMA

    def _cell_and_period(self) -> tuple[float, int]:
        cell = self.dot_size_mm * math.sqrt(math.pi / (4.0 * self.density))
        if self.period_u_mm is None:
            return cell, 0
        n = max(1, int(round(self.period_u_mm / cell)))
        return self.period_u_mm / n, n

    def value(self, uv) -> np.ndarray:
        """Reflectance at material points ``uv`` (N, 2) mm; NaN where uv is NaN."""
        uv = np.ascontiguousarray(as_points(uv, 2, "uv"))
        cell, period = self._cell_and_period()
        sums = np.empty(len(uv))
        if len(uv):
            sigma = self.sigma_mm
            cutoff = 4.0 * sigma * (1.0 + self.size_jitter)
            _kernels.speckle_sum(uv, cell, sigma, cutoff, int(self.seed) & 0x7FFFFFFF, period,
                                 1.0, float(self.size_jitter), sums)
        return self.bright - self.contrast * (1.0 - np.exp(-1.5 * sums))

    def dot_centres(self, u_range, v_range) -> np.ndarray:
        """(K, 3) array of (u, v, sigma) mm of the dots whose cells overlap the given ranges."""
        cell, period = self._cell_and_period()
        return _kernels.speckle_centres(float(u_range[0]), float(u_range[1]), float(v_range[0]),
                                        float(v_range[1]), cell, int(self.seed) & 0x7FFFFFFF,
                                        period, 1.0, float(self.size_jitter), self.sigma_mm)

    def min_feature_mm(self) -> float:
        """Smallest feature size the renderer must resolve (checked against the pixel footprint)."""
        return self.dot_size_mm * (1.0 - self.size_jitter)


@dataclass(frozen=True)
class DotGridTexture:
    """Regular grid of dots: ``counts`` = (n_u, n_v) dots at ``origin_mm + (i, j) * pitch_mm``.

    ``profile`` "disc": uniform discs of diameter ``dot_diameter_mm`` with a linear edge ramp of
    width ``edge_mm`` (analytic anti-aliasing; the renderer's supersampling does the rest);
    "gaussian": Gaussian dots with FWHM ``dot_diameter_mm``. ``period_u_mm`` wraps u (closed
    surfaces).
    """

    pitch_mm: tuple[float, float]
    counts: tuple[int, int]
    dot_diameter_mm: float
    origin_mm: tuple[float, float] = (0.0, 0.0)
    profile: str = "disc"
    edge_mm: float = 0.0
    contrast: float = 0.8
    bright: float = 0.9
    period_u_mm: float | None = None

    def __post_init__(self):
        pu = require_positive(self.pitch_mm[0], "pitch_mm[0]")
        pv = require_positive(self.pitch_mm[1], "pitch_mm[1]")
        d = require_positive(self.dot_diameter_mm, "dot_diameter_mm")
        if d >= min(pu, pv):
            raise InputError(f"dot_diameter_mm ({d}) must be smaller than the pitch ({pu}, {pv})")
        if self.profile not in ("disc", "gaussian"):
            raise InputError(f"profile must be 'disc' or 'gaussian'; got {self.profile!r}")
        if int(self.counts[0]) < 1 or int(self.counts[1]) < 1:
            raise InputError(f"counts must be >= 1 each; got {self.counts}")
        _check_range(self.bright, 0.0, 1.0, "bright")
        _check_range(self.contrast, 0.0, self.bright, "contrast")

    def centres(self) -> np.ndarray:
        """(n_u * n_v, 2) dot centres in material coordinates, u fastest."""
        i, j = np.meshgrid(np.arange(self.counts[0]), np.arange(self.counts[1]))
        return np.column_stack([self.origin_mm[0] + i.ravel() * self.pitch_mm[0],
                                self.origin_mm[1] + j.ravel() * self.pitch_mm[1]])

    def value(self, uv) -> np.ndarray:
        uv = as_points(uv, 2, "uv")
        u = uv[:, 0] - self.origin_mm[0]
        if self.period_u_mm is not None:
            u = np.mod(u + 0.5 * self.pitch_mm[0], self.period_u_mm) - 0.5 * self.pitch_mm[0]
        v = uv[:, 1] - self.origin_mm[1]
        with np.errstate(invalid="ignore"):
            i = np.clip(np.rint(u / self.pitch_mm[0]), 0, self.counts[0] - 1)
            j = np.clip(np.rint(v / self.pitch_mm[1]), 0, self.counts[1] - 1)
        r = np.hypot(u - i * self.pitch_mm[0], v - j * self.pitch_mm[1])
        radius = 0.5 * self.dot_diameter_mm
        if self.profile == "gaussian":
            cover = np.exp(-0.5 * (r / (self.dot_diameter_mm / FWHM_PER_SIGMA)) ** 2)
        elif self.edge_mm > 0:
            cover = np.clip(0.5 - (r - radius) / self.edge_mm, 0.0, 1.0)
        else:
            cover = (r <= radius).astype(np.float64)
        out = self.bright - self.contrast * cover
        out[~np.isfinite(r)] = np.nan
        return out

    def min_feature_mm(self) -> float:
        return self.dot_diameter_mm


@dataclass(frozen=True)
class CheckerboardTexture:
    """Checkerboard of ``squares`` = (n_u, n_v) squares of ``square_mm``, top-left at ``origin_mm``.

    The inner corners are at ``origin + (i, j) * square_mm`` for i = 1..n_u-1, j = 1..n_v-1 (see
    :meth:`inner_corners`). Outside the squares the plate is bright (the white margin). The square
    (0, 0) is dark. ``edge_mm`` > 0 replaces the step by a linear ramp of that width (the corner
    stays an exactly symmetric saddle); supersampling in the renderer anti-aliases the rest.
    """

    square_mm: float
    squares: tuple[int, int]
    origin_mm: tuple[float, float] = (0.0, 0.0)
    edge_mm: float = 0.0
    contrast: float = 0.8
    bright: float = 0.9

    def __post_init__(self):
        require_positive(self.square_mm, "square_mm")
        if int(self.squares[0]) < 2 or int(self.squares[1]) < 2:
            raise InputError(f"squares must be >= 2 each; got {self.squares}")
        _check_range(self.bright, 0.0, 1.0, "bright")
        _check_range(self.contrast, 0.0, self.bright, "contrast")

    @property
    def pattern_size(self) -> tuple[int, int]:
        """Inner-corner counts (columns, rows), as OpenCV's ``findChessboardCorners`` wants them."""
        return int(self.squares[0]) - 1, int(self.squares[1]) - 1

    def inner_corners(self) -> np.ndarray:
        """(M, 2) inner corners in material coordinates, u fastest (OpenCV's row-major order)."""
        nu, nv = self.pattern_size
        i, j = np.meshgrid(np.arange(1, nu + 1), np.arange(1, nv + 1))
        return np.column_stack([self.origin_mm[0] + i.ravel() * self.square_mm,
                                self.origin_mm[1] + j.ravel() * self.square_mm])

    def _ramp(self, x):
        k = np.floor(x)
        frac = x - k
        dist = np.minimum(frac, 1.0 - frac) * self.square_mm
        sign = np.where(np.mod(k, 2) == 0, -1.0, 1.0)
        if self.edge_mm > 0:
            return sign * np.clip(2.0 * dist / self.edge_mm, 0.0, 1.0)
        return sign

    def value(self, uv) -> np.ndarray:
        uv = as_points(uv, 2, "uv")
        x = (uv[:, 0] - self.origin_mm[0]) / self.square_mm
        y = (uv[:, 1] - self.origin_mm[1]) / self.square_mm
        with np.errstate(invalid="ignore"):
            inside = (x >= 0) & (x <= self.squares[0]) & (y >= 0) & (y <= self.squares[1])
            prod = -self._ramp(x) * self._ramp(y)  # square (0, 0): (-1)(-1) -> -1 = dark
        out = np.where(inside, self.bright - 0.5 * self.contrast * (1.0 - prod), self.bright)
        out[~np.all(np.isfinite(uv), axis=1)] = np.nan
        return out

    def min_feature_mm(self) -> float:
        return self.square_mm


@dataclass(frozen=True)
class UniformTexture:
    """Constant reflectance (end caps, unpatterned parts)."""

    level: float = 0.5

    def value(self, uv) -> np.ndarray:
        uv = as_points(uv, 2, "uv")
        out = np.full(len(uv), float(self.level))
        out[~np.all(np.isfinite(uv), axis=1)] = np.nan
        return out

    def min_feature_mm(self) -> float:
        return math.inf


@dataclass(frozen=True)
class StretchedTexture:
    """``base`` sampled at ``(u * u_scale, v)``: features ``u_scale`` times narrower along u.

    For the conical-mirror rig: the cone magnifies the sample's circumference about
    ``z (H - z) / (H r)`` (~13 x at mid height) more than its axis, so an isotropic speckle images
    as long circumferential streaks; dots ``u_scale`` times narrower along u image as round
    blobs. Give ``base`` a u period of ``u_scale`` x the circumference to stay periodic.
    """

    base: SpeckleTexture
    u_scale: float = 1.0

    def __post_init__(self):
        require_positive(self.u_scale, "u_scale")

    def value(self, uv) -> np.ndarray:
        uv = np.array(uv, dtype=np.float64, copy=True).reshape(-1, 2)
        uv[:, 0] *= self.u_scale
        return self.base.value(uv)

    def min_feature_mm(self) -> float:
        """Feature size along v (the coarsely imaged axial direction decides the sampling)."""
        return self.base.min_feature_mm()
