"""The 4-camera conical-mirror pDIC pipeline: images to shape and strain (METHODS §5, §7, §10).

Stages, per run:

1. **Calibration** (:func:`calibrate_cameras`): one cone-dot image per camera -> DLT per camera,
   the mirror known in the DLT frame (``panodic.calib.cone``); optionally the exact model.
2. **Handedness**: images seen through an odd number of plane mirrors are flipped in x, so all
   four cameras share one handedness before SIFT and DIC.
3. **Chart** (``conical_chart``): every image is resampled onto the nominal cylinder's surface
   chart (arc length x axial position, isotropic: an airbrushed speckle is round there again;
   ``morph.panorama``). The **grid** is a lattice of the reference camera's chart inside the
   sample's axial extent (``sample_z_range_mm``, the ligatures), one whole turn.
4. **Matching**: field-guided subset DIC (``morph.guided``) from the reference chart to the
   other cameras' charts of the same state and to all four of every other state, each directly
   from the reference; matches map back to image pixels through the same chart maps.
5. **Checked multi-parallax triangulation** (``conical_checks``): joint least squares over every
   camera that matched a point (``recon.triangulate_rays``), inconsistent rays dropped by a ray
   gate, points inconsistent with their grid neighbours (radius; displacement in deformed states)
   rejected, each with a :class:`~panodic.io.result_fields.PointStatus`; the pairwise
   comparison uses, per point, whichever pair (1-3 or 2-4) has the larger ray angle.
6. **Per state**: point cloud with quality, unwrapped radius map (angle x axial position) about
   the reference axis, displacements from the reference, circumferential coverage (gaps named);
   **mesh** = lattice triangles of the chart grid, closed around the turn, **strain** by the
   surface module: smoothed over ``gauge_length_mm`` (default) and per triangle.

The digital twin, its in-memory runs, scoring and demo are in :mod:`panodic.twin`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic.dic import Status
from panodic.errors import ImageError, InputError
from panodic.io.result_fields import PointStatus
from panodic.morph.handedness import normalize_handedness
from panodic.pipelines.conical_chart import ChartGrid, chart_grid, chart_images, match_charts
from panodic.pipelines.conical_checks import checked_triangulation, coverage, neighbour_outliers
from panodic.pipelines.conical_io import as_four_images, calibrate_cameras
from panodic.recon.triangulate import triangulate_rays
from panodic.surface.mesh import lattice_triangles

__all__ = ["ConicalSettings", "calibrate_cameras", "reference_grid", "measure_state",
           "checked_cloud", "check_displacements", "grid_triangles", "grid_coverage",
           "normalised_images", "triangulate_multiparallax"]

PAIRS = ((0, 2), (1, 3))  # cameras 1-3 and 2-4 (0-based)


def _odd(v: float, lo: int) -> int:
    n = max(lo, int(round(v)))
    return n if n % 2 else n + 1


@dataclass(frozen=True)
class ConicalSettings:
    """Options of a pDIC run. Sizes are in *chart* pixels: one chart pixel is
    ``chart_pixel_px`` image pixels along the sample's axis (and the same length around it; see
    :mod:`panodic.pipelines.conical_chart`).

    ``sample_z_range_mm`` / ``sample_radius_mm``: nominal sample extent along the cone axis and
    radius (the ligature positions, the chart's cylinder); any range inside the mirror's band.
    ``control_points`` = (along the axis, around): the stiff start field; ``mim_iterations``:
    rounds of the guided DIC (each retries the points that failed from the refitted field).
    ``model``: "dlt" (paper: water absorbed by the DLT) or "exact" (refraction at the water
    surface + cone reflection). ``gauge_length_mm``: smoothing window of the default strain.
    ``gap_sd`` / ``neighbour_sd``: limits of the ray gate and the neighbour test in robust SDs
    (``conical_checks``).
    """

    sample_z_range_mm: tuple[float, float] = (4.0, 10.0)
    sample_radius_mm: float = 0.5
    subset_size_px: int = 21
    step_px: int = 2
    dic_order: int = 2
    reverse_check_px: float = 0.1
    zncc_min: float = 0.9
    control_points: tuple[int, int] = (10, 24)
    mim_iterations: int = 3
    mim_max_residual_px: float | None = None
    model: str = "dlt"
    gauge_length_mm: float = 0.3
    min_rays: int = 2
    radius_map_bins: tuple[int, int] = (72, 24)
    chart_pixel_px: float = 1.0
    gap_sd: float = 6.0
    neighbour_sd: float = 6.0

    def __post_init__(self):
        if self.model not in ("dlt", "exact"):
            raise InputError(f"model must be 'dlt' or 'exact'; got {self.model!r}")
        z0, z1 = self.sample_z_range_mm
        if not z1 > z0:
            raise InputError(f"sample_z_range_mm must be increasing; got {self.sample_z_range_mm}")
        if not self.chart_pixel_px > 0:
            raise InputError(f"chart_pixel_px must be positive; got {self.chart_pixel_px}")

    @classmethod
    def for_scale(cls, scale: float, **overrides) -> ConicalSettings:
        """Defaults for images at ``scale`` x the full 3264 x 2448 px sensor."""
        s = float(scale)
        base = {"subset_size_px": _odd(21 * s, 15), "step_px": max(1, int(round(2 * s)))}
        base.update(overrides)
        return cls(**base)

    @property
    def max_residual_px(self) -> float:
        """Largest distance of a match from the refitted start field (default max(2, subset /
        8) chart px)."""
        if self.mim_max_residual_px is not None:
            return float(self.mim_max_residual_px)
        return max(2.0, self.subset_size_px / 8.0)


# ---------------------------------------------------------------------------------- pipeline
def normalised_images(images, calibrations, what):
    """The 4 images (arrays or paths, sensor handedness) in the common handedness, size-checked."""
    imgs, _ = as_four_images(images, None, what)
    size = tuple(calibrations[0].camera.image_size)
    for k, im in enumerate(imgs):
        if im.shape[:2][::-1] != size:
            raise ImageError(f"{what}, camera {k + 1}: image is {im.shape[1]} x {im.shape[0]} "
                             f"px, the calibration {size[0]} x {size[1]} px")
    pairs = zip(imgs, calibrations, strict=True)
    return [normalize_handedness(im, cal.flipped) for im, cal in pairs]


def triangulate_multiparallax(views, xy_list, ok_list, min_rays: int = 2):
    """Joint least-squares points of the 4 cameras' reflected rays, and the pairwise comparison.

    ``xy_list[k]`` (N, 2) px in camera k's view (common handedness), ``ok_list[k]`` (N,) bool.
    Returns ``(Triangulation, pair_points (N, 3), pair_used (N,), pair_each (2, N, 3))``: the
    better pair per point (larger ray angle; 0 = cameras 1-3, 1 = 2-4, -1 = none) and each pair
    alone.
    """
    bundles = []
    for view, xy, ok in zip(views, xy_list, ok_list, strict=True):
        ok = np.asarray(ok, bool) & np.all(np.isfinite(xy), axis=1)
        b = view.rays(np.where(ok[:, None], xy, 0.0))
        bundles.append(b.with_valid(b.valid & ok))
    multi = triangulate_rays(bundles, min_rays=min_rays)
    n = len(multi)
    pair_pts = np.full((n, 3), np.nan)
    used = np.full(n, -1, np.int8)
    best = np.full(n, -1.0)
    each = np.full((len(PAIRS), n, 3), np.nan)
    for j, (a, b) in enumerate(PAIRS):
        both = bundles[a].valid & bundles[b].valid
        ang = np.arccos(np.clip(np.einsum("ij,ij->i", bundles[a].directions,
                                          bundles[b].directions), -1, 1))
        tri = triangulate_rays([bundles[a], bundles[b]])
        take = both & tri.valid & (ang > best)
        pair_pts[take], used[take], best[take] = tri.points[take], j, ang[take]
        each[j][both & tri.valid] = tri.points[both & tri.valid]
    return multi, pair_pts, used, each


def _reason_counts(status) -> dict:
    vals, counts = np.unique(status, return_counts=True)
    return {Status(int(v)).name: int(c) for v, c in zip(vals, counts, strict=True)
            if v != Status.CONVERGED}


def reference_grid(ref_img, views, cone, settings: ConicalSettings, *, mask=None,
                   use_auto: bool = True) -> ChartGrid:
    """The chart, the 4 views' chart maps and the grid of the reference camera's reference image
    ``ref_img`` (common handedness; ``views[0]`` is its view); ``cone`` the calibrated mirror.
    ``mask`` (H, W) bool in that image: the user's ROI, restricting the sample region
    (``use_auto``) or replacing it. See :func:`panodic.pipelines.conical_chart.chart_grid`."""
    return chart_grid(ref_img, views, cone, settings, mask=mask, use_auto=use_auto)


def _radius_about(points, cone) -> np.ndarray:
    rel = np.asarray(points, float) - np.asarray(cone.apex)
    a = np.asarray(cone.axis)
    return np.linalg.norm(rel - (rel @ a)[:, None] * a, axis=1)


def checked_cloud(views, cone, grid: ChartGrid, xy_list, ok_list,
                  settings: ConicalSettings) -> dict:
    """The checked triangulation of one state's matched pixels (4 lists of (N, 2) px and (N,)
    bool, common handedness): ray gate, then the radius neighbour test
    (:mod:`~panodic.pipelines.conical_checks`). Returns arrays ``points`` (NaN where rejected),
    ``valid``, ``status`` (PointStatus), ``ray_gap_mm``, ``conditioning``, ``n_rays``,
    ``rays_dropped`` and ``ray_gate_mm`` (the gate's limit)."""
    s = settings
    tri, status, dropped, gate = checked_triangulation(views, xy_list, ok_list,
                                                       min_rays=s.min_rays, gap_sd=s.gap_sd)
    valid = status == PointStatus.MEASURED
    radius = _radius_about(np.where(valid[:, None], tri.points, 0.0), cone)
    odd = neighbour_outliers(radius[:, None], grid.shape, grid.index, valid, floor=gate,
                             k_sd=s.neighbour_sd)
    status[odd] = PointStatus.NEIGHBOURS
    valid = status == PointStatus.MEASURED
    return {
        "points": np.where(valid[:, None], tri.points, np.nan),
        "valid": valid,
        "status": status.astype(np.int8),
        "ray_gap_mm": np.where(valid, tri.max_ray_distance_mm, np.nan),
        "conditioning": tri.conditioning,
        "n_rays": tri.n_rays,
        "rays_dropped": dropped,
        "ray_gate_mm": np.array(gate),
    }


def measure_state(images, grid: ChartGrid, views, cone, settings: ConicalSettings, *,
                  reference: bool, what=("state", "reference")) -> dict:
    """One state's checked cloud from its 4 images (common handedness).

    ``reference``: the reference state (the reference camera's pixels are the grid itself).
    Returns :func:`checked_cloud`'s arrays and ``xy_per_camera`` (4, N, 2),
    ``matched_per_camera`` (4, N), ``match_status`` (4, N) dic.Status (0 for the grid itself),
    ``zncc_per_camera`` (4, N) the ZNCC of each match on the chart (1 for the grid itself, NaN
    where not matched).
    """
    n = len(grid.cr)
    charts = chart_images(images, grid, skip=(0,) if reference else ())
    matches = match_charts(charts, grid, settings, what)
    xy = [matches[k][0] if k in matches else grid.xy for k in range(4)]
    ok = [matches[k][1] if k in matches else np.ones(n, bool) for k in range(4)]
    mstat = [matches[k][2].status if k in matches else np.zeros(n, np.int8) for k in range(4)]
    zncc = [np.where(ok[k], matches[k][2].zncc, np.nan) if k in matches else np.ones(n)
            for k in range(4)]
    out = checked_cloud(views, cone, grid, xy, ok, settings)
    out.update({
        "xy_per_camera": np.stack([np.asarray(v, float) for v in xy]),
        "matched_per_camera": np.stack([np.asarray(v, bool) for v in ok]),
        "match_status": np.stack([np.asarray(v, np.int8) for v in mstat]),
        "zncc_per_camera": np.stack([np.asarray(v, float) for v in zncc]),
    })
    return out


def check_displacements(ref_points, points, status, grid: ChartGrid, k_sd: float,
                        floor_mm: float):
    """``status`` with NEIGHBOURS where a deformed state's displacement from the reference
    departs from its grid neighbours' (``conical_checks.neighbour_outliers``, never by less than
    ``floor_mm``: the state's ray gate); a copy."""
    st = np.array(status, np.int8, copy=True)
    both = (st == PointStatus.MEASURED) & np.all(np.isfinite(ref_points), axis=1)
    odd = neighbour_outliers(np.asarray(points) - np.asarray(ref_points), grid.shape,
                             grid.index, both, floor=floor_mm, k_sd=k_sd)
    st[odd] = PointStatus.NEIGHBOURS
    return st


def grid_triangles(grid_shape, grid_index, valid) -> np.ndarray:
    """Lattice triangles (T, 3) of the chart grid's points whose corners are all ``valid``,
    closed around the turn (the last column joins the first); normals point away from the axis
    (columns run with the azimuth, rows up the axis)."""
    rows, cols = grid_shape
    full = np.zeros(rows * cols, bool)
    full[grid_index] = valid
    lookup = np.full(full.size, -1, np.int64)
    lookup[grid_index] = np.arange(len(grid_index))
    tri = lattice_triangles((rows, cols), full, periodic_cols=True)
    return lookup[tri][:, [0, 2, 1]]


def grid_coverage(grid: ChartGrid, valid) -> dict:
    """:func:`panodic.pipelines.conical_checks.coverage` of the chart grid's columns."""
    cols = grid.shape[1]
    column = np.asarray(grid.index) % cols
    return coverage(grid.theta, valid, column, cols)
