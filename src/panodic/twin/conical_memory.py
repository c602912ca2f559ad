"""The conical pDIC measured in memory from rendered images (twin experiments and their tests).

:func:`run_conical` wires the measurement stages of :mod:`panodic.pipelines.conical` on a dict of
images and in-memory calibrations, without files (the runner of ``panodic run`` is
:class:`panodic.pipelines.run_conical.ConicalRunner`); :func:`reconstruct` triangulates the
same matches again with another camera model. ``load_images`` reads a ``panodic synth
conical`` folder.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass, field, replace

import numpy as np

from panodic.errors import ImageError, InputError
from panodic.io.result_fields import PointStatus
from panodic.pipelines.conical import (
    ConicalSettings,
    _reason_counts,
    check_displacements,
    checked_cloud,
    grid_coverage,
    grid_triangles,
    measure_state,
    normalised_images,
    reference_grid,
    triangulate_multiparallax,
)
from panodic.pipelines.conical_chart import ChartGrid
from panodic.pipelines.conical_checks import status_counts
from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder
from panodic.surface.smoothing import smoothed_strain
from panodic.surface.strain import triangle_strain

__all__ = ["StateCloud", "ConicalResult", "run_conical", "reconstruct", "load_images"]


# ---------------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class StateCloud:
    """One state: multi-parallax points with quality, the pairwise comparison and the maps.

    points (N, 3) mm, NaN where invalid; valid (N,); status (N,) PointStatus; ray_gap_mm =
    largest point-ray distance; conditioning = smallest eigenvalue of the normal matrix; n_rays;
    pair_points (N, 3) from the better pair (1-3 or 2-4), pair_used (N,) 0 = 1-3, 1 = 2-4, -1
    none; pair_each_points (2, N, 3) from pair 1-3 alone and from pair 2-4 alone; displacement
    (N, 3) mm from the reference state; radius / angle / axial (N,) about the reference axis;
    radius_map (n_angle, n_axial) mean radius per bin (mm) with bin edges angle_edges,
    axial_edges; coverage: :func:`panodic.pipelines.conical_checks.coverage`.
    """

    name: str
    points: np.ndarray
    valid: np.ndarray
    ray_gap_mm: np.ndarray
    conditioning: np.ndarray
    n_rays: np.ndarray
    pair_points: np.ndarray
    pair_used: np.ndarray
    pair_each_points: np.ndarray | None = None
    status: np.ndarray | None = None
    displacement: np.ndarray | None = None
    radius: np.ndarray | None = None
    angle: np.ndarray | None = None
    axial: np.ndarray | None = None
    radius_map: np.ndarray | None = None
    angle_edges: np.ndarray | None = None
    axial_edges: np.ndarray | None = None
    strain: object = None
    triangle_strain: object = None
    coverage: dict | None = None

    @property
    def n_valid(self) -> int:
        return int(self.valid.sum())


@dataclass(frozen=True, eq=False)
class ConicalResult:
    """A pDIC run: grid, correspondences, per-state clouds, mesh, axis, timings and rejections.

    ``grid``: the :class:`~panodic.pipelines.conical_chart.ChartGrid`; ``grid_xy`` (N, 2) its
    points in the reference camera's image; ``correspondences`` {(state, camera): pixels (N, 2),
    matched (N,)}.
    """

    settings: ConicalSettings
    grid: ChartGrid
    grid_xy: np.ndarray
    grid_shape: tuple[int, int]
    grid_index: np.ndarray
    correspondences: dict
    states: dict
    triangles: np.ndarray
    axis: object
    rejected: dict
    timings: dict = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return int(len(self.grid_xy))



def run_conical(state_images: dict, calibrations, *, settings: ConicalSettings | None = None,
                reference: str | None = None, progress=None) -> ConicalResult:
    """Run the pDIC pipeline on ``state_images`` = {state: 4 images or paths (sensor handedness)}.

    ``calibrations``: the 4 :class:`~panodic.calib.cone.ConeCalibration` (see
    :func:`calibrate_cameras`). ``reference``: the reference state (default: the first).
    """
    s = settings or ConicalSettings()
    say = progress or (lambda msg: None)
    if len(calibrations) != 4:
        raise InputError(f"need 4 camera calibrations; got {len(calibrations)}")
    for k, cal in enumerate(calibrations):
        if cal.index != k:
            raise InputError(f"calibration {k + 1} belongs to camera {cal.index + 1} "
                             f"({cal.source}); pass them in camera order 1..4")
    names = list(state_images)
    if not names:
        raise InputError("no states given")
    ref_name = reference or names[0]
    if ref_name not in state_images:
        raise InputError(f"reference state {ref_name!r} is not among {names}")
    names = [ref_name] + [n for n in names if n != ref_name]
    timings = {}
    t0 = time.perf_counter()
    cone = calibrations[0].cone
    views = [cal.view(s.model) for cal in calibrations]
    imgs = {n: normalised_images(state_images[n], calibrations, f"state {n!r}") for n in names}
    grid = reference_grid(imgs[ref_name][0], views, cone, s)
    timings["setup_s"] = time.perf_counter() - t0
    say(f"{len(grid.cr)} grid points on the reference camera's chart")
    corr, per_target = {}, {}
    t1 = time.perf_counter()
    for n in names:
        m = measure_state(imgs[n], grid, views, cone, s, reference=n == ref_name,
                          what=(n, ref_name))
        for k in range(4):
            if n == ref_name and k == 0:
                continue
            corr[(n, k)] = (m["xy_per_camera"][k], m["matched_per_camera"][k])
            per_target[f"{n}/cam{k + 1}"] = _reason_counts(m["match_status"][k])
            say(f"{n} cam{k + 1}: {int(m['matched_per_camera'][k].sum())}/{len(grid.cr)} "
                "matched")
    timings["mim_s"] = time.perf_counter() - t1
    rejected = {"n_points": int(len(grid.cr)), "per_target": per_target}
    result = ConicalResult(s, grid, grid.xy, grid.shape, grid.index, corr, {},
                           np.zeros((0, 3), np.int64), None, rejected, timings)
    result = reconstruct(result, calibrations, reference=ref_name, names=names)
    result.timings["total_s"] = time.perf_counter() - t0
    result.timings["seconds_per_state"] = result.timings["total_s"] / len(names)
    return result


def reconstruct(result: ConicalResult, calibrations, *, model: str | None = None,
                reference: str | None = None, names=None) -> ConicalResult:
    """Triangulate (with the checks), map and mesh the correspondences of ``result`` (again)
    with ``model``. Re-running with ``model="exact"`` compares the two camera models on the same
    matches."""
    s = result.settings if model is None else replace(result.settings, model=model)
    views = [cal.view(s.model) for cal in calibrations]
    cone = calibrations[0].cone
    grid, pts, corr = result.grid, result.grid_xy, result.correspondences
    if names is None:
        names = list(result.states)
    ref_name = reference or names[0]
    timings = result.timings
    t2 = time.perf_counter()
    clouds = {}
    n = len(pts)
    for name in names:
        xy = [corr[(name, k)][0] if (name, k) in corr else pts for k in range(4)]
        ok = [corr[(name, k)][1] if (name, k) in corr else np.ones(n, bool) for k in range(4)]
        c = checked_cloud(views, cone, grid, xy, ok, s)
        status = c["status"]
        if name != ref_name:
            status = check_displacements(clouds[ref_name].points, c["points"], status, grid,
                                         s.neighbour_sd, float(c["ray_gate_mm"]))
        valid = status == PointStatus.MEASURED
        _, pair_pts, used, each = triangulate_multiparallax(views, xy, ok, s.min_rays)
        clouds[name] = StateCloud(name, np.where(valid[:, None], c["points"], np.nan), valid,
                                  c["ray_gap_mm"], c["conditioning"], c["n_rays"],
                                  pair_pts, used, each, status=status,
                                  coverage=grid_coverage(grid, valid))
    timings["triangulation_s"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    ref = clouds[ref_name]
    axis = fit_cylinder(ref.points[ref.valid], axis_guess=cone.axis)
    both_all = np.logical_and.reduce([clouds[n].valid for n in names])
    triangles = grid_triangles(result.grid_shape, result.grid_index, both_all)
    for name in names:
        clouds[name] = _state_maps(clouds[name], ref, axis, triangles, s)
    timings["strain_s"] = time.perf_counter() - t3
    rejected = dict(result.rejected)
    rejected["points"] = {name: status_counts(c.status) for name, c in clouds.items()}
    rejected["coverage"] = {name: c.coverage for name, c in clouds.items()}
    return replace(result, settings=s, states=clouds, triangles=triangles, axis=axis,
                   rejected=rejected, timings=dict(timings))


def _state_maps(cloud: StateCloud, ref: StateCloud, axis, triangles, s: ConicalSettings):
    r, psi, z = cylindrical_coordinates(cloud.points, axis.point, axis.axis)
    ok = cloud.valid & np.isfinite(r)
    na, nz = s.radius_map_bins
    a_edges = np.linspace(-math.pi, math.pi, na + 1)
    _, _, z_ref = cylindrical_coordinates(ref.points, axis.point, axis.axis)
    zr = z_ref[ref.valid]
    lo, hi = (np.nanmin(zr), np.nanmax(zr)) if zr.size else (0.0, 1.0)
    z_edges = np.linspace(lo, hi, nz + 1)
    zz = np.where(ok, z, np.nan)
    tot, _, _ = np.histogram2d(psi[ok], zz[ok], bins=[a_edges, z_edges], weights=r[ok])
    cnt, _, _ = np.histogram2d(psi[ok], zz[ok], bins=[a_edges, z_edges])
    with np.errstate(invalid="ignore", divide="ignore"):
        rmap = np.where(cnt > 0, tot / cnt, np.nan)
    disp = cloud.points - ref.points
    both = cloud.valid & ref.valid
    sm = smoothed_strain(ref.points, cloud.points, s.gauge_length_mm, axis=axis, valid=both)
    ts = triangle_strain(np.nan_to_num(ref.points), np.nan_to_num(cloud.points), triangles,
                         axis=axis) if len(triangles) else None
    return replace(cloud, displacement=disp, radius=r, angle=psi, axial=z, radius_map=rmap,
                   angle_edges=a_edges, axial_edges=z_edges, strain=sm, triangle_strain=ts)


def load_images(folder, states=None, calibration: str = "calibration/cone_dots_water"):
    """Read a data set laid out as ``images/<state>/cam<k>.tif`` + ``<calibration>/cam<k>.tif``.

    (the layout of ``panodic synth conical``). Returns ``(calibration paths, {state: paths})``;
    a missing file raises :class:`ImageError` naming the camera and the file.
    """
    root = pathlib.Path(folder)
    img_root = root / "images"
    names = list(states) if states else []
    if not names and img_root.is_dir():
        names = sorted(p.name for p in img_root.iterdir() if p.is_dir())
    if not names:
        raise ImageError(f"no state folders under {img_root}; expected images/<state>/cam1.tif..")
    out = {}
    for s in names:
        paths = [img_root / s / f"cam{k}.tif" for k in range(1, 5)]
        for k, p in enumerate(paths):
            if not p.is_file():
                raise ImageError(f"state {s!r}, camera {k + 1}: image file not found: {p}")
        out[s] = paths
    cal_dir = root / calibration
    if not cal_dir.is_dir():
        cal_dir = root / "calibration" / "cone_dots_air"
    cal = [cal_dir / f"cam{k}.tif" for k in range(1, 5)]
    for k, p in enumerate(cal):
        if not p.is_file():
            raise ImageError(f"calibration, camera {k + 1}: image file not found: {p}")
    return cal, out


