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
    desc = json.loads((out / "rig.json").read_text())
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
    # the readers: rig rebuilt from rig.json, truth of one camera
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
    desc = json.loads((out / "rig.json").read_text())
    assert desc["rig"]["image_flipped_x"] == [True, False, False, False]
    with h5py.File(out / "ground_truth.h5") as h5:
        g = h5["states/inflate/cam3"]
        obj, view, mat = g["object_id"][...], g["view_id"][...], g["material"][...]
        annulus = (obj == 0) & (view == 0)  # the artery seen via the mirror
        assert annulus.sum() > 300 and np.isfinite(mat[annulus]).all()
        assert (obj == 1).sum() > 100  # the cone's dot band, seen directly
        e = h5["states/inflate/deformation/E"][...]
        assert e[:, 0, 0].min() > 0.5 * (1.1**2 - 1) - 1e-9
