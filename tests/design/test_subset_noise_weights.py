"""The IC-GN noise model for the zero-order shape function and Gaussian subset weighting."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "dic"))
from _speckle import Speckle, render  # noqa: E402

from panodic.design.subset_noise import point_noise  # noqa: E402
from panodic.dic import DICSettings, correlate, grid_points  # noqa: E402
from panodic.errors import ConfigError  # noqa: E402


@pytest.mark.parametrize("order,weight", [(0, None), (0, 5.0), (1, 5.0), (2, 5.0)])
def test_model_matches_the_engine(order, weight):
    # engine SD over 8 noise realisations of a zero-motion pair (σ = 3 grey, 21 px subsets, 36
    # points) against the model: within 20 % (the SD of an 8-sample SD is ~25 % per point,
    # ~5 % pooled; measured 1.04–1.17)
    shape, sigma = (200, 200), 3.0
    clean = render(Speckle(shape, seed=5), shape)
    xy = grid_points(shape, 21, 20)
    xy = xy[np.all((xy > 25) & (xy < 175), axis=1)]
    rng = np.random.default_rng(6)
    st = DICSettings(subset_size_px=21, order=order, weight_sigma_px=weight)
    us = []
    for _ in range(8):
        f = clean + rng.normal(0, sigma, shape)
        g = clean + rng.normal(0, sigma, shape)
        r = correlate(f, g, xy, settings=st, guess=np.zeros(2))
        assert r.valid.all() and r.order == order
        us.append(r.u)
    meas = np.std(us, axis=0)
    pred, _ = point_noise(clean + rng.normal(0, sigma, shape), xy, 21, sigma, order=order,
                          weight_sigma_px=weight)
    ratio = np.sqrt(np.mean(pred**2) / np.mean(meas**2))
    assert ratio == pytest.approx(1.0, abs=0.2)


def test_weighting_trades_noise_and_is_validated():
    # a Gaussian window narrows the subset: the predicted noise rises (no free lunch)
    shape, sigma = (120, 120), 2.0
    img = render(Speckle(shape, seed=2), shape)
    xy = np.array([[60.0, 60.0]])
    uniform, _ = point_noise(img, xy, 31, sigma)
    narrow, _ = point_noise(img, xy, 31, sigma, weight_sigma_px=5.0)
    assert narrow[0] > 1.3 * uniform[0]
    for bad in (0.0, -2.0, "7"):
        with pytest.raises(ConfigError, match="weight_sigma_px"):
            DICSettings(weight_sigma_px=bad)
    with pytest.raises(ConfigError, match="order"):
        DICSettings(order=3)
