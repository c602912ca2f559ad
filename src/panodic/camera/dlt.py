"""The 11-parameter direct linear transformation (DLT) camera (METHODS §3).

``u = (L1 X + L2 Y + L3 Z + L4) / (L9 X + L10 Y + L11 Z + 1)`` and the same for ``v`` with
L5..L8; equivalently a 3x4 projection matrix ``P`` with ``P[2, 3]`` scaled to 1. Estimation is the
Hartley-normalised *homogeneous* solution (smallest right singular vector of the 2N x 12 system),
which, unlike MultiDIC's ``L12 = 1`` least squares, keeps working when the world origin lies on the
camera's principal plane (``P[2, 3] = 0``). An optional Levenberg–Marquardt step then minimises the
reprojection error over the 11 degrees of freedom of ``P`` (a tangent-space parametrisation of the
unit-norm 12-vector, so no element of ``P`` is ever pinned to 1).

Pixels are ``(x, y) = (column, row)``; lengths are mm. Inputs are meant to be undistorted pixels
(the paper undistorts first, then applies DLT).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg
from scipy.optimize import least_squares

from panodic._util import as_points
from panodic.camera.dlt_triangulation import triangulate_dlt
from panodic.camera.pinhole import Camera
from panodic.errors import DegenerateInputError, InputError

__all__ = [
    "DLTCamera",
    "DLTResult",
    "estimate_dlt",
    "decompose_projection",
    "triangulate_dlt",
    "projection_from_L",
]

MIN_POINTS = 6
_PLANARITY_TOL = 1e-6  # thinnest / widest principal extent of the (normalised) 3-D points
_RANK_TOL = 1e-9  # second-smallest / largest singular value of the normalised DLT system


# -- helpers ----------------------------------------------------------------------------------
def _similarity_normalizer(points: np.ndarray) -> np.ndarray:
    """Hartley's similarity: centroid to 0, mean distance to sqrt(dim); shape (dim+1, dim+1)."""
    dim = points.shape[1]
    centroid = points.mean(axis=0)
    mean_dist = np.linalg.norm(points - centroid, axis=1).mean()
    if not mean_dist > 0:
        raise DegenerateInputError(
            "all points coincide; DLT needs points spread in space and image"
        )
    s = np.sqrt(dim) / mean_dist
    tr = np.eye(dim + 1)
    tr[:dim, :dim] *= s
    tr[:dim, dim] = -s * centroid
    return tr


def _homogeneous(points: np.ndarray) -> np.ndarray:
    return np.column_stack([points, np.ones(len(points))])


