"""Triangle meshes of measured point clouds: lattice grids and closed 360° tubes (METHODS §10).

Two ways to connect points, both computed once on the *reference* state and reused for every
deformed state (the same indices, so the strain compares the same material triangles):

- :func:`lattice_triangles` for one view's regular DIC grid (rows × cols): two triangles per quad.
- :func:`tube_mesh` for the merged cloud of all views around a tube: unwrap about the axis to
  ``(s = R̄ψ, z)``, copy a band of points across ψ = ±π so the seam is periodic, run a 2-D Delaunay
  triangulation, keep each triangle once (its copy whose centroid lies in −πR̄ ≤ s < πR̄), map it
  back to the original indices and drop slivers (:func:`remove_slivers`).

Orientation: every triangle is returned counter-clockwise in the (s, z) unwrapping, so its normal
``(X2 − X1) × (X3 − X1)`` points away from the axis. Lattice triangles are counter-clockwise in
(col, row) index space.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from panodic._util import as_points, require_positive
from panodic.errors import DegenerateInputError, InputError
from panodic.recon.cylinder import cylindrical_coordinates


def lattice_triangles(grid_shape, valid=None, *, periodic_cols: bool = False) -> np.ndarray:
    """Triangles of a regular point grid, two per quad whose four corners are valid.

    Parameters
    ----------
    grid_shape : (rows, cols)
        Points are numbered row-major, ``index = row * cols + col`` (as ``dic.grid_points`` and
        ``reshape`` give them).
    valid : (rows*cols,) or (rows, cols) bool, optional
        Points that were measured; quads with an invalid corner are skipped. Default: all valid.
    periodic_cols : bool
        The columns close around a tube (a grid of one whole turn): the last column also forms
        quads with the first.

    Returns
    -------
    (T, 3) int64 array of point indices; each quad ``a=(r,c), b=(r,c+1), c=(r+1,c), d=(r+1,c+1)``
    gives ``(a, c, d)`` and ``(a, d, b)`` (same orientation for every triangle).
    """
    rows, cols = (int(v) for v in grid_shape)
    if rows < 0 or cols < 0:
        raise InputError(f"grid_shape must be (rows, cols) >= 0; got {grid_shape}")
    ok = np.ones((rows, cols), bool) if valid is None else np.asarray(valid, bool)
    if ok.size != rows * cols:
        raise InputError(f"valid must have rows*cols = {rows * cols} entries; got {ok.size}")
    ok = ok.reshape(rows, cols)
    if rows < 2 or cols < 2:
        return np.zeros((0, 3), np.int64)
    idx = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    if periodic_cols and cols >= 3:
        idx = np.concatenate([idx, idx[:, :1]], axis=1)
        ok = np.concatenate([ok, ok[:, :1]], axis=1)
    a, b = idx[:-1, :-1], idx[:-1, 1:]
    c, d = idx[1:, :-1], idx[1:, 1:]
    quad = ok[:-1, :-1] & ok[:-1, 1:] & ok[1:, :-1] & ok[1:, 1:]
    t1 = np.stack([a[quad], c[quad], d[quad]], axis=1)
    t2 = np.stack([a[quad], d[quad], b[quad]], axis=1)
    return np.stack([t1, t2], axis=1).reshape(-1, 3)


def triangle_quality(points, triangles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-triangle shape measures.

    Returns
    -------
    min_angle_rad : (T,) smallest interior angle, rad (0 for degenerate triangles)
    max_edge_mm : (T,) longest edge, mm
    area_mm2 : (T,) area, mm²
    """
    pts = as_points(points, 3, "points")
    tri = _as_triangles(triangles, pts.shape[0])
    p = pts[tri]
    edges = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 0] - p[:, 2]], axis=1)
    length = np.linalg.norm(edges, axis=2)
    area = 0.5 * np.linalg.norm(np.cross(edges[:, 0], -edges[:, 2]), axis=1)
    angles = np.empty_like(length)
    for k in range(3):
        u, v = -edges[:, k - 1], edges[:, k]  # the two edges leaving vertex k
        cosang = np.einsum("ij,ij->i", u, v) / np.maximum(length[:, k - 1] * length[:, k], 1e-300)
        angles[:, k] = np.arccos(np.clip(cosang, -1.0, 1.0))
    min_angle = np.where(area > 0, angles.min(axis=1), 0.0)
    return min_angle, length.max(axis=1), area


