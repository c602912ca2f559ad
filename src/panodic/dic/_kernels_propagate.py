"""Numba kernel of the reliability-guided propagation (private; see panodic.dic.propagate).

The point set is cut into regions, one per reliable seed (each point belongs to the region of its
nearest seed). Each region is one parallel task that runs the propagation of Pan (2009) inside it:
a priority queue of solved, reliable points ordered by ZNCC; the best one is taken out and each
of its unsolved neighbours in the region is solved by IC-GN from its warp; those that converge
with ``zncc >= zncc_min`` enter the queue. The regions share nothing, so the tasks need no
synchronisation and the whole propagation is one kernel call (dynamic scheduling over regions
balances the two cores).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

import panodic._kernel_cache  # noqa: F401  (numba's cache keyed by the kernels' content)
from panodic.dic._kernels import _CONVERGED, _solve_point, _workspace


@njit(cache=True)
def _push(key, val, size, k, v):
    """Insert (k, v) into the max-heap ``key``/``val`` of ``size`` entries; returns the new size."""
    i = size
    key[i] = k
    val[i] = v
    while i > 0:
        parent = (i - 1) // 2
        if key[parent] >= key[i]:
            break
        key[i], key[parent] = key[parent], key[i]
        val[i], val[parent] = val[parent], val[i]
        i = parent
    return size + 1


@njit(cache=True)
def _pop(key, val, size):
    """Remove the largest key of the max-heap; returns (its value, the new size)."""
    top = val[0]
    size -= 1
    key[0] = key[size]
    val[0] = val[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        if left + 1 < size and key[left + 1] > key[left]:
            best = left + 1
        if key[best] <= key[i]:
            break
        key[i], key[best] = key[best], key[i]
        val[i], val[best] = val[best], val[i]
        i = best
    return top, size


@njit(cache=True, fastmath=True)
def _extrapolate(src, dx, dy, p, npar):
    """Start at a neighbour (offset dx, dy px) from the warp ``src`` (see shape.extrapolate)."""
    for a in range(npar):
        p[a] = src[a]
    m = npar // 2
    for j in (0, m):
        p[j] = src[j] + src[j + 1] * dx + src[j + 2] * dy
        if m == 6:
            p[j] += 0.5 * src[j + 3] * dx * dx + src[j + 4] * dx * dy + 0.5 * src[j + 5] * dy * dy
            p[j + 1] += src[j + 3] * dx + src[j + 4] * dy
            p[j + 2] += src[j + 4] * dx + src[j + 5] * dy


@njit(cache=True, parallel=True, fastmath=True)
def propagate_regions(xy, region, region_seed, region_size, indptr, indices, zncc_min, ref_img,
                      ref_gx, ref_gy, ref_coef, cur_coef, deg, half, max_iter, conv_px, tex_min,
                      params, zncc, iters, status, done, wts, weighted, trans_only):
    """Reliability-guided propagation inside every region, one parallel task per region.

    Parameters
    ----------
    xy : (N, 2) subset centres, px
    region : (N,) int64 region of each point (-1: none) ; region_seed : (T,) seed point of each
        region, already solved and reliable ; region_size : (T,) points per region
    indptr, indices : CSR neighbour graph
    params, zncc, iters, status : (N, npar), (N,), (N,), (N,) results, updated in place
    done : (N,) bool, True for points not to solve (inactive or solved); updated in place
    wts, weighted, trans_only : subset weights and options, as in
        :func:`panodic.dic._kernels.icgn_batch`

    Only edges between points of the same region are followed; what a region cannot reach is left
    with ``done`` False for the caller.
    """
    npar = params.shape[1]
    for t in prange(region_seed.shape[0]):
        ws = _workspace(half, npar)
        p = np.empty(npar)
        cap = region_size[t]
        key = np.empty(cap)
        val = np.empty(cap, dtype=np.int64)
        size = _push(key, val, 0, zncc[region_seed[t]], region_seed[t])
        while size > 0:
            i, size = _pop(key, val, size)
            for e in range(indptr[i], indptr[i + 1]):
                j = indices[e]
                if region[j] != t or done[j]:  # never touch another region's entries
                    continue
                done[j] = True
                _extrapolate(params[i], xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1], p, npar)
                st, z, it = _solve_point(xy[j, 0], xy[j, 1], p, ref_img, ref_gx, ref_gy,
                                         ref_coef, cur_coef, deg, half, npar, max_iter, conv_px,
                                         tex_min, ws, wts, weighted, trans_only)
                for a in range(npar):
                    params[j, a] = p[a]
                zncc[j] = z
                iters[j] = it
                status[j] = st
                if st == _CONVERGED and z >= zncc_min and size < cap:
                    size = _push(key, val, size, z, j)
