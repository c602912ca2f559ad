"""Merging overlapping point clouds: duplicates collapse, distinct points survive."""

import numpy as np
import pytest

from panodic.errors import InputError
from panodic.optics.rays import RayBundle
from panodic.recon import triangulate_rays
from panodic.recon.merge import merge_point_clouds


def _grid(n=10, step=1.0):
    g = np.arange(n) * step
    x, y = np.meshgrid(g, g)
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])


def test_overlapping_patches_collapse_to_the_union():
    rng = np.random.default_rng(0)
    grid = _grid()  # 100 points, 1 mm apart
    a = grid[:60] + rng.normal(0, 0.01, (60, 3))  # rows 0-5
    b = grid[40:] + rng.normal(0, 0.01, (60, 3))  # rows 4-9: 20 points overlap
    qa, qb = np.full(60, 1.0), np.full(60, 2.0)  # b is better conditioned
    merged = merge_point_clouds([a, b], radius_mm=0.3, quality=[qa, qb])
    assert len(merged) == 100
    assert np.sum(merged.n_merged == 2) == 20 and np.sum(merged.n_merged == 1) == 80
    # every overlap group is anchored on b's point, and keeps it exactly
    dup = merged.n_merged == 2
    assert np.all(merged.source_cloud[dup] == 1)
    np.testing.assert_array_equal(merged.points[dup], b[merged.source_index[dup]])
    # labels map both copies of an overlap point to the same output row
    np.testing.assert_array_equal(merged.labels[0][40:], merged.labels[1][:20])
    assert np.all(merged.spread_mm[dup] < 0.1)  # mm; 0.01 mm noise per coordinate
    assert np.all(merged.spread_mm[~dup] == 0)


def test_mean_mode_averages_the_group():
    a = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    b = np.array([[0.2, 0.0, 0.0]])
    c = np.array([[0.0, 0.4, 0.0]])
    merged = merge_point_clouds([a, b, c], radius_mm=0.5, mode="mean")
    assert len(merged) == 2
    i = merged.labels[0][0]
    np.testing.assert_allclose(merged.points[i], [0.2 / 3, 0.4 / 3, 0.0], atol=1e-15)
    assert merged.n_merged[i] == 3
    np.testing.assert_allclose(merged.spread_mm[i], np.hypot(0.2 / 3, 0.8 / 3), atol=1e-15)
    assert merged.labels[1][0] == merged.labels[2][0] == i


def test_points_of_one_cloud_are_never_merged():
    a = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])  # two grid points closer than the radius
    b = np.array([[0.04, 0.0, 0.0], [0.09, 0.0, 0.0]])
    merged = merge_point_clouds([a, b], radius_mm=0.2, quality=[[3.0, 1.0], [2.0, 2.0]])
    # a[0] (best) takes its nearest b point; a[1] then takes the other: 2 groups of 2
    assert len(merged) == 2 and merged.n_merged.tolist() == [2, 2]
    assert merged.labels[0].tolist() != [merged.labels[0][0]] * 2
    assert len(merge_point_clouds([a], radius_mm=0.2)) == 2
    # without the restriction everything within the radius of the best point collapses
    assert len(merge_point_clouds([a, b], radius_mm=0.2, across_clouds_only=False)) == 1


def test_triangulations_use_valid_points_and_conditioning():
    pts = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [6.0, 0.0, 0.0]])

    def tri(angle_deg, valid):
        a = np.radians(angle_deg)
        d1 = np.tile([1.0, 0.0, 0.0], (3, 1))
        d2 = np.tile([np.cos(a), np.sin(a), 0.0], (3, 1))
        b1 = RayBundle(pts - 10 * d1, d1, np.ones(3, bool))
        b2 = RayBundle(pts + 0.01 - 10 * d2, d2, np.asarray(valid))
        return triangulate_rays([b1, b2])

    narrow = tri(10.0, [True, True, False])  # worse conditioning, point 2 invalid
    wide = tri(80.0, [True, True, True])
    merged = merge_point_clouds([narrow, wide], radius_mm=0.5)
    assert len(merged) == 3
    assert np.all(merged.source_cloud == 1)  # the wide-angle pair wins everywhere
    assert merged.labels[0].tolist()[2] == -1
    np.testing.assert_array_equal(merged.points, wide.points)


def test_empty_and_bad_input():
    merged = merge_point_clouds([np.zeros((0, 3)), np.zeros((0, 3))], radius_mm=1.0)
    assert len(merged) == 0 and merged.points.shape == (0, 3)
    assert [lab.shape for lab in merged.labels] == [(0,), (0,)]
    with pytest.raises(InputError):
        merge_point_clouds([np.zeros((2, 3))], radius_mm=0.0)
    with pytest.raises(InputError, match="mode"):
        merge_point_clouds([np.zeros((2, 3))], radius_mm=1.0, mode="median")
    with pytest.raises(InputError):
        merge_point_clouds([], radius_mm=1.0)
    with pytest.raises(InputError, match="quality"):
        merge_point_clouds([np.zeros((2, 3))], radius_mm=1.0, quality=[[1.0]])


def test_grouping_invariants_on_random_clouds():
    rng = np.random.default_rng(1)
    base = rng.uniform(0, 20, (400, 3))
    clouds = [base[rng.random(400) < 0.6] + rng.normal(0, 0.05, (1, 3)) for _ in range(3)]
    clouds = [c + rng.normal(0, 0.05, c.shape) for c in clouds]
    quality = [rng.random(len(c)) for c in clouds]
    radius = 0.3
    m = merge_point_clouds(clouds, radius_mm=radius, quality=quality)
    members = {}
    for k, lab in enumerate(m.labels):
        for i, g in enumerate(lab):
            members.setdefault(g, []).append((k, i))
    assert sorted(members) == list(range(len(m)))
    assert sum(len(v) for v in members.values()) == sum(len(c) for c in clouds)
    for g, mem in members.items():
        ks = [k for k, _ in mem]
        assert len(ks) == len(set(ks))  # at most one point per cloud
        anchor = clouds[m.source_cloud[g]][m.source_index[g]]
        np.testing.assert_array_equal(m.points[g], anchor)  # "best" keeps the anchor
        q = [quality[k][i] for k, i in mem]
        assert quality[m.source_cloud[g]][m.source_index[g]] == max(q)  # anchor is the best
        for k, i in mem:
            assert np.linalg.norm(clouds[k][i] - anchor) <= radius
    # two anchors of different clouds closer than the radius: one's cloud slot was already taken
    for g in range(len(m)):
        for h in range(g + 1, len(m)):
            if m.source_cloud[g] == m.source_cloud[h]:
                continue
            if np.linalg.norm(m.points[g] - m.points[h]) <= radius:
                kg = {k for k, _ in members[g]}
                kh = {k for k, _ in members[h]}
                assert m.source_cloud[h] in kg or m.source_cloud[g] in kh
