"""Numba kernels of the subset DIC solver (private; plain arrays in, plain arrays out).

The ZNSSD inverse-compositional Gauss–Newton solver (Baker & Matthews 2004; Pan, Li & Tong 2013,
"Fast, robust and accurate DIC without redundant computations", Exp. Mech. 53) with first-order
(affine) and second-order shape functions, and the small dense linear algebra it needs. Its
neighbours: B-spline evaluation and the prefilter in :mod:`panodic.dic._kernels_spline`, warp
composition / inversion in :mod:`panodic.dic._kernels_warp`, sampling of the current image over
the warped subset in :mod:`panodic.dic._kernels_sample`, and the reliability-guided propagation
that calls :func:`_solve_point` point by point in :mod:`panodic.dic._kernels_propagate`. Numba's
cache checks only each function's own file: after editing any of them, delete
``__pycache__/_kernels*.nb?``.

Parameter layout: ``[u ux uy v vx vy]`` or ``[u ux uy uxx uxy uyy v vx vy vxx vxy vyy]``; the
warp maps the local subset offset (ξ, η) to
``ξ' = ξ + u + ux ξ + uy η + ½uxx ξ² + uxy ξη + ½uyy η²`` (and likewise η' with the v terms).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)

# PAD (mirrored coefficient samples per side) and BORDER (px kept from the image edge) live with
# the subset sampling kernels; re-exported here for the solver's callers
from panodic.dic._kernels_sample import BORDER, PAD, sample1, sample2
from panodic.dic._kernels_spline import spline_value_grad
from panodic.dic._kernels_warp import compose_inverse1, compose_inverse2

# status codes, equal to panodic.dic.status.Status (kept as literals for numba)
_CONVERGED = 0
_MAX_ITERATIONS = 1
_OUT_OF_BOUNDS = 2
_LOW_TEXTURE = 4
_DIVERGED = 5
_NOT_COMPUTED = 9

# shape-function basis φ_k = c_k ξ^i_k η^j_k, k = 0..5: 1, ξ, η, ½ξ², ξη, ½η²
_PHI_C = (1.0, 1.0, 1.0, 0.5, 1.0, 0.5)
_PHI_X = (0, 1, 0, 2, 1, 0)
_PHI_Y = (0, 0, 1, 0, 1, 2)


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
                 max_iter, conv_px, tex_min, ws, wts, weighted, trans_only):
    """IC-GN at one subset centre (x0, y0); ``p`` (npar,) holds the start and receives the result.

    Returns ``(status, zncc, iterations)``. ``ws`` is a per-thread workspace (see _workspace).
    ``weighted``: the pixel weights ``wts`` (row-major over the subset) multiply every term of
    the criterion, its Hessian and its normalisation (weighted ZNSSD); ``trans_only``: only u
    and v are solved (zero-order shape function; ``p`` has first-order layout with zero
    gradients).
    """
    fs, fxs, fys, H, L, sf, s1, sg, b, dp, pn, A, B, Binv, W, mom, fws, gxws, gyws = ws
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
    # weighted copies w f, w fx, w fy of the subset (row-major); unweighted: the rows themselves
    wdt = 2 * half + 1
    if weighted:
        i = base
        j = 0
        wsum = 0.0
        for _ in range(wdt):
            for k in range(wdt):
                wk = wts[j + k]
                fws[j + k] = wk * F[i + k]
                gxws[j + k] = wk * GX[i + k]
                gyws[j + k] = wk * GY[i + k]
                wsum += wk
            i += stride
            j += wdt
        FW, GXW, GYW, wbase, wstride = fws, gxws, gyws, 0, wdt
    else:
        FW, GXW, GYW, wbase, wstride = F, GX, GY, base, stride
        wsum = float(npix)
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
    iw = wbase
    for dyi in range(-half, half + 1):
        xx0 = xx1 = xx2 = xx3 = xx4 = 0.0
        xy0 = xy1 = xy2 = xy3 = xy4 = 0.0
        yy0 = yy1 = yy2 = yy3 = yy4 = 0.0
        pf0 = pf1 = pf2 = qf0 = qf1 = qf2 = 0.0
        px0 = px1 = px2 = qy0 = qy1 = qy2 = 0.0
        f_row = F[i:i + 2 * half + 1]
        gx_row = GX[i:i + 2 * half + 1]
        gy_row = GY[i:i + 2 * half + 1]
        fw_row = FW[iw:iw + 2 * half + 1]
        gxw_row = GXW[iw:iw + 2 * half + 1]
        gyw_row = GYW[iw:iw + 2 * half + 1]
        if m == 3:
            # first order needs the H moments to degree 2 and the others to degree 1
            for k in range(2 * half + 1):
                dx = float(k - half)
                gx = gx_row[k]
                gy = gy_row[k]
                f = f_row[k]
                gxw = gxw_row[k]
                gyw = gyw_row[k]
                fsum += fw_row[k]
                fsq += fw_row[k] * f
                a = gx * gxw
                bb = gx * gyw
                c = gy * gyw
                xx0 += a
                xx1 += a * dx
                xx2 += a * dx * dx
                xy0 += bb
                xy1 += bb * dx
                xy2 += bb * dx * dx
                yy0 += c
                yy1 += c * dx
                yy2 += c * dx * dx
                pf0 += gxw * f
                pf1 += gxw * f * dx
                qf0 += gyw * f
                qf1 += gyw * f * dx
                px0 += gxw
                px1 += gxw * dx
                qy0 += gyw
                qy1 += gyw * dx
        else:
            # (Σf, Σf² in their own loop: the moments below already use 30 accumulators)
            for k in range(2 * half + 1):
                fsum += fw_row[k]
                fsq += fw_row[k] * f_row[k]
            for k in range(2 * half + 1):
                dx = float(k - half)
                dx2 = dx * dx
                gx = gx_row[k]
                gy = gy_row[k]
                f = f_row[k]
                gxw = gxw_row[k]
                gyw = gyw_row[k]
                a = gx * gxw
                bb = gx * gyw
                c = gy * gyw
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
                pf0 += gxw * f
                pf1 += gxw * f * dx
                pf2 += gxw * f * dx2
                qf0 += gyw * f
                qf1 += gyw * f * dx
                qf2 += gyw * f * dx2
                px0 += gxw
                px1 += gxw * dx
                px2 += gxw * dx2
                qy0 += gyw
                qy1 += gyw * dx
                qy2 += gyw * dx2
        i += stride
        iw += wstride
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
    fmean = fsum / wsum
    ssf = fsq - wsum * fmean * fmean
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
    if trans_only:
        # zero order: only u and v; the gradient parameters are decoupled and stay at zero
        for a in range(npar):
            if a % m != 0:
                sf[a] = 0.0
                s1[a] = 0.0
                for c in range(npar):
                    H[a, c] = 0.0
                    H[c, a] = 0.0
                H[a, a] = 1.0
    sxx = mom[0, 0, 0]
    sxy = mom[1, 0, 0]
    syy = mom[2, 0, 0]
    lam = 0.5 * (sxx + syy - np.sqrt((sxx - syy) ** 2 + 4.0 * sxy * sxy))
    if not (ssf > 0.0) or lam / wsum < tex_min:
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
                                           FW, GXW, GYW, wbase, wstride, sg, wts, weighted)
        else:
            ok, gsum, gsq, cross = sample2(p, x0, y0, half, cur_coef, deg, xmax, ymax, fmean,
                                           FW, GXW, GYW, wbase, wstride, sg, wts, weighted)
        if not ok:
            return _OUT_OF_BOUNDS, zncc, it
        gmean = gsum / wsum
        ssg = gsq - wsum * gmean * gmean
        if not (ssg > 1e-12 * (gsq + 1e-300)):
            return _DIVERGED, np.nan, it + 1
        dg = np.sqrt(ssg)
        ratio = df / dg
        zncc = cross / (df * dg)
        # 4. Gauss–Newton increment: b = Σ SD (f̃ − Δf/Δg (g − ḡ)), dp = −H⁻¹ b
        for a in range(npar):
            b[a] = sf[a] - ratio * (sg[a] - gmean * s1[a])
            if trans_only and a % m != 0:
                b[a] = 0.0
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
        # weighted reference subset w f, w fx, w fy (weighted ZNSSD only)
        np.zeros(npix + 8), np.zeros(npix + 8), np.zeros(npix + 8),
    )


@njit(cache=True, parallel=True, fastmath=True)
def icgn_batch(xy, p0, todo, ref_img, ref_gx, ref_gy, ref_coef, cur_coef, deg, half,
               max_iter, conv_px, tex_min, out_p, out_zncc, out_iter, out_status, chunk, wts,
               weighted, trans_only):
    """IC-GN at every point with ``todo[k]``; results written into the ``out_*`` arrays.

    Parameters
    ----------
    xy : (N, 2) subset centres, px ; p0 : (N, npar) start parameters ; todo : (N,) bool
    ref_img, ref_gx, ref_gy : (H, W) reference values and spline gradients at the pixels
    ref_coef, cur_coef : (H + 2 PAD, W + 2 PAD) padded spline coefficients
    deg : 3 or 5 ; half : half subset size ; chunk : points per parallel task
    wts : ((2 half + 1)² + 8,) subset weights, row-major (read only when ``weighted``)
    weighted, trans_only : bool (see :func:`_solve_point`)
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
                                     cur_coef, deg, half, npar, max_iter, conv_px, tex_min, ws,
                                     wts, weighted, trans_only)
            for a in range(npar):
                out_p[k, a] = p[a]
            out_zncc[k] = z
            out_iter[k] = it
            out_status[k] = st
