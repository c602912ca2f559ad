"""StateMeasurement round-trips through the stored state files, and surface_results (the one
assembly step) gives the known strain of a uniformly stretched cylinder."""

import tomllib

import numpy as np
import pytest

from panodic.io.config import validate
from panodic.io.config_templates import template
from panodic.io.result_fields import PointStatus
from panodic.pipelines.measurement import StateMeasurement
from panodic.pipelines.sequence import load_state, save_state
from panodic.pipelines.surface_results import surface_results
from panodic.surface.mesh import lattice_triangles


def _state(points, valid, **kw):
    n = len(points)
    status = np.where(valid, PointStatus.MEASURED, PointStatus.NOT_MATCHED).astype(np.int8)
    return StateMeasurement(np.where(valid[:, None], points, np.nan), valid, status,
                            np.full(n, 1e-3), np.full(n, 50.0), np.full(n, 3, np.int64), **kw)


def _cylinder(radius_mm=5.0, rows=20, cols=36):
    phi = np.linspace(0, 2 * np.pi, cols, endpoint=False)
    z = np.linspace(-5.0, 5.0, rows)
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    return np.column_stack([radius_mm * np.cos(pp.ravel()), radius_mm * np.sin(pp.ravel()),
                            zz.ravel()]), (rows, cols)


def test_a_state_round_trips_through_its_file_exactly(tmp_path):
    pts, _ = _cylinder()
    valid = np.ones(len(pts), bool)
    valid[::7] = False
    m = _state(pts, valid, seconds=1.5, displacement_mm=np.zeros_like(pts),
               data={"grid_shape": np.array([20, 36]), "note": np.array("text")})
    save_state(tmp_path, "s", m.to_arrays())
    back = StateMeasurement.from_arrays(load_state(tmp_path, "s"))
    for name in ("points", "valid", "status", "ray_gap_mm", "conditioning", "n_rays",
                 "displacement_mm"):
        assert np.array_equal(getattr(back, name), getattr(m, name), equal_nan=True), name
    assert back.seconds == 1.5 and back.n_valid == m.n_valid
    assert np.array_equal(back.data["grid_shape"], [20, 36]) and str(back.data["note"]) == "text"
    assert np.all(np.isnan(back.points[~valid]))  # a failed point is NaN, not a position
    with pytest.raises(ValueError, match="valid has 3 rows"):
        StateMeasurement(pts, valid[:3], m.status, m.ray_gap_mm, m.conditioning, m.n_rays)


def test_surface_results_gives_the_strain_of_a_uniform_stretch():
    """Radius x 1.1 and length x 1.05: E_cc = (1.1^2 - 1) / 2, E_aa = (1.05^2 - 1) / 2 exactly
    on every triangle (a uniform stretch of a cylinder is affine per triangle in its tangent
    plane up to the chord / arc difference: 0.1 % of the strain at 36 points round)."""
    ref_pts, shape = _cylinder()
    cur_pts = ref_pts * np.array([1.1, 1.1, 1.05])
    valid = np.ones(len(ref_pts), bool)
    tri = lattice_triangles(shape, valid)
    cfg = validate(tomllib.loads(template("surround").replace("gauge_length_mm = 2.0",
                                                              "gauge_length_mm = 3.0")))
    measured = {"ref": _state(ref_pts, valid), "grow": _state(cur_pts, valid)}
    res = surface_results(cfg, ["ref", "grow"], measured, tri, [], axis=([0, 0, 0], [0, 0, 1]))
    grow = res.states[1]
    e_cc, e_aa = (1.1**2 - 1) / 2, (1.05**2 - 1) / 2
    assert np.nanmedian(grow.cell_fields["E_cc"]) == pytest.approx(e_cc, rel=2e-3)
    assert np.nanmedian(grow.cell_fields["E_aa"]) == pytest.approx(e_aa, rel=2e-3)
    inner = np.abs(ref_pts[:, 2]) < 3.0  # a full gauge window
    assert np.nanmedian(grow.point_fields["smoothed_E_cc"][inner]) == pytest.approx(e_cc, rel=2e-3)
    assert np.allclose(grow.point_fields["displacement_mm"], cur_pts - ref_pts)
    assert np.allclose(res.states[0].point_fields["radius_mm"], 5.0)
    assert np.array_equal(grow.status, measured["grow"].status)
    assert "position_sd_mm" in grow.point_fields


def test_the_views_matches_round_trip_and_reach_the_results_file(tmp_path):
    from panodic.io.results import load_results, save_results

    pts, shape = _cylinder()
    n = len(pts)
    valid = np.ones(n, bool)
    seen = np.column_stack([np.ones(n, bool), np.arange(n) % 3 > 0])
    zncc = np.where(seen, 0.95, 0.0)  # set to NaN where not seen
    m = _state(pts, valid).with_views(("cam1", "cam2"), seen, zncc)
    assert np.array_equal(np.isnan(m.zncc_per_view), ~seen)
    save_state(tmp_path, "s", m.to_arrays())
    back = StateMeasurement.from_arrays(load_state(tmp_path, "s"))
    assert back.view_names == ("cam1", "cam2")
    assert np.array_equal(back.seen_per_view, seen)
    assert np.array_equal(back.zncc_per_view, m.zncc_per_view, equal_nan=True)
    cfg = validate(tomllib.loads(template("surround")))
    res = surface_results(cfg, ["ref"], {"ref": back}, lattice_triangles(shape), [])
    save_results(tmp_path / "r.h5", res)
    loaded = load_results(tmp_path / "r.h5")
    assert loaded.metadata["views"] == ["cam1", "cam2"]
    q = loaded.states[0].quality
    assert np.array_equal(q["seen_per_view"], seen)
    assert np.array_equal(q["zncc_per_view"], m.zncc_per_view, equal_nan=True)
    import h5py

    with h5py.File(tmp_path / "r.h5") as f:
        assert f["states/0000/quality/zncc_per_view"].attrs["units"] == "1"
        assert f["states/0000/quality/seen_per_view"].attrs["units"] == ""
    with pytest.raises(ValueError, match="zncc_per_view must be NaN where"):
        StateMeasurement(m.points, m.valid, m.status, m.ray_gap_mm, m.conditioning, m.n_rays,
                         view_names=("cam1", "cam2"), seen_per_view=seen,
                         zncc_per_view=np.full((n, 2), 0.9))
    with pytest.raises(ValueError, match=r"seen_per_view must be \(720, 2\)"):
        StateMeasurement(m.points, m.valid, m.status, m.ray_gap_mm, m.conditioning, m.n_rays,
                         view_names=("cam1", "cam2"), seen_per_view=seen[:, :1],
                         zncc_per_view=m.zncc_per_view)
