"""Checked multi-parallax triangulation of the pDIC grid, and what it covers (METHODS §5).

Every grid point of a state has up to four matched pixels (one per camera; the reference camera's
is the grid itself in the reference state). The point is the joint least-squares intersection of
their reflected rays (``recon.triangulate_rays``), then:

1. **Ray gate.** A ray farther from the point than ``gap_sd`` robust SDs of all the state's
   point-ray distances (1.4826 x their median; never below ``GAP_FLOOR_MM``) is an inconsistent
   match: the farthest such ray is dropped and the point re-triangulated while at least
   ``min_rays`` rays remain; a point with only ``min_rays`` rays and one too far is rejected
   (``RAY_GAP``). A wrong match of one camera cannot then pull a four-ray point, and a wrong
   two-ray point cannot pass.
2. **Neighbour consistency.** A point whose radius about the mirror axis (reference state) or
   whose displacement from the reference (other states) departs from the median prediction of
   its symmetric pairs of grid neighbours (``NEIGHBOUR_RADIUS`` lattice steps around, periodic
   around the turn; exact for a linear field, also at the sample's ends) by more than
   ``neighbour_sd`` robust SDs of those departures, and by more than the ray gate (the state's
   own position scatter), is rejected (``NEIGHBOURS``): this catches matches that are wrong in
   the same way in every camera, which the ray gate cannot see. (Neighbouring subsets overlap,
   so the departures of good points are far smaller than their errors: on the 0.3-scale twin a
   limit of 6 robust SDs alone, about 2 um, rejected 0.3-4 % of good points whose errors were no
   larger than the kept ones'; the ray gate as the floor rejects none of them.)

Rejected points are NaN with a :class:`~panodic.io.result_fields.PointStatus` (NOT_MATCHED:
fewer than ``min_rays`` cameras matched it, the reasons per camera are ``dic.Status``; RAY_GAP;
NEIGHBOURS; DEGENERATE: parallel rays); :func:`status_counts` counts them by reason.
:func:`coverage` says which azimuths of the turn a state measures: a grid column counts as covered
when at least half of its points are valid, and each run of uncovered columns is a gap, reported
with its azimuths.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from panodic.io.result_fields import PointStatus
from panodic.recon.triangulate import triangulate_rays

__all__ = ["PointStatus", "checked_triangulation", "neighbour_outliers", "status_counts",
           "coverage"]

#: Smallest ray-gate limit (mm): below it ray distances are the calibration's own scatter.
GAP_FLOOR_MM = 2e-3
#: Lattice steps around a point whose median predicts it (a (2k + 1)^2 window).
NEIGHBOUR_RADIUS = 2


def _bundles(views, xy_list, ok_list):
    out = []
    for view, xy, ok in zip(views, xy_list, ok_list, strict=True):
        ok = np.asarray(ok, bool) & np.all(np.isfinite(xy), axis=1)
        b = view.rays(np.where(ok[:, None], xy, 0.0))
        out.append(b.with_valid(b.valid & ok))
    return out


def _ray_distances(points, bundles) -> np.ndarray:
    """(N, K) distance of each point to each camera's ray (NaN where the ray is not used)."""
    out = np.full((len(points), len(bundles)), np.nan)
    for k, b in enumerate(bundles):
        v = points - b.origins
        off = v - np.sum(v * b.directions, axis=1, keepdims=True) * b.directions
        d = np.linalg.norm(off, axis=1)
        out[:, k] = np.where(b.valid & np.all(np.isfinite(points), axis=1), d, np.nan)
    return out


def checked_triangulation(views, xy_list, ok_list, *, min_rays: int = 2, gap_sd: float = 6.0):
    """Triangulate with the ray gate (see the module doc).

    Returns ``(Triangulation, status (N,) int8 PointStatus, rays_dropped (N,) int, gate_mm)``;
    ``gate_mm`` is the ray-distance limit used.
    """
    bundles = _bundles(views, xy_list, ok_list)
    n_seen = np.sum([b.valid for b in bundles], axis=0)
    tri = triangulate_rays(bundles, min_rays=min_rays)
    dist = _ray_distances(tri.points, bundles)
    good = dist[np.isfinite(dist)]
    scale = 1.4826 * float(np.median(good)) if good.size else 0.0
    gate = max(gap_sd * scale, GAP_FLOOR_MM)
    dropped = np.zeros(len(tri), int)
    status = np.zeros(len(tri), np.int8)
    for _ in range(len(bundles)):
        far = np.nanmax(np.where(np.isfinite(dist), dist, -1.0), axis=1) > gate
        can = far & (tri.n_rays > min_rays)
        if not can.any():
            break
        worst = np.nanargmax(np.where(np.isfinite(dist[can]), dist[can], -1.0), axis=1)
        idx = np.flatnonzero(can)
        for k in range(len(bundles)):
            drop = idx[worst == k]
            if drop.size:
                v = bundles[k].valid.copy()
                v[drop] = False
                bundles[k] = bundles[k].with_valid(v)
        dropped[idx] += 1
        tri = triangulate_rays(bundles, min_rays=min_rays)
        dist = _ray_distances(tri.points, bundles)
    far = np.nanmax(np.where(np.isfinite(dist), dist, -1.0), axis=1) > gate
    status[n_seen < min_rays] = PointStatus.NOT_MATCHED
    status[(status == 0) & ~tri.valid] = PointStatus.DEGENERATE
    status[(status == 0) & far] = PointStatus.RAY_GAP
    return tri, status, dropped, gate


