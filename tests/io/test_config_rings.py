"""Biprism / surround calibration keys: data-set configurations validate, bad values are named."""

import tomllib

import pytest

from panodic.errors import ConfigError
from panodic.io.config import validate
from panodic.io.config_templates import template
from panodic.rigs import BiprismRig, ConicalRig, SurroundRig
from panodic.twin.dataset_config import dataset_config_text


@pytest.mark.parametrize("rig", [BiprismRig().scaled(0.3), SurroundRig(n_cameras=6).scaled(0.5),
                                 ConicalRig().scaled(0.25)])
def test_dataset_configurations_validate(rig):
    meta = [{"target": "checkerboard", "square_mm": 9.282, "inner_corners": [9, 6]}]
    # the conical sample stands in the cone's mirror band (3..11 mm above the apex)
    extent = (0.6, 3.0, 11.0) if rig.kind == "conical" else (7.5, -36.0, 36.0)
    text = dataset_config_text(rig, ["ref", "inflate"], extent, calibration_meta=meta)
    cfg = validate(tomllib.loads(text))
    assert cfg["images"]["cameras"] == [f"cam{k + 1}" for k in range(rig.n_cameras)]
    assert cfg["images"]["reference_state"] == "ref"
    if rig.kind == "conical":
        assert cfg["rig"]["sample_z_range_mm"] == [3.0, 11.0]
        return
    c = cfg["calibration"]
    assert c["intrinsics"] == "checkerboard" and c["checkerboard_square_mm"] == 9.282
    assert cfg["rig"]["sample_z_range_mm"] == [-8.0, 8.0]  # the central 16 mm
    # 1.9 mm subsets and 0.5 mm steps in pixels of this rig (the paper's 42 / 11 px at full
    # scale): odd, >= 11 px
    mm_px = rig.mm_per_px()
    assert c["prism_dots_air_pattern"] == "calibration/prism_dots_air/{camera}.tif"
    # (rounding to the nearest odd size: within 1.5 px)
    assert abs(cfg["dic"]["subset_size_px"] * mm_px - 1.9) <= 1.5 * mm_px
    assert cfg["dic"]["subset_size_px"] % 2 == 1
    assert abs(cfg["dic"]["step_px"] * mm_px - 0.5) < 0.5 * mm_px + 1e-9


@pytest.mark.parametrize("edit, message", [
    (dict(intrinsics="zhang"), "calibration.intrinsics must be one of rig, checkerboard"),
    (dict(bath="guess"), "calibration.bath must be one of rig, dots"),
    (dict(prism_dots_air_pattern="dots.tif"), r"must contain \{camera\}"),
    (dict(prism_dots_empty_pattern="empty.tif"),
     r"calibration.prism_dots_empty_pattern must contain \{camera\}"),
    (dict(bath_refine_tilt="yes"), "calibration.bath_refine_tilt must be"),
    (dict(checkerboard_inner_corners=[9]), "two integers >= 2"),
    (dict(checkerboard_inner_corners=[9, 1.5]), "two integers >= 2"),
    (dict(prism_dot_pitch_mm=0), "calibration.prism_dot_pitch_mm must be a positive length"),
    (dict(prism_dot_diameter_mm=3.0), "prism_dot_diameter_mm must be smaller than"),
    (dict(intrinsics="checkerboard", checkerboard_square_mm=0.0),
     "needs calibration.checkerboard_square_mm > 0"),
    (dict(intrinsics="checkerboard", checkerboard_pattern=""),
     "needs calibration.checkerboard_pattern"),
    (dict(speckle_prism_side_mm="25"), "calibration.speckle_prism_side_mm must be a number"),
])
def test_bad_ring_calibration_values_name_the_key(edit, message):
    data = tomllib.loads(template("biprism"))
    data["calibration"].update(edit)
    with pytest.raises(ConfigError, match=message):
        validate(data)


def test_templates_document_every_calibration_key():
    from panodic.io.config_schema import CalibrationSection

    text = template("biprism")
    for key in CalibrationSection.model_fields:
        if key != "images_pattern":  # the conical cone-dot images
            assert f"\n{key} = " in text, key
    assert "images_pattern" in template("conical")


def test_empty_bath_images_are_configured_when_the_data_set_has_them():
    """calibration.prism_dots_empty_pattern: in the biprism template (the synth folder), kept by
    dataset_config_text when twin.json lists empty-bath prism dots, cleared when it does not (a
    data set written before them), absent from the surround template."""
    rig = BiprismRig().scaled(0.3)
    with_empty = [{"target": "prism_dots", "medium": m} for m in ("air", "empty", "water")]
    c = validate(tomllib.loads(dataset_config_text(rig, ["ref"], calibration_meta=with_empty)))
    assert c["calibration"]["prism_dots_empty_pattern"] == \
        "calibration/prism_dots_empty/{camera}.tif"
    assert c["calibration"]["bath_refine_tilt"] is True
    c = validate(tomllib.loads(dataset_config_text(rig, ["ref"],
                                                   calibration_meta=with_empty[::2])))
    assert c["calibration"]["prism_dots_empty_pattern"] == ""
    assert "prism_dots_empty_pattern" not in template("surround")


def test_config_masks_read_and_errors(tmp_path):
    """roi.mask_pattern: one mask per camera in sensor pixels; missing / wrong-size / empty masks
    name the key, the camera and the file."""
    import numpy as np

    from panodic.errors import ImageError
    from panodic.io.config import load_config
    from panodic.io.roi_files import combine_roi, config_masks, crop_mask, write_roi_mask

    text = template("conical").replace('mask_pattern = ""', 'mask_pattern = "masks/{camera}.png"')
    path = tmp_path / "run.toml"
    path.write_text(text)
    cfg = load_config(path)
    m = np.zeros((40, 60), bool)
    m[10:30, 5:25] = True
    (tmp_path / "masks").mkdir()
    write_roi_mask(tmp_path / "masks" / "cam1.png", m)
    got = config_masks(cfg, {"cam1": (40, 60)})
    assert np.array_equal(got["cam1"], m)
    with pytest.raises(ConfigError, match=r"roi.mask_pattern: camera 'cam2': file not found"):
        config_masks(cfg, {"cam1": (40, 60), "cam2": (40, 60)})
    with pytest.raises(ImageError, match=r"roi.mask_pattern: camera 'cam1'"):
        config_masks(cfg, {"cam1": (41, 60)})
    write_roi_mask(tmp_path / "masks" / "cam1.png", np.zeros((40, 60), bool))
    with pytest.raises(ConfigError, match="is empty"):
        config_masks(cfg, {"cam1": (40, 60)})
    # a sensor window partly outside the sensor: outside is outside the ROI
    w = crop_mask(m, (-5, 20), (20, 30))
    assert w.shape == (30, 20) and not w[:, :5].any() and not w[20:].any()
    assert np.array_equal(w[:10, 5:], m[20:30, 0:15])
    auto = np.ones((40, 60), bool)
    auto[:, :15] = False
    assert np.array_equal(combine_roi(auto, m, True), auto & m)
    assert np.array_equal(combine_roi(auto, m, False), m)


def test_roi_auto_false_needs_masks(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text(template("conical").replace("auto = true", "auto = false"))
    from panodic.io.config import load_config

    with pytest.raises(ConfigError, match="roi.auto = false needs roi.mask_pattern"):
        load_config(path)
