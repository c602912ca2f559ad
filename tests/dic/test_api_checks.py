"""correlate(): automatic start, propagation, reverse check, ZNCC threshold, large rotation."""

import numpy as np
import pytest
from _speckle import Speckle, render

from panodic.dic import DICSettings, Status, correlate, grid_points
from panodic.dic.grid import neighbour_graph

SHAPE = (140, 160)


@pytest.fixture(scope="module")
def pattern():
    return Speckle(SHAPE, seed=9)


def _field(x, y):
    return 2.3 + 0.01 * (x - 80) + 0.3 * np.sin(y / 25.0), -1.7 + 0.005 * (y - 70)


def test_propagation_from_automatic_seeds_over_grid_and_scattered_points(pattern):
    f = render(pattern, SHAPE, ss=2)
    g = render(pattern, SHAPE, _field, ss=2)
    st = DICSettings(subset_size_px=21, step_px=7)
    r = correlate(f, g, settings=st)
    ok = r.valid
    inside = r.status != Status.OUT_OF_BOUNDS  # a 2.3 px shift pushes edge subsets out
    assert inside.mean() > 0.85 and ok[inside].all(), r.status_counts()
    u, v = _field(r.xy[:, 0], r.xy[:, 1])
    # smooth non-affine field, first order, 21 px: the model error ½ u'' ⟨η²⟩ reaches ~0.01 px
    # (u'' = 0.3 / 25² px⁻¹, ⟨η²⟩ ≈ h²/3 weighted by the gradient energy)
    ATOL_PX = 0.02
    assert np.abs(r.u[ok] - u[ok]).max() < ATOL_PX and np.abs(r.v[ok] - v[ok]).max() < ATOL_PX
    rng = np.random.default_rng(1)
    pts = rng.uniform([15, 15], [145, 125], (150, 2))
    r2 = correlate(f, g, pts, settings=st)
    assert r2.valid[r2.status != Status.OUT_OF_BOUNDS].all(), r2.status_counts()
    u, v = _field(pts[:, 0], pts[:, 1])
    assert np.abs(r2.u[r2.valid] - u[r2.valid]).max() < ATOL_PX


def test_neighbour_graph_on_lattice_with_roi_holes():
    xy = grid_points((100, 100), 11, 10)
    keep = np.ones(len(xy), bool)
    keep[[3, 17, 40]] = False
    indptr, idx = neighbour_graph(xy[keep])
    pts = xy[keep]
    d = np.linalg.norm(pts[np.repeat(np.arange(len(pts)), np.diff(indptr))] - pts[idx], axis=1)
    np.testing.assert_allclose(d, 10.0)  # only 4-neighbours on the lattice
    assert np.diff(indptr).max() == 4


def test_reverse_check_flags_an_occluded_region(pattern):
    f = render(pattern, SHAPE, ss=2)
    g = render(pattern, SHAPE, lambda x, y: (0.4 + 0 * x, -0.3 + 0 * y), ss=2)
    # a different speckle pattern pasted over a square: forward IC-GN may still "converge" there
    other = render(Speckle(SHAPE, seed=99), SHAPE, ss=2)
    g[50:100, 60:110] = other[50:100, 60:110]
    st = DICSettings(subset_size_px=21, step_px=6, reverse_check_px=0.05, zncc_min=-1.0)
    r = correlate(f, g, settings=st, guess=[0.4, -0.3])
    unchecked = correlate(f, g, settings=DICSettings(subset_size_px=21, step_px=6, zncc_min=-1.0),
                          guess=[0.4, -0.3])
    x, y = r.xy[:, 0], r.xy[:, 1]
    clean = (np.maximum(np.abs(x - 85) - 25, np.abs(y - 75) - 25) > 11) & (
        r.status != Status.OUT_OF_BOUNDS)
    inside = (np.abs(x - 85) < 14) & (np.abs(y - 75) < 14)  # subsets fully in the pasted square
    assert np.all(r.valid[clean]), r.status_counts()
    assert np.all(~r.valid[inside])
    fooled = inside & unchecked.valid  # forward IC-GN "converged" on the wrong pattern
    assert fooled.sum() >= 1
    assert np.all(r.status[fooled] == Status.REVERSE_CHECK_FAILED)
    np.testing.assert_allclose(r.u[clean], 0.4, atol=2e-3)


def test_zncc_threshold_gives_low_zncc(pattern):
    f = render(pattern, SHAPE, ss=2)
    g = render(pattern, SHAPE, lambda x, y: (0.2 + 0 * x, 0 * y), ss=2, noise_sd=25.0, seed=3)
    r = correlate(f, g, [[80.0, 70.0]], settings=DICSettings(zncc_min=0.99), guess=[0.2, 0.0])
    assert r.status[0] == Status.LOW_ZNCC and 0.5 < r.zncc[0] < 0.99
    r = correlate(f, g, [[80.0, 70.0]], settings=DICSettings(zncc_min=0.5), guess=[0.2, 0.0])
    assert r.status[0] == Status.CONVERGED


@pytest.mark.parametrize("angle_deg", [90.0, 170.0])
def test_large_rotation_through_the_feature_start(angle_deg):
    from _speckle_rot import rotation_pair

    f, g, A, t = rotation_pair((200, 200), angle_deg=angle_deg, seed=4)
    roi = np.zeros(f.shape, bool)
    yy, xx = np.mgrid[0:200, 0:200]
    roi[(xx - 99.5) ** 2 + (yy - 99.5) ** 2 < 80**2] = True  # stays inside the rotated frame
    r = correlate(f, g, settings=DICSettings(subset_size_px=31, step_px=12), roi=roi)
    assert r.valid.mean() > 0.95, r.status_counts()
    want = r.xy @ A.T + t
    np.testing.assert_allclose(r.displaced_xy[r.valid], want[r.valid], atol=0.01)  # px
    np.testing.assert_allclose(r.param("ux")[r.valid], A[0, 0] - 1, atol=1e-3)
