"""Centre of the panoramic annulus in a cone-mirror image (where the cone axis images).

In the conical-mirror rig every camera sees the sample as a textured ring between two circles
centred on the image of the cone axis. The ring is found as the region of high local texture
(local grey-level SD, thresholded with Otsu's method, largest component); its boundary pixels
next to the background that touches the image border form the outer edge, those next to the
largest enclosed background region (the central hole) the inner edge, and two concentric circles
are fitted to them: a linear (Kasa) fit with a shared
centre, then a geometric least-squares refinement. Pixels (x, y) = (column, row).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.optimize import least_squares

from panodic.dic.images import as_grey_float
from panodic.errors import DegenerateInputError


@dataclass(frozen=True)
class AnnulusFit:
    """Concentric-circle fit of the panoramic annulus (px).

    ``inner_radius_px`` is None when only one edge was found (a disc, not a ring).
    ``offset_px`` = centre minus the axis pixel it was compared with.
    """

    centre_xy: np.ndarray
    inner_radius_px: float | None
    outer_radius_px: float
    rms_px: float
    n_edge_points: int
    axis_xy: np.ndarray
    offset_px: np.ndarray


def _otsu(values: np.ndarray) -> float:
    """Otsu threshold of a 1-D sample (256 bins)."""
    hist, edges = np.histogram(values, bins=256)
    centres = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mean0 = m0 / np.maximum(w0, 1)
    mean1 = (m0[-1] - m0) / np.maximum(w1, 1)
    between = w0 * w1 * (mean0 - mean1) ** 2
    return float(centres[np.argmax(between)])


def _ring_mask(img: np.ndarray, window_px: int) -> np.ndarray:
    mean = ndimage.uniform_filter(img, window_px)
    sd = np.sqrt(np.maximum(ndimage.uniform_filter(img * img, window_px) - mean * mean, 0.0))
    mask = sd > _otsu(sd.ravel())
    mask = ndimage.binary_opening(mask, iterations=2)
    labels, n = ndimage.label(mask)
    if n == 0:
        raise DegenerateInputError("no textured region found; is the annulus in the image?")
    sizes = ndimage.sum(mask, labels, index=np.arange(1, n + 1))
    return labels == (1 + int(np.argmax(sizes)))


def _kasa(points: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Linear concentric fit: x^2 + y^2 = 2 cx x + 2 cy y + k_g; returns (cx, cy, r_0, r_1...)."""
    g = np.unique(group)
    a = np.zeros((len(points), 2 + len(g)))
    a[:, 0], a[:, 1] = 2 * points[:, 0], 2 * points[:, 1]
    for j, gid in enumerate(g):
        a[group == gid, 2 + j] = 1.0
    rhs = np.sum(points * points, axis=1)
    sol = np.linalg.lstsq(a, rhs, rcond=None)[0]
    cx, cy = sol[:2]
    radii = np.sqrt(np.maximum(sol[2:] + cx * cx + cy * cy, 0.0))
    return np.concatenate([[cx, cy], radii])


def fit_annulus(image, *, axis_xy=None, window_px: int = 9) -> AnnulusFit:
    """Centre and radii of the textured panoramic annulus; offset from ``axis_xy``.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
    axis_xy : (2,) float, optional
        Pixel where the cone axis should image; default the image centre ((W-1)/2, (H-1)/2).
    window_px : int
        Window of the local-SD texture measure; a few speckle diameters.
    """
    img = as_grey_float(image)
    h, w = img.shape
    axis = np.array(
        [(w - 1) / 2.0, (h - 1) / 2.0] if axis_xy is None else axis_xy, dtype=np.float64
    )
    ring = _ring_mask(img, window_px)
    # background components: those touching the border are "outside", the largest other is the hole
    labels, n = ndimage.label(~ring)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    inner_ids = [k for k in range(1, n + 1) if k not in set(border.tolist())]
    outside = np.isin(labels, border[border > 0])
    hole = np.zeros_like(ring)
    if inner_ids:
        sizes = ndimage.sum(~ring, labels, index=inner_ids)
        hole = labels == inner_ids[int(np.argmax(sizes))]
    grown_out = ndimage.binary_dilation(outside)
    grown_hole = ndimage.binary_dilation(hole)
    edge_out = ring & grown_out
    edge_in = ring & grown_hole
    # the image frame is not an edge of the annulus
    frame = np.zeros_like(ring)
    frame[[0, -1], :] = frame[:, [0, -1]] = True
    edge_out &= ~ndimage.binary_dilation(frame, iterations=2)
    ys = np.concatenate([np.nonzero(edge_in)[0], np.nonzero(edge_out)[0]])
    xs = np.concatenate([np.nonzero(edge_in)[1], np.nonzero(edge_out)[1]])
    group = np.concatenate([np.zeros(int(edge_in.sum()), int), np.ones(int(edge_out.sum()), int)])
    if len(xs) < 30:
        raise DegenerateInputError("the annulus edge has fewer than 30 pixels; cannot fit circles")
    pts = np.column_stack([xs, ys]).astype(np.float64)
    # boundary pixels lie half a pixel inside the ring's true edge: move them outwards
    dist = ndimage.distance_transform_edt(ring) - ndimage.distance_transform_edt(~ring)
    gy, gx = np.gradient(ndimage.gaussian_filter(dist, 1.0))
    norm = np.maximum(np.hypot(gx[ys, xs], gy[ys, xs]), 1e-9)
    pts -= 0.5 * np.column_stack([gx[ys, xs], gy[ys, xs]]) / norm[:, None]
    two = int(edge_in.sum()) >= 15 and int(edge_out.sum()) >= 15
    if not two:
        group[:] = 1
    p0 = _kasa(pts, group)

    def resid(p):
        rad = np.where(group == 1, p[-1], p[2]) if two else p[2]
        return np.linalg.norm(pts - p[:2], axis=1) - rad

    sol = least_squares(resid, p0, loss="soft_l1", f_scale=1.0).x
    res = resid(sol)
    centre = sol[:2]
    return AnnulusFit(
        centre_xy=centre,
        inner_radius_px=float(sol[2]) if two else None,
        outer_radius_px=float(sol[-1]),
        rms_px=float(np.sqrt(np.mean(res * res))),
        n_edge_points=len(pts),
        axis_xy=axis,
        offset_px=centre - axis,
    )
