"""Propagation in regions + waves, the lattice neighbour graph, and subsets at the image edge."""

import numpy as np
import pytest
from _speckle import Speckle, render

from panodic.dic import DICSettings, Status, correlate, grid_points, icgn
from panodic.dic.grid import neighbour_graph
from panodic.dic.interpolation import SplineImage
from panodic.dic.propagate import propagate

SHAPE = (160, 200)
SHIFT = (0.37, -0.61)
#: noise-free rendered speckle, 21 px subsets, uniform shift: IC-GN errors are ~1e-3 px
#: (interpolation bias); 0.01 px fails any wrong start or wrong sum
ATOL_PX = 0.01


@pytest.fixture(scope="module")
def images():
    pat = Speckle(SHAPE, seed=4)
    f = render(pat, SHAPE, ss=2)
    g = render(pat, SHAPE, lambda x, y: (SHIFT[0] + 0 * x, SHIFT[1] + 0 * y), ss=2)
    # a flat vertical band (no texture) in both images cuts the point set in two
    f[:, 95:125] = 60.0
    g[:, 95:125] = 60.0
    return f, g


def test_brute_force_lattice_graph_equals_neighbour_graph():
    xy = grid_points((120, 150), 11, 7)
    rng = np.random.default_rng(3)
    keep = rng.random(len(xy)) > 0.2  # ROI holes
    pts = xy[keep]
    indptr, idx = neighbour_graph(pts)
    for i, p in enumerate(pts):
        d = np.abs(pts - p)
        want = np.flatnonzero(((d[:, 0] == 7) & (d[:, 1] == 0)) | ((d[:, 0] == 0) & (d[:, 1] == 7)))
        np.testing.assert_array_equal(idx[indptr[i]:indptr[i + 1]], want)


def test_points_cut_off_from_the_only_seed_are_reached(images):
    f, g = images
    st = DICSettings(subset_size_px=21, step_px=6)
    R = SplineImage.from_image(f, st.spline_degree)
    C = SplineImage.from_image(g, st.spline_degree, gradients=False)
    xy = grid_points(f.shape, st.subset_size_px, st.step_px)
    active = np.ones(len(xy), bool)
    seed = np.array([int(np.argmin(np.hypot(xy[:, 0] - 40, xy[:, 1] - 80)))])
    seed_out = icgn.solve(R, C, xy[seed], np.array([[0.0, -1.0]]), st)
    assert seed_out.status[0] == Status.CONVERGED
    out = propagate(R, C, xy, st, active, seed, seed_out)
    # subsets 6 px clear of the band (the spline of the grey-level step rings over a few px)
    textured = (xy[:, 0] + st.half_px < 95 - 6) | (xy[:, 0] - st.half_px >= 125 + 6)
    right = xy[:, 0] - st.half_px >= 125  # only reachable by the island step across the band
    assert right.sum() > 20
    ok = out.status == Status.CONVERGED
    # edge subsets that the shift pushes out of the image are OUT_OF_BOUNDS, nothing else fails
    solvable = textured & (out.status != Status.OUT_OF_BOUNDS)
    assert solvable.sum() > 0.9 * textured.sum()
    assert ok[solvable].all(), np.bincount(out.status[solvable])
    assert ok[right].mean() > 0.9
    m = st.n_params // 2
    good = ok & textured  # subsets half in the flat band may converge anywhere along it
    assert np.abs(out.params[good, 0] - SHIFT[0]).max() < ATOL_PX
    assert np.abs(out.params[good, m] - SHIFT[1]).max() < ATOL_PX
    # the whole correlate() path agrees with a start at the true shift everywhere it converges
    auto = correlate(f, g, xy, settings=st)
    ref = correlate(f, g, xy, settings=st, guess=np.tile(SHIFT, (len(xy), 1)))
    both = auto.valid & ref.valid
    assert both[textured].mean() > 0.9
    # same optimum from different starts: they differ by the last increment (< 1e-3 px)
    assert np.abs(auto.u[both] - ref.u[both]).max() < 1e-3


@pytest.mark.parametrize("subset", [21, 23, 31])
def test_subsets_at_the_last_allowed_column_and_off_grid(images, subset):
    # 23 and 31 px rows run padded to 24 / 32 samples: the extra samples read past the subset
    # (inside the image row or workspace) and must not change the sums
    f, g = images
    st = DICSettings(subset_size_px=subset)
    h = st.half_px
    cols = f.shape[1]
    x_last = cols - 1 - 3 - h - 1  # current subset shifted +0.37 px must stay inside
    pts = np.array([[x_last, 60.0], [x_last - 0.25, 70.3], [3.0 + h + 1, 80.0],
                    [3.0 + h + 1.4, 90.6]])
    r = correlate(f, g, pts, settings=st, guess=np.tile(SHIFT, (len(pts), 1)))
    assert r.valid.all(), r.status
    assert np.abs(r.u - SHIFT[0]).max() < ATOL_PX and np.abs(r.v - SHIFT[1]).max() < ATOL_PX
