"""The pDIC point checks: ray gate, neighbour consistency, coverage, the closed chart mesh."""

import math

import numpy as np
import pytest

from panodic.camera import Camera
from panodic.optics.views import CentralView
from panodic.pipelines.conical import grid_triangles
from panodic.pipelines.conical_checks import (
    PointStatus,
    checked_triangulation,
    coverage,
    neighbour_outliers,
    status_counts,
)
from panodic.surface.mesh import lattice_triangles

K = np.array([[2000.0, 0, 500], [0, 2000.0, 400], [0, 0, 1]])


def _views():
    out = []
    for k in range(4):
        a = math.radians(90 * k)
        c = 200 * np.array([math.cos(a) * 0.05, math.sin(a) * 0.05, 1.0])
        out.append(CentralView(Camera.look_at(K, c, [0, 0, 0], up=(0, 1, 0),
                                              image_size=(1000, 800), name=f"c{k}")))
    return out


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-3, 3, (400, 3))
    views = _views()
    xy = []
    for v in views:
        p, ok = v.project(pts)
        assert ok.all()
        xy.append(p + rng.normal(0, 0.02, p.shape))  # matching noise, px
    return pts, views, xy


def test_a_wrong_ray_is_dropped_and_a_wrong_two_ray_point_rejected(scene):
    pts, views, xy = scene
    xy = [a.copy() for a in xy]
    ok = [np.ones(len(pts), bool) for _ in views]
    xy[2][:40] += 6.0  # camera 3 matched 40 points 8.5 px off
    for k in (1, 3):  # points 20..39: seen by cameras 1 and 3 only, camera 3 wrong
        ok[k][20:40] = False
    tri, status, dropped, gate = checked_triangulation(views, xy, ok)
    assert np.all(dropped[:20] == 1) and np.all(status[:20] == PointStatus.MEASURED)
    # the three good rays are kept: the point of cameras 1, 2 and 4 alone
    good = [o.copy() for o in ok]
    good[2][:20] = False
    three, _, _, _ = checked_triangulation(views, xy, good)
    assert np.allclose(tri.points[:20], three.points[:20], atol=1e-9, rtol=0)
    assert np.all(status[20:40] == PointStatus.RAY_GAP)
    assert np.all(status[40:] == PointStatus.MEASURED) and not dropped[40:].any()
    assert gate >= 2e-3
    assert status_counts(status) == {"RAY_GAP": 20}
    ok[0][50:55] = ok[1][50:55] = ok[3][50:55] = False  # one camera left: not a point
    _, status, _, _ = checked_triangulation(views, xy, ok)
    assert np.all(status[50:55] == PointStatus.NOT_MATCHED)


def test_neighbour_outliers_find_a_wrong_point_in_a_smooth_field():
    rows, cols = 30, 40
    rr, cc = np.mgrid[0:rows, 0:cols]
    field = 0.2 + 0.01 * np.sin(2 * np.pi * cc / cols) + 0.002 * rr  # periodic around
    rng = np.random.default_rng(1)
    vals = (field + rng.normal(0, 2e-4, field.shape)).reshape(-1, 1)
    vals[5 * cols + 0] += 0.02  # next to the seam (column 0)
    vals[17 * cols + 22] -= 0.01
    index = np.arange(rows * cols)
    valid = np.ones(rows * cols, bool)
    valid[100:110] = False
    odd = neighbour_outliers(vals, (rows, cols), index, valid, floor=2e-3)
    assert set(np.flatnonzero(odd)) == {5 * cols, 17 * cols + 22}
    # nothing departs by more than the floor: no point rejected
    assert not neighbour_outliers(vals, (rows, cols), index, valid, floor=0.05).any()


def test_coverage_names_the_gaps_in_turn_order():
    cols, rows = 36, 5
    theta = np.tile(-math.pi + (np.arange(cols) + 0.5) * 2 * math.pi / cols, rows)
    column = np.tile(np.arange(cols), rows)
    valid = np.ones(cols * rows, bool)
    assert coverage(theta, valid, column, cols) == {"covered_fraction": 1.0, "columns": 36,
                                                    "gaps_deg": []}
    valid[np.isin(column, [0, 1, 35])] = False  # a gap across theta = +-180 deg
    valid[(column == 10) & (np.arange(cols * rows) < 2 * cols)] = False  # 2 of 5: covered
    valid[column == 20] = False
    cov = coverage(theta, valid, column, cols)
    assert cov["covered_fraction"] == pytest.approx(32 / 36)
    assert cov["gaps_deg"] == [[25.0, 25.0], [175.0, -165.0]]


def test_the_chart_mesh_closes_around_the_turn_with_outward_normals():
    rows, cols, r = 6, 24, 1.0
    th = -math.pi + np.arange(cols) * 2 * math.pi / cols
    z = np.arange(rows) * 0.2
    T, Z = np.meshgrid(th, z)
    pts = np.column_stack([r * np.cos(T.ravel()), r * np.sin(T.ravel()), Z.ravel()])
    index = np.arange(rows * cols)
    tri = grid_triangles((rows, cols), index, np.ones(rows * cols, bool))
    assert len(tri) == 2 * (rows - 1) * cols  # the seam quads included
    assert len(lattice_triangles((rows, cols))) == 2 * (rows - 1) * (cols - 1)
    p = pts[tri]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    radial = p.mean(axis=1) * [1, 1, 0]
    assert np.all(np.einsum("ij,ij->i", n, radial) > 0)
    # every edge is shared by two triangles except the two open ends' edges
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    assert np.sum(count == 1) == 2 * cols
