"""Calibration stages of the multi-biprism pipeline (METHODS §6, §8).

1. Poses: each camera's in-air pose from its image of the prismatic dot target
   (:func:`panodic.calib.prism_target.prism_pose`).
2. The refraction-calibration object (speckled 25 x 25 mm prism, not moved between air and water):
   in-air reconstruction by MIM stereo between adjacent cameras on their shared face, then MIM from
   each camera's air image into its two water half-images: every water-half pixel of a control
   point gets its ``X_air``.
3. The three refraction treatments, per virtual view (index ``2 k + h``):
   ``"dlt"``  a plain DLT fitted in water on (water pixel <-> X_air);
   ``"warp"`` the same DLT plus the model-free spline warp of closed-form disparities (calib.warp);
   ``"snell"`` the exact vector-Snell half-view of the posed camera through the bath.
4. The model-free ray treatments (:data:`RAY_TREATMENTS`): the same prism moved by the stage to
   further positions in the filled bath, one liquid ray per pixel fitted on all positions
   together (:mod:`panodic.pipelines.biprism_rays`, :mod:`panodic.calib.ray_field`); no bath
   model.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from panodic.calib.ray_field import RAY_MODELS
from panodic.calib.warp import fit_warp_view
from panodic.camera.dlt import estimate_dlt
from panodic.errors import CalibrationError, DegenerateInputError, InputError
from panodic.optics.biprism import biprism_views
from panodic.optics.views import CentralView
from panodic.pipelines.ring_recon import _mim, grid_in_roi, sample_roi
from panodic.recon.triangulate import triangulate_rays

TREATMENTS = ("dlt", "warp", "snell")
#: The model-free treatments from the prism at several stage positions (calib.ray_field).
RAY_TREATMENTS = RAY_MODELS

__all__ = ["TREATMENTS", "RAY_TREATMENTS", "ControlPoints", "face_roi",
           "air_water_control_points", "fit_treatments", "snell_views", "control_errors",
           "support_region"]


def snell_views(cameras, bath, edge_band_px: float) -> list:
    """The eight exact half-views (view ``2 k + h``) of the posed cameras through ``bath``."""
    return [v for c in cameras for v in biprism_views(c, bath, edge_band_px)]


def face_roi(camera, crop, face: int, half_mm: float, height_mm: float,
             inset_mm: float) -> np.ndarray:
    """Crop mask of prism face ``face`` (0 +x, 1 +y, 2 -x, 3 -y) projected by an in-air camera,
    inset by ``inset_mm`` from the face's edges (the nominal centred prism)."""
    n = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float)[face]
    t = np.array([-n[1], n[0]])
    a, z = half_mm - inset_mm, 0.5 * height_mm - inset_mm
    corners = [half_mm * n + s * a * t for s in (-1, 1)]
    poly = np.array([[*corners[0], -z], [*corners[1], -z], [*corners[1], z], [*corners[0], z]])
    xy, ok = camera.project(poly)
    mask = np.zeros((crop.size[1], crop.size[0]), np.uint8)
    if ok.all():
        cv2.fillPoly(mask, [np.round(crop.to_crop(xy)).astype(np.int32)], 1)
    return mask > 0


@dataclass(frozen=True, eq=False)
class ControlPoints:
    """Control points of the refraction-calibration prism.

    X_air : (N, 3) mm, reconstructed in air; air_ray_mm (N,) its ray miss distance
    water_xy : (8, N, 2) full-sensor px in each water half-view (NaN: not matched there)
    truth : (N, 3) mm, ground truth when known (digital twin), else NaN
    air_xy : (4, N, 2) full-sensor px in each camera's in-air image (NaN: not seen), optional
    offset_mm : (3,) stage offset of the prism from its in-air position (X_air includes it)
    """

    X_air: np.ndarray
    air_ray_mm: np.ndarray
    water_xy: np.ndarray
    truth: np.ndarray
    air_xy: np.ndarray | None = None
    offset_mm: tuple = (0.0, 0.0, 0.0)

    @property
    def water_valid(self) -> np.ndarray:
        return np.all(np.isfinite(self.water_xy), axis=2)


