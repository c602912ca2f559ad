"""`panodic run` on a biprism configuration: a small twin data set end to end, and bad input.

The data set (``panodic synth``-style: pipelines.biprism_configured) is the inflated 15 mm latex
tube in the square water bath at 0.2 of the paper's pixels per side (653 x 490 px, 0.23 mm/px),
one ray per pixel, intrinsics from the rig description; the run calibrates the poses from the
dot-prism images, cuts the eight half-views, reconstructs the reference and tracks the inflation.
"""

import re
import shutil

import pytest

from panodic.errors import CalibrationError, ConfigError
from panodic.pipelines.run import run_config

SCALE = 0.2


@pytest.fixture(scope="module")
def biprism_run(tmp_path_factory):
    from panodic.pipelines.biprism_configured import configured_twin_run

    out = tmp_path_factory.mktemp("biprism_run")
    return configured_twin_run("biprism", out, scale=SCALE, z_range_mm=(-4.0, 4.0),
                               board_poses=0, supersample=1, log=None)


def test_configured_biprism_run_against_ground_truth(biprism_run):
    acc = biprism_run["accuracy"]
    ref = acc["states"]["ref"]
    inf = acc["states"]["inflate"]
    assert acc["n_points"] > 1000  # the whole 360° band of 8 mm, 0.46 mm grid step
    # shape: exact Snell model, posed cameras, 0.23 mm/px, one ray per pixel (aliased speckle):
    # 0.035 mm = 0.15 px of DIC / pose error (measured 0.027 mm; 0.015 mm at 0.3 scale, 2 x 2 rays)
    assert ref["shape_error_mm"]["mean"] < 0.035
    assert inf["shape_error_mm"]["mean"] < 0.04  # reference error + tracking error (0.032)
    assert inf["valid_fraction"] > 0.9  # the inflated tube (10 % + bulge) is tracked (98 %)
    # strain over the 2 mm gauge: E1 (~0.125, with the bulge) within 0.003 on average (bias) and
    # 0.012 RMS (noise of a 9-point-wide quadratic fit at 11 px subsets; measured -0.0001, 0.008)
    assert abs(inf["E1_error"]["mean"]) < 0.003
    assert inf["E1_rms_error"] < 0.012
    assert abs(inf["E1_measured"]["mean"] - inf["E1_truth"]["mean"]) < 0.003


def test_configured_run_writes_the_outputs_and_reuses_its_calibration(biprism_run):
    import pathlib

    run = biprism_run["run"]
    files = run["files"]
    for key in ("hdf5", "report"):
        assert pathlib.Path(files[key]).is_file()
    assert run["calibration_source"] == "new"
    again = run_config(biprism_run["config"], progress=False)  # finished states are re-used
    assert again["calibration_source"] == "cached"
    assert again["valid_points"] == run["valid_points"]


def _edited(biprism_run, tmp_path, *edits):
    """A copy of the data set's configuration (in the data set folder) with regex edits."""
    import pathlib

    src = pathlib.Path(biprism_run["config"])
    text = src.read_text()
    for pattern, repl in edits:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        assert n == 1, pattern
    text = re.sub(r'^directory = "[^"]*"', f'directory = "{tmp_path / "out"}"', text, flags=re.M)
    path = src.parent / f"edited_{tmp_path.name}.toml"
    path.write_text(text)
    return path


def test_missing_calibration_image_names_key_camera_and_file(biprism_run, tmp_path):
    import pathlib

    data = pathlib.Path(biprism_run["dataset"])
    folder = tmp_path / "dots"
    folder.mkdir()
    for k in (1, 3, 4):  # cam2's image is missing
        shutil.copy(data / "calibration" / "prism_dots_air" / f"cam{k}.tif", folder)
    cfg = _edited(biprism_run, tmp_path, (r'^prism_dots_air_pattern = "[^"]*"',
                                          f'prism_dots_air_pattern = "{folder}/{{camera}}.tif"'))
    with pytest.raises(ConfigError, match=r"calibration.prism_dots_air_pattern: camera 'cam2': "
                                          r"file not found: .*dots/cam2.tif"):
        run_config(cfg, progress=False)


@pytest.mark.parametrize("edit, message", [
    ((r"^prism_dot_pitch_mm = ", "prism_dot_pitch = "),
     "unknown key calibration.prism_dot_pitch; known keys in"),
    ((r"^prism_dot_pitch_mm = [^#\n]*", 'prism_dot_pitch_mm = "2.5"  '),
     "calibration.prism_dot_pitch_mm must be a number; got '2.5'"),
    ((r"^checkerboard_inner_corners = [^#\n]*", "checkerboard_inner_corners = 9  "),
     "calibration.checkerboard_inner_corners must be a list"),
    ((r'^speckle_prism_air_pattern = "[^"]*"', 'speckle_prism_air_pattern = "air.tif"'),
     r"calibration.speckle_prism_air_pattern must contain \{camera\}"),
    ((r'^method = "[^"]*"', 'method = "exact"'),
     "calibration.method must be dlt, warp or snell for the biprism rig"),
    ((r'^intrinsics = "[^"]*"', 'intrinsics = "checkerboard"'),  # no boards in this data set
     r"calibration.checkerboard_pattern: camera 'cam1': 0 image\(s\) match .*needs at least 3"),
    ((r"^sample_z_range_mm = [^#\n]*", "sample_z_range_mm = []  "),
     "rig.sample_radius_mm and rig.sample_z_range_mm are required for the biprism rig"),
])
def test_bad_biprism_configuration_is_named(biprism_run, tmp_path, edit, message):
    cfg = _edited(biprism_run, tmp_path, edit)
    with pytest.raises(ConfigError, match=message):
        run_config(cfg, progress=False)


