"""ROI mask files: the automatic ROI as PNG images the user can inspect and edit.

A mask file is an 8-bit grey PNG of the image size: 255 inside the ROI, 0 outside (any nonzero
value reads back as inside, so a mask painted in an image editor works). One file per view,
named by :func:`roi_file_name`: ``roi_cam1.png`` (camera 1), ``roi_cam1_half0.png`` (biprism
camera 1, left half). :func:`write_roi_overlay` writes a colour picture of the image with the
ROI tinted, for checking it at a glance.
"""

from __future__ import annotations

import pathlib

import numpy as np

from panodic.dic.images import as_grey_float
from panodic.errors import ConfigError, ImageError, InputError
from panodic.io.images import read_mask, write_image

__all__ = ["roi_file_name", "write_roi_mask", "read_roi_mask", "write_roi_masks",
           "read_roi_masks", "write_roi_overlay", "load_or_make_rois", "config_masks",
           "crop_mask", "combine_roi"]


def roi_file_name(key) -> str:
    """File name of the mask of view ``key``: a 0-based camera index, a camera name, or a
    ``(camera, half)`` tuple (biprism)."""
    half = None
    if isinstance(key, tuple):
        if len(key) != 2:
            raise InputError(f"a view key is a camera or (camera, half); got {key!r}")
        key, half = key
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        name = f"cam{int(key) + 1}"
    else:
        name = str(key)
    if not name or any(ch in name for ch in '/\\:*?"<>|'):
        raise InputError(f"camera name {name!r} cannot be used in a file name")
    return f"roi_{name}.png" if half is None else f"roi_{name}_half{int(half)}.png"


def write_roi_mask(path, mask) -> pathlib.Path:
    """Write a (H, W) bool mask as a 0/255 8-bit PNG (atomically); returns the path."""
    m = np.asarray(mask)
    if m.ndim != 2:
        raise InputError(f"an ROI mask must be 2-D (H, W); got shape {m.shape}")
    return write_image(path, (m != 0).astype(np.uint8) * 255)


