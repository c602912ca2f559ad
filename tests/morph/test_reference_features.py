"""SIFT reference features computed once and reused: the same matches and MIM fields as without.

Every comparison here is exact (``array_equal``): the exact float32 brute-force matcher and the
cached reference features change which code runs, not one bit of the result.
"""

import pickle

import cv2
import numpy as np
import pytest
from _warped import SmoothMap, render

from panodic.dic import DICSettings, grid_points
from panodic.errors import InputError
from panodic.morph.matching import (
    Features,
    _nearest_exact,
    _nearest_opencv,
    match_features,
    sift_features,
    sift_matches,
)
from panodic.morph.mim import MorphSettings, match_image, match_views, reference_features

SHAPE = (400, 400)


@pytest.fixture(scope="module")
def images():
    ref = render(SHAPE)
    return ref, render(SHAPE, SmoothMap()), render(SHAPE, SmoothMap(rot_deg=-3.0, shift=(-4, 2)))


def _roi():
    roi = np.zeros(SHAPE, bool)
    roi[30:370, 30:370] = True
    return roi


def _settings(**kw):
    dic = DICSettings(subset_size_px=31, order=2, reverse_check_px=0.1, zncc_min=0.9, seed="none")
    return MorphSettings(dic=dic, control_points=(6, 6), **kw)


def _opencv_sift_matches(ref, tar, mask, ratio=0.8):
    """The matcher as it was: detection in both images, BFMatcher knn + match, ratio, mutual."""
    sift = cv2.SIFT_create()
    m = mask.astype(np.uint8)
    from panodic.morph.matching import to_uint8

    kp_r, des_r = sift.detectAndCompute(to_uint8(ref, m), m)
    kp_t, des_t = sift.detectAndCompute(to_uint8(tar, None), None)
    bf = cv2.BFMatcher(cv2.NORM_L2)
    back = {b.queryIdx: b.trainIdx for b in bf.match(des_t, des_r)}
    out = [(kp_r[a.queryIdx].pt, kp_t[a.trainIdx].pt, a.distance / max(b.distance, 1e-12))
           for a, b in bf.knnMatch(des_r, des_t, k=2)
           if a.distance < ratio * b.distance and back[a.trainIdx] == a.queryIdx]
    return (np.array([o[0] for o in out]), np.array([o[1] for o in out]),
            np.array([o[2] for o in out]))


def test_exact_matcher_equals_opencv_bfmatcher_on_sift(images):
    ref, tar, _ = images
    xy_r, xy_t, ratio = _opencv_sift_matches(ref, tar, _roi())
    m = sift_matches(ref, tar, mask_reference=_roi())
    assert len(m) > 100
    assert np.array_equal(m.xy_reference, xy_r)
    assert np.array_equal(m.xy_target, xy_t)
    assert np.array_equal(m.ratio, ratio)


def test_exact_matcher_breaks_ties_like_opencv():
    # integer descriptors with many exact duplicates and equal distances: indices must agree
    rng = np.random.default_rng(5)
    base = rng.integers(0, 4, (40, 128)).astype(np.float32)
    des_r = base[rng.integers(0, 40, 600)]
    des_t = base[rng.integers(0, 40, 700)]
    des_t[::3] += rng.integers(0, 2, des_t[::3].shape)
    for got, want in zip(_nearest_exact(des_r, des_t), _nearest_opencv(des_r, des_t),
                         strict=True):
        assert np.array_equal(got, want)


def test_non_integer_descriptors_use_the_opencv_matcher():
    rng = np.random.default_rng(2)
    a = Features(rng.uniform(0, 99, (50, 2)), rng.random((50, 128)).astype(np.float32))
    b = Features(rng.uniform(0, 99, (60, 2)), rng.random((60, 128)).astype(np.float32))
    i0, _, d0, d1, back = _nearest_opencv(a.descriptors, b.descriptors)
    m = match_features(a, b, ratio=0.95)
    q = np.flatnonzero((d0.astype(float) < 0.95 * d1.astype(float)) & (back[i0] == np.arange(50)))
    assert np.array_equal(m.xy_reference, a.xy[q])


def test_reference_features_give_identical_matches(images):
    ref, tar, _ = images
    feats = sift_features(ref, _roi())
    a = sift_matches(ref, tar, mask_reference=_roi())
    b = sift_matches(None, tar, reference_features=feats)
    assert np.array_equal(a.xy_reference, b.xy_reference)
    assert np.array_equal(a.xy_target, b.xy_target)
    assert np.array_equal(a.ratio, b.ratio)


def test_features_pickle_losslessly_and_small(images):
    rf = reference_features(images[0], roi=_roi(), settings=_settings())
    blob = pickle.dumps(rf)
    back = pickle.loads(blob)
    assert back.features.descriptors.dtype == np.float32
    assert np.array_equal(back.features.descriptors, rf.features.descriptors)
    assert np.array_equal(back.features.xy, rf.features.xy)
    assert back.fingerprint == rf.fingerprint
    assert len(blob) < 0.4 * rf.features.descriptors.nbytes  # uint8 descriptors, not float32


@pytest.mark.parametrize("width", [1700, 250])  # full resolution and SIFT on a 2x reduced image
def test_match_image_with_cached_features_is_identical(images, width):
    ref, tar, _ = images
    roi = _roi()
    pts = grid_points(SHAPE, 31, 16, roi=roi)
    pts = pts[np.all((SmoothMap()(pts) > 24) & (SmoothMap()(pts) < SHAPE[0] - 25), axis=1)]
    s = _settings(sift_max_width_px=width)
    rf = reference_features(ref, roi=roi, settings=s)
    assert rf.factor == (1 if width >= SHAPE[1] else 2)
    plain = match_image(ref, tar, pts, roi=roi, settings=s)
    cached = match_image(ref, tar, pts, roi=roi, settings=s,
                         reference_features=pickle.loads(pickle.dumps(rf)))
    assert plain.valid.mean() > 0.9
    assert np.array_equal(plain.xy_target, cached.xy_target, equal_nan=True)
    assert np.array_equal(plain.status, cached.status)
    assert np.array_equal(plain.field.coef, cached.field.coef, equal_nan=True)
    assert plain.sift_matches == cached.sift_matches


def test_match_views_shares_the_features_and_matches_each_target(images):
    ref, tar1, tar2 = images
    roi = _roi()
    pts = grid_points(SHAPE, 31, 24, roi=roi)
    s = _settings()
    views = match_views(ref, [tar1, tar2], pts, roi=roi, settings=s)
    for tar, got in zip([tar1, tar2], views, strict=True):
        want = match_image(ref, tar, pts, roi=roi, settings=s)
        assert np.array_equal(want.xy_target, got.xy_target, equal_nan=True)


def test_features_of_another_reference_are_refused(images):
    ref, tar, _ = images
    roi = _roi()
    pts = grid_points(SHAPE, 31, 40, roi=roi)
    rf = reference_features(ref, roi=roi, settings=_settings())
    with pytest.raises(InputError, match="another reference image"):
        match_image(tar, ref, pts, roi=roi, settings=_settings(), reference_features=rf)
    smaller = roi.copy()
    smaller[:60] = False
    with pytest.raises(InputError, match="recompute them"):
        match_image(ref, tar, pts, roi=smaller, settings=_settings(), reference_features=rf)
    with pytest.raises(InputError, match="another reference image"):
        match_image(ref, tar, pts, roi=roi, settings=_settings(sift_max_features=500),
                    reference_features=rf)