def grid_step(points) -> float:
    """Median nearest-neighbour distance of a cloud (mm): the DIC grid step seen in 3-D."""
    pts = as_points(points, 3, "points")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] < 2:
        raise DegenerateInputError("grid_step needs at least two finite points")
    dist, _ = cKDTree(pts).query(pts, k=2)
    return float(np.median(dist[:, 1]))


def remove_slivers(
    points,
    triangles,
    max_edge_mm: float | None = None,
    max_edge_factor: float = 3.0,
    min_angle_deg: float = 20.0,
    reference_length_mm: float | None = None,
):
    """Drop triangles with a long edge or a small angle (the cause of strain spikes at seams).

    A triangle is removed when its longest edge exceeds ``max_edge_mm`` (default
    ``max_edge_factor × reference_length_mm``, itself defaulting to :func:`grid_step`), or its
    smallest angle is below ``min_angle_deg``. Slivers amplify position noise roughly as
    σ_X / (edge · sin(min angle)).

    Returns
    -------
    triangles : (T', 3) int64 kept triangles
    keep : (T,) bool mask of the kept input triangles
    """
    pts = as_points(points, 3, "points")
    tri = _as_triangles(triangles, pts.shape[0])
    if tri.shape[0] == 0:
        return tri, np.zeros(0, bool)
    if max_edge_mm is None:
        ref = reference_length_mm if reference_length_mm is not None else grid_step(pts)
        max_edge_mm = require_positive(max_edge_factor, "max_edge_factor") * require_positive(
            ref, "reference_length_mm"
        )
    min_angle, max_edge, _ = triangle_quality(pts, tri)
    keep = (max_edge <= max_edge_mm) & (min_angle >= np.deg2rad(min_angle_deg))
    keep &= np.all(np.isfinite(pts[tri]), axis=(1, 2))
    return tri[keep], keep


def unwrap(points, axis_point, axis_dir, radius_mm: float | None = None, reference_dir=None):
    """Unwrapped coordinates ``(s = R̄ψ, z)`` (mm) of a tube's points, and the R̄ used (mm)."""
    r, psi, z = cylindrical_coordinates(points, axis_point, axis_dir, reference_dir)
    rbar = float(np.nanmean(r)) if radius_mm is None else require_positive(radius_mm, "radius_mm")
    return np.column_stack([rbar * psi, z]), rbar


