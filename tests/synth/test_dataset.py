"""``panodic synth`` data sets: files, ground truth consistent with the images, errors."""

import json

import h5py
import numpy as np
import tifffile

from panodic.cli.main import main


def test_synth_cli_writes_images_calibration_and_ground_truth(tmp_path):
    out = tmp_path / "ds"
    rc = main(["synth", "surround", "--out", str(out), "--sample", "tube", "--states", "ref",
               "inflate", "--scale", "0.06", "--cameras", "3", "--board-poses", "1",
               "--speckle-px", "3", "--defocus", "--blur-px", "0.3", "--quiet"])
    assert rc == 0
    desc = json.loads((out / "twin.json").read_text())
    assert desc["format"] == "panodic-synth-dataset" and desc["rig"]["n_cameras"] == 3
    assert desc["states"] == ["ref", "inflate"] and desc["render"]["defocus"] is True
    toml = (out / "panodic.toml").read_text()  # a `panodic run` configuration for the set
    assert 'pattern = "images/{state}/{camera}.tif"' in toml
    assert 'cameras = ["cam1", "cam2", "cam3"]' in toml and 'states = ["ref", "inflate"]' in toml
    img = tifffile.imread(out / "images" / "inflate" / "cam2.tif")
    assert img.dtype == np.uint8 and img.shape == (147, 196)
    with h5py.File(out / "ground_truth.h5") as h5:
        pts = h5["states/inflate/cam2/points"][...]
        obj = h5["states/inflate/cam2/object_id"][...]
        assert pts.shape == (147, 196, 3) and (obj >= 0).sum() > 500
        # inflation: lambda_theta = 1.1 (plus a local bulge) -> E_cc >= (1.1^2 - 1) / 2 everywhere
        e = h5["states/inflate/deformation/E"][...]
        assert e[:, 0, 0].min() > 0.5 * (1.1**2 - 1) - 1e-9
        assert np.allclose(h5["states/ref/deformation/E"][...], 0, atol=1e-10)
        xy = h5["calibration/checkerboard_air/cam1_pose0/xy"][...]
        assert np.isfinite(xy).all() and xy.shape == (1, 54, 2)
        prism = h5["calibration/prism_dots_air/cam1/visible"][...]
        assert 0.2 < prism.mean() < 0.6  # a camera sees one or two of the four faces
    assert (out / "calibration" / "prism_dots_air" / "cam3.tif").exists()
    # the readers: rig rebuilt from twin.json, truth of one camera
    from panodic.synth.dataset import load_description, load_truth

    rig = load_description(out)["rig_object"]
    truth = load_truth(out, "inflate", 2)
    sel = truth["object_id"] == 0
    rows, cols = np.nonzero(sel)
    view = rig.views()[1][0]
    xy, ok = view.project(truth["points"][sel])
    assert ok.all() and np.abs(xy - np.column_stack([cols, rows])).max() < 1e-6


