"""Image arrays for DIC: any supported image becomes a 2-D float64 grey array.

DIC works on float64 grey values (8-bit quantisation plus interpolation already costs about
0.01 px of bias; rounding to float32 would add more). This module converts 8/16-bit integer,
float and colour arrays; it does not read files (that is :mod:`panodic.io.images`).
"""

from __future__ import annotations

import numpy as np

from panodic.errors import InputError

#: ITU-R BT.601 luma weights for (R, G, B); the same weights OpenCV's RGB2GRAY uses.
_LUMA_RGB = np.array([0.299, 0.587, 0.114])


def as_grey_float(image, name: str = "image", copy: bool = True) -> np.ndarray:
    """Return ``image`` as a C-contiguous ``(H, W)`` float64 grey array.

    Parameters
    ----------
    image : array_like
        ``(H, W)`` grey image, or ``(H, W, 3)`` RGB / ``(H, W, 4)`` RGBA colour image (alpha is
        dropped), or ``(H, W, 1)``. dtype bool, uint8, uint16 (any unsigned or signed integer) or
        float. Grey values keep their scale (an 8-bit image stays in 0..255): ZNSSD and ZNCC do not
        depend on the scale, and keeping it makes noise levels comparable to the source.
    name : str
        Name used in error messages (e.g. ``"reference"``).
    copy : bool
        False: a C-contiguous ``(H, W)`` float64 input is returned itself (checked, not copied),
        for callers that only read it.

    Returns
    -------
    (H, W) float64 array
        A new array (never a view of ``image``) unless ``copy`` is False, so callers may modify
        it.

    Raises
    ------
    InputError
        When the array is not 2-D grey or 3-channel colour, is smaller than 2 × 2, has a
        non-numeric dtype, or contains NaN / infinite values.
    """
    arr = np.asarray(image)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise InputError(f"{name} must be a numeric image array; got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise InputError(f"{name} must be real-valued; got complex dtype {arr.dtype}")
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        grey = arr[:, :, :3].astype(np.float64) @ _LUMA_RGB
    elif arr.ndim == 2:
        grey = np.array(arr, dtype=np.float64, copy=copy or None)
    else:
        raise InputError(
            f"{name} must be a 2-D grey image (H, W) or a colour image (H, W, 3); "
            f"got shape {arr.shape}"
        )
    if grey.shape[0] < 2 or grey.shape[1] < 2:
        raise InputError(f"{name} is too small for DIC: shape {grey.shape} (need at least 2 x 2)")
    if not np.all(np.isfinite(grey)):
        raise InputError(f"{name} contains NaN or infinite grey values; replace or mask them")
    return np.ascontiguousarray(grey)


def same_shape(reference: np.ndarray, current: np.ndarray) -> None:
    """Raise :class:`InputError` unless two grey images have the same ``(H, W)`` shape."""
    if reference.shape[:2] != current.shape[:2]:
        raise InputError(
            "reference and current images must have the same size; got "
            f"{reference.shape[1]}x{reference.shape[0]} and {current.shape[1]}x{current.shape[0]} "
            "(width x height) px"
        )


def as_mask(mask, shape: tuple[int, int] | None = None, name: str = "roi") -> np.ndarray:
    """Return a region-of-interest mask as a ``(H, W)`` bool array (nonzero = inside).

    Parameters
    ----------
    mask : array_like
        ``(H, W)`` bool / numeric array, or a colour image (any nonzero channel counts).
    shape : (rows, cols), optional
        Required image shape; a mismatch raises :class:`InputError`.
    """
    arr = np.asarray(mask)
    if arr.ndim == 3:
        arr = np.any(arr != 0, axis=2)
    if arr.ndim != 2:
        raise InputError(f"{name} mask must be a 2-D array; got shape {arr.shape}")
    out = arr != 0
    if shape is not None and out.shape != tuple(shape[:2]):
        raise InputError(
            f"{name} mask has shape {out.shape} but the images have shape {tuple(shape[:2])}; "
            "use a mask of the image size"
        )
    return out
