"""Configuration files: templates validate; bad keys, types and files are named in the error."""

import tomllib

import pytest

from panodic.errors import ConfigError
from panodic.io.config import RIG_TYPES, load_config, validate
from panodic.io.config_templates import template


@pytest.mark.parametrize("rig", RIG_TYPES)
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
