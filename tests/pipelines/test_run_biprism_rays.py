"""`panodic run` with the model-free ray calibration of the biprism rig (calibration.method =
"rays" / "depth_warp"): the speckled prism also imaged at further stage positions, no bath model.

Fast: the configuration's rules, the data set's configuration of the stage images, the view JSON.
Slow: a twin data set whose real bath differs from the nominal one (rigs.biprism.BathError),
measured end to end with the ray views against its ground truth and against the Snell model
that trusts the nominal bath.
"""

import numpy as np
import pytest

from panodic.errors import CalibrationError, ConfigError
from panodic.io.config import load_config
from panodic.io.config_templates import set_key, template
from panodic.pipelines.ring_calibration import view_from_dict
from panodic.rigs import BiprismRig
from panodic.twin.dataset_config import dataset_config_text

STAGE_MM = ((6.0, 0.0, 0.0), (0.0, 6.0, 0.0))


def _write(tmp_path, text):
    path = tmp_path / "panodic.toml"
    path.write_text(text)
    return path


def _meta():
    """twin.json's calibration entries of a data set with the prism at two stage positions."""
    return [{"target": f"speckle_prism_stage{i + 1}", "medium": "water",
             "folder": f"speckle_prism_stage{i + 1}_water", "camera": None, "pose": 0,
             "n_features": 0, "stage_mm": list(p), "stage_reading_mm": [v + 0.004 for v in p]}
            for i, p in enumerate(STAGE_MM)]


def test_data_set_configuration_names_the_stage_images_and_readings(tmp_path):
    rig = BiprismRig().scaled(0.2)
    text = dataset_config_text(rig, ["ref"], (7.5, -4.0, 4.0), calibration_meta=_meta(),
                               overrides={"calibration.method": '"rays"'})
    cfg = load_config(_write(tmp_path, text))
    c = cfg["calibration"]
    assert c["method"] == "rays"
    assert c["speckle_prism_stage_patterns"] == [
        "calibration/speckle_prism_stage1_water/{camera}.tif",
        "calibration/speckle_prism_stage2_water/{camera}.tif"]
    # the readings (truth + the stage's reading error), not the truth
    assert np.allclose(c["speckle_prism_stage_mm"], np.add(STAGE_MM, 0.004), atol=1e-9)
    assert "speckle_prism_stage_patterns" in template("biprism")


@pytest.mark.parametrize("method", ["rays", "depth_warp"])
def test_ray_methods_without_stage_images_are_refused_before_any_work(tmp_path, method):
    text = set_key(template("biprism"), "calibration.method", f'"{method}"')
    with pytest.raises(ConfigError, match=f'calibration.method = "{method}" needs the speckled '
                       "prism at one or more further stage positions.*speckle_prism_stage_"
                       "patterns"):
        load_config(_write(tmp_path, text))


def test_stage_readings_must_pair_with_the_stage_images(tmp_path):
    text = set_key(template("biprism"), "calibration.speckle_prism_stage_patterns",
                   '["calibration/stage1/{camera}.tif"]')
    with pytest.raises(ConfigError, match="speckle_prism_stage_mm has 0 readings for 1"):
        load_config(_write(tmp_path, text))
    text = set_key(template("biprism"), "calibration.speckle_prism_stage_patterns",
                   '["calibration/stage1/cam.tif"]')
    with pytest.raises(ConfigError, match=r"speckle_prism_stage_patterns.*\{camera\}"):
        load_config(_write(tmp_path, text))


def test_a_view_of_another_model_is_refused():
    with pytest.raises(CalibrationError, match="view 'view0' is not a rays view.*depth_warp"):
        view_from_dict("rays", {"model": "depth_warp"}, "view0")
    with pytest.raises(CalibrationError, match="ray view 'view1'.*incomplete"):
        view_from_dict("depth_warp", {"model": "depth_warp"}, "view1")


@pytest.fixture(scope="module")
def as_built_runs(tmp_path_factory):
    """One twin data set (0.2 of the paper's pixels, 653 x 490 px, one ray per pixel, the 15 mm
    tube inflated) through a bath built off its drawing (0.35 / -0.25 mm offset, 0.35 deg yaw,
    tilt, wall 4.93 mm, liquid index +0.0005), the speckled prism also at two stage positions;
    `panodic run` with the rays views and with Snell through the nominal bath."""
    from panodic.twin.configured_run import configured_twin_run

    out = tmp_path_factory.mktemp("biprism_rays")
    return {m: configured_twin_run("biprism", out, scale=0.2, z_range_mm=(-4.0, 4.0),
                                   board_poses=0, supersample=1, bath_as_built=True, bath="rig",
                                   method=m, prism_stage_mm=STAGE_MM, log=None)
            for m in ("rays", "snell")}


@pytest.mark.slow
def test_rays_measure_through_a_bath_nobody_described(as_built_runs):
    rays, snell = as_built_runs["rays"]["accuracy"], as_built_runs["snell"]["accuracy"]
    for state in ("ref", "inflate"):
        r, s = rays["states"][state], snell["states"][state]
        print(f"{state}: shape error rays {r['shape_error_mm']['mean']:.4f} mm, Snell with the "
              f"nominal bath {s['shape_error_mm']['mean']:.4f} mm")
        # 0.05 mm = 0.22 px at 0.23 mm/px (the exact-bath Snell run of test_run_biprism: 0.027
        # mm; measured here 0.035 / 0.038 mm); the nominal bath's Snell model: 0.42 mm
        assert r["shape_error_mm"]["mean"] < 0.05
        assert s["shape_error_mm"]["mean"] > 0.2
    inf = rays["states"]["inflate"]
    assert inf["valid_fraction"] > 0.9  # the inflated tube is tracked (measured 0.978)
    # strain over the 2 mm gauge (E1 ~ 0.125): unbiased within 0.003, RMS within 0.012 (the
    # exact-bath run's bounds at this scale)
    assert abs(inf["E1_error"]["mean"]) < 0.003
    assert inf["E1_rms_error"] < 0.012


def test_the_twin_moves_the_speckled_prism_by_the_stage():
    from panodic.errors import InputError
    from panodic.rigs import SurroundRig
    from panodic.synth.scenes import calibration_targets

    rig = BiprismRig().scaled(0.1)
    targets = calibration_targets(rig, n_poses=0, prism_stage_mm=STAGE_MM)
    unmoved = next(t for t in targets if t.name == "speckle_prism" and t.medium == "water")
    stage = [t for t in targets if t.name.startswith("speckle_prism_stage")]
    assert [(t.name, t.medium, t.stage_mm) for t in stage] == [
        ("speckle_prism_stage1", "water", STAGE_MM[0]),
        ("speckle_prism_stage2", "water", STAGE_MM[1])]
    for t, offset in zip(stage, STAGE_MM, strict=True):  # the same prism, translated (mm)
        moved = t.objects[0].bounding_points() - unmoved.objects[0].bounding_points()
        assert np.allclose(moved, offset, atol=1e-9)
    with pytest.raises(InputError, match="surround rig's twin has no speckled prism on a stage"):
        calibration_targets(SurroundRig().scaled(0.1), n_poses=0, prism_stage_mm=STAGE_MM)
