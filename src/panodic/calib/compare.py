"""How far did the cameras move? Compare two calibrations of the same rig (issue #11).

For every camera present in both calibrations: the displacement of its projection centre (mm), the
rotation between the two orientations (deg), the relative change of the focal lengths (%), the
shift of the principal point (px) and the mean image shift of points of a working volume (px).
The consequence that matters is the **3-D error**: world points of the working volume are imaged
by the *new* cameras and reconstructed with the *old* calibration; the RMS and maximum distance to
the true points is what an experiment would suffer from using the stale calibration.

Both calibrations must be expressed in the same world frame (the same target placement, or
``relative_to`` a camera present in both, which re-expresses each rig in that camera's frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from panodic.camera.dlt import triangulate_dlt
from panodic.errors import InputError

__all__ = ["CameraChange", "CalibrationComparison", "compare_calibrations", "convergence_point"]


@dataclass(frozen=True)
class CameraChange:
    """Change of one camera between calibration ``a`` (old) and ``b`` (new)."""

    name: str
    translation_mm: float
    rotation_deg: float
    focal_change_pct: float
    principal_point_shift_px: float
    image_shift_px: float

    def to_dict(self) -> dict:
        return {k: (v if isinstance(v, str) else float(v)) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class CalibrationComparison:
    """Result of :func:`compare_calibrations`.

    ``error_3d_rms_mm`` / ``error_3d_max_mm`` are NaN when fewer than two cameras are shared.
    """

    cameras: tuple[CameraChange, ...]
    error_3d_rms_mm: float
    error_3d_max_mm: float
    volume_center: np.ndarray
    volume_half_size_mm: float
    threshold_mm: float | None = None

    @property
    def exceeds_threshold(self) -> bool:
        return self.threshold_mm is not None and bool(self.error_3d_max_mm > self.threshold_mm)

    def to_dict(self) -> dict:
        return {
            "cameras": [c.to_dict() for c in self.cameras],
            "error_3d_rms_mm": float(self.error_3d_rms_mm),
            "error_3d_max_mm": float(self.error_3d_max_mm),
            "volume_center_mm": np.asarray(self.volume_center).tolist(),
            "volume_half_size_mm": float(self.volume_half_size_mm),
            "threshold_mm": self.threshold_mm,
            "exceeds_threshold": self.exceeds_threshold,
        }


def convergence_point(cameras) -> np.ndarray:
    """The world point closest (least squares) to the optical axes of the cameras, (3,) mm.

    Raises :class:`InputError` for one camera or parallel axes (the point is then undefined).
    """
    normal = np.zeros((3, 3))
    rhs = np.zeros(3)
    for cam in cameras:
        axis = np.asarray(cam.R, dtype=float)[2]  # optical axis in world coordinates
        proj = np.eye(3) - np.outer(axis, axis)
        normal += proj
        rhs += proj @ np.asarray(cam.center, dtype=float)
    if np.linalg.cond(normal) > 1e10:
        raise InputError(
            "the optical axes are parallel or only one camera is given, so the working volume "
            "has no convergence point: give its centre (volume_center; panodic calibrate "
            "compare --volume-center-mm X Y Z)"
        )
    return np.linalg.solve(normal, rhs)


def _focal(cam) -> np.ndarray:
    k = np.asarray(cam.K, dtype=float)
    return np.array([k[0, 0], k[1, 1]]) / k[2, 2]


def _principal_point(cam) -> np.ndarray:
    k = np.asarray(cam.K, dtype=float)
    return k[:2, 2] / k[2, 2]


def _in_frame_of(cameras: Mapping, ref: str) -> dict:
    """Re-express every camera pose in the frame of camera ``ref`` (needs ``with_pose``)."""
    r0, t0 = np.asarray(cameras[ref].R), np.asarray(cameras[ref].t)
    out = {}
    for name, cam in cameras.items():
        r = np.asarray(cam.R) @ r0.T  # cam_from_ref = cam_from_world @ world_from_ref
        out[name] = cam.with_pose(r, np.asarray(cam.t) - r @ t0)
    return out


def _volume_grid(center: np.ndarray, half: float, n: int) -> np.ndarray:
    s = np.linspace(-half, half, n)
    g = np.stack(np.meshgrid(s, s, s, indexing="ij"), axis=-1).reshape(-1, 3)
    return g + center


def compare_calibrations(
    old: Mapping[str, object],
    new: Mapping[str, object],
    *,
    volume_center=None,
    volume_half_size_mm: float = 10.0,
    n_per_axis: int = 7,
    relative_to: str | None = None,
    threshold_mm: float | None = None,
) -> CalibrationComparison:
    """Compare two calibrations of the same cameras.

    Parameters
    ----------
    old, new : mapping name -> Camera (or DLTCamera)
        The earlier and the later calibration, in the same world frame.
    volume_center : (3,) mm, optional
        Centre of the working volume; default: the convergence point of the old optical axes.
    volume_half_size_mm : float
        Half the edge of the cubic working volume.
    n_per_axis : int
        Grid points per axis in the volume (``n**3`` points).
    relative_to : str, optional
        Express both rigs in this camera's frame first (it then shows zero motion).
    threshold_mm : float, optional
        3-D error above which :attr:`CalibrationComparison.exceeds_threshold` is True.
    """
    shared = [n for n in old if n in new]
    if not shared:
        raise InputError(
            f"the calibrations share no camera name (old: {sorted(old)}, new: {sorted(new)}); "
            "name the cameras alike in both files, or pair them by position "
            "(panodic calibrate compare --by-order)"
        )
    if relative_to is not None:
        if relative_to not in shared:
            raise InputError(f"relative_to (--relative-to) {relative_to!r} is not a camera of "
                             f"both calibrations: {shared}")
        old, new = _in_frame_of(old, relative_to), _in_frame_of(new, relative_to)
    center = (
        convergence_point([old[n] for n in shared])
        if volume_center is None
        else np.asarray(volume_center, dtype=float).reshape(3)
    )
    pts = _volume_grid(center, float(volume_half_size_mm), int(n_per_axis))
    changes, xy_new = [], []
    for name in shared:
        a, b = old[name], new[name]
        rot = Rotation.from_matrix(np.asarray(b.R) @ np.asarray(a.R).T)
        xa, _ = a.project(pts)
        xb, _ = b.project(pts)
        xy_new.append(xb)
        changes.append(
            CameraChange(
                name=name,
                translation_mm=float(np.linalg.norm(np.asarray(b.center) - np.asarray(a.center))),
                rotation_deg=float(np.degrees(rot.magnitude())),
                focal_change_pct=float(100.0 * np.mean(_focal(b) / _focal(a) - 1.0)),
                principal_point_shift_px=float(
                    np.linalg.norm(_principal_point(b) - _principal_point(a))
                ),
                image_shift_px=float(np.nanmean(np.linalg.norm(xb - xa, axis=1))),
            )
        )
    rms = mx = float("nan")
    if len(shared) >= 2:
        cams_old = [old[n] for n in shared]
        ideal = [
            c.undistort_points(xy) if hasattr(c, "undistort_points") else xy
            for c, xy in zip(cams_old, xy_new, strict=True)
        ]
        rec = triangulate_dlt(cams_old, ideal)
        err = np.linalg.norm(rec - pts, axis=1)
        rms, mx = float(np.sqrt(np.nanmean(err**2))), float(np.nanmax(err))
    return CalibrationComparison(
        tuple(changes), rms, mx, center, float(volume_half_size_mm), threshold_mm
    )
