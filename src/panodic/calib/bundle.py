"""Joint bundle adjustment of cameras observing a known 3-D target (METHODS §4, issue #5).

One world frame for all cameras: the target's. Each camera sees some of the target points (a
camera of the biprism rig sees two faces of the prismatic dot target); its pose is initialised by
PnP with its known intrinsics (:func:`pnp_pose`), then all poses -- and optionally the
intrinsics, the distortion and the target geometry -- are refined together by
``scipy.optimize.least_squares`` on the reprojection error, with a sparse Jacobian
(``jac_sparsity``: a residual depends only on its camera's parameters and its point) and an
optional robust loss.

When the target geometry is refined, each point is tied to its nominal position by a prior of
standard deviation ``target_sigma_mm``; this keeps the world frame (the gauge) where the nominal
target puts it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix
from scipy.spatial.transform import Rotation

from panodic._util import as_points
from panodic.camera.pinhole import Camera, distort_normalized
from panodic.errors import CalibrationError, ConvergenceError, InputError

__all__ = ["Observations", "BundleResult", "pnp_pose", "bundle_adjust"]


def validate_observation(obs) -> None:
    """Normalise ``obs.point_ids`` (int64, (M,)) and ``obs.xy_px`` ((M, 2) float) in place on a
    frozen observation dataclass; one id per image point, or :class:`InputError`."""
    ids = np.asarray(obs.point_ids, dtype=np.int64).reshape(-1)
    xy = as_points(obs.xy_px, 2, "xy_px")
    if ids.shape[0] != xy.shape[0]:
        raise InputError(f"{ids.shape[0]} point ids but {xy.shape[0]} image points")
    object.__setattr__(obs, "point_ids", ids)
    object.__setattr__(obs, "xy_px", xy)


@dataclass(frozen=True)
class Observations:
    """What one camera sees: ``xy_px[k]`` is the image of target point ``point_ids[k]``."""

    point_ids: np.ndarray
    xy_px: np.ndarray

    def __post_init__(self):
        validate_observation(self)


@dataclass(frozen=True, eq=False)
class BundleResult:
    """Outcome of :func:`bundle_adjust`.

    Attributes
    ----------
    cameras : tuple of Camera (cam_from_target poses)
    target_points : (P, 3) float64 array, mm (the nominal points unless refined)
    rms_px : float, RMS reprojection distance over all observations
    residuals_px : tuple of (M_c', 2) arrays, projected minus observed, per camera (inliers only)
    n_evaluations : int
    inliers : tuple of (M_c,) bool arrays, observations used in the final solve
    """

    cameras: tuple
    target_points: np.ndarray
    rms_px: float
    residuals_px: tuple
    n_evaluations: int
    inliers: tuple = ()


def pnp_pose(camera: Camera, target_points, obs: Observations) -> Camera:
    """``camera`` (known K and distortion) with its pose from PnP on the observed target points.

    Uses ``cv2.SOLVEPNP_SQPNP`` (global, any configuration of >= 4 points) refined by
    ``cv2.solvePnPRefineLM``.
    """
    pts = as_points(target_points, 3, "target_points")[obs.point_ids]
    if len(pts) < 4:
        raise CalibrationError(
            f"camera {camera.name!r} sees {len(pts)} target points; PnP needs >= 4"
        )
    obj = pts.reshape(-1, 1, 3).astype(np.float64)
    img = obs.xy_px.reshape(-1, 1, 2).astype(np.float64)
    K, dist = np.array(camera.K), np.array(camera.dist)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_SQPNP)
    if not ok:
        raise CalibrationError(f"PnP failed for camera {camera.name!r}; check the point ids")
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec, tvec)
    rot = Rotation.from_rotvec(rvec.ravel()).as_matrix()
    return camera.with_pose(rot, tvec.ravel())


# ------------------------------------------------------------------------------ parameters
class _Layout:
    """Unknowns: per camera [rotvec 3, t 3, (fx fy cx cy), (k1 k2 p1 p2 k3)], then the points."""

    def __init__(self, n_cams, n_points, intrinsics, distortion, target):
        self.per_cam = 6 + (4 if intrinsics else 0) + (5 if distortion else 0)
        self.n_cams, self.n_points = n_cams, n_points
        self.intrinsics, self.distortion, self.target = intrinsics, distortion, target
        self.size = n_cams * self.per_cam + (3 * n_points if target else 0)

    def pack(self, cams, points):
        out = []
        for c in cams:
            out += [Rotation.from_matrix(c.R).as_rotvec(), c.t]
            if self.intrinsics:
                out.append([c.K[0, 0], c.K[1, 1], c.K[0, 2], c.K[1, 2]])
            if self.distortion:
                out.append(c.dist)
        if self.target:
            out.append(points.ravel())
        return np.concatenate([np.asarray(v, float).ravel() for v in out])

    def camera_block(self, c):
        return slice(c * self.per_cam, (c + 1) * self.per_cam)

    def point_block(self, p):
        base = self.n_cams * self.per_cam
        return slice(base + 3 * p, base + 3 * p + 3)

    def unpack_camera(self, x, c, template: Camera):
        v = x[self.camera_block(c)]
        rot = Rotation.from_rotvec(v[:3]).as_matrix()
        K, dist, k = template.K.copy(), template.dist.copy(), 6
        if self.intrinsics:
            K[0, 0], K[1, 1], K[0, 2], K[1, 2] = v[6:10]
            k = 10
        if self.distortion:
            dist = v[k : k + 5]
        return rot, v[3:6], K, dist

    def points(self, x, nominal):
        if not self.target:
            return nominal
        return x[self.n_cams * self.per_cam :].reshape(-1, 3)


def _project(rot, t, K, dist, pts):
    cam = pts @ rot.T + t
    xn = cam[:, :2] / cam[:, 2:3]
    xd = distort_normalized(xn, dist)
    return np.column_stack(
        [K[0, 0] * xd[:, 0] + K[0, 1] * xd[:, 1] + K[0, 2], K[1, 1] * xd[:, 1] + K[1, 2]]
    )


def _sparsity(layout: _Layout, observations, target_sigma):
    n_res = 2 * sum(len(o.point_ids) for o in observations) + (
        3 * layout.n_points if layout.target else 0
    )
    sp = lil_matrix((n_res, layout.size), dtype=np.int8)
    row = 0
    for c, obs in enumerate(observations):
        m = len(obs.point_ids)
        sp[row : row + 2 * m, layout.camera_block(c)] = 1
        if layout.target:
            for k, p in enumerate(obs.point_ids):
                sp[row + 2 * k : row + 2 * k + 2, layout.point_block(p)] = 1
        row += 2 * m
    if layout.target:
        for p in range(layout.n_points):
            sp[row + 3 * p : row + 3 * p + 3, layout.point_block(p)] = np.eye(3, dtype=np.int8)
    return sp.tocsr()


def _solve(cams, nominal, obs, layout, sigma, loss, f_scale_px, max_nfev, tol, x_scale):
    refine_target = layout.target

    def residuals(x):
        pts = layout.points(x, nominal)
        out = []
        for c, o in enumerate(obs):
            rot, t, K, dist = layout.unpack_camera(x, c, cams[c])
            out.append((_project(rot, t, K, dist, pts[o.point_ids]) - o.xy_px).ravel())
        if refine_target:
            out.append(((pts - nominal) / sigma).ravel())
        return np.concatenate(out)

    x0 = layout.pack(cams, nominal)
    try:
        sol = least_squares(
            residuals,
            x0,
            jac_sparsity=_sparsity(layout, obs, sigma),
            method="trf",
            x_scale=x_scale,
            loss=loss,
            f_scale=f_scale_px,
            ftol=tol,
            xtol=tol,
            gtol=tol,
            max_nfev=max_nfev,
        )
    except ValueError as exc:
        raise ConvergenceError(f"bundle adjustment failed: {exc}") from None
    if sol.status < 0 or not np.all(np.isfinite(sol.x)):
        raise ConvergenceError(f"bundle adjustment did not converge: {sol.message}")
    pts = layout.points(sol.x, nominal).copy()
    out_cams, res = [], []
    for c, o in enumerate(obs):
        rot, t, K, dist = layout.unpack_camera(sol.x, c, cams[c])
        out_cams.append(Camera(K, dist, rot, t, cams[c].image_size, cams[c].name))
        res.append(_project(rot, t, K, dist, pts[o.point_ids]) - o.xy_px)
    return out_cams, pts, res, int(sol.nfev)


def bundle_adjust(
    cameras: Sequence[Camera],
    target_points,
    observations: Sequence[Observations],
    *,
    refine_intrinsics: bool = False,
    refine_distortion: bool = False,
    refine_target: bool = False,
    target_sigma_mm: float = 0.01,
    loss: str = "linear",
    f_scale_px: float = 1.0,
    max_nfev: int | None = 200,
    tol: float = 1e-12,
    x_scale="jac",
    reject_outliers_px: float | None = None,
    max_rejection_rounds: int = 3,
) -> BundleResult:
    """Refine camera poses (and optionally intrinsics, distortion, target) on reprojection error.

    Parameters
    ----------
    cameras : sequence of Camera
        Initial cameras (e.g. from :func:`pnp_pose`); poses are ``cam_from_target``.
    target_points : (P, 3) float array, mm
        Nominal target points (the world frame).
    observations : sequence of Observations, one per camera
    refine_intrinsics : also refine fx, fy, cx, cy of every camera
    refine_distortion : also refine k1, k2, p1, p2, k3
    refine_target : also refine the target points, each tied to its nominal position with
        standard deviation ``target_sigma_mm``
    loss, f_scale_px : robust loss of ``least_squares`` ("linear", "huber", "soft_l1", "cauchy")
        and its scale in px
    tol : ftol = xtol = gtol of ``least_squares``
    x_scale : ``least_squares`` parameter scaling ("jac" adapts to the Jacobian)
    reject_outliers_px : float, optional
        After each solve, observations whose reprojection error exceeds this are dropped (and
        readmitted if they fit again) and the problem is solved again, up to
        ``max_rejection_rounds`` times. Usually faster and safer than a robust ``loss`` from a
        far start (TRF with a Cauchy loss can need thousands of evaluations).

    Raises
    ------
    InputError
        Mismatched inputs; ConvergenceError when the solver fails.
    """
    cams = list(cameras)
    obs = list(observations)
    nominal = as_points(target_points, 3, "target_points")
    if len(cams) != len(obs) or not cams:
        raise InputError(f"{len(cams)} cameras but {len(obs)} observation sets")
    for c, o in zip(cams, obs, strict=True):
        if o.point_ids.size and (o.point_ids.min() < 0 or o.point_ids.max() >= len(nominal)):
            raise InputError(
                f"camera {c.name!r} refers to target points outside 0..{len(nominal) - 1}"
            )
    layout = _Layout(len(cams), len(nominal), refine_intrinsics, refine_distortion, refine_target)
    inliers = [np.ones(len(o.point_ids), dtype=bool) for o in obs]
    nfev, rounds = 0, 1 + (int(max_rejection_rounds) if reject_outliers_px else 0)
    for _ in range(rounds):
        used = [Observations(o.point_ids[m], o.xy_px[m]) for o, m in zip(obs, inliers, strict=True)]
        fitted, pts, res, n = _solve(
            cams,
            nominal,
            used,
            layout,
            float(target_sigma_mm),
            loss,
            f_scale_px,
            max_nfev,
            tol,
            x_scale,
        )
        nfev += n
        if not reject_outliers_px:
            break
        changed = False
        for k, (cam, o) in enumerate(zip(fitted, obs, strict=True)):
            # residuals of all observations (rejected ones too) under the current solution
            err = np.linalg.norm(
                _project(cam.R, cam.t, cam.K, cam.dist, pts[o.point_ids]) - o.xy_px, axis=1
            )
            keep = err < float(reject_outliers_px)
            changed |= bool(np.any(keep != inliers[k]))
            inliers[k] = keep
        if not changed:
            break
        cams = fitted  # restart from the current solution
    allres = np.vstack(res) if res else np.zeros((0, 2))
    rms = float(np.sqrt(np.mean(np.sum(allres**2, axis=1)))) if len(allres) else 0.0
    return BundleResult(tuple(fitted), pts, rms, tuple(res), nfev, tuple(inliers))
