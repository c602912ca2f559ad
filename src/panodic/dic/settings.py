"""Settings of the subset DIC engine (one frozen dataclass, validated on construction)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic.errors import ConfigError

_INTERPOLATIONS = {"bspline3": 3, "bspline5": 5}
_SEEDS = ("auto", "fft", "features", "none")


@dataclass(frozen=True)
class DICSettings:
    """Parameters of :func:`panodic.dic.correlate`.

    Attributes
    ----------
    subset_size_px : int
        Side of the square subset, odd, >= 5 (31 = 961 pixels).
    step_px : int
        Grid spacing of :func:`panodic.dic.grid_points`, px.
    order : {0, 1, 2}
        Shape function: 0 = translation (u, v), 1 = affine (6 parameters), 2 = quadratic
        (12 parameters). See ``benchmarks/dic_shape_noise.py`` for their noise against the
        Cramér–Rao bound and their spatial resolution.
    weight_sigma_px : float or None
        SD (px) of a Gaussian window on the subset that weights the ZNSSD residual, its
        Hessian and its normalisation (None = uniform weights, the default). A window narrows
        the subset's footprint (finer spatial resolution) at the price of noise.
    interpolation : {"bspline5", "bspline3"}
        Prefiltered uniform B-spline of the current image (and of the reference where the subset is
        centred off the pixel grid). Quintic is the default: its interpolation bias (S-curve) on
        speckle is about ten times smaller than the cubic one.
    max_iterations : int
        IC-GN iterations before ``MAX_ITERATIONS``.
    convergence_px : float
        Convergence when the scaled warp increment ``sqrt(du² + dv² + h²|d grad|² + h⁴|d hess|²)``
        (h = half subset) is below this, px.
    zncc_min : float
        Converged points below this zero-normalised cross-correlation get ``LOW_ZNCC``.
    reverse_check_px : float or None
        When set, every converged point is solved back from the current image and must return to
        within this distance (px) of its start, else ``REVERSE_CHECK_FAILED``.
    roi_fraction : float
        Fraction of subset pixels that must lie inside the ROI mask (``OUTSIDE_ROI`` otherwise).
    seed : {"auto", "fft", "features", "none"}
        Start values when no guess is given: FFT integer search ("fft"), feature matches
        ("features"), FFT then features where FFT finds no good match ("auto"), or zero ("none").
    min_texture_fraction : float
        Least fraction of a subset's pixels that must lie on the speckle and inside the ROI;
        subsets below it straddle an edge of the speckled region and get ``TEXTURE_EDGE``,
        ``HOLE`` or ``ROI_EDGE`` (:mod:`panodic.dic.edges`; 0 = no check). Rendered sample with
        a hole on a flat background, exact affine field, 31 px subsets (21 px alike): the subsets
        kept are within 0.028 px noise-free and their RMS error is 1.23× the predicted noise at
        σ = 2 grey with 0.75 (1.11× wholly on the speckle; 0.9: 0.013 px and 1.12×; 0.5: 0.055
        px and 1.48×); without the check, subsets mostly off the speckle are wrong by up to
        3.6 px at ZNCC > 0.99. 0.9 costs small subsets much coverage: on the surround twin
        (11 px subsets, where the mask's ±3 px edge is a quarter of a subset) 68 % of the
        points stay tracked against 87 % with 0.75 and 92 % without the check, with the same
        accuracy.
    prefilter_sigma_px : float
        Standard deviation (px) of a Gaussian low-pass applied to both images before the spline
        fit (0 = off, the default). 0.5–0.7 px removes the near-Nyquist content that no spline
        interpolates well (Pan 2013, "Bias error reduction of digital image correlation using
        Gaussian pre-filtering", Opt. Lasers Eng. 51): on DIC Challenge Sample3 the largest
        |mean error| falls from 0.0030 to 0.0013 px (0.5) / 0.0007 px (0.7) while the error SD
        rises from 0.0037 to 0.0038 / 0.0040 px. Off by default because it changes the images
        the noise bound refers to.
    """

    subset_size_px: int = 31
    step_px: int = 10
    order: int = 1
    weight_sigma_px: float | None = None
    interpolation: str = "bspline5"
    max_iterations: int = 50
    convergence_px: float = 1e-3
    zncc_min: float = 0.9
    reverse_check_px: float | None = None
    roi_fraction: float = 0.95
    seed: str = "auto"
    min_texture_fraction: float = 0.75
    prefilter_sigma_px: float = 0.0

    def __post_init__(self):
        def bad(name, why):
            raise ConfigError(f"DICSettings.{name}: {why}; got {getattr(self, name)!r}")

        if not isinstance(self.subset_size_px, int) or self.subset_size_px < 5:
            bad("subset_size_px", "must be an integer >= 5")
        if self.subset_size_px % 2 == 0:
            bad("subset_size_px", "must be odd (the subset is centred on its point)")
        if not isinstance(self.step_px, int) or self.step_px < 1:
            bad("step_px", "must be an integer >= 1")
        if self.order not in (0, 1, 2):
            bad("order", "must be 0 (translation), 1 (affine) or 2 (quadratic)")
        if self.weight_sigma_px is not None and not (
                isinstance(self.weight_sigma_px, (int, float)) and self.weight_sigma_px > 0):
            bad("weight_sigma_px", "must be None (uniform) or a positive SD in px")
        if self.interpolation not in _INTERPOLATIONS:
            bad("interpolation", f"must be one of {sorted(_INTERPOLATIONS)}")
        if not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            bad("max_iterations", "must be an integer >= 1")
        if not (self.convergence_px > 0):
            bad("convergence_px", "must be a positive number of pixels")
        if not (-1.0 <= self.zncc_min <= 1.0):
            bad("zncc_min", "must lie in [-1, 1]")
        if self.reverse_check_px is not None and not (self.reverse_check_px > 0):
            bad("reverse_check_px", "must be None or a positive number of pixels")
        if not (0.0 < self.roi_fraction <= 1.0):
            bad("roi_fraction", "must lie in (0, 1]")
        if not (0.0 <= self.min_texture_fraction <= 1.0):
            bad("min_texture_fraction", "must lie in [0, 1] (0 = no edge check)")
        if self.seed not in _SEEDS:
            bad("seed", f"must be one of {list(_SEEDS)}")
        if not (self.prefilter_sigma_px >= 0.0):
            bad("prefilter_sigma_px", "must be >= 0 (0 = no Gaussian prefilter)")

    @property
    def spline_degree(self) -> int:
        """Degree of the interpolating B-spline (3 or 5)."""
        return _INTERPOLATIONS[self.interpolation]

    @property
    def half_px(self) -> int:
        """Half subset size h (the subset spans -h..h around its centre)."""
        return self.subset_size_px // 2

    @property
    def n_params(self) -> int:
        """Parameters of the solver's warps: 6 (orders 0 and 1; order 0 keeps the gradients at
        zero) or 12 (second order). Results of order 0 carry only (u, v)."""
        return 12 if self.order == 2 else 6

    def subset_weights(self) -> np.ndarray:
        """((2h + 1)² + 8,) float64: the weights of the subset's pixels, row-major (Gaussian of
        ``weight_sigma_px`` about the centre, or ones), then 8 zeros of padding."""
        h = self.half_px
        d = np.arange(-h, h + 1, dtype=np.float64)
        if self.weight_sigma_px is None:
            w = np.ones((2 * h + 1) ** 2)
        else:
            g = np.exp(-0.5 * (d / float(self.weight_sigma_px)) ** 2)
            w = np.outer(g, g).ravel()
        return np.concatenate([w, np.zeros(8)])
