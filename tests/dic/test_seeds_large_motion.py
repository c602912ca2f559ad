"""Large motion through ``correlate``, no user seed: integer shifts 1–15 px, 90° and 170° turns."""

import re

import numpy as np
import pytest
from _speckle_rot import rotation_pair

from panodic.dic.api import correlate
from panodic.dic.grid import grid_points
from panodic.dic.seeds import feature_start
from panodic.dic.settings import DICSettings
from panodic.io import read_image

# DICe's def_k is ref moved by exactly k px (integer resampling, noise-free 8-bit): the solution
# should be exact up to round-off (measured 4e-5 px); 0.01 px is a generous bound
SHIFT_ATOL_PX = 0.01
# rendered (exactly pixel-integrated, noise-free, float) speckle under rigid rotation: first-order
# IC-GN is exact for an affine map; 0.01 px / 1e-4 allow for interpolation error on 3 px speckles
ROT_ATOL_PX = 0.01
ROT_GRAD_ATOL = 1e-4


def test_pixel_shift_found_without_seed(shared_data):
    folder = shared_data("pixel-shift", "images")
    ref = read_image(folder / "ref.tif")
    settings = DICSettings(subset_size_px=31, step_px=40, seed="auto")
    xy = grid_points(ref.shape, 31, 40)
    files = sorted(folder.glob("def_*.tif"), key=lambda p: int(re.findall(r"\d+", p.name)[0]))
    assert len(files) == 15
    for path in files:
        k = int(re.findall(r"\d+", path.name)[0])
        res = correlate(ref, read_image(path), xy, settings=settings)
        # points whose displaced subset stays inside the 512 px image must all be solved
        inside = np.all(xy + k + 15 <= 510, axis=1)  # (the solver keeps a 1 px margin)
        assert res.valid[inside].all(), (path.name, res.status_counts())
        np.testing.assert_allclose(res.u[inside], k, atol=SHIFT_ATOL_PX, err_msg=path.name)
        np.testing.assert_allclose(res.v[inside], k, atol=SHIFT_ATOL_PX, err_msg=path.name)


def _check_rotation(res, xy, A, t):
    true_uv = xy @ A.T + t - xy
    grads = np.array([A[0, 0] - 1, A[0, 1], A[1, 0], A[1, 1] - 1])
    ok = res.valid
    np.testing.assert_allclose(res.u[ok], true_uv[ok, 0], atol=ROT_ATOL_PX)
    np.testing.assert_allclose(res.v[ok], true_uv[ok, 1], atol=ROT_ATOL_PX)
    for name, g in zip(("ux", "uy", "vx", "vy"), grads, strict=True):
        np.testing.assert_allclose(res.param(name)[ok], g, atol=ROT_GRAD_ATOL, err_msg=name)


@pytest.mark.parametrize("angle_deg", [90.0, 170.0])
@pytest.mark.parametrize("seed", ["features", "auto"])
def test_rotation_through_feature_start(angle_deg, seed):
    shape = (256, 256)
    ref, cur, A, t = rotation_pair(shape, angle_deg, shift=(2.4, -1.7))
    # points whose rotated subsets stay inside the image: a disc around the centre
    xy = grid_points(shape, 31, 12)
    c = (np.array(shape[::-1]) - 1) / 2
    xy = xy[np.linalg.norm(xy - c, axis=1) < 90]
    res = correlate(ref, cur, xy, settings=DICSettings(subset_size_px=31, seed=seed))
    assert res.valid.mean() > 0.95, res.status_counts()
    _check_rotation(res, xy, A, t)


def test_rotation_with_feature_guess_field():
    """feature_start at every point gives a guess field that IC-GN refines (as morphing does)."""
    shape = (256, 256)
    ref, cur, A, t = rotation_pair(shape, 170.0)
    xy = grid_points(shape, 31, 16)
    xy = xy[np.linalg.norm(xy - 127.5, axis=1) < 90]
    params, ok = feature_start(ref, cur, xy, 31)
    assert ok.all()
    res = correlate(ref, cur, xy, settings=DICSettings(subset_size_px=31), guess=params)
    assert res.valid.all(), res.status_counts()
    _check_rotation(res, xy, A, t)
