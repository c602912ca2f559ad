"""Private helpers shared by the triangle and the smoothed strain: 2-D tensors in local surface
frames.

A local frame is a pair of orthonormal 3-D tangent vectors ``basis (M, 2, 3)`` (rows e₁, e₂) and the
unit normal ``(M, 3)``. A 2-D Green–Lagrange tensor ``E (M, 2, 2)`` is written in that basis.
"""

from __future__ import annotations

import numpy as np

from panodic._util import normalize
from panodic.errors import InputError


def parse_axis(axis):
    """``(point or None, unit direction)`` of a CylinderFit, (point, direction) or direction."""
    if axis is None:
        return None, None
    if hasattr(axis, "axis") and hasattr(axis, "point"):
        point, direction = axis.point, axis.axis
    elif isinstance(axis, (tuple, list)) and len(axis) == 2 and np.size(axis[0]) == 3:
        point, direction = axis
    else:
        point, direction = None, axis
    d = normalize(np.asarray(direction, dtype=np.float64).reshape(-1))
    if d.shape != (3,) or not np.any(d):
        raise InputError(
            "axis must be a CylinderFit, a (point, direction) pair or a non-zero 3-vector"
        )
    p = None if point is None else np.asarray(point, dtype=np.float64).reshape(3)
    return p, d


def principal(E: np.ndarray, basis: np.ndarray):
    """Principal values ``E1 ≥ E2`` (M,) and 3-D unit directions ``dir1, dir2`` (M, 3)."""
    sym = 0.5 * (E + np.swapaxes(E, 1, 2))
    bad = ~np.all(np.isfinite(sym), axis=(1, 2))
    sym = np.where(bad[:, None, None], 0.0, sym)
    w, v = np.linalg.eigh(sym)  # ascending
    e1, e2 = w[:, 1], w[:, 0]
    dir1 = np.einsum("m,mk->mk", v[:, 0, 1], basis[:, 0]) + np.einsum(
        "m,mk->mk", v[:, 1, 1], basis[:, 1]
    )
    dir2 = np.einsum("m,mk->mk", v[:, 0, 0], basis[:, 0]) + np.einsum(
        "m,mk->mk", v[:, 1, 0], basis[:, 1]
    )
    for arr in (e1, e2):
        arr[bad] = np.nan
    dir1[bad] = np.nan
    dir2[bad] = np.nan
    return e1, e2, dir1, dir2


def cylindrical_directions(basis, normal, positions, axis):
    """In-plane axial and circumferential unit directions, each in the local 2-D basis ``(M, 2)``.

    The axial direction is the axis projected onto the local plane; the circumferential one is
    ``a_t × n``, sign-fixed to follow ψ (right-handed about the axis) when the axis point is known.
    """
    point, a = parse_axis(axis)
    a_t = normalize(a[None, :] - (normal @ a)[:, None] * normal)
    c_t = np.cross(a_t, normal)
    if point is not None:
        e_psi = np.cross(a[None, :], positions - point)
        c_t = np.where((np.einsum("ij,ij->i", c_t, e_psi) < 0)[:, None], -c_t, c_t)
    a_loc = np.einsum("mij,mj->mi", basis, a_t)
    c_loc = np.einsum("mij,mj->mi", basis, c_t)
    return a_loc, c_loc


def cylindrical_components(E, basis, normal, positions, axis):
    """``(E_cc, E_aa, E_ca)`` (M,): circumferential, axial and shear components of 2-D tensors."""
    a_loc, c_loc = cylindrical_directions(basis, normal, positions, axis)
    e_cc = np.einsum("mi,mij,mj->m", c_loc, E, c_loc)
    e_aa = np.einsum("mi,mij,mj->m", a_loc, E, a_loc)
    e_ca = np.einsum("mi,mij,mj->m", c_loc, E, a_loc)
    return e_cc, e_aa, e_ca


def frame_from_tangents(G1: np.ndarray, G2: np.ndarray):
    """Orthonormal frame of tangent pairs: ``basis (M,2,3)``, ``normal (M,3)``, ``M (M,2,2)`` local
    components.

    ``e₁ = G1/‖G1‖``, ``n = normalise(G1 × G2)``, ``e₂ = n × e₁``; column j of the 2×2 matrix holds
    the components of tangent ``G_j`` in ``(e₁, e₂)`` (upper triangular).
    """
    e1 = normalize(G1)
    n = normalize(np.cross(G1, G2))
    e2 = np.cross(n, e1)
    basis = np.stack([e1, e2], axis=1)
    comp = np.empty(G1.shape[:-1] + (2, 2))
    comp[..., 0, 0] = np.einsum("ij,ij->i", G1, e1)
    comp[..., 0, 1] = np.einsum("ij,ij->i", G2, e1)
    comp[..., 1, 0] = 0.0
    comp[..., 1, 1] = np.einsum("ij,ij->i", G2, e2)
    return basis, n, comp


def green_lagrange_from_tangents(G1, G2, g1, g2):
    """Green–Lagrange tensor in the reference local frame from reference and current tangent pairs.

    With ``Gmat`` the reference components (upper triangular, from :func:`frame_from_tangents`) and
    ``m = [g_i·g_j]`` the current metric, ``C = Gmat⁻ᵀ m Gmat⁻¹`` and ``E = ½(C − I)``. The current
    in-plane frame is never needed: C depends only on current lengths and angles (METHODS §10 step
    3).

    Returns ``E (M,2,2)``, ``basis (M,2,3)``, ``normal (M,3)``, ``F (M,2,2)`` (in-plane F in the
    reference and current local frames) and ``valid (M,)``.
    """
    basis, normal, gm = frame_from_tangents(G1, G2)
    _, _, cm = frame_from_tangents(g1, g2)
    det = gm[:, 0, 0] * gm[:, 1, 1]
    valid = np.isfinite(det) & (np.abs(det) > 0) & np.all(np.isfinite(cm), axis=(1, 2))
    valid &= np.abs(cm[:, 0, 0] * cm[:, 1, 1]) > 0
    inv = np.zeros_like(gm)
    safe = np.where(valid, det, 1.0)
    inv[:, 0, 0] = gm[:, 1, 1] / safe
    inv[:, 0, 1] = -gm[:, 0, 1] / safe
    inv[:, 1, 1] = gm[:, 0, 0] / safe
    F = np.where(valid[:, None, None], cm @ inv, np.nan)
    C = np.swapaxes(F, 1, 2) @ F
    E = 0.5 * (C - np.eye(2))
    E = 0.5 * (E + np.swapaxes(E, 1, 2))
    return E, basis, normal, F, valid