def _lattice(values, shape, index):
    rows, cols = shape
    lat = np.full((rows * cols, values.shape[1]), np.nan)
    lat[index] = values
    return lat.reshape(rows, cols, values.shape[1])


def _shifted(lat, dr, dc):
    """``lat`` moved so that entry (i, j) holds (i + dr, j + dc): columns around the turn, rows
    past the ends NaN."""
    rows, cols, nc = lat.shape
    sh = np.roll(lat, -dc, axis=1)
    if dr > 0:
        sh = np.concatenate([sh[dr:], np.full((dr, cols, nc), np.nan)])
    elif dr < 0:
        sh = np.concatenate([np.full((-dr, cols, nc), np.nan), sh[:dr]])
    return sh


def neighbour_outliers(values, shape, index, valid, *, floor: float, k_sd: float = 6.0,
                       radius: int = NEIGHBOUR_RADIUS):
    """Points (N,) whose ``values`` (N, C) depart from what their lattice neighbours predict.

    ``shape`` = (rows, cols) of the lattice, columns periodic (around the turn); ``index`` (N,)
    the flat lattice index of each point; ``valid`` (N,) the points that take part. Each pair of
    valid neighbours symmetric about the point (within ``radius`` steps) predicts it by their
    mean, exact for a linear field, also at the lattice's ends where the window is one-sided in
    rows; the prediction is the component-wise median over the pairs (one wrong neighbour spoils
    one pair only). The departure is the norm of value - prediction; the limit ``k_sd`` x 1.4826
    x the median departure, at least ``floor``. Points with fewer than 2 pairs are not judged.
    """
    v = np.where(np.asarray(valid, bool)[:, None], np.asarray(values, float), np.nan)
    lat = _lattice(v, shape, index)
    preds = []
    for dr in range(0, radius + 1):
        for dc in range(-radius, radius + 1):
            if dr == 0 and dc <= 0:
                continue
            preds.append(0.5 * (_shifted(lat, dr, dc) + _shifted(lat, -dr, -dc)))
    preds = np.stack(preds)  # (pairs, rows, cols, C)
    count = np.sum(np.all(np.isfinite(preds), axis=3), axis=0)
    with warnings.catch_warnings():  # no pair: NaN, which is what we want
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(preds, axis=0)
    dep = np.linalg.norm(lat - med, axis=2).reshape(-1)[index]
    judged = np.isfinite(dep) & (count.reshape(-1)[index] >= 2)
    if not judged.any():
        return np.zeros(len(index), bool)
    limit = max(k_sd * 1.4826 * float(np.median(dep[judged])), floor)
    return judged & (dep > limit)


def status_counts(status) -> dict[str, int]:
    """``{reason: count}`` of the rejected points (no entry for valid ones)."""
    codes, counts = np.unique(np.asarray(status), return_counts=True)
    return {PointStatus(int(c)).name: int(n) for c, n in zip(codes, counts, strict=True)
            if c != PointStatus.MEASURED}


def coverage(theta_rad, valid, column, n_columns: int) -> dict:
    """Which azimuths of the turn are measured (see the module doc).

    ``theta_rad`` (N,) azimuth of each point, ``column`` (N,) its grid column 0..n_columns-1.
    Returns ``{"covered_fraction", "columns", "gaps_deg": [[from, to], ...]}`` (gaps as the
    azimuths of their first and last uncovered column, degrees, in turn order).
    """
    col = np.asarray(column, int)
    total = np.bincount(col, minlength=n_columns)
    good = np.bincount(col[np.asarray(valid, bool)], minlength=n_columns)
    covered = (total > 0) & (good >= 0.5 * total)
    th = np.asarray(theta_rad, float)
    first = np.full(n_columns, np.nan)
    first[col[::-1]] = th[::-1]
    gaps = []
    bad = ~covered
    if bad.any() and not bad.all():
        start = int(np.flatnonzero(covered)[0])  # walk the turn from a covered column
        run = None
        for j in range(1, n_columns + 1):
            c = (start + j) % n_columns
            if bad[c] and run is None:
                run = [c, c]
            elif bad[c]:
                run[1] = c
            elif run is not None:
                gaps.append(run)
                run = None
    elif bad.all():
        gaps = [[0, n_columns - 1]]
    deg = [[round(math.degrees(first[a]), 2), round(math.degrees(first[b]), 2)]
           for a, b in gaps]
    return {"covered_fraction": float(covered.mean()), "columns": int(n_columns),
            "gaps_deg": deg}
