"""Lattice and periodic tube meshing, sliver removal, merging of overlapping views (METHODS §10)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from panodic.errors import DegenerateInputError, InputError
from panodic.surface.merge import apply_merge, merge_point_clouds
from panodic.surface.mesh import (
    boundary_edges,
    edges_of,
    grid_step,
    lattice_triangles,
    remove_slivers,
    triangle_quality,
    tube_mesh,
)


def _tube(radius=5.0, n_psi=90, n_z=30, length=10.0, phase=0.0):
    psi = np.linspace(-np.pi, np.pi, n_psi, endpoint=False) + phase
    z = np.linspace(0.0, length, n_z)
    P, Z = np.meshgrid(psi, z)
    return np.column_stack([radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()])


def _signed_normals(points, tri):
    p = points[tri]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def test_lattice_counts_orientation_and_mask():
    rows, cols = 4, 5
    tri = lattice_triangles((rows, cols))
    assert tri.shape == (2 * (rows - 1) * (cols - 1), 3)
    # points on the plane z = 0 at (x, y) = (col, row): all triangles have the same orientation
    c, r = np.meshgrid(np.arange(cols), np.arange(rows))
    pts = np.column_stack([c.ravel(), r.ravel(), np.zeros(rows * cols)]).astype(float)
    nz = _signed_normals(pts, tri)[:, 2]
    assert np.all(nz > 0) or np.all(nz < 0)
    valid = np.ones((rows, cols), bool)
    valid[1, 2] = False  # one interior point removes its four quads
    tri_m = lattice_triangles((rows, cols), valid)
    assert tri_m.shape[0] == tri.shape[0] - 8 and not np.any(tri_m == 1 * cols + 2)
    assert lattice_triangles((1, 5)).shape == (0, 3)
    with pytest.raises(InputError):
        lattice_triangles((3, 3), np.ones(8, bool))


def test_tube_mesh_of_a_grid_is_closed_around_the_circumference():
    pts = _tube()
    tri = tube_mesh(pts, [0, 0, 0], [0, 0, 1])
    # a regular 90 x 30 grid triangulates into exactly two triangles per quad, seam included
    assert tri.shape[0] == 2 * 90 * 29
    bnd = boundary_edges(tri)
    assert len(bnd) == 2 * 90  # only the two end rings are open
    assert np.all(np.isin(pts[bnd.ravel(), 2], [0.0, 10.0]))
    # every edge is shared by at most two triangles (a manifold), none repeated
    assert len(np.unique(np.sort(tri, axis=1), axis=0)) == len(tri)
    assert len(edges_of(tri)) == (3 * len(tri) + len(bnd)) // 2
    # outward orientation everywhere
    cen = pts[tri].mean(axis=1) * [1, 1, 0]
    assert np.all(np.einsum("ij,ij->i", _signed_normals(pts, tri), cen) > 0)


def test_tube_mesh_irregular_points_and_seam_position():
    rng = np.random.default_rng(1)
    pts = _tube(n_psi=80, n_z=25, phase=0.013)
    pts += rng.normal(0, 0.02, pts.shape) * [1, 1, 0]  # small irregularity
    for ref_dir in ([1, 0, 0], [0, 1, 0]):
        tri = tube_mesh(pts, [0, 0, 0], [0, 0, 1], reference_dir=ref_dir)
        zb = pts[boundary_edges(tri).ravel(), 2]
        # open only at the two ends (within one axial step): no hole at the seam or elsewhere
        assert np.all((zb < pts[:, 2].min() + 0.42) | (zb > pts[:, 2].max() - 0.42))
        min_angle, _, _ = triangle_quality(pts, tri)
        assert min_angle.min() >= np.deg2rad(20.0)


def test_remove_slivers_rules():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 0, 0], [5, 0.01, 0]], float)
    tri = np.array([[0, 1, 2], [1, 3, 4], [0, 1, 3]])
    kept, keep = remove_slivers(pts, tri, max_edge_mm=3.0, min_angle_deg=20)
    assert keep.tolist() == [True, False, False] and kept.tolist() == [[0, 1, 2]]
    _, keep2 = remove_slivers(pts, tri, max_edge_mm=100.0, min_angle_deg=0.0)
    assert keep2.all()
    # default reference length = grid step (median nearest-neighbour distance)
    assert grid_step(_tube(n_psi=100, n_z=3, length=20)) == pytest.approx(
        2 * 5 * np.sin(np.pi / 100), rel=1e-9
    )
    with pytest.raises(InputError):
        remove_slivers(pts, np.array([[0, 1, 7]]))


def test_tube_mesh_errors():
    with pytest.raises(DegenerateInputError):
        tube_mesh(np.zeros((2, 3)), [0, 0, 0], [0, 0, 1])


def test_merge_overlapping_views_without_duplicates():
    step = 2 * np.pi * 5.0 / 90
    a = _tube(n_psi=90, n_z=10)
    b = _tube(n_psi=90, n_z=10, phase=0.3 * step / 5.0)  # second view, grid offset by 0.3 step
    a, b = a[np.abs(np.arctan2(a[:, 1], a[:, 0])) < 2.0], b[np.arctan2(b[:, 1], b[:, 0]) > 1.5]
    quality = [np.full(len(a), 2.0), np.full(len(b), 1.0)]
    m = merge_point_clouds([a, b], 0.8 * step, quality=quality, across_clouds_only=False)
    merged = apply_merge(m, [a, b])
    np.testing.assert_array_equal(merged, m.points)
    d, _ = cKDTree(merged).query(merged, k=2)
    assert (
        d[:, 1].min() >= 0.8 * step
    )  # no two merged points closer than the radius: no seam duplicates
    assert m.n_merged.sum() == len(a) + len(b)
    assert np.all(m.source_cloud[: len(a)] == 0) and len(m) < len(a) + len(b)
    # every point of the better view survives; only view-b points inside the overlap go
    assert np.sum(m.source_cloud == 0) == len(a)
    # another state (a rigid shift) maps through the same groups
    shifted = apply_merge(m, [a + 1.0, b + 1.0])
    np.testing.assert_allclose(shifted, merged + 1.0)
    mean = apply_merge(m, [a, b], mode="mean")
    assert np.linalg.norm(mean - merged, axis=1).max() < 0.8 * step
    with pytest.raises(InputError):
        apply_merge(m, [a[:-1], b])
    with pytest.raises(InputError):
        apply_merge(m, [a, b], mode="median")


def test_tube_mesh_valid_mask_leaves_a_hole():
    pts = _tube()
    psi = np.arctan2(pts[:, 1], pts[:, 0])
    hole = (np.abs(psi - 1.0) < 0.2) & (np.abs(pts[:, 2] - 5.0) < 1.0)
    pts_nan = pts.copy()
    pts_nan[0] = np.nan  # non-finite points are skipped too
    tri = tube_mesh(pts_nan, [0, 0, 0], [0, 0, 1], valid=~hole)
    assert not np.any(np.isin(tri, np.flatnonzero(hole))) and not np.any(tri == 0)
    # the long edges across the hole are removed: its rim is open (extra boundary edges)
    assert len(boundary_edges(tri)) > 2 * 90 + 10
    _, max_edge, _ = triangle_quality(pts, tri)
    assert max_edge.max() <= 3.0 * grid_step(pts[~hole]) + 1e-12
