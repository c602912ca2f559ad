"""Null strain on MultiDIC's real speckled cylinder (rigid motions, true strain 0), end to end.

Runs benchmarks/multidic_null_strain.py at a coarse grid (20 px step, ~2.6 mm triangles, every
third checkerboard image): calibration, stereo + temporal DIC, DLT triangulation, cylinder fit,
lattice mesh, strain. Slow (~1 min on 2 cores).
"""

import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_multidic_null_strain(shared_data):
    data = shared_data("multidic")
    pytest.importorskip(
        "panodic.calib.multidic", reason="the MultiDIC calibration is not in this tree"
    )
    spec = importlib.util.spec_from_file_location(
        "multidic_null_strain", ROOT / "benchmarks" / "multidic_null_strain.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = bench.run(["--data", str(data), "--step", "20", "--checkerboard-step", "3"])
    assert out["n_points"] > 2000
    # the speckled tube matches the 57 mm calibration cylinder (not stated: 0.2 mm tolerance);
    # radial scatter 17 um measured, 50 um is the paper's figure
    assert out["radius_mm"] == pytest.approx(57.0, abs=0.2) and out["radial_sd_mm"] < 0.05
    # the position SD `panodic run` would report (two-ray triangulation residuals, worst
    # direction): above the radial scatter (which the cylinder fit partly absorbs) and of the size
    # of the true 3-D error of the calibration dots (measured 0.094 vs 0.017 and 0.056 mm: the
    # two rays' gap is dominated by the calibration's y-parallax, so it errs high on real rigs)
    assert out["radial_sd_mm"] < out["position_sd_median_mm"] < 3 * out["calibration_rms_3d_mm"]
    for k in (2, 3):
        for name in ("E1", "E2", "E_cc", "E_aa"):
            mean, sd = out[k][name]
            assert sd <= 0.001, (
                k,
                name,
                sd,
            )  # the goal, 2.6 mm triangles (measured <= 0.0008)
            assert abs(mean) <= 0.001, (k, name, mean)  # measured |mean| <= 0.0008
        assert out[k]["smoothed_E1"][1] <= 0.0005  # 13 mm gauge