def tube_mesh(
    points,
    axis_point,
    axis_dir,
    *,
    valid=None,
    radius_mm: float | None = None,
    max_edge_factor: float = 3.0,
    min_angle_deg: float = 20.0,
    band_mm: float | None = None,
    reference_dir=None,
) -> np.ndarray:
    """One closed triangulation of a tube's reference points, periodic across ψ = ±π.

    Parameters
    ----------
    points : (N, 3) float64 array, mm, world frame: the reference state (merged views, no
    duplicates:
        see :func:`panodic.surface.merge.merge_points`). Reuse the result for every state.
    axis_point, axis_dir : (3,) the tube axis (e.g. from
    :func:`panodic.recon.cylinder.fit_cylinder`).
    valid : (N,) bool, optional; invalid or non-finite points get no triangle.
    radius_mm : float, optional unwrapping radius R̄ (default: mean distance to the axis).
    max_edge_factor, min_angle_deg : sliver rules of :func:`remove_slivers`, the edge limit relative
        to the grid step (median nearest-neighbour distance).
    band_mm : float, optional width of the band copied across the seam (default 4 × the edge limit).
    reference_dir : (3,) optional direction of ψ = 0 (puts the seam at ψ = ±π from it).

    Returns
    -------
    (T, 3) int64 triangles into ``points``, counter-clockwise in (s, z) (outward normals).
    """
    pts = as_points(points, 3, "points")
    ok = np.all(np.isfinite(pts), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, bool).reshape(-1)
    index = np.flatnonzero(ok)
    if index.size < 3:
        raise DegenerateInputError(f"tube_mesh needs at least 3 valid points; got {index.size}")
    sz, rbar = unwrap(pts[index], axis_point, axis_dir, radius_mm, reference_dir)
    step = grid_step(pts[index])
    max_edge = require_positive(max_edge_factor, "max_edge_factor") * step
    band = 4.0 * max_edge if band_mm is None else require_positive(band_mm, "band_mm")
    period = 2.0 * np.pi * rbar
    band = min(band, 0.5 * period)
    hi = sz[:, 0] > 0.5 * period - band
    lo = sz[:, 0] < -0.5 * period + band
    # a tiny jitter, tied to each point (so every copy moves with its original), puts the points in
    # general position: a regular grid is cocircular and Delaunay would split its quads arbitrarily,
    # differently on each side of the seam; with unique Delaunay both copies agree.
    sz = sz + 1e-3 * step * np.random.default_rng(12345).uniform(-1.0, 1.0, sz.shape)
    ext = np.concatenate([sz, sz[hi] - [period, 0.0], sz[lo] + [period, 0.0]])
    owner = np.concatenate([np.arange(index.size), np.flatnonzero(hi), np.flatnonzero(lo)])
    try:
        simplices = Delaunay(ext).simplices
    except Exception as exc:  # scipy raises QhullError for degenerate (e.g. collinear) layouts
        raise DegenerateInputError(
            f"Delaunay triangulation of the unwrapped tube failed: {exc}"
        ) from None
    s_centroid = ext[simplices, 0].mean(axis=1)
    primary = (s_centroid >= -0.5 * period) & (s_centroid < 0.5 * period)
    simplices = simplices[primary]
    # counter-clockwise in (s, z)
    e1 = ext[simplices[:, 1]] - ext[simplices[:, 0]]
    e2 = ext[simplices[:, 2]] - ext[simplices[:, 0]]
    flip = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) < 0
    simplices[flip] = simplices[flip][:, [0, 2, 1]]
    tri = index[owner[simplices]]
    distinct = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = _unique_triangles(tri[distinct])
    tri, _ = remove_slivers(pts, tri, max_edge_mm=max_edge, min_angle_deg=min_angle_deg)
    return tri


def _unique_triangles(tri: np.ndarray) -> np.ndarray:
    """Drop repeated triangles (same vertex set), keeping the first one and its orientation."""
    if tri.shape[0] == 0:
        return tri
    _, first = np.unique(np.sort(tri, axis=1), axis=0, return_index=True)
    return tri[np.sort(first)]


def _as_triangles(triangles, n_points: int) -> np.ndarray:
    tri = np.asarray(triangles)
    if tri.size == 0:
        return np.zeros((0, 3), np.int64)
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise InputError(
            f"triangles must be an (T, 3) integer array; got shape {tri.shape}, dtype {tri.dtype}"
        )
    if tri.min() < 0 or tri.max() >= n_points:
        raise InputError(
            f"triangle indices must lie in [0, {n_points}); got [{tri.min()}, {tri.max()}]"
        )
    return tri.astype(np.int64, copy=False)


def edges_of(triangles) -> np.ndarray:
    """Unique undirected edges ``(E, 2)`` of a triangulation (smaller index first)."""
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def boundary_edges(triangles) -> np.ndarray:
    """Edges of one triangle only ``(B, 2)``: none for a closed surface, two loops for a tube."""
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    return uniq[count == 1]
