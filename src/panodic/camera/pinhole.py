"""Pinhole camera with Brown (OpenCV k1, k2, p1, p2, k3) lens distortion.

Conventions: pixels are ``(x, y) = (column, row)`` with pixel centres at integer coordinates; the
pose is ``cam_from_world`` (``x_cam = R @ x_world + t``, mm); the camera looks along its +z axis,
x to the right of the image, y down. The distortion model is OpenCV's (METHODS §3): with normalised
coordinates ``(x, y) = (X_c / Z_c, Y_c / Z_c)`` and ``r2 = x**2 + y**2``::

    x_d = x (1 + k1 r2 + k2 r2**2 + k3 r2**3) + 2 p1 x y + p2 (r2 + 2 x**2)
    y_d = y (1 + k1 r2 + k2 r2**2 + k3 r2**3) + p1 (r2 + 2 y**2) + 2 p2 x y
    pixel = K @ [x_d, y_d, 1]

Undistortion inverts this map by Newton's method on the 2x2 Jacobian (converges to ~1e-15 in the
normalised plane where the map is invertible); points where it does not converge come back NaN,
which makes the corresponding rays invalid downstream.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from panodic._util import as_points, normalize
from panodic.errors import InputError

__all__ = [
    "Camera",
    "intrinsic_matrix",
    "distort_normalized",
    "undistort_normalized",
    "monotone_radius2",
]

_NEWTON_ITERATIONS = 30
_NEWTON_TOL = 1e-14  # normalised units; 1e-14 x f(~5000 px) is far below 1e-9 px


def intrinsic_matrix(fx: float, fy: float, cx: float, cy: float, skew: float = 0.0) -> np.ndarray:
    """The 3x3 intrinsic matrix ``[[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`` (px)."""
    return np.array([[fx, skew, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], dtype=np.float64)


def _as_dist(dist) -> np.ndarray:
    d = np.zeros(5) if dist is None else np.asarray(dist, dtype=np.float64).reshape(-1)
    if d.size == 4:  # OpenCV also accepts (k1, k2, p1, p2)
        d = np.append(d, 0.0)
    if d.size != 5 or not np.all(np.isfinite(d)):
        raise InputError(
            f"dist must be 5 finite numbers (k1, k2, p1, p2, k3); got {np.shape(dist)}"
        )
    return d


def distort_normalized(xy: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Apply Brown distortion to ideal normalised coordinates.

    Parameters
    ----------
    xy : (N, 2) float64 array
        Ideal normalised image coordinates ``(X_c / Z_c, Y_c / Z_c)``.
    dist : (5,) float64 array
        ``k1, k2, p1, p2, k3`` (OpenCV order).

    Returns
    -------
    (N, 2) float64 array of distorted normalised coordinates.
    """
    k1, k2, p1, p2, k3 = _as_dist(dist)
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.column_stack([xd, yd])


def _distortion_jacobian(xy: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """d(x_d, y_d) / d(x, y) for every point, shape (N, 2, 2)."""
    k1, k2, p1, p2, k3 = dist
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
    jac = np.empty((xy.shape[0], 2, 2))
    jac[:, 0, 0] = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x
    jac[:, 0, 1] = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y
    jac[:, 1, 0] = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y
    jac[:, 1, 1] = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x
    return jac


def undistort_normalized(xy_distorted: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Invert :func:`distort_normalized` by Newton's method (vectorised).

    Parameters
    ----------
    xy_distorted : (N, 2) float64 array
        Distorted normalised coordinates ``K^-1 @ [x_px, y_px, 1]``.
    dist : (5,) float64 array
        ``k1, k2, p1, p2, k3``.

    Returns
    -------
    (N, 2) float64 array of ideal normalised coordinates; NaN where Newton did not converge
    (far outside the region where the distortion polynomial is invertible).
    """
    d = _as_dist(dist)
    target = np.asarray(xy_distorted, dtype=np.float64)
    if not np.any(d) or target.shape[0] == 0:
        return target.copy()
    xy = target.copy()
    active = np.all(np.isfinite(xy), axis=1)
    converged = ~active
    for _ in range(_NEWTON_ITERATIONS):
        idx = np.flatnonzero(active & ~converged)
        if idx.size == 0:
            break
        cur = xy[idx]
        res = distort_normalized(cur, d) - target[idx]
        jac = _distortion_jacobian(cur, d)
        det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
        ok = np.abs(det) > 1e-12
        safe = np.where(ok, det, 1.0)
        step_x = (jac[:, 1, 1] * res[:, 0] - jac[:, 0, 1] * res[:, 1]) / safe
        step_y = (-jac[:, 1, 0] * res[:, 0] + jac[:, 0, 0] * res[:, 1]) / safe
        step = np.column_stack([step_x, step_y])
        xy[idx] = cur - np.where(ok[:, None], step, 0.0)
        done = np.max(np.abs(step), axis=1) < _NEWTON_TOL * (1.0 + np.abs(cur).max(axis=1))
        converged[idx[done & ok]] = True
        active[idx[~ok]] = False
    bad = ~converged | ~np.all(np.isfinite(xy), axis=1)
    # one last residual check guards against convergence onto a fold of the polynomial
    res = np.abs(distort_normalized(np.where(bad[:, None], 0.0, xy), d) - target).max(axis=1)
    bad |= ~(res < 1e-10)
    xy[bad] = np.nan
    return xy


def monotone_radius2(dist) -> float:
    """Largest squared normalised radius up to which the radial distortion is monotone.

    Beyond it ``r_d = r (1 + k1 r^2 + k2 r^4 + k3 r^6)`` folds back, so points far outside the
    field of view would land inside the image. Returns ``inf`` when it never folds.
    """
    k1, k2, _, _, k3 = _as_dist(dist)
    # d r_d / d r = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 with s = r^2
    roots = np.roots(np.trim_zeros([7.0 * k3, 5.0 * k2, 3.0 * k1, 1.0], "f"))
    real = roots[np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots))].real
    positive = real[real > 0]
    return float(positive.min()) if positive.size else float("inf")


def _as_rotation(r) -> np.ndarray:
    rot = np.asarray(r, dtype=np.float64)
    if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
        raise InputError(f"R must be a finite (3, 3) rotation matrix; got shape {rot.shape}")
    if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) <= 0:
        raise InputError(
            "R must be a proper rotation (R @ R.T = I, det R = +1); orthonormalise it first "
            "(e.g. scipy.spatial.transform.Rotation.from_matrix(R).as_matrix())"
        )
    return rot


def _freeze(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera with Brown distortion and a pose.

    Attributes
    ----------
    K : (3, 3) float64 array, px
        Intrinsic matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``.
    dist : (5,) float64 array
        OpenCV distortion ``k1, k2, p1, p2, k3`` (4 values are accepted, k3 = 0).
    R : (3, 3) float64 array
        Rotation ``cam_from_world``.
    t : (3,) float64 array, mm
        Translation ``cam_from_world``: ``x_cam = R @ x_world + t``.
    image_size : (int, int)
        ``(width_px, height_px)``.
    name : str
        Free label (e.g. ``"cam0"``).
    """

    K: np.ndarray
    dist: np.ndarray
    R: np.ndarray
    t: np.ndarray
    image_size: tuple[int, int]
    name: str = ""

    def __post_init__(self):
        k = np.asarray(self.K, dtype=np.float64)
        if k.shape != (3, 3) or not np.all(np.isfinite(k)):
            raise InputError(f"K must be a finite (3, 3) matrix; got shape {k.shape}")
        if (
            abs(k[2, 2]) <= 0
            or k[0, 0] <= 0
            or k[1, 1] <= 0
            or np.any(k[[1, 2, 2], [0, 0, 1]] != 0)
        ):
            raise InputError(
                "K must be upper triangular with positive fx, fy and K[2, 2] != 0; got "
                f"{k.tolist()}"
            )
        k = k / k[2, 2]
        t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise InputError(f"t must be 3 finite numbers (mm); got shape {np.shape(self.t)}")
        size = tuple(int(v) for v in np.asarray(self.image_size).reshape(-1))
        if len(size) != 2 or min(size) <= 0:
            raise InputError(
                f"image_size must be (width_px, height_px) > 0; got {self.image_size!r}"
            )
        object.__setattr__(self, "K", _freeze(k))
        object.__setattr__(self, "dist", _freeze(_as_dist(self.dist)))
        object.__setattr__(self, "R", _freeze(_as_rotation(self.R)))
        object.__setattr__(self, "t", _freeze(t))
        object.__setattr__(self, "image_size", size)
        object.__setattr__(self, "name", str(self.name))

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def look_at(
        cls, K, center, target, up=(0.0, 0.0, 1.0), dist=None, image_size=(640, 480), name: str = ""
    ) -> "Camera":
        """A camera at ``center`` (world, mm) whose optical axis points at ``target``.

        ``up`` is the world direction that appears upward in the image (image y runs down).
        """
        c = np.asarray(center, dtype=np.float64).reshape(3)
        z = normalize(np.asarray(target, dtype=np.float64).reshape(3) - c)
        upv = np.asarray(up, dtype=np.float64).reshape(3)
        x = np.cross(z, upv)
        if not np.any(z) or np.linalg.norm(x) < 1e-12:
            raise InputError(
                "look_at needs target != center and an up vector not parallel to the view"
            )
        x = normalize(x)
        y = np.cross(z, x)
        rot = np.vstack([x, y, z])
        return cls(K, np.zeros(5) if dist is None else dist, rot, -rot @ c, image_size, name)

    def with_pose(self, R, t) -> "Camera":
        """The same intrinsics with another ``cam_from_world`` pose."""
        return Camera(self.K, self.dist, R, t, self.image_size, self.name)

    # -- geometry -----------------------------------------------------------------------------
    @property
    def center(self) -> np.ndarray:
        """Projection centre in world coordinates, (3,) mm: ``-R.T @ t``."""
        return -self.R.T @ self.t

    @property
    def projection_matrix(self) -> np.ndarray:
        """The ideal (distortion-free) 3x4 projection matrix ``K [R | t]``."""
        return self.K @ np.column_stack([self.R, self.t])

    @property
    def has_distortion(self) -> bool:
        return bool(np.any(self.dist))

    @cached_property
    def max_radius2(self) -> float:
        """Squared normalised radius beyond which the lens model folds back (see
        :func:`monotone_radius2`); points beyond it are not valid projections."""
        return monotone_radius2(self.dist)

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """Project world points to distorted pixels.

        Parameters
        ----------
        points_in_world : (N, 3) float64 array, mm

        Returns
        -------
        xy_px : (N, 2) float64 array, px; NaN where not valid.
        valid : (N,) bool array; True where the point lies in front of the camera (Z_cam > 0) and
            inside the radius where the distortion polynomial is monotone (:attr:`max_radius2`).
        """
        pts = as_points(points_in_world, 3, "points_in_world")
        cam = np.einsum("ij,nj->ni", self.R, pts) + self.t  # einsum: 3x faster than @ here
        z = cam[:, 2]
        valid = z > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = cam[:, :2] / np.where(valid, z, 1.0)[:, None]
        valid &= np.sum(xn**2, axis=1) < self.max_radius2
        xy = self._pixels_from_normalized(distort_normalized(xn, self.dist))
        xy[~valid] = np.nan
        valid &= np.all(np.isfinite(xy), axis=1)
        return xy, valid

    def _pixels_from_normalized(self, xn: np.ndarray) -> np.ndarray:
        k = self.K
        return np.column_stack(
            [
                k[0, 0] * xn[:, 0] + k[0, 1] * xn[:, 1] + k[0, 2],
                k[1, 1] * xn[:, 1] + k[1, 2],
            ]
        )

    def _normalized_from_pixels(self, xy: np.ndarray) -> np.ndarray:
        k = self.K
        yn = (xy[:, 1] - k[1, 2]) / k[1, 1]
        xn = (xy[:, 0] - k[0, 2] - k[0, 1] * yn) / k[0, 0]
        return np.column_stack([xn, yn])

    def normalized(self, xy_px) -> np.ndarray:
        """Undistorted normalised coordinates ``(X_c / Z_c, Y_c / Z_c)`` of pixels, (N, 2)."""
        xy = as_points(xy_px, 2, "xy_px")
        xn = undistort_normalized(self._normalized_from_pixels(xy), self.dist)
        xn[~(np.sum(xn**2, axis=1) < self.max_radius2)] = np.nan  # a fold solution is no ray
        return xn

    def undistort_points(self, xy_px) -> np.ndarray:
        """Ideal (distortion-free) pinhole pixels of measured pixels, (N, 2) px.

        Equivalent to ``cv2.undistortPoints(xy, K, dist, P=K)`` run to full convergence.
        """
        return self._pixels_from_normalized(self.normalized(xy_px))

    def distort_ideal(self, xy_ideal_px) -> np.ndarray:
        """Measured (distorted) pixels of ideal pinhole pixels, (N, 2) px; inverse of
        :meth:`undistort_points`."""
        xy = as_points(xy_ideal_px, 2, "xy_ideal_px")
        return self._pixels_from_normalized(
            distort_normalized(self._normalized_from_pixels(xy), self.dist)
        )

    def ray_directions(self, xy_px) -> np.ndarray:
        """Unit world directions of the rays through pixels, (N, 3); rays start at :attr:`center`.

        Rows are NaN where the pixel cannot be undistorted.
        """
        xn = self.normalized(xy_px)
        d_cam = np.column_stack([xn, np.ones(len(xn))])
        d = np.einsum("ji,nj->ni", self.R, d_cam)  # R.T @ d for every row
        return d / np.linalg.norm(d, axis=1, keepdims=True)  # |d| >= 1; NaN rows stay NaN

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-JSON description (lists of floats); see :mod:`panodic.camera.io`."""
        return {
            "model": "pinhole-brown",
            "name": self.name,
            "image_size": list(self.image_size),
            "K": self.K.tolist(),
            "dist": self.dist.tolist(),
            "R": self.R.tolist(),
            "t": self.t.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> "Camera":
        """Inverse of :meth:`to_dict`."""
        model = data.get("model", "pinhole-brown")
        if model != "pinhole-brown":
            raise InputError(
                f"not a pinhole camera description (model {model!r}); use the matching loader"
            )
        try:
            return cls(
                K=data["K"],
                dist=data.get("dist"),
                R=data["R"],
                t=data["t"],
                image_size=tuple(data["image_size"]),
                name=data.get("name", ""),
            )
        except KeyError as exc:
            raise InputError(f"camera description lacks the key {exc.args[0]!r}") from None

    def __repr__(self) -> str:
        k = self.K
        return (
            f"Camera(name={self.name!r}, fx={k[0, 0]:.6g}, fy={k[1, 1]:.6g}, cx={k[0, 2]:.6g}, "
            f"cy={k[1, 2]:.6g}, dist={np.round(self.dist, 6).tolist()}, "
            f"center={np.round(self.center, 4).tolist()}, image_size={self.image_size})"
        )
