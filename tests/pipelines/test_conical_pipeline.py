"""The pDIC pipeline from rendered images of the digital twin against ground truth (issue #7).

All slow (each renders 8-12 images and runs 3-7 MIM matches: 1-4 min on 2 cores): a 0.25-scale
twin (816 x 612 px images), reference state only on a coarse grid (step 6 px), then both states
(reference + 40 % / 10 % inflation) with the issue's thresholds at that scale. The full-resolution
figures are printed by ``benchmarks/conical_pipeline.py --scale 1``; the fast default tests of
the pipeline's parts are test_conical_triangulation.py and tests/calib/test_cone_calibration.py.
"""

import pathlib

import numpy as np
import pytest

from panodic.pipelines.conical import ConicalSettings, calibrate_cameras
from panodic.twin.conical_eval import evaluate
from panodic.twin.conical_memory import reconstruct, run_conical
from panodic.twin.conical_twin import make_twin, render_twin


def _run(scale, states=None, step_px=None, **render_options):
    # pre-distorted speckle (not physical): the image-annulus MIM fails on airbrushed speckle
    # (issue #18; test_run_conical.test_airbrushed_speckle_is_measured_..., xfail)
    twin = make_twin(scale, texture="prestretched")
    images = render_twin(twin, states=states, **render_options)
    cals = calibrate_cameras(images.calibration, twin.rig, exact=True)
    extra = {} if step_px is None else {"step_px": step_px}
    s = ConicalSettings.for_scale(scale, sample_z_range_mm=twin.sample_z_range_mm, **extra)
    res = run_conical(images.states, cals, settings=s)
    return twin, cals, res


@pytest.fixture(scope="module")
def small():
    return _run(0.25, states=("ref",), step_px=6)


@pytest.mark.slow
def test_reference_state_from_images(small):
    twin, cals, res = small
    ev = evaluate(res, twin, cals)["states"]
    assert res.n_points > 1000
    # reverse check + MIM: the issue allows 5 % rejected points
    assert res.rejected["fraction"] <= 0.05
    st = ev["ref"]
    assert st["valid_points"] >= 0.95 * res.n_points
    # 0.25-scale pixels are 4x the full-res ones: 0.008 mm here (issue, full res: 0.005 mm)
    assert st["shape_rms_mm"] < 0.008
    # the single pairs degrade on their stereo lines; the four cameras do not
    assert st["pair_13_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    assert st["pair_24_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    # the closed tube: lattice triangles on the camera-1 grid
    assert len(res.triangles) > res.n_points
    ref = res.states["ref"]
    assert ref.radius_map.shape == (72, 24)
    assert np.isfinite(ref.radius_map).mean() > 0.6  # the annulus covers the circumference
    # nominal 0.5 mm artery (10 % taper, 5 % wave): mean radius within 5 %
    assert np.nanmean(ref.radius) == pytest.approx(0.5, rel=0.05)


@pytest.mark.slow
def test_exact_model_on_the_same_matches(small):
    twin, cals, res = small
    ex = evaluate(reconstruct(res, cals, model="exact"), twin, cals)["states"]
    assert ex["ref"]["shape_rms_mm"] < 0.008


@pytest.fixture(scope="module")
def both_states():
    return _run(0.25)


@pytest.mark.slow
def test_inflation_strain_and_shape(both_states):
    twin, cals, res = both_states
    ev = evaluate(res, twin, cals)["states"]
    assert res.rejected["fraction"] <= 0.05
    for st in ev.values():
        # 0.25 scale (4x the full-res pixel): measured 3.6 / 5.3 um (DLT), 2.8 / 4.1 um (exact)
        assert st["shape_rms_mm"] < 0.008
        assert st["pair_13_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    infl = ev["inflated"]
    # smoothed strain against the analytic 40 % / 10 % stretch: the 0.01 RMS
    assert infl["strain_E1_rms"] < 0.01 and infl["strain_E2_rms"] < 0.01
    assert abs(infl["strain_E1_mean"] - infl["strain_E1_true_mean"]) < 0.005
    # the closed tube: lattice triangles on the camera-1 grid, strain per triangle too
    assert len(res.triangles) > res.n_points
    ts = res.states["inflated"].triangle_strain
    assert np.nanmedian(ts.E_cc) == pytest.approx(0.5 * (1.4**2 - 1), abs=0.03)


@pytest.mark.slow
def test_radius_map_and_displacements(both_states):
    twin, cals, res = both_states
    ref, infl = res.states["ref"], res.states["inflated"]
    # the 40 % inflation shows in the radius map: mean radius ratio 1.4 within 2 %
    ratio = np.nanmean(infl.radius_map) / np.nanmean(ref.radius_map)
    assert ratio == pytest.approx(1.4, rel=0.02)
    assert np.all(np.isfinite(infl.displacement[infl.valid & ref.valid]))


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue #18: the demo paints airbrushed (isotropic) "
                                       "speckle, on which the image-annulus MIM fails")
def test_demo_runs_the_twin_data_set_through_panodic_run(tmp_path):
    # `panodic demo conical` at 0.25 (816 x 612 px; ~2.5 min on 2 cores): synth data set ->
    # run_config -> accuracy against ground_truth.h5
    import json

    from panodic.twin.conical_demo import run_conical_demo

    out = run_conical_demo(tmp_path, scale=0.25, json=True)
    data = json.loads(out["printed"])
    assert set(data["states"]) == {"ref", "inflate"}
    n = data["grid_points"]
    ref, inf = data["states"]["ref"], data["states"]["inflate"]
    # the stretched speckle keeps the grid measurable (8608 of 8608 valid measured)
    assert ref["valid_points"] > 0.9 * n and inf["valid_points"] > 0.9 * n
    # shape within 0.2 px on the sample (1 px = 0.054 mm axially; 4.0 / 4.6 um measured)
    assert ref["shape_rms_mm"] < 0.01 and inf["shape_rms_mm"] < 0.01
    # strain over a 0.3 mm gauge: E_cc 0.0007, E1 0.0066, E_aa 0.0071 RMS measured; bounds
    # 2-3 x that; the mean E1 within 0.005 of the truth (0.1196 measured vs 0.1196)
    assert inf["E_cc_rms"] < 0.003 and inf["E1_rms"] < 0.015 and inf["E_aa_rms"] < 0.015
    assert abs(inf["E1_mean"] - inf["E1_true_mean"]) < 0.005
    # the run's own position SD (triangulation residuals, worst direction) against the true
    # radial shape error: conservative by up to 2x (11.9 vs 7.5 um / 13.6 vs 8.5 um at scale 0.2)
    for st in (ref, inf):
        assert st["shape_rms_mm"] < st["position_sd_rms_mm"] < 2.0 * st["shape_rms_mm"]
    assert (tmp_path / "conical_summary.json").is_file()
    assert pathlib.Path(data["files"]["report"]).is_file()
