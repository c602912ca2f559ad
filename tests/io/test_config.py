"""Configuration files: templates validate; bad keys, types and files are named in the error."""

import tomllib

import pytest

from panodic.errors import ConfigError
from panodic.io.config import load_config, validate
from panodic.io.config_templates import template
from panodic.rigs import rig_names


@pytest.mark.parametrize("rig", rig_names())
def test_every_template_is_valid(rig):
    cfg = validate(tomllib.loads(template(rig)))
    assert cfg["rig"]["type"] == rig
    assert cfg["dic"]["subset_size_px"] % 2 == 1


def _base():
    return tomllib.loads(template("conical"))


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["dic"].update(subset_px=3), "unknown key dic.subset_px"),
        (lambda d: d.update(extra={}), r"unknown section \[extra\]"),
        (lambda d: d["dic"].update(subset_size_px="31"), "dic.subset_size_px must be an integer"),
        (lambda d: d["dic"].update(subset_size_px=30), "must be odd"),
        (lambda d: d["strain"].update(gauge_length_mm=-1.0), "gauge_length_mm"),
        (lambda d: d["rig"].update(type="tripod"), "rig.type must be one of"),
        (lambda d: d["images"].pop("pattern"), "missing required key images.pattern"),
        (lambda d: d["output"].update(formats=["stl"]), "unknown format 'stl'"),
    ],
)
def test_bad_values_name_the_key(edit, message):
    data = _base()
    edit(data)
    with pytest.raises(ConfigError, match=message):
        validate(data)


def test_missing_files_are_named(tmp_path):
    with pytest.raises(ConfigError, match="configuration file not found"):
        load_config(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[rig\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)
    cfg = tmp_path / "run.toml"
    cfg.write_text(template("biprism").replace('file = ""', 'file = "calibration.json"', 1))
    with pytest.raises(ConfigError, match="calibration.file not found"):
        load_config(cfg)
    (tmp_path / "calibration.json").write_text("{}")
    loaded = load_config(cfg)
    with pytest.raises(ConfigError, match="no file matches 'images/cam1/state000.tif'"):
        loaded.image_path("cam1", "state000")
    (tmp_path / "images" / "cam1").mkdir(parents=True)
    (tmp_path / "images" / "cam1" / "state000.tif").write_bytes(b"")
    assert loaded.image_path("cam1", "state000").name == "state000.tif"


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["dic"].update(zncc_min=2.0), r"dic.zncc_min must be <= 1"),
        (lambda d: d["dic"].update(zncc_min=0.0), r"dic.zncc_min must be > 0"),
        (lambda d: d["morph"].update(max_iterations=0), r"morph.max_iterations must be >= 1"),
        (lambda d: d["images"].update(states=["a", "b", "a"]),
         r"images.states must list each name once; 'a' is repeated"),
        (lambda d: d["images"].update(cameras=["cam1", "cam1", "cam2", "cam3"]),
         r"images.cameras must list each name once"),
        (lambda d: d["images"].update(reference_state="nope"),
         r"images.reference_state 'nope' is not one of images.states"),
        (lambda d: d["images"].update(reference_camera="cam9"),
         r"images.reference_camera 'cam9' is not one of images.cameras"),
        (lambda d: d["dic"].update(reverse_check_px=-1.0), r"dic.reverse_check_px must be >= 0"),
        (lambda d: d["dic"].update(step_px=0), r"dic.step_px must be >= 1"),
        (lambda d: d["dic"].update(subset_size_px=3), r"dic.subset_size_px must be >= 5"),
        (lambda d: d["dic"].update(order=3), r"dic.order must be one of 1, 2"),
        (lambda d: d["morph"].update(tolerance_px=0.0), r"morph.tolerance_px must be a positive"),
        (lambda d: d["run"].update(workers=0), r"run.workers must be >= 1"),
        (lambda d: d["dic"].update(subset_size_px=True), r"dic.subset_size_px must be an integer"),
        (lambda d: d["images"].update(pattern="images/{state}.tif"), r"must contain \{camera\}"),
    ],
)
def test_every_rule_is_checked_before_the_run_and_names_the_key(edit, message):
    """#17: out-of-range values, repeated names and zero iterations fail at validation, with the
    configuration key (never a Python class) in the message."""
    data = _base()
    edit(data)
    with pytest.raises(ConfigError, match=message) as err:
        validate(data)
    assert "Settings" not in str(err.value) and "pydantic" not in str(err.value)


def test_config_check_checks_the_subset_against_the_images(tmp_path, capsys):
    """`panodic config --check` checks the images too: a subset as large as the images is an
    error naming dic.subset_size_px (exit 2), before any work."""
    import numpy as np
    import tifffile

    from panodic.cli.main import main

    text = template("surround")
    for cam in ("cam1", "cam2", "cam3", "cam4"):
        for state in ("state000", "state001"):
            p = tmp_path / "images" / cam / f"{state}.tif"
            p.parent.mkdir(parents=True, exist_ok=True)
            tifffile.imwrite(p, np.zeros((40, 60), np.uint8))
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    assert main(["config", "--check", str(cfg)]) == 2
    assert "dic.subset_size_px = 41 is not smaller than camera 'cam1'" in capsys.readouterr().err
    cfg.write_text(text.replace("subset_size_px = 41", "subset_size_px = 21"))
    assert main(["config", "--check", str(cfg)]) == 0
    assert "every image readable" in capsys.readouterr().out