def test_synth_cli_bad_parameters_give_one_line_errors(tmp_path, capsys):
    rc = main(["synth", "biprism", "--out", str(tmp_path / "x"), "--speckle-px", "0.4",
               "--scale", "0.05", "--states", "ref", "--no-calibration", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "dot_size_mm" in err and len(err.strip().splitlines()) == 1
    rc = main(["synth", "conical", "--out", str(tmp_path / "y"), "--sample", "post"])
    assert rc == 2 and "not available for the conical rig" in capsys.readouterr().err


def test_conical_dataset_has_annulus_truth_and_dots(tmp_path):
    out = tmp_path / "pdic"
    rc = main(["synth", "conical", "--out", str(out), "--states", "ref", "inflate", "--scale",
               "0.05", "--no-calibration", "--speckle-px", "3", "--quiet"])
    assert rc == 0
    desc = json.loads((out / "twin.json").read_text())
    assert desc["rig"]["image_flipped_x"] == [True, False, False, False]
    with h5py.File(out / "ground_truth.h5") as h5:
        g = h5["states/inflate/cam3"]
        obj, view, mat = g["object_id"][...], g["view_id"][...], g["material"][...]
        annulus = (obj == 0) & (view == 0)  # the artery seen via the mirror
        assert annulus.sum() > 300 and np.isfinite(mat[annulus]).all()
        assert (obj == 1).sum() > 100  # the cone's dot band, seen directly
        e = h5["states/inflate/deformation/E"][...]
        assert e[:, 0, 0].min() > 0.5 * (1.1**2 - 1) - 1e-9


def test_biprism_dataset_with_an_as_built_bath(tmp_path):
    """--bath-as-built: the images go through the real (offset, turned, tilted, thinner) bath,
    twin.json keeps the nominal bath (what the user knows), ground_truth.h5 /as_built the real
    one; the prism dots are also imaged through the raised EMPTY bath, and the run
    configuration names those images."""
    from panodic.optics.biprism import SquareBath
    from panodic.rigs.biprism import BathError
    from panodic.synth.dataset import calibration_views, load_as_built_bath, load_description

    out = tmp_path / "bath"
    rc = main(["synth", "biprism", "--out", str(out), "--states", "ref", "--scale", "0.1",
               "--board-poses", "0", "--supersample", "1", "--bath-as-built", "--quiet"])
    assert rc == 0
    desc = json.loads((out / "twin.json").read_text())
    assert "bath_error" not in desc["rig"] and desc["render"]["bath_as_built"] is True
    nominal = load_description(out)["rig_object"].bath()
    assert nominal.wall_thickness_mm == 5.0 and nominal.yaw_rad == 0.0
    true = load_as_built_bath(out)
    err = BathError()
    assert isinstance(true, SquareBath)
    assert abs(true.wall_thickness_mm - (5.0 + err.thickness_mm)) < 1e-12  # mm
    assert abs(np.degrees(true.yaw_rad) - err.yaw_deg) < 1e-12  # deg
    assert np.allclose(true.center[:2], err.offset_mm, atol=1e-12)  # mm
    media = {(c["target"], c["medium"]) for c in desc["calibration"]}
    assert {("prism_dots", "empty"), ("prism_dots", "water"), ("prism_dots", "air")} <= media
    assert (out / "calibration" / "prism_dots_empty" / "cam4.tif").exists()
    toml = (out / "panodic.toml").read_text()
    assert 'prism_dots_empty_pattern = "calibration/prism_dots_empty/{camera}.tif"' in toml
    # the stored dot pixels are those of the as-built bath, not of the nominal one
    rig_built = load_description(out)["rig_object"]
    import dataclasses

    rig_built = dataclasses.replace(rig_built, bath_error=err)
    with h5py.File(out / "ground_truth.h5") as h5:
        pts = h5["calibration/prism_dots_empty/features_world"][...]
        for medium in ("empty", "water"):
            xy = h5[f"calibration/prism_dots_{medium}/cam1/xy"][...]
            seen = np.isfinite(xy[0, :, 0])
            assert seen.sum() > 50
            built, _ = calibration_views(rig_built, medium)[0][0].project(pts[seen])
            assert np.abs(built - xy[0, seen]).max() < 1e-6  # px: rendered as built
            nom = (rig_built.nominal().empty_bath_views() if medium == "empty"
                   else rig_built.nominal().views())[0][0]
            xy_nom, _ = nom.project(pts[seen])
            assert np.nanmax(np.abs(xy_nom - xy[0, seen])) > 0.05  # px: differs from nominal
        # empty vs filled bath: the liquid changes the image of the same dots
        e = h5["calibration/prism_dots_empty/cam1/xy"][0]
        w = h5["calibration/prism_dots_water/cam1/xy"][0]
        both = np.isfinite(e[:, 0]) & np.isfinite(w[:, 0])
        assert both.sum() > 20 and np.abs(e[both] - w[both]).max() > 1.0  # px


def test_conical_config_matching_sizes_follow_the_scale(tmp_path):
    """panodic synth conical --scale F writes subset / step / control points scaled to the
    sensor (ConicalRunner.dataset_config), not the template's 31 / 8 / 7x7 for the
    full sensor (at 0.15: 24 valid points instead of ~1300)."""
    import tomllib

    from panodic.cli.synth import _write_config
    from panodic.pipelines.run_conical import scaled_options
    from panodic.rigs import ConicalRig

    rig = ConicalRig().scaled(0.15)
    # the sample stands in the cone's mirror band (1.5..12 mm above the apex)
    path = _write_config(rig, tmp_path, ["ref", "inflate"], (0.6, 3.0, 11.0))
    cfg = tomllib.loads(path.read_text())
    want = scaled_options(rig.lens.image_size[0])
    assert cfg["dic"]["subset_size_px"] == int(want["subset_size_px"]) < 31
    assert cfg["dic"]["step_px"] == int(want["step_px"]) < 8
    assert cfg["morph"]["control_points"] != [7, 7]
    assert cfg["images"]["states"] == ["ref", "inflate"]