def test_speckle_prism_image_of_the_wrong_camera_fails_calibration(biprism_run, tmp_path):
    """dlt treatment with cam3's water image replaced by cam1's: the half-views do not show the
    prism where the posed camera expects it, and the calibration says which view failed."""
    import pathlib

    data = pathlib.Path(biprism_run["dataset"])
    folder = tmp_path / "water"
    folder.mkdir()
    for k in (1, 2, 3, 4):
        shutil.copy(data / "calibration" / "speckle_prism_water" / f"cam{1 if k == 3 else k}.tif",
                    folder / f"cam{k}.tif")
    cfg = _edited(biprism_run, tmp_path, (r'^method = "[^"]*"', 'method = "dlt"'),
                  (r'^speckle_prism_water_pattern = "[^"]*"',
                   f'speckle_prism_water_pattern = "{folder}/{{camera}}.tif"'))
    with pytest.raises(CalibrationError, match=r"view [45] \(camera 3"):
        run_config(cfg, progress=False)


@pytest.mark.slow
def test_bath_recovered_from_the_in_water_dots(biprism_run, tmp_path):
    """calibration.bath = "dots": the bath and the poses from the in-water dot images. Thickness
    and half width trade off (water and acrylic indices are close) but the optics they give are
    nearly the same: the shape within 0.04 mm (0.17 px; measured 0.030 mm, 0.027 mm with the
    rig's bath)."""
    from panodic.io.results import load_results
    from panodic.pipelines.biprism_configured import accuracy_against_truth

    cfg = _edited(biprism_run, tmp_path, (r'^bath = "[^"]*"', 'bath = "dots"'))
    run = run_config(cfg, progress=False)
    acc = accuracy_against_truth(biprism_run["dataset"], load_results(run["files"]["hdf5"]))
    assert acc["states"]["ref"]["shape_error_mm"]["mean"] < 0.04
    assert abs(acc["states"]["inflate"]["E1_error"]["mean"]) < 0.003


@pytest.mark.slow
@pytest.mark.parametrize("method", ["dlt", "warp"])
def test_dlt_and_warp_treatments_run_from_the_speckled_prism(biprism_run, tmp_path, method):
    """The paper's treatments fitted on the speckled prism's control points (air -> water MIM).
    They are approximate away from the prism's faces (the tube lies 5 mm inside them, where the
    warp extrapolates): measured shape error 0.31 (dlt) / 0.34 (warp) +- 0.035 mm, the paper's
    uncorrected 0.36 mm scale, bounded by 0.5 mm; the offset is nearly common to the points, so
    the strain stays unbiased (measured E1 error -0.001 +- 0.008; bounds 0.003 mean, 0.012
    RMS)."""
    from panodic.io.calibration_files import load_rig_calibration
    from panodic.io.results import load_results
    from panodic.pipelines.biprism_configured import accuracy_against_truth

    cfg = _edited(biprism_run, tmp_path, (r'^method = "[^"]*"', f'method = "{method}"'))
    run = run_config(cfg, progress=False)
    cal = load_rig_calibration(run["calibration"])
    assert cal.refraction["method"] == method and len(cal.refraction["views"]) == 8
    assert cal.report["refraction"]["n_control_points"] > 100
    acc = accuracy_against_truth(biprism_run["dataset"], load_results(run["files"]["hdf5"]))
    print(method, acc["states"]["ref"]["shape_error_mm"], acc["states"]["inflate"]["E1_error"])
    assert acc["states"]["ref"]["shape_error_mm"]["mean"] < 0.5
    assert abs(acc["states"]["inflate"]["E1_error"]["mean"]) < 0.003
    assert acc["states"]["inflate"]["E1_rms_error"] < 0.012


def test_sample_image_from_the_wrong_camera_is_named(biprism_run, tmp_path):
    """cam3's images replaced by cam1's: by the rig's symmetry its two halves still agree with
    each other, but nothing matches the neighbouring cameras: the run stops and names cam3."""
    import pathlib

    from panodic.errors import InputError

    data = pathlib.Path(biprism_run["dataset"])
    for state in ("ref", "inflate"):
        (tmp_path / state).mkdir()
        for k in (1, 2, 3, 4):
            shutil.copy(data / "images" / state / f"cam{1 if k == 3 else k}.tif",
                        tmp_path / state / f"cam{k}.tif")
    cfg = _edited(biprism_run, tmp_path, (r'^pattern = "[^"]*"',
                                          f'pattern = "{tmp_path}/{{state}}/{{camera}}.tif"'))
    with pytest.raises(InputError, match=r"state 'ref', camera 'cam3': its image matches none of "
                                         r"the neighbouring cameras' images \(0 of"):
        run_config(cfg, progress=False)
