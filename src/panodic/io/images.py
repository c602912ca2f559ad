"""Reading and writing image files.

TIFF files (``.tif`` / ``.tiff``, 8/16-bit or float) go through :mod:`tifffile`; every other format
(PNG, JPEG, BMP, ...) through :mod:`imageio`, with OpenCV as a fallback. Colour images come back as
``(H, W, 3)`` RGB arrays in their stored dtype; :func:`panodic.dic.images.as_grey_float` turns them
into grey float64. Every failure raises :class:`~panodic.errors.ImageError` naming the file.
"""

from __future__ import annotations

import os
import pathlib
import tempfile
import warnings

import numpy as np

from panodic.dic.images import as_mask
from panodic.errors import ImageError, InputError

_TIFF_SUFFIXES = (".tif", ".tiff")


def _check_file(path) -> pathlib.Path:
    p = pathlib.Path(path)
    if not p.exists():
        raise ImageError(f"image file not found: {p} (check the path)")
    if p.is_dir():
        raise ImageError(f"{p} is a folder, not an image file")
    if p.stat().st_size == 0:
        raise ImageError(f"{p} is empty (0 bytes); it is not an image")
    return p


def _read_tiff(p: pathlib.Path) -> np.ndarray:
    import tifffile

    try:
        with tifffile.TiffFile(p) as tif:
            if not tif.pages:
                raise ImageError(f"{p} holds no image pages")
            return tif.pages[0].asarray()  # first page only: a stack is not one image
    except ImageError:
        raise
    except Exception as exc:  # tifffile raises several types for bad files
        raise ImageError(f"cannot read {p} as a TIFF image ({type(exc).__name__}: {exc})") from None


def _read_other(p: pathlib.Path) -> np.ndarray:
    errors = []
    try:
        import imageio.v3 as iio

        with warnings.catch_warnings():  # imageio warns while probing legacy plugins
            warnings.simplefilter("ignore")
            arr = np.asarray(iio.imread(p, index=0))
        if arr.ndim >= 2 and arr.size:
            return arr
        errors.append(f"imageio returned shape {arr.shape}")
    except Exception as exc:
        errors.append(f"imageio: {type(exc).__name__}")
    import cv2

    arr = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
    if arr is not None and arr.size:
        if arr.ndim == 3 and arr.shape[2] == 3:
            arr = arr[:, :, ::-1]  # OpenCV gives BGR; callers expect RGB
        elif arr.ndim == 3 and arr.shape[2] == 4:
            arr = arr[:, :, [2, 1, 0, 3]]
        return np.ascontiguousarray(arr)
    errors.append("OpenCV could not decode it")
    raise ImageError(f"{p} is not a readable image or is corrupt ({'; '.join(errors)})")


def read_image(path) -> np.ndarray:
    """Read one image file.

    Parameters
    ----------
    path : str or path-like
        Image file. ``.tif`` / ``.tiff`` are read with tifffile (first page of a stack), anything
        else with imageio (first frame) or OpenCV.

    Returns
    -------
    ndarray
        ``(H, W)`` grey or ``(H, W, 3|4)`` RGB(A) array in the file's dtype (uint8, uint16, float).

    Raises
    ------
    ImageError
        When the file is missing, empty, not an image, corrupt, or not 2-D / colour.
    """
    p = _check_file(path)
    arr = _read_tiff(p) if p.suffix.lower() in _TIFF_SUFFIXES else _read_other(p)
    arr = np.asarray(arr)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if not (arr.ndim == 2 or (arr.ndim == 3 and arr.shape[2] in (3, 4))):
        raise ImageError(
            f"{p} has shape {arr.shape}; expected a grey (H, W) or colour (H, W, 3) image"
        )
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8)
    return arr


def read_mask(path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a region-of-interest mask image: nonzero pixels (any channel) are inside.

    Parameters
    ----------
    path : str or path-like
        Mask image file (any format :func:`read_image` reads).
    shape : (rows, cols), optional
        Expected image shape; a mask of another size raises :class:`ImageError`.

    Returns
    -------
    (H, W) bool array
    """
    arr = read_image(path)
    try:
        return as_mask(arr, shape, name=f"ROI {path}")
    except InputError as exc:
        raise ImageError(str(exc)) from None


def write_image(path, array) -> pathlib.Path:
    """Write an image atomically (temporary file in the same folder, then rename).

    Parameters
    ----------
    path : str or path-like
        Destination; the suffix picks the format (``.tif`` / ``.tiff`` via tifffile, which keeps
        uint16 and float32/64; ``.png`` etc. via imageio, which needs uint8 or uint16).
    array : (H, W) or (H, W, 3|4) array

    Returns
    -------
    pathlib.Path
        The written path. A reader never sees a half-written file, and a failed write leaves any
        previous file unchanged.
    """
    p = pathlib.Path(path)
    arr = np.asarray(array)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8) * 255
    if not (arr.ndim == 2 or (arr.ndim == 3 and arr.shape[2] in (1, 3, 4))):
        raise InputError(f"cannot write an image of shape {arr.shape} to {p}")
    if not p.parent.exists():
        raise ImageError(f"folder {p.parent} does not exist; create it before writing {p.name}")
    suffix = p.suffix.lower()
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=p.suffix or ".tif", dir=p.parent)
    os.close(fd)
    try:
        if suffix in _TIFF_SUFFIXES or not suffix:
            import tifffile

            tifffile.imwrite(tmp, arr)
        else:
            import imageio.v3 as iio

            if arr.dtype.kind == "f":
                raise InputError(
                    f"{p.suffix} cannot hold float images; write a .tif or convert to uint8/uint16"
                )
            iio.imwrite(tmp, arr, extension=suffix)
        os.replace(tmp, p)
    except (InputError, ImageError):
        raise
    except Exception as exc:
        raise ImageError(f"cannot write {p} ({type(exc).__name__}: {exc})") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return p
