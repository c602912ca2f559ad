"""Image-based ROI helpers (panodic.dic.roi): contrast map, threshold, clean-up, subset erosion."""

import cv2
import numpy as np
import pytest

from panodic.dic.roi import (
    erode_for_subsets,
    fill_small_holes,
    keep_large_components,
    local_contrast,
    otsu_threshold,
    texture_region,
)
from panodic.errors import DegenerateInputError, InputError


def speckled_disk(shape=(160, 200), centre=(100.0, 80.0), radius=50.0, seed=0, noise=1.0):
    """uint8 image: a speckled disk on a flat dark background, and the true disk mask."""
    rng = np.random.default_rng(seed)
    rows, cols = np.indices(shape)
    truth = np.hypot(cols - centre[0], rows - centre[1]) <= radius
    speckle = cv2.GaussianBlur(rng.random(shape), (0, 0), 1.2)
    speckle = (speckle - speckle.min()) / np.ptp(speckle)
    img = np.where(truth, 40.0 + 200.0 * speckle, 12.0) + rng.normal(0, noise, shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), truth


def test_local_contrast_of_a_flat_image_is_zero_and_of_a_step_is_half_the_step():
    flat = np.full((40, 40), 0.3)
    np.testing.assert_allclose(local_contrast(flat, 5), 0.0, atol=1e-7)
    step = np.zeros((40, 40))
    step[:, 20:] = 1.0
    # 5x5 window centred between the halves (3 of 5 columns bright): sqrt(p (1 - p)), p = 0.6
    assert local_contrast(step, 5)[20, 20] == pytest.approx(np.sqrt(0.24), abs=1e-9)
    with pytest.raises(InputError, match="window_px"):
        local_contrast(flat, 1)


def test_otsu_splits_two_modes_between_them():
    rng = np.random.default_rng(1)
    v = np.concatenate([rng.normal(0.0, 0.1, 5000), rng.normal(3.0, 0.1, 2000)])
    t = otsu_threshold(v)
    assert 0.5 < t < 2.5  # well between the modes (each 0.1 wide, 3 apart)
    with pytest.raises(DegenerateInputError, match="constant"):
        otsu_threshold(np.ones(10))


def test_texture_region_finds_a_speckled_disk_to_one_pixel():
    img, truth = speckled_disk()
    region = texture_region(img, window_px=7)
    # tolerance 1.5 px: the window's reach is removed by a disk erosion of (7 - 1) / 2 px,
    # leaving the pixel discretisation and the speckle's random dark spots at the edge
    dist_out = cv2.distanceTransform((~truth).astype(np.uint8), cv2.DIST_L2, 5)
    dist_in = cv2.distanceTransform(truth.astype(np.uint8), cv2.DIST_L2, 5)
    assert dist_out[region].max() <= 1.5
    assert dist_in[truth & ~region].max(initial=0) <= 1.5
    # mean edge error (mismatched pixels per perimeter pixel) below 1 px
    assert (region ^ truth).sum() / (2 * np.pi * 50.0) < 1.0


def test_subset_centred_in_the_eroded_mask_lies_in_the_region():
    rng = np.random.default_rng(2)
    blob = cv2.GaussianBlur(rng.random((90, 110)), (0, 0), 6.0)
    region = blob > np.percentile(blob, 40)
    region[:, :3] = True  # touching the border: subsets must also stay inside the image
    for s in (1, 7, 11):
        mask = erode_for_subsets(region, s)
        h = s // 2
        padded = np.pad(region, h, constant_values=False)
        rows, cols = np.nonzero(mask)
        for r, c in zip(rows, cols, strict=True):  # brute force: every pixel of the subset
            assert padded[r:r + s, c:c + s].all()
        # and the erosion is the largest such mask: every subset-contained centre is kept
        from scipy.ndimage import binary_erosion

        ref = binary_erosion(padded, np.ones((s, s), bool))[h:h + 90, h:h + 110]
        assert np.array_equal(mask, ref)


def test_small_holes_are_filled_but_an_annulus_keeps_its_centre():
    rows, cols = np.indices((100, 100))
    r = np.hypot(cols - 50, rows - 50)
    ring = (r > 15) & (r < 40)
    pitted = ring.copy()
    pitted[50, 25:28] = False  # a 3 px pit inside the ring
    out = fill_small_holes(pitted, 50)
    assert np.array_equal(out, ring)  # the pit is filled, the 700 px centre is not
    two = ring.copy()
    two[2:6, 2:6] = True  # a 16 px speck
    assert np.array_equal(keep_large_components(two, 100), ring)
    assert np.array_equal(keep_large_components(two, 1, max_count=1), ring)


def test_image_without_smooth_background_is_refused():
    rng = np.random.default_rng(3)
    img = (cv2.GaussianBlur(rng.random((80, 80)), (0, 0), 1.2) * 255).astype(np.uint8)
    with pytest.raises(DegenerateInputError, match="no smooth background"):
        texture_region(img)
    with pytest.raises(DegenerateInputError, match="constant"):
        texture_region(np.zeros((50, 50), np.uint8))
