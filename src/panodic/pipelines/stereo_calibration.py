"""Calibration of the stereo and multi-view rigs from a configuration: boards, a 3-D target, or
the rig description (the configuration's files and keys; the cameras' mathematics is
:mod:`panodic.calib.stereo_rig`).

Which one is the configuration's choice (the calibration is made before any sample image is
read):

- **boards** (``calibration.intrinsics = "checkerboard"``, ``calibration.checkerboard_pattern``
  with ``{camera}`` and a glob over the poses): each board pose seen by several cameras at once;
  the images of one pose are paired by the part of their path the glob matched (``cam1_pose3`` ↔
  ``cam2_pose3``). Every camera's intrinsics come from all its boards (Zhang,
  :func:`panodic.calib.zhang.calibrate_intrinsics`), then each camera's pose relative to camera 1
  from the poses both see, chained along the pairs with most shared poses when a camera shares
  none with camera 1 (:func:`panodic.calib.stereo_rig.chain_camera_poses`).
  ``calibration.board_type = "dot_grid"`` finds dot grids instead (:mod:`panodic.calib.dot_grid`).
  World frame: camera 1's.
- **a 3-D target** (``calibration.target_file``, a CSV of its dots, and one image per camera,
  ``calibration.images_pattern``): the dots of each image are found (:mod:`panodic.calib.dots`)
  and chained into the target's columns, labelled from the column nearest the image centre
  (``calibration.target_center_columns``, as MultiDIC asks its user), then per camera either
  ``target_model = "pinhole"``: PnP from the checkerboard intrinsics and K, distortion and pose
  refined on the target (:func:`panodic.calib.bundle.bundle_adjust`), or ``"dlt"``: an
  11-parameter DLT on the dots undistorted with the checkerboard intrinsics (MultiDIC's model;
  the intrinsics are kept in the calibration's model so measured pixels are undistorted first).
  World frame: the target's.
- **the rig description** (``calibration.intrinsics = "rig"``): the cameras of the ``[rig]``
  tables as they are, every position and aim point given (a ``panodic synth`` twin's exact
  cameras: a convenience of the twin, named so in the report).
"""

from __future__ import annotations

import glob
import pathlib
import re

import numpy as np

from panodic.calib.stereo_rig import (
    DISTORTED_DLT,
    chain_camera_poses,
    cylinder_target_labels,
    target_camera,
)
from panodic.camera import Camera
from panodic.errors import CalibrationError, ConfigError, PanodicError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config, load_rig
from panodic.io.images import read_grey_image

__all__ = ["calibrate_cameras", "calibration_files", "board_pairs"]

def _say(progress):
    return progress or (lambda msg: None)


def _camera_glob(pattern: str, camera: str) -> tuple[str, re.Pattern]:
    """The glob of one camera's files and a regex whose groups are the glob-matched parts."""
    text = pattern.replace("{camera}", camera)
    parts = re.split(r"(\*|\?)", text)
    rx = "".join("(.*)" if p == "*" else "(.)" if p == "?" else re.escape(p) for p in parts)
    return text, re.compile(rx + "$")


def board_pairs(cfg: Config, key: str = "checkerboard_pattern") -> dict[str, dict]:
    """``{camera: {pose key: path}}`` of the boards of ``calibration.<key>`` (see the module
    docstring); errors name the key and the camera."""
    pattern = cfg["calibration"][key]
    out = {}
    for cam in cfg["images"]["cameras"]:
        text, rx = _camera_glob(pattern, cam)
        files = sorted(glob.glob(str(cfg.resolve(text))))
        found = {}
        for f in files:
            m = rx.search(str(pathlib.Path(f)))
            if m is None:  # resolved through another folder form: key by the file name
                m = rx.search(pathlib.Path(f).name)
            found["/".join(m.groups()) if m and m.groups() else pathlib.Path(f).name] = f
        if not found:
            raise ConfigError(f"calibration.{key}: no file matches {text!r} for camera "
                              f"{cam!r}")
        out[cam] = found
    return out


