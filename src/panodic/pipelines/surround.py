"""The generic surround rig (n cameras in air on a circle) on the ring machinery, and Fig. 3.

``reconstruct_surround`` runs the same patches / MIM / multi-view triangulation / merge as the
biprism pipeline on n central views. ``usable_angle_demo`` reproduces the paper's Fig. 3 test:
two of four cameras 90° apart at WD 260 mm (f 7.6 mm) look at the 12.7 mm post in air; plain subset
DIC (subset 42 px at full scale, second order) matches them, and the usable angle is the azimuth
range where the triangulated radius is within 0.05 mm of the truth.
"""

from __future__ import annotations

import math

import numpy as np

from panodic.dic.api import correlate
from panodic.dic.settings import DICSettings
from panodic.optics.views import CentralView
from panodic.pipelines.biprism_recon import (
    build_patches,
    grid_in_roi,
    merge_patches,
    ring_order,
    sample_roi,
    triangulate_patches,
)
from panodic.pipelines.biprism_twin import crop_for_points, render_air, sample_outline
from panodic.recon.triangulate import triangulate_views
from panodic.rigs import SurroundRig
from panodic.synth.scenes import make_sample

__all__ = ["reconstruct_surround", "usable_angle", "usable_angle_demo"]


def reconstruct_surround(images, crops, cameras, *, subset_px: int, step_px: int, mim_settings,
                         merge_radius_mm: float, max_ray_mm: float = 0.1):
    """360° cloud of a ring of central (in-air) cameras: ``(patches, triangulations, cloud)``."""
    views = [CentralView(c) for c in cameras]
    rois = [sample_roi(im, subset_px) for im in images]
    ring = ring_order(views)
    patches = build_patches(images, crops, rois, ring, step_px, mim_settings)
    tris = triangulate_patches(patches, views, max_ray_distance_mm=max_ray_mm)
    return patches, tris, merge_patches(tris, merge_radius_mm)


def usable_angle(azimuth_deg, error_mm, ok, *, bin_deg: float = 1.0, tolerance_mm: float = 0.05,
                 min_fraction: float = 0.9) -> tuple[float, float]:
    """(usable angle, measured angle) in degrees.

    A 1° azimuth bin is usable when at least ``min_fraction`` of its points were matched and have
    |radius error| < ``tolerance_mm``; the usable angle is the longest run of usable bins. The
    measured angle is the span of bins holding any point.
    """
    az = np.asarray(azimuth_deg, float)
    edges = np.arange(np.floor(az.min()), np.ceil(az.max()) + bin_deg, bin_deg)
    idx = np.digitize(az, edges) - 1
    good = np.asarray(ok, bool) & (np.abs(np.nan_to_num(error_mm, nan=np.inf)) < tolerance_mm)
    usable, present = [], []
    for b in range(len(edges) - 1):
        sel = idx == b
        present.append(sel.any())
        usable.append(sel.any() and good[sel].mean() >= min_fraction)
    best = run = 0
    for u in usable:
        run = run + 1 if u else 0
        best = max(best, run)
    return best * bin_deg, float(np.sum(present)) * bin_deg


def usable_angle_demo(scale: float = 0.5, *, seed: int = 0, height_mm: float = 6.0,
                      subset_px_full: int = 42, order: int = 2, speckle_px: float = 4.0) -> dict:
    """Fig. 3: cameras 1 and 2 of four in air, 90° apart, on the post; the usable angle."""
    rig = SurroundRig().scaled(scale)
    cams = rig.cameras()[:2]
    post = make_sample(rig, "post", speckle_px=speckle_px, seed=seed)
    views = [CentralView(c) for c in cams]
    subset = max(11, int(round(subset_px_full * scale)) | 1)
    crops = crop_for_points(views, sample_outline("cylinder", 6.35, height_mm), 1.5 * subset)
    air = render_air(cams, crops, post, seed=seed + 5)
    roi = sample_roi(air.images[0], subset)
    grid = grid_in_roi(roi, max(1, int(round(4 * scale))))
    settings = DICSettings(subset_size_px=subset, order=order, seed="none", zncc_min=0.8)
    # Start values: SIFT finds too few matches between views 90° apart on the post, so the
    # start is the true projection (the best possible start; what is measured is the accuracy of
    # the 42 px second-order subset match itself, as in Fig. 3), then plain subset DIC.
    gi0 = grid.astype(int)
    true0 = air.points[0][gi0[:, 1], gi0[:, 0]]
    p1, seen = views[1].project(true0)
    uv = np.where(seen[:, None], crops[1].to_crop(p1) - grid, np.nan)
    w1, h1 = crops[1].size
    c1 = crops[1].to_crop(p1)
    facing = np.sum((views[1].camera.center - true0)
                    * np.column_stack([true0[:, :2], np.zeros(len(true0))]), axis=1) > 0
    has = (np.all(np.isfinite(uv), axis=1) & facing & (c1[:, 0] >= 0) & (c1[:, 0] < w1)
           & (c1[:, 1] >= 0) & (c1[:, 1] < h1))
    res = correlate(air.images[0], air.images[1], grid[has], settings=settings, roi=roi,
                    guess=uv[has])
    ok = np.zeros(len(grid), bool)
    disp = np.full((len(grid), 2), np.nan)
    ok[has] = res.valid
    status = np.bincount(np.asarray(res.status, int), minlength=10).tolist()
    disp[has] = res.displaced_xy
    res = type("R", (), {"displaced_xy": disp})
    xy0 = crops[0].to_sensor(grid)
    xy1 = crops[1].to_sensor(np.where(ok[:, None], res.displaced_xy, np.nan))
    tri = triangulate_views(views, [xy0, xy1], [np.ones(len(grid), bool), ok])
    gi = grid.astype(int)
    truth = air.points[0][gi[:, 1], gi[:, 0]]
    radius_err = np.hypot(tri.points[:, 0], tri.points[:, 1]) - 6.35
    az = np.degrees(np.arctan2(truth[:, 1], truth[:, 0]))
    # the common ROI: points of camera 1 that camera 2 sees (ground truth, not the DIC)
    xy_t, vis = views[1].project(truth)
    w, h = crops[1].size
    c1 = crops[1].to_crop(xy_t)
    inside = vis & (c1[:, 0] >= 0) & (c1[:, 0] < w) & (c1[:, 1] >= 0) & (c1[:, 1] < h)
    d = views[1].camera.center - truth
    inside &= np.sum(d * np.column_stack([truth[:, :2], np.zeros(len(truth))]), axis=1) > 0
    fin = np.isfinite(az) & inside
    usable, measured = usable_angle(az[fin], radius_err[fin], (ok & tri.valid)[fin])
    common = 2 * math.degrees(math.acos(6.35 / rig.distance_mm)) - 90.0
    good = ok & tri.valid & fin
    return {"usable_angle_deg": usable, "common_roi_measured_deg": measured,
            "common_roi_geometric_deg": common, "subset_px": subset, "order": order,
            "image_size_px": list(rig.lens.image_size), "matched_fraction": float(ok[fin].mean()), "dic_status_counts": status,
            "radius_error_mm": {"median_abs": float(np.nanmedian(np.abs(radius_err[good])))
                                if good.any() else float("nan")}}
