"""pDIC matching on the sample's surface chart: the reference grid and one state's matches.

The four cameras' images are resampled onto one chart of the nominal cylinder about the calibrated
mirror axis (:mod:`panodic.morph.panorama`): arc length by axial position, one chart pixel the
length of one image pixel along the axis (``chart_pixel_px``), a turn padded by half a subset on
either side. On the chart an airbrushed (isotropic) speckle is isotropic again, and the views and
states differ by small smooth displacements. The reference grid is a regular lattice of the
reference camera's chart (``step_px`` around x ``step_px`` along, one turn, inside the sample's
axial extent less half a subset); each target chart (the other cameras of the reference state,
every camera of the other states) is matched to it by field-guided subset DIC
(:func:`panodic.morph.guided.match_guided`: SIFT start matches, a stiff field periodic around the
turn, IC-GN started from the field, reverse correlation, a second round from the refitted field),
and the matched chart positions are mapped back to image pixels by the same chart map that made
the chart. Triangulation and the 3-D checks then work on those pixels' rays
(:mod:`panodic.pipelines.conical_checks`).

Why the chart and guided DIC, measured on the conical twin at 0.3 x the sensor with airbrushed
speckle, states reference / 10 % inflation / rigid shift, DLT, no 3-D checks
(``benchmarks/conical_matching.py``, the README's conical section):

=====================  ==========  ==============  ===========  ============
strategy               valid (%)   shape RMS (um)  max (um)     displ. (um)
=====================  ==========  ==============  ===========  ============
MIM, image annulus     8.9-23.7    18-26           179-244      23-26
MIM, chart             100         5.2-12.4        27-117       7.7-13.9
guided DIC, chart      100         3.8-4.3         11-15        1.2-2.2
the same, no box filt  100         4.1-4.8         14-21        3.5-3.6
=====================  ==========  ==============  ===========  ============

Square subsets in the image see the streaks as almost featureless along the circumference (the
image-annulus MIM fails there); on the chart every strategy matches the whole grid, and
correlating the target chart itself (one interpolation fewer than a morphed image) is the most
accurate. Point-sampling the chart instead of averaging each chart pixel's 10-30 image pixels
around the circumference aliases the image noise and the speckle's fine structure into it and
triples the displacement error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panodic.dic import DICSettings
from panodic.errors import ConfigError, DegenerateInputError
from panodic.morph.guided import match_guided
from panodic.morph.mim import MorphSettings, ReferenceFeatures, reference_features
from panodic.morph.panorama import ChartMap, SurfaceChart, sample_counts, unwrap

__all__ = ["ChartGrid", "chart_grid", "chart_images", "match_charts", "chart_settings"]

#: Axial growth of the target charts' band beyond the sample's extent, each side (fraction of
#: its length): room for axial stretch and motion; clipped to the mirror's band.
TARGET_GROWTH = 0.15
#: Largest motion around the turn a match may have at the turn's ends (fraction of a turn):
#: the chart repeats this much of the turn (+ half a subset + the DIC's border) on either side.
MAX_TURN_SHIFT = 0.1


@dataclass(frozen=True, eq=False)
class ChartGrid:
    """The reference grid on the chart, prepared once per run (pickles with the runner).

    chart : SurfaceChart ; maps : per camera ChartMap (measuring views, common handedness) ;
    counts : per camera unwrap sample counts ; roi : (rows, cols) bool, the reference chart's
    sample region (the chart itself covers the targets' band, grown axially) ;
    cr : (N, 2) chart (col, row) of the grid points ; shape : (n_axial, n_around) lattice ;
    index : (N,) flat lattice index of each point ; xy : (N, 2) px, the points in the reference
    camera's image ; reference : (rows, cols) the reference chart ; features : its SIFT features.
    """

    chart: SurfaceChart
    maps: tuple
    counts: tuple
    roi: np.ndarray
    cr: np.ndarray
    shape: tuple[int, int]
    index: np.ndarray
    xy: np.ndarray
    reference: np.ndarray
    features: ReferenceFeatures
    step_px: int

    @property
    def theta(self) -> np.ndarray:
        """Azimuth (rad) of every grid point about the mirror axis."""
        return self.chart.theta(self.cr[:, 0])


def chart_settings(settings) -> MorphSettings:
    """The guided-DIC options of a :class:`~panodic.pipelines.conical.ConicalSettings` on a
    chart whose turn starts at column ``pad``: the stiff field's control points are
    ``settings.control_points`` = (along the axis, around), periodic around."""
    s = settings
    dic = DICSettings(subset_size_px=s.subset_size_px, order=s.dic_order,
                      reverse_check_px=s.reverse_check_px, zncc_min=s.zncc_min, seed="none")
    n_axial, n_around = (int(v) for v in s.control_points)
    return MorphSettings(dic=dic, control_points=(n_around, n_axial),
                         max_residual_px=s.max_residual_px, sift_max_width_px=100000)


def _chart(views, cone, settings, mirror_band):
    """The chart: pixel = ``chart_pixel_px`` image px along the axis at mid-sample."""
    s = settings
    z0, z1 = s.sample_z_range_mm
    lo, hi = mirror_band
    if z0 < lo or z1 > hi:
        raise ConfigError(f"rig.sample_z_range_mm {list(s.sample_z_range_mm)} reaches beyond the "
                          f"mirror's band ({lo:g} to {hi:g} mm above the apex): give the part "
                          "of the sample the mirror shows")
    grow = TARGET_GROWTH * (z1 - z0)
    zc = (max(z0 - grow, lo), min(z1 + grow, hi))
    mid = 0.5 * (z0 + z1)
    probe = SurfaceChart.around(cone, s.sample_radius_mm, (mid - 0.05, mid + 0.05), 0.01,
                                pad_px=0)
    m = ChartMap(views[0], probe, 1)
    a, ok_a = m(np.full(8, 0.5 * probe.n_period), np.full(8, 1.0))
    b, ok_b = m(np.full(8, 0.5 * probe.n_period), np.full(8, 2.0))
    if not (ok_a.all() and ok_b.all()):
        raise DegenerateInputError("the reference camera does not see the middle of the sample "
                                   "through the mirror; check rig.sample_z_range_mm and "
                                   "rig.sample_radius_mm against the calibration")
    mm_per_px = probe.pixel_mm / float(np.linalg.norm(b[0] - a[0]))
    pixel = s.chart_pixel_px * mm_per_px
    n_turn = 2 * math.pi * s.sample_radius_mm / pixel
    pad = s.subset_size_px // 2 + 4 + int(math.ceil(MAX_TURN_SHIFT * n_turn))
    return SurfaceChart.around(cone, s.sample_radius_mm, zc, pixel, pad_px=pad,
                               period_multiple=s.step_px)


def _mask_on_chart(mask, cmap: ChartMap) -> np.ndarray:
    """A (H, W) image mask sampled at the chart's pixels (nearest; False where unseen)."""
    rows, cols = cmap.chart.shape
    rr, cc = np.mgrid[0:rows, 0:cols]
    xy, ok = cmap(cc.ravel(), rr.ravel())
    out = np.zeros(rows * cols, bool)
    ix = np.rint(np.where(ok, xy[:, 0], 0)).astype(int)
    iy = np.rint(np.where(ok, xy[:, 1], 0)).astype(int)
    h, w = mask.shape
    ok &= (ix >= 0) & (iy >= 0) & (ix < w) & (iy < h)
    out[ok] = np.asarray(mask, bool)[iy[ok], ix[ok]]
    return out.reshape(rows, cols)


def chart_grid(ref_img, views, cone, settings, *, mask=None, use_auto: bool = True) -> ChartGrid:
    """The chart, the maps of the 4 ``views`` and the grid of the reference image ``ref_img``
    (camera 1 of ``views``, reference state, common handedness).

    A grid point needs its whole subset in the sample region (the chart inside
    ``sample_z_range_mm``). ``mask`` (H, W) bool in that image, the user's ROI: with
    ``use_auto`` it keeps the grid points whose centre it holds (their subsets still see the
    sample region around); without, it replaces the sample region.
    """
    s = settings
    lo, hi = cone.h_range
    chart = _chart(views, cone, s, (lo if np.isfinite(lo) else 0.0,
                                    hi if np.isfinite(hi) else np.inf))
    maps = tuple(ChartMap(v, chart) for v in views)
    counts = tuple(sample_counts(m) for m in maps)
    ref = unwrap(ref_img, maps[0], counts=counts[0])
    z = chart.z(np.arange(chart.n_rows))
    z0, z1 = s.sample_z_range_mm
    roi = ref.valid & ((z >= z0) & (z <= z1))[:, None]
    user = None if mask is None else _mask_on_chart(mask, maps[0])
    if user is not None and not use_auto:
        roi = user & ref.valid
    half = s.subset_size_px // 2
    rows = np.flatnonzero((z >= z0 + half * chart.pixel_mm) & (z <= z1 - half * chart.pixel_mm))
    if rows.size == 0:
        raise ConfigError(f"rig.sample_z_range_mm {list(s.sample_z_range_mm)} is shorter than "
                          f"one subset ({s.subset_size_px} chart px of {chart.pixel_mm:.4f} mm)")
    step = s.step_px
    grow = np.arange(rows[0], rows[-1] + 1, step)
    gcol = np.arange(chart.pad_px, chart.pad_px + chart.n_period, step)
    gc, gr = np.meshgrid(gcol, grow)
    cr = np.column_stack([gc.ravel(), gr.ravel()]).astype(float)
    index = np.arange(len(cr))
    # a grid point needs its whole subset in the sample region
    from panodic.dic.grid import roi_coverage

    keep = roi_coverage(roi, cr, half) >= 1.0 - 1e-12
    if user is not None and use_auto:
        keep &= user[cr[:, 1].astype(int), cr[:, 0].astype(int)]
    xy, seen = maps[0](cr[:, 0], cr[:, 1])
    keep &= seen
    if keep.sum() < 50:
        raise ConfigError(f"only {int(keep.sum())} grid points fit the sample region; check "
                          "rig.sample_z_range_mm, the ROI mask, or use a smaller subset / step")
    morph = chart_settings(s)
    feats = reference_features(ref.values, roi=roi, settings=_periodic(morph, chart))
    return ChartGrid(chart, maps, counts, roi, cr[keep], (len(grow), len(gcol)),
                     index[keep], xy[keep], ref.values, feats, step)


def _periodic(morph: MorphSettings, chart: SurfaceChart) -> MorphSettings:
    from dataclasses import replace

    return replace(morph, periodic_x_px=(chart.pad_px - 0.5, float(chart.n_period)))


def chart_images(images, grid: ChartGrid, skip=()) -> dict:
    """The 4 images (common handedness) on the chart: {camera: ChartImage}, without ``skip``."""
    return {k: unwrap(im, grid.maps[k], counts=grid.counts[k])
            for k, im in enumerate(images) if k not in skip}


def match_charts(charts: dict, grid: ChartGrid, settings, what=("state", "reference")) -> dict:
    """Match the reference grid into each chart of ``charts`` ({camera: ChartImage}).

    Returns {camera: (xy (N, 2) px in that camera's image, valid (N,), Correspondence)}.
    """
    morph = _periodic(chart_settings(settings), grid.chart)
    out = {}
    for k, ch in charts.items():
        try:
            c = match_guided(grid.reference, ch.values, grid.cr, roi=grid.roi,
                             roi_target=ch.valid, settings=morph,
                             reference_features=grid.features, rounds=settings.mim_iterations)
        except DegenerateInputError as exc:
            raise DegenerateInputError(
                f"state {what[0]!r}, camera {k + 1} vs camera 1 of {what[1]!r}: {exc}; also "
                "check the camera order, alignment and image handedness") from None
        col = grid.chart.wrap_cols(c.xy_target[:, 0])
        xy, seen = grid.maps[k](col, c.xy_target[:, 1])
        out[k] = (xy, c.valid & seen, c)
    return out


def angular_step_rad(grid: ChartGrid) -> float:
    """Azimuth between neighbouring grid columns (rad)."""
    return 2 * math.pi * grid.step_px / grid.chart.n_period
