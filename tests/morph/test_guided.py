"""Field-guided subset DIC on rendered speckle: a smooth non-affine field, a periodic image."""

import numpy as np
import pytest
from _warped import SmoothMap, render

from panodic.dic import DICSettings, Status, grid_points
from panodic.errors import DegenerateInputError, InputError
from panodic.morph.guided import match_guided
from panodic.morph.matching import Matches, sift_matches
from panodic.morph.mim import MorphSettings

SHAPE = (400, 400)
# The same bound as MIM's (test_mim.RMS_PX): 0.02 px RMS, noise-free 8 % strain field, 31 px
# subsets, second-order shape functions.
RMS_PX = 0.02


@pytest.fixture(scope="module")
def pair():
    phi = SmoothMap()
    return phi, render(SHAPE), render(SHAPE, phi)


def _settings(**kw):
    return MorphSettings(dic=DICSettings(subset_size_px=31, order=2, reverse_check_px=0.1,
                                         zncc_min=0.9, seed="none"),
                         control_points=(6, 6), **kw)


def _grid():
    roi = np.zeros(SHAPE, bool)
    roi[30:370, 30:370] = True
    pts = grid_points(SHAPE, 31, 12, roi=roi)
    inside = np.all((SmoothMap()(pts) > 24) & (SmoothMap()(pts) < SHAPE[0] - 25), axis=1)
    return roi, pts[inside]


def test_guided_dic_recovers_a_smooth_non_affine_field(pair):
    phi, ref, tar = pair
    roi, pts = _grid()
    res = match_guided(ref, tar, pts, roi=roi, settings=_settings())
    ok = res.valid
    err = np.linalg.norm(res.xy_target[ok] - phi(pts[ok]), axis=1)
    assert ok.mean() > 0.97
    assert np.sqrt(np.mean(err**2)) <= RMS_PX
    assert np.all(np.isnan(res.xy_target[~ok]))  # a failed point is NaN with its status
    assert np.all(res.status[~ok] != Status.CONVERGED)
    assert 1 <= res.iterations <= 2


def test_gross_start_outliers_change_nothing(pair):
    phi, ref, tar = pair
    roi, pts = _grid()
    m = sift_matches(ref, tar, mask_reference=roi)
    rng = np.random.default_rng(3)
    bad = rng.choice(len(m), max(1, len(m) // 20), replace=False)  # 5 % gross outliers
    xy_t = m.xy_target.copy()
    xy_t[bad] += rng.uniform(15, 60, (len(bad), 2)) * rng.choice([-1, 1], (len(bad), 2))
    clean = match_guided(ref, tar, pts, roi=roi, settings=_settings(), matches=m)
    dirty = match_guided(ref, tar, pts, roi=roi, settings=_settings(),
                         matches=Matches(m.xy_reference, xy_t, m.ratio))
    both = clean.valid & dirty.valid
    assert both.mean() > 0.97
    # IC-GN converges to the same optimum from two slightly different starts
    assert np.max(np.abs(clean.xy_target[both] - dirty.xy_target[both])) < 0.005


def test_a_periodic_image_is_matched_across_its_seam():
    # a speckle periodic in x with a 240 px period, shown over 240 + 2 x 40 columns (the
    # neighbouring turns repeated), moved by a smooth periodic field up to 3 px
    from panodic.synth.texture import SpeckleTexture

    period, pad, rows = 240, 40, 160
    tex = SpeckleTexture(dot_size_mm=4.0, density=0.6, seed=5, period_u_mm=float(period))

    def image(shift):
        yy, xx = np.mgrid[0:rows, 0:period + 2 * pad].astype(float)
        u = xx - pad
        v = yy
        d = shift(u)
        uv = np.column_stack([(u - d).ravel(), v.ravel()])
        return 255 * tex.value(uv).reshape(yy.shape)

    def shift(u):  # one turn = 2 pi
        return 3.0 * np.sin(2 * np.pi * u / period) + 1.5

    ref, tar = image(lambda u: 0.0 * u), image(shift)
    roi = np.zeros(ref.shape, bool)
    roi[10:rows - 10, :] = True
    gx = np.arange(pad, pad + period, 6, dtype=float)
    gy = np.arange(30, rows - 30, 6, dtype=float)
    pts = np.array([(x, y) for y in gy for x in gx])
    s = MorphSettings(dic=DICSettings(subset_size_px=21, order=2, reverse_check_px=0.1,
                                      zncc_min=0.9, seed="none"),
                      control_points=(8, 4), periodic_x_px=(pad - 0.5, float(period)))
    res = match_guided(ref, tar, pts, roi=roi, settings=s)
    # the target pixel x of reference pixel x0: x - shift(x) = x0 (fixed point)
    x = pts[:, 0].copy()
    for _ in range(60):
        x = pts[:, 0] + shift(x - pad)
    truth = np.column_stack([x, pts[:, 1]])
    err = np.linalg.norm(res.xy_target - truth, axis=1)
    assert res.valid.all()  # including the columns next to the seam
    seam = (pts[:, 0] < pad + 12) | (pts[:, 0] > pad + period - 12)
    assert np.sqrt(np.mean(err**2)) < 0.02
    assert np.sqrt(np.mean(err[seam] ** 2)) < 0.02  # no seam in the result
    with pytest.raises(InputError, match="period"):
        MorphSettings(periodic_x_px=(0.0, -1.0))


def test_bad_inputs_are_clear_errors(pair):
    _, ref, _ = pair
    roi, pts = _grid()
    with pytest.raises(InputError, match="differ in size"):
        match_guided(ref, ref[:-1], pts, roi=roi, settings=_settings())
    with pytest.raises(InputError, match="rounds"):
        match_guided(ref, ref, pts, roi=roi, settings=_settings(), rounds=0)
    flat = np.full(SHAPE, 120.0)
    with pytest.raises(DegenerateInputError, match="SIFT matches"):
        match_guided(flat, flat, pts, roi=roi, settings=_settings())
