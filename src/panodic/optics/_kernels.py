"""numba kernels of the optics (private; the public functions validate and wrap them)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)


@njit(cache=True, parallel=True)
def invariant_newton(heights, indices, rho, s_start, max_iter, rel_tol):  # pragma: no cover
    """Bracketed Newton for ``G(s) = sum_i h_i s / sqrt(n_i^2 - s^2) - rho = 0`` per row.

    heights (N, k), indices (k,), rho (N,), s_start (N,) inside ``[0, min n_i)``.
    Returns ``s (N,)`` and ``converged (N,) bool``. The bracket ``[lo, hi]`` always holds the
    root (G(lo) <= 0 <= G(hi)); a Newton step leaving it is replaced by bisection.
    """
    n_pts, k = heights.shape
    s_out = np.empty(n_pts)
    conv = np.zeros(n_pts, dtype=np.bool_)
    for p in prange(n_pts):
        r = rho[p]
        hi = np.inf
        for i in range(k):
            if heights[p, i] > 0 and indices[i] < hi:
                hi = indices[i]
        if r <= 0.0 or not np.isfinite(hi):
            s_out[p] = 0.0
            conv[p] = np.isfinite(hi) and r == 0.0
            continue
        s_max = hi
        lo = 0.0
        s = s_start[p]
        for _ in range(max_iter):
            g = -r
            dg = 0.0
            for i in range(k):
                h = heights[p, i]
                if h > 0:
                    n2 = indices[i] * indices[i]
                    den = n2 - s * s
                    root = np.sqrt(den)
                    g += h * s / root
                    dg += h * n2 / (root * den)
            if g == 0.0:
                conv[p] = True
                break
            if g < 0.0:
                lo = s
            else:
                hi = s
            new = s - g / dg
            if not (new > lo and new < hi):
                new = 0.5 * (lo + hi)
            if abs(new - s) <= rel_tol * s_max:
                s = new
                conv[p] = True
                break
            s = new
        s_out[p] = s
    return s_out, conv


@njit(cache=True, inline="always")
def _cone_residual(h, psi, px, py, pz, cx, cy, cz, tb, cb, sb, water, q0, wn, eta):
    """Residual of the cone-mirror path for mirror point (h, psi); see cone_mirror._residual.

    Returns (r0, r1, r2, qx, qy, qz, ok) in the cone frame.
    """
    cp = np.cos(psi)
    sp = np.sin(psi)
    mx = h * tb * cp
    my = h * tb * sp
    mz = h
    nx = -cb * cp
    ny = -cb * sp
    nz = sb
    ux = px - mx
    uy = py - my
    uz = pz - mz
    inv = 1.0 / np.sqrt(ux * ux + uy * uy + uz * uz)
    ux *= inv
    uy *= inv
    uz *= inv
    un = 2.0 * (ux * nx + uy * ny + uz * nz)
    bx = un * nx - ux
    by = un * ny - uy
    bz = un * nz - uz
    ok = True
    if water:
        bw = bx * wn[0] + by * wn[1] + bz * wn[2]
        tau = ((q0[0] - mx) * wn[0] + (q0[1] - my) * wn[1] + (q0[2] - mz) * wn[2]) / bw
        qx = mx + tau * bx
        qy = my + tau * by
        qz = mz + tau * bz
        sgn = 1.0 if bw > 0 else -1.0
        cos_i = abs(bw)
        k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
        if k < 0.0 or tau <= 0.0:
            ok = False
            k = 0.0
        coef = (np.sqrt(k) - eta * cos_i) * sgn
        ax = eta * bx + coef * wn[0]
        ay = eta * by + coef * wn[1]
        az = eta * bz + coef * wn[2]
    else:
        qx, qy, qz = mx, my, mz
        ax, ay, az = bx, by, bz
    vx = cx - qx
    vy = cy - qy
    vz = cz - qz
    inv = 1.0 / np.sqrt(vx * vx + vy * vy + vz * vz)
    return vx * inv - ax, vy * inv - ay, vz * inv - az, qx, qy, qz, ok


@njit(cache=True, parallel=True)
def cone_mirror_lm(
    p, c, h0, psi0, psi_ref, tb, cb, sb, water, q0, wn, eta, h_floor, max_iter, res_tol
):  # pragma: no cover
    """Levenberg–Marquardt for the mirror point (h, psi) of every point, cone frame.

    p (N, 3) sample points, c (3,) camera centre, h0 / psi0 (N,) start, psi_ref (N,) azimuth of
    the point (steps may not move psi more than pi/2 away from it: the near-side image).
    Returns h, psi (N,), q (N, 3) and the residual norm (N,) (inf where it failed).
    """
    n = p.shape[0]
    h_out = np.empty(n)
    psi_out = np.empty(n)
    q_out = np.empty((n, 3))
    res_out = np.empty(n)
    for i in prange(n):
        px, py, pz = p[i, 0], p[i, 1], p[i, 2]
        h = h0[i]
        psi = psi0[i]
        r0, r1, r2, qx, qy, qz, ok = _cone_residual(
            h, psi, px, py, pz, c[0], c[1], c[2], tb, cb, sb, water, q0, wn, eta
        )
        cost = r0 * r0 + r1 * r1 + r2 * r2 if ok else np.inf
        if not np.isfinite(cost):
            cost = np.inf
        lam = 1e-6
        for _ in range(max_iter):
            if cost <= res_tol * res_tol or not np.isfinite(cost):
                break
            dh = 1e-7 * max(abs(h), 1.0)
            dp = 1e-7
            a0, a1, a2, _x, _y, _z, _o = _cone_residual(
                h + dh, psi, px, py, pz, c[0], c[1], c[2], tb, cb, sb, water, q0, wn, eta
            )
            b0, b1, b2, _x, _y, _z, _o = _cone_residual(
                h, psi + dp, px, py, pz, c[0], c[1], c[2], tb, cb, sb, water, q0, wn, eta
            )
            jh0, jh1, jh2 = (a0 - r0) / dh, (a1 - r1) / dh, (a2 - r2) / dh
            jp0, jp1, jp2 = (b0 - r0) / dp, (b1 - r1) / dp, (b2 - r2) / dp
            a11 = jh0 * jh0 + jh1 * jh1 + jh2 * jh2
            a12 = jh0 * jp0 + jh1 * jp1 + jh2 * jp2
            a22 = jp0 * jp0 + jp1 * jp1 + jp2 * jp2
            g1 = jh0 * r0 + jh1 * r1 + jh2 * r2
            g2 = jp0 * r0 + jp1 * r1 + jp2 * r2
            accepted = False
            while lam < 1e10:
                a11d = a11 * (1.0 + lam)
                a22d = a22 * (1.0 + lam)
                det = a11d * a22d - a12 * a12
                if det == 0.0 or not np.isfinite(det):
                    lam *= 10.0
                    continue
                sh = -(a22d * g1 - a12 * g2) / det
                sp = -(-a12 * g1 + a11d * g2) / det
                # trust region: at most 0.25 rad in psi and 30 % in h per step
                limit = max(abs(sp) / 0.25, abs(sh) / (0.3 * max(h, 1.0)), 1.0)
                h_new = max(h + sh / limit, h_floor)
                psi_new = psi + sp / limit
                off = (psi_new - psi_ref[i] + np.pi) % (2.0 * np.pi) - np.pi
                if abs(off) < 0.5 * np.pi:
                    n0, n1, n2, nqx, nqy, nqz, nok = _cone_residual(
                        h_new, psi_new, px, py, pz, c[0], c[1], c[2], tb, cb, sb, water, q0, wn, eta
                    )
                    new_cost = n0 * n0 + n1 * n1 + n2 * n2
                    if nok and np.isfinite(new_cost) and new_cost < cost:
                        h, psi, cost = h_new, psi_new, new_cost
                        r0, r1, r2, qx, qy, qz = n0, n1, n2, nqx, nqy, nqz
                        lam = max(lam * 0.2, 1e-12)
                        accepted = True
                        break
                lam *= 10.0
            if not accepted:
                break
        h_out[i] = h
        psi_out[i] = psi
        q_out[i, 0] = qx
        q_out[i, 1] = qy
        q_out[i, 2] = qz
        res_out[i] = np.sqrt(cost)
    return h_out, psi_out, q_out, res_out
