"""Multi-view reconstruction on a ring of views: correspondences, tracking, triangulation, merging.

Used by the multi-biprism rig (eight virtual views, two per camera) and by the surround rig
(n central views in air). Views are ordered around the sample (:func:`ring_order`); each view is
the master of one *patch*: a DIC grid inside its sample region, matched by MIM into its two ring
neighbours (the other half of the same camera, the nearest half of the next camera). Every patch
point is triangulated from all the views that matched it (2 or 3 rays, joint least squares), the
patches are merged into one 360° cloud, and later states are tracked view by view with subset DIC
from the reference image of that view (temporal correspondence), so the same rays are re-used.

Pixel coordinates: images are crops; ``Patch.xy`` are full-sensor pixels (crop + offset), the
coordinates of every camera model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from panodic.dic.api import correlate
from panodic.dic.images import as_grey_float
from panodic.dic.settings import DICSettings
from panodic.errors import DegenerateInputError, InputError
from panodic.morph.matching import Matches
from panodic.morph.mim import MorphSettings, match_image, reference_features
from panodic.recon.merge import merge_point_clouds
from panodic.recon.triangulate import triangulate_rays

__all__ = ["Patch", "sample_roi", "ring_order", "grid_in_roi", "build_patches",
           "triangulate_patches", "track_patches", "merge_patches", "PatchCloud", "prior_matches",
           "view_matches"]


@dataclass(frozen=True, eq=False)
class Patch:
    """One master view's grid and its matches.

    views : tuple of view indices, the master first
    xy : (V, N, 2) full-sensor px per view (NaN where not matched)
    grid_crop : (N, 2) integer grid of the master in its crop (for ground-truth look-up)
    zncc : (V, N) match quality (1 for the master)
    """

    views: tuple
    xy: np.ndarray
    grid_crop: np.ndarray
    zncc: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        return np.all(np.isfinite(self.xy), axis=2)


def sample_roi(image, subset_size_px: int, *, level: float = 0.15) -> np.ndarray:
    """Sample region of a dark-background image: smoothed grey above ``level`` (fraction of the
    image type's full range), eroded by half a subset (so every subset lies on the sample)."""
    arr = np.asarray(image)
    g = as_grey_float(arr)
    if np.issubdtype(arr.dtype, np.integer):
        g = g / float(np.iinfo(arr.dtype).max)
    s = cv2.GaussianBlur(g, (0, 0), max(1.0, subset_size_px / 6.0))
    mask = (s > level).astype(np.uint8)
    r = max(1, int(subset_size_px) // 2 + 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    return cv2.erode(mask, kernel) > 0


def grid_in_roi(roi, step_px: int) -> np.ndarray:
    """Integer grid points (x, y) at ``step_px`` inside ``roi``."""
    rows, cols = np.nonzero(roi[::step_px, ::step_px])
    return np.column_stack([cols * step_px, rows * step_px]).astype(np.float64)


def ring_order(views, target_point=(0.0, 0.0, 0.0)) -> list[int]:
    """Indices of ``views`` sorted by the azimuth (about z) from which they look at the target."""
    az = []
    for j, v in enumerate(views):
        xy, ok = v.project(np.asarray(target_point, float)[None])
        if not ok[0]:
            raise InputError(f"view {j} does not see the point {tuple(target_point)}; it cannot "
                             "be placed on the ring (missing half-view or wrong geometry?)")
        d = v.rays(xy).directions[0]
        az.append(np.arctan2(-d[1], -d[0]))
    return [int(i) for i in np.argsort(az)]


def _mim(ref, roi_ref, tar, roi_tar, pts, settings: MorphSettings, matches=None,
         features=None):
    """MIM match or all-invalid when the images do not overlap enough (logged as zero matches).

    ``matches`` (morph.matching.Matches, optional) replace SIFT as the start of MIM;
    ``features`` (morph.mim.ReferenceFeatures of ``ref`` in ``roi_ref``, optional) spare the
    reference's SIFT detection.
    """
    try:
        c = match_image(ref, tar, pts, roi=roi_ref, roi_target=roi_tar, settings=settings,
                        matches=matches, reference_features=features)
    except DegenerateInputError:
        return np.full((len(pts), 2), np.nan), np.zeros(len(pts))
    return c.xy_target, np.where(c.valid, c.zncc, 0.0)


def prior_matches(prior, j, i, grid_crop, every: int = 7):
    """Sparse start matches for MIM from a geometric prior, or None (SIFT is used).

    ``prior(j, i, xy_crop) -> (xy_target_crop (N, 2), ok (N,))`` predicts where reference points of
    view ``j`` (crop px) land in view ``i``; every ``every``-th grid point is used.
    """
    if prior is None:
        return None
    pts = np.asarray(grid_crop, float)[::every]
    xy, ok = prior(j, i, pts)
    ok = np.asarray(ok, bool) & np.all(np.isfinite(xy), axis=1)
    return Matches(pts[ok], np.asarray(xy, float)[ok], np.zeros(int(ok.sum())))


def build_patches(images, crops, rois, ring, step_px: int, settings: MorphSettings,
                  neighbours=(-1, 1), min_match_fraction: float = 0.03,
                  prior=None) -> list[Patch]:
    """One patch per ring position: master grid + MIM matches into the ring neighbours.

    ``prior`` (see :func:`prior_matches`) gives MIM its start matches from a geometric model
    (e.g. the nominal rig and a nominal cylinder) where SIFT fails on strongly foreshortened views.

    Raises InputError when a master matches less than ``min_match_fraction`` of its grid into its
    neighbours (the image is from the wrong camera, a half-view is blank, or the views are too far
    apart for subset matching: a 4-camera surround rig at 0.2 of the paper's pixels matches 1 %).
    """
    n = len(ring)
    patches = []
    for pos, j in enumerate(ring):
        grid = grid_in_roi(rois[j], step_px)
        if len(grid) < 10:
            raise InputError(f"view {j}: only {len(grid)} grid points on the sample; the view is "
                             "missing or the sample is out of its image")
        views, xys, zs = [j], [crops[j].to_sensor(grid)], [np.ones(len(grid))]
        feats = None  # the master's SIFT features, detected once for its neighbours
        for off in neighbours:
            if n < 2:
                break
            i = ring[(pos + off) % n]
            if i == j or i in views:
                continue
            start = prior_matches(prior, j, i, grid)
            if start is None and feats is None:
                feats = reference_features(images[j], roi=rois[j], settings=settings)
            xy, z = _mim(images[j], rois[j], images[i], rois[i], grid, settings,
                         matches=start, features=feats)
            views.append(i)
            xys.append(crops[i].to_sensor(xy))
            zs.append(z)
        zs = np.stack(zs)
        if len(views) > 1 and np.mean(zs[1:] > 0) < min_match_fraction:
            raise InputError(
                f"view {j} matches too little of its ring neighbours {views[1:]} "
                f"({np.mean(zs[1:] > 0):.1%} of its grid, {min_match_fraction:.0%} needed): its "
                "image is from another camera, missing, or does not show the sample, or the "
                "neighbouring views overlap too little for subset matching (views far apart: "
                "use more cameras, a finer grid and smaller subsets, or higher resolution)")
        patches.append(Patch(tuple(views), np.stack(xys), grid, zs))
    return patches


def triangulate_patches(patches, models, *, max_ray_distance_mm: float = 0.1) -> list:
    """Triangulation of every patch point from all its matched views (``models[view]``).

    Points whose rays miss each other by more than ``max_ray_distance_mm`` are invalid.
    """
    out = []
    for p in patches:
        bundles = []
        for k, v in enumerate(p.views):
            ok = p.valid[k]
            b = models[v].rays(np.where(ok[:, None], p.xy[k], 0.0))
            bundles.append(b.with_valid(b.valid & ok))
        tri = triangulate_rays(bundles, min_rays=2)
        good = tri.valid & (tri.max_ray_distance_mm <= max_ray_distance_mm)
        out.append(replace(tri, valid=good))
    return out


def track_patches(patches, ref_images, cur_images, crops, rois, settings: DICSettings):
    """Patches of a later state: every patch point tracked in each of its views by subset DIC.

    All points a view holds (from every patch) go through one ``correlate`` call per view; the
    patches' ``zncc`` become those of the tracking (NaN where not tracked).
    """
    per_view: dict[int, list] = {}
    for pi, p in enumerate(patches):
        for k, v in enumerate(p.views):
            per_view.setdefault(v, []).append((pi, k))
    new_xy = [p.xy.copy() for p in patches]
    new_zncc = [np.full(p.zncc.shape, np.nan) for p in patches]
    for v, uses in per_view.items():
        chunks = [crops[v].to_crop(patches[pi].xy[k]) for pi, k in uses]
        pts = np.vstack(chunks)
        ok = np.all(np.isfinite(pts), axis=1)
        cur = np.full(pts.shape, np.nan)
        zncc = np.full(len(pts), np.nan)
        if ok.any():
            res = correlate(ref_images[v], cur_images[v], pts[ok], settings=settings,
                            roi=rois[v])
            moved = np.where(res.valid[:, None], res.displaced_xy, np.nan)
            cur[ok] = crops[v].to_sensor(moved)
            zncc[ok] = np.where(res.valid, res.zncc, np.nan)
        a = 0
        for (pi, k), c in zip(uses, chunks, strict=False):
            new_xy[pi][k] = cur[a:a + len(c)]
            new_zncc[pi][k] = zncc[a:a + len(c)]
            a += len(c)
    return [replace(p, xy=xy, zncc=z)
            for p, xy, z in zip(patches, new_xy, new_zncc, strict=False)]


@dataclass(frozen=True, eq=False)
class PatchCloud:
    """The merged 360° cloud: ``points`` (M, 3), its source (patch, row) and quality per point.

    quality: conditioning of the normal matrix (higher = better-crossing rays); ``ray_mm`` the
    largest ray-to-point distance; ``n_rays`` rays used; ``seam_mm`` the spread of each merged
    group.
    """

    points: np.ndarray
    source_patch: np.ndarray
    source_row: np.ndarray
    quality: np.ndarray
    ray_mm: np.ndarray
    n_rays: np.ndarray
    seam_mm: np.ndarray
    n_merged: np.ndarray = field(default=None)

    def gather(self, per_patch) -> np.ndarray:
        """Per-point values of the merged cloud from per-patch arrays (same rows as the patches)."""
        out = [np.asarray(v) for v in per_patch]
        pairs = zip(self.source_patch, self.source_row, strict=True)
        return np.stack([out[p][r] for p, r in pairs])


def merge_patches(tris, radius_mm: float) -> PatchCloud:
    """Merge the patch triangulations: points closer than ``radius_mm`` across patches are one."""
    idx = [np.flatnonzero(t.valid) for t in tris]
    clouds = [t.points[i] for t, i in zip(tris, idx, strict=False)]
    qual = [t.conditioning[i] for t, i in zip(tris, idx, strict=False)]
    m = merge_point_clouds(clouds, radius_mm, quality=qual)
    src_row = np.array([idx[c][r] for c, r in zip(m.source_cloud, m.source_index, strict=True)],
                       dtype=int)
    ray = np.array([tris[c].max_ray_distance_mm[r]
                    for c, r in zip(m.source_cloud, src_row, strict=True)])
    nr = np.array([tris[c].n_rays[r] for c, r in zip(m.source_cloud, src_row, strict=False)])
    return PatchCloud(m.points, np.asarray(m.source_cloud, int), src_row, m.quality, ray, nr,
                      m.spread_mm, m.n_merged)


def patch_points(tris, cloud: PatchCloud) -> np.ndarray:
    """The merged cloud's points taken from a (re-)triangulation ``tris`` of the same patches."""
    return np.stack([tris[c].points[r] if tris[c].valid[r] else np.full(3, np.nan)
                     for c, r in zip(cloud.source_patch, cloud.source_row, strict=False)])


def view_matches(patches, cloud: PatchCloud, n_views: int):
    """Per merged point and view, from its source patch: (seen (M, V) bool, the view matched
    the point; zncc (M, V), that match's ZNCC, NaN where not seen). Views outside the source
    patch did not match the point."""
    m = len(cloud.source_patch)
    seen = np.zeros((m, n_views), bool)
    zncc = np.full((m, n_views), np.nan)
    rows = np.arange(m)
    for pi, p in enumerate(patches):
        mine = np.flatnonzero(np.asarray(cloud.source_patch) == pi)
        if not len(mine):
            continue
        r = np.asarray(cloud.source_row)[mine]
        for k, v in enumerate(p.views):
            ok = p.valid[k, r] & np.isfinite(p.zncc[k, r]) & (p.zncc[k, r] > 0)
            seen[rows[mine], v] = ok
            zncc[rows[mine], v] = np.where(ok, p.zncc[k, r], np.nan)
    return seen, zncc


def patch_quality(tris, cloud: PatchCloud) -> dict:
    """Per merged point, the quality of its source patch's (re-)triangulation ``tris``:
    ``ray_gap_mm`` (largest point-ray distance, NaN where invalid), ``conditioning`` (0 there)
    and ``n_rays`` (0 there)."""
    rows = list(zip(cloud.source_patch, cloud.source_row, strict=False))
    ok = np.array([tris[c].valid[r] for c, r in rows], bool)
    gap = np.array([tris[c].max_ray_distance_mm[r] for c, r in rows], float)
    cond = np.array([tris[c].conditioning[r] for c, r in rows], float)
    nr = np.array([tris[c].n_rays[r] for c, r in rows], np.int64)
    return {"ray_gap_mm": np.where(ok, gap, np.nan), "conditioning": np.where(ok, cond, 0.0),
            "n_rays": np.where(ok, nr, 0)}


def seam_offsets(tris, cloud: PatchCloud, fit_point, fit_axis, radius) -> np.ndarray:
    """Mean radial deviation of each patch from one cylinder (seam consistency), mm."""
    a = np.asarray(fit_axis, float)
    out = []
    for t in tris:
        p = t.points[t.valid] - fit_point
        r = np.linalg.norm(p - np.outer(p @ a, a), axis=1) - radius
        out.append(float(np.mean(r)) if len(r) else np.nan)
    return np.array(out)


