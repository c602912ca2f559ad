"""Start values: FFT integer search and the feature (SIFT) start, on rendered and real images."""

import re

import numpy as np
import pytest
from _speckle_rot import render, rotation_pair, speckle_centres

from panodic.dic.seeds import (
    SIFT_PT_OFFSET_PX,
    feature_start,
    global_shift,
    integer_search,
    match_features,
)
from panodic.errors import InputError
from panodic.io import read_image

# integer shift of an 8-bit real image, parabolic sub-pixel peak: the peak fit is biased by the
# asymmetric ZNCC surface, a few hundredths of a pixel; a start only needs to be well inside the
# IC-GN convergence basin (~0.5 px)
INT_ATOL_PX = 0.05
# feature start on exact rendered images: SIFT keypoints are good to ~0.02 px; a local affine fit
# over ~40+ matches averages them, so the start is well within 0.05 px and 1e-3 in gradients
FEAT_ATOL_PX = 0.05
FEAT_GRAD_ATOL = 1e-3


def _shifted_pair(shape, shift, seed=3):
    centres, amps = speckle_centres(shape, seed=seed, margin=0.2)
    return render(shape, centres, amps), render(shape, centres + np.asarray(shift), amps)


@pytest.mark.parametrize("shift", [(0.0, 0.0), (3.0, -2.0), (0.4, 0.3), (-11.6, 7.2)])
def test_integer_search_rendered_shift(shift):
    ref, cur = _shifted_pair((160, 200), shift)
    seeds = np.array([[60.0, 60.0], [100.0, 80.0], [140.0, 100.0]])
    uv, score = integer_search(ref, cur, seeds, 31, search_radius_px=15)
    np.testing.assert_allclose(uv, np.broadcast_to(shift, uv.shape), atol=0.25)  # parabola, 0.5 px
    np.testing.assert_array_less(0.9, score)
    uv0, _ = integer_search(ref, cur, seeds, 31, search_radius_px=15, subpixel=False)
    np.testing.assert_array_equal(uv0, np.round(uv0))
    np.testing.assert_allclose(uv0, np.broadcast_to(np.round(shift), uv.shape), atol=1.0)


def test_integer_search_beyond_radius_uses_global_shift():
    shift = (43.0, -37.0)  # larger than the default radius (one subset)
    ref, cur = _shifted_pair((256, 256), shift)
    np.testing.assert_array_equal(global_shift(ref, cur), shift)
    seeds = np.array([[128.0, 128.0], [150.0, 180.0]])
    uv, score = integer_search(ref, cur, seeds, 31)
    np.testing.assert_allclose(uv, np.broadcast_to(shift, uv.shape), atol=0.05)
    np.testing.assert_array_less(0.99, score)
    # a prior centre works too, and a too-small radius without it does not find the shift
    uv2, _ = integer_search(ref, cur, seeds, 31, search_radius_px=5, center_uv=(40, -40))
    np.testing.assert_allclose(uv2, np.broadcast_to(shift, uv.shape), atol=0.05)
    uv3, _ = integer_search(ref, cur, seeds, 31, search_radius_px=5)
    assert np.all(np.abs(uv3 - shift).max(axis=1) > 5)


def test_integer_search_unsolvable_seeds_are_nan():
    ref, cur = _shifted_pair((100, 100), (1.0, 1.0))
    cur_flat = np.full_like(cur, 7.0)
    seeds = np.array([[5.0, 50.0], [50.0, 50.0], [np.nan, 3.0]])
    uv, score = integer_search(ref, cur, seeds, 21, search_radius_px=5)
    assert np.isnan(uv[0]).all() and np.isnan(score[0])  # subset leaves the image
    assert np.isfinite(score[1])
    assert np.isnan(uv[2]).all()
    ref_flat = np.full_like(ref, 3.0)
    uv, score = integer_search(ref_flat, cur, seeds[1:2], 21, search_radius_px=5)
    assert np.isnan(score).all()  # no texture
    uv, score = integer_search(ref, cur_flat, seeds[1:2], 21, search_radius_px=5)
    assert np.isnan(score).all()
    uv, score = integer_search(ref, cur, np.zeros((0, 2)), 21)
    assert uv.shape == (0, 2) and score.shape == (0,)


def test_integer_search_bad_input():
    ref = np.random.default_rng(0).random((50, 60))
    with pytest.raises(InputError, match="same size"):
        integer_search(ref, ref[:, :50], [[20, 20]], 11)
    with pytest.raises(InputError, match="larger than"):
        integer_search(ref, ref, [[20, 20]], 61)
    with pytest.raises(InputError, match="seed_xy"):
        integer_search(ref, ref, [[1, 2, 3]], 11)


