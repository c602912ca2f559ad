"""Matching a reference grid into another image (the other camera, a later state) by subset DIC
started from features and from solved neighbours, so that it crosses depth discontinuities.

A smooth start (one global shift, a stiff disparity field as in MIM) is wrong on the far side of
a step or on a raised boss, where the disparity jumps by many pixels. Here every start is local:

1. **Feature matches** (:func:`feature_matches`): SIFT keypoints of both images (on images
   reduced by an integer factor to at most ``sift_max_width_px``, as MIM's start matches,
   :mod:`panodic.morph.mim`), Lowe's ratio test and a mutual check. Outliers go by the geometry
   where it is known: for two cameras at one instant each match must triangulate (its two rays
   pass within ``max_epipolar_px``, in front of both cameras), which rejects wrong matches
   without assuming the disparity is smooth; between states of one camera, by the normalised
   median test of PIV.
2. **Local starts** (:func:`local_starts`): at every grid point, a first-order warp fitted to
   its ``start_matches`` nearest feature matches (within ``start_radius_subsets`` subsets) by
   least squares, refitted once without the matches that miss it by more than 2 px. A start
   comes only from features near the point, so the boss and the step each get their own.
3. **Subset DIC** (:func:`match_grid`): IC-GN from those starts (``panodic.dic.correlate`` with
   ``guess=``); then, in waves, every point that failed is solved again from the warp of its
   best solved grid neighbour (highest ZNCC), carried over by the neighbour's gradients, until
   a wave solves nothing new (Pan's reliability-guided propagation, in rounds). A point keeps
   the start that gave it a converged solution above ``zncc_min`` (and through the reverse
   check when set); nothing else is reported as matched.
4. **Edge subsets**: the points still failing (a subset straddling a depth edge, or the border
   of what the other camera sees, holds two motions) are solved again in waves with first-order
   subsets of ``edge_subset_fraction`` of the size, from their solved neighbours: a smaller
   subset near an edge lies on the point's own side (noisier, as its size says; the size is
   kept per point).

Images are cut to the window the grid and its starts need, so an 8-megapixel frame is not
interpolated whole.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
from scipy.spatial import cKDTree

from panodic.dic import DICSettings, Status, correlate
from panodic.dic.grid import neighbour_graph
from panodic.dic.images import as_grey_float
from panodic.dic.shape import extrapolate
from panodic.morph.matching import Matches, match_features, normalized_median_test, sift_features
from panodic.recon.triangulate import triangulate_views

__all__ = ["MatchSettings", "GridMatch", "feature_matches", "local_starts", "match_grid",
           "RETRY"]

#: Failures another start can mend (the others are the subset's own: ROI, texture, edges).
RETRY = (Status.MAX_ITERATIONS, Status.DIVERGED, Status.LOW_ZNCC, Status.REVERSE_CHECK_FAILED,
         Status.NO_START, Status.OUT_OF_BOUNDS)
_REFIT_PX = 2.0  # matches further than this from a point's first local fit are dropped


@dataclass(frozen=True)
class MatchSettings:
    """Options of :func:`match_grid` and its starts (sizes in px of the images matched)."""

    dic: DICSettings
    sift_max_width_px: int = 1700
    sift_ratio: float = 0.8
    start_matches: int = 12
    start_radius_subsets: float = 4.0
    waves: int = 25
    max_epipolar_px: float = 2.0
    #: subsets of this fraction of the size (first order) for the points still failing (0: no)
    edge_subset_fraction: float = 0.6


@dataclass(frozen=True, eq=False)
class GridMatch:
    """A grid matched into one image: ``xy`` (N, 2) px (NaN where not valid), ``valid``,
    ``zncc``, ``status`` (:class:`panodic.dic.Status`), ``params`` (N, 6|12) and the subset
    size it was solved with (``subset_px``, N) per point."""

    xy: np.ndarray
    valid: np.ndarray
    zncc: np.ndarray
    status: np.ndarray
    params: np.ndarray
    subset_px: np.ndarray | None = None

    def counts(self) -> dict:
        vals, counts = np.unique(self.status, return_counts=True)
        return {Status(int(v)).name: int(c) for v, c in zip(vals, counts, strict=True)}


def _reduced(img, factor):
    if factor <= 1:
        return img
    h, w = img.shape[:2]
    return cv2.resize(np.asarray(img, np.float32), (w // factor, h // factor),
                      interpolation=cv2.INTER_AREA)


def _mask_reduced(mask, factor):
    if mask is None or factor <= 1:
        return mask
    h, w = mask.shape
    return cv2.resize(np.asarray(mask, np.uint8), (w // factor, h // factor),
                      interpolation=cv2.INTER_NEAREST) > 0


def feature_matches(reference, target, settings: MatchSettings, *, roi=None, roi_target=None,
                    views=None) -> Matches:
    """SIFT matches of ``reference`` into ``target`` with their outliers removed (see the
    module docstring). ``views``: the (reference, target) camera views when the two images are
    of one instant (the match must triangulate); None between states of one camera."""
    ref, tar = as_grey_float(reference), as_grey_float(target)
    f = max(1, int(np.ceil(ref.shape[1] / max(1, settings.sift_max_width_px))))
    fr = sift_features(_reduced(ref, f), _mask_reduced(roi, f))
    ft = sift_features(_reduced(tar, f), _mask_reduced(roi_target, f))
    m = match_features(fr, ft, ratio=settings.sift_ratio)
    if f > 1:
        up = lambda xy: (xy + 0.5) * f - 0.5  # noqa: E731  centres of the reduced pixels
        m = Matches(up(m.xy_reference), up(m.xy_target), m.ratio)
    if len(m) < 3:
        return m
    if views is not None:
        return m.subset(_triangulates(views, m, settings.max_epipolar_px))
    return m.subset(normalized_median_test(m.xy_reference, m.disparity))


def _triangulates(views, m: Matches, max_px: float) -> np.ndarray:
    """Matches whose triangulated point reprojects within ``max_px`` of both keypoints, in front
    of both cameras (a wrong match off the epipolar line misses)."""
    tri = triangulate_views(list(views), [m.xy_reference, m.xy_target])
    ok = tri.valid.copy()
    pts = np.where(ok[:, None], tri.points, 0.0)
    for v, xy in zip(views, (m.xy_reference, m.xy_target), strict=True):
        proj, front = v.project(pts)
        with np.errstate(invalid="ignore"):
            ok &= front & (np.linalg.norm(proj - xy, axis=1) <= max_px)
    return ok


def local_starts(points_xy, matches: Matches, settings: MatchSettings) -> np.ndarray:
    """(N, 6) first-order starts ``[u ux uy v vx vy]`` at the grid points from their nearest
    feature matches (NaN rows where too few lie within the radius)."""
    pts = np.asarray(points_xy, float)
    out = np.full((len(pts), 6), np.nan)
    k = min(settings.start_matches, len(matches))
    if k < 3 or not len(pts):
        return out
    radius = settings.start_radius_subsets * settings.dic.subset_size_px
    dist, idx = cKDTree(matches.xy_reference).query(pts, k=k, distance_upper_bound=radius)
    dist, idx = dist.reshape(len(pts), k), idx.reshape(len(pts), k)
    near = np.isfinite(dist)
    idx = np.where(near, idx, 0)
    dxy = matches.xy_reference[idx] - pts[:, None, :]
    disp = matches.disparity[idx]
    return _affine(dxy, disp, near)


def _affine(dxy, disp, near) -> np.ndarray:
    """Per point, the least-squares ``disp = (u, v) + J dxy`` over its matches (``dxy``, ``disp``
    (N, k, 2), ``near`` (N, k) the matches it has), refitted once without those further than
    2 px from the first fit; translation only (the median) with fewer than 6 matches or
    collinear ones; NaN rows with fewer than 3."""
    n = len(dxy)
    keep = near.copy()
    A = np.concatenate([np.ones(dxy.shape[:2] + (1,)), dxy], axis=2)  # (N, k, 3)
    p6 = np.full((n, 6), np.nan)
    for _ in range(2):
        cnt = keep.sum(axis=1)
        w = keep.astype(float)
        M = np.einsum("nki,nk,nkj->nij", A, w, A)
        b = np.einsum("nki,nk,nkc->nic", A, w, disp)
        full = cnt >= 6
        det = np.linalg.det(M)
        scale = np.einsum("nii->n", M) ** 3 + 1e-300
        full &= np.abs(det) > 1e-9 * scale
        coef = np.zeros((n, 3, 2))
        if full.any():
            coef[full] = np.linalg.solve(M[full], b[full])
        trans = (cnt >= 3) & ~full
        if trans.any():
            uv = np.nanmedian(np.where(keep[trans][..., None], disp[trans], np.nan), axis=1)
            coef[trans] = 0.0
            coef[trans, 0, :] = uv
        fit = np.einsum("nki,nic->nkc", A, coef)
        p6 = np.column_stack([coef[:, 0, 0], coef[:, 1, 0], coef[:, 2, 0], coef[:, 0, 1],
                              coef[:, 1, 1], coef[:, 2, 1]])
        p6[cnt < 3] = np.nan
        keep = near & (np.linalg.norm(disp - fit, axis=2) <= _REFIT_PX)
    return p6


def _window(shape, pts_ref, pts_tar, margin):
    """(x0, y0, x1, y1) of the window holding both point sets plus ``margin`` px."""
    both = np.vstack([pts_ref, pts_tar[np.all(np.isfinite(pts_tar), axis=1)]])
    x0, y0 = np.floor(both.min(axis=0) - margin).astype(int)
    x1, y1 = np.ceil(both.max(axis=0) + margin).astype(int) + 1
    return max(x0, 0), max(y0, 0), min(x1, shape[1]), min(y1, shape[0])


def _lift(p6, order: int) -> np.ndarray:
    if order == 1:
        return p6
    out = np.zeros((len(p6), 12))
    out[:, [0, 1, 2]] = p6[:, [0, 1, 2]]
    out[:, [6, 7, 8]] = p6[:, [3, 4, 5]]
    return out


def match_grid(reference, target, points_xy, starts, settings: MatchSettings, *,
               roi=None) -> GridMatch:
    """Subset DIC of the grid ``points_xy`` (N, 2 px, one regular lattice) of ``reference`` in
    ``target``, from ``starts`` (N, 6|12; NaN rows: no start) and then from solved neighbours
    in waves (see the module docstring). ``roi``: the reference's ROI mask."""
    ref, tar = as_grey_float(reference), as_grey_float(target)
    s = settings.dic
    pts = np.asarray(points_xy, float)
    n = len(pts)
    starts = np.asarray(starts, float)
    p0 = _lift(starts, s.order) if starts.shape[1] == 6 else starts
    guessed = pts + np.column_stack([p0[:, 0], p0[:, s.n_params // 2]])
    margin = s.subset_size_px + 40
    x0, y0, x1, y1 = _window(ref.shape, pts, guessed, margin)
    off = np.array([x0, y0], float)
    f, g = ref[y0:y1, x0:x1], tar[y0:y1, x0:x1]
    mask = None if roi is None else np.asarray(roi, bool)[y0:y1, x0:x1]
    local = pts - off
    params = np.full((n, s.n_params), np.nan)
    zncc = np.full(n, np.nan)
    status = np.full(n, int(Status.NO_START), np.int8)

    sizes = np.full(n, s.subset_size_px, np.int16)

    def solve(idx, guess, dic=s):
        return correlate(f, g, local[idx], settings=dic, roi=mask, guess=guess)

    res = solve(np.arange(n), p0)
    ok = res.status == Status.CONVERGED
    params[:], zncc[:], status[:] = res.params, res.zncc, res.status
    params[~ok] = np.nan
    indptr, indices = neighbour_graph(pts)
    state = (params, zncc, status, ok)
    _waves(solve, pts, state, (indptr, indices), settings.waves, s, s)
    small = max(5, int(round(s.subset_size_px * settings.edge_subset_fraction)) | 1)
    if settings.edge_subset_fraction > 0 and small < s.subset_size_px:
        # near a depth edge or an occlusion a subset straddles two motions: smaller first-order
        # subsets started from solved neighbours on the point's side
        before = ok.copy()
        dic_small = replace(s, subset_size_px=small, order=1)
        _waves(solve, pts, state, (indptr, indices), settings.waves, s, dic_small)
        sizes[ok & ~before] = small
    xy = np.where(ok[:, None], pts + np.column_stack([params[:, 0], params[:, s.n_params // 2]]),
                  np.nan)
    return GridMatch(xy, ok, zncc, status, params, sizes)


def _waves(solve, pts, state, graph, n_waves: int, dic, dic_used) -> None:
    """Solve failed points again from their best solved neighbour's warp, in waves, with the
    DIC settings ``dic_used`` (parameters kept in ``dic``'s layout); updates ``state``
    (params, zncc, status, ok) in place."""
    params, zncc, status, ok = state
    indptr, indices = graph
    retry_codes = np.array([int(c) for c in RETRY], np.int8)
    tried = np.full(len(pts), -1)  # the neighbour each point was last started from
    first = [0, 1, 2, dic.n_params // 2, dic.n_params // 2 + 1, dic.n_params // 2 + 2]
    for _ in range(n_waves):
        todo = np.flatnonzero(~ok & np.isin(status, retry_codes))
        src = np.full(len(todo), -1)
        for j, i in enumerate(todo):
            nb = indices[indptr[i]:indptr[i + 1]]
            nb = nb[ok[nb]]
            if nb.size:
                k = nb[np.argmax(zncc[nb])]
                if k != tried[i]:
                    src[j] = k
        has = src >= 0
        if not has.any():
            break
        todo, src = todo[has], src[has]
        tried[todo] = src
        guess = extrapolate(params[src], pts[todo] - pts[src])
        if dic_used.n_params != dic.n_params:
            guess = guess[:, first]
        res = solve(todo, guess, dic_used)
        won = res.status == Status.CONVERGED
        got = res.params[won]
        if dic_used.n_params != dic.n_params:
            got = _lift(got, dic.order)
        params[todo[won]] = got
        zncc[todo[won]] = res.zncc[won]
        status[todo] = np.where(won, Status.CONVERGED, res.status)
        ok[todo[won]] = True


def with_dic(settings: MatchSettings, **changes) -> MatchSettings:
    """``settings`` with its DIC settings changed."""
    return replace(settings, dic=replace(settings.dic, **changes))
