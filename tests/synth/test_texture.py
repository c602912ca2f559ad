"""Textures: determinism, periodicity, model values, dot-grid and checkerboard geometry."""

import math

import numpy as np
import pytest

from panodic.errors import InputError
from panodic.synth.texture import (
    CheckerboardTexture,
    DotGridTexture,
    SpeckleTexture,
    speckle_size_mm,
)


def _reference_speckle(tex, uv):
    """Slow, obvious numpy reference: sum every dot returned by dot_centres near the points."""
    pad = 6 * tex.sigma_mm * (1 + tex.size_jitter)
    dots = tex.dot_centres((uv[:, 0].min() - pad, uv[:, 0].max() + pad),
                           (uv[:, 1].min() - pad, uv[:, 1].max() + pad))
    d2 = ((uv[:, None, :] - dots[None, :, :2]) ** 2).sum(axis=2)
    cut = 4 * tex.sigma_mm * (1 + tex.size_jitter)
    g = np.where(d2 < cut**2, np.exp(-0.5 * d2 / dots[None, :, 2] ** 2), 0.0)
    return tex.bright - tex.contrast * (1 - np.exp(-1.5 * g.sum(axis=1)))


def test_speckle_kernel_matches_numpy_reference():
    tex = SpeckleTexture(0.2, seed=11)
    uv = np.random.default_rng(0).uniform(-1, 1, (500, 2))
    np.testing.assert_allclose(tex.value(uv), _reference_speckle(tex, uv), atol=1e-12)


def test_speckle_is_deterministic_and_seeded():
    uv = np.random.default_rng(1).uniform(-5, 5, (1000, 2))
    a = SpeckleTexture(0.1, seed=3).value(uv)
    assert np.array_equal(a, SpeckleTexture(0.1, seed=3).value(uv))
    assert not np.allclose(a, SpeckleTexture(0.1, seed=4).value(uv))
    assert 0.0 < a.min() and a.max() <= 0.9 + 1e-12


def test_speckle_periodic_in_u():
    tex = SpeckleTexture(0.1, seed=2, period_u_mm=2 * math.pi)
    uv = np.random.default_rng(2).uniform(-5, 5, (1000, 2))
    np.testing.assert_allclose(tex.value(uv), tex.value(uv + [2 * math.pi, 0]), atol=1e-12)


def test_speckle_statistics_follow_density():
    uv = np.random.default_rng(3).uniform(0, 50, (200_000, 2))
    sparse = SpeckleTexture(0.5, density=0.2, size_jitter=0).value(uv)
    dense = SpeckleTexture(0.5, density=0.8, size_jitter=0).value(uv)
    assert sparse.mean() > dense.mean() + 0.1  # more dots -> darker on average
    # the dot count equals area * density / (pi d^2 / 4) (one dot per cell)
    tex = SpeckleTexture(0.5, density=0.5)
    n = len(tex.dot_centres((0, 100), (0, 100)))
    assert abs(n / (1e4 * 0.5 / (math.pi * 0.25 / 4)) - 1) < 0.02


def test_speckle_size_helper_and_errors():
    assert speckle_size_mm(4, 0.18, 0.0014) == pytest.approx(4 * 0.0014 / 0.18)
    with pytest.raises(InputError, match="dot_size_mm"):
        SpeckleTexture(-1.0)
    with pytest.raises(InputError, match="density"):
        SpeckleTexture(0.1, density=0)


def test_dot_grid_centres_and_values():
    tex = DotGridTexture((2.0, 3.0), (4, 3), 1.0, origin_mm=(1.0, 1.0))
    c = tex.centres()
    assert c.shape == (12, 2)
    np.testing.assert_allclose(c[:4, 0], [1, 3, 5, 7])
    assert np.allclose(tex.value(c), tex.bright - tex.contrast)  # dark at every centre
    assert np.allclose(tex.value(c + [0.9, 0.0]), tex.bright)  # bright between dots
    with pytest.raises(InputError, match="dot_diameter_mm"):
        DotGridTexture((1.0, 1.0), (2, 2), 1.5)


def test_checkerboard_corners_and_symmetry():
    tex = CheckerboardTexture(5.0, (4, 3), edge_mm=0.5)
    assert tex.pattern_size == (3, 2)
    corners = tex.inner_corners()
    np.testing.assert_allclose(corners[0], [5, 5])
    mid = 0.5 * (tex.bright + tex.bright - tex.contrast)
    np.testing.assert_allclose(tex.value(corners), mid)  # a saddle at every inner corner
    # point symmetry about a corner: opposite quadrants have the same value
    off = np.array([[0.3, 0.7]])
    assert np.allclose(tex.value(corners[:1] + off), tex.value(corners[:1] - off))
    assert not np.allclose(tex.value(corners[:1] + off), tex.value(corners[:1] + off * [-1, 1]))
    assert tex.value([[2.5, 2.5]])[0] == pytest.approx(tex.bright - tex.contrast)  # square 0 dark
