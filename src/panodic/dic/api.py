"""``correlate``: subset DIC between a reference and a current image (the public entry point)."""

from __future__ import annotations

import warnings

import numpy as np
from scipy import ndimage

from panodic._util import as_points
from panodic.dic import icgn
from panodic.dic._kernels import BORDER
from panodic.dic.edges import edge_status
from panodic.dic.grid import grid_points, neighbour_graph, roi_coverage
from panodic.dic.images import as_grey_float, as_mask, same_shape
from panodic.dic.interpolation import SplineImage
from panodic.dic.propagate import propagate
from panodic.dic.result import SubsetResult
from panodic.dic.reverse import reverse_check
from panodic.dic.settings import DICSettings
from panodic.dic.status import Status
from panodic.errors import InputError

#: Seeds per side of the tile grid used to place automatic seeds (up to SEED_TILES² seeds).
SEED_TILES = 4
_DEFAULT_SETTINGS = DICSettings()


def _validate(reference, current, settings, roi):
    # correlate only reads the images: no copy of float64 input
    f = as_grey_float(reference, "reference", copy=False)
    g = as_grey_float(current, "current", copy=False)
    same_shape(f, g)
    if not isinstance(settings, DICSettings):
        raise InputError(f"settings must be a DICSettings; got {type(settings).__name__}")
    rows, cols = f.shape
    if settings.subset_size_px > min(rows, cols):
        raise InputError(
            f"subset_size_px = {settings.subset_size_px} is larger than the {cols}x{rows} px "
            "image; use a smaller subset"
        )
    mask = None
    if roi is not None:
        mask = as_mask(roi, f.shape)
        if not mask.any():
            raise InputError(
                "the ROI mask is empty (no nonzero pixel); pass roi=None or a real mask"
            )
    return f, g, mask


def _start_from_guess(guess, n, settings) -> np.ndarray:
    arr = np.asarray(guess, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] in (2, 6, 12):
        arr = np.broadcast_to(arr, (n, arr.shape[0]))
    if arr.ndim != 2 or arr.shape[0] != n or arr.shape[1] not in (2, 6, 12):
        raise InputError(
            f"guess must have shape (N, 2) [u v], (N, 6) or (N, 12) params with N = {n} points; "
            f"got {np.shape(guess)}"
        )
    return arr