def calibration_files(cfg: Config) -> list[pathlib.Path]:
    """Every file the configured calibration reads (its cached copy is reused while they stay
    the same)."""
    c = cfg["calibration"]
    files: list[pathlib.Path] = []
    for key in ("checkerboard_pattern",):
        if c[key]:
            for cam in cfg["images"]["cameras"]:
                text, _ = _camera_glob(c[key], cam)
                files += [pathlib.Path(p) for p in sorted(glob.glob(str(cfg.resolve(text))))]
    if c.get("target_file"):
        files.append(cfg.resolve(c["target_file"]))
        if c["images_pattern"]:
            files += [cfg.resolve(c["images_pattern"].format(camera=cam))
                      for cam in cfg["images"]["cameras"]]
    return files


def calibrate_cameras(cfg: Config, *, progress=None) -> RigCalibration:
    """The configured rig's cameras under the configuration's camera names (module docstring)."""
    c = cfg["calibration"]
    if c.get("target_file"):
        return _target_calibration(cfg, _say(progress))
    if c["intrinsics"] == "checkerboard":
        return _board_calibration(cfg, _say(progress))
    rig = load_rig(cfg)
    unknown = [p.name for p in rig.placements if not p.known or p.aim_mm is None]
    if unknown:
        raise ConfigError("calibration: give calibration.file, calibration.target_file, or "
                          'calibration.intrinsics = "checkerboard" with its boards '
                          '(intrinsics = "rig" takes the described cameras as they are and needs '
                          f"rig.cameras.{unknown[0]}.position_mm and aim_mm)")
    names = list(cfg["images"]["cameras"])
    cams = {n: c_.with_pose(c_.R, c_.t) for n, c_ in zip(names, rig.cameras(), strict=True)}
    cams = {n: Camera(c_.K, c_.dist, c_.R, c_.t, c_.image_size, n) for n, c_ in cams.items()}
    return RigCalibration(cams, None, "the rig description's world frame",
                          {"method": "rig description (the twin's exact cameras)"})


# ------------------------------------------------------------------------------- boards
def _detections(cfg: Config, cam: str, files: dict, say):
    from panodic.calib.zhang import Pattern, detect_in_images

    c = cfg["calibration"]
    cols, rows = c["checkerboard_inner_corners"]
    keys = list(files)
    if c.get("board_type", "checkerboard") == "dot_grid":
        from panodic.calib.dot_grid import DotGrid, detect_grid_in_images

        images = [read_grey_image(files[k]) for k in keys]
        det, _ = detect_grid_in_images(images, DotGrid(cols, rows, c["checkerboard_square_mm"]),
                                       keys)
    else:
        pattern = Pattern("checkerboard", cols, rows, c["checkerboard_square_mm"])
        det = detect_in_images([files[k] for k in keys], pattern, names=keys)
    say(f"  {cam}: board found in {len(det.names)} of {len(keys)} images")
    return det


def _board_calibration(cfg: Config, say) -> RigCalibration:
    from panodic.calib.zhang import calibrate_intrinsics

    names = list(cfg["images"]["cameras"])
    pairs = board_pairs(cfg)
    say(f"calibrating {len(names)} cameras from their boards")
    intr = {}
    for cam in names:
        det = _detections(cfg, cam, pairs[cam], say)
        try:
            intr[cam] = calibrate_intrinsics(det, name=cam)
        except PanodicError as exc:
            raise CalibrationError(f"calibration.checkerboard_pattern: camera {cam!r}: "
                                   f"{exc}") from None
    poses, pair_report = chain_camera_poses(intr, names, where="calibration.checkerboard_pattern",
                                            say=say)
    report = {"method": "boards seen by several cameras (Zhang intrinsics, stereo poses)",
              "cameras": {n: {"rms_px": float(r.rms_px), "views_used": len(r.views_used),
                              "coverage": float(r.coverage)} for n, r in intr.items()},
              "pairs": pair_report}
    cams = {}
    for n in names:
        k = intr[n].camera
        cams[n] = Camera(k.K, k.dist, poses[n][0], poses[n][1], k.image_size, n)
    return RigCalibration(cams, None, f"camera {names[0]!r}'s frame (mm)", report)


