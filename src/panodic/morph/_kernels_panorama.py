"""Numba kernel of the panoramic unwrap (private; see :mod:`panodic.morph.panorama`).

For every chart pixel: the image positions of ``n_c[row] x n_r`` sub-samples spread evenly over
the pixel (the chart map: a cubic B-spline on the lattice of exact projections, periodic around
the turn), the image there
(a cubic B-spline of the image, coefficients padded by ``pad`` mirrored samples as
:func:`panodic.dic.interpolation.spline_coefficients` makes them), and their mean (a box filter
of the chart pixel's size). A pixel is invalid when one of its sub-samples has no map value or
falls outside the image. Numba's cache checks only this file: after editing it, delete
``__pycache__/_kernels_panorama*.nb?`` too.
"""

from __future__ import annotations

import math

from numba import njit, prange

from panodic.dic._kernels_sample import _wc  # one definition of the cubic B-spline weights


@njit(cache=True, fastmath=True)
def _spline16(coef, r, c, wr0, wr1, wr2, wr3, wc0, wc1, wc2, wc3):
    """Sum of the 4 x 4 taps ``coef[r + p, c + q] * wr[p] * wc[q]``."""
    out = 0.0
    wr = (wr0, wr1, wr2, wr3)
    for p in range(4):
        row = coef[r + p]
        out += wr[p] * (wc0 * row[c] + wc1 * row[c + 1] + wc2 * row[c + 2] + wc3 * row[c + 3])
    return out


@njit(cache=True, fastmath=True)
def _spline16_wrap(coef, r, c, nc, wr0, wr1, wr2, wr3, wc0, wc1, wc2, wc3):
    """:func:`_spline16` with the columns taken modulo ``nc`` (a periodic lattice)."""
    c0 = c % nc
    c1 = (c + 1) % nc
    c2 = (c + 2) % nc
    c3 = (c + 3) % nc
    out = 0.0
    wr = (wr0, wr1, wr2, wr3)
    for p in range(4):
        row = coef[r + p]
        out += wr[p] * (wc0 * row[c0] + wc1 * row[c1] + wc2 * row[c2] + wc3 * row[c3])
    return out


@njit(cache=True, parallel=True, fastmath=True)
def unwrap_chart(coef_x, coef_y, support_ok, c0, r0, col_step, row_step, img_coef, pad, width,
                 height, n_c, n_r, out, valid):
    """Fill ``out`` (rows, cols) with the box-filtered image and ``valid`` with its validity.

    ``coef_x``, ``coef_y`` (lr, lc): map coefficients on the lattice, periodic in its columns
    (node (i, j) at chart row ``r0 + i row_step``, column ``c0 + j col_step``, j modulo lc);
    ``support_ok`` (lr - 3, lc): the support rows i..i+3, columns j..j+3 (modulo lc) are seen;
    ``img_coef`` (height + 2 pad, width + 2 pad); ``n_c`` (rows,) sub-samples along the columns
    per row, ``n_r`` along the rows.
    """
    rows, cols = out.shape
    lr, lc = coef_x.shape
    for j in prange(rows):
        nc = n_c[j]
        inv = 1.0 / (nc * n_r)
        for c in range(cols):
            acc = 0.0
            ok = True
            for a in range(nc):
                tc = (c + (a + 0.5) / nc - 0.5 - c0) / col_step
                fc = int(math.floor(tc))
                cw = (fc - 1) % lc
                for b in range(n_r):
                    tr = (j + (b + 0.5) / n_r - 0.5 - r0) / row_step
                    fr = int(math.floor(tr))
                    if fr < 1 or fr + 2 >= lr or not support_ok[fr - 1, cw]:
                        ok = False
                        break
                    wr0, wr1, wr2, wr3 = _wc(tr - fr)
                    wc0, wc1, wc2, wc3 = _wc(tc - fc)
                    x = _spline16_wrap(coef_x, fr - 1, cw, lc, wr0, wr1, wr2, wr3,
                                       wc0, wc1, wc2, wc3)
                    y = _spline16_wrap(coef_y, fr - 1, cw, lc, wr0, wr1, wr2, wr3,
                                       wc0, wc1, wc2, wc3)
                    if not (x >= 0.0 and y >= 0.0 and x <= width - 1 and y <= height - 1):
                        ok = False
                        break
                    ix = int(math.floor(x))
                    iy = int(math.floor(y))
                    wy0, wy1, wy2, wy3 = _wc(y - iy)
                    wx0, wx1, wx2, wx3 = _wc(x - ix)
                    acc += _spline16(img_coef, iy - 1 + pad, ix - 1 + pad, wy0, wy1, wy2, wy3,
                                     wx0, wx1, wx2, wx3)
                if not ok:
                    break
            valid[j, c] = ok
            out[j, c] = acc * inv if ok else 0.0
