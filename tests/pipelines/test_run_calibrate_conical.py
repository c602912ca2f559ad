"""`panodic calibrate rig CONFIG` on a small conical twin: file, report, summary, bad input."""

import json
import shutil

import numpy as np
import pytest
import tifffile

from panodic.cli.main import main
from panodic.io.calibration_formats import load_calibration
from panodic.io.config import load_config

SCALE = 0.1  # 326 x 245 px: all 108 cone dots are still detected


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    from panodic.cli.synth import _write_config
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset

    out = tmp_path_factory.mktemp("conical_cal")
    rig = ConicalRig().scaled(SCALE)
    write_dataset(rig, out, states=("ref",), n_board_poses=0, supersample=1)
    return _write_config(rig, out, ["ref"], (0.5, 3.4, 10.6))


@pytest.fixture
def data(source, tmp_path):
    """A private copy of the data set (tests damage it)."""
    shutil.copytree(source.parent, tmp_path / "d")
    return tmp_path / "d" / "panodic.toml"


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_writes_calibration_and_report(data, capsys):
    out = data.parent / "cal" / "rig_cal.json"
    assert main(["calibrate", "rig", str(data), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["calibration"] == str(out)
    cams = summary["cameras"]
    assert list(cams) == ["cam1", "cam2", "cam3", "cam4"]
    for c in cams.values():
        # dots of ~2 px in a 326 px wide synthetic image (0.5 % noise): the DLT fits their
        # centres to < 0.3 px (0.17 px measured; 0.06 px at 392 px wide)
        assert c["dots_used"] == c["dots_expected"] == 108 and c["rms_px"] < 0.3
    assert summary["refraction"]["model"] == "cone-mirror"
    rig = load_calibration(out)
    assert set(rig.cameras) == set(cams) and rig.refraction["n_liquid"] == pytest.approx(1.333)
    page = (out.parent / "rig_cal_report.html").read_text()
    assert "rms_px" in page and "cam4" in page and page.rstrip().endswith("</html>")
    rep = json.loads((out.parent / "rig_cal_report.json").read_text())
    assert rep["report"]["cameras"]["cam2"]["dots_used"] == 108
    # no temporary files left (the folder's lock file, .panodic.lock*, stays by design)
    assert not [p for p in out.parent.glob(".*") if not p.name.startswith(".panodic.lock")]


def test_summary_table_and_reuse_by_panodic_run(data, capsys):
    from panodic.pipelines.run import resolve_calibration
    from panodic.rigs import rig_type

    assert main(["calibrate", "rig", str(data), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "dots_used" in text and "rms_px" in text and "wrote" in text and "report" in text
    cam3 = next(line for line in text.splitlines() if line.startswith("cam3"))
    assert cam3.split()[2:4] == ["108", "108"]  # dots used, dots expected
    cfg = load_config(data)
    out_dir = cfg.resolve(cfg["output"]["directory"])
    # the default file is the run's calibration, stamped with its inputs: `panodic run` reuses it
    _, path, how = resolve_calibration(cfg, rig_type("conical").runner_class(), out_dir)
    assert how == "cached" and path == out_dir / "calibration.json"


def test_missing_calibration_image(data, capsys):
    (data.parent / "calibration" / "cone_dots_water" / "cam3.tif").unlink()
    assert main(["calibrate", "rig", str(data), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert "camera 'cam3'" in line and "cam3.tif" in line and "file not found" in line


def test_too_few_dots_names_the_image(data, capsys):
    path = data.parent / "calibration" / "cone_dots_water" / "cam2.tif"
    blank = np.full_like(tifffile.imread(path), 20)
    tifffile.imwrite(path, blank)
    assert main(["calibrate", "rig", str(data), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert "camera 2" in line and "cam2.tif" in line and "cone dots" in line and "need 24" in line


def test_unreadable_calibration_image(data, capsys):
    (data.parent / "calibration" / "cone_dots_water" / "cam4.tif").write_bytes(b"II*\x00junk")
    assert main(["calibrate", "rig", str(data), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert "cam4.tif" in line and "camera 4" in line


def test_output_that_cannot_be_written(data, capsys):
    (data.parent / "blocker").write_text("a file, not a folder")
    target = data.parent / "blocker" / "cal.json"
    assert main(["calibrate", "rig", str(data), "--out", str(target), "--quiet"]) == 2
    line = _one_line_error(capsys)
    assert "cal.json" in line and "cannot write" in line
    assert not target.exists()


def test_the_twins_record_is_not_read(data, capsys):
    """The rig is the configuration's [rig] tables: without the twin's twin.json the
    calibration is the same, and a description that contradicts the images (the liquid below
    the cone's top) is a one-line error naming the key, before any work."""
    (data.parent / "twin.json").unlink()
    out = data.parent / "cal.json"
    assert main(["calibrate", "rig", str(data), "--out", str(out), "--json"]) == 0
    cams = json.loads(capsys.readouterr().out)["cameras"]
    assert all(c["dots_used"] == c["dots_expected"] == 108 for c in cams.values())
    data.write_text(data.read_text().replace("level_mm = 16.0", "level_mm = 12.0"))
    assert main(["calibrate", "rig", str(data), "--out", str(out), "--quiet"]) == 2
    assert "rig.liquid.level_mm 12 must lie above the cone's top" in _one_line_error(capsys)


def test_a_typed_description_calibrates_as_the_synth_one(data, tmp_path, capsys):
    """The [rig] tables a person typed (panodic.twin.typed_rig, with this data set's sensor:
    326 x 245 px of 0.014 mm; positions to 0.1 mm) beside those panodic synth wrote, on the same
    images: the same dots, the same fit (the nominal rig only starts the calibration)."""
    from panodic.twin.typed_rig import TYPED, lab_copy

    typed = TYPED["conical"].replace("[653, 490]", "[326, 245]").replace(
        "pixel_pitch_mm = 0.007", "pixel_pitch_mm = 0.014")
    lab = lab_copy(data.parent, tmp_path / "lab", typed)
    assert not (lab.parent / "twin.json").exists()
    fits = []
    for cfg in (data, lab):
        out = cfg.parent / "cal.json"
        assert main(["calibrate", "rig", str(cfg), "--out", str(out), "--json"]) == 0
        fits.append((json.loads(capsys.readouterr().out)["cameras"], load_calibration(out)))
    (synth, cal_s), (mine, cal_t) = fits
    for name, c in synth.items():
        assert mine[name]["dots_used"] == c["dots_used"] == 108
        assert mine[name]["rms_px"] == pytest.approx(c["rms_px"], abs=1e-9)  # 0.16-0.17 px
        # the same DLT (1e-9 mm: the same solve on the same dots)
        assert np.allclose(cal_t.cameras[name].center, cal_s.cameras[name].center, atol=1e-9,
                           rtol=0)
