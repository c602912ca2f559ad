"""`panodic run` on a biprism configuration: a small twin data set end to end, and bad input.

The data set (``panodic synth``-style: twin.configured_run) is the inflated 15 mm latex
tube in the square water bath at 0.2 of the paper's pixels per side (653 x 490 px, 0.23 mm/px),
one ray per pixel, intrinsics from the rig description; the run calibrates the poses from the
dot-prism images, cuts the eight half-views, reconstructs the reference and tracks the inflation.
"""

import re
import shutil

import numpy as np
import pytest

from panodic.errors import CalibrationError, ConfigError
from panodic.pipelines.run import run_config
from panodic.twin.configured_run import bath_errors

SCALE = 0.2


@pytest.fixture(scope="module")
def biprism_run(tmp_path_factory):
    from panodic.twin.configured_run import configured_twin_run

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
    # the position SD the run reports from its own triangulation residuals (no truth) against
    # the true shape error: the same size (factor 1.5 either way; measured here 0.030 vs 0.032 /
    # 0.030 vs 0.038 mm, ratios 0.94 / 0.80; `make demo` at 0.3 with the bath from the dots:
    # 0.028 vs 0.018 / 0.020 mm, ratios 1.55 / 1.38)
    for a in (ref, inf):
        ratio = a["position_sd_rms_mm"] / a["shape_rms_mm"]
        print(f"position SD RMS {a['position_sd_rms_mm']:.4f} mm vs shape error RMS "
              f"{a['shape_rms_mm']:.4f} mm: ratio {ratio:.2f}")
        assert 1 / 1.5 < ratio < 1.5


def test_configured_run_writes_the_outputs_and_reuses_its_calibration(biprism_run):
    import pathlib

    run = biprism_run["run"]
    files = run["files"]
    for key in ("hdf5", "report"):
        assert pathlib.Path(files[key]).is_file()
    assert run["calibration_source"] == "new"
    # every deformed state's best-fit rigid motion is reported (the inflation is centred: small)
    motion = run["rigid_motion"]["inflate"]
    assert np.linalg.norm(motion["translation_mm"]) < 0.5 and motion["rotation_deg"] < 1.0
    assert "noise_floor" not in run  # no strain.rigid_states configured
    # each state keeps its own triangulation quality (its tracked pixels' rays), not the
    # reference's: the inflated tube's ray gaps differ point by point
    from panodic.io.results import load_results

    res = load_results(files["hdf5"])
    ref, inf = res.state("ref"), res.state("inflate")
    both = ref.valid & inf.valid
    gap_ref, gap_inf = (s.quality["max_ray_distance_mm"][both] for s in (ref, inf))
    report_dir = pathlib.Path(files["report"]).parent  # the report's ray-gap histograms
    assert (report_dir / "inflate_max_ray_distance_mm.png").is_file()
    assert np.all(np.isfinite(gap_inf)) and not np.allclose(gap_ref, gap_inf)
    assert np.median(gap_inf) < 2 * np.median(gap_ref)  # tracked as well as matched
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
     "calibration.method must be one of dlt, warp, rays, depth_warp, snell for the biprism rig"),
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
def test_bath_recovered_from_the_in_liquid_dots(biprism_run, tmp_path):
    """calibration.bath = "dots" from the water images only (no empty-bath images): thickness
    and half width trade off (water and acrylic indices are close) but the optics they give are
    nearly the same: the shape within 0.04 mm (0.17 px; measured 0.030 mm, 0.027 mm with the
    rig's bath). The calibration report says the thickness was not observable."""
    from panodic.io.calibration_files import load_rig_calibration
    from panodic.io.results import load_results
    from panodic.twin.configured_run import accuracy_against_truth

    cfg = _edited(biprism_run, tmp_path, (r'^bath = "[^"]*"', 'bath = "dots"'),
                  (r'^prism_dots_empty_pattern = "[^"]*"', 'prism_dots_empty_pattern = ""'))
    run = run_config(cfg, progress=False)
    rep = load_rig_calibration(run["calibration"]).report["bath"]
    assert rep["thickness_observable"] is False and "EMPTY bath" in rep["warnings"][0]
    acc = accuracy_against_truth(biprism_run["dataset"], load_results(run["files"]["hdf5"]))
    assert acc["states"]["ref"]["shape_error_mm"]["mean"] < 0.04
    assert abs(acc["states"]["inflate"]["E1_error"]["mean"]) < 0.003


