"""Reflection and refraction of ray directions at a surface (METHODS §5, §6).

Both functions work on many rays at once: ``d`` and ``n`` are ``(N, 3)`` arrays (a single ``(3,)``
normal is broadcast to every ray). Directions are unit vectors; inputs are re-normalised so that a
slightly non-unit normal does not bias the result.
"""

from __future__ import annotations

import numpy as np

from panodic._util import normalize, require_positive
from panodic.errors import InputError

__all__ = ["reflect", "refract", "orient_along", "unit_rows"]


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Rows of ``v`` scaled to unit length (zero rows stay zero); faster than a general norm."""
    norm = np.sqrt(np.einsum("ij,ij->i", v, v))
    with np.errstate(invalid="ignore", divide="ignore"):
        return v * np.where(norm > 0, 1.0 / norm, 0.0)[:, None]


def _pair(d, n) -> tuple[np.ndarray, np.ndarray]:
    dd = np.asarray(d, dtype=np.float64)
    nn = np.asarray(n, dtype=np.float64)
    if dd.ndim == 1:
        dd = dd[None, :]
    single = nn.ndim == 1
    if single:
        nn = normalize(nn)
        nn = np.broadcast_to(nn, dd.shape)
    if dd.ndim != 2 or dd.shape[1] != 3 or nn.shape != dd.shape:
        raise InputError(
            f"directions and normals must be (N, 3) arrays of the same shape (or one (3,) normal); "
            f"got {np.shape(d)} and {np.shape(n)}"
        )
    return unit_rows(dd), (nn if single else unit_rows(nn))


def orient_along(normals, directions) -> np.ndarray:
    """Flip each normal so that ``n · d >= 0`` (the orientation :func:`refract` expects).

    Parameters
    ----------
    normals, directions : (N, 3) float64 arrays (``normals`` may be one (3,) vector)

    Returns
    -------
    (N, 3) float64 array of unit normals pointing along the propagation direction.
    """
    d, n = _pair(directions, normals)
    sign = np.where(np.einsum("ij,ij->i", d, n) < 0, -1.0, 1.0)
    return n * sign[:, None]  # a new (N, 3) array, also for a broadcast single normal


def reflect(d, n) -> np.ndarray:
    """Mirror reflection ``r = d - 2 (d · n) n``.

    Parameters
    ----------
    d : (N, 3) float64 array
        Unit incident directions.
    n : (N, 3) or (3,) float64 array
        Surface normals; either orientation gives the same result.

    Returns
    -------
    (N, 3) float64 array of unit reflected directions (angle of incidence = angle of reflection,
    ``d``, ``n`` and ``r`` coplanar).
    """
    dd, nn = _pair(d, n)
    return unit_rows(dd - 2.0 * np.einsum("ij,ij->i", dd, nn)[:, None] * nn)


def refract(d, n, n1, n2) -> tuple[np.ndarray, np.ndarray]:
    """Vector Snell law: refract unit directions ``d`` from index ``n1`` into index ``n2``.

    With ``eta = n1 / n2`` and ``cos_i = n · d``: ``k = 1 - eta^2 (1 - cos_i^2)``; total internal
    reflection when ``k < 0``; otherwise ``t = eta d + (sqrt(k) - eta cos_i) n``.

    Parameters
    ----------
    d : (N, 3) float64 array
        Unit incident directions.
    n : (N, 3) or (3,) float64 array
        Unit surface normals oriented ALONG the propagation (``n · d > 0``, from medium 1 into
        medium 2). Use :func:`orient_along` when the orientation is not known.
    n1, n2 : float or (N,) float64 array
        Refractive indices of the incident and the transmitting medium (> 0).

    Returns
    -------
    t : (N, 3) float64 array
        Unit refracted directions; NaN rows where the ray does not refract.
    valid : (N,) bool array
        False on total internal reflection and where ``n · d <= 0`` (normal not oriented along the
        ray: the formula would silently return a reflection-like direction).
    """
    dd, nn = _pair(d, n)
    for value, name in ((n1, "n1"), (n2, "n2")):
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 0:
            require_positive(float(arr), name)
        elif not np.all(arr > 0):
            raise InputError(f"{name} must hold positive refractive indices")
    eta = np.asarray(n1, dtype=np.float64) / np.asarray(n2, dtype=np.float64)
    eta = np.broadcast_to(eta, (dd.shape[0],))
    cos_i = np.einsum("ij,ij->i", dd, nn)
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    valid = (k >= 0.0) & (cos_i > 0.0)
    root = np.sqrt(np.where(valid, k, 0.0))
    t = eta[:, None] * dd + (root - eta * cos_i)[:, None] * nn
    t = unit_rows(t)
    t[~valid] = np.nan
    return t, valid
