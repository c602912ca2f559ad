"""`panodic run`: bad configurations and images are refused up front with messages naming them."""

import re

import numpy as np
import pytest
import tifffile

from panodic.cli.main import main
from panodic.errors import ConfigError, ImageError
from panodic.io.config_templates import template
from panodic.pipelines.run import run_config

CAMS = ["cam1", "cam2", "cam3", "cam4"]


def _setup(tmp_path, rig="conical"):
    for state in ("ref", "p120"):
        for cam in CAMS:
            p = tmp_path / "images" / state / f"{cam}.tif"
            p.parent.mkdir(parents=True, exist_ok=True)
            tifffile.imwrite(p, np.zeros((40, 60), np.uint8))
    text = (
        template(rig)
        .replace(
            'pattern = "images/{camera}/{state}.tif"', 'pattern = "images/{state}/{camera}.tif"'
        )
        .replace('states = ["state000", "state001"]', 'states = ["ref", "p120"]')
        .replace('reference_state = "state000"', 'reference_state = "ref"')
    )
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    return cfg


def test_missing_image_is_named(tmp_path):
    cfg = _setup(tmp_path)
    (tmp_path / "images" / "p120" / "cam3.tif").unlink()
    with pytest.raises(ConfigError, match="no file matches 'images/p120/cam3.tif'"):
        run_config(cfg, progress=False)


def test_images_of_different_sizes_for_one_camera(tmp_path):
    cfg = _setup(tmp_path)
    tifffile.imwrite(tmp_path / "images" / "p120" / "cam2.tif", np.zeros((41, 60), np.uint8))
    with pytest.raises(ImageError, match="camera 'cam2'.*60 x 41 px but state 'ref' is 60 x 40"):
        run_config(cfg, progress=False)


def test_corrupt_tiff_is_named(tmp_path):
    cfg = _setup(tmp_path)
    bad = tmp_path / "images" / "ref" / "cam4.tif"
    bad.write_bytes(b"II*\x00garbage")
    with pytest.raises(ImageError, match="cam4.tif: not a readable TIFF"):
        run_config(cfg, progress=False)


def test_unreadable_calibration_file(tmp_path):
    cfg = _setup(tmp_path)
    (tmp_path / "cal.json").write_bytes(b"\x89PNG not json")
    cfg.write_text(cfg.read_text().replace('file = ""', 'file = "cal.json"', 1))
    with pytest.raises(ConfigError, match="not a readable calibration file"):
        run_config(cfg, progress=False)


def test_output_folder_that_cannot_be_written(tmp_path):
    cfg = _setup(tmp_path)
    (tmp_path / "blocker").write_text("a file, not a folder")
    cfg.write_text(
        cfg.read_text().replace('directory = "panodic-output"', 'directory = "blocker/out"')
    )
    with pytest.raises(ConfigError, match="output.directory .* cannot be created"):
        run_config(cfg, progress=False)
    assert not (tmp_path / "blocker" / "out").exists()


def test_wrong_type_and_unknown_key_via_the_cli(tmp_path, capsys):
    cfg = _setup(tmp_path)
    cfg.write_text(re.sub(r"subset_size_px = \d+", 'subset_size_px = "31 px"', cfg.read_text()))
    assert main(["run", str(cfg), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "dic.subset_size_px must be an integer" in err[0]
    cfg.write_text(cfg.read_text().replace('subset_size_px = "31 px"', "subset_mm = 3"))
    assert main(["run", str(cfg), "--quiet"]) == 2
    assert "unknown key dic.subset_mm" in capsys.readouterr().err


def test_rig_without_a_runner_says_what_to_do(tmp_path, monkeypatch):
    # a runner module that is not installed gives a ConfigError naming the rig, not ImportError
    import dataclasses

    from panodic.rigs import registry

    entry = dataclasses.replace(registry.rig_type("biprism"),
                                runner="panodic.pipelines.run_no_such_rig:Runner")
    monkeypatch.setitem(registry._BY_NAME, "biprism", entry)
    cfg = _setup(tmp_path, rig="biprism")
    with pytest.raises(ConfigError, match="rig.type 'biprism': its runner: .*run_no_such_rig is "
                                          "missing"):
        run_config(cfg, progress=False)


def test_runners_are_registered_lazily():
    from panodic.rigs import rig_type

    assert rig_type("biprism").runner == "panodic.pipelines.run_biprism:BiprismRunner"
    assert rig_type("surround").runner == "panodic.pipelines.run_surround:SurroundRunner"
    cls = rig_type("conical").runner_class()
    assert cls.__name__ == "ConicalRunner" and callable(cls.calibrate)
