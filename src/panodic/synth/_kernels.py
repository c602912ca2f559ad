"""numba kernels of the digital twin: procedural speckle, tube/prism/cone ray intersection.

Everything here works on plain float64 arrays; the public wrappers in ``texture.py`` and
``samples.py`` validate inputs and build result objects. All kernels are ``cache=True`` and the
per-ray / per-point loops are ``prange`` loops.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)

_M32 = 0xFFFFFFFF


# --------------------------------------------------------------------------------------------
# Counter-based hashing: the speckle dots are a function of (cell i, cell j, seed), so the texture
# is infinite, deterministic and needs no storage (a procedural spatial hash grid of dots).
# --------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _mix32(x):
    # "lowbias32" integer finaliser (Wellons); int64 products wrap, the mask keeps the low 32 bits
    x = x & _M32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & _M32
    x ^= x >> 15
    x = (x * 0x846CA68B) & _M32
    x ^= x >> 16
    return x


@njit(cache=True, inline="always")
def _cell_hash(i, j, seed):
    """32-bit hash of the integer cell (i, j) and the seed."""
    h = _mix32(seed * 0x9E3779B1 + 0x27D4EB2F)
    h = _mix32(h ^ (i & _M32))
    return _mix32(h ^ ((j * 0x632BE5AB) & _M32))


@njit(cache=True, inline="always")
def _stream(h, k):
    """Uniform number in [0, 1) of stream k of a cell hash."""
    return _mix32(h + k * 0x85EBCA6B) / 4294967296.0


@njit(cache=True, inline="always")
def _wrap(i, period):
    if period <= 0:
        return i
    r = i % period
    return r + period if r < 0 else r


@njit(cache=True, inline="always")
def _speckle_sum(u, v, cell, sigma, cutoff, seed, period, fill, size_jitter):
    """Sum of the Gaussian dots near (u, v): one dot per cell (with probability ``fill``)."""
    i0 = int(math.floor((u - cutoff) / cell))
    i1 = int(math.floor((u + cutoff) / cell))
    j0 = int(math.floor((v - cutoff) / cell))
    j1 = int(math.floor((v + cutoff) / cell))
    cut2 = cutoff * cutoff
    total = 0.0
    for i in range(i0, i1 + 1):
        iw = _wrap(i, period)
        for j in range(j0, j1 + 1):
            h = _cell_hash(iw, j, seed)
            if fill < 1.0 and _stream(h, 3) >= fill:
                continue
            cu = (i + _stream(h, 0)) * cell
            cv = (j + _stream(h, 1)) * cell
            du = u - cu
            dv = v - cv
            d2 = du * du + dv * dv
            if d2 >= cut2:
                continue
            s = sigma * (1.0 + size_jitter * (2.0 * _stream(h, 2) - 1.0))
            total += math.exp(-0.5 * d2 / (s * s))
    return total


@njit(parallel=True, cache=True)
def speckle_sum(uv, cell, sigma, cutoff, seed, period, fill, size_jitter, out):
    """``out[n]`` = sum of Gaussian dots at ``uv[n]``; NaN in, NaN out."""
    for n in prange(uv.shape[0]):
        u = uv[n, 0]
        v = uv[n, 1]
        if not (math.isfinite(u) and math.isfinite(v)):
            out[n] = np.nan
            continue
        out[n] = _speckle_sum(u, v, cell, sigma, cutoff, seed, period, fill, size_jitter)


@njit(cache=True)
def speckle_centres(u0, u1, v0, v1, cell, seed, period, fill, size_jitter, sigma):
    """Dot centres and sigmas of the cells overlapping [u0, u1] x [v0, v1] (for ground truth)."""
    i0 = int(math.floor(u0 / cell))
    i1 = int(math.floor(u1 / cell))
    j0 = int(math.floor(v0 / cell))
    j1 = int(math.floor(v1 / cell))
    n_max = (i1 - i0 + 1) * (j1 - j0 + 1)
    out = np.empty((n_max, 3))
    k = 0
    for i in range(i0, i1 + 1):
        iw = _wrap(i, period)
        for j in range(j0, j1 + 1):
            h = _cell_hash(iw, j, seed)
            if fill < 1.0 and _stream(h, 3) >= fill:
                continue
            out[k, 0] = (i + _stream(h, 0)) * cell
            out[k, 1] = (j + _stream(h, 1)) * cell
            out[k, 2] = sigma * (1.0 + size_jitter * (2.0 * _stream(h, 2) - 1.0))
            k += 1
    return out[:k]


# --------------------------------------------------------------------------------------------
# Tube family: current surface rho = r(theta, Z) about a (slightly bent) centre line c(Z),
# z = lambda_z * Z. Parameter vector layout (see samples.TubeShape.to_array):
#  0 R0  1 lambda_theta  2 lambda_z  3 taper  4 wave_amp  5 wave_len  6 wave_phase
#  7 bulge_amp  8 bulge_z  9 bulge_width  10 bulge_theta  11 bulge_power  12 curvature
#  13 curvature_dir  14 Z_min  15 Z_max  16 half_length
# --------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def tube_radius(p, theta, z_mat):
    zc = min(max(z_mat, p[14]), p[15])
    base = p[0] * (1.0 + p[3] * zc / p[16])
    if p[4] != 0.0:
        base += p[0] * p[4] * math.sin(2.0 * math.pi * zc / p[5] + p[6])
    r = p[1] * base
    if p[7] != 0.0:
        dz = (zc - p[8]) / p[9]
        ang = 0.5 * (1.0 + math.cos(theta - p[10]))
        r += p[7] * math.exp(-0.5 * dz * dz) * ang ** p[11]
    return r


@njit(cache=True, inline="always")
def tube_centre(p, z_mat):
    zc = min(max(z_mat, p[14]), p[15])
    off = 0.5 * p[12] * zc * zc
    return off * math.cos(p[13]), off * math.sin(p[13])


@njit(cache=True, inline="always")
def tube_implicit(p, x, y, z):
    """F = distance to the centre line - r(theta, Z); negative inside (Z clamped to the range)."""
    zm = z / p[2]
    cx, cy = tube_centre(p, zm)
    dx = x - cx
    dy = y - cy
    return math.sqrt(dx * dx + dy * dy) - tube_radius(p, math.atan2(dy, dx), zm)


@njit(cache=True, inline="always")
def _cyl_interval(ox, oy, dx, dy, radius):
    """Ray parameters where the ray is inside the infinite z-cylinder of ``radius``."""
    a = dx * dx + dy * dy
    b = ox * dx + oy * dy
    c = ox * ox + oy * oy - radius * radius
    if a < 1e-300:
        if c <= 0:
            return -1e300, 1e300, True
        return 0.0, 0.0, False
    disc = b * b - a * c
    if disc < 0:
        return 0.0, 0.0, False
    sq = math.sqrt(disc)
    return (-b - sq) / a, (-b + sq) / a, True


@njit(parallel=True, cache=True)
def tube_intersect(o, d, valid, p, is_cylinder, r_bound, n_steps, out_s):
    """First entry of each ray (local frame) into the tube's outer surface; NaN when missed.

    For an exact cylinder the quadratic root is used; otherwise the ray is marched from the
    entry of the bounding cylinder in ``n_steps`` steps to the first + -> - sign change of the
    implicit function, which is refined by the Illinois (modified regula falsi) method.
    """
    z_lo = p[2] * p[14]
    z_hi = p[2] * p[15]
    for n in prange(o.shape[0]):
        out_s[n] = np.nan
        if not valid[n]:
            continue
        ox, oy, oz = o[n, 0], o[n, 1], o[n, 2]
        dx, dy, dz = d[n, 0], d[n, 1], d[n, 2]
        rb = p[0] * p[1] if is_cylinder else r_bound
        s0, s1, ok = _cyl_interval(ox, oy, dx, dy, rb)
        if not ok or s1 <= 1e-9:
            continue
        if is_cylinder:
            if s0 > 1e-9:
                zh = oz + s0 * dz
                if z_lo <= zh <= z_hi:
                    out_s[n] = s0
            continue
        # clip the marching interval to the z slab of the surface
        if abs(dz) > 1e-300:
            ta = (z_lo - oz) / dz
            tb = (z_hi - oz) / dz
            if ta > tb:
                ta, tb = tb, ta
            s0 = max(s0, ta)
            s1 = min(s1, tb)
        elif not (z_lo <= oz <= z_hi):
            continue
        s0 = max(s0, 1e-9)
        if s1 <= s0:
            continue
        ds = (s1 - s0) / n_steps
        sa = s0
        fa = tube_implicit(p, ox + sa * dx, oy + sa * dy, oz + sa * dz)
        for k in range(1, n_steps + 1):
            sb = s0 + k * ds
            fb = tube_implicit(p, ox + sb * dx, oy + sb * dy, oz + sb * dz)
            if fa > 0.0 and fb <= 0.0:
                # Illinois refinement on [sa, sb]
                lo, hi, flo, fhi = sa, sb, fa, fb
                side = 0
                s = hi
                for _ in range(100):
                    s = hi - fhi * (hi - lo) / (fhi - flo)
                    fs = tube_implicit(p, ox + s * dx, oy + s * dy, oz + s * dz)
                    if fs > 0.0:
                        lo, flo = s, fs
                        if side == -1:
                            fhi *= 0.5
                        side = -1
                    else:
                        hi, fhi = s, fs
                        if side == 1:
                            flo *= 0.5
                        side = 1
                    if hi - lo < 1e-13 * (1.0 + abs(s)) or fs == 0.0:
                        break
                out_s[n] = s
                break
            sa, fa = sb, fb


@njit(parallel=True, cache=True)
def tube_normals(points, p, h, out):
    """Unit outward normals by central differences of the implicit function (step ``h`` mm)."""
    for n in prange(points.shape[0]):
        x, y, z = points[n, 0], points[n, 1], points[n, 2]
        gx = tube_implicit(p, x + h, y, z) - tube_implicit(p, x - h, y, z)
        gy = tube_implicit(p, x, y + h, z) - tube_implicit(p, x, y - h, z)
        gz = tube_implicit(p, x, y, z + h) - tube_implicit(p, x, y, z - h)
        norm = math.sqrt(gx * gx + gy * gy + gz * gz)
        if norm > 0:
            out[n, 0] = gx / norm
            out[n, 1] = gy / norm
            out[n, 2] = gz / norm
        else:
            out[n, 0] = np.nan
            out[n, 1] = np.nan
            out[n, 2] = np.nan


# --------------------------------------------------------------------------------------------
# Pinhole + Brown camera rays (the same Newton inversion as panodic.camera, per pixel in numba)
# --------------------------------------------------------------------------------------------
@njit(parallel=True, cache=True)
def pinhole_ray_directions(xy, K, dist, R, max_iter, tol, out):
    """Unit world directions of pixels (NaN where the distortion cannot be inverted)."""
    fx, skew, cx = K[0, 0], K[0, 1], K[0, 2]
    fy, cy = K[1, 1], K[1, 2]
    k1, k2, p1, p2, k3 = dist[0], dist[1], dist[2], dist[3], dist[4]
    has_dist = (k1 != 0.0) or (k2 != 0.0) or (p1 != 0.0) or (p2 != 0.0) or (k3 != 0.0)
    for n in prange(xy.shape[0]):
        yd = (xy[n, 1] - cy) / fy
        xd = (xy[n, 0] - cx - skew * yd) / fx
        x, y = xd, yd
        ok = math.isfinite(x) and math.isfinite(y)
        if has_dist and ok:
            ok = False
            for _ in range(max_iter):
                r2 = x * x + y * y
                rad = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
                drad = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
                fxr = x * rad + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd
                fyr = y * rad + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd
                j00 = rad + 2.0 * x * x * drad + 2.0 * p1 * y + 6.0 * p2 * x
                j01 = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y
                j11 = rad + 2.0 * y * y * drad + 6.0 * p1 * y + 2.0 * p2 * x
                det = j00 * j11 - j01 * j01
                if abs(det) <= 1e-12:
                    break
                sx = (j11 * fxr - j01 * fyr) / det
                sy = (-j01 * fxr + j00 * fyr) / det
                scale = 1.0 + max(abs(x), abs(y))
                x -= sx
                y -= sy
                if max(abs(sx), abs(sy)) < tol * scale:
                    r2 = x * x + y * y
                    rad = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
                    ex = x * rad + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd
                    ey = y * rad + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd
                    ok = max(abs(ex), abs(ey)) < 1e-10
                    break
        if not ok:
            out[n, 0] = np.nan
            out[n, 1] = np.nan
            out[n, 2] = np.nan
            continue
        # d_world = R^T (x, y, 1) / |.|
        inv = 1.0 / math.sqrt(x * x + y * y + 1.0)
        for k in range(3):
            out[n, k] = (R[0, k] * x + R[1, k] * y + R[2, k]) * inv


@njit(parallel=True, cache=True)
def rigid_rays(o, d, R, t, o_out, d_out):
    """o_out = R^T (o - t), d_out = R^T d (world -> local rays of a pose world_from_local)."""
    for n in prange(o.shape[0]):
        a0, a1, a2 = o[n, 0] - t[0], o[n, 1] - t[1], o[n, 2] - t[2]
        b0, b1, b2 = d[n, 0], d[n, 1], d[n, 2]
        for k in range(3):
            o_out[n, k] = R[0, k] * a0 + R[1, k] * a1 + R[2, k] * a2
            d_out[n, k] = R[0, k] * b0 + R[1, k] * b1 + R[2, k] * b2


@njit(parallel=True, cache=True)
def rigid_points(p, R, t, out):
    """out = R p + t for every row (local -> world of a pose world_from_local)."""
    for n in prange(p.shape[0]):
        a0, a1, a2 = p[n, 0], p[n, 1], p[n, 2]
        for k in range(3):
            out[n, k] = R[k, 0] * a0 + R[k, 1] * a1 + R[k, 2] * a2 + t[k]


@njit(parallel=True, cache=True)
def ray_points(o, d, s, out):
    """out = o + s d (NaN where s is NaN)."""
    for n in prange(o.shape[0]):
        for k in range(3):
            out[n, k] = o[n, k] + s[n] * d[n, k]
