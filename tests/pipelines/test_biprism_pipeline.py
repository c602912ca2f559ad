"""Multi-biprism pipeline end to end on the digital twin (issue #8), plus bad-input messages.

The slow test runs ``run_biprism_demo(quick=True)``: 0.3 of the paper's pixels per side (979 x 734
px), 10 mm of sample height; tolerances are for that reduced scale (stated per assertion).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from panodic.errors import InputError
from panodic.pipelines.biprism_refraction import air_water_control_points
from panodic.rigs import BiprismRig
from panodic.twin.biprism_demo import _require_half_views, run_biprism_demo
from panodic.twin.biprism_table import format_table


def test_missing_half_view_is_a_clear_error():
    cams = BiprismRig().cameras()
    blank = np.zeros((40, 40), np.uint8)
    air = SimpleNamespace(images=[blank] * 4, crops=[None] * 4, points=None)
    water = SimpleNamespace(images=[blank] * 7, crops=[None] * 7, points=None)
    with pytest.raises(InputError, match="7 water half-images for 4 cameras.*missing half-view"):
        air_water_control_points(air, water, cams, subset_size_px=11, step_px=4, settings=None)
    with pytest.raises(InputError, match=r"half-view 3 \(camera 2, right\) is missing"):
        _require_half_views([blank, blank, blank, None, blank, blank, blank, blank], 4)


@pytest.mark.slow
def test_quick_demo_meets_the_snell_targets(tmp_path):
    s = run_biprism_demo(tmp_path / "demo", quick=True, log=None)
    assert not s["errors"], s["errors"]
    # air vs water on the calibration prism, all views: Snell <= 0.01 mm, warps <= 0.02 mm
    # (issue #8); measured at this scale 0.008 / 0.005 mm
    aw = s["prism"]["prism_air_water_all_views_mm"]
    assert aw["snell"]["mean"] <= 0.01
    assert aw["warp"]["mean"] <= 0.02
    # the paper's "before": dot-target DLT, single-camera stereo: tenths of a mm (paper 0.36,
    # measured 0.42)
    assert s["prism_air_water_mm"]["dlt"]["mean"] > 0.2
    # post, one axis for the 360° cloud, nominal radius: at 0.15 mm/px the pose calibration is
    # ~0.05 mm off and the radius bias ~ -0.007 mm (issue target 0.005 mm is for the paper's scale)
    assert abs(s["post_radius_mm"]["snell"]["mean"]) <= 0.01
    assert s["post_radius_mm"]["snell"]["sd"] <= 0.03
    assert s["post_axis_error_mm"] <= 0.02
    # the warp calibrated on the 25 mm prism is off on the 12.7 mm post (non-central camera)
    assert abs(s["post_radius_mm"]["warp"]["mean"]) > 0.05
    # the model-free ray treatments, the speckled prism also at two stage positions (readings
    # off by 0.01 mm), no bath model: the post as with Snell (issue #19: |mean| <= 0.01 mm; the
    # SD bound of Snell's at this scale). Measured at this scale by benchmarks/
    # biprism_ray_correction.py --scale 0.3 --height-mm 10 (nominal poses off 0.25 mm / 0.05
    # deg): rays +0.0042 +- 0.0224, depth_warp +0.0038 +- 0.0218, Snell -0.0104 +- 0.0217, the
    # paper's warp -0.266 +- 0.260; at --scale 1.0 rays -0.0016 +- 0.0088, Snell -0.0005 +-
    # 0.0029
    for name in ("rays", "depth_warp"):
        assert abs(s["post_radius_mm"][name]["mean"]) <= 0.01
        assert s["post_radius_mm"][name]["sd"] <= 0.03
    ns = s["null_strain"]
    assert abs(ns["displacement_mean_mm"] - 1.12) < 0.005
    assert ns["displacement_sd_mm"] < 0.015
    # smoothed strain over 2 mm: E1 SD <= 0.003 (issue #8; measured 0.0017 at this scale)
    assert ns["E1_sd"] <= 0.003 and abs(ns["trace_mean"]) < 0.002
    # tube inflation (E1 ~ 0.12): RMS error vs truth at 0.15 mm/px measured 0.0037 (0.0011 at
    # scale 0.5, where the 0.003 applies); bound 0.006
    assert s["tube_E1_rms"] <= 0.006
    # Fig. 3 at the paper's pixels: some but not all of the 87° common ROI is usable
    assert 5.0 <= s["usable_angle_in_air_deg"] <= 60.0
    assert s["depth_sweep"]["snell_within_0.01_mm_everywhere"]
    assert "prism air vs water" in format_table(s)