def _pick_seeds(xy: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Indices of up to SEED_TILES² active points, one near the middle of each occupied tile."""
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return idx
    pts = xy[idx]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    tile = np.minimum((SEED_TILES * (pts - lo) / span).astype(int), SEED_TILES - 1)
    key = tile[:, 1] * SEED_TILES + tile[:, 0]
    seeds = []
    for t in np.unique(key):
        members = idx[key == t]
        centre = np.median(xy[members], axis=0)
        seeds.append(members[np.argmin(np.linalg.norm(xy[members] - centre, axis=1))])
    return np.asarray(seeds, dtype=np.int64)


def _solve_seeds(f, g, R, C, xy, seeds, settings, mask, tex_min):
    """IC-GN at the seeds from FFT and/or feature starts (per ``settings.seed``).

    The FFT search first looks within one subset size of zero displacement (cheap); where fewer
    than half of the seeds then converge with ``zncc >= zncc_min`` it searches again around the
    global shift of the whole image (any translation), and with ``seed="auto"`` the feature start
    (large rotation, scale change) is the last resort.
    """
    from panodic.dic import seeds as seedmod

    n = len(seeds)
    best = None
    methods = {"auto": ("fft-local", "fft", "features"), "fft": ("fft-local", "fft"),
               "features": ("features",), "none": ("none",)}[settings.seed]
    for method in methods:
        if method == "fft-local":
            uv, _ = seedmod.search_grey(f, g, xy[seeds], settings.subset_size_px,
                                        search_radius_px=settings.subset_size_px)
            start = np.nan_to_num(uv)
        elif method == "fft":
            uv, _ = seedmod.search_grey(f, g, xy[seeds], settings.subset_size_px)
            start = np.nan_to_num(uv)
        elif method == "features":
            p6, _ = seedmod.feature_start(f, g, xy[seeds], settings.subset_size_px, roi=mask)
            start = np.nan_to_num(p6)
        else:
            start = np.zeros((n, 2))
        out = icgn.solve(R, C, xy[seeds], start, settings, tex_min=tex_min)
        good = (out.status == Status.CONVERGED) & (out.zncc >= settings.zncc_min)
        if best is None:
            best = out
        else:
            # keep, per seed, whichever method gave the better converged solution
            prev_good = (best.status == Status.CONVERGED) & (best.zncc >= settings.zncc_min)
            take = good & ~prev_good
            best = icgn.ICGNOutput(
                np.where(take[:, None], out.params, best.params),
                np.where(take, out.zncc, best.zncc),
                np.where(take, out.iterations, best.iterations),
                np.where(take, out.status, best.status).astype(np.int8),
            )
        n_good = int(np.sum((best.status == Status.CONVERGED) & (best.zncc >= settings.zncc_min)))
        if 2 * n_good >= n:
            break  # enough reliable seeds: propagation walks around the others
    return best


def correlate(
    reference,
    current,
    points_xy=None,
    *,
    settings: DICSettings = _DEFAULT_SETTINGS,
    roi=None,
    guess=None,
) -> SubsetResult:
    """Subset DIC (ZNSSD IC-GN) of ``current`` against ``reference``.

    Parameters
    ----------
    reference, current : (H, W) or (H, W, 3) arrays, uint8 / uint16 / float / colour
        Images of the same size; colour becomes grey.
    points_xy : (N, 2) float array, px, optional
        Subset centres (x, y) in the reference. Default: :func:`panodic.dic.grid_points` with
        ``settings.step_px`` (inside ``roi`` when given).
    settings : DICSettings
    roi : (H, W) bool / numeric array, optional
        Region of interest of the reference (nonzero = inside). Subsets with fewer than
        ``settings.roi_fraction`` of their pixels inside get ``OUTSIDE_ROI``; those with fewer
        than ``settings.min_texture_fraction`` on the speckle inside it get ``TEXTURE_EDGE``,
        ``HOLE`` or ``ROI_EDGE`` (:mod:`panodic.dic.edges`).
    guess : (N, 2) [u v], (N, 6) or (N, 12) array, optional
        Start values at every point (e.g. from image morphing). Default: seeds found by
        ``settings.seed`` and reliability-guided propagation over the neighbour graph.

    Returns
    -------
    SubsetResult
        Per-point params, ZNCC, iterations and status (never raises for a point that fails).

    Raises
    ------
    InputError
        Images of different size, a subset larger than the image, an empty ROI, a bad guess shape.
    """
    f, g, mask = _validate(reference, current, settings, roi)
    half = settings.half_px
    if points_xy is None:
        xy = grid_points(f.shape, settings.subset_size_px, settings.step_px, roi=mask,
                         roi_fraction=settings.roi_fraction)
        if len(xy) == 0:
            raise InputError(
                f"no {settings.subset_size_px} px subset fits inside the ROI with roi_fraction "
                f"{settings.roi_fraction}; use a smaller subset or a larger ROI"
            )
    else:
        xy = as_points(points_xy, 2, "points_xy") if np.size(points_xy) else np.zeros((0, 2))
    n = len(xy)
    status = np.full(n, int(Status.NOT_COMPUTED), dtype=np.int8)
    rows, cols = f.shape
    finite = np.all(np.isfinite(xy), axis=1)
    inside = finite.copy()
    lo, hi_x, hi_y = half + BORDER, cols - 1 - half - BORDER, rows - 1 - half - BORDER
    inside[finite] = ((xy[finite, 0] >= lo) & (xy[finite, 0] <= hi_x)
                      & (xy[finite, 1] >= lo) & (xy[finite, 1] <= hi_y))
    status[~inside] = Status.OUT_OF_BOUNDS
    if mask is not None and n:
        cover = np.zeros(n)
        cover[finite] = roi_coverage(mask, xy[finite], half)
        status[inside & (cover < settings.roi_fraction - 1e-12)] = Status.OUTSIDE_ROI
    active = status == Status.NOT_COMPUTED
    if settings.min_texture_fraction > 0 and active.any():
        edge = edge_status(f, xy[active], half, settings.min_texture_fraction, mask)
        status[np.flatnonzero(active)[edge != Status.NOT_COMPUTED]] = edge[
            edge != Status.NOT_COMPUTED]
        active = status == Status.NOT_COMPUTED

    deg = settings.spline_degree
    if settings.prefilter_sigma_px > 0:
        f = ndimage.gaussian_filter(f, settings.prefilter_sigma_px, mode="mirror")
        g = ndimage.gaussian_filter(g, settings.prefilter_sigma_px, mode="mirror")
    R = SplineImage.from_image(f, deg)
    C = SplineImage.from_image(g, deg, gradients=settings.reverse_check_px is not None)
    tex_min = icgn.texture_threshold(R)
    if guess is not None:
        start = _start_from_guess(guess, n, settings)
        no_start = active & ~np.all(np.isfinite(start), axis=1)
        status[no_start] = Status.NO_START
        active &= ~no_start
        out = icgn.solve(R, C, xy, np.nan_to_num(start), settings, todo=active, tex_min=tex_min)
    else:
        seeds = _pick_seeds(xy, active)
        if seeds.size == 0:
            out = icgn.solve(R, C, xy, np.zeros((n, 2)), settings, todo=active, tex_min=tex_min)
        else:
            seed_out = _solve_seeds(f, g, R, C, xy, seeds, settings, mask, tex_min)
            if not np.any(seed_out.status == Status.CONVERGED):
                warnings.warn("no seed point converged; every point gets NO_START", stacklevel=2)
            out = propagate(R, C, xy, settings, active, seeds, seed_out,
                            graph=neighbour_graph(xy), tex_min=tex_min)
    st = np.where(active, out.status, status).astype(np.int8)
    low = (st == Status.CONVERGED) & ~(out.zncc >= settings.zncc_min)
    st[low] = Status.LOW_ZNCC
    if settings.reverse_check_px is not None:
        conv = st == Status.CONVERGED
        ok, oob, _ = reverse_check(R, C, xy, out.params, settings, conv, tex_min=tex_min)
        st[conv & ~ok] = Status.REVERSE_CHECK_FAILED
        st[conv & oob] = Status.OUT_OF_BOUNDS
    params = out.params[:, [0, 3]] if settings.order == 0 else out.params
    return SubsetResult(xy=xy, params=params, zncc=out.zncc, iterations=out.iterations,
                        status=st)
