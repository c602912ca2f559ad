"""Per-point validity in every export: a point that was not measured is NaN (absent in PLY), with
its ``valid`` flag and ``status`` in every file; statistics and figures use valid points only.

The results are a tube with one state inflated; a few points of the inflated state were not
tracked, as a runner reports them (valid False; the ring runner used to leave such a point at its
reference position with zero displacement, which the exports then showed as data).
"""

import json
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest

from panodic.io.results import (
    PointStatus,
    StateResult,
    SurfaceResults,
    load_results,
    save_results,
    units_of,
)
from panodic.report.outputs import write_outputs
from panodic.surface.mesh import tube_mesh
from panodic.surface.strain import triangle_strain

AXIS = (np.zeros(3), np.array([0.0, 0.0, 1.0]))
FAILED = np.array([7, 8, 9, 130])  # rows of the inflated state that were not tracked


def _results(failed=FAILED):
    psi, z = np.meshgrid(np.linspace(-np.pi, np.pi, 36, endpoint=False), np.arange(10) * 0.5)
    ref = np.column_stack([4 * np.cos(psi.ravel()), 4 * np.sin(psi.ravel()), z.ravel()])
    tri = tube_mesh(ref, *AXIS)
    cur = ref * [1.1, 1.1, 1.0]
    ok = np.ones(len(ref), bool)
    ok[failed] = False
    # as a runner used to report them: the failed points at their reference position, zero
    # displacement, zero strain, and finite quality values
    pts = np.where(ok[:, None], cur, ref)
    disp = np.where(ok[:, None], cur - ref, 0.0)
    ts = triangle_strain(ref, pts, tri, axis=AXIS)
    r = np.linalg.norm(pts[:, :2], axis=1)
    status = np.where(ok, PointStatus.MEASURED, PointStatus.NOT_TRACKED)
    states = (
        StateResult("ref", ref, np.ones(len(ref), bool),
                    {"radius_mm": np.linalg.norm(ref[:, :2], axis=1)}, {},
                    {"max_ray_distance_mm": np.full(len(ref), 0.01)}),
        StateResult("inflate", pts, ok,
                    {"displacement_mm": disp, "radius_mm": r, "smoothed_E1": np.where(ok, .1, 0.),
                     "n_window": np.full(len(ref), 12, np.int64)},
                    {"E1": ts.E1, "E_cc": ts.E_cc},
                    {"max_ray_distance_mm": np.full(len(ref), 0.02)}, status),
    )
    return SurfaceResults(tri, states)


def test_invalid_points_are_nan_with_their_status():
    res = _results()
    s = res.state("inflate")
    assert not s.valid[FAILED].any() and s.valid.sum() == len(s.valid) - len(FAILED)
    assert np.isnan(s.points[FAILED]).all() and np.isfinite(s.points[s.valid]).all()
    for name in ("displacement_mm", "radius_mm", "smoothed_E1"):
        assert np.isnan(s.point_fields[name][FAILED]).all(), name
        assert np.isfinite(s.point_fields[name][s.valid]).all(), name
    assert (s.point_fields["n_window"] == 12).all()  # integer fields are kept as they are
    assert (s.status[FAILED] == PointStatus.NOT_TRACKED).all() and (s.status[s.valid] == 0).all()
    # every triangle with a failed corner has no strain; the others keep theirs
    bad = ~np.all(s.valid[res.triangles], axis=1)
    assert bad.sum() >= len(FAILED) and np.isnan(s.cell_fields["E1"][bad]).all()
    assert np.isfinite(s.cell_fields["E1"][~bad]).all()
    # a valid flag without a status gives NOT_MEASURED; NaN coordinates are never valid
    bare = StateResult("x", np.array([[0.0, 0, 0], [np.nan, 0, 0]]), np.array([False, True]))
    assert list(bare.valid) == [False, False]
    assert list(bare.status) == [PointStatus.NOT_MEASURED] * 2


def test_a_point_invalid_in_the_reference_has_no_displacement():
    res = _results(failed=np.array([], int))
    ref = res.states[0]
    ok = ref.valid.copy()
    ok[3] = False
    res = SurfaceResults(res.triangles, (StateResult("ref", ref.points, ok), res.states[1]))
    s = res.states[1]
    assert not s.valid[3] and s.status[3] == PointStatus.REFERENCE_NOT_MEASURED
    assert np.isnan(s.point_fields["displacement_mm"][3]).all()


