"""The conical sample's speckle: isotropic (airbrushed) by default, pre-distorted on request."""

import json
import math

import pytest

from panodic.cli.main import main
from panodic.errors import InputError
from panodic.rigs import BiprismRig, ConicalRig
from panodic.synth.scene_conical import cone_speckle_size, describe_cone_speckle
from panodic.synth.scenes import make_sample
from panodic.synth.texture import SpeckleTexture, StretchedTexture


def test_the_artery_is_airbrushed_round_unless_asked_otherwise():
    rig = ConicalRig()
    iso = make_sample(rig, "artery").texture
    assert isinstance(iso, SpeckleTexture)
    assert iso.period_u_mm == pytest.approx(2 * math.pi * 0.5)  # periodic around the tube
    # 4 px across the streaks (along the axis) at the paper's resolution: 54 um dots
    assert iso.dot_size_mm == pytest.approx(4 * rig.mm_per_px_axial(), rel=1e-12)
    pre = make_sample(rig, "cylinder", texture="prestretched").texture
    assert isinstance(pre, StretchedTexture) and pre.u_scale == 12.0
    with pytest.raises(InputError, match="not available for the biprism rig"):
        make_sample(BiprismRig(), "post", texture="prestretched")
    with pytest.raises(InputError, match="not available for the conical rig"):
        make_sample(rig, "artery", texture="painted")


def test_the_dot_size_is_stated_in_um_and_in_pixels_along_and_across_the_streaks():
    rig = ConicalRig()
    info = cone_speckle_size(rig, 4.0, 0.5, (3.0, 11.0))
    assert info["dot_fwhm_um"] == pytest.approx(54.0, abs=0.5)
    # across: 4 px at the middle; along: z / r times more (the mirror's circumferential gain)
    assert info["across_streak_px"][1] == pytest.approx(4.0, rel=0.01)
    for z, a, c in zip(info["z_mm"], info["across_streak_px"], info["along_streak_px"],
                       strict=True):
        assert c == pytest.approx(a * z / 0.5)
    assert info["along_streak_px"][0] > 20 and info["along_streak_px"][2] > 80
    line = describe_cone_speckle(info)
    assert "isotropic" in line and "54 um" in line
    pre = cone_speckle_size(rig, 4.0, 0.5, (3.0, 11.0), texture="prestretched")
    assert "not physical" in describe_cone_speckle(pre).lower()
    assert pre["along_streak_px"][1] == pytest.approx(info["along_streak_px"][1] / 12)


def test_synth_records_the_texture_and_says_the_other_one_is_not_physical(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["synth", "--help"])
    assert "NOT PHYSICAL" in capsys.readouterr().out
    out = tmp_path / "pdic"
    rc = main(["synth", "conical", "--out", str(out), "--states", "ref", "--scale", "0.05",
               "--no-calibration", "--quiet"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "isotropic (airbrushed) speckle" in printed and "px at z" in printed
    assert json.loads((out / "twin.json").read_text())["sample"]["texture"] == "isotropic"
    rc = main(["synth", "biprism", "--out", str(tmp_path / "b"), "--texture", "prestretched",
               "--states", "ref", "--scale", "0.05", "--no-calibration", "--quiet"])
    assert rc == 2 and "not available for the biprism rig" in capsys.readouterr().err
