"""Image-based region of interest: the speckled (textured) sample region of an image.

A speckled sample on a smooth background (a dark or uniform backdrop, an out-of-focus wall) is
found from the *local contrast*: the standard deviation of the grey values in a small window.
The map is bimodal (background: the sensor noise; sample: the speckle contrast) and is split by
Otsu's threshold on its logarithm. The raw region is cleaned (small holes filled, small
components dropped) and finally eroded by half a subset, so that a subset centred on any pixel
of the eroded mask lies wholly in the region (:func:`erode_for_subsets`).

All masks are ``(H, W)`` bool arrays in image rows x columns; sizes are in pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from panodic.dic.images import as_grey_float
from panodic.errors import DegenerateInputError, InputError

__all__ = [
    "local_contrast",
    "otsu_threshold",
    "fill_small_holes",
    "keep_large_components",
    "keep_largest_cores",
    "erode_for_subsets",
    "texture_region",
]

#: least log10 ratio of the median local contrast of the textured class to the rest's
_MIN_SEPARATION = 0.5


def _unit_grey(image) -> np.ndarray:
    """Grey float64 in [0, 1] for integer images (their full range), as is for floats."""
    arr = np.asarray(image)
    g = as_grey_float(arr)
    if np.issubdtype(arr.dtype, np.integer):
        g = g / float(np.iinfo(arr.dtype).max)
    return g


def local_contrast(image, window_px: int = 7) -> np.ndarray:
    """Local standard deviation of the grey values in a ``window_px`` square window.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
        Integer images are scaled to [0, 1] by their type's full range.
    window_px : int
        Side of the square averaging window (px, >= 3).

    Returns
    -------
    (H, W) float64
        Standard deviation (same units as the scaled grey values); the window is reflected at
        the image border.
    """
    w = int(window_px)
    if w < 3:
        raise InputError(f"window_px must be >= 3; got {window_px}")
    g = _unit_grey(image)
    mean = cv2.boxFilter(g, cv2.CV_64F, (w, w), borderType=cv2.BORDER_REFLECT)
    mean2 = cv2.boxFilter(g * g, cv2.CV_64F, (w, w), borderType=cv2.BORDER_REFLECT)
    return np.sqrt(np.maximum(mean2 - mean * mean, 0.0))


def otsu_threshold(values, bins: int = 256) -> float:
    """Otsu's threshold of a 1-D sample (maximal between-class variance over ``bins`` levels).

    Raises
    ------
    DegenerateInputError
        When the values are all equal (nothing to separate).
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2 or v.max() <= v.min():
        raise DegenerateInputError("cannot split a constant image into sample and background: "
                                   "the local contrast is the same everywhere (check the image)")
    hist, edges = np.histogram(v, bins=int(bins))
    centres = 0.5 * (edges[:-1] + edges[1:])
    p = hist.astype(np.float64) / hist.sum()
    w0 = np.cumsum(p)
    m0 = np.cumsum(p * centres)
    mt = m0[-1]
    w1 = 1.0 - w0
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (mt * w0 - m0) ** 2 / (w0 * w1)
    between[~np.isfinite(between)] = -1.0
    best = np.flatnonzero(between >= between.max() * (1.0 - 1e-12))
    k = int(best[len(best) // 2])  # the middle of a plateau (an empty gap between the modes)
    return float(edges[k + 1])


def fill_small_holes(mask, max_area_px: float) -> np.ndarray:
    """Fill the holes of ``mask`` (background components not touching the image border) whose
    area is at most ``max_area_px``; larger holes (e.g. the centre of an annulus) are kept."""
    m = np.asarray(mask, bool)
    inv = (~m).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(inv, connectivity=4)
    h, w = m.shape
    x, y = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    bw, bh = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
    touches = (x == 0) | (y == 0) | (x + bw == w) | (y + bh == h)
    fill = ~touches & (stats[:, cv2.CC_STAT_AREA] <= max_area_px)
    fill[0] = False  # label 0: the mask itself
    return m | fill[labels]


def keep_large_components(mask, min_area_px: float, max_count: int | None = None) -> np.ndarray:
    """Keep the 8-connected components of ``mask`` with at least ``min_area_px`` pixels (at most
    the ``max_count`` largest when given)."""
    m = np.asarray(mask, bool).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    order = np.argsort(areas)[::-1]
    keep = [int(i) + 1 for i in order if areas[i] >= min_area_px]
    if max_count is not None:
        keep = keep[: int(max_count)]
    return np.isin(labels, keep) & (labels > 0)


def keep_largest_cores(mask, bridge_px: int, max_count: int = 1) -> np.ndarray:
    """Keep the ``max_count`` largest pieces of ``mask`` after cutting its bridges.

    The mask is eroded by a disk of radius ``bridge_px`` (which cuts every connection narrower
    than 2 ``bridge_px``, e.g. clutter touching the sample's silhouette), the largest pieces are
    kept and grown back by the same disk inside ``mask``. Parts of the mask narrower than
    2 ``bridge_px`` and corners (rounded to that radius) are lost.
    """
    m = np.asarray(mask, bool).astype(np.uint8)
    r = int(bridge_px)
    if r < 1:
        return keep_large_components(m > 0, 1, max_count)
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    core = keep_large_components(cv2.erode(m, disk) > 0, 1, max_count).astype(np.uint8)
    return (cv2.dilate(core, disk) > 0) & (m > 0)


def erode_for_subsets(mask, subset_size_px: int) -> np.ndarray:
    """Erode by half a subset: keep the pixels whose whole ``subset_size_px`` square subset
    (centred on the pixel) lies in ``mask`` and inside the image."""
    s = int(subset_size_px)
    if s < 1:
        raise InputError(f"subset_size_px must be >= 1; got {subset_size_px}")
    m = np.asarray(mask, bool).astype(np.uint8)
    if s == 1:
        return m > 0
    kernel = np.ones((s, s), np.uint8)  # odd s: symmetric; even s: cv2 anchors at s // 2
    return cv2.erode(m, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0) > 0


def texture_region(image, *, window_px: int = 7, threshold: float | None = None,
                   min_area_px: float | None = None, max_hole_px: float | None = None,
                   allowed=None) -> np.ndarray:
    """The textured (speckled) region of ``image``, before any erosion.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
    window_px : int
        Window of the local contrast (px); about twice the speckle size. The thresholded region
        reaches about half a window beyond the texture, which is eroded back at the end.
    threshold : float, optional
        Local standard deviation (grey, [0, 1] scale) above which a pixel is textured; default:
        Otsu's threshold on log10 of the local contrast over the whole image.
    min_area_px : float, optional
        Components smaller than this are dropped (default 4 window areas).
    max_hole_px : float, optional
        Holes up to this area are filled (default 4 window areas).
    allowed : (H, W) bool, optional
        Where the sample may be (geometric constraint); the region is restricted to it.

    Returns
    -------
    (H, W) bool
    """
    c = local_contrast(image, window_px)
    allow = np.ones(c.shape, bool) if allowed is None else np.asarray(allowed, bool)
    if allow.shape != c.shape:
        raise InputError(f"allowed mask has shape {allow.shape}; the image has {c.shape}")
    if threshold is None:
        floor = 1e-4  # 1/40 of an 8-bit grey level: a noise-free flat background
        logc = np.log10(np.maximum(c, floor))
        t_log = otsu_threshold(logc)  # over the whole image: it has the background too
        lo, hi = np.median(logc[logc <= t_log]), np.median(logc[logc > t_log])
        threshold = 10.0**t_log
        if hi - lo < _MIN_SEPARATION:
            raise DegenerateInputError(
                f"no smooth background found: the local contrast of the textured part is only "
                f"{10 ** (hi - lo):.1f} x that of the rest (need >= {10 ** _MIN_SEPARATION:.0f} x);"
                " give the ROI as a mask image or pass threshold=")
    # the texture is segmented over the whole image and only then cut to ``allowed``, so that
    # the clean-up does not shrink the region along the geometric boundary
    region = c > float(threshold)
    area = float(window_px) ** 2
    min_area = 4 * area if min_area_px is None else float(min_area_px)
    # close notches along the edge narrower than the window, then clean up
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
    region = cv2.morphologyEx(region.astype(np.uint8), cv2.MORPH_CLOSE, k) > 0
    region = fill_small_holes(region, 4 * area if max_hole_px is None else max_hole_px)
    # the window reaches (window - 1) / 2 px beyond the texture: take that back (unbiased edge)
    r = (int(window_px) - 1) // 2
    if r > 0:
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        region = cv2.erode(region.astype(np.uint8), disk, borderType=cv2.BORDER_REPLICATE)
        # opening: drop strips narrower than the window (a bright edge or line, not a texture)
        region = cv2.morphologyEx(region, cv2.MORPH_OPEN, disk) > 0
    return keep_large_components(region & allow, min_area)