def _project_with(P: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels ``(N, 2)`` and homogeneous depths ``w (N,)`` of world points under P."""
    h = points @ P[:, :3].T + P[:, 3]
    w = h[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = h[:, :2] / w[:, None]
    return xy, w


def _depth_sign(P: np.ndarray) -> float:
    d = np.linalg.det(P[:, :3])
    if d == 0:
        raise DegenerateInputError("P[:, :3] is singular: not a finite projective camera")
    return float(np.sign(d))


def projection_from_L(L) -> np.ndarray:
    """The 3x4 projection matrix of 11 DLT parameters (``P[2, 3] = 1``)."""
    params = np.asarray(L, dtype=np.float64).reshape(-1)
    if params.shape != (11,) or not np.all(np.isfinite(params)):
        raise InputError(f"L must be 11 finite DLT parameters; got shape {np.shape(L)}")
    return np.append(params, 1.0).reshape(3, 4)


def _L_from_projection(P: np.ndarray) -> np.ndarray:
    """L = P / P34 (first 11 entries); NaN when P34 ~ 0 (origin on the principal plane)."""
    p34 = P[2, 3]
    if abs(p34) <= 1e-12 * np.linalg.norm(P):
        return np.full(11, np.nan)
    return (P / p34).ravel()[:11]


# -- decomposition ----------------------------------------------------------------------------
def decompose_projection(P) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split ``P ~ K [R | t]`` by RQ decomposition with sign fixes.

    Parameters
    ----------
    P : (3, 4) float64 array
        Projection matrix of a finite camera (any scale and sign).

    Returns
    -------
    K : (3, 3) upper-triangular intrinsics, positive diagonal, ``K[2, 2] = 1`` (px; skew free).
    R : (3, 3) rotation ``cam_from_world`` with ``det R = +1``.
    t : (3,) translation ``cam_from_world``, mm.
    """
    P = np.asarray(P, dtype=np.float64)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        raise InputError(f"P must be a finite (3, 4) matrix; got shape {P.shape}")
    for _ in range(2):
        m = P[:, :3]
        if abs(np.linalg.det(m)) <= 1e-14 * np.linalg.norm(m) ** 3:
            raise DegenerateInputError(
                "P[:, :3] is singular: P is not a finite projective camera (check the DLT input)"
            )
        k_hat, r_hat = scipy.linalg.rq(m)
        s = np.diag(np.sign(np.diag(k_hat)))
        k = k_hat @ s
        rot = s @ r_hat
        if np.linalg.det(rot) < 0:  # P is defined up to sign: flip and decompose again
            P = -P
            continue
        break
    center = -np.linalg.solve(m, P[:, 3])
    k = k / k[2, 2]
    return k, rot, -rot @ center


# -- the camera -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DLTCamera:
    """A camera given by a 3x4 projection matrix (11 DLT parameters), no lens distortion.

    Attributes
    ----------
    P : (3, 4) float64 array
        Projection matrix mapping homogeneous world points (mm) to homogeneous pixels.
    image_size : (int, int)
        ``(width_px, height_px)``.
    name : str
    """

    P: np.ndarray
    image_size: tuple[int, int]
    name: str = ""

    def __post_init__(self):
        P = np.array(self.P, dtype=np.float64)
        if P.shape != (3, 4) or not np.all(np.isfinite(P)):
            raise InputError(f"P must be a finite (3, 4) matrix; got shape {P.shape}")
        _depth_sign(P)
        P.setflags(write=False)
        size = tuple(int(v) for v in np.asarray(self.image_size).reshape(-1))
        if len(size) != 2 or min(size) <= 0:
            raise InputError(
                f"image_size must be (width_px, height_px) > 0; got {self.image_size!r}"
            )
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "image_size", size)
        object.__setattr__(self, "name", str(self.name))

    @classmethod
    def from_L(cls, L, image_size, name: str = "") -> "DLTCamera":
        return cls(projection_from_L(L), image_size, name)

    @property
    def projection_matrix(self) -> np.ndarray:
        return self.P

    @property
    def L(self) -> np.ndarray:
        """The 11 DLT parameters ``P / P[2, 3]``; NaN if the origin is on the principal plane."""
        return _L_from_projection(self.P)

    @cached_property
    def _krt(self):
        return decompose_projection(self.P)

    @property
    def K(self) -> np.ndarray:
        return self._krt[0]

    @property
    def R(self) -> np.ndarray:
        return self._krt[1]

    @property
    def t(self) -> np.ndarray:
        return self._krt[2]

    @property
    def center(self) -> np.ndarray:
        """Projection centre, (3,) world mm: the right null vector of P."""
        return -np.linalg.solve(self.P[:, :3], self.P[:, 3])

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """``(xy_px (N, 2), valid (N,))``; valid where the point is in front of the camera."""
        pts = as_points(points_in_world, 3, "points_in_world")
        xy, w = _project_with(self.P, pts)
        valid = (w * _depth_sign(self.P) > 0) & np.all(np.isfinite(xy), axis=1)
        xy[~valid] = np.nan
        return xy, valid

    def ray_directions(self, xy_px) -> np.ndarray:
        """Unit world directions (N, 3) of the rays from :attr:`center` through pixels."""
        xy = as_points(xy_px, 2, "xy_px")
        d = np.linalg.solve(self.P[:, :3], _homogeneous(xy).T).T
        with np.errstate(invalid="ignore"):
            return _depth_sign(self.P) * d / np.linalg.norm(d, axis=1, keepdims=True)  # NaN stays

    def to_camera(self, name: str | None = None) -> Camera:
        """The equivalent :class:`~panodic.camera.pinhole.Camera` (K with skew, no distortion)."""
        k, rot, t = self._krt
        return Camera(k, np.zeros(5), rot, t, self.image_size, self.name if name is None else name)

    def undistort_points(self, xy_px) -> np.ndarray:
        """Identity (a DLT camera has no distortion); present for interface parity with Camera."""
        return as_points(xy_px, 2, "xy_px").copy()

    def to_dict(self) -> dict:
        return {
            "model": "dlt",
            "name": self.name,
            "image_size": list(self.image_size),
            "P": self.P.tolist(),
            "L": [None if not np.isfinite(v) else float(v) for v in self.L],
        }

    @classmethod
    def from_dict(cls, data: dict) -> "DLTCamera":
        if data.get("model", "dlt") != "dlt":
            raise InputError(f"not a DLT camera description (model {data.get('model')!r})")
        if "image_size" not in data:
            raise InputError("DLT camera description lacks the key 'image_size'")
        if "P" in data:
            return cls(data["P"], tuple(data["image_size"]), data.get("name", ""))
        if "L" in data:
            return cls.from_L(data["L"], tuple(data["image_size"]), data.get("name", ""))
        raise InputError("DLT camera description needs 'P' (3x4) or 'L' (11 values)")

    def __repr__(self) -> str:
        return (
            f"DLTCamera(name={self.name!r}, center={np.round(self.center, 4).tolist()}, "
            f"image_size={self.image_size})"
        )


