"""Calibration of MultiDIC's sample camera pair (201, 202) from its real data (METHODS §3, §4).

The recipe is the paper's: lens distortion from checkerboards first (Zhang, :mod:`.zhang`), then
an 11-parameter DLT per camera against the cylindrical dot target (20 rows x 14 columns of
square dots on a cylinder of radius 57 mm, z = 10..238 mm; true coordinates in
``exported_text/calibrationObject_P3d_20x14x3.csv``), from the undistorted dot centres
(:mod:`.dots`). Shared dots are then reconstructed from the two views and compared with their
true coordinates (MultiDIC's own figure on its 100 shared dots: RMS 0.060 mm).

The columns of the target all look alike, so which printed column a detected column is cannot
be told from the dots: ``center_columns`` gives, per camera, the printed (1-based) label of the
column nearest the image centre (6 for camera 201 and 9 for 202 in the sample images; the
numbers are printed on the target). A common error in these labels only rotates the world frame
about the cylinder axis.

A second model is fitted to the same dots: PnP from the checkerboard intrinsics, then K and the
distortion refined on the 3-D target by :func:`panodic.calib.bundle.bundle_adjust`
(``MultiDICCalibration.pinhole``; these cameras take measured pixels directly).

The DLT cameras work on **undistorted** pixels: undistort measured points with
``MultiDICCalibration.intrinsics[name].undistort_points`` (or :meth:`MultiDICCalibration.undistort`)
before triangulating with them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from panodic.calib.bundle import Observations, bundle_adjust, pnp_pose
from panodic.calib.dots import detect_dots, order_cylinder_columns
from panodic.calib.zhang import Pattern, calibrate_intrinsics, detect_in_images
from panodic.camera.dlt import DLTCamera, estimate_dlt, triangulate_dlt
from panodic.camera.pinhole import Camera
from panodic.errors import CalibrationError, PanodicError

__all__ = ["MultiDICCalibration", "calibrate_multidic", "calibrate_multidic_pair", "TARGET_SHAPE"]

TARGET_SHAPE = (20, 14)  # rows (z) x columns (angle)
CHECKERBOARD = Pattern("checkerboard", 14, 19, 10.0)  # 15 x 20 squares of 10 mm
DEFAULT_CENTER_COLUMNS = {"201": 6, "202": 9}
DOT_SIZE_PX = 60.0  # the square dots are ~45 px wide in the 2464 x 3280 images
MAX_DLT_RMS_PX = 2.0  # a wrong target file or column labelling gives tens of px


@dataclass(frozen=True, eq=False)
class MultiDICCalibration:
    """Everything :func:`calibrate_multidic` measured.

    Attributes
    ----------
    cameras : dict name -> DLTCamera (undistorted pixels -> world mm, target frame)
    intrinsics : dict name -> Camera (checkerboard K + distortion; identity pose)
    labels : dict name -> (N, 2) int array of (row, column) target indices (0-based)
    xy_px : dict name -> (N, 2) float array, measured dot centres (distorted image)
    xy_undistorted_px : dict name -> (N, 2) float array
    dlt_rms_px : dict name -> float, DLT reprojection RMS
    checkerboard_rms_px : dict name -> float
    shared_labels : (M, 2) int array, dots seen by both cameras (restricted to ``compare_columns``)
    reconstructed : (M, 3) float array, mm (DLT cameras)
    truth : (M, 3) float array, mm
    pinhole : dict name -> Camera
        Alternative model: PnP on the dots from the checkerboard intrinsics, then K and distortion
        refined on the 3-D target by bundle adjustment (target frame; takes *measured* pixels).
    pinhole_rms_px : dict name -> float
    reconstructed_pinhole : (M, 3) float array, mm (the same shared dots, pinhole cameras)
    """

    cameras: dict
    intrinsics: dict
    labels: dict
    xy_px: dict
    xy_undistorted_px: dict
    dlt_rms_px: dict
    checkerboard_rms_px: dict
    shared_labels: np.ndarray
    reconstructed: np.ndarray
    truth: np.ndarray
    pinhole: dict
    pinhole_rms_px: dict
    reconstructed_pinhole: np.ndarray

    @property
    def errors_mm(self) -> np.ndarray:
        """Per shared dot 3-D error vector, (M, 3) mm."""
        return self.reconstructed - self.truth

    @property
    def rms_3d_mm(self) -> float:
        """RMS 3-D error of the shared dots reconstructed with the DLT cameras, mm."""
        return float(np.sqrt(np.mean(np.sum(self.errors_mm**2, axis=1))))

    @property
    def rms_3d_pinhole_mm(self) -> float:
        """The same with the refined pinhole cameras, mm."""
        err = self.reconstructed_pinhole - self.truth
        return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))

    def undistort(self, name: str, xy_px) -> np.ndarray:
        """Measured pixels of camera ``name`` -> the undistorted pixels its DLT camera expects."""
        return self.intrinsics[name].undistort_points(xy_px)


def _truth(data_dir: Path) -> np.ndarray:
    path = data_dir / "exported_text" / "calibrationObject_P3d_20x14x3.csv"
    try:
        pts = np.loadtxt(path, delimiter=",", comments="#")
    except OSError:
        raise CalibrationError(f"target coordinates not found: {path}") from None
    if pts.shape != (TARGET_SHAPE[0] * TARGET_SHAPE[1], 3):
        raise CalibrationError(f"{path} holds {pts.shape} values; expected 280 x 3 (20 x 14 dots)")
    return pts.reshape(TARGET_SHAPE[0], TARGET_SHAPE[1], 3)


def _intrinsics(data_dir: Path, name: str, step: int) -> tuple[Camera, float]:
    folder = data_dir / "BAcheckerboardImages" / name
    images = sorted(folder.glob("*.jpg"))[::step]
    if not images:
        raise CalibrationError(f"no checkerboard images (*.jpg) in {folder}")
    result = calibrate_intrinsics(detect_in_images(images, CHECKERBOARD), fix_k3=False, name=name)
    return result.camera, result.rms_px


def _target_dots(image_path: Path, center_label: int):
    image = cv2.imread(os.fspath(image_path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise CalibrationError(f"cannot read the calibration-object image {image_path}")
    dots = detect_dots(image, dot_size_px=DOT_SIZE_PX)
    columns = order_cylinder_columns(dots.xy, TARGET_SHAPE[0], dots.area_px)
    if len(columns) < 2:
        raise CalibrationError(
            f"{image_path}: only {len(columns)} complete column(s) of {TARGET_SHAPE[0]} dots "
            "found; "
            "the target must be upright, lit and in focus"
        )
    center_x = image.shape[1] / 2.0
    j0 = int(np.argmin([abs(float(np.mean(c[:, 0])) - center_x) for c in columns]))
    labels, xy = [], []
    for j, col in enumerate(columns):
        c = center_label - 1 + (j - j0)  # 0-based target column
        if 0 <= c < TARGET_SHAPE[1]:
            labels.extend((r, c) for r in range(TARGET_SHAPE[0]))
            xy.append(col)
    return np.array(labels, dtype=int), np.vstack(xy)


def calibrate_multidic(
    data_dir,
    names=("201", "202"),
    center_columns: dict | None = None,
    checkerboard_step: int = 1,
    compare_columns=range(4, 9),
) -> MultiDICCalibration:
    """Calibrate MultiDIC's sample pair: checkerboard intrinsics, dot DLT, two-view check.

    Parameters
    ----------
    data_dir : path
        The MultiDIC sample folder (``BAcheckerboardImages``, ``calibrationObjectImages``,
        ``exported_text``).
    names : the two camera names (sub-folders / image stems)
    center_columns : dict name -> printed 1-based label of the column nearest the image centre
    checkerboard_step : int
        Use every ``step``-th checkerboard image (faster, less accurate intrinsics).
    compare_columns : iterable of 0-based target columns
        Shared dots in these columns are reconstructed (default: MultiDIC's 100 shared dots,
        printed columns 5..9).
    """
    data_dir = Path(data_dir)
    centers = dict(DEFAULT_CENTER_COLUMNS, **(center_columns or {}))
    truth = _truth(data_dir)
    cams, intr, labels, xy_raw, xy_und, dlt_rms, cb_rms = {}, {}, {}, {}, {}, {}, {}
    pinhole, pinhole_rms = {}, {}
    flat_truth = truth.reshape(-1, 3)
    for name in names:
        intr[name], cb_rms[name] = _intrinsics(data_dir, name, int(checkerboard_step))
        image = data_dir / "calibrationObjectImages" / f"{name}.jpg"
        lab, xy = _target_dots(image, int(centers[name]))
        und = intr[name].undistort_points(xy)
        try:
            fit = estimate_dlt(truth[lab[:, 0], lab[:, 1]], und)
        except PanodicError as exc:
            raise CalibrationError(
                f"{image}: the dots do not fit the target coordinates ({exc}); check the target "
                f"file and center_columns[{name!r}]"
            ) from None
        if fit.rms_px > MAX_DLT_RMS_PX:
            raise CalibrationError(
                f"{image}: the dots do not fit the target coordinates (DLT RMS {fit.rms_px:.2f} px "
                f"> {MAX_DLT_RMS_PX} px); check the target file and center_columns[{name!r}]"
            )
        cams[name] = fit.camera(intr[name].image_size, name)
        labels[name], xy_raw[name], xy_und[name], dlt_rms[name] = lab, xy, und, fit.rms_px
        obs = Observations(lab[:, 0] * TARGET_SHAPE[1] + lab[:, 1], xy)
        start = pnp_pose(intr[name], flat_truth, obs)
        ba = bundle_adjust(
            [start], flat_truth, [obs], refine_intrinsics=True, refine_distortion=True
        )
        pinhole[name], pinhole_rms[name] = ba.cameras[0], ba.rms_px
    a, b = names
    keys_b = {tuple(lab): k for k, lab in enumerate(labels[b])}
    cols = set(compare_columns)
    pairs = [
        (k, keys_b[tuple(lab)])
        for k, lab in enumerate(labels[a])
        if tuple(lab) in keys_b and lab[1] in cols
    ]
    if not pairs:
        raise CalibrationError(f"cameras {a} and {b} share no dots in columns {sorted(cols)}")
    ia, ib = np.array(pairs).T
    rec = triangulate_dlt([cams[a], cams[b]], [xy_und[a][ia], xy_und[b][ib]])
    rec_pin = triangulate_dlt(
        [pinhole[a], pinhole[b]],
        [pinhole[a].undistort_points(xy_raw[a][ia]), pinhole[b].undistort_points(xy_raw[b][ib])],
    )
    shared = labels[a][ia]
    return MultiDICCalibration(
        cams,
        intr,
        labels,
        xy_raw,
        xy_und,
        dlt_rms,
        cb_rms,
        shared,
        rec,
        truth[shared[:, 0], shared[:, 1]],
        pinhole,
        pinhole_rms,
        rec_pin,
    )


def calibrate_multidic_pair(data_dir, **kwargs) -> dict[str, DLTCamera]:
    """The DLT cameras of :func:`calibrate_multidic` (they expect **undistorted** pixels)."""
    return calibrate_multidic(data_dir, **kwargs).cameras