def test_missing_empty_bath_image_is_named(biprism_run, tmp_path):
    """bath = "dots" with calibration.prism_dots_empty_pattern pointing at a folder without
    cam3's image: the error names the key, the camera and the file (before any fitting)."""
    import pathlib

    data = pathlib.Path(biprism_run["dataset"])
    folder = tmp_path / "empty"
    folder.mkdir()
    for k in (1, 2, 4):
        shutil.copy(data / "calibration" / "prism_dots_empty" / f"cam{k}.tif", folder)
    cfg = _edited(biprism_run, tmp_path, (r'^bath = "[^"]*"', 'bath = "dots"'),
                  (r'^prism_dots_empty_pattern = "[^"]*"',
                   f'prism_dots_empty_pattern = "{folder}/{{camera}}.tif"'))
    with pytest.raises(ConfigError, match=r"calibration.prism_dots_empty_pattern: camera 'cam3': "
                                          r"file not found: .*cam3.tif"):
        run_config(cfg, progress=False)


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
    from panodic.twin.configured_run import accuracy_against_truth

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


@pytest.fixture(scope="module")
def as_built_run(tmp_path_factory):
    """A twin whose real bath differs from the nominal one (rigs.biprism.BathError: 0.35 /
    -0.25 mm offset, 0.35 deg yaw, 0.05 / -0.03 deg tilt, wall 4.93 instead of 5 mm, half width
    +0.04 mm), calibrated by `panodic run` with bath = "dots" from the air, empty-bath and
    water images of the dot prism; 0.3 of the paper's pixels (979 x 734 px), 2 x 2 rays."""
    from panodic.twin.configured_run import configured_twin_run

    out = tmp_path_factory.mktemp("biprism_as_built")
    return configured_twin_run("biprism", out, scale=0.3, z_range_mm=(-4.0, 4.0),
                               board_poses=0, supersample=2, bath_as_built=True, bath="dots",
                               log=None)


@pytest.mark.slow
def test_as_built_bath_recovered_with_the_empty_bath_images(as_built_run, tmp_path):
    """Issue #5 must-show on the twin through `panodic run`: the bath (method (c)) recovered to
    0.01 mm and 0.01 deg of the as-built truth, wall thickness included (measured: centre 0.0003
    mm, yaw -0.0009 deg, tilt 0.0003 deg, thickness -0.0023 mm, half width +0.012 mm), and the
    shape / strain as good as with a perfectly known bath (0.015 mm, E1 -0.0002 +- 0.0025).
    Water images alone (`panodic calibrate rig` with prism_dots_empty_pattern = "") fit the
    optics as well but miss the thickness by ~2 mm (reported as not observable). The nominal
    bath itself is 0.35 mm / 0.35 deg off: with it the shape error is 0.41 mm."""
    import json

    from panodic.cli.main import main
    from panodic.io.calibration_files import load_rig_calibration
    from panodic.optics.biprism import SquareBath
    from panodic.synth.dataset import load_as_built_bath

    true = load_as_built_bath(as_built_run["dataset"])
    cal = load_rig_calibration(as_built_run["run"]["calibration"])
    assert cal.report["bath"]["thickness_observable"] is True
    err = bath_errors(SquareBath.from_dict(cal.refraction["bath"]), true)
    acc = as_built_run["accuracy"]
    ref, inf = acc["states"]["ref"], acc["states"]["inflate"]
    # water only, through the CLI (calibration only)
    cfg = _edited(as_built_run, tmp_path,
                  (r'^prism_dots_empty_pattern = "[^"]*"', 'prism_dots_empty_pattern = ""'))
    out = tmp_path / "water_only.json"
    assert main(["calibrate", "rig", str(cfg), "--out", str(out), "--json"]) == 0
    water = load_rig_calibration(out)
    err_w = bath_errors(SquareBath.from_dict(water.refraction["bath"]), true)
    print("\nbath error vs as built (empty + water):", json.dumps(err))
    print("bath error vs as built (water only):   ", json.dumps(err_w))
    print(f"run (empty + water): ref shape {ref['shape_error_mm']['mean']:.4f} mm "
          f"(RMS {ref['shape_rms_mm']:.4f}), inflate shape {inf['shape_error_mm']['mean']:.4f} "
          f"mm, E1 error {inf['E1_error']['mean']:+.5f} (RMS {inf['E1_rms_error']:.4f})")
    assert err["centre_mm"] < 0.01  # mm (issue #5)
    assert abs(err["yaw_deg"]) < 0.01 and err["tilt_deg"] < 0.01  # deg (issue #5)
    assert abs(err["thickness_mm"]) < 0.01  # mm (issue #5)
    assert abs(err["half_width_mm"]) < 0.03  # mm (0.012 measured; 0.3 scale)
    assert water.report["bath"]["thickness_observable"] is False
    assert abs(err_w["thickness_mm"]) > 0.1  # mm: the trade-off (2.1 mm measured)
    # the run: shape within 0.03 mm (0.13 px at 0.23 mm/px; the nominal bath gives 0.41 mm),
    # E1 unbiased within 0.002 and 0.006 RMS (measured -0.0002, 0.0025)
    assert ref["shape_error_mm"]["mean"] < 0.03
    assert inf["shape_error_mm"]["mean"] < 0.035
    assert abs(inf["E1_error"]["mean"]) < 0.002 and inf["E1_rms_error"] < 0.006


