"""Model-free refraction correction by warping functions (METHODS §8, the paper's biprism method).

Per virtual view: a DLT fitted to (water pixel ↔ X_air) pairs from the in-water images of a
calibration object whose 3-D points ``X_air`` were reconstructed in air; the closed-form
disparities ``d(p) = π_DLT(X_air) − p`` move each water pixel to where the DLT would see the true
point; a smooth tensor B-spline warp ``d(x, y)`` fitted to them (robustly, over the view's half of
the image) corrects every later pixel before DLT triangulation: ``p' = p + d(p)`` (no resampling).

The warp is exact only on the calibration surface: flat refraction makes a non-central camera, which
no 2-D warp of one central model reproduces at other depths. :func:`fit_warp_view` reports the
fit; the digital-twin tests measure how the error grows away from the calibration depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points
from panodic.camera.dlt import DLTCamera, estimate_dlt
from panodic.errors import CalibrationError
from panodic.morph.field import Axis, SplineField, active_from_mask, robust_fit_field
from panodic.optics.rays import RayBundle


@dataclass(frozen=True, eq=False)
class WarpCorrectedView:
    """A DLT view whose pixels are first moved by a fitted warp: ``p' = p + d(p)``.

    ``rays(xy)`` leave the DLT centre through the corrected pixels; ``project(X)`` inverts the
    warp by fixed-point iteration ``p ← π(X) − d(p)`` (converges because |∇d| ≪ 1).
    """

    camera: DLTCamera
    warp: SplineField
    name: str = ""

    @property
    def image_size(self) -> tuple[int, int]:
        return self.camera.image_size

    @property
    def center(self) -> np.ndarray:
        return self.camera.center

    def correct(self, xy_px) -> np.ndarray:
        """Corrected pixel positions (N, 2); NaN where the warp is undefined (off its support)."""
        xy = as_points(xy_px, 2, "xy_px")
        return xy + self.warp(xy)

    def rays(self, xy_px) -> RayBundle:
        q = self.correct(xy_px)
        ok = np.all(np.isfinite(q), axis=1)
        d = self.camera.ray_directions(np.where(ok[:, None], q, 0.0))
        o = np.repeat(self.camera.center[None, :], len(q), axis=0)
        return RayBundle(o, d, ok)

    def project(self, points_in_world, iterations: int = 30) -> tuple[np.ndarray, np.ndarray]:
        q, ok = self.camera.project(points_in_world)
        p = q.copy()
        for _ in range(iterations):
            step = q - self.warp(p)
            done = np.all(np.abs(step - p) < 1e-10, axis=1)
            p = step
            if np.all(done | ~np.all(np.isfinite(p), axis=1)):
                break
        ok = ok & np.all(np.isfinite(p), axis=1)
        return np.where(ok[:, None], p, np.nan), ok


@dataclass(frozen=True)
class WarpFit:
    """Result of one view's warp calibration (px)."""

    view: WarpCorrectedView
    dlt_rms_px: float
    disparity_max_px: float
    residual_rms_px: float
    inliers: np.ndarray


def fit_warp_view(
    xy_px,
    points_air,
    image_size,
    *,
    control_points: tuple[int, int] | None = None,
    region_px=None,
    smoothing: float = 1e-4,
    floor_px: float = 0.2,
    name: str = "",
) -> WarpFit:
    """Calibrate one virtual view: DLT on (pixel ↔ X_air), closed-form disparities, spline warp.

    Parameters
    ----------
    xy_px : (N, 2) float array, px
        Undistorted pixel positions of the calibration points in this view's in-water image.
    points_air : (N, 3) float array, mm
        The same material points reconstructed in air (world frame).
    image_size : (width_px, height_px)
    control_points : (nx, ny), optional
        Stiffness of the warp (per axis). Default: one control point per ~40 px of the region
        (6 to 32 per axis), fine enough to follow the disparity kink along an edge of the object.
    region_px : (M, 2) float array, optional
        Pixels of the view's valid half-image; only control points touching it are fitted, so the
        warp never extends across the split line. Defaults to the calibration pixels.
    floor_px : float
        Residuals below this are never rejected as outliers: the disparity field has a kink where
        two faces of the calibration object meet, which the smooth warp only approximates, and
        those points must stay in the fit. Gross DIC mismatches are far larger.
    """
    xy = as_points(xy_px, 2, "xy_px")
    X = as_points(points_air, 3, "points_air")
    if len(xy) != len(X):
        raise CalibrationError(f"{len(xy)} pixels but {len(X)} air points; they must be pairs")
    if len(xy) < 30:
        raise CalibrationError(
            f"only {len(xy)} calibration matches in view {name!r}; the warp "
            "needs at least 30 spread over the half-image"
        )
    dlt = estimate_dlt(X, xy, refine=True)
    cam = dlt.camera(image_size, name=name)
    q, ok = cam.project(X)
    disparity = q - xy
    region = xy if region_px is None else as_points(region_px, 2, "region_px")
    lo = np.minimum(region.min(axis=0), xy.min(axis=0)) - 1.0
    hi = np.maximum(region.max(axis=0), xy.max(axis=0)) + 1.0
    if control_points is None:
        control_points = tuple(int(np.clip(round(e / 40.0), 6, 32)) for e in hi - lo)
    ax, ay = Axis(lo[0], hi[0], control_points[0]), Axis(lo[1], hi[1], control_points[1])
    active = active_from_mask(ax, ay, region)
    field, inliers = robust_fit_field(
        xy[ok], disparity[ok], ax, ay, smoothing=smoothing, active=active, floor_px=floor_px
    )
    resid = np.linalg.norm(field(xy[ok][inliers]) - disparity[ok][inliers], axis=1)
    full_inliers = np.zeros(len(xy), bool)
    full_inliers[np.flatnonzero(ok)[inliers]] = True
    return WarpFit(
        WarpCorrectedView(cam, field, name),
        float(dlt.rms_px),
        float(np.max(np.linalg.norm(disparity, axis=1))),
        float(np.sqrt(np.mean(resid**2))),
        full_inliers,
    )
