"""Subset shape functions: first order (affine, 6 parameters) and second order (12 parameters).

The warp maps a subset pixel at local offset (ξ, η) from the centre to

    ξ' = ξ + u + ux ξ + uy η + ½ uxx ξ² + uxy ξη + ½ uyy η²
    η' = η + v + vx ξ + vy η + ½ vxx ξ² + vxy ξη + ½ vyy η²

First-order warps compose exactly as 3×3 homogeneous matrices. Second-order warps compose through
the 6×6 lifted matrix of Gao et al. (2015), which acts on (ξ², ξη, η², ξ, η, 1) and drops terms
above quadratic: exact for the affine part, approximate (to products of second-order terms) for the
rest, which is all IC-GN needs because its increments tend to zero.
"""

from __future__ import annotations

import numpy as np

from panodic.dic import _kernels_warp
from panodic.errors import InputError


def _params(p) -> np.ndarray:
    arr = np.ascontiguousarray(p, dtype=np.float64).reshape(-1)
    if arr.shape[0] not in (6, 12):
        raise InputError(f"shape parameters must have 6 or 12 entries; got {arr.shape[0]}")
    return arr


def warp(params, offsets) -> np.ndarray:
    """Displaced local offsets W(ξ; p).

    Parameters
    ----------
    params : (6,) or (12,) float array
    offsets : (N, 2) float array, px
        Local offsets (ξ, η) from the subset centre.

    Returns
    -------
    (N, 2) float64 array, px
    """
    p = _params(params)
    d = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
    x, y = d[:, 0], d[:, 1]
    if p.shape[0] == 6:
        u, ux, uy, v, vx, vy = p
        return np.column_stack([x + u + ux * x + uy * y, y + v + vx * x + vy * y])
    u, ux, uy, uxx, uxy, uyy, v, vx, vy, vxx, vxy, vyy = p
    q = (0.5 * x * x, x * y, 0.5 * y * y)
    return np.column_stack([
        x + u + ux * x + uy * y + uxx * q[0] + uxy * q[1] + uyy * q[2],
        y + v + vx * x + vy * y + vxx * q[0] + vxy * q[1] + vyy * q[2],
    ])


def lifted_matrix(params) -> np.ndarray:
    """The 3×3 (first order) or 6×6 (second order, Gao 2015) matrix of a warp."""
    p = _params(params)
    if p.shape[0] == 6:
        u, ux, uy, v, vx, vy = p
        return np.array([[1 + ux, uy, u], [vx, 1 + vy, v], [0.0, 0.0, 1.0]])
    A = np.empty((6, 6))
    _kernels_warp.lift2(p, A)
    return A


def params_from_matrix(M: np.ndarray) -> np.ndarray:
    """Inverse of :func:`lifted_matrix` (reads the ξ' and η' rows)."""
    M = np.asarray(M, dtype=np.float64)
    if M.shape == (3, 3):
        return np.array([M[0, 2], M[0, 0] - 1, M[0, 1], M[1, 2], M[1, 0], M[1, 1] - 1])
    if M.shape == (6, 6):
        out = np.empty(12)
        _kernels_warp.unlift2(np.ascontiguousarray(M), out)
        return out
    raise InputError(f"warp matrix must be 3x3 or 6x6; got {M.shape}")


def compose(p_outer, p_inner) -> np.ndarray:
    """Parameters of W(p_outer) ∘ W(p_inner) (apply ``p_inner`` first)."""
    a, b = _params(p_outer), _params(p_inner)
    if a.shape != b.shape:
        raise InputError(f"cannot compose warps of {a.shape[0]} and {b.shape[0]} parameters")
    return params_from_matrix(lifted_matrix(a) @ lifted_matrix(b))


def invert(params) -> np.ndarray:
    """Parameters of W(p)⁻¹ (exact at first order, truncated at quadratic terms at second)."""
    p = _params(params)
    return params_from_matrix(np.linalg.inv(lifted_matrix(p)))


def compose_inverse(p, dp) -> np.ndarray:
    """The IC-GN update W(p) ∘ W(dp)⁻¹, computed by the solver's own kernel."""
    a, b = _params(p), _params(dp)
    out = np.empty_like(a)
    if a.shape[0] == 6:
        _kernels_warp.compose_inverse1(a, b, out)
    else:
        _kernels_warp.compose_inverse2(a, b, out, np.empty((6, 6)), np.empty((6, 6)),
                                  np.empty((6, 6)), np.empty((6, 12)))
    return out


