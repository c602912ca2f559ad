"""Merging point clouds from several views, view pairs or patches into one cloud.

Panoramic rigs reconstruct overlapping patches (one per camera pair, per biprism half, per cone
sector). Where patches overlap, the same material point appears once per patch, a fraction of a
millimetre apart. :func:`merge_point_clouds` finds those duplicates — points from *different*
clouds within ``radius_mm`` of each other — and keeps one point per group: either the best
(highest quality, by default the triangulation conditioning) or the mean of the group.

Grouping is greedy in decreasing quality, so every group is anchored on its best point and
contains at most one point of each cloud; points of the same cloud are never merged with each
other (they are distinct grid points) unless ``across_clouds_only=False``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.spatial import cKDTree

from panodic._util import as_points, require_positive
from panodic.errors import InputError
from panodic.recon.triangulate import Triangulation

__all__ = ["MergedCloud", "merge_point_clouds"]

_MODES = ("best", "mean")


@dataclass(frozen=True, eq=False)
class MergedCloud:
    """Result of :func:`merge_point_clouds` (M output points).

    Attributes
    ----------
    points : (M, 3) float64 array, mm
    quality : (M,) float64 array
        Quality of each group's anchor (its best point).
    n_merged : (M,) int array
        Number of input points in each group (1 = seen in one cloud only).
    spread_mm : (M,) float64 array
        Largest distance from the output point to a member of its group (0 for singletons): how
        well the overlapping patches agree.
    source_cloud, source_index : (M,) int arrays
        Cloud and row of each group's anchor point.
    labels : list of (N_k,) int arrays
        For every input cloud, the output row each of its points went to (-1: invalid input).
    """

    points: np.ndarray
    quality: np.ndarray
    n_merged: np.ndarray
    spread_mm: np.ndarray
    source_cloud: np.ndarray
    source_index: np.ndarray
    labels: list

    def __len__(self) -> int:
        return self.points.shape[0]


def _unpack(clouds, quality):
    """Concatenate valid points with their cloud id, row and quality."""
    if quality is not None and len(quality) != len(clouds):
        raise InputError(f"{len(clouds)} clouds but {len(quality)} quality arrays")
    pts_all, cloud_id, row, qual, sizes = [], [], [], [], []
    for k, c in enumerate(clouds):
        if isinstance(c, Triangulation):
            pts, valid, q = c.points, c.valid.copy(), c.conditioning
        else:
            pts = as_points(c, 3, f"clouds[{k}]") if np.size(c) else np.zeros((0, 3))
            valid, q = np.ones(len(pts), bool), np.ones(len(pts))
        if quality is not None:
            q = np.asarray(quality[k], dtype=np.float64).reshape(-1)
            if q.shape[0] != len(pts):
                raise InputError(f"quality[{k}] has {q.shape[0]} values for {len(pts)} points")
        valid &= np.all(np.isfinite(pts), axis=1) & np.isfinite(q)
        idx = np.flatnonzero(valid)
        pts_all.append(pts[idx])
        cloud_id.append(np.full(idx.size, k))
        row.append(idx)
        qual.append(q[idx])
        sizes.append(len(pts))
    cat = np.concatenate
    return cat(pts_all), cat(cloud_id), cat(row), cat(qual).astype(np.float64), sizes


def _group(pts, cloud_id, qual, radius, across_only):
    """Greedy grouping in decreasing quality; returns the anchor index of every point."""
    n = len(pts)
    anchor = np.full(n, -1)
    if n == 0:
        return anchor
    pairs = cKDTree(pts).query_pairs(r=radius, output_type="ndarray")
    if across_only and len(pairs):
        pairs = pairs[cloud_id[pairs[:, 0]] != cloud_id[pairs[:, 1]]]
    # neighbour lists (both directions), each sorted by distance: CSR arrays
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    dist = np.linalg.norm(pts[src] - pts[dst], axis=1)
    by = np.lexsort((dist, src))
    src, dst = src[by], dst[by]
    start = np.searchsorted(src, np.arange(n + 1)).tolist()
    nbr, cloud, out = dst.tolist(), cloud_id.tolist(), anchor.tolist()
    # plain-Python loop over lists: the greedy order makes this sequential
    for i in np.lexsort((np.arange(n), -qual)).tolist():  # best first, stable
        if out[i] >= 0:
            continue
        out[i] = i
        taken = {cloud[i]}
        for j in nbr[start[i] : start[i + 1]]:
            if out[j] >= 0:
                continue
            if across_only:
                if cloud[j] in taken:
                    continue
                taken.add(cloud[j])
            out[j] = i
    return np.asarray(out, dtype=int)


def merge_point_clouds(
    clouds: Sequence,
    radius_mm: float,
    *,
    mode: str = "best",
    quality: Sequence | None = None,
    across_clouds_only: bool = True,
) -> MergedCloud:
    """Merge several point clouds, collapsing duplicates closer than ``radius_mm``.

    Parameters
    ----------
    clouds : sequence of (N_k, 3) arrays (mm) or :class:`Triangulation`
        For a Triangulation only its valid points are used and its ``conditioning`` is the
        default quality.
    radius_mm : float
        Points of different clouds closer than this are the same material point. Choose it
        below the grid spacing (e.g. half the DIC step in mm) and above the patch disagreement.
    mode : {"best", "mean"}
        Keep each group's best point, or the mean of the group's points.
    quality : sequence of (N_k,) arrays, optional
        Higher is better (e.g. conditioning, ZNCC, -ray distance). Default: conditioning for
        Triangulation inputs, 1 for plain arrays (then the earlier cloud wins ties).
    across_clouds_only : bool
        If True (default), never merge two points of the same cloud, and take at most one point
        per cloud into a group.

    Returns
    -------
    MergedCloud
    """
    radius = require_positive(radius_mm, "radius_mm")
    if mode not in _MODES:
        raise InputError(f"mode must be one of {_MODES}; got {mode!r}")
    clouds = list(clouds)
    if not clouds:
        raise InputError("merge_point_clouds needs at least one cloud")
    pts, cloud_id, row, qual, sizes = _unpack(clouds, quality)
    anchor = _group(pts, cloud_id, qual, radius, across_clouds_only)

    anchors, out_of = np.unique(anchor, return_inverse=True)  # anchors sorted by input order
    m = len(anchors)
    counts = np.bincount(out_of, minlength=m)
    if mode == "mean" and m:
        sums = np.zeros((m, 3))
        np.add.at(sums, out_of, pts)
        out = sums / counts[:, None]
    else:
        out = pts[anchors] if m else np.zeros((0, 3))
    spread = np.zeros(m)
    if m:
        np.maximum.at(spread, out_of, np.linalg.norm(pts - out[out_of], axis=1))
    labels = [np.full(s, -1) for s in sizes]
    for k in range(len(clouds)):
        sel = cloud_id == k
        labels[k][row[sel]] = out_of[sel]
    return MergedCloud(
        points=out,
        quality=qual[anchors] if m else np.zeros(0),
        n_merged=counts,
        spread_mm=spread,
        source_cloud=cloud_id[anchors] if m else np.zeros(0, int),
        source_index=row[anchors] if m else np.zeros(0, int),
        labels=labels,
    )
