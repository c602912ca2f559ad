"""In-air intrinsics of the conical rig: checkerboards (Zhang) before the cone-dot DLT.

A 0.12-scale conical twin whose lens has a strong barrel distortion (k1 = -2: 0.6-2.6 % at the
dot band and the sensor's corners), with five in-air checkerboard poses per camera (seen through
the fold mirror where the camera is: the images are flipped, as a real fold mirror flips them).
"""

import json
import re
import shutil

import numpy as np
import pytest

from panodic.errors import ConfigError
from panodic.io.config import load_config

SCALE = 0.12
K1 = -2.0


@pytest.fixture(scope="module")
def distorted(tmp_path_factory):
    from panodic.rigs import ConicalRig
    from panodic.rigs._common import Lens
    from panodic.synth.dataset import write_dataset
    from panodic.twin.dataset_config import write_dataset_config

    out = tmp_path_factory.mktemp("conical_lens")
    lens = Lens(focal_length_mm=20.0, f_number=11.0, dist=(K1, 0.0, 0.0, 0.0, 0.0))
    rig = ConicalRig(lens=lens).scaled(SCALE)
    write_dataset(rig, out, states=("ref",), n_board_poses=5, supersample=1)
    meta = next(m for m in json.loads((out / "twin.json").read_text())["calibration"]
                if m["target"] == "checkerboard")
    keys = {"calibration.intrinsics": '"checkerboard"',
            "calibration.checkerboard_pattern":
                '"calibration/checkerboard_air/{camera}_pose*.tif"',
            "calibration.checkerboard_inner_corners": str(meta["inner_corners"]),
            "calibration.checkerboard_square_mm": f"{meta['square_mm']:.6g}",
            "formats": '["hdf5"]', "report": "false"}
    return write_dataset_config(rig, out, ["ref"], (0.5, 3.4, 10.6), overrides=keys), rig


def _annulus_errors(cals, rig):
    """RMS distance (px) per camera between the calibrated DLT views' and the true optics'
    pixels of points on the nominal 0.5 mm cylinder, z 4-10 mm (common handedness)."""
    from panodic.morph.handedness import flip_points_x

    th, z = np.meshgrid(np.linspace(-3.1, 3.1, 60), np.linspace(4.0, 10.0, 12))
    pts = np.column_stack([0.5 * np.cos(th.ravel()), 0.5 * np.sin(th.ravel()), z.ravel()])
    out = []
    for k, c in enumerate(cals):
        xt, okt = rig.views()[k][0].project(pts)
        if rig.reflections[k] % 2:
            xt = flip_points_x(xt, rig.lens.image_size[0])
        xc, okc = c.view("dlt").project(pts)
        ok = okt & okc
        out.append(float(np.sqrt(np.mean(np.sum((xt[ok] - xc[ok]) ** 2, axis=1)))))
    return out


def test_checkerboard_intrinsics_undo_the_lens_before_the_dlt(distorted, tmp_path):
    from panodic.pipelines.run_conical import ConicalRunner, cone_calibrations

    cfg_path, rig = distorted
    cfg = load_config(cfg_path)
    cal = ConicalRunner.calibrate(cfg)
    rep = cal.report
    assert rep["intrinsics"]["source"] == "checkerboard"
    for name, c in rep["intrinsics"]["cameras"].items():
        assert c["views"] == 5 and c["rms_px"] < 0.3, name
        assert c["fx_px"] == pytest.approx(rig.lens.K()[0, 0], rel=0.02)
    for name, lens in cal.refraction["intrinsics"].items():
        assert lens["dist"][0] == pytest.approx(K1, rel=0.25), name  # Zhang on 392 px images
    rms_cb = [c["rms_px"] for c in rep["cameras"].values()]
    # the same dots, the distortion ignored (a lens without it): the DLT cannot absorb it
    text = cfg_path.read_text().replace('intrinsics = "checkerboard"', 'intrinsics = "rig"')
    plain_dir = tmp_path / "plain"
    shutil.copytree(cfg_path.parent, plain_dir)
    # the lens as a lab that knows no distortion describes it ([rig.lens] distortion zeros)
    text, n = re.subn(r"^distortion = \[[^\]]*\]", "distortion = [0.0, 0.0, 0.0, 0.0, 0.0]",
                      text, flags=re.M)
    assert n == 1
    (plain_dir / "panodic.toml").write_text(text)
    plain = ConicalRunner.calibrate(load_config(plain_dir / "panodic.toml"))
    rms_plain = [c["rms_px"] for c in plain.report["cameras"].values()]
    # on the dots alone (three rings at nearly one image radius) the DLT absorbs the
    # distortion: both fit them alike; it shows in the annulus, at other image radii
    assert max(rms_cb) < 0.25 and max(rms_plain) < 0.25
    names = list(cfg["images"]["cameras"])
    err_cb = _annulus_errors(cone_calibrations(cal, names), rig)
    err_plain = _annulus_errors(cone_calibrations(plain, names), rig)
    print(f"cone-dot DLT RMS {np.round(rms_cb, 3)} / {np.round(rms_plain, 3)} px; annulus "
          f"pixels off the true optics {np.round(err_cb, 3)} / {np.round(err_plain, 3)} px "
          "(checkerboard intrinsics / distortion ignored)")
    # measured 0.34-0.55 px (the DLT's own water model at this scale) against 1.08-1.12 px
    assert max(err_cb) < 0.6 * min(err_plain)
    # the calibration file keeps the lens: the views rebuilt from it are the calibrated ones
    back = cone_calibrations(cal, list(cfg["images"]["cameras"]))
    from panodic.pipelines.conical_io import calibrate_cameras

    assert all(type(c.camera).__name__ == "DistortedDLTCamera" for c in back)
    pts = np.column_stack([0.5 * np.cos(np.linspace(-3, 3, 40)),
                           0.5 * np.sin(np.linspace(-3, 3, 40)), np.linspace(4, 10, 40)])
    intr = [back[k].camera.intrinsics for k in range(4)]
    paths = [str(cfg.resolve(f"calibration/cone_dots_water/cam{k}.tif")) for k in range(1, 5)]
    mem = calibrate_cameras(paths, rig, intrinsics=intr)
    for a, b in zip(mem, back, strict=True):
        xa, oka = a.view("dlt").project(pts)
        xb, okb = b.view("dlt").project(pts)
        assert np.array_equal(oka, okb) and oka.mean() > 0.9
        assert np.allclose(xa[oka], xb[okb], atol=1e-6, rtol=0)


def test_the_checkerboard_keys_are_used_not_ignored(distorted):
    from panodic.pipelines.run_conical import ConicalRunner

    cfg_path, _ = distorted
    bad = cfg_path.parent / "no_boards.toml"
    bad.write_text(cfg_path.read_text().replace("checkerboard_air/{camera}_pose*.tif",
                                                "no_boards/{camera}_pose*.tif"))
    with pytest.raises(ConfigError, match="calibration.checkerboard_pattern"):
        ConicalRunner.calibrate(load_config(bad))
