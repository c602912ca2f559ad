"""Triangulation from rays: the point closest to k >= 2 rays, whatever optics made them.

For rays ``(o_k, d_k)`` with unit directions and weights ``w_k`` the weighted least-squares point
minimises ``sum_k w_k |(I - d_k d_k^T)(X - o_k)|^2``, i.e. it solves the 3x3 normal equations::

    A X = b,   A = sum_k w_k (I - d_k d_k^T),   b = sum_k w_k (I - d_k d_k^T) o_k

(the "midpoint" method generalised to k rays, as in COLMAP's ray triangulation). The smallest
eigenvalue of ``A`` measures how well the rays pin the point down: for two unit-weight rays at an
angle phi it is ``1 - cos(phi)``, zero for parallel rays. Everything is batched over N points.

:func:`refine_reprojection` then optionally moves each point to minimise its reprojection error
in the views that project (Gauss–Newton, central-difference Jacobian), which is the maximum
likelihood estimate when the image measurements carry isotropic Gaussian noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.optics.rays import RayBundle

__all__ = [
    "Triangulation",
    "ReprojectionRefinement",
    "triangulate_rays",
    "refine_reprojection",
    "triangulate_views",
]

_I6, _J6 = np.array([0, 1, 2, 0, 0, 1]), np.array([0, 1, 2, 1, 2, 2])  # xx yy zz xy xz yz
_FULL = np.array([[0, 3, 4], [3, 1, 5], [4, 5, 2]])  # 3x3 layout of the 6 entries
_SINGULAR_TOL = 1e-12  # smallest eigenvalue / total weight below which A counts as singular


@dataclass(frozen=True, eq=False)
class Triangulation:
    """Points triangulated from rays.

    Attributes
    ----------
    points : (N, 3) float64 array, mm; NaN where not valid.
    max_ray_distance_mm : (N,) float64 array
        Largest distance from the point to any of the rays used (NaN where not valid).
    conditioning : (N,) float64 array
        Smallest eigenvalue of the (weighted) normal matrix; 1 - cos(phi) for two unit rays.
    n_rays : (N,) int array
        Number of valid rays (with weight > 0) that saw the point.
    valid : (N,) bool array
        At least ``min_rays`` rays and a non-singular normal matrix.
    """

    points: np.ndarray
    max_ray_distance_mm: np.ndarray
    conditioning: np.ndarray
    n_rays: np.ndarray
    valid: np.ndarray

    def __len__(self) -> int:
        return self.points.shape[0]


def _weights(weights, n_bundles: int, n: int) -> np.ndarray:
    if weights is None:
        return np.ones((n_bundles, n))
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 1 and w.shape[0] == n_bundles:
        w = np.repeat(w[:, None], n, axis=1)
    if w.shape != (n_bundles, n):
        raise InputError(
            f"weights must have shape ({n_bundles},) per bundle or ({n_bundles}, {n}) per ray; "
            f"got {np.shape(weights)}"
        )
    if np.any(w < 0) or not np.all(np.isfinite(w)):
        raise InputError("weights must be finite and >= 0")
    return w


def triangulate_rays(
    bundles: Sequence[RayBundle], weights=None, min_rays: int = 2
) -> Triangulation:
    """Weighted least-squares point closest to the rays of every bundle, for N points at once.

    Parameters
    ----------
    bundles : sequence of K RayBundle, each of length N, world frame (mm)
        Bundle k holds the ray of view k for each of the N points; ``bundles[k].valid[i]`` says
        whether point i was seen in view k.
    weights : None, (K,) or (K, N) float array, optional
        Non-negative weights per bundle or per ray (e.g. 1 / sigma**2); 0 excludes a ray.
    min_rays : int
        Points seen by fewer valid rays are marked invalid (>= 2).

    Returns
    -------
    Triangulation
    """
    if min_rays < 2:
        raise InputError(f"min_rays must be >= 2 (one ray does not fix a point); got {min_rays}")
    bundles = list(bundles)
    if not bundles:
        raise InputError("triangulate_rays needs at least one RayBundle")
    if not all(isinstance(b, RayBundle) for b in bundles):
        raise InputError("triangulate_rays takes a sequence of RayBundle objects")
    n = len(bundles[0])
    if any(len(b) != n for b in bundles):
        raise InputError(
            f"all bundles must have the same length N; got {[len(b) for b in bundles]}"
        )
    w = _weights(weights, len(bundles), n)

    # accumulate the 6 distinct entries of sum_k w_k d_k d_k^T, then A = (sum w) I - that
    ddt = np.zeros((6, n))
    rhs = np.zeros((n, 3))
    total = np.zeros(n)
    n_rays = np.zeros(n, dtype=int)
    used = []
    for k, b in enumerate(bundles):
        wk = np.where(b.valid, w[k], 0.0)
        d = np.where(b.valid[:, None], b.directions, 0.0)
        o = np.where(b.valid[:, None], b.origins, 0.0)
        wd = wk[:, None] * d
        ddt += wd[:, _I6].T * d[:, _J6].T
        rhs += wk[:, None] * o - wd * np.sum(d * o, axis=1, keepdims=True)  # w (I - d d^T) o
        total += wk
        n_rays += wk > 0
        used.append((wk > 0, b.origins, b.directions))
    normal = -ddt[_FULL].transpose(2, 0, 1)  # (N, 3, 3)
    normal[:, [0, 1, 2], [0, 1, 2]] += total[:, None]

    conditioning = np.linalg.eigvalsh(normal)[:, 0] if n else np.zeros(0)
    valid = (n_rays >= min_rays) & (conditioning > _SINGULAR_TOL * np.maximum(total, 1e-300))
    points = np.full((n, 3), np.nan)
    if np.any(valid):
        points[valid] = np.linalg.solve(normal[valid], rhs[valid][:, :, None])[:, :, 0]

    max_dist = _max_ray_distance(points, used, valid)
    return Triangulation(points, max_dist, conditioning, n_rays, valid)


def _max_ray_distance(points, used, valid) -> np.ndarray:
    """Largest distance from each point to the rays that saw it; NaN where not valid."""
    max_dist = np.full(len(points), np.nan)
    max_dist[valid] = 0.0
    for seen, o, d in used:
        v = points - o
        off = v - np.sum(v * d, axis=1, keepdims=True) * d
        m = valid & seen
        max_dist[m] = np.maximum(max_dist[m], np.linalg.norm(off, axis=1)[m])
    return max_dist


@dataclass(frozen=True, eq=False)
class ReprojectionRefinement:
    """Points refined on reprojection error.

    Attributes
    ----------
    points : (N, 3) float64 array, mm (input point where not refined).
    rms_px : (N,) float64 array
        RMS over the used views of the reprojection distance ``|project(X) - xy|``, px.
    n_views : (N,) int array
        Views used per point.
    valid : (N,) bool array
        The point was refined (>= 2 views, finite start, every used view projects it).
    """

    points: np.ndarray
    rms_px: np.ndarray
    n_views: np.ndarray
    valid: np.ndarray


def _project_all(views, points, valid_per_view):
    """Stacked projections (V, N, 2) and per-view validity (V, N)."""
    xy = np.full((len(views), len(points), 2), np.nan)
    ok = np.zeros((len(views), len(points)), dtype=bool)
    for j, view in enumerate(views):
        idx = np.flatnonzero(valid_per_view[j])
        if idx.size:
            p, v = view.project(points[idx])
            xy[j, idx] = p
            ok[j, idx] = np.asarray(v, dtype=bool) & np.all(np.isfinite(p), axis=1)
    return xy, ok


def refine_reprojection(
    points,
    views: Sequence,
    xy_per_view: Sequence,
    valid_per_view: Sequence | None = None,
    *,
    max_iterations: int = 10,
    step_mm: float = 1e-4,
    tolerance_mm: float = 1e-9,
) -> ReprojectionRefinement:
    """Gauss–Newton refinement of N points on their summed squared reprojection error.

    Parameters
    ----------
    points : (N, 3) float64 array, mm
        Starting points (e.g. ``triangulate_rays(...).points``).
    views : sequence of V objects with ``project(points (M, 3)) -> (xy (M, 2), valid (M,))``
    xy_per_view : sequence of V (N, 2) arrays, px
        Measured image positions of the points in each view.
    valid_per_view : sequence of V (N,) bool arrays, optional
        Whether point i was measured in view j (default: rows of xy that are finite).
    max_iterations : int
    step_mm : float
        Central-difference step of the numerical Jacobian.
    tolerance_mm : float
        Stop a point once its update is smaller than this.

    Returns
    -------
    ReprojectionRefinement
    """
    pts = as_points(points, 3, "points").copy()
    n, nv = len(pts), len(views)
    if len(xy_per_view) != nv:
        raise InputError(f"{nv} views but {len(xy_per_view)} xy arrays")
    obs = (
        np.stack([as_points(x, 2, f"xy_per_view[{j}]") for j, x in enumerate(xy_per_view)])
        if nv
        else np.zeros((0, n, 2))
    )
    if obs.shape[1] != n:
        raise InputError(f"every xy array needs {n} rows (one per point); got {obs.shape[1]}")
    seen = np.all(np.isfinite(obs), axis=2)
    if valid_per_view is not None:
        seen &= np.asarray(valid_per_view, dtype=bool).reshape(nv, n)
    active = (seen.sum(axis=0) >= 2) & np.all(np.isfinite(pts), axis=1)

    def cost(p, mask):
        xy, ok = _project_all(views, p, seen & mask[None])
        r = np.where((ok & seen)[:, :, None], xy - obs, 0.0)
        return np.sum(r**2, axis=(0, 2)), r, ok

    c0, r0, ok0 = cost(pts, active)
    active &= np.all(ok0 | ~seen, axis=0)
    todo = active.copy()
    lam = np.full(n, 1e-6)
    for _ in range(max_iterations):
        if not np.any(todo):
            break
        jac = np.zeros((nv, n, 2, 3))
        for a in range(3):
            e = np.zeros(3)
            e[a] = step_mm
            plus, okp = _project_all(views, pts + e, seen & todo[None])
            minus, okm = _project_all(views, pts - e, seen & todo[None])
            jac[:, :, :, a] = np.where((okp & okm)[:, :, None], (plus - minus) / (2 * step_mm), 0.0)
        jtj = np.einsum("vnia,vnib->nab", jac, jac)
        jtr = np.einsum("vnia,vni->na", jac, r0)
        idx = np.flatnonzero(todo)
        damped = jtj[idx] + lam[idx, None, None] * np.trace(jtj[idx], axis1=1, axis2=2)[
            :, None, None
        ] * np.eye(3)
        delta = np.zeros((n, 3))
        delta[idx] = -np.linalg.solve(damped, jtr[idx][:, :, None])[:, :, 0]
        trial = pts + delta
        c1, r1, ok1 = cost(trial, todo)
        better = todo & (c1 <= c0) & np.all(ok1 | ~seen, axis=0)
        pts[better] = trial[better]
        c0 = np.where(better, c1, c0)
        r0[:, better] = r1[:, better]
        lam = np.where(better, lam * 0.1, lam * 10.0)
        small = np.linalg.norm(delta, axis=1) < tolerance_mm
        todo &= ~small & (lam < 1e6)
    n_views = (seen & active[None]).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.where(active, np.sqrt(c0 / np.maximum(n_views, 1)), np.nan)
    return ReprojectionRefinement(pts, rms, n_views, active)


def triangulate_views(
    views: Sequence,
    xy_per_view: Sequence,
    valid_per_view: Sequence | None = None,
    *,
    weights=None,
    min_rays: int = 2,
    refine: bool = False,
) -> Triangulation:
    """Triangulate N points measured in V views: rays of every view, then triangulate_rays.

    Parameters
    ----------
    views : sequence of V views (``rays(xy_px) -> RayBundle``; ``project`` needed when refining)
    xy_per_view : sequence of V (N, 2) arrays, px; NaN rows = not measured in that view
    valid_per_view : sequence of V (N,) bool arrays, optional
    weights, min_rays
        As for :func:`triangulate_rays`.
    refine : bool
        Move each valid point to its reprojection-error optimum (:func:`refine_reprojection`);
        ``max_ray_distance_mm`` is then measured from the refined point.

    Returns
    -------
    Triangulation
    """
    if len(views) != len(xy_per_view):
        raise InputError(f"{len(views)} views but {len(xy_per_view)} xy arrays")
    xys = [as_points(x, 2, f"xy_per_view[{j}]") for j, x in enumerate(xy_per_view)]
    n = xys[0].shape[0] if xys else 0
    masks = (
        [np.ones(n, bool)] * len(views)
        if valid_per_view is None
        else [np.asarray(v, dtype=bool).reshape(-1) for v in valid_per_view]
    )
    if any(x.shape[0] != n for x in xys) or any(m.shape[0] != n for m in masks):
        raise InputError("every xy_per_view / valid_per_view entry must have the same N rows")
    bundles = []
    for view, xy, m in zip(views, xys, masks, strict=True):
        ok = m & np.all(np.isfinite(xy), axis=1)
        b = view.rays(np.where(ok[:, None], xy, 0.0))
        bundles.append(b.with_valid(ok))
    tri = triangulate_rays(bundles, weights=weights, min_rays=min_rays)
    if not refine or not np.any(tri.valid):
        return tri
    seen = [b.valid & tri.valid for b in bundles]
    ref = refine_reprojection(tri.points, views, xys, seen)
    points = np.where(ref.valid[:, None], ref.points, tri.points)
    w = _weights(weights, len(bundles), n)
    used = [(b.valid & (w[k] > 0), b.origins, b.directions) for k, b in enumerate(bundles)]
    dist = _max_ray_distance(points, used, tri.valid)
    return Triangulation(points, dist, tri.conditioning, tri.n_rays, tri.valid)
