"""Camera poses from the prismatic dot target (the multi-biprism / surround relative calibration).

The target is a square prism with the same dot grid on its four faces
(``synth.targets.prism_target`` or the real part): it is symmetric, so which face a camera sees
cannot come from the dots alone. As on the real rig, a rough (nominal) pose of each camera resolves
it: the nominal camera predicts where the visible dots image, detected dots are assigned to the
nearest prediction within a fraction of the dot pitch, PnP (known in-air intrinsics) gives a better
pose, and the assign-and-solve loop repeats until the assignment stops changing. A DLT in the
target frame is fitted to the same pairs as a model-free cross-check (none when every assigned dot
lies on one face, e.g. a camera facing a face squarely: the PnP pose is still determined). Works on
crops: detections are shifted by the crop offset into full-sensor pixels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from panodic._util import as_points, require_positive
from panodic.calib.bundle import Observations, pnp_pose
from panodic.calib.dots import detect_dots
from panodic.camera import Camera
from panodic.camera.dlt import DLTCamera, estimate_dlt
from panodic.errors import CalibrationError, DegenerateInputError

__all__ = ["PrismPose", "visible_dots", "assign_dots", "prism_pose"]


@dataclass(frozen=True, eq=False)
class PrismPose:
    """One camera's calibration against the dot prism.

    camera : Camera, the in-air camera with its pose in the target frame (full-sensor pixels)
    dlt : DLTCamera fitted to the same dot pairs (target frame), or None when the assigned dots
        are coplanar (one face only: the 11-parameter DLT is undetermined, the PnP pose is not)
    point_ids : (M,) indices of the assigned target dots; xy_px (M, 2) their detected centres
    rms_px : PnP reprojection RMS; dlt_rms_px : DLT RMS (NaN without a DLT); iterations :
        assign/solve rounds
    n_detected : dots found in the image (assigned or not)
    """

    camera: Camera
    dlt: DLTCamera | None
    point_ids: np.ndarray
    xy_px: np.ndarray
    rms_px: float
    dlt_rms_px: float
    iterations: int
    n_detected: int


def visible_dots(camera, dot_points, dot_normals, min_cos: float = 0.2) -> np.ndarray:
    """True for the dots whose face turns toward ``camera`` (view-angle cosine > ``min_cos``)."""
    pts = as_points(dot_points, 3, "dot_points")
    v = np.asarray(camera.center, float) - pts
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.sum(v * np.asarray(dot_normals, float), axis=1) > min_cos


def assign_dots(predicted_xy, detected_xy, max_px: float):
    """Pairs (i_pred, i_det) of mutual nearest neighbours closer than ``max_px``."""
    pred = np.asarray(predicted_xy, float)
    det = np.asarray(detected_xy, float)
    if not len(pred) or not len(det):
        return np.zeros(0, int), np.zeros(0, int)
    d1, j = cKDTree(pred).query(det)
    d2, i = cKDTree(det).query(pred)
    det_idx = np.arange(len(det))
    mutual = (i[j] == det_idx) & (d1 < max_px)
    return j[mutual], det_idx[mutual]


def prism_pose(image, nominal: Camera, dot_points, dot_normals, *, pitch_mm: float,
               dot_size_px: float, offset_px=(0, 0), max_rms_px: float = 0.5,
               max_iterations: int = 8, min_dots: int = 12) -> PrismPose:
    """Pose of one in-air camera from its image (or crop) of the dot prism.

    Parameters
    ----------
    image : (H, W) array, the camera's image of the target (a crop at ``offset_px`` of the sensor)
    nominal : Camera, in-air intrinsics (full sensor) with the rough pose (target frame)
    dot_points, dot_normals : (P, 3) the target's dot centres and their face normals, mm
    pitch_mm : dot pitch; dot_size_px : largest expected dot diameter in the image
    max_rms_px : the final PnP RMS must be below this, else CalibrationError (no convergence)

    Raises
    ------
    CalibrationError
        Too few dots, or the assignment / PnP loop does not reach ``max_rms_px``.
    """
    require_positive(pitch_mm, "pitch_mm")
    pts = as_points(dot_points, 3, "dot_points")
    dots = detect_dots(image, dot_size_px=dot_size_px)
    det = dots.xy + np.asarray(offset_px, float)
    name = nominal.name or "camera"
    if len(det) < min_dots:
        raise CalibrationError(f"{name}: only {len(det)} dots detected on the prism target (need "
                               f"{min_dots}); check the image, the exposure and dot_size_px")
    cam = nominal
    prev = None
    for it in range(1, max_iterations + 1):  # noqa: B007 (the round count is reported)
        vis = np.flatnonzero(visible_dots(cam, pts, dot_normals))
        pred, ok = cam.project(pts[vis])
        vis, pred = vis[ok], pred[ok]
        # predicted spacing of neighbouring dots in the image: half of it bounds the assignment
        spacing = pitch_mm * cam.K[0, 0] / np.linalg.norm(cam.center)
        ip, idt = assign_dots(pred, det, 0.45 * spacing)
        if len(ip) < min_dots:
            raise CalibrationError(
                f"{name}: only {len(ip)} of {len(det)} detected dots match the target's predicted "
                "dots; the nominal pose is too far off (more than half a dot pitch) or the image "
                "is from another camera")
        ids, xy = vis[ip], det[idt]
        cam = pnp_pose(cam, pts, Observations(ids, xy))
        key = (tuple(ids), )
        if key == prev:
            break
        prev = key
    proj, _ = cam.project(pts[ids])
    rms = float(np.sqrt(np.mean(np.sum((proj - xy) ** 2, axis=1))))
    if not rms < max_rms_px:
        raise CalibrationError(f"{name}: the pose calibration did not converge (PnP RMS {rms:.3f} "
                               f"px > {max_rms_px} px after {it} rounds); check the intrinsics and "
                               "that the image shows the prism target")
    try:
        d = estimate_dlt(pts[ids], xy, refine=True)
    except DegenerateInputError:
        # coplanar dots (one face seen): no DLT cross-check, the PnP pose stands
        return PrismPose(cam, None, ids, xy, rms, float("nan"), it, len(det))
    return PrismPose(cam, d.camera(nominal.image_size, name=name), ids, xy, rms,
                     float(d.rms_px), it, len(det))
