"""The rig description a lab writes ([rig] tables): every rig type's keys rebuild its geometry,
"unknown" positions are assumed at the rig's default places, and bad descriptions are one-line
errors naming the key (``panodic config --check`` exits 2)."""

import tomllib

import numpy as np
import pytest

from panodic.cli.main import main
from panodic.errors import ConfigError
from panodic.io.config import load_rig, validate
from panodic.io.config_templates import set_key, template
from panodic.rigs import REGISTRY, BiprismRig, ConicalRig, SurroundRig, rig_type
from panodic.twin.dataset_config import dataset_config_text

ENTRIES = [pytest.param(t, id=t.name) for t in REGISTRY]
#: camera centres rebuilt from their description: TOML keeps a float's 17 digits (1 nm is far
#: below any nominal position a lab knows; the figure is the round trip's exactness)
ATOL_MM = 1e-9


def _same_cameras(a, b):
    for ca, cb in zip(a.cameras(), b.cameras(), strict=True):
        assert np.allclose(ca.center, cb.center, atol=ATOL_MM, rtol=0)
        assert np.allclose(ca.R, cb.R, atol=1e-12, rtol=0)
        assert np.allclose(ca.K, cb.K, atol=1e-9, rtol=0)
        assert tuple(ca.image_size) == tuple(cb.image_size)


@pytest.mark.parametrize("entry", ENTRIES)
def test_the_description_rebuilds_the_rig(entry):
    """geometry -> [rig] tables (as panodic synth writes them, through TOML) -> geometry."""
    rig = entry.geometry().scaled(0.2)
    extent = (0.6, 3.0, 11.0) if entry.name == "conical" else (7.5, -36.0, 36.0)
    cfg = validate(tomllib.loads(dataset_config_text(rig, ["ref"], extent)))
    back = load_rig(cfg)
    assert type(back) is type(rig) and back.n_cameras == rig.n_cameras
    _same_cameras(back, rig)
    # the scene's own views (bath, cone) are the same: one pixel's ray through each view
    for va, vb in zip(back.views(), rig.views(), strict=True):
        for a, b in zip(va, vb, strict=True):
            px = np.array([[0.5 * (a.image_size[0] - 1), 0.5 * (a.image_size[1] - 1)]])
            ra, rb = a.rays(px), b.rays(px)
            assert np.array_equal(ra.valid, rb.valid)
            assert np.allclose(ra.origins[ra.valid], rb.origins[rb.valid], atol=1e-9)


def test_biprism_bath_keys_reach_the_geometry():
    text = template("biprism")
    for key, value in {"rig.bath.inner_width_mm": "120.0", "rig.bath.wall_thickness_mm": "6.0",
                       "rig.bath.n_wall": "1.52", "rig.bath.n_liquid": "1.34",
                       "rig.bath.center_mm": "[1.0, -2.0, 3.0]", "rig.bath.yaw_deg": "2.0"}.items():
        text = set_key(text, key, value)
    bath = load_rig(validate(tomllib.loads(text))).bath()
    assert bath.inner_half_width_mm == 60.0 and bath.wall_thickness_mm == 6.0
    assert bath.n_wall == 1.52 and bath.n_liquid == 1.34
    assert bath.center.tolist() == [1.0, -2.0, 3.0] and bath.yaw_rad == pytest.approx(
        np.radians(2.0), abs=1e-15)


def test_conical_cone_keys_reach_the_geometry():
    """Radii and half-angle -> band heights; the apex offsets the camera positions."""
    text = template("conical")
    text = set_key(text, "rig.cone.half_angle_deg", "50.0")
    text = set_key(text, "rig.cone.apex_mm", "[10.0, 0.0, 5.0]")
    text = set_key(text, "rig.cameras.cam2.position_mm", "[10.0, 4.0, 205.0]")
    rig = load_rig(validate(tomllib.loads(text)))
    t = np.tan(np.radians(50.0))
    assert rig.mirror_h_range_mm == pytest.approx((1.5 / t, 12.0 / t), abs=1e-12)
    assert rig.dot_band_h_range_mm == pytest.approx((12.5 / t, 15.0 / t), abs=1e-12)
    # cam2's pinhole relative to the apex (the cone's frame)
    assert np.allclose(rig.virtual_cameras()[1].center, [0.0, 4.0, 200.0], atol=ATOL_MM)
    assert rig.reflections == (1, 0, 0, 0)  # mirrored: cam1 only


@pytest.mark.parametrize("geometry", [BiprismRig, SurroundRig, ConicalRig])
def test_unknown_positions_are_assumed_at_the_default_places(geometry):
    """Every camera "unknown": the rig type's default places (its paper rig)."""
    kind = geometry.kind
    text = template(kind)
    for k in range(geometry().n_cameras):
        text = set_key(text, f"rig.cameras.cam{k + 1}.position_mm", '"unknown"')
        text = set_key(text, f"rig.cameras.cam{k + 1}.aim_mm", '"unknown"')
    rig = load_rig(validate(tomllib.loads(text)))
    default = geometry()
    want = [c.center for c in getattr(default, "virtual_cameras", default.cameras)()]
    got = [c.center for c in getattr(rig, "virtual_cameras", rig.cameras)()]
    assert np.allclose(got, want, atol=ATOL_MM)
    assert not any(p.known for p in rig.placements)


