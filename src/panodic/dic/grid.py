"""Point grids for subset DIC, ROI coverage of subsets, and the neighbour graph for propagation."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from panodic.errors import InputError


def _mask(roi, shape) -> np.ndarray:
    m = np.asarray(roi)
    if m.ndim == 3:
        m = np.any(m != 0, axis=2)
    if m.shape != tuple(shape):
        raise InputError(
            f"roi mask has shape {m.shape}, the image {tuple(shape)}; use a mask of the image size"
        )
    return m != 0


def roi_coverage(roi: np.ndarray, xy: np.ndarray, half_px: int) -> np.ndarray:
    """Fraction of each subset's pixels inside the ROI.

    Parameters
    ----------
    roi : (H, W) bool array
    xy : (N, 2) float array, px
        Subset centres (rounded to the nearest pixel); pixels outside the image count as outside.
    half_px : int
        Half subset size h; the subset is ``(2h + 1)²`` pixels.

    Returns
    -------
    (N,) float64 array in [0, 1]
    """
    rows, cols = roi.shape
    s = np.zeros((rows + 1, cols + 1))
    np.cumsum(np.cumsum(roi, axis=0), axis=1, out=s[1:, 1:])
    xi = np.rint(xy[:, 0]).astype(np.int64)
    yi = np.rint(xy[:, 1]).astype(np.int64)
    x0 = np.clip(xi - half_px, 0, cols)
    x1 = np.clip(xi + half_px + 1, 0, cols)
    y0 = np.clip(yi - half_px, 0, rows)
    y1 = np.clip(yi + half_px + 1, 0, rows)
    inside = s[y1, x1] - s[y0, x1] - s[y1, x0] + s[y0, x0]
    return inside / float((2 * half_px + 1) ** 2)


def grid_axes(image_shape, subset_size_px: int, step_px: int) -> tuple[np.ndarray, np.ndarray]:
    """x and y coordinates of the regular lattice of subset centres whose subsets fit the image.

    The lattice is centred so that the margins on both sides differ by at most one pixel.

    Returns
    -------
    xs : (C,) float64 array, px ; ys : (R,) float64 array, px
    """
    rows, cols = (int(v) for v in tuple(image_shape)[:2])
    half = int(subset_size_px) // 2
    step = int(step_px)
    if step < 1:
        raise InputError(f"step_px must be >= 1; got {step_px}")
    axes = []
    for n, what in ((cols, "width"), (rows, "height")):
        span = n - 1 - 2 * half
        if span < 0:
            raise InputError(
                f"subset of {2 * half + 1} px does not fit the image {what} of {n} px; "
                "use a smaller subset_size_px"
            )
        start = half + (span % step) // 2
        axes.append(np.arange(start, n - half, step, dtype=np.float64))
    return axes[0], axes[1]


def grid_points(
    image_shape, subset_size_px: int, step_px: int, roi=None, roi_fraction: float = 0.95
) -> np.ndarray:
    """Subset centres on a regular (rows × cols) lattice, row by row (x fastest).

    Parameters
    ----------
    image_shape : (rows, cols)
    subset_size_px, step_px : int
    roi : (H, W) bool array, optional
        When given, only centres whose subset has at least ``roi_fraction`` of its pixels inside
        are returned.
    roi_fraction : float

    Returns
    -------
    (N, 2) float64 array, px
        (x, y) of each centre.
    """
    xs, ys = grid_axes(image_shape, subset_size_px, step_px)
    gx, gy = np.meshgrid(xs, ys)
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    if roi is not None:
        mask = _mask(roi, tuple(image_shape)[:2])
        xy = xy[roi_coverage(mask, xy, int(subset_size_px) // 2) >= roi_fraction - 1e-12]
    return xy


def neighbour_graph(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Symmetric neighbour graph of points in CSR form (4 nearest of each point, both ways).

    On a regular lattice these are the 4-neighbours (left, right, up, down); scattered points get
    their 4 nearest. Returns ``(indptr (N+1,), indices (M,))`` int64.
    """
    n = len(xy)
    if n < 2:
        return np.zeros(n + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    k = min(5, n)
    _, idx = cKDTree(xy).query(xy, k=k)
    src = np.repeat(np.arange(n), k - 1)
    dst = idx[:, 1:].ravel()
    a = np.concatenate([src, dst])
    b = np.concatenate([dst, src])
    keep = a != b
    pairs = np.unique(np.column_stack([a[keep], b[keep]]), axis=0)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(indptr, pairs[:, 0] + 1, 1)
    return np.cumsum(indptr), pairs[:, 1].astype(np.int64)