# ------------------------------------------------------------------------------ 3-D target
def _intrinsics(cfg: Config, say) -> dict:
    """Each camera's checkerboard intrinsics (its own boards; no pairing needed)."""
    from panodic.calib.zhang import calibrate_intrinsics

    out = {}
    if cfg["calibration"]["intrinsics"] != "checkerboard":
        return out
    for cam, files in board_pairs(cfg).items():
        det = _detections(cfg, cam, files, say)
        try:
            out[cam] = calibrate_intrinsics(det, fix_k3=False, name=cam)
        except PanodicError as exc:
            raise CalibrationError(f"calibration.checkerboard_pattern: camera {cam!r}: "
                                   f"{exc}") from None
    return out


def _target_calibration(cfg: Config, say) -> RigCalibration:
    from panodic.io.target_files import read_target_csv

    c = cfg["calibration"]
    names = list(cfg["images"]["cameras"])
    rows, cols = c["target_grid"]
    centers = list(c["target_center_columns"])
    if len(centers) != len(names):
        raise ConfigError(f"calibration.target_center_columns lists {len(centers)} columns for "
                          f"{len(names)} cameras (images.cameras); give one per camera")
    target = read_target_csv(cfg.resolve(c["target_file"]))
    if len(target) != rows * cols:
        raise ConfigError(f"calibration.target_file {cfg.resolve(c['target_file'])} lists "
                          f"{len(target)} dots but calibration.target_grid is {rows} x {cols}")
    order = np.argsort(target.ids, kind="stable")
    pts = target.points[order]  # row-major over the grid, as listed
    say(f"calibrating {len(names)} cameras on the 3-D target ({rows} x {cols} dots, "
        f"{c['target_model']})")
    intr = _intrinsics(cfg, say)
    if c["target_model"] == "pinhole" and not intr:
        raise ConfigError('calibration.target_model = "pinhole" needs the cameras\' intrinsics: '
                          'calibration.intrinsics = "checkerboard" with its boards')
    cams, models, report = {}, {}, {"method": f"3-D target ({c['target_model']})",
                                    "cameras": {}, "dots": {}}
    for cam, label in zip(names, centers, strict=True):
        path = cfg.resolve(c["images_pattern"].format(camera=cam))
        where = f"calibration.images_pattern: camera {cam!r} ({path})"
        try:
            image = read_grey_image(path)
        except PanodicError as exc:
            raise CalibrationError(f"{where}: {exc}") from None
        dot_px = c["target_dot_size_px"] or image.shape[1] / 40.0
        ids, xy = cylinder_target_labels(image, rows, cols, int(label), dot_px, where)
        size = (image.shape[1], image.shape[0])
        entry = {"dots_used": int(len(ids)), "source": str(path)}
        lens = intr[cam].camera if cam in intr else None
        if lens is not None:
            entry["checkerboard_rms_px"] = float(intr[cam].rms_px)
        cams[cam], entry["rms_px"] = target_camera(pts, ids, xy, size, cam, c["target_model"],
                                                   lens)
        if c["target_model"] == "dlt" and lens is not None:
            models[cam] = lens.to_dict()
        report["cameras"][cam] = entry
        report["dots"][cam] = {"xy_px": xy.tolist(), "points_mm": pts[ids].tolist()}
        say(f"  {cam}: {len(ids)} dots, reprojection RMS {entry['rms_px']:.3f} px")
    refraction = {"model": DISTORTED_DLT, "intrinsics": models} if models else None
    return RigCalibration(cams, refraction, f"the 3-D target's frame ({c['target_file']})",
                          report)