def test_user_roi_masks_restrict_the_measured_region(biprism_run, tmp_path):
    """roi.mask_pattern on the ring rigs: masks that cut the lowest quarter of the sample's rows
    off every sensor leave only points whose master pixel lies inside (sensor pixels), and
    fewer of them."""
    import pathlib

    import numpy as np

    from panodic.io.images import read_image
    from panodic.io.results import load_results
    from panodic.io.roi_files import write_roi_mask

    data = pathlib.Path(biprism_run["dataset"])
    h, w = read_image(data / "images" / "ref" / "cam1.tif").shape[:2]
    full = load_results(biprism_run["run"]["files"]["hdf5"]).states[0]
    top = int(np.percentile(full.quality["source_xy_px"][full.valid, 1], 75))
    mask = np.zeros((h, w), bool)
    mask[:top] = True
    (tmp_path / "masks").mkdir()
    for k in (1, 2, 3, 4):
        write_roi_mask(tmp_path / "masks" / f"cam{k}.png", mask)
    cfg = _edited(biprism_run, tmp_path,
                  (r'^mask_pattern = "[^"]*"', f'mask_pattern = "{tmp_path}/masks/{{camera}}.png"'),
                  (r'^file = "[^"]*"', f'file = "{biprism_run["run"]["calibration"]}"'))
    run = run_config(cfg, progress=False)
    ref = load_results(run["files"]["hdf5"]).states[0]
    ys = ref.quality["source_xy_px"][ref.valid, 1]
    assert len(ys) > 50 and ys.max() < top  # px: master pixels inside the mask
    # a quarter of the master rows is cut, plus the subsets that would cross the mask's edge and
    # the merged points of the neighbours' patches there: measured 823 of 1464 (0.56)
    assert 0.4 < ref.valid.sum() / full.valid.sum() < 0.9


def test_a_shipped_runner_brings_its_reference_reconstruction(biprism_run, monkeypatch):
    """A runner sent to a Dask worker (pickled) carries the reference reconstruction made once in
    the sending process: the worker reads the reference images but does not reconstruct again,
    and measures the state exactly as the sender does."""
    import pickle

    import numpy as np

    import panodic.pipelines.ring_measure as bx
    from panodic.io.calibration_formats import load_calibration
    from panodic.io.config import load_config
    from panodic.pipelines.run_biprism import BiprismRunner

    runner = BiprismRunner(load_config(biprism_run["config"]),
                           load_calibration(biprism_run["run"]["calibration"]))
    shipped = pickle.loads(pickle.dumps(runner))

    def no_reconstruction(*args, **kwargs):
        raise AssertionError("the shipped runner reconstructed the reference again")

    monkeypatch.setattr(bx, "reconstruct_reference", no_reconstruction)
    got, want = shipped.measure("inflate").to_arrays(), runner.measure("inflate").to_arrays()
    assert set(got) == set(want)
    for key in ("points", "valid", "displacement_mm", "data.patch_cur_points",
                "data.patch_ref_points"):
        assert np.array_equal(got[key], want[key], equal_nan=True), key
