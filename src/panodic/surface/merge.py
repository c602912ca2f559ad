"""Merge the point clouds of several views into one cloud without duplicates (METHODS §10, tessellation 1).

Neighbouring views of a 360° rig see overlapping strips of the tube. Before meshing, points closer
than a radius are grouped: each group becomes one merged point, either the best-conditioned member
(``method="best"``, the default: it keeps a real measured point) or the mean of the members
(``method="mean"``, meaningful only when the members are the same material point, e.g. the same DIC
grid point triangulated from different view pairs). The grouping is decided once, on the reference
state, and applied unchanged to every state (:meth:`PointMerge.apply`), so merged point ``m`` is the
same material point in every state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from panodic._util import as_points, require_positive
from panodic.errors import InputError


@dataclass(frozen=True)
class PointMerge:
    """Grouping of N input points into M merged points.

    Attributes
    ----------
    representative : (M,) int64, index of the best-conditioned input point of each group.
    group : (N,) int64, merged index of every input point (−1 for invalid or non-finite points).
    n_members : (M,) int64, group sizes.
    """

    representative: np.ndarray
    group: np.ndarray
    n_members: np.ndarray

    @property
    def n_merged(self) -> int:
        return int(self.representative.shape[0])

    def apply(self, values, method: str = "best", valid=None) -> np.ndarray:
        """Merged values ``(M, ...)`` of per-point ``values (N, ...)`` (positions of any state, fields).

        ``method="best"`` takes the representative's value; ``"mean"`` averages the members that are
        finite (and ``valid``, when given), falling back to NaN for a group with none.
        """
        vals = np.asarray(values, dtype=np.float64)
        if vals.shape[0] != self.group.shape[0]:
            raise InputError(f"values must have {self.group.shape[0]} rows (one per input point); got {vals.shape[0]}")
        if method == "best":
            return vals[self.representative].copy()
        if method != "mean":
            raise InputError(f"method must be 'best' or 'mean'; got {method!r}")
        flat = vals.reshape(vals.shape[0], -1)
        use = (self.group >= 0)[:, None] & np.isfinite(flat)
        if valid is not None:
            use &= np.asarray(valid, bool).reshape(-1)[:, None]
        g = np.where(self.group >= 0, self.group, 0)
        total = np.zeros((self.n_merged, flat.shape[1]))
        count = np.zeros((self.n_merged, flat.shape[1]))
        np.add.at(total, g, np.where(use, flat, 0.0))
        np.add.at(count, g, use.astype(float))
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(count > 0, total / np.maximum(count, 1), np.nan)
        return out.reshape((self.n_merged,) + vals.shape[1:])


def merge_points(points, radius_mm: float, conditioning=None, valid=None) -> PointMerge:
    """Group points closer than ``radius_mm``, best-conditioned first.

    Parameters
    ----------
    points : (N, 3) float64 array, mm: the reference-state points of all views stacked.
    radius_mm : float, mm. Take it below the DIC grid step (e.g. half of it) so that neighbouring
        points of one view are never merged, and above the misfit between views.
    conditioning : (N,) float, optional triangulation conditioning (larger = better, e.g.
        ``Triangulation.conditioning``); default: all equal (earlier points win).
    valid : (N,) bool, optional.

    Returns
    -------
    PointMerge. After merging, no two representatives are closer than ``radius_mm``.

    Notes
    -----
    Greedy clustering: points are visited in order of decreasing conditioning; an unassigned point
    opens a group and takes every unassigned point within the radius.
    """
    pts = as_points(points, 3, "points")
    radius = require_positive(radius_mm, "radius_mm")
    n = pts.shape[0]
    ok = np.all(np.isfinite(pts), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, bool).reshape(-1)
    cond = np.zeros(n) if conditioning is None else np.asarray(conditioning, float).reshape(-1)
    if cond.shape[0] != n:
        raise InputError(f"conditioning must have {n} entries; got {cond.shape[0]}")
    cond = np.where(np.isfinite(cond), cond, -np.inf)
    group = np.full(n, -1, np.int64)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return PointMerge(np.zeros(0, np.int64), group, np.zeros(0, np.int64))
    tree = cKDTree(pts[idx])
    neighbours = tree.query_ball_point(pts[idx], r=radius)
    order = np.argsort(-cond[idx], kind="stable")
    local_group = np.full(idx.size, -1, np.int64)
    reps = []
    for i in order:
        if local_group[i] >= 0:
            continue
        m = len(reps)
        reps.append(idx[i])
        members = np.asarray(neighbours[i], dtype=np.int64)
        members = members[local_group[members] < 0]
        local_group[members] = m
    group[idx] = local_group
    rep = np.asarray(reps, np.int64)
    return PointMerge(representative=rep, group=group, n_members=np.bincount(local_group, minlength=rep.size))
