"""The model-free ray treatments of the biprism rig from the speckled prism on a stage.

A half-view through a flat wall is not central: the correction a pixel needs depends on the depth
of the point it sees, so the paper's warp, fitted at the prism's faces, is exact only there. With
the same speckled prism also imaged in the filled bath at further stage positions (translated by
known amounts), each pixel sees control points at several depths and its straight liquid ray is
determined without any bath model (:mod:`panodic.calib.ray_field`):

- :func:`moved_control_points`: the control points of a moved position (``X_air`` plus the stage
  reading; water pixels by MIM from the in-air image of the same camera);
- :func:`fit_ray_treatments`: the ``rays`` / ``depth_warp`` half-views fitted on all positions;
- :func:`stage_ray_views`: both, from the images of every position (``panodic run``'s
  ``calibration.method = "rays"`` / ``"depth_warp"``, :mod:`panodic.pipelines.ring_calibration`).
"""

from __future__ import annotations

import numpy as np

from panodic.calib.ray_field import fit_ray_views
from panodic.errors import InputError
from panodic.pipelines.biprism_refraction import RAY_TREATMENTS, ControlPoints, support_region
from panodic.pipelines.ring_crops import CroppedSet, crop_for_points, half_images
from panodic.pipelines.ring_recon import _mim, sample_roi

__all__ = ["moved_control_points", "fit_ray_treatments", "stage_ray_views"]


def moved_control_points(control: ControlPoints, air, water, offset_mm, *, subset_size_px: int,
                         settings) -> ControlPoints:
    """The control points of the prism moved by the stage by ``offset_mm`` (3,) mm, in water.

    ``control`` (from :func:`air_water_control_points`, the prism where it was imaged in air)
    gives each point's ``X_air`` and its pixels in the in-air images ``air``; ``water`` holds the
    eight half-images of the moved prism. Each point's water pixels come from MIM between its
    in-air image and each water half of the same camera; its position is ``X_air + offset_mm``
    (the stage reading: a rigid translation, the prism not turned).
    """
    if control.air_xy is None:
        raise InputError("the control points carry no in-air pixels; make them with "
                         "air_water_control_points")
    n = control.air_xy.shape[0]
    if len(water.images) != 2 * n:
        raise InputError(f"{len(water.images)} water half-images of the moved prism for {n} "
                         "cameras; every camera needs its two halves")
    off = np.asarray(offset_mm, float).reshape(3)
    air_rois = [sample_roi(im, subset_size_px) for im in air.images]
    water_rois = [sample_roi(im, subset_size_px) for im in water.images]
    w = np.full((2 * n, len(control.X_air), 2), np.nan)
    for cam in range(n):
        seen = np.all(np.isfinite(control.air_xy[cam]), axis=1)
        if not seen.any():
            continue
        pts = air.crops[cam].to_crop(control.air_xy[cam][seen])
        for h in (0, 1):
            j = 2 * cam + h
            xy_w, _ = _mim(air.images[cam], air_rois[cam], water.images[j], water_rois[j], pts,
                           settings)
            w[j, seen] = water.crops[j].to_sensor(xy_w)
    return ControlPoints(control.X_air + off, control.air_ray_mm, w, control.truth + off,
                         control.air_xy, tuple(float(v) for v in off))


def fit_ray_treatments(controls, image_size, *, regions=None, models=RAY_TREATMENTS,
                       control_points=None) -> dict:
    """Model-free ray half-views from the prism at several positions (calib.ray_field):
    ``{model: [view j]}`` plus ``"ray_fits"`` (``{model: [RayFit]}``).

    ``controls`` : ControlPoints of every position (the first usually the unmoved one);
    ``image_size`` : (width_px, height_px); ``regions`` : per view (M, 2) sensor px of its
    half-image (the fit's support), optional. CalibrationError names a view with too few.
    """
    controls = list(controls)
    views = range(controls[0].water_xy.shape[0])
    xy = [np.vstack([c.water_xy[j, c.water_valid[j]] for c in controls]) for j in views]
    X = [np.vstack([c.X_air[c.water_valid[j]] for c in controls]) for j in views]
    pos = [np.concatenate([np.full(c.water_valid[j].sum(), i) for i, c in enumerate(controls)])
           for j in views]
    fits = {m: fit_ray_views(xy, X, pos, image_size, model=m, regions=regions,
                             control_points=control_points) for m in models}
    return {**{m: [f.view for f in fits[m]] for m in models}, "ray_fits": fits}


def stage_ray_views(method: str, control: ControlPoints, air, water, stage_images, stage_mm,
                    split_views, outline_mm, *, subset_size_px: int, settings, say=None):
    """The ``method`` (rays / depth_warp) half-views from the speckled prism at every position.

    ``control``, ``air``, ``water``: the unmoved prism's control points and its in-air and
    in-water image sets (:func:`air_water_control_points`); ``stage_images``: per further
    position the full-sensor images of every camera (bath filled), moved by the stage by
    ``stage_mm`` (K, 3) mm (its readings); ``split_views``: half-views that only cut each image
    into its two halves and place the crops (the fitted views use no bath model);
    ``outline_mm``: the unmoved prism's silhouette points. Returns ``(views, report)``.
    """
    say = say or (lambda msg: None)
    controls = [control]
    regions = [[support_region(r, cr)] for r, cr in
               zip((sample_roi(im, subset_size_px) for im in water.images), water.crops,
                   strict=True)]
    record = []
    for full, reading in zip(stage_images, stage_mm, strict=True):
        off = np.asarray(reading, float).reshape(3)
        crops = crop_for_points(split_views, outline_mm + off, 1.5 * subset_size_px,
                                size=water.crops[0].size)
        images, _ = half_images(full, split_views, crops)
        say(f"[calibrate] speckled prism at stage {off.tolist()} mm: control points (MIM) ...")
        moved = moved_control_points(control, air, CroppedSet(tuple(images), tuple(crops)), off,
                                     subset_size_px=subset_size_px, settings=settings)
        controls.append(moved)
        for j, im in enumerate(images):
            regions[j].append(support_region(sample_roi(im, subset_size_px), crops[j]))
        record.append({"stage_mm": off.tolist(),
                       "matched_per_view": moved.water_valid.sum(axis=1).tolist()})
    fits = fit_ray_treatments(controls, tuple(split_views[0].image_size),
                              regions=[np.vstack(r) for r in regions], models=(method,))
    rep = {"positions": record,
           "fits": [{"dlt_rms_px": float(f.dlt_rms_px), "residual_rms": float(f.residual_rms),
                     "depth_range_mm": float(f.depth_range_mm),
                     "inlier_fraction": float(f.inliers.mean())}
                    for f in fits["ray_fits"][method]]}
    say(f"[calibrate] {method}: {len(controls)} prism positions; control points' depth range "
        + ", ".join(f"{f['depth_range_mm']:.1f}" for f in rep["fits"]) + " mm per view")
    return fits[method], rep
