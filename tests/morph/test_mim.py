"""MIM on rendered speckle under a smooth non-affine field, with and without gross SIFT outliers."""

import numpy as np
import pytest
from _warped import SmoothMap, render

from panodic.dic import DICSettings, grid_points
from panodic.errors import DegenerateInputError
from panodic.morph.matching import Matches, sift_matches
from panodic.morph.mim import MorphSettings, match_image

SHAPE = (400, 400)
# Correspondence error bound of the issue: 0.02 px RMS (noise-free 8 % strain field, 31 px subsets).
RMS_PX = 0.02


@pytest.fixture(scope="module")
def pair():
    phi = SmoothMap()
    return phi, render(SHAPE), render(SHAPE, phi)


def _settings():
    return MorphSettings(
        dic=DICSettings(
            subset_size_px=31, order=2, reverse_check_px=0.1, zncc_min=0.9, seed="none"
        ),
        control_points=(6, 6),
    )


def _grid():
    """Reference ROI and grid points whose target subsets lie inside the target image."""
    roi = np.zeros(SHAPE, bool)
    roi[30:370, 30:370] = True
    pts = grid_points(SHAPE, 31, 12, roi=roi)
    inside = np.all((SmoothMap()(pts) > 24) & (SmoothMap()(pts) < SHAPE[0] - 25), axis=1)
    return roi, pts[inside]


def test_mim_recovers_a_smooth_non_affine_field(pair):
    phi, ref, tar = pair
    roi, pts = _grid()
    res = match_image(ref, tar, pts, roi=roi, settings=_settings())
    ok = res.valid
    err = np.linalg.norm(res.xy_target[ok] - phi(pts[ok]), axis=1)
    assert ok.mean() > 0.95
    assert np.sqrt(np.mean(err**2)) <= RMS_PX
    assert res.iterations <= 10
    assert res.diagnostics[-1].rms_residual_px < res.diagnostics[0].rms_residual_px


def test_gross_sift_outliers_are_rejected_and_change_nothing(pair):
    phi, ref, tar = pair
    roi, pts = _grid()
    m = sift_matches(ref, tar, mask_reference=roi)
    rng = np.random.default_rng(3)
    bad = rng.choice(len(m), max(1, len(m) // 20), replace=False)  # 5 % gross outliers
    xy_t = m.xy_target.copy()
    xy_t[bad] += rng.uniform(15, 60, (len(bad), 2)) * rng.choice([-1, 1], (len(bad), 2))
    clean = match_image(ref, tar, pts, roi=roi, settings=_settings(), matches=m)
    dirty = match_image(
        ref, tar, pts, roi=roi, settings=_settings(), matches=Matches(m.xy_reference, xy_t, m.ratio)
    )
    assert dirty.sift_outliers >= len(bad)
    both = clean.valid & dirty.valid
    assert both.mean() > 0.95
    # Same result: the outliers were removed before they could bend the field (0.005 px: DIC
    # converges to the same optimum from two slightly different morphs).
    assert np.max(np.abs(clean.xy_target[both] - dirty.xy_target[both])) < 0.005
    err = np.linalg.norm(dirty.xy_target[dirty.valid] - phi(pts[dirty.valid]), axis=1)
    assert np.sqrt(np.mean(err**2)) <= RMS_PX


def test_no_texture_is_a_clear_error():
    flat = np.full(SHAPE, 120.0)
    roi, pts = _grid()
    with pytest.raises(DegenerateInputError, match="SIFT matches"):
        match_image(flat, flat, pts, roi=roi, settings=_settings())


def test_unrelated_target_gives_no_valid_points(pair):
    _, ref, _ = pair
    other = render(SHAPE, seed=11)  # a different speckle pattern: nothing truly matches
    roi, pts = _grid()
    try:
        res = match_image(ref, other, pts, roi=roi, settings=_settings())
    except DegenerateInputError:
        return  # too few SIFT matches: refused outright, which is also correct
    assert res.valid.mean() < 0.05
