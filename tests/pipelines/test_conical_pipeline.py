"""The pDIC pipeline from rendered images of the digital twin against ground truth (issue #7).

All slow (each renders 8-20 images and runs 3-15 matches: 2-15 min on 2 cores), airbrushed
(isotropic) speckle: a 0.25-scale twin (816 x 612 px images), reference state only, then both
states (reference + 40 % / 10 % inflation) with the issue's thresholds at that scale; the demo at
0.3 against issue #18's scaled targets. The full-resolution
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
    twin = make_twin(scale)  # airbrushed (isotropic) speckle
    images = render_twin(twin, states=states, **render_options)
    cals = calibrate_cameras(images.calibration, twin.rig, exact=True)
    extra = {} if step_px is None else {"step_px": step_px}
    s = ConicalSettings.for_scale(scale, sample_z_range_mm=twin.sample_z_range_mm, **extra)
    res = run_conical(images.states, cals, settings=s)
    return twin, cals, res


@pytest.fixture(scope="module")
def small():
    return _run(0.25, states=("ref",), step_px=2)


@pytest.mark.slow
def test_reference_state_from_images(small):
    twin, cals, res = small
    ev = evaluate(res, twin, cals)["states"]
    assert res.n_points > 1000
    # issue #18: >= 97 % of the grid valid, the circumference covered
    st = ev["ref"]
    assert st["valid_points"] >= 0.97 * res.n_points
    assert not res.rejected["coverage"]["ref"]["gaps_deg"]
    # 0.25-scale pixels are 4x the full-res ones: 0.008 mm here (issue, full res: 0.005 mm)
    assert st["shape_rms_mm"] < 0.008
    # the single pairs degrade on their stereo lines; the four cameras do not
    assert st["pair_13_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    assert st["pair_24_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    # the closed tube: lattice triangles of the chart grid (2 per quad, closed around)
    assert len(res.triangles) > 1.8 * res.n_points
    ref = res.states["ref"]
    assert ref.radius_map.shape == (72, 24)
    assert np.isfinite(ref.radius_map).mean() > 0.95  # the whole circumference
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
    for name, st in ev.items():
        assert st["valid_points"] >= 0.97 * res.n_points
        assert not res.rejected["coverage"][name]["gaps_deg"]
        # 0.25 scale (4x the full-res pixel): measured 3.6 / 5.3 um (DLT), 2.8 / 4.1 um (exact)
        assert st["shape_rms_mm"] < 0.008
        assert st["pair_13_shape_rms_mm"] > 2 * st["shape_rms_mm"]
    infl = ev["inflated"]
    # smoothed strain against the analytic 40 % / 10 % stretch: the 0.01 RMS
    assert infl["strain_E1_rms"] < 0.01 and infl["strain_E2_rms"] < 0.01
    assert abs(infl["strain_E1_mean"] - infl["strain_E1_true_mean"]) < 0.005
    # the closed tube: lattice triangles of the chart grid, strain per triangle too
    assert len(res.triangles) > 1.8 * res.n_points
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
def test_demo_meets_the_scaled_targets_through_panodic_run(tmp_path):
    # `panodic demo conical --scale 0.3` (979 x 734 px; ~15 min on a busy 2-core machine, most of
    # it rendering): synth data set (airbrushed speckle; reference, 10 % and 40 % inflation, a
    # rigid shift) -> run_config -> accuracy against the truth, issue #18's targets scaled by
    # the pixel (conical_demo.target_checks; measured 30 / 30 met)
    import json

    from panodic.twin.conical_demo import run_conical_demo

    out = run_conical_demo(tmp_path, scale=0.3, json=True)
    data = json.loads(out["printed"])
    assert data["texture"] == "isotropic"
    assert set(data["states"]) == {"ref", "inflate", "inflate40", "translate"}
    missed = [row for row in data["targets"] if not row[4]]
    assert not missed
    # the run's own position SD (triangulation residuals, worst direction) against the true
    # radial shape error: conservative, by 2.1-2.4 x measured (the DLT's model error widens the
    # rays' gaps more than it moves the points)
    for st in data["states"].values():
        assert st["shape_rms_mm"] < st["position_sd_rms_mm"] < 3.0 * st["shape_rms_mm"]
    assert (tmp_path / "conical_summary.json").is_file()
    assert pathlib.Path(data["files"]["report"]).is_file()
