"""The biprism and conical twins measured from [rig] tables a person typed (no twin.json, no
synth-written rig) to the accuracy of the configuration panodic synth writes (issue #19).

Figures (``python benchmarks/typed_rig.py``, scale 0.2, 653 x 490 px): see the asserts."""

import pytest

from panodic.twin.typed_rig import format_comparison, typed_vs_synth

#: the typed path may differ from the synth path by the run-to-run spread of points the nominal
#: rig decides (grid and crop edges move by a pixel): 10 % of the figure plus a floor
REL = 0.10
SHAPE_FLOOR_MM = 0.002  # 0.01 px at 0.23 mm/px (biprism), 0.1 px at 0.02 mm/px (conical)
STRAIN_FLOOR = 0.001


def _close(typed, synth, floor):
    return abs(typed - synth) <= REL * abs(synth) + floor


@pytest.mark.slow
def test_biprism_twin_from_typed_numbers(tmp_path):
    r = typed_vs_synth("biprism", tmp_path)
    print(format_comparison("biprism", r))
    s, t = r["synth"]["states"], r["typed"]["states"]
    # measured: shape RMS 0.0319 / 0.0372 mm (synth) vs 0.0317 / 0.0370 mm (typed), E1 RMS
    # 0.0068 vs 0.0069, E1 mean error 1.0e-4 vs 1.2e-4
    for state in ("ref", "inflate"):
        assert _close(t[state]["shape_rms_mm"], s[state]["shape_rms_mm"], SHAPE_FLOOR_MM)
    assert _close(t["inflate"]["E1_rms_error"], s["inflate"]["E1_rms_error"], STRAIN_FLOOR)
    assert abs(t["inflate"]["E1_error"]["mean"]) < 0.003  # the configured run's own bound
    assert t["inflate"]["valid_fraction"] > 0.9
    assert abs(r["typed"]["n_points"] - r["synth"]["n_points"]) <= 0.02 * r["synth"]["n_points"]


@pytest.mark.slow
def test_conical_twin_from_typed_numbers(tmp_path):
    r = typed_vs_synth("conical", tmp_path)
    print(format_comparison("conical", r))
    s, t = r["synth"]["states"], r["typed"]["states"]
    # measured: the same 4981 points, shape RMS 0.0195 / 0.0220 mm, E1 RMS 0.00125 on both paths
    # (the cone-dot DLT does not depend on the nominal rig beyond finding the dots)
    for state in ("ref", "inflate"):
        assert _close(t[state]["shape_rms_mm"], s[state]["shape_rms_mm"], SHAPE_FLOOR_MM)
        assert t[state]["valid_points"] >= 0.98 * s[state]["valid_points"]
    assert _close(t["inflate"]["E1_rms"], s["inflate"]["E1_rms"], STRAIN_FLOOR)
    assert abs(t["inflate"]["E1_mean"] - t["inflate"]["E1_true_mean"]) < 0.005
