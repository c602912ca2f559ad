"""Numba kernels that sample the current image over a warped subset (private; used by IC-GN).

One IC-GN iteration spends nearly all its time here: every subset pixel needs the B-spline value
of the current image at its warped position (cubic: 4×4 taps, quintic: 6×6 taps), and then its
share of Σg, Σg², Σf̃g and Σ SD·g. Both happen in one loop per subset row, with no per-sample
arrays: along a row the warped positions are polynomials in the column index k (linear at first
order, quadratic at second), so as long as the integer tap origin of sample k is
``(jx0 + k, jy)`` the 36 (or 16) taps of consecutive samples are consecutive coefficients and the
loop vectorises over samples. Such a run is recognised from the range of ``x_k − k`` and ``y_k``
over the row (known in closed form); a row that crosses a tap boundary is cut into runs.

The coefficient layout (padded by :data:`PAD` mirrored samples per side) is the one of
:func:`panodic.dic._kernels.padded_coefficients`.

Note for editing: numba's on-disk cache checks only the file of each cached function, and the IC-GN
kernels in ``_kernels.py`` and ``_kernels_propagate.py`` compile these functions into themselves:
after changing this file, delete ``src/panodic/dic/__pycache__/_kernels*.nb?`` (or touch those
two files), else they keep running the old code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)

#: Mirrored coefficient samples padded on every side (enough for the quintic 6-tap support).
PAD = 3
#: Subsets (reference and warped) keep this distance (px) from the image edge: nearer, the
#: spline's mirrored boundary biases the interpolation (rendered speckle, 21 px subsets: RMS error
#: 0.006–0.008 px at 0.6 px from the edge, 6e-4 px at 2.6 px, 1.3e-4 px at >= 3.6 px, as inside).
BORDER = 3.0

_I6 = 1.0 / 6.0
_I120 = 1.0 / 120.0


@njit(cache=True, fastmath=True)
def _wq(t):
    """Quintic B-spline weights of the taps at offsets -2 .. 3 (t = fractional position in
    [0, 1)). The factorisation of Thévenaz, Blu & Unser (2000, "Interpolation revisited", IEEE TMI
    19) needs about half the operations of six Horner polynomials."""
    w2 = t * t
    w5 = w2 * w2 * t * _I120
    w2 -= t
    w4 = w2 * w2
    w = t - 0.5
    q = w2 * (w2 - 3.0)
    t0 = (1.0 / 24.0) * (w2 * (w2 - 5.0) + 9.2)
    t1 = (-1.0 / 12.0) * w * (q + 4.0)
    t2 = (1.0 / 16.0) * (1.8 - q)
    t3 = (1.0 / 24.0) * w * (w4 - w2 - 5.0)
    return (1.0 / 24.0) * (0.2 + w2 + w4) - w5, t2 + t3, t0 + t1, t0 - t1, t2 - t3, w5


@njit(cache=True, fastmath=True)
def _wc(t):
    """Cubic B-spline weights of the taps at offsets -1 .. 2 (t in [0, 1))."""
    u = 1.0 - t
    t2 = t * t
    t3 = t2 * t
    return (u * u * u * _I6, (4.0 - 6.0 * t2 + 3.0 * t3) * _I6,
            (1.0 + 3.0 * t + 3.0 * t2 - 3.0 * t3) * _I6, t3 * _I6)


@njit(cache=True, fastmath=True)
def _tap6(r, k, a0, a1, a2, a3, a4, a5):
    return (a0 * r[k] + a1 * r[k + 1] + a2 * r[k + 2] + a3 * r[k + 3] + a4 * r[k + 4]
            + a5 * r[k + 5])


@njit(cache=True, fastmath=True)
def _tap4(r, k, a0, a1, a2, a3):
    return a0 * r[k] + a1 * r[k + 1] + a2 * r[k + 2] + a3 * r[k + 3]


#: Extra samples a whole-row run may compute (and discard): rows of 8k + 6 or 8k + 7 samples are
#: run as 8k + 8 so that the vectorised loop (4 doubles × 2) has no scalar remainder (31 px:
#: 12 % faster). The extra taps stay inside the padded coefficient row (x_{n-1} <= W - 4) and
#: the extra reference reads inside the image row or the workspace (see _kernels._workspace).
MAX_PAD = 2


@njit(cache=True)
def _padded_length(n):
    r = n % 8
    return n + 8 - r if 8 - r <= MAX_PAD else n


@njit(cache=True, fastmath=True)
def _run5_1(cf, ncol, xr, ax, yr, ay, k0, k1, mp, jxo, jy, h, fmean, fs, fxs, fys, i, wts,
            weighted):
    """First order, quintic: row sums over samples k0..k1-1 at (xr + ax k, yr + ay k).

    The loop runs over ``mp >= k1 - k0`` samples; those beyond k1 count as g = 0. With
    ``weighted``, ``fs, fxs, fys`` hold w f, w fx, w fy and Σg, Σg² are weighted by ``wts``.

    Returns (Σg, Σg², Σfg, Σfx g, Σfx g ξ, Σfy g, Σfy g ξ) with g = value − fmean.
    """
    b = (jy + PAD - 2) * ncol + jxo + k0 + PAD - 2
    m = k1 - k0
    r0 = cf[b:b + mp + 5]
    r1 = cf[b + ncol:b + ncol + mp + 5]
    r2 = cf[b + 2 * ncol:b + 2 * ncol + mp + 5]
    r3 = cf[b + 3 * ncol:b + 3 * ncol + mp + 5]
    r4 = cf[b + 4 * ncol:b + 4 * ncol + mp + 5]
    r5 = cf[b + 5 * ncol:b + 5 * ncol + mp + 5]
    f = fs[i + k0:i + k0 + mp]
    fx = fxs[i + k0:i + k0 + mp]
    fy = fys[i + k0:i + k0 + mp]
    wr = wts[(i if weighted else 0) + k0:(i if weighted else 0) + k0 + mp]
    gsum = gsq = cross = ex0 = ex1 = ey0 = ey1 = 0.0
    # indices from 0 (provably non-negative) keep the loads contiguous vector loads
    for j in range(mp):
        k = k0 + j
        a0, a1, a2, a3, a4, a5 = _wq(xr + ax * k - (jxo + k))
        b0, b1, b2, b3, b4, b5 = _wq(yr + ay * k - jy)
        g = (b0 * _tap6(r0, j, a0, a1, a2, a3, a4, a5) + b1 * _tap6(r1, j, a0, a1, a2, a3, a4, a5)
             + b2 * _tap6(r2, j, a0, a1, a2, a3, a4, a5) + b3 * _tap6(r3, j, a0, a1, a2, a3, a4, a5)
             + b4 * _tap6(r4, j, a0, a1, a2, a3, a4, a5)
             + b5 * _tap6(r5, j, a0, a1, a2, a3, a4, a5)) - fmean
        g = g if j < m else 0.0
        dx = k - h
        wg = wr[j] * g if weighted else g
        gsum += wg
        gsq += wg * g
        cross += f[j] * g
        ex = fx[j] * g
        ey = fy[j] * g
        ex0 += ex
        ex1 += ex * dx
        ey0 += ey
        ey1 += ey * dx
    return gsum, gsq, cross, ex0, ex1, ey0, ey1


@njit(cache=True, fastmath=True)
def _run3_1(cf, ncol, xr, ax, yr, ay, k0, k1, mp, jxo, jy, h, fmean, fs, fxs, fys, i, wts,
            weighted):
    """Cubic version of :func:`_run5_1`."""
    b = (jy + PAD - 1) * ncol + jxo + k0 + PAD - 1
    m = k1 - k0
    r0 = cf[b:b + mp + 3]
    r1 = cf[b + ncol:b + ncol + mp + 3]
    r2 = cf[b + 2 * ncol:b + 2 * ncol + mp + 3]
    r3 = cf[b + 3 * ncol:b + 3 * ncol + mp + 3]
    f = fs[i + k0:i + k0 + mp]
    fx = fxs[i + k0:i + k0 + mp]
    fy = fys[i + k0:i + k0 + mp]
    wr = wts[(i if weighted else 0) + k0:(i if weighted else 0) + k0 + mp]
    gsum = gsq = cross = ex0 = ex1 = ey0 = ey1 = 0.0
    for j in range(mp):
        k = k0 + j
        a0, a1, a2, a3 = _wc(xr + ax * k - (jxo + k))
        b0, b1, b2, b3 = _wc(yr + ay * k - jy)
        g = (b0 * _tap4(r0, j, a0, a1, a2, a3) + b1 * _tap4(r1, j, a0, a1, a2, a3)
             + b2 * _tap4(r2, j, a0, a1, a2, a3) + b3 * _tap4(r3, j, a0, a1, a2, a3)) - fmean
        g = g if j < m else 0.0
        dx = k - h
        wg = wr[j] * g if weighted else g
        gsum += wg
        gsq += wg * g
        cross += f[j] * g
        ex = fx[j] * g
        ey = fy[j] * g
        ex0 += ex
        ex1 += ex * dx
        ey0 += ey
        ey1 += ey * dx
    return gsum, gsq, cross, ex0, ex1, ey0, ey1


@njit(cache=True, fastmath=True)
def sample1(p, x0, y0, half, c, deg, xmax, ymax, fmean, fs, fxs, fys, base, stride, sg, wts,
            weighted):
    """First-order warp: sample the current subset, return (inside, Σg, Σg², Σf̃g); fill Σ SD·g.

    An affine image of the square subset is the parallelogram of its corners, so checking the
    corners bounds every sample. Row r of the reference subset (raw values ``fs``, gradients
    ``fxs``, ``fys``) starts at index ``base + r stride``; ``fmean`` is its mean; ``sg`` (6,)
    receives Σ SD·g. Weighted ZNSSD (``weighted``): the rows hold w f, w fx, w fy, ``wts`` the
    weights w laid out like them, and every sum is weighted.
    """
    h = float(half)
    for sx in (-h, h):
        for sy in (-h, h):
            xw = x0 + sx + p[0] + p[1] * sx + p[2] * sy
            yw = y0 + sy + p[3] + p[4] * sx + p[5] * sy
            if not (xw >= BORDER and xw <= xmax and yw >= BORDER and yw <= ymax):
                return False, 0.0, 0.0, 0.0
    cf = c.reshape(c.size)
    ncol = c.shape[1]
    n = 2 * half + 1
    n_pad = _padded_length(n)
    ax = 1.0 + p[1]
    ay = p[4]
    last = float(n - 1)
    gsum = gsq = cross = 0.0
    s0 = s1 = s2 = s3 = s4 = s5 = 0.0
    i = base
    for dyi in range(-half, half + 1):
        dy = float(dyi)
        xr = x0 + p[0] + p[2] * dy - ax * h
        yr = y0 + dy + p[3] + p[5] * dy - ay * h
        # x_k − k and y_k are linear in k: their range over the row is that of the end samples
        jx_a = np.floor(xr)
        jx_b = np.floor(xr + ax * last - last)
        jy_a = np.floor(yr)
        jy_b = np.floor(yr + ay * last)
        ks = 0
        while ks < n:
            if jx_a == jx_b and jy_a == jy_b:
                ke = n
                mp = n_pad
                jxo = int(jx_a)
                jy = int(jy_a)
            else:
                # the row crosses a tap boundary: the longest run from ks with one tap origin
                jxo = int(xr + ax * ks) - ks
                jy = int(yr + ay * ks)
                ke = ks + 1
                while ke < n and int(xr + ax * ke) - ke == jxo and int(yr + ay * ke) == jy:
                    ke += 1
                mp = ke - ks
            if deg == 5:
                a, b, cr, e0, e1, f0, f1 = _run5_1(cf, ncol, xr, ax, yr, ay, ks, ke, mp, jxo, jy,
                                                   h, fmean, fs, fxs, fys, i, wts, weighted)
            else:
                a, b, cr, e0, e1, f0, f1 = _run3_1(cf, ncol, xr, ax, yr, ay, ks, ke, mp, jxo, jy,
                                                   h, fmean, fs, fxs, fys, i, wts, weighted)
            gsum += a
            gsq += b
            cross += cr
            s0 += e0
            s1 += e1
            s2 += e0 * dy
            s3 += f0
            s4 += f1
            s5 += f0 * dy
            ks = ke
        i += stride
    sg[0] = s0
    sg[1] = s1
    sg[2] = s2
    sg[3] = s3
    sg[4] = s4
    sg[5] = s5
    # Σ f̃ g = Σ f g − f̄ Σ g (the reference rows hold raw values)
    return True, gsum, gsq, cross - fmean * gsum


@njit(cache=True, fastmath=True)
def _pos2(xr, bx, cx, k, h):
    """Second-order row position ``xr + bx ξ + cx ½ξ²`` at sample k (ξ = k − h)."""
    dx = k - h
    return xr + bx * dx + cx * (0.5 * dx * dx)


@njit(cache=True, fastmath=True)
def _run_2(cf, ncol, deg, xr, bx, cx, yr, by, cy, k0, k1, mp, jxo, jy, h, fmean, fs, fxs,
           fys, i, wts, weighted):
    """Second order: row sums over samples k0..k1-1 at (_pos2(x...), _pos2(y...)).

    Returns (Σg, Σg², Σfg, Σfx g, Σfx g ξ, Σfx g ½ξ², Σfy g, Σfy g ξ, Σfy g ½ξ²).
    """
    gsum = gsq = cross = ex0 = ex1 = ex2 = ey0 = ey1 = ey2 = 0.0
    m = k1 - k0
    f = fs[i + k0:i + k0 + mp]
    fx = fxs[i + k0:i + k0 + mp]
    fy = fys[i + k0:i + k0 + mp]
    wr = wts[(i if weighted else 0) + k0:(i if weighted else 0) + k0 + mp]
    if deg == 5:
        b = (jy + PAD - 2) * ncol + jxo + k0 + PAD - 2
        r0 = cf[b:b + mp + 5]
        r1 = cf[b + ncol:b + ncol + mp + 5]
        r2 = cf[b + 2 * ncol:b + 2 * ncol + mp + 5]
        r3 = cf[b + 3 * ncol:b + 3 * ncol + mp + 5]
        r4 = cf[b + 4 * ncol:b + 4 * ncol + mp + 5]
        r5 = cf[b + 5 * ncol:b + 5 * ncol + mp + 5]
        for j in range(mp):
            k = k0 + j
            dx = k - h
            qx = 0.5 * dx * dx
            a0, a1, a2, a3, a4, a5 = _wq(xr + bx * dx + cx * qx - (jxo + k))
            b0, b1, b2, b3, b4, b5 = _wq(yr + by * dx + cy * qx - jy)
            g = (b0 * _tap6(r0, j, a0, a1, a2, a3, a4, a5)
                 + b1 * _tap6(r1, j, a0, a1, a2, a3, a4, a5)
                 + b2 * _tap6(r2, j, a0, a1, a2, a3, a4, a5)
                 + b3 * _tap6(r3, j, a0, a1, a2, a3, a4, a5)
                 + b4 * _tap6(r4, j, a0, a1, a2, a3, a4, a5)
                 + b5 * _tap6(r5, j, a0, a1, a2, a3, a4, a5)) - fmean
            g = g if j < m else 0.0
            wg = wr[j] * g if weighted else g
            gsum += wg
            gsq += wg * g
            cross += f[j] * g
            ex = fx[j] * g
            ey = fy[j] * g
            ex0 += ex
            ex1 += ex * dx
            ex2 += ex * qx
            ey0 += ey
            ey1 += ey * dx
            ey2 += ey * qx
    else:
        b = (jy + PAD - 1) * ncol + jxo + k0 + PAD - 1
        r0 = cf[b:b + mp + 3]
        r1 = cf[b + ncol:b + ncol + mp + 3]
        r2 = cf[b + 2 * ncol:b + 2 * ncol + mp + 3]
        r3 = cf[b + 3 * ncol:b + 3 * ncol + mp + 3]
        for j in range(mp):
            k = k0 + j
            dx = k - h
            qx = 0.5 * dx * dx
            a0, a1, a2, a3 = _wc(xr + bx * dx + cx * qx - (jxo + k))
            b0, b1, b2, b3 = _wc(yr + by * dx + cy * qx - jy)
            g = (b0 * _tap4(r0, j, a0, a1, a2, a3) + b1 * _tap4(r1, j, a0, a1, a2, a3)
                 + b2 * _tap4(r2, j, a0, a1, a2, a3) + b3 * _tap4(r3, j, a0, a1, a2, a3)) - fmean
            g = g if j < m else 0.0
            wg = wr[j] * g if weighted else g
            gsum += wg
            gsq += wg * g
            cross += f[j] * g
            ex = fx[j] * g
            ey = fy[j] * g
            ex0 += ex
            ex1 += ex * dx
            ex2 += ex * qx
            ey0 += ey
            ey1 += ey * dx
            ey2 += ey * qx
    return gsum, gsq, cross, ex0, ex1, ex2, ey0, ey1, ey2


@njit(cache=True, fastmath=True)
def _range2(r, b, c, n, h, slope):
    """(min, max) over samples k = 0..n-1 of ``_pos2(r, b, c, k, h) − slope k`` (a quadratic in
    k: the extremes are at the ends or at the two samples around the vertex)."""
    lo = min(_pos2(r, b, c, 0, h), _pos2(r, b, c, n - 1, h) - slope * (n - 1))
    hi = max(_pos2(r, b, c, 0, h), _pos2(r, b, c, n - 1, h) - slope * (n - 1))
    if c != 0.0:
        kv = h - (b - slope) / c  # vertex of the quadratic in k
        if kv > 0.0 and kv < n - 1.0:
            ka = int(kv)
            for k in (ka, ka + 1):
                v = _pos2(r, b, c, k, h) - slope * k
                lo = min(lo, v)
                hi = max(hi, v)
    return lo, hi


@njit(cache=True, fastmath=True)
def sample2(p, x0, y0, half, c, deg, xmax, ymax, fmean, fs, fxs, fys, base, stride, sg, wts,
            weighted):
    """Second-order version of :func:`sample1`; every row's range is bounds-checked.

    Σ SD·g is accumulated per row in the ξ-moments (1, ξ, ½ξ²) and folded with η per row.
    """
    cf = c.reshape(c.size)
    ncol = c.shape[1]
    n = 2 * half + 1
    n_pad = _padded_length(n)
    h = float(half)
    gsum = gsq = cross = 0.0
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = s9 = s10 = s11 = 0.0
    i = base
    for dyi in range(-half, half + 1):
        dy = float(dyi)
        qy = 0.5 * dy * dy
        xr = x0 + p[0] + p[2] * dy + p[5] * qy
        yr = y0 + dy + p[6] + p[8] * dy + p[11] * qy
        bx = 1.0 + p[1] + p[4] * dy
        by = p[7] + p[10] * dy
        cx = p[3]
        cy = p[9]
        xlo, xhi = _range2(xr, bx, cx, n, h, 0.0)
        ylo, yhi = _range2(yr, by, cy, n, h, 0.0)
        if not (xlo >= BORDER and xhi <= xmax and ylo >= BORDER and yhi <= ymax):
            return False, 0.0, 0.0, 0.0
        klo, khi = _range2(xr, bx, cx, n, h, 1.0)
        ks = 0
        while ks < n:
            if np.floor(klo) == np.floor(khi) and np.floor(ylo) == np.floor(yhi):
                ke = n
                mp = n_pad
                jxo = int(np.floor(klo))
                jy = int(np.floor(ylo))
            else:
                jxo = int(_pos2(xr, bx, cx, ks, h)) - ks
                jy = int(_pos2(yr, by, cy, ks, h))
                ke = ks + 1
                while (ke < n and int(_pos2(xr, bx, cx, ke, h)) - ke == jxo
                       and int(_pos2(yr, by, cy, ke, h)) == jy):
                    ke += 1
                mp = ke - ks
            a, b, cr, e0, e1, e2, f0, f1, f2 = _run_2(cf, ncol, deg, xr, bx, cx, yr, by, cy, ks,
                                                      ke, mp, jxo, jy, h, fmean, fs, fxs, fys, i,
                                                      wts, weighted)
            gsum += a
            gsq += b
            cross += cr
            # basis (1, ξ, η, ½ξ², ξη, ½η²)
            s0 += e0
            s1 += e1
            s2 += e0 * dy
            s3 += e2
            s4 += e1 * dy
            s5 += e0 * qy
            s6 += f0
            s7 += f1
            s8 += f0 * dy
            s9 += f2
            s10 += f1 * dy
            s11 += f0 * qy
            ks = ke
        i += stride
    sg[0] = s0
    sg[1] = s1
    sg[2] = s2
    sg[3] = s3
    sg[4] = s4
    sg[5] = s5
    sg[6] = s6
    sg[7] = s7
    sg[8] = s8
    sg[9] = s9
    sg[10] = s10
    sg[11] = s11
    # Σ f̃ g = Σ f g − f̄ Σ g (the reference rows hold raw values)
    return True, gsum, gsq, cross - fmean * gsum