def to_order(params, order: int) -> np.ndarray:
    """(N, 2|6|12) parameters in the solver's layout of ``order``: 6 columns for orders 0 and 1
    (order 0: gradients zero), 12 for order 2 (terms dropped or set to zero)."""
    p = np.asarray(params, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 6, 12):
        raise InputError(f"parameters must have shape (N, 2), (N, 6) or (N, 12); got {p.shape}")
    if p.shape[1] == 2:
        six = np.zeros((len(p), 6))
        six[:, 0], six[:, 3] = p[:, 0], p[:, 1]
        p = six
    if order == 0:
        out = np.zeros((len(p), 6))
        out[:, 0], out[:, 3] = p[:, 0], p[:, p.shape[1] // 2]
        return out
    if order == 1:
        return np.ascontiguousarray(p[:, [0, 1, 2, 6, 7, 8]] if p.shape[1] == 12 else p)
    if p.shape[1] == 12:
        return np.ascontiguousarray(p)
    out = np.zeros((len(p), 12))
    out[:, [0, 1, 2, 6, 7, 8]] = p
    return out


def extrapolate(params, dxy) -> np.ndarray:
    """Start parameters at neighbours: displacement carried by the gradients over offsets ``dxy``.

    Parameters
    ----------
    params : (N, 6|12) source parameters ; dxy : (N, 2) offsets neighbour − source, px

    Returns
    -------
    (N, 6|12) parameters whose u, v are W(dxy) − dxy of the source (gradients kept).
    """
    p = np.array(params, dtype=np.float64)
    d = np.asarray(dxy, dtype=np.float64)
    m = p.shape[1] // 2
    x, y = d[:, 0], d[:, 1]
    for j in (0, m):
        p[:, j] = p[:, j] + p[:, j + 1] * x + p[:, j + 2] * y
        if m == 6:
            p[:, j] += 0.5 * p[:, j + 3] * x * x + p[:, j + 4] * x * y + 0.5 * p[:, j + 5] * y * y
            # gradients at the neighbour follow from the second derivatives
            p[:, j + 1] += p[:, j + 3] * x + p[:, j + 4] * y
            p[:, j + 2] += p[:, j + 4] * x + p[:, j + 5] * y
    return p


def _jacobian_hessians(p: np.ndarray):
    """(N, 2) translation, (N, 2, 2) Jacobian ``I + ∇u`` and (N, 2, 2, 2) Hessians of a warp."""
    m = p.shape[1] // 2
    t = np.column_stack([p[:, 0], p[:, m]])
    J = np.empty((len(p), 2, 2))
    J[:, 0, 0], J[:, 0, 1] = 1 + p[:, 1], p[:, 2]
    J[:, 1, 0], J[:, 1, 1] = p[:, m + 1], 1 + p[:, m + 2]
    Q = np.zeros((len(p), 2, 2, 2))
    if m == 6:
        for i, o in enumerate((0, 6)):
            Q[:, i, 0, 0], Q[:, i, 1, 1] = p[:, o + 3], p[:, o + 5]
            Q[:, i, 0, 1] = Q[:, i, 1, 0] = p[:, o + 4]
    return t, J, Q


def _set_hessians(out: np.ndarray, Q: np.ndarray) -> None:
    """Write (N, 2, 2, 2) Hessians into the second-order columns of (N, 12) parameters."""
    for i, o in enumerate((0, 6)):
        out[:, o + 3], out[:, o + 4], out[:, o + 5] = Q[:, i, 0, 0], Q[:, i, 0, 1], Q[:, i, 1, 1]


def chain(p_link, p_first) -> np.ndarray:
    """Warps composed through an updated reference: ``p_first`` (about a point x, to frame r),
    then ``p_link`` (about the point's position x' = x + (u, v) of ``p_first`` in frame r).

    The result, about x, maps an offset ξ to ``t₁ + W_link(W_first(ξ) − t₁)`` (``t₁`` the
    translation of ``p_first``): its translation is ``t₁ + t_link``, its Jacobian the product
    of the Jacobians and, at second order, its Hessians follow the chain rule (exact at ξ = 0).
    Vectorised over rows.

    Parameters
    ----------
    p_link, p_first : (N, 6) or (N, 12) float arrays of one order

    Returns
    -------
    (N, 6) or (N, 12) float64 array
    """
    a = np.asarray(p_link, dtype=np.float64)
    b = np.asarray(p_first, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] not in (6, 12):
        raise InputError(f"chain needs two (N, 6) or (N, 12) arrays of one shape; got "
                         f"{a.shape} and {b.shape}")
    ta, Ja, Qa = _jacobian_hessians(a)
    tb, Jb, Qb = _jacobian_hessians(b)
    t = ta + tb
    J = np.einsum("nij,njk->nik", Ja, Jb)
    m = a.shape[1] // 2
    out = np.empty_like(a)
    out[:, 0], out[:, m] = t[:, 0], t[:, 1]
    out[:, 1], out[:, 2] = J[:, 0, 0] - 1, J[:, 0, 1]
    out[:, m + 1], out[:, m + 2] = J[:, 1, 0], J[:, 1, 1] - 1
    if m == 6:
        Q = (np.einsum("nij,njab->niab", Ja, Qb)
             + np.einsum("nijk,nja,nkb->niab", Qa, Jb, Jb))
        _set_hessians(out, Q)
    return out


def link_between(p_second, p_first) -> np.ndarray:
    """The link warp L with ``chain(L, p_first) = p_second`` (first-order part; second-order
    terms of L set from the chain rule): the motion from the frame of ``p_first`` to that of
    ``p_second``, about the point's position in the former. Vectorised over rows."""
    a = np.asarray(p_second, dtype=np.float64)
    b = np.asarray(p_first, dtype=np.float64)
    ta, Ja, Qa = _jacobian_hessians(a)
    tb, Jb, Qb = _jacobian_hessians(b)
    Jbi = np.linalg.inv(Jb)
    J = np.einsum("nij,njk->nik", Ja, Jbi)
    t = ta - tb
    m = a.shape[1] // 2
    out = np.empty_like(a)
    out[:, 0], out[:, m] = t[:, 0], t[:, 1]
    out[:, 1], out[:, 2] = J[:, 0, 0] - 1, J[:, 0, 1]
    out[:, m + 1], out[:, m + 2] = J[:, 1, 0], J[:, 1, 1] - 1
    if m == 6:
        # Qa = J Qb + Q_L (Jb, Jb)  =>  Q_L = (Qa - J Qb)(Jb⁻¹, Jb⁻¹)
        R = Qa - np.einsum("nij,njab->niab", J, Qb)
        Q = np.einsum("niab,nac,nbd->nicd", R, Jbi, Jbi)
        _set_hessians(out, Q)
    return out
