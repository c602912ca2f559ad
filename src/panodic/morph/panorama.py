"""Unwrapped panoramic images: a conical-mirror view resampled onto the sample's surface chart.

The cone mirror images a tube's circumference about ``z / r`` times larger than its axis
(METHODS §5): a speckle airbrushed on the wall (isotropic) becomes long circumferential streaks
in the image, 10-20 times longer than wide, and a square image subset sees almost no texture
along them. Resampling each view onto a chart of the nominal cylinder, with one chart pixel the
same length along the circumference and along the axis, makes the speckle isotropic again.

The chart (:class:`SurfaceChart`) is the cylinder of radius ``r`` about the calibrated mirror
axis, parametrised by ``(theta, z)``: column ``c`` is the azimuth ``theta = -pi + (c - pad) *
2 pi / n_period`` (arc length ``s = r theta``), row ``j`` the height ``z = z0 + j * pixel_mm``
above the apex. ``pad`` columns repeat the turn on either side, so subsets that straddle
``theta = +-pi`` see continuous texture and no result has a seam there.

A chart position of camera ``k`` stands for the image pixel where camera ``k`` sees the nominal
cylinder's point at that position (the exact forward projection of its measuring view,
:class:`ChartMap`). The chart is therefore only a re-parametrisation of each image: a match
between two charts is a match between two image pixels, and the rays of those pixels are
triangulated whatever the sample's real radius. The same map resamples the image
(:func:`unwrap`) and maps matched chart positions back to pixels, so the two always agree.

Sampling: a chart pixel covers ``|d xy / d col|`` image pixels along the circumference (6-25 at
the paper's resolution) and about one along the axis. :func:`unwrap` averages the cubic-spline
interpolated image over the chart pixel's footprint (a box filter, as a sensor pixel integrates
light), with enough sub-samples per image pixel in both directions, so the chart is not aliased.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from panodic._util import require_positive
from panodic.dic._kernels_sample import PAD
from panodic.dic.interpolation import spline_coefficients
from panodic.errors import DegenerateInputError, InputError
from panodic.morph import _kernels_panorama

#: Largest azimuth between the chart map's lattice nodes (deg): a cubic spline through
#: points of a circle this far apart is off it by ~1e-5 of its radius.
MAX_LATTICE_DEG = 2.0

__all__ = ["SurfaceChart", "ChartMap", "ChartImage", "unwrap", "image_coefficients",
           "sample_counts"]


@dataclass(frozen=True)
class SurfaceChart:
    """A (theta, z) chart of the cylinder of ``radius_mm`` about an axis (see the module doc).

    ``axis_point`` (3,) mm: the origin of z (the mirror apex); ``axis`` (3,) unit; ``e1`` (3,)
    unit, perpendicular to ``axis``: the direction of theta = 0 (``e2 = axis x e1``).
    ``n_period`` columns per turn, ``pad_px`` more on either side; ``n_rows`` rows from
    ``z0_mm`` upward at ``pixel_mm`` (= ``2 pi r / n_period``, the column pitch on the cylinder).
    """

    axis_point: tuple[float, float, float]
    axis: tuple[float, float, float]
    e1: tuple[float, float, float]
    radius_mm: float
    n_period: int
    pad_px: int
    z0_mm: float
    n_rows: int

    @classmethod
    def around(cls, cone, radius_mm: float, z_range_mm, pixel_mm: float, *, pad_px: int,
               period_multiple: int = 1) -> SurfaceChart:
        """The chart about ``cone``'s axis (apex = z origin) covering ``z_range_mm``.

        The column count per turn is the multiple of ``period_multiple`` nearest to
        ``2 pi r / pixel_mm`` (a grid step that divides the turn keeps the grid periodic).
        """
        require_positive(radius_mm, "radius_mm")
        require_positive(pixel_mm, "pixel_mm")
        z0, z1 = (float(v) for v in z_range_mm)
        if not z1 > z0:
            raise InputError(f"the chart's z range must be increasing; got {z_range_mm}")
        m = max(1, int(period_multiple))
        n = m * max(1, int(round(2 * math.pi * radius_mm / pixel_mm / m)))
        pix = 2 * math.pi * radius_mm / n
        rows = int(math.floor((z1 - z0) / pix)) + 1
        e1, _ = cone.frame
        return cls(tuple(float(v) for v in cone.apex), tuple(float(v) for v in cone.axis),
                   tuple(float(v) for v in e1), float(radius_mm), n, int(pad_px), z0, rows)

    @property
    def pixel_mm(self) -> float:
        return 2 * math.pi * self.radius_mm / self.n_period

    @property
    def n_cols(self) -> int:
        return self.n_period + 2 * self.pad_px

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of a chart image."""
        return self.n_rows, self.n_cols

    def theta(self, cols) -> np.ndarray:
        """Azimuth (rad) of chart columns (any real value: the chart repeats every turn)."""
        return -math.pi + (np.asarray(cols, float) - self.pad_px) * (2 * math.pi / self.n_period)

    def z(self, rows) -> np.ndarray:
        """Height above the axis point (mm) of chart rows."""
        return self.z0_mm + np.asarray(rows, float) * self.pixel_mm

    def rows_of(self, z_mm) -> np.ndarray:
        return (np.asarray(z_mm, float) - self.z0_mm) / self.pixel_mm

    def points(self, cols, rows) -> np.ndarray:
        """World points (N, 3) mm of the nominal cylinder at chart positions (N,), (N,)."""
        th = self.theta(np.ravel(cols))
        z = self.z(np.ravel(rows))
        a, e1 = np.asarray(self.axis), np.asarray(self.e1)
        e2 = np.cross(a, e1)
        r = self.radius_mm
        return (np.asarray(self.axis_point) + z[:, None] * a
                + r * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2))

    def wrap_cols(self, cols) -> np.ndarray:
        """Columns moved by whole turns into the base turn ``[pad, pad + n_period)``."""
        c = np.asarray(cols, float) - self.pad_px
        return np.mod(c, self.n_period) + self.pad_px