def test_pixel_shift_all_found_without_seed(shared_data):
    """DICe pixel-shift set: def_k = ref shifted by k px in x and y, k = 1..15, found unaided."""
    folder = shared_data("pixel-shift", "images")
    ref = read_image(folder / "ref.tif")
    seeds = np.array([[100.0, 100.0], [256.0, 256.0], [400.0, 300.0], [150.0, 420.0]])
    files = sorted(folder.glob("def_*.tif"), key=lambda p: int(re.findall(r"\d+", p.name)[0]))
    assert len(files) == 15
    for path in files:
        k = int(re.findall(r"\d+", path.name)[0])
        uv, score = integer_search(ref, read_image(path), seeds, 31)
        np.testing.assert_allclose(uv, k, atol=INT_ATOL_PX, err_msg=path.name)
        np.testing.assert_array_less(0.95, score)


def test_sift_keypoint_offset_is_corrected():
    """A 180° turn (np.rot90 twice) maps x to W-1-x; raw SIFT points would be 0.5 px off."""
    centres, amps = speckle_centres((150, 170), seed=5, margin=0.1)
    img = render((150, 170), centres, amps)
    ref_xy, cur_xy = match_features(img, np.rot90(img, 2))
    assert len(ref_xy) > 100
    err = cur_xy - (np.array([169.0, 149.0]) - ref_xy)
    assert SIFT_PT_OFFSET_PX == 0.25
    np.testing.assert_array_less(np.abs(np.median(err, axis=0)), 0.05)  # px, vs 0.5 uncorrected


@pytest.mark.parametrize("angle_deg", [90.0, 170.0])
def test_feature_start_large_rotation(angle_deg):
    ref, cur, A, t = rotation_pair((320, 320), angle_deg, shift=(4.3, -2.1))
    seeds = np.array([[160.0, 160.0], [110.0, 130.0], [210.0, 200.0], [140.0, 220.0]])
    params, ok = feature_start(ref, cur, seeds, 31)
    assert ok.all()
    true_uv = seeds @ A.T + t - seeds
    np.testing.assert_allclose(params[:, [0, 3]], true_uv, atol=FEAT_ATOL_PX)
    grads = np.array([A[0, 0] - 1, A[0, 1], A[1, 0], A[1, 1] - 1])
    np.testing.assert_allclose(
        params[:, [1, 2, 4, 5]], np.broadcast_to(grads, (4, 4)), atol=FEAT_GRAD_ATOL
    )
    # the translation search cannot do this: its best ZNCC is poor
    _, score = integer_search(ref, cur, seeds, 31)
    assert np.nanmax(score) < 0.7


def test_feature_start_roi_and_no_features():
    ref, cur, _, _ = rotation_pair((200, 200), 90.0)
    roi = np.zeros(ref.shape, bool)
    roi[:100] = True
    ref_xy, _ = match_features(ref, cur, roi=roi)
    assert len(ref_xy) > 20 and ref_xy[:, 1].max() < 100
    flat = np.full((100, 100), 5.0)
    params, ok = feature_start(flat, flat, [[50.0, 50.0]], 21)
    assert not ok.any() and np.isnan(params).all()
    params, ok = feature_start(ref, cur, np.zeros((0, 2)), 21)
    assert params.shape == (0, 6) and ok.shape == (0,)
    with pytest.raises(InputError, match="sift"):
        feature_start(ref, cur, [[50.0, 50.0]], 21, method="surf")


def test_orb_fallback_finds_rotation():
    ref, cur, A, t = rotation_pair((320, 320), 90.0)
    seeds = np.array([[160.0, 160.0]])
    params, ok = feature_start(ref, cur, seeds, 31, method="orb")
    assert ok.all()
    # ORB keypoints are integer-ish and noisy: a start within 1 px / 0.02 is enough for IC-GN
    np.testing.assert_allclose(params[0, [0, 3]], (seeds @ A.T + t - seeds)[0], atol=1.0)
    np.testing.assert_allclose(params[0, [1, 2, 4, 5]], [-1, -1, 1, -1], atol=0.02)


def test_binned_detection_for_large_images():
    """bin_px=2 (the default above BIN_ABOVE_PX pixels) maps keypoints back to full resolution."""
    ref, cur, A, t = rotation_pair((384, 384), 170.0, shift=(3.3, -1.2))
    seeds = np.array([[192.0, 192.0], [132.0, 232.0]])
    params, ok = feature_start(ref, cur, seeds, 31, matches=match_features(ref, cur, bin_px=2))
    assert ok.all()
    # coarser keypoints: a start within 0.05 px and 2e-3 is still deep inside the IC-GN basin
    np.testing.assert_allclose(params[:, [0, 3]], seeds @ A.T + t - seeds, atol=0.05)
    grads = [A[0, 0] - 1, A[0, 1], A[1, 0], A[1, 1] - 1]
    np.testing.assert_allclose(params[:, [1, 2, 4, 5]], np.broadcast_to(grads, (2, 4)), atol=2e-3)
    with pytest.raises(InputError, match="bin_px"):
        match_features(ref, cur, bin_px=3)