def test_one_known_camera_places_the_unknown_ones_on_its_ring():
    """Biprism: cam1 typed at 300 mm on its diagonal; cam2..4 "unknown" follow its distance."""
    text = template("biprism")
    text = set_key(text, "rig.cameras.cam1.position_mm", "[212.1, 212.1, 0.0]")
    for k in (2, 3, 4):
        text = set_key(text, f"rig.cameras.cam{k}.position_mm", '"unknown"')
    rig = load_rig(validate(tomllib.loads(text)))
    d = [float(np.hypot(*c.center[:2])) for c in rig.cameras()]
    assert d == pytest.approx([np.hypot(212.1, 212.1)] * 4, abs=1e-9)
    az = np.degrees(np.arctan2([c.center[1] for c in rig.cameras()],
                               [c.center[0] for c in rig.cameras()])) % 360
    assert az == pytest.approx([45, 135, 225, 315], abs=1e-9)


BAD = [
    ("biprism", "rig.bath.wall_thickness_mm", "-5.0",
     "rig.bath.wall_thickness_mm must be a positive length in mm; got -5.0"),
    ("biprism", "rig.bath.n_wall", "0.9", "rig.bath.n_wall must be >= 1.0"),
    ("biprism", "rig.bath.n_liquid", "0.99", "rig.bath.n_liquid must be >= 1.0"),
    ("biprism", "rig.cameras.cam2.position_mm", "[10.0, 5.0, 0.0]",
     "rig.cameras.cam2.position_mm [10.0, 5.0, 0.0] is inside the bath"),
    ("biprism", "rig.cameras.cam2.position_mm", "[0.0, 260.0, 0.0]",
     "rig.cameras.cam2.position_mm [0.0, 260.0, 0.0] does not face a corner of the bath"),
    ("biprism", "rig.cameras.cam1.position_mm", '"far"',
     'rig.cameras.cam1.position_mm must be [x, y, z] in mm or "unknown"'),
    ("biprism", "rig.lens.pixel_pitch_mm", "0.0", "rig.lens.pixel_pitch_mm must be a positive"),
    ("biprism", "rig.lens.image_size_px", "[653.5, 490]", "rig.lens.image_size_px must be"),
    ("biprism", "rig.sample_radius_mm", "60.0", "rig.sample_radius_mm 60 does not fit in the bath"),
    ("surround", "rig.cameras.cam2.aim_mm", "[0.0, 260.0, 0.0]",
     "rig.cameras.cam2.aim_mm [0.0, 260.0, 0.0] is the camera's own position"),
    ("surround", "rig.cameras.cam2.aim_mm", "[0.0, 260.0, 200.0]",
     "rig.cameras.cam2.up [0.0, 0.0, 1.0] is along the optical axis"),
    ("conical", "rig.liquid.n_liquid", "0.5", "rig.liquid.n_liquid must be >= 1.0"),
    ("conical", "rig.cone.half_angle_deg", "95.0", "rig.cone.half_angle_deg must be < 90"),
    ("conical", "rig.cone.mirror_radius_range_mm", "[5.0, 2.0]",
     "rig.cone.mirror_radius_range_mm must be"),
    ("conical", "rig.cameras.cam3.position_mm", "[0.0, 0.0, 5.0]",
     "rig.cameras.cam3.position_mm [0.0, 0.0, 5.0] must lie above the liquid"),
    ("conical", "rig.liquid.level_mm", "10.0", "rig.liquid.level_mm 10 must lie above the cone"),
    ("surround", "rig.cameras.cam1.position_mm", "[1.0, 1.0, 0.0]",
     "rig.cameras.cam1.position_mm [1.0, 1.0, 0.0] is inside the sample"),
]


@pytest.mark.parametrize("kind, key, value, message", BAD,
                         ids=[f"{k}:{key}={v}" for k, key, v, _ in BAD])
def test_bad_descriptions_are_one_line_errors_naming_the_key(kind, key, value, message, tmp_path,
                                                             capsys):
    path = tmp_path / "panodic.toml"
    path.write_text(set_key(template(kind), key, value))
    assert main(["config", "--check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert str(path) in err[0] and message in err[0], err[0]


def test_camera_tables_are_named_after_the_cameras_of_the_images():
    """A camera without a table is wholly unknown (assumed); a table of no camera is a typo."""
    data = tomllib.loads(template("biprism"))
    data["rig"]["cameras"].pop("cam3")
    rig = load_rig(validate(data))
    assert [p.known for p in rig.placements] == [True, True, False, True]
    assert np.allclose(rig.cameras()[2].center, BiprismRig().cameras()[2].center, atol=ATOL_MM)
    data["rig"]["cameras"]["cam_3"] = {"position_mm": "unknown"}
    with pytest.raises(ConfigError, match=r"\[rig.cameras.cam_3\] describes a camera that "
                                          r"images.cameras does not list \(\['cam1', 'cam2', "
                                          r"'cam3', 'cam4'\]\): rename the table"):
        validate(data)
    data = tomllib.loads(template("biprism"))
    data["rig"]["bath"]["wal_thickness_mm"] = 5.0
    with pytest.raises(ConfigError, match=r"unknown key rig.bath.wal_thickness_mm; known keys in "
                                          r"\[rig.bath\]: inner_width_mm, wall_thickness_mm"):
        validate(data)


@pytest.mark.parametrize("entry", ENTRIES)
def test_the_template_documents_every_description_key(entry):
    """Every key of the rig type's description, with its unit in its name or its words."""
    text = template(entry.name)
    model = entry.description
    for key, f in model.model_fields.items():
        sub = f.annotation
        if key == "cameras":
            assert "[rig.cameras.cam1]" in text
            continue
        if isinstance(sub, type) and hasattr(sub, "model_fields"):
            assert f"[rig.{key}]" in text
            for inner in sub.model_fields:
                assert f"\n{inner} = " in text, f"rig.{key}.{inner}"
        else:
            assert f"\n{key} = " in text, f"rig.{key}"
    assert rig_type(entry.name).description is model