def test_hdf5_carries_status_and_units(tmp_path):
    path = save_results(tmp_path / "r.h5", _results())
    with h5py.File(path) as f:
        codes = json.loads(f.attrs["status_codes"])
        assert codes[str(int(PointStatus.NOT_TRACKED))] == "NOT_TRACKED"
        g = f["states/0001"]
        assert g.attrs["name"] == "inflate"
        np.testing.assert_array_equal(g["status"][FAILED], PointStatus.NOT_TRACKED)
        assert np.isnan(g["points"][()][FAILED]).all()
        assert np.isnan(g["point_fields/displacement_mm"][()][FAILED]).all()
        units = {}
        f.visititems(lambda n, o: units.__setitem__(n, o.attrs.get("units"))
                     if isinstance(o, h5py.Dataset) and n.startswith("states/0001") else None)
    assert units["states/0001/points"] == "mm"
    assert units["states/0001/point_fields/displacement_mm"] == "mm"
    assert units["states/0001/cell_fields/E1"] == "1"
    assert units["states/0001/quality/max_ray_distance_mm"] == "mm"
    assert units["states/0001/valid"] == "" and units["states/0001/status"] == ""
    assert all(v is not None for v in units.values())  # every dataset says its unit
    back = load_results(path).state("inflate")
    np.testing.assert_array_equal(back.status, _results().state("inflate").status)


@pytest.mark.parametrize("name, unit", [("angle_rad", "rad"), ("source_xy_px", "px"),
                                        ("smoothed_E_cc", "1"), ("conditioning", "1"),
                                        ("n_rays", "1"), ("seconds", "s"), ("source_view", "")])
def test_units_of_names(name, unit):
    assert units_of(name) == unit


def test_every_export_shows_failed_points_as_missing(tmp_path):
    res = _results()
    written = write_outputs(res, tmp_path, formats=("hdf5", "vtk", "csv", "ply"), report=True)
    ok = res.state("inflate").valid
    # CSV: valid and status columns, displacement components, NaN where not measured
    csv = tmp_path / "csv" / "inflate.csv"
    header = csv.read_text().splitlines()[0].split(",")
    for col in ("valid", "status", "displacement_x_mm", "displacement_y_mm", "displacement_z_mm",
                "x_mm", "radius_mm", "E1"):
        assert col in header, col
    data = np.genfromtxt(csv, delimiter=",", skip_header=1)
    col = {n: data[:, k] for k, n in enumerate(header)}
    np.testing.assert_array_equal(col["valid"], ok.astype(float))
    np.testing.assert_array_equal(col["status"][FAILED], PointStatus.NOT_TRACKED)
    for name in ("x_mm", "displacement_x_mm", "radius_mm", "E1"):
        assert np.isnan(col[name][FAILED]).all(), name
    assert np.allclose(col["displacement_x_mm"][ok], 0.1 * res.states[0].points[ok, 0])
    # PLY: the failed points are absent, and so are the faces through them
    ply = meshio.read(tmp_path / "ply" / "inflate.ply")
    assert len(ply.points) == ok.sum() and np.isfinite(ply.points).all()
    np.testing.assert_array_equal(ply.point_data["index"], np.flatnonzero(ok))
    assert len(ply.cells_dict["triangle"]) == np.all(ok[res.triangles], axis=1).sum()
    # VTK: same numbering, NaN coordinates and fields, valid 0, status, no cell through them;
    # the time steps carry the state names
    pvd = ET.parse(written["vtk"]).getroot().findall("./Collection/DataSet")
    assert [d.attrib["name"] for d in pvd] == ["ref", "inflate"]
    m = meshio.read(tmp_path / "vtk" / pvd[1].attrib["file"])
    assert "inflate" in pvd[1].attrib["file"]
    assert np.isnan(m.points[FAILED]).all() and len(m.points) == len(ok)
    assert (m.point_data["valid"][FAILED] == 0).all()
    np.testing.assert_array_equal(m.point_data["status"][FAILED], PointStatus.NOT_TRACKED)
    assert np.isnan(m.point_data["displacement_from_reference_mm"][FAILED]).all()
    assert not np.isin(m.cells_dict["triangle"], FAILED).any()
    assert np.isfinite(m.cell_data["E1"][0]).all()


def test_report_statistics_use_valid_points_only(tmp_path, monkeypatch):
    # the ray-gap histogram of a state counts its valid points only
    import panodic.report.figures as figures

    res = _results()
    seen = {}
    real = figures.error_histogram

    def spy(path, errors, **kw):
        seen[kw["title"]] = np.asarray(errors, float)
        return real(path, errors, **kw)

    monkeypatch.setattr(figures, "error_histogram", spy)
    write_outputs(res, tmp_path, formats=(), report=True)
    values = seen["inflate: ray gap of the triangulation (valid points)"]
    assert np.isfinite(values).sum() == res.state("inflate").valid.sum()
