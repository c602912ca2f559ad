"""Rigid-motion estimation and removal between two states of the same points (Kabsch).

Strain does not depend on rigid motion, but displacement maps do: removing the best-fit rigid motion
shows the deformation alone (and, for a sample moved rigidly, the residual displacement is the
measurement error). ``cur ≈ R @ ref + t`` defines ``cur_from_ref``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from panodic._util import as_points
from panodic.errors import DegenerateInputError, InputError


@dataclass(frozen=True)
class RigidMotion:
    """``cur ≈ R @ ref + t`` (``cur_from_ref``) and the RMS of what the rigid motion leaves, mm."""

    R: np.ndarray
    t: np.ndarray
    rms_mm: float

    def apply(self, points) -> np.ndarray:
        return as_points(points, 3, "points") @ self.R.T + self.t

    def inverse_apply(self, points) -> np.ndarray:
        return (as_points(points, 3, "points") - self.t) @ self.R


def kabsch(ref_points, cur_points, weights=None, valid=None) -> RigidMotion:
    """Least-squares rigid motion from ``ref_points`` to ``cur_points`` (both (N, 3), mm).

    Uses the weighted centroids and :meth:`scipy.spatial.transform.Rotation.align_vectors` (an SVD,
    proper rotation, no reflection). Non-finite or invalid points are ignored.
    """
    ref = as_points(ref_points, 3, "ref_points")
    cur = as_points(cur_points, 3, "cur_points")
    if ref.shape != cur.shape:
        raise InputError(
            f"ref_points and cur_points must have the same shape; got {ref.shape} and {cur.shape}"
        )
    ok = np.all(np.isfinite(ref), axis=1) & np.all(np.isfinite(cur), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, bool).reshape(-1)
    w = np.ones(ref.shape[0]) if weights is None else np.asarray(weights, float).reshape(-1)
    ok &= np.isfinite(w) & (w > 0)
    if ok.sum() < 3:
        raise DegenerateInputError(
            f"a rigid motion needs at least 3 valid points; got {int(ok.sum())}"
        )
    a, b, w = ref[ok], cur[ok], w[ok]
    ca = np.average(a, axis=0, weights=w)
    cb = np.average(b, axis=0, weights=w)
    rot, _ = Rotation.align_vectors(b - cb, a - ca, weights=w)
    R = rot.as_matrix()
    t = cb - R @ ca
    resid = b - (a @ R.T + t)
    return RigidMotion(
        R=R, t=t, rms_mm=float(np.sqrt(np.average(np.sum(resid**2, axis=1), weights=w)))
    )


def remove_rigid_motion(ref_points, cur_points, weights=None, valid=None):
    """Current points with the best-fit rigid motion undone, and that motion.

    Returns ``(cur_in_ref (N, 3) mm, RigidMotion)``: ``cur_in_ref − ref_points`` is the displacement
    without its rigid part.
    """
    motion = kabsch(ref_points, cur_points, weights, valid)
    return motion.inverse_apply(cur_points), motion
