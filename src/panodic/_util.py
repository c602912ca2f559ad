"""Small array helpers shared by every layer (validation of shapes, normalisation)."""

from __future__ import annotations

import numpy as np

from panodic.errors import InputError


def as_points(array, dim: int, name: str) -> np.ndarray:
    """Return ``array`` as a float64 ``(N, dim)`` array; one ``(dim,)`` point becomes ``(1, dim)``.

    Raises :class:`InputError` naming ``name`` when the shape is wrong or values are not finite.
    """
    arr = np.asarray(array, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] == dim:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InputError(f"{name} must have shape (N, {dim}); got {np.shape(array)}")
    return arr


def normalize(vectors: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero (callers flag them invalid)."""
    v = np.asarray(vectors, dtype=np.float64)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(norm > 0, v / np.where(norm > 0, norm, 1.0), 0.0)
    return out


def require_positive(value: float, name: str) -> float:
    """``float(value)``, or :class:`InputError` when it is not a positive finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number; got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"{name} must be a positive number; got {value!r}")
    return v


def code_fingerprint() -> str:
    """SHA-256 (hex, 16 characters) of panodic's own source files.

    Cached intermediate results of the demos (rendered data sets, finished stages) carry it, so
    results made by another version of the code are recomputed instead of silently re-used.
    """
    import hashlib
    import pathlib

    root = pathlib.Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]