# -- estimation -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DLTResult:
    """Result of :func:`estimate_dlt`.

    Attributes
    ----------
    P : (3, 4) float64 array, scaled to unit Frobenius norm, sign such that the points lie in front.
    L : (11,) float64 array, ``P / P[2, 3]``; NaN when the world origin is on the principal plane.
    rms_px : float, RMS reprojection distance ``sqrt(mean |x_proj - x_obs|**2)`` (OpenCV's figure).
    residuals_px : (N, 2) float64 array, projected minus observed pixels.
    linear_rms_px : float, the same before the nonlinear refinement.
    """

    P: np.ndarray
    L: np.ndarray
    rms_px: float
    residuals_px: np.ndarray
    linear_rms_px: float = np.nan

    def camera(self, image_size, name: str = "") -> DLTCamera:
        return DLTCamera(self.P, image_size, name)


def _check_geometry(pts_n: np.ndarray) -> None:
    sv = np.linalg.svd(pts_n - pts_n.mean(axis=0), compute_uv=False)
    if sv[2] <= _PLANARITY_TOL * sv[0]:
        raise DegenerateInputError(
            f"the {len(pts_n)} calibration points are coplanar (or collinear): DLT cannot separate "
            "depth from scale. Add points off the plane, e.g. use dots on two or more faces of the "
            "target, or calibrate intrinsics with Zhang's method instead"
        )


