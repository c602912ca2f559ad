"""Reliability-guided propagation of IC-GN start values over a point set (after Pan 2009).

Pan (2009, "Reliability-guided digital image correlation for image deformation measurement",
Appl. Opt. 48) solves the seed, then repeatedly takes the solved point of highest ZNCC and solves
its unsolved neighbours from its own warp (``u_nb = u + ux dx + uy dy`` ...), so that a start value
always comes from the most reliable solved neighbour and a poor point never spreads its error.

Here the point set is first cut into regions, one per reliable seed (nearest seed), and Pan's
priority-queue propagation runs inside every region, all regions in one parallel numba call
(:func:`panodic.dic._kernels_propagate.propagate_regions`). What the regions could not reach
(a region cut in two by failed points, the area of a failed seed) is then solved in waves over
the whole graph: every round takes all unsolved neighbours of the points that became reliable in
the previous round; each candidate starts from its solved neighbour of highest ZNCC; the whole
round is one parallel IC-GN call. Only points that converge with ``zncc >= zncc_min`` pass their
warp on, so a decorrelated region is walked around, as in Pan's scheme.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import cKDTree

from panodic.dic import icgn
from panodic.dic._kernels_propagate import propagate_regions
from panodic.dic.grid import neighbour_graph
from panodic.dic.interpolation import SplineImage
from panodic.dic.settings import DICSettings
from panodic.dic.shape import extrapolate
from panodic.dic.status import Status

#: Each island step solves the unreached points within this factor of the smallest distance
#: to a reliable point (the next ring of the point set).
ISLAND_RING = 1.5


def _gather_neighbours(indptr, indices, nodes):
    """(source, neighbour) index pairs of every edge leaving ``nodes``."""
    starts = indptr[nodes]
    counts = indptr[nodes + 1] - starts
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    src = np.repeat(nodes, counts)
    offs = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return src, indices[np.repeat(starts, counts) + offs]


def _propagate_in_regions(reference, current, xy, settings, seeds, indptr, indices, tex_min,
                          params, zncc, iters, status, done):
    """Pan's propagation inside the region of each reliable seed (nearest seed), in place."""
    todo = np.flatnonzero(~done & np.all(np.isfinite(xy), axis=1))
    region = np.full(len(xy), -1, dtype=np.int64)
    region[seeds] = np.arange(len(seeds))
    if todo.size:
        _, near = cKDTree(xy[seeds]).query(xy[todo])
        region[todo] = near
    size = np.bincount(region[region >= 0], minlength=len(seeds)).astype(np.int64)
    # largest regions first: the dynamic schedule then ends with the small ones (less idle time)
    order = np.argsort(-size, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    inside = region >= 0
    region[inside] = rank[region[inside]]
    seeds = np.asarray(seeds, np.int64)[order]
    size = size[order]
    # one task per region, handed out one at a time: a core slowed by other work takes fewer
    previous = numba.set_parallel_chunksize(1)
    try:
        propagate_regions(
            np.ascontiguousarray(xy, dtype=np.float64), region, np.asarray(seeds, np.int64), size,
            indptr, indices, float(settings.zncc_min), reference.values, reference.gx,
            reference.gy, reference.coef, current.coef, reference.degree, settings.half_px,
            settings.max_iterations, float(settings.convergence_px), float(tex_min), params, zncc,
            iters, status, done, settings.subset_weights(), settings.weight_sigma_px is not None,
            settings.order == 0,
        )
    finally:
        numba.set_parallel_chunksize(previous)


def propagate(
    reference: SplineImage,
    current: SplineImage,
    xy: np.ndarray,
    settings: DICSettings,
    active: np.ndarray,
    seed_index: np.ndarray,
    seed_out: icgn.ICGNOutput,
    graph=None,
    tex_min: float | None = None,
) -> icgn.ICGNOutput:
    """Solve every ``active`` point by propagation from already solved seeds.

    Parameters
    ----------
    reference, current : SplineImage (reference with gradients)
    xy : (N, 2) float array, px
    settings : DICSettings
    active : (N,) bool array
        Points to solve (pre-flagged OUT_OF_BOUNDS / OUTSIDE_ROI points are False).
    seed_index : (S,) int array ; seed_out : ICGNOutput of the S seeds
    graph : (indptr, indices), optional
        Neighbour graph (default :func:`panodic.dic.grid.neighbour_graph` of ``xy``).
    tex_min : float, optional
        LOW_TEXTURE threshold (default :func:`panodic.dic.icgn.texture_threshold`).

    Returns
    -------
    ICGNOutput over all N points; active points never reached (no reliable point at all) get
    ``NO_START``.
    """
    n = len(xy)
    npar = settings.n_params
    params = np.full((n, npar), np.nan)
    zncc = np.full(n, np.nan)
    iters = np.zeros(n, dtype=np.int32)
    status = np.full(n, int(Status.NOT_COMPUTED), dtype=np.int8)
    seed_index = np.asarray(seed_index, dtype=np.int64)
    params[seed_index] = seed_out.params
    zncc[seed_index] = seed_out.zncc
    iters[seed_index] = seed_out.iterations
    status[seed_index] = seed_out.status
    indptr, indices = neighbour_graph(xy) if graph is None else graph
    done = ~np.asarray(active, dtype=bool).copy()
    done[seed_index] = True
    if tex_min is None:
        tex_min = icgn.texture_threshold(reference)

    def reliable(idx):
        return idx[(status[idx] == Status.CONVERGED) & (zncc[idx] >= settings.zncc_min)]

    def solve_from(src, dst):
        """Solve ``dst`` from the warps of ``src``; returns the newly reliable points."""
        start = extrapolate(params[src], xy[dst] - xy[src])
        out = icgn.solve(reference, current, xy[dst], start, settings, tex_min=tex_min)
        params[dst] = out.params
        zncc[dst] = out.zncc
        iters[dst] = out.iterations
        status[dst] = out.status
        done[dst] = True
        return reliable(dst)

    frontier = reliable(seed_index)
    if frontier.size:
        _propagate_in_regions(reference, current, xy, settings, frontier, indptr, indices,
                              tex_min, params, zncc, iters, status, done)
        # the waves below continue from every reliable point next to an unsolved one
        good = (status == Status.CONVERGED) & (zncc >= settings.zncc_min)
        src, dst = _gather_neighbours(indptr, indices, np.flatnonzero(good))
        frontier = np.unique(src[~done[dst]])
    while True:
        while frontier.size:
            src, dst = _gather_neighbours(indptr, indices, frontier)
            keep = ~done[dst]
            src, dst = src[keep], dst[keep]
            if dst.size == 0:
                break
            # one start per candidate: from its most reliable (highest-ZNCC) solved neighbour
            order = np.lexsort((-zncc[src], dst))
            src, dst = src[order], dst[order]
            first = np.r_[True, dst[1:] != dst[:-1]]
            frontier = solve_from(src[first], dst[first])
        # points cut off from the graph (islands between failed points): start those nearest to
        # the reliable set from their nearest reliable point, then keep propagating from those
        # that succeed (a start carried far by an uncertain gradient would fail)
        todo = np.flatnonzero(~done)
        good = np.flatnonzero((status == Status.CONVERGED) & (zncc >= settings.zncc_min))
        if todo.size == 0 or good.size == 0:
            break
        dist, near = cKDTree(xy[good]).query(xy[todo])
        close = dist <= ISLAND_RING * dist.min()
        frontier = solve_from(good[near[close]], todo[close])
    unreached = np.asarray(active, dtype=bool) & (status == Status.NOT_COMPUTED)
    status[unreached] = Status.NO_START
    return icgn.ICGNOutput(params, zncc, iters, status)
