"""Numba kernels of B-spline images (private): evaluation, node gradients and the prefilter.

* Uniform B-spline evaluation (cubic: 4×4 taps, quintic: 6×6 taps) of prefiltered coefficient
  arrays padded by :data:`PAD` mirrored samples on every side (see
  :func:`panodic.dic.interpolation.spline_coefficients`), at points and at the pixel nodes.
* The recursive prefilter of Unser (1993) with whole-sample mirror boundaries that turns an image
  into those coefficients.

The IC-GN solver (:mod:`panodic.dic._kernels`) evaluates the reference subset with
:func:`spline_value_grad`. Numba's cache checks only each function's own file: after editing
this one, delete ``__pycache__/_kernels*.nb?`` too.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)
from panodic.dic._kernels_sample import PAD
from panodic.dic._kernels_sample import _wc as _w3  # one definition of the B-spline weights
from panodic.dic._kernels_sample import _wq as _w5

_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)
_U5 = np.uint64(5)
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
