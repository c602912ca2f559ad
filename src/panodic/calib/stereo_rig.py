"""Cameras of a stereo or multi-view rig from what they saw together: board poses seen by several
cameras at once, or one image each of a 3-D dot target.

- :func:`chain_camera_poses`: every camera's pose relative to the first from the board poses it
  shares with an already posed camera (``cv2.stereoCalibrate`` with the intrinsics fixed,
  :func:`panodic.calib.zhang.calibrate_stereo`), attaching first the camera that shares most.
  World frame: the first camera's.
- :func:`cylinder_target_labels`: the dots of one image of a cylinder-column target (MultiDIC's:
  rows of dots down columns that all look alike) with their row-major ids, labelled from the
  printed column nearest the image centre.
- :func:`target_camera`: one camera from its target dots: ``"pinhole"`` (PnP from the intrinsics,
  then K, distortion and pose refined, :func:`panodic.calib.bundle.bundle_adjust`) or ``"dlt"``
  (an 11-parameter DLT on the dots undistorted with the intrinsics: MultiDIC's model).
- :func:`measuring_cameras`: the cameras that take measured pixels from such a calibration (a
  DLT behind its lens distortion, :data:`DISTORTED_DLT`).
"""

from __future__ import annotations

import numpy as np

from panodic.camera import Camera, DLTCamera
from panodic.errors import CalibrationError, ConfigError, PanodicError

__all__ = ["chain_camera_poses", "cylinder_target_labels", "target_camera", "measuring_cameras",
           "DISTORTED_DLT", "MIN_SHARED_POSES"]

#: ``RigCalibration.refraction["model"]`` of DLT cameras behind a lens distortion.
DISTORTED_DLT = "distorted-dlt"
#: Board poses two cameras must share for their relative pose.
MIN_SHARED_POSES = 3


def chain_camera_poses(intrinsics: dict, names, *, where: str = "boards", say=None):
    """Poses ``{name: (R (3, 3), t (3,) mm)}`` (camera-from-world, world = ``names[0]``'s frame)
    and the pairs' report, from each camera's :class:`~panodic.calib.zhang.IntrinsicsResult`
    (its ``views_used`` name the board poses). ``where`` opens the error messages."""
    from panodic.calib.zhang import calibrate_stereo

    say = say or (lambda msg: None)
    names = list(names)
    poses = {names[0]: (np.eye(3), np.zeros(3))}
    pairs = {}
    todo = list(names[1:])
    while todo:  # attach the camera sharing most poses with an already posed one
        shared, a, b = max(((len(set(intrinsics[a].views_used) & set(intrinsics[b].views_used)),
                             a, b) for a in poses for b in todo), key=lambda t: t[0])
        if shared < MIN_SHARED_POSES:
            raise CalibrationError(f"{where}: camera {b!r} shares {shared} board pose(s) with "
                                   f"the calibrated cameras ({MIN_SHARED_POSES} needed); add "
                                   "poses seen by two cameras at once")
        st = calibrate_stereo(intrinsics[a], intrinsics[b])
        Ra, ta = poses[a]
        poses[b] = (st.R @ Ra, st.R @ ta + st.t)  # b_from_world = b_from_a o a_from_world
        baseline = float(np.linalg.norm(st.t))
        pairs[f"{a}-{b}"] = {"rms_px": float(st.rms_px), "poses": len(st.views_used),
                             "baseline_mm": baseline}
        say(f"  {a} -> {b}: stereo RMS {st.rms_px:.3f} px over {len(st.views_used)} poses, "
            f"baseline {baseline:.2f} mm")
        todo.remove(b)
    return poses, pairs


def cylinder_target_labels(image, rows: int, cols: int, center_label: int, dot_px: float,
                           where: str):
    """(ids (M,) row-major over the rows x cols grid, xy (M, 2) px) of the dots of one image of
    a cylinder-column dot target; ``center_label``: the printed 1-based label of the column
    nearest the image centre."""
    from panodic.calib.dots import detect_dots, order_cylinder_columns

    dots = detect_dots(image, dot_size_px=dot_px)
    try:
        columns = order_cylinder_columns(dots.xy, rows, dots.area_px)
    except PanodicError as exc:
        raise CalibrationError(f"{where}: {exc}") from None
    if len(columns) < 2:
        raise CalibrationError(f"{where}: only {len(columns)} complete column(s) of {rows} dots "
                               "found; the target must be upright, lit and in focus "
                               "(calibration.target_dot_size_px: the dot size in px)")
    cx = image.shape[1] / 2.0
    j0 = int(np.argmin([abs(float(np.mean(c[:, 0])) - cx) for c in columns]))
    ids, xy = [], []
    for j, col in enumerate(columns):
        c = center_label - 1 + (j - j0)
        if 0 <= c < cols:
            ids.extend(r * cols + c for r in range(rows))
            xy.append(col)
    if not ids:
        raise CalibrationError(f"{where}: no detected column falls on the target's {cols} "
                               "columns; check calibration.target_center_columns")
    return np.asarray(ids, np.int64), np.vstack(xy)


def target_camera(points_mm, ids, xy_px, image_size, name: str, model: str, lens=None):
    """One camera from its target dots: ``(camera, reprojection RMS px)``.

    points_mm : (M, 3) the target's dots, row-major; ids (K,), xy_px (K, 2) the dots found.
    model : "pinhole" (needs ``lens``, a Camera with the checkerboard intrinsics) or "dlt"
    (the dots undistorted with ``lens`` first when given).
    """
    from panodic.calib.bundle import Observations, bundle_adjust, pnp_pose
    from panodic.camera.dlt import estimate_dlt

    pts = np.asarray(points_mm, float)
    if model == "pinhole":
        obs = Observations(ids, xy_px)
        start = pnp_pose(lens, pts, obs)
        ba = bundle_adjust([start], pts, [obs], refine_intrinsics=True, refine_distortion=True)
        k = ba.cameras[0]
        return Camera(k.K, k.dist, k.R, k.t, image_size, name), float(ba.rms_px)
    und = lens.undistort_points(xy_px) if lens is not None else xy_px
    fit = estimate_dlt(pts[ids], und)
    return DLTCamera(fit.camera(image_size, name).P, image_size, name), float(fit.rms_px)


def measuring_cameras(cal, names) -> list:
    """The cameras of a rig calibration (``cameras``, ``refraction``) that take measured pixels,
    in ``names`` order: a distorted-DLT calibration's DLT cameras behind their lens distortion,
    the others as they are. A calibration whose camera names differ from ``names`` but has as
    many cameras is taken in its own order."""
    from panodic.calib.cone import DistortedDLTCamera

    names = list(names)
    have = list(cal.cameras)
    if all(n in cal.cameras for n in names):
        picked = names
    elif len(have) == len(names):
        picked = have
    else:
        raise ConfigError(f"calibration: cameras {have} do not match images.cameras {names}; "
                          "name them alike or give a calibration of as many cameras")
    model = cal.refraction or {}
    intr = model.get("intrinsics", {}) if model.get("model") == DISTORTED_DLT else {}
    out = []
    for key in picked:
        cam = cal.cameras[key]
        if key in intr:
            cam = DistortedDLTCamera(cam, Camera.from_dict(intr[key]))
        out.append(cam)
    return out