def _lattice_col_step(n_period: int) -> int:
    """The largest divisor of ``n_period`` at most ``MAX_LATTICE_DEG`` of a turn."""
    limit = max(1, int(n_period * MAX_LATTICE_DEG / 360.0))
    return max(d for d in range(1, limit + 1) if n_period % d == 0)


def _cubic_weights(t):
    """Cubic B-spline weights (4, N) of the taps floor(t) - 1 .. floor(t) + 2."""
    u = t - np.floor(t)
    return np.stack([(1 - u) ** 3 / 6, (4 - 6 * u**2 + 3 * u**3) / 6,
                     (1 + 3 * u + 3 * u**2 - 3 * u**3) / 6, u**3 / 6])


class ChartMap:
    """Image pixels of chart positions in one view: ``map(cols, rows) -> (xy (N, 2), valid)``.

    The view's exact forward projection (``view.project``) of the nominal cylinder on a lattice
    of one turn (every ``col_step`` columns, at most ``MAX_LATTICE_DEG`` of azimuth apart) by
    every ``row_step`` rows (from three steps below the chart to three above), interpolated by
    cubic B-splines, periodic around the turn: the map, and so the chart, repeats exactly every
    turn. Positions whose spline support touches a lattice node the view does not see are
    invalid.
    """

    def __init__(self, view, chart: SurfaceChart, row_step: int = 4):
        self.chart = chart
        self.row_step = int(row_step)
        if self.row_step < 1:
            raise InputError(f"row_step must be >= 1; got {row_step}")
        self.col_step = _lattice_col_step(chart.n_period)
        cs, rs = self.col_step, self.row_step
        self.c0 = float(chart.pad_px)
        self.r0 = -3.0 * rs
        lc = self.c0 + cs * np.arange(chart.n_period // cs)
        lr = self.r0 + rs * np.arange(int(np.ceil((chart.n_rows + 6 * rs) / rs)) + 1)
        cc, rr = np.meshgrid(lc, lr)
        xy, ok = view.project(chart.points(cc.ravel(), rr.ravel()))
        w, h = view.image_size
        ok = ok & np.all(np.isfinite(xy), axis=1)
        ok &= (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        ok = ok.reshape(cc.shape)
        if not ok.any():
            raise DegenerateInputError("the view sees none of the chart's cylinder; check the "
                                       "sample radius and axial range against the calibration")
        # fill unseen nodes with the nearest seen one (the spline prefilter is global), then
        # mark every node whose 4 x 4 support holds an unseen node
        near = ndimage.distance_transform_edt(~ok, return_distances=False, return_indices=True)
        coef = []
        for comp in (xy[:, 0], xy[:, 1]):
            v = comp.reshape(cc.shape)[tuple(near)]
            v = ndimage.spline_filter1d(v, order=3, axis=1, mode="grid-wrap")
            coef.append(np.ascontiguousarray(ndimage.spline_filter1d(v, order=3, axis=0,
                                                                     mode="mirror")))
        self.coef_x, self.coef_y = coef
        self.seen = ok
        # node (a, b): the support rows a..a+3, columns b..b+3 (around the turn) are all seen
        wrapped = np.concatenate([ok, ok[:, :3]], axis=1)
        self._support_seen = np.ascontiguousarray(
            np.lib.stride_tricks.sliding_window_view(wrapped, (4, 4)).all(axis=(2, 3)))
        self.image_size = (int(w), int(h))

    def __call__(self, cols, rows) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of chart positions (N,), (N,) (fractional), and their validity (N,)."""
        cols = np.ravel(np.asarray(cols, float))
        rows = np.ravel(np.asarray(rows, float))
        finite = np.isfinite(cols) & np.isfinite(rows)
        tc = (np.where(finite, cols, self.c0) - self.c0) / self.col_step
        tr = (np.where(finite, rows, 0.0) - self.r0) / self.row_step
        fc, fr = np.floor(tc).astype(np.int64), np.floor(tr).astype(np.int64)
        nr, nc = self.coef_x.shape
        valid = finite & (fr >= 1) & (fr + 2 < nr)
        frc = np.clip(fr, 1, nr - 3)
        first_c = np.mod(fc - 1, nc)
        valid &= self._support_seen[frc - 1, first_c]
        wr, wc = _cubic_weights(tr), _cubic_weights(tc)
        x = np.zeros(len(cols))
        y = np.zeros(len(cols))
        for p in range(4):
            r = frc - 1 + p
            for q in range(4):
                c = np.mod(fc - 1 + q, nc)
                w = wr[p] * wc[q]
                x += w * self.coef_x[r, c]
                y += w * self.coef_y[r, c]
        xy = np.column_stack([x, y])
        xy[~valid] = np.nan
        return xy, valid

    def footprint_px(self) -> tuple[np.ndarray, float]:
        """Image length (px) of one chart pixel: along the columns per row (rows,) (the
        largest over the row) and along the rows (the largest anywhere)."""
        rows, cols = self.chart.shape
        cc, rr = np.meshgrid(np.linspace(0, cols - 1, 48), np.arange(rows, dtype=float))
        c, r = cc.ravel(), rr.ravel()
        p0, ok0 = self(c, r)
        pc, okc = self(c + 0.5, r)
        pr, okr = self(c, r + 0.5)
        dc = np.where(ok0 & okc, 2 * np.linalg.norm(pc - p0, axis=1), 0.0).reshape(cc.shape)
        dr = np.where(ok0 & okr, 2 * np.linalg.norm(pr - p0, axis=1), 0.0)
        if not dr.any():
            raise DegenerateInputError("the view sees too little of the chart's cylinder")
        return dc.max(axis=1), float(dr.max())


@dataclass(frozen=True, eq=False)
class ChartImage:
    """One view's image on the chart: ``values`` (rows, cols) float64 (grey levels of the
    source image, 0 where invalid) and ``valid`` (rows, cols) bool; ``samples`` = sub-samples
    averaged per chart pixel (along the columns, along the rows)."""

    values: np.ndarray
    valid: np.ndarray
    samples: tuple[int, int]


def image_coefficients(image) -> np.ndarray:
    """Padded cubic B-spline coefficients of a grey image, for :func:`unwrap`."""
    img = np.asarray(image, np.float64)
    if img.ndim != 2:
        raise InputError(f"unwrap needs a 2-D grey image; got shape {img.shape}")
    return spline_coefficients(img, 3)


def sample_counts(chart_map: ChartMap, samples_per_px: float = 1.0) -> tuple[np.ndarray, int]:
    """Sub-samples per chart pixel for :func:`unwrap`: along the columns per row (rows,) int and
    along the rows, ``samples_per_px`` x the footprint (:meth:`ChartMap.footprint_px`) rounded
    to the nearest integer, at least 1."""
    fc, fr = chart_map.footprint_px()
    n_c = np.maximum(1, np.ceil(samples_per_px * fc - 0.5)).astype(np.int64)
    return n_c, max(1, int(math.ceil(samples_per_px * fr - 0.5)))


def unwrap(image, chart_map: ChartMap, *, samples_per_px: float = 1.0,
           coefficients: np.ndarray | None = None, counts=None) -> ChartImage:
    """Resample ``image`` (in the view's pixels) onto ``chart_map``'s chart.

    Each chart pixel is the mean of the cubic-spline interpolated image at ``n_c x n_r``
    sub-positions spread evenly over the pixel (:func:`sample_counts`): a box filter of the
    chart pixel's size, which removes what the chart cannot sample. ``coefficients``:
    :func:`image_coefficients` of ``image``; ``counts``: :func:`sample_counts` (computed when
    not given).
    """
    coef = image_coefficients(image) if coefficients is None else coefficients
    h, w = coef.shape[0] - 2 * PAD, coef.shape[1] - 2 * PAD
    if (w, h) != chart_map.image_size:
        raise InputError(f"image is {w} x {h} px; the chart's view is {chart_map.image_size[0]} "
                         f"x {chart_map.image_size[1]} px")
    n_c, n_r = counts if counts is not None else sample_counts(chart_map, samples_per_px)
    rows, cols = chart_map.chart.shape
    values = np.zeros((rows, cols))
    valid = np.zeros((rows, cols), bool)
    m = chart_map
    _kernels_panorama.unwrap_chart(m.coef_x, m.coef_y, m._support_seen, m.c0, m.r0,
                                   float(m.col_step), float(m.row_step), coef, PAD, w, h,
                                   np.ascontiguousarray(n_c, np.int64), int(n_r), values, valid)
    return ChartImage(values, valid, (int(np.max(n_c)), int(n_r)))
