"""Automatic region of interest per view: the speckled sample where the rig can show it.

``auto_roi`` intersects two regions and erodes the result by half a subset:

* the **image-based** region: the textured (speckled) sample on a smooth background
  (:func:`panodic.dic.roi.texture_region`: local contrast, Otsu threshold, clean-up);
* the **geometric** region from the optics, when a view or a rig is given: the pixels whose ray
  is valid through the view, i.e. for the cone rig the panoramic annulus (pixels whose ray
  reflects off the cone mirror; optionally only those whose reflected ray reaches the sample's
  radius within its axial extent), for a biprism camera the pixels of one half (its face,
  away from the split-line band), for a camera in air the whole image (silhouette only).

The mask keeps the pixels whose whole square subset lies in the intersection, so DIC subsets
centred on it see the sample only. ``auto_roi_for_rig`` does it for every image of a rig (the
default ROI of ``panodic run`` when the configuration gives no mask).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from panodic.dic.roi import (
    erode_for_subsets,
    keep_large_components,
    keep_largest_cores,
    texture_region,
)
from panodic.errors import InputError

__all__ = ["RoiResult", "view_region", "rig_views", "geometric_region", "auto_roi",
           "auto_roi_for_rig", "camera_index_of"]

_CHUNK = 1 << 18  # pixels traced per batch (bounds the memory of the ray bundles)


@dataclass(frozen=True)
class RoiResult:
    """Automatic ROI of one view.

    mask : (H, W) bool
        Pixels on which a subset can be centred (``region`` eroded by half a subset).
    region : (H, W) bool
        The estimated sample region of the view, before the erosion.
    source : str
        What was used: ``"image"`` or ``"image+<rig kind>"`` / ``"image+view"``.
    allowed : (H, W) bool or None
        The geometric region (None: no geometric constraint).
    """

    mask: np.ndarray
    region: np.ndarray
    source: str
    allowed: np.ndarray | None = None

    @property
    def fraction(self) -> float:
        """Fraction of the image inside the mask."""
        return float(self.mask.mean())


def _reach_ok(bundle, sample_radius_mm, sample_z_range_mm) -> np.ndarray:
    """Rays (about the world z axis) that reach ``sample_radius_mm`` within the z range."""
    o, d = bundle.origins, bundle.directions
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2.0 * (o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1])
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - float(sample_radius_mm) ** 2
    disc = b * b - 4.0 * a * c
    ok = bundle.valid & (disc >= 0) & (a > 1e-12)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.where(ok, disc, 0.0))) / (2.0 * np.where(ok, a, 1.0))
    ok &= s > 0
    if sample_z_range_mm is not None:
        z = o[:, 2] + s * d[:, 2]
        z0, z1 = sorted(float(v) for v in sample_z_range_mm)
        ok &= (z >= z0) & (z <= z1)
    return ok


def _trace_valid(view, xy, sample_radius_mm, sample_z_range_mm) -> np.ndarray:
    out = np.zeros(len(xy), bool)
    for a in range(0, len(xy), _CHUNK):
        bundle = view.rays(xy[a:a + _CHUNK])
        ok = np.asarray(bundle.valid, bool)
        if sample_radius_mm is not None:
            ok = _reach_ok(bundle, sample_radius_mm, sample_z_range_mm)
        out[a:a + _CHUNK] = ok
    return out


def view_region(view, *, sample_radius_mm: float | None = None,
                sample_z_range_mm: tuple[float, float] | None = None,
                coarse_px: int = 4) -> np.ndarray:
    """(H, W) bool: pixels whose ray is valid through ``view``.

    With ``sample_radius_mm`` the ray must also reach that distance from the world z axis
    (the sample's outer radius; the cone and bath axes are z), within ``sample_z_range_mm``.
    The rays of a ``coarse_px`` grid are traced first; every pixel within one coarse cell of a
    change of the coarse mask is then traced exactly (regions narrower than ``coarse_px`` may be
    missed; 1 traces every pixel).
    """
    w, h = (int(v) for v in view.image_size)
    c = max(1, int(coarse_px))
    if c == 1 or min(w, h) < 8 * c:
        gy, gx = np.mgrid[0:h, 0:w]
        xy = np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float64)
        return _trace_valid(view, xy, sample_radius_mm, sample_z_range_mm).reshape(h, w)
    ys, xs = np.arange(0, h, c), np.arange(0, w, c)
    gy, gx = np.meshgrid(ys, xs, indexing="ij")
    xy = np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float64)
    coarse = _trace_valid(view, xy, sample_radius_mm, sample_z_range_mm).reshape(gy.shape)
    # each pixel takes its nearest coarse sample; pixels near a change are traced exactly
    iy = np.minimum((np.arange(h) + c // 2) // c, len(ys) - 1)
    ix = np.minimum((np.arange(w) + c // 2) // c, len(xs) - 1)
    out = coarse[iy[:, None], ix[None, :]]
    k = np.ones((3, 3), np.uint8)
    cu = coarse.astype(np.uint8)
    mixed = (cv2.dilate(cu, k) != cv2.erode(cu, k))[iy[:, None], ix[None, :]]
    mixed[ys[-1]:, :] = True  # beyond the last coarse row / column: traced exactly
    mixed[:, xs[-1]:] = True
    rows, cols = np.nonzero(mixed)
    if len(rows):
        xy = np.column_stack([cols, rows]).astype(np.float64)
        out[rows, cols] = _trace_valid(view, xy, sample_radius_mm, sample_z_range_mm)
    return out


def camera_index_of(rig, key) -> int:
    """0-based camera index from ``key``: an int index or a camera name (``"cam1"``...)."""
    n = int(rig.n_cameras)
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        k = int(key)
    else:
        names = [c.name for c in rig.cameras()]
        if str(key) not in names:
            raise InputError(f"unknown camera {key!r} for the {rig.kind} rig; use an index "
                             f"0..{n - 1} or one of {names}")
        k = names.index(str(key))
    if not 0 <= k < n:
        raise InputError(f"camera index {k} out of range for the {rig.kind} rig (0..{n - 1})")
    return k


def rig_views(rig, camera_index: int, half: int | None = None) -> list:
    """The views of camera ``camera_index`` of ``rig`` that see the sample for DIC.

    Cone rig: the cone-mirror view (the annulus). Biprism rig: the half ``half`` (0 = left,
    1 = right; None: both). Surround rig: the camera's central view.
    """
    views = rig.views()[camera_index_of(rig, camera_index)]
    if rig.kind == "conical":
        return [views[0]]
    if rig.kind == "biprism":
        if half is None:
            return list(views)
        if half not in (0, 1):
            raise InputError(f"half must be 0 (left) or 1 (right) for a biprism camera; got {half}")
        return [views[int(half)]]
    if half not in (None, 0):
        raise InputError(f"the {rig.kind} rig has one view per camera; half must be None")
    return [views[0]]


def geometric_region(rig, camera_index: int, half: int | None = None, *,
                     sample_radius_mm: float | None = None,
                     sample_z_range_mm: tuple[float, float] | None = None) -> np.ndarray:
    """(H, W) bool where camera ``camera_index`` of ``rig`` can see the sample (see module doc).

    For the cone rig, ``sample_radius_mm`` / ``sample_z_range_mm`` (mm; e.g. the artery's outer
    radius and axial extent) keep only the pixels whose reflected ray reaches the sample's
    radius at a height in that range; default: the whole mirror annulus.
    """
    reach = sample_radius_mm if rig.kind == "conical" else None
    out = None
    for v in rig_views(rig, camera_index, half):
        m = view_region(v, sample_radius_mm=reach, sample_z_range_mm=sample_z_range_mm)
        out = m if out is None else (out | m)
    return out


def _one(image, subset_size_px, allowed, window_px, source, max_components=None,
         bridge_px=None) -> RoiResult:
    region = texture_region(image, window_px=window_px, allowed=allowed)
    if bridge_px:
        region = keep_largest_cores(region, int(bridge_px), int(max_components or 1))
    elif max_components is not None:
        region = keep_large_components(region, 1, int(max_components))
    mask = erode_for_subsets(region, subset_size_px)
    return RoiResult(mask, region, source, allowed)


def auto_roi(image, *, subset_size_px: int, view=None, rig=None, camera_index=None,
             half: int | None = None, window_px: int = 7,
             sample_radius_mm: float | None = None,
             sample_z_range_mm: tuple[float, float] | None = None,
             max_components: int | None = None, bridge_px: int | None = None) -> RoiResult:
    """Automatic ROI of one image.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
        The reference image of the view (speckled sample on a smooth background).
    subset_size_px : int
        DIC subset side (px); the region is eroded by half of it.
    view : view, optional
        A view of this image (``image_size``, ``rays``); its valid pixels bound the region.
    rig : ConicalRig | BiprismRig | SurroundRig, optional
        With ``camera_index`` (int or camera name; default 0) and, for the biprism rig, ``half``
        (0 left, 1 right; None: both halves, each eroded on its own).
    window_px : int
        Local-contrast window (px), about twice the speckle size.
    sample_radius_mm, sample_z_range_mm : optional
        Cone rig only: restrict the annulus to rays that reach the sample (see
        :func:`geometric_region`).
    max_components : int, optional
        Keep only the largest pieces of the region (per biprism half).
    bridge_px : int, optional
        Cut connections narrower than twice this (px) before keeping the ``max_components``
        largest pieces (default 1): real images where textured clutter touches the sample's
        silhouette (see :func:`panodic.dic.roi.keep_largest_cores`).

    Returns
    -------
    RoiResult
    """
    img = np.asarray(image)
    shape = img.shape[:2]
    if view is not None and rig is not None:
        raise InputError("give either view= or rig= to auto_roi, not both")
    if view is not None:
        allowed = view_region(view)
        _check_shape(allowed, shape, "the view's image_size")
        return _one(img, subset_size_px, allowed, window_px, "image+view", max_components,
                    bridge_px)
    if rig is None:
        return _one(img, subset_size_px, None, window_px, "image", max_components, bridge_px)
    k = camera_index_of(rig, 0 if camera_index is None else camera_index)
    halves = [half] if (rig.kind != "biprism" or half is not None) else [0, 1]
    results = []
    for hf in halves:
        allowed = geometric_region(rig, k, hf, sample_radius_mm=sample_radius_mm,
                                   sample_z_range_mm=sample_z_range_mm)
        _check_shape(allowed, shape, f"the {rig.kind} rig's lens.image_size")
        results.append(_one(img, subset_size_px, allowed, window_px, f"image+{rig.kind}",
                            max_components, bridge_px))
    if len(results) == 1:
        return results[0]
    a, b = results
    return RoiResult(a.mask | b.mask, a.region | b.region, a.source, a.allowed | b.allowed)


def _check_shape(mask, shape, what):
    if mask.shape != tuple(shape):
        raise InputError(f"image shape {tuple(shape)} does not match {what} "
                         f"({mask.shape[1]} x {mask.shape[0]} px); use the rig scaled to the "
                         "images (rig.scaled(...)) or images of the rig's camera size")


def auto_roi_for_rig(rig, images_by_view: dict, subset_size_px: int, *,
                     window_px: int = 7, max_components: int | None = None,
                     bridge_px: int | None = None, sample_radius_mm: float | None = None,
                     sample_z_range_mm: tuple[float, float] | None = None) -> dict:
    """Automatic ROI masks for the reference images of a rig.

    Parameters
    ----------
    rig : ConicalRig | BiprismRig | SurroundRig
    images_by_view : dict
        ``{camera key: image}`` with the key a 0-based camera index or a camera name
        (``"cam1"``...). For the biprism rig a key may also be ``(camera key, half)`` to ask for
        one half only.
    subset_size_px : int
    window_px, max_components, bridge_px : optional
        As in :func:`auto_roi` (e.g. ``max_components=1, bridge_px=2 * subset_size_px`` for
        real images with textured clutter around the sample).
    sample_radius_mm, sample_z_range_mm : optional
        Cone rig: the nominal sample radius and axial extent (e.g. ``ConicalSettings``); without
        them the whole mirror annulus is allowed, and a textured mirror edge or fixture seen in
        the mirror beyond the sample's ends may enter the mask.

    Returns
    -------
    dict
        Cone / surround rig: ``{camera key: (H, W) bool}``. Biprism rig: ``{(camera key, 0):
        mask of the left half, (camera key, 1): mask of the right half}`` (for a ``(key, half)``
        input key: that key only).
    """
    out = {}
    for key, image in images_by_view.items():
        cam, halves = key, [None]
        if rig.kind == "biprism":
            if isinstance(key, tuple):
                cam, halves = key[0], [int(key[1])]
            else:
                halves = [0, 1]
        for hf in halves:
            res = auto_roi(image, subset_size_px=subset_size_px, rig=rig, camera_index=cam,
                           half=hf, window_px=window_px, sample_radius_mm=sample_radius_mm,
                           sample_z_range_mm=sample_z_range_mm,
                           max_components=max_components, bridge_px=bridge_px)
            out[key if hf is None else (cam, hf)] = res.mask
    return out
