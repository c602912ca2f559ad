"""Numba kernels of subset warps (private): composition ``W(p) ∘ W(dp)⁻¹`` and its 6×6 lift.

First order: the affine warp as a 3×3 matrix. Second order: the 6×6 lifted matrix of Gao, Cheng,
Fang & Jin (2015), "High-efficiency and high-accuracy digital image correlation for
three-dimensional measurement", Opt. Lasers Eng. 65. Parameter layout as in
:mod:`panodic.dic._kernels`. Numba's cache checks only each function's own file: after editing
this one, delete ``__pycache__/_kernels*.nb?`` too.
"""

from __future__ import annotations

import numpy as np
from numba import njit

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)


# ---------------------------------------------------------------------------------------------
# Warps: composition W(p) ∘ W(dp)^-1
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=True)
def compose_inverse1(p, dp, out):
    """First order: ``out = W(p) ∘ W(dp)⁻¹`` with 3×3 homogeneous matrices (exact)."""
    a11 = 1.0 + dp[1]
    a12 = dp[2]
    a21 = dp[4]
    a22 = 1.0 + dp[5]
    det = a11 * a22 - a12 * a21
    i11 = a22 / det
    i12 = -a12 / det
    i21 = -a21 / det
    i22 = a11 / det
    ti1 = -(i11 * dp[0] + i12 * dp[3])
    ti2 = -(i21 * dp[0] + i22 * dp[3])
    l11 = 1.0 + p[1]
    l12 = p[2]
    l21 = p[4]
    l22 = 1.0 + p[5]
    u = l11 * ti1 + l12 * ti2 + p[0]
    v = l21 * ti1 + l22 * ti2 + p[3]
    out[0] = u
    out[1] = l11 * i11 + l12 * i21 - 1.0
    out[2] = l11 * i12 + l12 * i22
    out[3] = v
    out[4] = l21 * i11 + l22 * i21
    out[5] = l21 * i12 + l22 * i22 - 1.0


@njit(cache=True, fastmath=True)
def lift2(p, A):
    """6×6 matrix A(p) with lift(W(ζ)) ≈ A(p) lift(ζ), lift = (ξ², ξη, η², ξ, η, 1) (Gao 2015).

    Terms above quadratic in (ξ, η) are dropped.
    """
    a0 = p[0]
    a1 = 1.0 + p[1]
    a2 = p[2]
    a3 = 0.5 * p[3]
    a4 = p[4]
    a5 = 0.5 * p[5]
    b0 = p[6]
    b1 = p[7]
    b2 = 1.0 + p[8]
    b3 = 0.5 * p[9]
    b4 = p[10]
    b5 = 0.5 * p[11]
    # row ξ'²
    A[0, 0] = a1 * a1 + 2.0 * a0 * a3
    A[0, 1] = 2.0 * (a1 * a2 + a0 * a4)
    A[0, 2] = a2 * a2 + 2.0 * a0 * a5
    A[0, 3] = 2.0 * a0 * a1
    A[0, 4] = 2.0 * a0 * a2
    A[0, 5] = a0 * a0
    # row ξ'η'
    A[1, 0] = a1 * b1 + a0 * b3 + a3 * b0
    A[1, 1] = a1 * b2 + a2 * b1 + a0 * b4 + a4 * b0
    A[1, 2] = a2 * b2 + a0 * b5 + a5 * b0
    A[1, 3] = a0 * b1 + a1 * b0
    A[1, 4] = a0 * b2 + a2 * b0
    A[1, 5] = a0 * b0
    # row η'²
    A[2, 0] = b1 * b1 + 2.0 * b0 * b3
    A[2, 1] = 2.0 * (b1 * b2 + b0 * b4)
    A[2, 2] = b2 * b2 + 2.0 * b0 * b5
    A[2, 3] = 2.0 * b0 * b1
    A[2, 4] = 2.0 * b0 * b2
    A[2, 5] = b0 * b0
    # rows ξ', η', 1
    A[3, 0] = a3
    A[3, 1] = a4
    A[3, 2] = a5
    A[3, 3] = a1
    A[3, 4] = a2
    A[3, 5] = a0
    A[4, 0] = b3
    A[4, 1] = b4
    A[4, 2] = b5
    A[4, 3] = b1
    A[4, 4] = b2
    A[4, 5] = b0
    for k in range(5):
        A[5, k] = 0.0
    A[5, 5] = 1.0


@njit(cache=True, fastmath=True)
def unlift2(C, out):
    """12 parameters from rows ξ' and η' of a lifted 6×6 matrix."""
    out[0] = C[3, 5]
    out[1] = C[3, 3] - 1.0
    out[2] = C[3, 4]
    out[3] = 2.0 * C[3, 0]
    out[4] = C[3, 1]
    out[5] = 2.0 * C[3, 2]
    out[6] = C[4, 5]
    out[7] = C[4, 3]
    out[8] = C[4, 4] - 1.0
    out[9] = 2.0 * C[4, 0]
    out[10] = C[4, 1]
    out[11] = 2.0 * C[4, 2]


@njit(cache=True, fastmath=True)
def _inv6(A, Ainv, W):
    """Gauss–Jordan inverse of a 6×6 matrix with partial pivoting (W: 6×12 workspace)."""
    for i in range(6):
        for j in range(6):
            W[i, j] = A[i, j]
            W[i, 6 + j] = 1.0 if i == j else 0.0
    for col in range(6):
        piv = col
        for i in range(col + 1, 6):
            if abs(W[i, col]) > abs(W[piv, col]):
                piv = i
        if piv != col:
            for j in range(12):
                tmp = W[col, j]
                W[col, j] = W[piv, j]
                W[piv, j] = tmp
        d = W[col, col]
        if d == 0.0:
            return False
        inv_d = 1.0 / d
        for j in range(12):
            W[col, j] *= inv_d
        for i in range(6):
            if i != col:
                f = W[i, col]
                if f != 0.0:
                    for j in range(12):
                        W[i, j] -= f * W[col, j]
    for i in range(6):
        for j in range(6):
            Ainv[i, j] = W[i, 6 + j]
    return True


@njit(cache=True, fastmath=True)
def compose_inverse2(p, dp, out, A, B, Binv, W):
    """Second order: ``out = W(p) ∘ W(dp)⁻¹`` through the lifted matrices A(p) A(dp)⁻¹."""
    lift2(p, A)
    lift2(dp, B)
    if not _inv6(B, Binv, W):
        for k in range(12):
            out[k] = np.nan
        return
    for i in range(3, 5):
        for j in range(6):
            s = 0.0
            for k in range(6):
                s += A[i, k] * Binv[k, j]
            B[i, j] = s
    unlift2(B, out)
