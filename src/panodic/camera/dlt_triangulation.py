"""Linear DLT triangulation (MultiDIC style) of points seen by m >= 2 projective cameras.

Each camera ``P`` with pixel ``(u, v)`` gives two linear equations in the world point (METHODS §3,
"Linear DLT triangulation"); the stacked 2m x 3 system is solved by least squares, batched over N
points through 3x3 normal equations. Ray-based triangulation for any optics is in
:mod:`panodic.recon.triangulate`; this is the classic form for calibrated DLT cameras.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError

__all__ = ["triangulate_dlt"]


def triangulate_dlt(cameras: Sequence, xy_per_camera: Sequence) -> np.ndarray:
    """Linear DLT triangulation (MultiDIC style) of N points seen by m >= 2 cameras.

    Each camera with pixel ``(u, v)`` gives ``(P1 - u P3) X = 0`` and ``(P2 - v P3) X = 0``
    (rows of P, homogeneous X); the stacked 2m x 3 inhomogeneous system is solved by least squares.

    Parameters
    ----------
    cameras : sequence of m objects with a (3, 4) ``projection_matrix`` (DLTCamera, Camera)
        Only the ideal projection is used: pass undistorted pixels for distorted cameras.
    xy_per_camera : sequence of m (N, 2) arrays, px
        Image points; a NaN row means "not seen in this camera".

    Returns
    -------
    (N, 3) float64 array, mm; NaN where a point is seen by fewer than 2 cameras or the system is
    singular.
    """
    if len(cameras) != len(xy_per_camera):
        raise InputError(f"{len(cameras)} cameras but {len(xy_per_camera)} point arrays")
    if len(cameras) < 2:
        raise InputError("triangulation needs at least 2 cameras")
    xys = [as_points(xy, 2, f"xy_per_camera[{j}]") for j, xy in enumerate(xy_per_camera)]
    n = xys[0].shape[0]
    if any(x.shape[0] != n for x in xys):
        raise InputError("every xy_per_camera array must have the same number of rows N")
    normal = np.zeros((n, 3, 3))
    rhs = np.zeros((n, 3))
    count = np.zeros(n, dtype=int)
    for cam, xy in zip(cameras, xys, strict=True):
        P = np.asarray(cam.projection_matrix, dtype=np.float64)
        P = P / np.linalg.norm(P)
        seen = np.all(np.isfinite(xy), axis=1)
        uv = np.where(seen[:, None], xy, 0.0)
        for row, coord in ((0, uv[:, 0]), (1, uv[:, 1])):
            a = P[row, :3][None, :] - coord[:, None] * P[2, :3][None, :]  # (N, 3)
            b = coord * P[2, 3] - P[row, 3]
            a = a * seen[:, None]
            normal += a[:, :, None] * a[:, None, :]
            rhs += a * (b * seen)[:, None]
        count += seen
    out = np.full((n, 3), np.nan)
    ok = count >= 2
    if np.any(ok):
        det = np.linalg.det(normal[ok])
        scale = np.einsum("nii->n", normal[ok]) ** 3
        good = np.abs(det) > 1e-14 * scale
        idx = np.flatnonzero(ok)[good]
        out[idx] = np.linalg.solve(normal[idx], rhs[idx][:, :, None])[:, :, 0]
    return out
