"""What a described rig sees (``panodic rig check``): traced arcs and common ROIs against the
paper's figures and the closed-form Fig. 2 geometry, problems named by key, the CLI."""

import json
import math
import tomllib

import numpy as np
import pytest

from panodic.cli.main import main
from panodic.design import geometry as geo
from panodic.io.config import load_rig, validate
from panodic.io.config_templates import set_key, template
from panodic.rigs import BiprismRig, SurroundRig
from panodic.rigs._common import Lens
from panodic.rigs.coverage import rig_coverage

STEP_DEG = 0.1  # azimuth bins of the traced coverage: a traced arc is exact to one bin
POST_RADIUS_MM = 6.35  # the paper's 12.7 mm steel post


def _names(rig):
    return [f"cam{k + 1}" for k in range(rig.n_cameras)]


def test_surround_common_roi_is_the_papers_fig_3():
    """Four cameras 90° apart at 260 mm, f = 7.6 mm, on the 12.7 mm post (paper Fig. 3 (a)):
    "the common ROI has a horizontal size of 129 pixels and covers ... about 87°"; the traced
    figures equal the closed-form ones (design.geometry) to one azimuth bin / 0.5 px."""
    rig = SurroundRig(4, 260.0, lens=Lens(focal_length_mm=7.6))
    cov = rig_coverage(rig, _names(rig), POST_RADIUS_MM, (-3.0, 3.0), step_deg=STEP_DEG)
    theta = math.pi / 2
    phi = math.degrees(float(geo.common_roi_angle(260.0, POST_RADIUS_MM, theta)))
    width = float(geo.common_roi_width_px(260.0, POST_RADIUS_MM, theta, 7.6, 0.0014))
    arc = math.degrees(2 * float(geo.visible_half_angle(260.0, POST_RADIUS_MM)))
    assert phi == pytest.approx(87.2, abs=0.05) and width == pytest.approx(129.0, abs=0.5)
    for v in cov.views:
        assert v.arc_deg == pytest.approx(arc, abs=STEP_DEG)
    assert len(cov.neighbours) == 4
    for c in cov.neighbours:
        assert c.deg == pytest.approx(phi, abs=STEP_DEG)
        assert c.width_px == pytest.approx((width, width), abs=0.5)
    # four cameras leave the azimuth facing each camera to that camera alone (paper: "a
    # four-camera configuration is inadequate for a 360-deg measurement")
    assert cov.multi_view_deg == pytest.approx(360.0 - 4 * (180.0 - arc), abs=4 * STEP_DEG)
    assert any("seen by fewer than two views" in p for p in cov.problems())


def test_five_cameras_at_point_m_cover_the_whole_circle():
    """The paper's point M: five cameras at 74 mm, M = 0.18: common ROI > 72° (360° in 3-D)."""
    rig = SurroundRig(5, 74.0, lens=Lens(focal_length_mm=0.18 * 74.0))
    cov = rig_coverage(rig, _names(rig), POST_RADIUS_MM, (-3.0, 3.0), step_deg=STEP_DEG)
    phi = math.degrees(float(geo.common_roi_angle(74.0, POST_RADIUS_MM, 2 * math.pi / 5)))
    assert all(c.deg == pytest.approx(phi, abs=STEP_DEG) for c in cov.neighbours)
    assert cov.multi_view_deg == 360.0 and cov.problems() == []


def test_biprism_half_views_mirror_each_other_about_their_camera():
    """Eight half-views through the bath: each camera's two halves see arcs symmetric about its
    azimuth, the eight arcs are the same size, and the ring covers 360° in 3-D."""
    rig = BiprismRig().scaled(0.2)
    cov = rig_coverage(rig, _names(rig), 7.5, (-8.0, 8.0), step_deg=0.5)
    arcs = [v.arc_deg for v in cov.views]
    assert max(arcs) - min(arcs) <= 0.5 and 150 < arcs[0] < 180
    for k in range(4):
        a, b = cov.views[2 * k].centre_deg, cov.views[2 * k + 1].centre_deg
        cam_az = 45.0 + 90.0 * k
        assert ((a + b) / 2) % 360 == pytest.approx(cam_az, abs=0.5)
        assert abs(b - a) > 10  # the two halves look from either side of the corner
    assert cov.multi_view_deg == 360.0 and cov.problems() == []


def test_a_camera_that_misses_the_sample_is_named():
    text = template("surround")
    text = set_key(text, "rig.cameras.cam2.aim_mm", "[0.0, 520.0, 0.0]")  # faces away
    cfg = validate(tomllib.loads(text))
    rig = load_rig(cfg)
    cov = rig_coverage(rig, cfg["images"]["cameras"], 6.35, (-3.0, 3.0))
    problems = cov.problems()
    assert any(p.startswith("cam2 does not see the sample: check rig.cameras.cam2.position_mm")
               for p in problems), problems


def test_rig_check_cli_draws_and_prints(tmp_path, capsys):
    path = tmp_path / "lab.toml"
    path.write_text(template("surround"))
    png = tmp_path / "rig.png"
    assert main(["rig", "check", str(path), "--out", str(png)]) == 0
    out = capsys.readouterr().out
    assert "cam1 & cam2: 88 deg, 129 / 129 px wide" in out  # 1° bins of the 87.2°, 129 px
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["rig", "check", str(path), "--out", str(png), "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in figures["cameras"]] == ["cam1", "cam2", "cam3", "cam4"]
    assert figures["common_roi"][0]["deg"] == pytest.approx(88.0)
    assert np.isfinite(figures["views"][0]["mm_per_px"])


@pytest.mark.parametrize("edit, message", [
    (lambda t: set_key(t, "rig.sample_z_range_mm", "[]"),
     "rig check needs the sample it checks the views against: set rig.sample_radius_mm and "
     "rig.sample_z_range_mm"),
    (lambda t: set_key(t, "rig.cameras.cam3.position_mm", "[1.0, 2.0, 0.0]"),
     "rig.cameras.cam3.position_mm [1.0, 2.0, 0.0] is inside the sample"),
])
def test_rig_check_refuses_what_it_cannot_check(edit, message, tmp_path, capsys):
    path = tmp_path / "lab.toml"
    path.write_text(edit(template("surround")))
    assert main(["rig", "check", str(path), "--out", str(tmp_path / "rig.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "rig.png").exists()


def test_scale_at_the_middle_of_each_arc():
    """mm/px along the axis where each view's arc is centred (arcs across 0° included): the
    surround cameras at 260 mm, f = 7.6 mm, 1.4 um pixels see 260 - 6.35 mm away
    0.0014 * 253.65 / 7.6 = 0.0467 mm/px, every camera alike."""
    rig = SurroundRig(4, 260.0, lens=Lens(focal_length_mm=7.6))
    cov = rig_coverage(rig, _names(rig), POST_RADIUS_MM, (-3.0, 3.0), step_deg=STEP_DEG)
    want = 0.0014 * (260.0 - POST_RADIUS_MM) / 7.6
    assert [v.mm_per_px for v in cov.views] == pytest.approx([want] * 4, rel=1e-3)


def test_rig_check_names_a_rig_it_does_not_draw(tmp_path, capsys):
    path = tmp_path / "pair.toml"
    path.write_text(template("stereo"))
    assert main(["rig", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the stereo rig's sample faces its cameras" in err[0], err