def _linear_dlt(pts: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised homogeneous DLT; returns (P_normalised (3,4), T2, T3)."""
    t3 = _similarity_normalizer(pts)
    t2 = _similarity_normalizer(xy)
    xn = _homogeneous(pts) @ t3.T
    un = _homogeneous(xy) @ t2.T
    n = len(pts)
    a = np.zeros((2 * n, 12))
    a[0::2, 0:4] = xn
    a[0::2, 8:12] = -un[:, [0]] * xn
    a[1::2, 4:8] = xn
    a[1::2, 8:12] = -un[:, [1]] * xn
    _, sv, vt = np.linalg.svd(a, full_matrices=False)
    if sv[-2] <= _RANK_TOL * sv[0]:
        raise DegenerateInputError(
            "the DLT system is rank deficient (no unique camera fits these points): the points are "
            "(nearly) coplanar or lie on a critical curve. Add points off the plane, e.g. use two "
            "faces of the target, and spread them over the image"
        )
    return vt[-1].reshape(3, 4), t2, t3


def _fix_sign(P: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Unit Frobenius norm, sign chosen so that most points have positive homogeneous depth w."""
    P = P / np.linalg.norm(P)
    _, w = _project_with(P, pts)
    return -P if np.sum(w > 0) < len(pts) / 2 else P


def _check_handedness(P: np.ndarray) -> None:
    """With w > 0 for the points, det P[:, :3] < 0 means a mirror-reversed (improper) mapping."""
    if np.linalg.det(P[:, :3]) < 0:
        raise InputError(
            "the target maps to the image mirror-reversed (the camera sees it through an odd "
            "number of mirrors): no proper camera fits. Flip the image x axis of the detections "
            "(x -> width - 1 - x) before calibrating, or model the mirror explicitly "
            "(panodic.optics PlanarMirrorView)"
        )


def _refine(p_norm: np.ndarray, t2: np.ndarray, t3: np.ndarray, pts, xy) -> np.ndarray:
    """LM on reprojection error; P_n = p0 + B @ delta with B spanning p0's orthogonal complement."""
    p0 = p_norm.ravel() / np.linalg.norm(p_norm)
    basis = np.linalg.svd(p0[None, :])[2][1:].T  # (12, 11) orthonormal, orthogonal to p0
    t2_inv = np.linalg.inv(t2)

    def to_world(delta):
        return t2_inv @ (p0 + basis @ delta).reshape(3, 4) @ t3

    def residuals(delta):
        proj, _ = _project_with(to_world(delta), pts)
        return (proj - xy).ravel()

    sol = least_squares(residuals, np.zeros(11), method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return to_world(sol.x) if np.all(np.isfinite(sol.fun)) else to_world(np.zeros(11))


def estimate_dlt(points_in_world, xy_px, refine: bool = True) -> DLTResult:
    """Estimate a DLT camera from >= 6 non-coplanar 3-D <-> 2-D correspondences.

    Parameters
    ----------
    points_in_world : (N, 3) float64 array, mm
        Target points (N >= 6, not coplanar; prefer N >= 30 spread over the volume).
    xy_px : (N, 2) float64 array, px
        Their (undistorted) image positions.
    refine : bool
        Minimise the reprojection error by Levenberg–Marquardt after the linear solution.

    Returns
    -------
    DLTResult

    Raises
    ------
    DegenerateInputError
        Fewer than 6 points, coplanar / collinear points, or a rank-deficient system.
    InputError
        Mismatched shapes, NaN input, or a mirror-reversed mapping (flip the image x axis).
    """
    pts = as_points(points_in_world, 3, "points_in_world")
    xy = as_points(xy_px, 2, "xy_px")
    if len(pts) != len(xy):
        raise InputError(f"points_in_world has {len(pts)} rows but xy_px has {len(xy)}")
    if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(xy))):
        raise InputError("DLT input contains NaN or inf; drop undetected points first")
    if len(pts) < MIN_POINTS:
        raise DegenerateInputError(
            f"DLT needs at least {MIN_POINTS} non-coplanar points (11 unknowns, 2 equations per "
            f"point); got {len(pts)}. Detect more target points (prefer >= 30)"
        )
    _check_geometry((_homogeneous(pts) @ _similarity_normalizer(pts).T)[:, :3])
    p_norm, t2, t3 = _linear_dlt(pts, xy)
    P = _fix_sign(np.linalg.inv(t2) @ p_norm @ t3, pts)
    _check_handedness(P)
    linear_res = _project_with(P, pts)[0] - xy
    linear_rms = float(np.sqrt(np.mean(np.sum(linear_res**2, axis=1))))
    if refine:
        P = _fix_sign(_refine(p_norm, t2, t3, pts, xy), pts)
    res = _project_with(P, pts)[0] - xy
    rms = float(np.sqrt(np.mean(np.sum(res**2, axis=1))))
    if refine and not rms <= linear_rms * (1 + 1e-9):  # never return a worse camera
        P, res, rms = _fix_sign(np.linalg.inv(t2) @ p_norm @ t3, pts), linear_res, linear_rms
    return DLTResult(
        P=P, L=_L_from_projection(P), rms_px=rms, residuals_px=res, linear_rms_px=linear_rms
    )
