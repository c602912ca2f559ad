"""MIM in the cone rig's image annulus vs plain subset DIC on the same pairs (issue #6).

A test of MIM as an algorithm on strongly non-affine inter-view maps. It uses the pre-distorted
texture (dots 12 x narrower around, round in the image; not physical), on which square image
subsets see texture both ways: on airbrushed speckle the image annulus shows circumferential
streaks and MIM there fails (issue #18), which is why the conical pipeline matches on the
surface chart instead (``pipelines.conical_chart``; tests/pipelines/test_run_conical.py).

Measured (pytest -m slow tests/morph/test_mim_cone.py -s): camera 1 -> 3, MIM 100 % valid,
0.026 px RMS; plain DIC 22.5 % valid. Camera 1 ref -> 120 mmHg: MIM 100 %, 0.027 px RMS; plain
DIC (second order + propagation) 100 %, equally accurate.

Digital twin at 0.25 scale (816 x 612 px): camera 1 reference -> camera 3 reference (stereo, the
annulus seen from the opposite tilt) and camera 1 reference -> camera 1 at the 120 mmHg-like
inflation (40 % circumferential, 10 % axial stretch), each matched directly. The true target
pixel of every grid point comes from the twin (material point -> deformed surface -> projection).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from panodic.calib.cone import project_ring, ring_band_mask
from panodic.dic import DICSettings, correlate, grid_points
from panodic.morph.handedness import flip_points_x, normalize_handedness
from panodic.morph.mim import MorphSettings, match_image
from panodic.pipelines.conical import calibrate_cameras
from panodic.twin.conical_eval import grid_truth
from panodic.twin.conical_twin import make_twin, render_twin

SCALE = 0.25
SUBSET_PX = 15  # the paper's 31 px at 0.25 scale (>= 15)


def _annulus_grid(view, cone, shape, z_range):
    inner = project_ring(view, cone, z_range[0], 0.5)
    outer = project_ring(view, cone, z_range[1], 0.5)
    roi = ring_band_mask(shape, inner, outer, margin_px=SUBSET_PX // 2 + 2)
    centre = np.nanmean(np.vstack([inner, outer]), axis=0)
    return roi, centre, grid_points(shape, SUBSET_PX, 3, roi=roi, roi_fraction=1.0)


@pytest.fixture(scope="module")
def cone_run():
    twin = make_twin(SCALE, texture="prestretched")  # not physical: see the module doc
    images = render_twin(twin)
    cals = calibrate_cameras(images.calibration, twin.rig)
    views = [c.view("dlt") for c in cals]
    ref = normalize_handedness(images.states["ref"][0], cals[0].flipped)
    roi, centre, pts = _annulus_grid(views[0], cals[0].cone, ref.shape, twin.sample_z_range_mm)
    dic = DICSettings(subset_size_px=SUBSET_PX, order=2, reverse_check_px=0.1, zncc_min=0.9,
                      seed="none")
    ms = MorphSettings(dic=dic, control_points=(10, 24), polar_center_px=tuple(centre),
                       max_iterations=6, tolerance_px=0.05, field_change_px=0.02)
    corr = {}
    for state, k in (("ref", 2), ("inflated", 0)):
        tar = normalize_handedness(images.states[state][k], cals[k].flipped)
        corr[(state, k)] = match_image(ref, tar, pts, roi=roi, settings=ms)
    res = SimpleNamespace(grid_xy=pts, roi=roi, correspondences=corr)
    return twin, images, cals, dic, res


def _true_xy(twin, cals, res, state, k):
    material = grid_truth(res, twin, cals)
    obj = twin.states[state].current
    pts = obj.point_at(material)
    xy, ok = twin.rig.views()[k][0].project(pts)
    if cals[k].flipped:
        xy = flip_points_x(xy, twin.rig.lens.image_size[0])
    return np.where(ok[:, None], xy, np.nan)


@pytest.mark.slow
@pytest.mark.parametrize("state, k", [("ref", 2), ("inflated", 0)])
def test_mim_matches_the_cone_pairs_directly(cone_run, state, k):
    twin, images, cals, dic, res = cone_run
    corr = res.correspondences[(state, k)]
    truth = _true_xy(twin, cals, res, state, k)
    known = np.all(np.isfinite(truth), axis=1)
    assert corr.valid.mean() >= 0.95  # the issue: >= 95 % of ROI points valid
    err = np.linalg.norm(corr.xy_target - truth, axis=1)[corr.valid & known]
    mim_rms = float(np.sqrt(np.mean(err**2)))
    # plain subset DIC on the same images, grid and ROI, with its own automatic start
    ref_img = np.fliplr(images.states["ref"][0]) if cals[0].flipped else images.states["ref"][0]
    tar = images.states[state][k]
    tar = np.fliplr(tar) if cals[k].flipped else tar
    plain = correlate(
        ref_img,
        tar,
        res.grid_xy,
        roi=res.roi,
        settings=DICSettings(
            subset_size_px=dic.subset_size_px,
            order=2,
            reverse_check_px=dic.reverse_check_px,
            seed="auto",
        ),
    )
    ok = plain.valid & known
    perr = np.linalg.norm(plain.displaced_xy - truth, axis=1)[ok]
    good_plain = (perr < 0.1).sum() / len(res.grid_xy)  # within 0.1 px of the truth
    good_mim = (err < 0.1).sum() / len(res.grid_xy)
    print(
        f"{state} cam{k + 1}: MIM valid {corr.valid.mean():.3f}, RMS {mim_rms:.4f} px, "
        f"{good_mim:.3f} within 0.1 px; plain DIC valid {plain.valid.mean():.3f}, "
        f"{good_plain:.3f} within 0.1 px; plain statuses {plain.status_counts()}"
    )
    assert mim_rms < 0.05  # 0.25-scale images, noisy 8-bit twin
    if k != 0:
        # Between cameras (opposite tilts) the annulus is distorted unevenly: plain DIC fails on
        # most of it (measured: 22 % valid vs MIM 100 %).
        assert good_plain < good_mim - 0.5
    else:
        # Same camera, 120 mmHg: the deformation is smooth in the annulus and plain DIC with
        # second-order subsets and reliability-guided propagation also succeeds (measured 0.999
        # within 0.1 px); MIM must be at least as good.
        assert good_mim >= good_plain - 0.005
