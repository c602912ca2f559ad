"""MIM on the cone rig's panoramic images vs plain subset DIC on the same pairs (issue #6).

Measured (pytest -m slow tests/morph/test_mim_cone.py -s): camera 1 -> 3, MIM 100 % valid,
0.026 px RMS; plain DIC 22.5 % valid. Camera 1 ref -> 120 mmHg: MIM 100 %, 0.027 px RMS; plain
DIC (second order + propagation) 100 %, equally accurate.

Digital twin at 0.25 scale (816 x 612 px): camera 1 reference -> camera 3 reference (stereo, the
annulus seen from the opposite tilt) and camera 1 reference -> camera 1 at the 120 mmHg-like
inflation (40 % circumferential, 10 % axial stretch), each matched directly. The true target
pixel of every grid point comes from the twin (material point -> deformed surface -> projection).
"""

import numpy as np
import pytest

from panodic.dic import DICSettings, correlate
from panodic.morph.handedness import flip_points_x
from panodic.pipelines.conical import ConicalSettings, calibrate_cameras
from panodic.twin.conical_eval import grid_truth
from panodic.twin.conical_memory import run_conical
from panodic.twin.conical_twin import make_twin, render_twin

SCALE = 0.25


@pytest.fixture(scope="module")
def cone_run():
    twin = make_twin(SCALE, texture="prestretched")  # not physical: issue #18
    images = render_twin(twin)
    cals = calibrate_cameras(images.calibration, twin.rig)
    s = ConicalSettings.for_scale(SCALE, sample_z_range_mm=twin.sample_z_range_mm)
    res = run_conical(images.states, cals, settings=s)
    return twin, images, cals, s, res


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
    twin, images, cals, s, res = cone_run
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
            subset_size_px=s.subset_size_px,
            order=2,
            reverse_check_px=s.reverse_check_px,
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
