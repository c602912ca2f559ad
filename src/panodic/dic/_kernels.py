"""Numba kernels of the subset DIC engine (private; plain arrays in, plain arrays out).

* Uniform B-spline evaluation (cubic: 4×4 taps, quintic: 6×6 taps) of prefiltered coefficient
  arrays padded by :data:`PAD` mirrored samples on every side (see
  :func:`panodic.dic.interpolation.spline_coefficients`).
* The ZNSSD inverse-compositional Gauss–Newton solver (Baker & Matthews 2004; Pan, Li & Tong 2013,
  "Fast, robust and accurate DIC without redundant computations", Exp. Mech. 53) with first-order
  (affine) and second-order shape functions. The second-order warp is composed and inverted with the
  6×6 lifted matrix of Gao, Cheng, Fang & Jin (2015), "High-efficiency and high-accuracy digital
  image correlation for three-dimensional measurement", Opt. Lasers Eng. 65. The current image
  is sampled over the warped subset by :mod:`panodic.dic._kernels_sample`; the reliability-guided
  propagation that calls :func:`_solve_point` point by point is
  :mod:`panodic.dic._kernels_propagate` (after editing this file, delete
  ``__pycache__/_kernels_propagate*.nb?`` too: numba's cache checks only each function's own file).

Parameter layout: ``[u ux uy v vx vy]`` or ``[u ux uy uxx uxy uyy v vx vy vxx vxy vyy]``; the
warp maps the local subset offset (ξ, η) to
``ξ' = ξ + u + ux ξ + uy η + ½uxx ξ² + uxy ξη + ½uyy η²`` (and likewise η' with the v terms).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# PAD (mirrored coefficient samples per side) and BORDER (px kept from the image edge) live with
# the subset sampling kernels
from panodic.dic._kernels_sample import BORDER, PAD, sample1, sample2
from panodic.dic._kernels_sample import _wc as _w3  # one definition of the B-spline weights
from panodic.dic._kernels_sample import _wq as _w5

# status codes, equal to panodic.dic.status.Status (kept as literals for numba)
_CONVERGED = 0
_MAX_ITERATIONS = 1
_OUT_OF_BOUNDS = 2
_LOW_TEXTURE = 4
_DIVERGED = 5
_NOT_COMPUTED = 9

_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)
_U5 = np.uint64(5)
# shape-function basis φ_k = c_k ξ^i_k η^j_k, k = 0..5: 1, ξ, η, ½ξ², ξη, ½η²
_PHI_C = (1.0, 1.0, 1.0, 0.5, 1.0, 0.5)
_PHI_X = (0, 1, 0, 2, 1, 0)
_PHI_Y = (0, 0, 1, 0, 1, 2)
_I120 = 1.0 / 120.0


# ---------------------------------------------------------------------------------------------
# B-spline weights (t = fractional position in [0, 1))
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=True)
def _dw3(t):
    """d/dt of :func:`_w3`."""
    s = 1.0 - t
    t2 = t * t
    return -0.5 * s * s, -2.0 * t + 1.5 * t2, 0.5 + t - 1.5 * t2, 0.5 * t2


@njit(cache=True, fastmath=True)
def _dw5(t):
    """d/dt of :func:`_w5`."""
    s = 1.0 - t
    s2 = s * s
    t2 = t * t
    return (
        -5.0 * s2 * s2 * _I120,
        (-50.0 + t * (40.0 + t * (60.0 + t * (-80.0 + 25.0 * t)))) * _I120,
        (t * (-120.0 + t2 * (120.0 - 50.0 * t))) * _I120,
        (50.0 + t * (40.0 + t * (-60.0 + t * (-80.0 + 50.0 * t)))) * _I120,
        (5.0 + t * (20.0 + t * (30.0 + t * (20.0 - 25.0 * t)))) * _I120,
        5.0 * t2 * t2 * _I120,
    )


@njit(cache=True, fastmath=True)
def _row4(c, r, j, a0, a1, a2, a3):
    return c[r, j - 1] * a0 + c[r, j] * a1 + c[r, j + 1] * a2 + c[r, j + 2] * a3


@njit(cache=True, fastmath=True)
def _row6(c, r, j, a0, a1, a2, a3, a4, a5):
    return (
        c[r, j - 2] * a0
        + c[r, j - 1] * a1
        + c[r, j] * a2
        + c[r, j + 1] * a3
        + c[r, j + 2] * a4
        + c[r, j + 3] * a5
    )


@njit(cache=True, fastmath=True)
def _flat6(cf, o, a0, a1, a2, a3, a4, a5):
    return (cf[o] * a0 + cf[o + _U1] * a1) + (cf[o + _U2] * a2 + cf[o + _U3] * a3) + (
        cf[o + _U4] * a4 + cf[o + _U5] * a5)


@njit(cache=True, fastmath=True)
def _flat4(cf, o, a0, a1, a2, a3):
    return (cf[o] * a0 + cf[o + _U1] * a1) + (cf[o + _U2] * a2 + cf[o + _U3] * a3)


@njit(cache=True, fastmath=True)
def _value5(cf, ncol, x, y):
    """Quintic spline value at (x, y) >= 0 from the flattened padded coefficients (ncol columns).

    Unsigned flat offsets spare the negative-index wrap-around checks of 36 loads.
    """
    jx = int(x)
    jy = int(y)
    a0, a1, a2, a3, a4, a5 = _w5(x - jx)
    b0, b1, b2, b3, b4, b5 = _w5(y - jy)
    o = np.uint64((jy + PAD - 2) * ncol + jx + PAD - 2)
    n = np.uint64(ncol)
    r0 = _flat6(cf, o, a0, a1, a2, a3, a4, a5)
    r1 = _flat6(cf, o + n, a0, a1, a2, a3, a4, a5)
    r2 = _flat6(cf, o + _U2 * n, a0, a1, a2, a3, a4, a5)
    r3 = _flat6(cf, o + _U3 * n, a0, a1, a2, a3, a4, a5)
    r4 = _flat6(cf, o + _U4 * n, a0, a1, a2, a3, a4, a5)
    r5 = _flat6(cf, o + _U5 * n, a0, a1, a2, a3, a4, a5)
    return (b0 * r0 + b1 * r1) + (b2 * r2 + b3 * r3) + (b4 * r4 + b5 * r5)


@njit(cache=True, fastmath=True)
def _value3(cf, ncol, x, y):
    """Cubic version of :func:`_value5`."""
    jx = int(x)
    jy = int(y)
    a0, a1, a2, a3 = _w3(x - jx)
    b0, b1, b2, b3 = _w3(y - jy)
    o = np.uint64((jy + PAD - 1) * ncol + jx + PAD - 1)
    n = np.uint64(ncol)
    r0 = _flat4(cf, o, a0, a1, a2, a3)
    r1 = _flat4(cf, o + n, a0, a1, a2, a3)
    r2 = _flat4(cf, o + _U2 * n, a0, a1, a2, a3)
    r3 = _flat4(cf, o + _U3 * n, a0, a1, a2, a3)
    return (b0 * r0 + b1 * r1) + (b2 * r2 + b3 * r3)


@njit(cache=True, fastmath=True)
def spline_value(c, x, y, deg):
    """Value of the B-spline with padded coefficients ``c`` (2-D, C order) at (x, y) px.

    (x, y) must lie in [0, W-1] × [0, H-1] (truncation toward zero is the floor there).
    """
    cf = c.reshape(c.size)
    if deg == 5:
        return _value5(cf, c.shape[1], x, y)
    return _value3(cf, c.shape[1], x, y)


@njit(cache=True, fastmath=True)
def spline_value_grad(c, x, y, deg):
    """(value, d/dx, d/dy) of the B-spline with padded coefficients ``c`` at (x, y) px."""
    jx = int(x)
    jy = int(y)
    tx = x - jx
    ty = y - jy
    j = jx + PAD
    r = jy + PAD
    if deg == 5:
        a0, a1, a2, a3, a4, a5 = _w5(tx)
        d0, d1, d2, d3, d4, d5 = _dw5(tx)
        b0, b1, b2, b3, b4, b5 = _w5(ty)
        e0, e1, e2, e3, e4, e5 = _dw5(ty)
        v0 = _row6(c, r - 2, j, a0, a1, a2, a3, a4, a5)
        v1 = _row6(c, r - 1, j, a0, a1, a2, a3, a4, a5)
        v2 = _row6(c, r, j, a0, a1, a2, a3, a4, a5)
        v3 = _row6(c, r + 1, j, a0, a1, a2, a3, a4, a5)
        v4 = _row6(c, r + 2, j, a0, a1, a2, a3, a4, a5)
        v5 = _row6(c, r + 3, j, a0, a1, a2, a3, a4, a5)
        g0 = _row6(c, r - 2, j, d0, d1, d2, d3, d4, d5)
        g1 = _row6(c, r - 1, j, d0, d1, d2, d3, d4, d5)
        g2 = _row6(c, r, j, d0, d1, d2, d3, d4, d5)
        g3 = _row6(c, r + 1, j, d0, d1, d2, d3, d4, d5)
        g4 = _row6(c, r + 2, j, d0, d1, d2, d3, d4, d5)
        g5 = _row6(c, r + 3, j, d0, d1, d2, d3, d4, d5)
        return (
            b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3 + b4 * v4 + b5 * v5,
            b0 * g0 + b1 * g1 + b2 * g2 + b3 * g3 + b4 * g4 + b5 * g5,
            e0 * v0 + e1 * v1 + e2 * v2 + e3 * v3 + e4 * v4 + e5 * v5,
        )
    a0, a1, a2, a3 = _w3(tx)
    d0, d1, d2, d3 = _dw3(tx)
    b0, b1, b2, b3 = _w3(ty)
    e0, e1, e2, e3 = _dw3(ty)
    v0 = _row4(c, r - 1, j, a0, a1, a2, a3)
    v1 = _row4(c, r, j, a0, a1, a2, a3)
    v2 = _row4(c, r + 1, j, a0, a1, a2, a3)
    v3 = _row4(c, r + 2, j, a0, a1, a2, a3)
    g0 = _row4(c, r - 1, j, d0, d1, d2, d3)
    g1 = _row4(c, r, j, d0, d1, d2, d3)
    g2 = _row4(c, r + 1, j, d0, d1, d2, d3)
    g3 = _row4(c, r + 2, j, d0, d1, d2, d3)
    return (
        b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3,
        b0 * g0 + b1 * g1 + b2 * g2 + b3 * g3,
        e0 * v0 + e1 * v1 + e2 * v2 + e3 * v3,
    )


@njit(cache=True, parallel=True, fastmath=True)
def sample_points(c, xy, deg, with_grad):
    """Evaluate the spline at (N, 2) points → (N, 3) [value, d/dx, d/dy] (grads 0 unless asked)."""
    n = xy.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        if with_grad:
            v, gx, gy = spline_value_grad(c, xy[i, 0], xy[i, 1], deg)
            out[i, 0] = v
            out[i, 1] = gx
            out[i, 2] = gy
        else:
            out[i, 0] = spline_value(c, xy[i, 0], xy[i, 1], deg)
    return out


def node_gradients(c, rows, cols, deg):
    """d/dx and d/dy of the spline at every integer pixel → two (rows, cols) arrays.

    The outputs are allocated by numpy (which asks the kernel for huge pages on large arrays:
    half the time of filling arrays that numba allocates, where every 4 KiB page faults).
    """
    gx = np.empty((rows, cols))
    gy = np.empty((rows, cols))
    _node_gradients(c, rows, cols, deg, gx, gy)
    return gx, gy


@njit(cache=True, parallel=True, fastmath=True)
def _node_gradients(c, rows, cols, deg, gx, gy):
    """Fill gx, gy (rows, cols) with d/dx and d/dy of the spline at every integer pixel.

    At t = 0 the weights are the constant taps: cubic values (1, 4, 1)/6 and derivative
    (−1, 0, 1)/2; quintic values (1, 26, 66, 26, 1)/120 and derivative (−5, −50, 0, 50, 5)/120.
    """
    for r in prange(rows):
        R = r + PAD
        for q in range(cols):
            Q = q + PAD
            if deg == 5:
                dsum = 0.0
                vsum = 0.0
                for k in range(-2, 3):
                    w = (1.0, 26.0, 66.0, 26.0, 1.0)[k + 2]
                    # d/dx: derivative taps along the row, value taps across rows
                    dx = (50.0 * (c[R + k, Q + 1] - c[R + k, Q - 1])
                          + 5.0 * (c[R + k, Q + 2] - c[R + k, Q - 2]))
                    dy = (50.0 * (c[R + 1, Q + k] - c[R - 1, Q + k])
                          + 5.0 * (c[R + 2, Q + k] - c[R - 2, Q + k]))
                    dsum += w * dx
                    vsum += w * dy
                gx[r, q] = dsum / 14400.0
                gy[r, q] = vsum / 14400.0
            else:
                dsum = 0.0
                vsum = 0.0
                for k in range(-1, 2):
                    w = (1.0, 4.0, 1.0)[k + 1]
                    dsum += w * (c[R + k, Q + 1] - c[R + k, Q - 1])
                    vsum += w * (c[R + 1, Q + k] - c[R - 1, Q + k])
                gx[r, q] = dsum / 12.0
                gy[r, q] = vsum / 12.0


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


# ---------------------------------------------------------------------------------------------
# Small dense linear algebra
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=True)
def _cholesky(H, L, n):
    """Lower Cholesky factor of the leading n×n block of H; False unless positive definite."""
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not (s > 1e-12 * H[j, j]) or s <= 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@njit(cache=True, fastmath=True)
def _chol_solve(L, b, x, n):
    """Solve (L Lᵀ) x = b."""
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


# ---------------------------------------------------------------------------------------------
# IC-GN
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=True)
def _reference_subset(x0, y0, half, ref_img, ref_gx, ref_gy, ref_coef, deg, fs, fxs, fys):
    """Where the reference subset's values and gradients are: ``(ok, F, GX, GY, base, stride)``.

    Row r (0 .. 2h) of the subset is ``F[base + r stride : base + r stride + 2h + 1]`` (raw grey
    values; likewise the gradients). Centres on the pixel grid are read in place from the image
    and its precomputed spline gradients; others (the reverse check, morphed frames) evaluate the
    reference spline into the workspace ``fs, fxs, fys``. ``ok`` is False when the subset leaves
    the image.
    """
    rows, cols = ref_img.shape
    w = 2 * half + 1
    if not (x0 - half >= BORDER and x0 + half <= cols - 1.0 - BORDER
            and y0 - half >= BORDER and y0 + half <= rows - 1.0 - BORDER):
        return False, fs, fxs, fys, 0, w
    xi = np.rint(x0)
    yi = np.rint(y0)
    if abs(x0 - xi) < 1e-9 and abs(y0 - yi) < 1e-9:
        base = (int(yi) - half) * cols + int(xi) - half
        return (True, ref_img.reshape(rows * cols), ref_gx.reshape(rows * cols),
                ref_gy.reshape(rows * cols), base, cols)
    i = 0
    for dy in range(-half, half + 1):
        for k in range(w):
            f, gx, gy = spline_value_grad(ref_coef, x0 + (k - half), y0 + dy, deg)
            fs[i + k] = f
            fxs[i + k] = gx
            fys[i + k] = gy
        i += w
    return True, fs, fxs, fys, 0, w


@njit(cache=True, fastmath=True)
def _solve_point(x0, y0, p, ref_img, ref_gx, ref_gy, ref_coef, cur_coef, deg, half, npar,
                 max_iter, conv_px, tex_min, ws):
    """IC-GN at one subset centre (x0, y0); ``p`` (npar,) holds the start and receives the result.

    Returns ``(status, zncc, iterations)``. ``ws`` is a per-thread workspace (see _workspace).
    """
    fs, fxs, fys, H, L, sf, s1, sg, b, dp, pn, A, B, Binv, W, mom = ws
    m = npar // 2
    npix = (2 * half + 1) * (2 * half + 1)
    if not (np.isfinite(x0) and np.isfinite(y0)):
        return _OUT_OF_BOUNDS, np.nan, 0
    for k in range(npar):
        if not np.isfinite(p[k]):
            return _DIVERGED, np.nan, 0
    # 1. reference subset: values and spline gradients (in place or in the workspace)
    ok, F, GX, GY, base, stride = _reference_subset(x0, y0, half, ref_img, ref_gx, ref_gy,
                                                    ref_coef, deg, fs, fxs, fys)
    if not ok:
        return _OUT_OF_BOUNDS, np.nan, 0
    # 2. steepest-descent images SD = [fx φ, fy φ], φ = (1, ξ, η, ½ξ², ξη, ½η²): the Hessian
    # H = Σ SDᵀSD and the constant sums Σ SD·f̃, Σ SD are moments Σ w ξ^i η^j of the weights
    # w = fx², fx fy, fy², fx f̃, fy f̃, fx, fy; accumulate them row by row in scalars (with the
    # raw f: Σ fx f̃ ξ^i η^j = Σ fx f ξ^i η^j − f̄ Σ fx ξ^i η^j once f̄ is known)
    for w in range(7):
        for a in range(5):
            for c in range(5):
                mom[w, a, c] = 0.0
    fsum = 0.0
    fsq = 0.0
    i = base
    for dyi in range(-half, half + 1):
        xx0 = xx1 = xx2 = xx3 = xx4 = 0.0
        xy0 = xy1 = xy2 = xy3 = xy4 = 0.0
        yy0 = yy1 = yy2 = yy3 = yy4 = 0.0
        pf0 = pf1 = pf2 = qf0 = qf1 = qf2 = 0.0
        px0 = px1 = px2 = qy0 = qy1 = qy2 = 0.0
        f_row = F[i:i + 2 * half + 1]
        gx_row = GX[i:i + 2 * half + 1]
        gy_row = GY[i:i + 2 * half + 1]
        if m == 3:
            # first order needs the H moments to degree 2 and the others to degree 1
            for k in range(2 * half + 1):
                dx = float(k - half)
                gx = gx_row[k]
                gy = gy_row[k]
                f = f_row[k]
                fsum += f
                fsq += f * f
                a = gx * gx
                bb = gx * gy
                c = gy * gy
                xx0 += a
                xx1 += a * dx
                xx2 += a * dx * dx
                xy0 += bb
                xy1 += bb * dx
                xy2 += bb * dx * dx
                yy0 += c
                yy1 += c * dx
                yy2 += c * dx * dx
                pf0 += gx * f
                pf1 += gx * f * dx
                qf0 += gy * f
                qf1 += gy * f * dx
                px0 += gx
                px1 += gx * dx
                qy0 += gy
                qy1 += gy * dx
        else:
            # (Σf, Σf² in their own loop: the moments below already use 30 accumulators)
            for k in range(2 * half + 1):
                fsum += f_row[k]
                fsq += f_row[k] * f_row[k]
            for k in range(2 * half + 1):
                dx = float(k - half)
                dx2 = dx * dx
                gx = gx_row[k]
                gy = gy_row[k]
                f = f_row[k]
                a = gx * gx
                bb = gx * gy
                c = gy * gy
                xx0 += a
                xx1 += a * dx
                xx2 += a * dx2
                xx3 += a * dx2 * dx
                xx4 += a * dx2 * dx2
                xy0 += bb
                xy1 += bb * dx
                xy2 += bb * dx2
                xy3 += bb * dx2 * dx
                xy4 += bb * dx2 * dx2
                yy0 += c
                yy1 += c * dx
                yy2 += c * dx2
                yy3 += c * dx2 * dx
                yy4 += c * dx2 * dx2
                pf0 += gx * f
                pf1 += gx * f * dx
                pf2 += gx * f * dx2
                qf0 += gy * f
                qf1 += gy * f * dx
                qf2 += gy * f * dx2
                px0 += gx
                px1 += gx * dx
                px2 += gx * dx2
                qy0 += gy
                qy1 += gy * dx
                qy2 += gy * dx2
        i += stride
        dy = float(dyi)
        if m == 3:
            # fold the row into the moments that first order uses: degree 2 for H, 1 for the rest
            dy2 = dy * dy
            mom[0, 0, 0] += xx0
            mom[0, 0, 1] += xx0 * dy
            mom[0, 0, 2] += xx0 * dy2
            mom[0, 1, 0] += xx1
            mom[0, 1, 1] += xx1 * dy
            mom[0, 2, 0] += xx2
            mom[1, 0, 0] += xy0
            mom[1, 0, 1] += xy0 * dy
            mom[1, 0, 2] += xy0 * dy2
            mom[1, 1, 0] += xy1
            mom[1, 1, 1] += xy1 * dy
            mom[1, 2, 0] += xy2
            mom[2, 0, 0] += yy0
            mom[2, 0, 1] += yy0 * dy
            mom[2, 0, 2] += yy0 * dy2
            mom[2, 1, 0] += yy1
            mom[2, 1, 1] += yy1 * dy
            mom[2, 2, 0] += yy2
            mom[3, 0, 0] += pf0
            mom[3, 0, 1] += pf0 * dy
            mom[3, 1, 0] += pf1
            mom[4, 0, 0] += qf0
            mom[4, 0, 1] += qf0 * dy
            mom[4, 1, 0] += qf1
            mom[5, 0, 0] += px0
            mom[5, 0, 1] += px0 * dy
            mom[5, 1, 0] += px1
            mom[6, 0, 0] += qy0
            mom[6, 0, 1] += qy0 * dy
            mom[6, 1, 0] += qy1
            continue
        dyp = 1.0
        for c in range(5):
            mom[0, 0, c] += xx0 * dyp
            mom[0, 1, c] += xx1 * dyp
            mom[0, 2, c] += xx2 * dyp
            mom[0, 3, c] += xx3 * dyp
            mom[0, 4, c] += xx4 * dyp
            mom[1, 0, c] += xy0 * dyp
            mom[1, 1, c] += xy1 * dyp
            mom[1, 2, c] += xy2 * dyp
            mom[1, 3, c] += xy3 * dyp
            mom[1, 4, c] += xy4 * dyp
            mom[2, 0, c] += yy0 * dyp
            mom[2, 1, c] += yy1 * dyp
            mom[2, 2, c] += yy2 * dyp
            mom[2, 3, c] += yy3 * dyp
            mom[2, 4, c] += yy4 * dyp
            mom[3, 0, c] += pf0 * dyp
            mom[3, 1, c] += pf1 * dyp
            mom[3, 2, c] += pf2 * dyp
            mom[4, 0, c] += qf0 * dyp
            mom[4, 1, c] += qf1 * dyp
            mom[4, 2, c] += qf2 * dyp
            mom[5, 0, c] += px0 * dyp
            mom[5, 1, c] += px1 * dyp
            mom[5, 2, c] += px2 * dyp
            mom[6, 0, c] += qy0 * dyp
            mom[6, 1, c] += qy1 * dyp
            mom[6, 2, c] += qy2 * dyp
            dyp *= dy
    fmean = fsum / npix
    ssf = fsq - npix * fmean * fmean
    for a in range(5):
        for c in range(5):
            mom[3, a, c] -= fmean * mom[5, a, c]
            mom[4, a, c] -= fmean * mom[6, a, c]
    for a in range(npar):
        ka = a % m
        ba = a // m
        sf[a] = _PHI_C[ka] * mom[3 + ba, _PHI_X[ka], _PHI_Y[ka]]
        s1[a] = _PHI_C[ka] * mom[5 + ba, _PHI_X[ka], _PHI_Y[ka]]
        for c in range(npar):
            kc = c % m
            H[a, c] = _PHI_C[ka] * _PHI_C[kc] * mom[
                ba + c // m, _PHI_X[ka] + _PHI_X[kc], _PHI_Y[ka] + _PHI_Y[kc]]
    sxx = mom[0, 0, 0]
    sxy = mom[1, 0, 0]
    syy = mom[2, 0, 0]
    lam = 0.5 * (sxx + syy - np.sqrt((sxx - syy) ** 2 + 4.0 * sxy * sxy))
    if not (ssf > 0.0) or lam / npix < tex_min:
        return _LOW_TEXTURE, np.nan, 0
    if not _cholesky(H, L, npar):
        return _LOW_TEXTURE, np.nan, 0
    df = np.sqrt(ssf)
    rows = cur_coef.shape[0] - 2 * PAD
    cols = cur_coef.shape[1] - 2 * PAD
    xmax = cols - 1.0 - BORDER
    ymax = rows - 1.0 - BORDER
    u_start = p[0]
    v_start = p[m]
    h2 = float(half * half)
    h4 = h2 * h2
    zncc = np.nan
    conv2 = conv_px * conv_px
    for it in range(max_iter):
        # 3. warp the subset and sample the current image; accumulate Σg, Σg², Σf̃g, Σ SD·g
        if m == 3:
            ok, gsum, gsq, cross = sample1(p, x0, y0, half, cur_coef, deg, xmax, ymax, fmean,
                                           F, GX, GY, base, stride, sg)
        else:
            ok, gsum, gsq, cross = sample2(p, x0, y0, half, cur_coef, deg, xmax, ymax, fmean,
                                           F, GX, GY, base, stride, sg)
        if not ok:
            return _OUT_OF_BOUNDS, zncc, it
        gmean = gsum / npix
        ssg = gsq - npix * gmean * gmean
        if not (ssg > 1e-12 * (gsq + 1e-300)):
            return _DIVERGED, np.nan, it + 1
        dg = np.sqrt(ssg)
        ratio = df / dg
        zncc = cross / (df * dg)
        # 4. Gauss–Newton increment: b = Σ SD (f̃ − Δf/Δg (g − ḡ)), dp = −H⁻¹ b
        for a in range(npar):
            b[a] = sf[a] - ratio * (sg[a] - gmean * s1[a])
        _chol_solve(L, b, dp, npar)
        for a in range(npar):
            dp[a] = -dp[a]
        # 5. inverse-compositional update W(p) ← W(p) ∘ W(dp)⁻¹
        if m == 3:
            compose_inverse1(p, dp, pn)
            norm2 = (dp[0] ** 2 + dp[3] ** 2
                     + h2 * (dp[1] ** 2 + dp[2] ** 2 + dp[4] ** 2 + dp[5] ** 2))
        else:
            compose_inverse2(p, dp, pn, A, B, Binv, W)
            norm2 = (dp[0] ** 2 + dp[6] ** 2
                     + h2 * (dp[1] ** 2 + dp[2] ** 2 + dp[7] ** 2 + dp[8] ** 2)
                     + h4 * (dp[3] ** 2 + dp[4] ** 2 + dp[5] ** 2
                             + dp[9] ** 2 + dp[10] ** 2 + dp[11] ** 2))
        det = (1.0 + pn[1]) * (1.0 + pn[m + 2]) - pn[2] * pn[m + 1]
        if not (np.isfinite(norm2) and det > 0.05 and abs(pn[0] - u_start) <= 2 * half + 1
                and abs(pn[m] - v_start) <= 2 * half + 1):
            return _DIVERGED, zncc, it + 1
        for a in range(npar):
            p[a] = pn[a]
        # 6. convergence on the scaled increment
        if norm2 < conv2:
            return _CONVERGED, zncc, it + 1
    return _MAX_ITERATIONS, zncc, max_iter


@njit(cache=True)
def _workspace(half, npar):
    npix = (2 * half + 1) * (2 * half + 1)
    return (
        # reference subset (off-grid centres); + 8 zeros: a padded run reads past the last row
        np.zeros(npix + 8), np.zeros(npix + 8), np.zeros(npix + 8),
        np.empty((npar, npar)), np.zeros((npar, npar)),
        np.empty(npar), np.empty(npar), np.empty(npar), np.empty(npar), np.empty(npar),
        np.empty(npar),
        np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 12)),
        np.empty((7, 5, 5)),
    )


@njit(cache=True, parallel=True, fastmath=True)
def icgn_batch(xy, p0, todo, ref_img, ref_gx, ref_gy, ref_coef, cur_coef, deg, half,
               max_iter, conv_px, tex_min, out_p, out_zncc, out_iter, out_status, chunk):
    """IC-GN at every point with ``todo[k]``; results written into the ``out_*`` arrays.

    Parameters
    ----------
    xy : (N, 2) subset centres, px ; p0 : (N, npar) start parameters ; todo : (N,) bool
    ref_img, ref_gx, ref_gy : (H, W) reference values and spline gradients at the pixels
    ref_coef, cur_coef : (H + 2 PAD, W + 2 PAD) padded spline coefficients
    deg : 3 or 5 ; half : half subset size ; chunk : points per parallel task
    """
    n = xy.shape[0]
    npar = p0.shape[1]
    nchunks = (n + chunk - 1) // chunk
    for ci in prange(nchunks):
        ws = _workspace(half, npar)
        p = np.empty(npar)
        for k in range(ci * chunk, min(n, (ci + 1) * chunk)):
            if not todo[k]:
                continue
            for a in range(npar):
                p[a] = p0[k, a]
            st, z, it = _solve_point(xy[k, 0], xy[k, 1], p, ref_img, ref_gx, ref_gy, ref_coef,
                                     cur_coef, deg, half, npar, max_iter, conv_px, tex_min, ws)
            for a in range(npar):
                out_p[k, a] = p[a]
            out_zncc[k] = z
            out_iter[k] = it
            out_status[k] = st


# ---------------------------------------------------------------------------------------------
# B-spline prefilter (Unser 1993 recursive filter, whole-sample mirror boundaries)
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=False)
def _poles(deg):
    if deg == 5:
        return np.array([-0.4305753470999737919, -0.04309628820326465382])
    return np.array([np.sqrt(3.0) - 2.0])


@njit(cache=True, parallel=True, fastmath=False)
def _prefilter_cols(a, poles, gain):
    """Recursive B-spline prefilter along axis 0, vectorised over blocks of columns."""
    n, cols = a.shape
    block = 32
    nblocks = (cols + block - 1) // block
    for bi in prange(nblocks):
        j0 = bi * block
        j1 = min(cols, j0 + block)
        acc = np.empty(j1 - j0)
        for i in range(n):
            for j in range(j0, j1):
                a[i, j] *= gain
        for z in poles:
            # mirror-boundary start value of the causal recursion (as scipy.ndimage computes it)
            zn1 = z ** (n - 1)
            for j in range(j0, j1):
                acc[j - j0] = a[0, j] + zn1 * a[n - 1, j]
            zi = z
            for i in range(1, n - 1):
                for j in range(j0, j1):
                    acc[j - j0] += zi * (a[i, j] + zn1 * a[n - 1 - i, j])
                zi *= z
                if abs(zi) < 1e-18:
                    break
            for j in range(j0, j1):
                a[0, j] = acc[j - j0] / (1.0 - zn1 * zn1)
            for i in range(1, n):
                for j in range(j0, j1):
                    a[i, j] += z * a[i - 1, j]
            for j in range(j0, j1):
                a[n - 1, j] = (z * a[n - 2, j] + a[n - 1, j]) * z / (z * z - 1.0)
            for i in range(n - 2, -1, -1):
                for j in range(j0, j1):
                    a[i, j] = z * (a[i + 1, j] - a[i, j])


@njit(cache=True, parallel=True, fastmath=False)
def _prefilter_rows(a, poles, gain):
    """Recursive B-spline prefilter along axis 1, 8 rows at a time (independent recursions in
    flight instead of one latency-bound chain; no transpose of the image needed)."""
    rows, n = a.shape
    block = 8
    nblocks = (rows + block - 1) // block
    for bi in prange(nblocks):
        r0 = bi * block
        r1 = min(rows, r0 + block)
        for r in range(r0, r1):
            for i in range(n):
                a[r, i] *= gain
        for z in poles:
            zn1 = z ** (n - 1)
            for r in range(r0, r1):
                acc = a[r, 0] + zn1 * a[r, n - 1]
                zi = z
                for i in range(1, n - 1):
                    acc += zi * (a[r, i] + zn1 * a[r, n - 1 - i])
                    zi *= z
                    if abs(zi) < 1e-18:
                        break
                a[r, 0] = acc / (1.0 - zn1 * zn1)
            for i in range(1, n):
                for r in range(r0, r1):
                    a[r, i] += z * a[r, i - 1]
            for r in range(r0, r1):
                a[r, n - 1] = (z * a[r, n - 2] + a[r, n - 1]) * z / (z * z - 1.0)
            for i in range(n - 2, -1, -1):
                for r in range(r0, r1):
                    a[r, i] = z * (a[r, i + 1] - a[r, i])


def _reflect_index(n, pad):
    """Source index of each of the n + 2 pad samples of a whole-sample symmetric extension."""
    idx = np.arange(-pad, n + pad)
    if n == 1:
        return np.zeros(n + 2 * pad, dtype=np.int64)
    period = 2 * (n - 1)
    idx = np.abs(np.mod(idx, period))
    return np.where(idx > n - 1, period - idx, idx).astype(np.int64)


@njit(cache=True, parallel=True)
def _fill_border(out, pad, ri, ci):
    """Fill the ``pad``-wide frame of ``out`` from its interior by mirror reflection."""
    rows, cols = out.shape
    for r in prange(rows):
        inner_row = pad <= r < rows - pad
        for q in range(cols):
            if inner_row and pad <= q < cols - pad:
                continue
            out[r, q] = out[ri[r] + pad, ci[q] + pad]


def padded_coefficients(image, deg):
    """B-spline coefficients (degree 3 or 5) padded by :data:`PAD` mirrored samples per side.

    The interior equals ``scipy.ndimage.spline_filter(image, deg, mode="mirror")`` to round-off
    (the tests check it); the recursive prefilter runs in place, in parallel, on the interior of
    the padded array, which costs one copy of the image.
    """
    img = np.asarray(image, dtype=np.float64)
    rows, cols = img.shape
    out = np.empty((rows + 2 * PAD, cols + 2 * PAD))
    inner = out[PAD : PAD + rows, PAD : PAD + cols]
    inner[...] = img
    poles = _poles(deg)
    gain = 1.0
    for z in poles:
        gain *= (1.0 - z) * (1.0 - 1.0 / z)
    if cols > 1:
        _prefilter_rows(inner, poles, gain)
    if rows > 1:
        _prefilter_cols(inner, poles, gain)
    _fill_border(out, PAD, _reflect_index(rows, PAD), _reflect_index(cols, PAD))
    return out
