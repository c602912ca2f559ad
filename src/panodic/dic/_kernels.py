"""Numba kernels of the subset DIC engine (private; plain arrays in, plain arrays out).

* Uniform B-spline evaluation (cubic: 4×4 taps, quintic: 6×6 taps) of prefiltered coefficient
  arrays padded by :data:`PAD` mirrored samples on every side (see
  :func:`panodic.dic.interpolation.spline_coefficients`).
* The ZNSSD inverse-compositional Gauss–Newton solver (Baker & Matthews 2004; Pan, Li & Tong 2013,
  "Fast, robust and accurate DIC without redundant computations", Exp. Mech. 53) with first-order
  (affine) and second-order shape functions. The second-order warp is composed and inverted with the
  6×6 lifted matrix of Gao, Cheng, Fang & Jin (2015), "High-efficiency and high-accuracy digital
  image correlation for three-dimensional measurement", Opt. Lasers Eng. 65.

Parameter layout: ``[u ux uy v vx vy]`` or ``[u ux uy uxx uxy uyy v vx vy vxx vxy vyy]``; the
warp maps the local subset offset (ξ, η) to
``ξ' = ξ + u + ux ξ + uy η + ½uxx ξ² + uxy ξη + ½uyy η²`` (and likewise η' with the v terms).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: Mirrored coefficient samples padded on every side (enough for the quintic 6-tap support).
PAD = 3

# status codes, equal to panodic.dic.status.Status (kept as literals for numba)
_CONVERGED = 0
_MAX_ITERATIONS = 1
_OUT_OF_BOUNDS = 2
_LOW_TEXTURE = 4
_DIVERGED = 5
_NOT_COMPUTED = 9

_I6 = 1.0 / 6.0
_I120 = 1.0 / 120.0


# ---------------------------------------------------------------------------------------------
# B-spline weights (t = fractional position in [0, 1))
# ---------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=True)
def _w3(t):
    """Cubic B-spline weights of the taps at offsets -1, 0, 1, 2."""
    s = 1.0 - t
    t2 = t * t
    t3 = t2 * t
    return (
        s * s * s * _I6,
        (4.0 - 6.0 * t2 + 3.0 * t3) * _I6,
        (1.0 + 3.0 * t + 3.0 * t2 - 3.0 * t3) * _I6,
        t3 * _I6,
    )


@njit(cache=True, fastmath=True)
def _dw3(t):
    """d/dt of :func:`_w3`."""
    s = 1.0 - t
    t2 = t * t
    return -0.5 * s * s, -2.0 * t + 1.5 * t2, 0.5 + t - 1.5 * t2, 0.5 * t2


@njit(cache=True, fastmath=True)
def _w5(t):
    """Quintic B-spline weights of the taps at offsets -2 .. 3."""
    s = 1.0 - t
    s2 = s * s
    t2 = t * t
    return (
        s2 * s2 * s * _I120,
        (26.0 + t * (-50.0 + t * (20.0 + t * (20.0 + t * (-20.0 + 5.0 * t))))) * _I120,
        (66.0 + t2 * (-60.0 + t2 * (30.0 - 10.0 * t))) * _I120,
        (26.0 + t * (50.0 + t * (20.0 + t * (-20.0 + t * (-20.0 + 10.0 * t))))) * _I120,
        (1.0 + t * (5.0 + t * (10.0 + t * (10.0 + t * (5.0 - 5.0 * t))))) * _I120,
        t2 * t2 * t * _I120,
    )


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
def spline_value(c, x, y, deg):
    """Value of the B-spline with padded coefficients ``c`` at image position (x, y) px."""
    fx = np.floor(x)
    fy = np.floor(y)
    tx = x - fx
    ty = y - fy
    j = int(fx) + PAD
    r = int(fy) + PAD
    if deg == 5:
        a0, a1, a2, a3, a4, a5 = _w5(tx)
        b0, b1, b2, b3, b4, b5 = _w5(ty)
        return (
            b0 * _row6(c, r - 2, j, a0, a1, a2, a3, a4, a5)
            + b1 * _row6(c, r - 1, j, a0, a1, a2, a3, a4, a5)
            + b2 * _row6(c, r, j, a0, a1, a2, a3, a4, a5)
            + b3 * _row6(c, r + 1, j, a0, a1, a2, a3, a4, a5)
            + b4 * _row6(c, r + 2, j, a0, a1, a2, a3, a4, a5)
            + b5 * _row6(c, r + 3, j, a0, a1, a2, a3, a4, a5)
        )
    a0, a1, a2, a3 = _w3(tx)
    b0, b1, b2, b3 = _w3(ty)
    return (
        b0 * _row4(c, r - 1, j, a0, a1, a2, a3)
        + b1 * _row4(c, r, j, a0, a1, a2, a3)
        + b2 * _row4(c, r + 1, j, a0, a1, a2, a3)
        + b3 * _row4(c, r + 2, j, a0, a1, a2, a3)
    )


@njit(cache=True, fastmath=True)
def spline_value_grad(c, x, y, deg):
    """(value, d/dx, d/dy) of the B-spline with padded coefficients ``c`` at (x, y) px."""
    fx = np.floor(x)
    fy = np.floor(y)
    tx = x - fx
    ty = y - fy
    j = int(fx) + PAD
    r0 = int(fy) + PAD
    val = 0.0
    gx = 0.0
    gy = 0.0
    if deg == 5:
        a0, a1, a2, a3, a4, a5 = _w5(tx)
        d0, d1, d2, d3, d4, d5 = _dw5(tx)
        wy = _w5(ty)
        dy = _dw5(ty)
        for k in range(6):
            r = r0 - 2 + k
            rv = _row6(c, r, j, a0, a1, a2, a3, a4, a5)
            rd = _row6(c, r, j, d0, d1, d2, d3, d4, d5)
            val += wy[k] * rv
            gx += wy[k] * rd
            gy += dy[k] * rv
        return val, gx, gy
    a0, a1, a2, a3 = _w3(tx)
    d0, d1, d2, d3 = _dw3(tx)
    wy = _w3(ty)
    dy = _dw3(ty)
    for k in range(4):
        r = r0 - 1 + k
        rv = _row4(c, r, j, a0, a1, a2, a3)
        rd = _row4(c, r, j, d0, d1, d2, d3)
        val += wy[k] * rv
        gx += wy[k] * rd
        gy += dy[k] * rv
    return val, gx, gy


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


@njit(cache=True, parallel=True, fastmath=True)
def node_gradients(c, rows, cols, deg):
    """d/dx and d/dy of the spline at every integer pixel → two (rows, cols) arrays."""
    gx = np.empty((rows, cols))
    gy = np.empty((rows, cols))
    for r in prange(rows):
        for q in range(cols):
            _, a, b = spline_value_grad(c, float(q), float(r), deg)
            gx[r, q] = a
            gy[r, q] = b
    return gx, gy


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
    """Fill the reference subset (values, gradients); its mean, or NaN when it leaves the image.

    Centres on the pixel grid read the precomputed node values and spline gradients; others
    (the reverse check, morphed frames) evaluate the reference spline.
    """
    rows, cols = ref_img.shape
    if not (x0 - half >= 0.0 and x0 + half <= cols - 1.0
            and y0 - half >= 0.0 and y0 + half <= rows - 1.0):
        return np.nan
    xi = np.rint(x0)
    yi = np.rint(y0)
    on_grid = abs(x0 - xi) < 1e-9 and abs(y0 - yi) < 1e-9
    n = 0
    fsum = 0.0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            if on_grid:
                r = int(yi) + dy
                q = int(xi) + dx
                f = ref_img[r, q]
                gx = ref_gx[r, q]
                gy = ref_gy[r, q]
            else:
                f, gx, gy = spline_value_grad(ref_coef, x0 + dx, y0 + dy, deg)
            fs[n] = f
            fxs[n] = gx
            fys[n] = gy
            fsum += f
            n += 1
    return fsum / n


@njit(cache=True, fastmath=True)
def _solve_point(x0, y0, p, ref_img, ref_gx, ref_gy, ref_coef, cur_coef, deg, half, npar,
                 max_iter, conv_px, tex_min, ws):
    """IC-GN at one subset centre (x0, y0); ``p`` (npar,) holds the start and receives the result.

    Returns ``(status, zncc, iterations)``. ``ws`` is a per-thread workspace (see _workspace).
    """
    fs, fxs, fys, H, L, sf, s1, sg, b, dp, pn, A, B, Binv, W, sd, phi = ws
    m = npar // 2
    npix = (2 * half + 1) * (2 * half + 1)
    if not (np.isfinite(x0) and np.isfinite(y0)):
        return _OUT_OF_BOUNDS, np.nan, 0
    for k in range(npar):
        if not np.isfinite(p[k]):
            return _DIVERGED, np.nan, 0
    # 1. reference subset: zero-mean values, spline gradients
    fmean = _reference_subset(x0, y0, half, ref_img, ref_gx, ref_gy, ref_coef, deg, fs, fxs, fys)
    if not np.isfinite(fmean):
        return _OUT_OF_BOUNDS, np.nan, 0
    ssf = 0.0
    for i in range(npix):
        fs[i] -= fmean
        ssf += fs[i] * fs[i]
    # 2. steepest-descent images → Hessian H = Σ SDᵀSD and the constant sums Σ SD·f̃, Σ SD
    for a in range(npar):
        sf[a] = 0.0
        s1[a] = 0.0
        for c in range(npar):
            H[a, c] = 0.0
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    i = 0
    for dyi in range(-half, half + 1):
        dy = float(dyi)
        for dxi in range(-half, half + 1):
            dx = float(dxi)
            gx = fxs[i]
            gy = fys[i]
            sxx += gx * gx
            syy += gy * gy
            sxy += gx * gy
            phi[0] = 1.0
            phi[1] = dx
            phi[2] = dy
            if m == 6:
                phi[3] = 0.5 * dx * dx
                phi[4] = dx * dy
                phi[5] = 0.5 * dy * dy
            for a in range(m):
                sd[a] = gx * phi[a]
                sd[m + a] = gy * phi[a]
            for a in range(npar):
                sf[a] += sd[a] * fs[i]
                s1[a] += sd[a]
                for c in range(a, npar):
                    H[a, c] += sd[a] * sd[c]
            i += 1
    for a in range(npar):
        for c in range(a):
            H[a, c] = H[c, a]
    lam = 0.5 * (sxx + syy - np.sqrt((sxx - syy) ** 2 + 4.0 * sxy * sxy))
    if not (ssf > 0.0) or lam / npix < tex_min:
        return _LOW_TEXTURE, np.nan, 0
    if not _cholesky(H, L, npar):
        return _LOW_TEXTURE, np.nan, 0
    df = np.sqrt(ssf)
    rows = cur_coef.shape[0] - 2 * PAD
    cols = cur_coef.shape[1] - 2 * PAD
    xmax = cols - 1.0
    ymax = rows - 1.0
    u_start = p[0]
    v_start = p[m]
    h2 = float(half * half)
    h4 = h2 * h2
    zncc = np.nan
    conv2 = conv_px * conv_px
    for it in range(max_iter):
        # 3. warp the subset and sample the current image; accumulate Σg, Σg², Σf̃g, Σ SD·g
        for a in range(npar):
            sg[a] = 0.0
        gsum = 0.0
        gsq = 0.0
        cross = 0.0
        i = 0
        oob = False
        for dyi in range(-half, half + 1):
            dy = float(dyi)
            for dxi in range(-half, half + 1):
                dx = float(dxi)
                if m == 3:
                    xw = x0 + dx + p[0] + p[1] * dx + p[2] * dy
                    yw = y0 + dy + p[3] + p[4] * dx + p[5] * dy
                else:
                    xw = (x0 + dx + p[0] + p[1] * dx + p[2] * dy
                          + 0.5 * p[3] * dx * dx + p[4] * dx * dy + 0.5 * p[5] * dy * dy)
                    yw = (y0 + dy + p[6] + p[7] * dx + p[8] * dy
                          + 0.5 * p[9] * dx * dx + p[10] * dx * dy + 0.5 * p[11] * dy * dy)
                if not (xw >= 0.0 and xw <= xmax and yw >= 0.0 and yw <= ymax):
                    oob = True
                    break
                g = spline_value(cur_coef, xw, yw, deg) - fmean
                gsum += g
                gsq += g * g
                cross += fs[i] * g
                ex = fxs[i] * g
                ey = fys[i] * g
                if m == 3:
                    sg[0] += ex
                    sg[1] += ex * dx
                    sg[2] += ex * dy
                    sg[3] += ey
                    sg[4] += ey * dx
                    sg[5] += ey * dy
                else:
                    qx = 0.5 * dx * dx
                    qxy = dx * dy
                    qy = 0.5 * dy * dy
                    sg[0] += ex
                    sg[1] += ex * dx
                    sg[2] += ex * dy
                    sg[3] += ex * qx
                    sg[4] += ex * qxy
                    sg[5] += ex * qy
                    sg[6] += ey
                    sg[7] += ey * dx
                    sg[8] += ey * dy
                    sg[9] += ey * qx
                    sg[10] += ey * qxy
                    sg[11] += ey * qy
                i += 1
            if oob:
                break
        if oob:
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
        np.empty(npix), np.empty(npix), np.empty(npix),
        np.empty((npar, npar)), np.zeros((npar, npar)),
        np.empty(npar), np.empty(npar), np.empty(npar), np.empty(npar), np.empty(npar),
        np.empty(npar),
        np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 12)),
        np.empty(npar), np.empty(6),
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
