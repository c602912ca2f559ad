"""correlate(): input validation, statuses, guesses, image types."""

import numpy as np
import pytest
from _speckle import Speckle, render

from panodic.dic import DICSettings, Status, SubsetResult, correlate, grid_points
from panodic.errors import ConfigError, InputError

SHAPE = (100, 120)
SHIFT = (0.35, -0.6)


@pytest.fixture(scope="module")
def pair():
    pat = Speckle(SHAPE, seed=4)
    return render(pat, SHAPE, ss=2), render(pat, SHAPE, lambda x, y: (SHIFT[0] + 0 * x,
                                                                      SHIFT[1] + 0 * y), ss=2)


def test_different_image_sizes(pair):
    f, g = pair
    with pytest.raises(InputError, match="same size"):
        correlate(f, g[:-1])


def test_subset_larger_than_image():
    img = np.random.default_rng(0).random((20, 40))
    with pytest.raises(InputError, match="larger than"):
        correlate(img, img, settings=DICSettings(subset_size_px=31))


def test_empty_roi(pair):
    f, g = pair
    with pytest.raises(InputError, match="ROI mask is empty"):
        correlate(f, g, roi=np.zeros(SHAPE, bool))
    with pytest.raises(InputError, match="mask"):
        correlate(f, g, roi=np.ones((3, 3), bool))


def test_bad_settings_and_guess(pair):
    f, g = pair
    with pytest.raises(ConfigError, match="odd"):
        DICSettings(subset_size_px=30)
    with pytest.raises(ConfigError, match="order"):
        DICSettings(order=3)
    with pytest.raises(InputError, match="guess"):
        correlate(f, g, [[50.0, 50.0]], guess=np.zeros((2, 2)))
    with pytest.raises(InputError, match="numeric"):
        correlate(np.array([["a"]]), g)


def test_explicit_points_and_guesses_of_every_shape(pair):
    f, g = pair
    pts = np.array([[40.0, 40.0], [60.0, 50.0], [80.5, 55.25]])
    for guess in ([0.3, -0.5], np.tile([0.3, 0, 0, -0.5, 0, 0], (3, 1)), np.zeros((3, 12))):
        for order in (1, 2):
            r = correlate(f, g, pts, settings=DICSettings(order=order, subset_size_px=21),
                          guess=np.asarray(guess) + 0.0)
            assert isinstance(r, SubsetResult) and r.params.shape == (3, 6 * order)
            assert np.all(r.valid), r.status_counts()
            np.testing.assert_allclose(r.displaced_xy, pts + SHIFT, atol=2e-3)  # px


def test_status_reasons_instead_of_errors(pair):
    f, g = pair
    roi = np.zeros(SHAPE, bool)
    roi[:, :60] = True
    pts = np.array([[20.0, 30.0], [2.0, 50.0], [90.0, 50.0], [np.nan, 3.0], [50.0, 50.0]])
    g2 = g.copy()
    g2[35:65, 35:65] = 100.0  # a flat occluder over the last point's subset
    r = correlate(f, g2, pts, settings=DICSettings(subset_size_px=21), roi=roi, guess=SHIFT)
    assert list(r.status[:4]) == [Status.CONVERGED, Status.OUT_OF_BOUNDS, Status.OUTSIDE_ROI,
                                  Status.OUT_OF_BOUNDS]
    assert r.status[4] in (Status.DIVERGED, Status.LOW_ZNCC, Status.MAX_ITERATIONS)
    r = correlate(f, g, [[40.0, 40.0], [60.0, 50.0]], settings=DICSettings(subset_size_px=21),
                  guess=[[np.nan, 0.0], [0.35, -0.6]])
    assert list(r.status) == [Status.NO_START, Status.CONVERGED]
    flat = np.full(SHAPE, 7.0)
    r = correlate(flat, flat, [[50.0, 50.0]], settings=DICSettings(subset_size_px=21), guess=SHIFT)
    assert r.status[0] == Status.LOW_TEXTURE


def test_grid_points_and_roi():
    pts = grid_points((100, 120), 31, 10)
    # subsets keep 3 px from the edges
    assert pts[:, 0].min() >= 18 and pts[:, 0].max() <= 101 and pts[:, 1].max() <= 81
    assert np.all(np.diff(np.unique(pts[:, 0])) == 10)
    roi = np.zeros((100, 120), bool)
    roi[10:60, 10:70] = True
    inside = grid_points((100, 120), 31, 10, roi=roi, roi_fraction=1.0)
    assert len(inside) and np.all(inside[:, 0] - 15 >= 10) and np.all(inside[:, 1] + 15 < 60)


def test_uint8_and_colour_images(pair):
    f, g = pair
    f8 = np.clip(f, 0, 255).astype(np.uint8)
    g8 = np.clip(g, 0, 255).astype(np.uint8)
    colour = np.repeat(g8[:, :, None], 3, axis=2)
    r = correlate(f8, colour, settings=DICSettings(subset_size_px=21, step_px=15))
    ok = r.valid
    assert ok.mean() > 0.9, r.status_counts()
    # 8-bit quantisation + interpolation bias ~0.01 px (METHODS §9)
    assert abs(np.mean(r.u[ok]) - SHIFT[0]) < 0.01 and abs(np.mean(r.v[ok]) - SHIFT[1]) < 0.01