def read_roi_mask(path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a mask image (nonzero = inside) as (H, W) bool; ``shape`` (rows, cols) is checked."""
    return read_mask(path, shape)


def write_roi_masks(out_dir, masks: dict) -> dict:
    """Write ``{view key: mask}`` into folder ``out_dir`` (created); returns ``{key: path}``."""
    d = pathlib.Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    return {key: write_roi_mask(d / roi_file_name(key), m) for key, m in masks.items()}


def read_roi_masks(in_dir, keys, shape: tuple[int, int] | None = None) -> dict:
    """Read the masks of ``keys`` from folder ``in_dir`` (names from :func:`roi_file_name`)."""
    d = pathlib.Path(in_dir)
    return {key: read_roi_mask(d / roi_file_name(key), shape) for key in keys}


def write_roi_overlay(path, image, mask, region=None) -> pathlib.Path:
    """Colour PNG of ``image`` (grey) with the ROI ``mask`` tinted green and, when given, the
    part of ``region`` outside the mask (the half-subset border) tinted yellow."""
    g = as_grey_float(np.asarray(image))
    lo, hi = float(np.min(g)), float(np.max(g))
    g = (g - lo) / (hi - lo) if hi > lo else np.zeros_like(g)
    rgb = np.repeat((0.8 * g)[..., None], 3, axis=2)
    m = np.asarray(mask, bool)
    if m.shape != g.shape:
        raise InputError(f"mask shape {m.shape} differs from the image shape {g.shape}")
    rgb[m, 1] += 0.35
    if region is not None:
        border = np.asarray(region, bool) & ~m
        rgb[border, 0] += 0.35
        rgb[border, 1] += 0.35
    return write_image(path, np.rint(np.clip(rgb, 0, 1) * 255).astype(np.uint8))


def load_or_make_rois(rig, images_by_view: dict, subset_size_px: int, roi_dir, *,
                      overlays: bool = True, **auto_kw) -> tuple[dict, str]:
    """The ROI masks of a run: the user's (edited) files when present, else automatic ones.

    When folder ``roi_dir`` holds a mask file for every view of ``images_by_view`` (names from
    :func:`roi_file_name`), they are read (so a user can correct the automatic ROI in an image
    editor and rerun). Otherwise the masks are computed with
    :func:`panodic.rigs.roi.auto_roi_for_rig` (``auto_kw``: e.g. ``sample_radius_mm``,
    ``sample_z_range_mm``), written there, and, with ``overlays``, a tinted picture of each
    (``overlay_<mask name>``) is written beside it.

    Returns
    -------
    (masks, source) : dict, str
        ``{view key: (H, W) bool}`` and ``"files"`` or ``"auto"``.
    """
    from panodic.rigs.roi import auto_roi_for_rig

    d = pathlib.Path(roi_dir)
    keys = []
    for k in images_by_view:
        keys += [k] if rig.kind != "biprism" or isinstance(k, tuple) else [(k, 0), (k, 1)]
    if keys and all((d / roi_file_name(k)).is_file() for k in keys):
        by_key = {}
        for k in keys:
            img = images_by_view[k] if k in images_by_view else images_by_view[k[0]]
            by_key[k] = read_roi_mask(d / roi_file_name(k), np.asarray(img).shape[:2])
        return by_key, "files"
    masks = auto_roi_for_rig(rig, images_by_view, subset_size_px, **auto_kw)
    write_roi_masks(d, masks)
    if overlays:
        for k, m in masks.items():
            img = images_by_view[k] if k in images_by_view else images_by_view[k[0]]
            write_roi_overlay(d / f"overlay_{roi_file_name(k)}", img, m)
    return masks, "auto"


def config_masks(cfg, shapes: dict) -> dict | None:
    """The user's ROI masks of a run configuration (``roi.mask_pattern``), or None when unset.

    Parameters
    ----------
    cfg : panodic.io.config.Config
    shapes : dict camera name -> (rows, cols) of that camera's images (sensor pixels)

    Returns
    -------
    dict camera name -> (H, W) bool (nonzero pixels of the mask image are inside), in the
    camera's own sensor pixels, or None. Errors name the key, the camera and the file.
    """
    pattern = cfg["roi"]["mask_pattern"]
    if not pattern:
        return None
    if "{camera}" not in pattern:
        raise ConfigError(f"roi.mask_pattern {pattern!r} must contain {{camera}}: one mask image "
                          'per camera, e.g. "masks/{camera}.png"')
    out = {}
    for cam, shape in shapes.items():
        path = cfg.resolve(pattern.format(camera=cam))
        if not path.is_file():
            raise ConfigError(f"roi.mask_pattern: camera {cam!r}: file not found: {path}")
        try:
            mask = read_roi_mask(path, tuple(shape))
        except ImageError as exc:
            raise ImageError(f"roi.mask_pattern: camera {cam!r}: {exc}") from None
        if not mask.any():
            raise ConfigError(f"roi.mask_pattern: camera {cam!r}: the mask {path} is empty (no "
                              "nonzero pixel); paint the sample region in white")
        out[cam] = mask
    return out


def crop_mask(mask, offset_px, size) -> np.ndarray:
    """The window ``offset_px`` (x0, y0), ``size`` (w, h) of a sensor mask; outside the sensor is
    outside the ROI. Returns (h, w) bool."""
    m = np.asarray(mask, bool)
    x0, y0 = (int(v) for v in offset_px)
    w, h = (int(v) for v in size)
    out = np.zeros((h, w), bool)
    xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + w, m.shape[1]), min(y0 + h, m.shape[0])
    if xb > xa and yb > ya:
        out[ya - y0:yb - y0, xa - x0:xb - x0] = m[ya:yb, xa:xb]
    return out


def combine_roi(auto_roi, user_mask, use_auto: bool) -> np.ndarray:
    """The ROI a runner measures: the automatic one restricted to the user's mask
    (``roi.auto = true``), or the user's mask alone (``roi.auto = false``)."""
    user = np.asarray(user_mask, bool)
    return (np.asarray(auto_roi, bool) & user) if use_auto else user.copy()