def air_water_control_points(air, water, cameras, *, subset_size_px: int, step_px: int, settings,
                             half_mm: float = 12.5, height_mm: float = 20.0,
                             inset_mm: float = 1.0, max_ray_mm: float = 0.05) -> ControlPoints:
    """METHODS §8 step 1: X_air by stereo between adjacent cameras, then air -> water by MIM.

    ``air`` / ``water`` are :class:`~panodic.pipelines.ring_crops.ImageSet`-like (``images``,
    ``crops``, optionally ``points`` ground truth); ``cameras`` the posed in-air cameras.
    """
    n = len(cameras)
    if len(water.images) != 2 * n:
        raise InputError(f"{len(water.images)} water half-images for {n} cameras; every camera "
                         f"needs its two halves (missing half-view?)")
    air_rois = [sample_roi(im, subset_size_px) for im in air.images]
    water_rois = [sample_roi(im, subset_size_px) for im in water.images]
    centrals = [CentralView(c) for c in cameras]
    Xs, rays, wxy, truth, axy = [], [], [], [], []
    for k in range(n):
        k2 = (k + 1) % n
        face = (k + 1) % 4
        roi_a = air_rois[k] & face_roi(cameras[k], air.crops[k], face, half_mm, height_mm,
                                       inset_mm)
        roi_b = air_rois[k2] & face_roi(cameras[k2], air.crops[k2], face, half_mm, height_mm,
                                        inset_mm)
        grid = grid_in_roi(roi_a, step_px)
        if len(grid) < 30:
            raise CalibrationError(f"cameras {k + 1} and {k2 + 1}: only {len(grid)} points on "
                                   "their shared prism face; is the prism centred in the bath?")
        xy_b, _ = _mim(air.images[k], roi_a, air.images[k2], roi_b, grid, settings)
        pa, pb = air.crops[k].to_sensor(grid), air.crops[k2].to_sensor(xy_b)
        ok = np.all(np.isfinite(pb), axis=1)
        tri = triangulate_rays([centrals[k].rays(pa).with_valid(ok),
                                centrals[k2].rays(np.where(ok[:, None], pb, 0.0)).with_valid(ok)])
        good = tri.valid & (tri.max_ray_distance_mm < max_ray_mm)
        if good.sum() < 30:
            raise CalibrationError(f"in-air stereo of cameras {k + 1}-{k2 + 1} gave only "
                                   f"{int(good.sum())} points; check the poses and the images")
        w = np.full((2 * n, len(grid), 2), np.nan)
        a = np.full((n, len(grid), 2), np.nan)
        a[k], a[k2] = pa, pb
        axy.append(a[:, good])
        for cam, pts_crop in ((k, grid), (k2, air.crops[k2].to_crop(pb))):
            for h in (0, 1):
                j = 2 * cam + h
                sel = good & np.all(np.isfinite(pts_crop), axis=1)
                xy_w, _ = _mim(air.images[cam], air_rois[cam], water.images[j], water_rois[j],
                               pts_crop[sel], settings)
                w[j, sel] = water.crops[j].to_sensor(xy_w)
        Xs.append(tri.points[good])
        rays.append(tri.max_ray_distance_mm[good])
        wxy.append(w[:, good])
        if getattr(air, "points", None) is not None:
            gi = grid[good].astype(int)
            truth.append(air.points[k][gi[:, 1], gi[:, 0]])
        else:
            truth.append(np.full((int(good.sum()), 3), np.nan))
    return ControlPoints(np.vstack(Xs), np.concatenate(rays), np.concatenate(wxy, axis=1),
                         np.vstack(truth), np.concatenate(axy, axis=1))


def support_region(roi, crop) -> np.ndarray:
    """(M, 2) sensor px (every 7th) of a half-image's sample region ``roi`` (h, w) bool of the
    crop ``crop``, dilated by 4 px: where a view's warp or ray field is fitted."""
    r, c = np.nonzero(cv2.dilate(np.asarray(roi).astype(np.uint8), np.ones((9, 9))))
    return crop.to_sensor(np.column_stack([c, r])[::7].astype(float))


def fit_treatments(control: ControlPoints, cameras, bath, edge_band_px: float, *,
                   water_rois=None, crops=None, warp_control_points=None) -> dict:
    """Per-view models of the three treatments: ``{"dlt": [...], "warp": [...], "snell": [...]}``.

    ``water_rois`` / ``crops`` (the calibration images' sample regions) bound each view's warp
    support so that it never crosses the split line.
    """
    size = tuple(cameras[0].image_size)
    dlt, warp, fits = [], [], []
    for j in range(control.water_xy.shape[0]):
        ok = control.water_valid[j]
        if ok.sum() < 30:
            raise CalibrationError(f"view {j} (camera {j // 2 + 1}, "
                                   f"{'left' if j % 2 == 0 else 'right'} half): only "
                                   f"{int(ok.sum())} control points matched in water; the "
                                   "half-image is missing or does not show the prism")
        xy, X = control.water_xy[j, ok], control.X_air[ok]
        try:
            d = estimate_dlt(X, xy, refine=True)
        except DegenerateInputError as exc:
            raise CalibrationError(f"view {j}: DLT in water failed ({exc})") from None
        dlt.append(CentralView(d.camera(size, name=f"view{j}")))
        region = None if water_rois is None else support_region(water_rois[j], crops[j])
        wf = fit_warp_view(xy, X, size, region_px=region, control_points=warp_control_points,
                           name=f"view{j}")
        warp.append(wf.view)
        fits.append(wf)
    return {"dlt": dlt, "warp": warp, "snell": snell_views(cameras, bath, edge_band_px),
            "warp_fits": fits}


def control_errors(control: ControlPoints, models, min_views: int = 2,
                   views=None) -> np.ndarray:
    """|X_water - X_air| (mm) of every control point triangulated from all its water views
    (or only from ``views``, e.g. the two halves of one camera)."""
    bundles = []
    for j, m in enumerate(models):
        ok = control.water_valid[j] & (views is None or j in views)
        b = m.rays(np.where(ok[:, None], control.water_xy[j], 0.0))
        bundles.append(b.with_valid(b.valid & ok))
    tri = triangulate_rays(bundles, min_rays=min_views)
    err = np.linalg.norm(tri.points - control.X_air, axis=1)
    return np.where(tri.valid, err, np.nan)


