"""VTK files read back with meshio (ParaView's formats): point counts and every field equal."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from panodic.errors import InputError
from panodic.io.results import SurfaceResults, state_from_strain
from panodic.io.vtk import write_pvd, write_time_series, write_vtu
from panodic.surface.mesh import tube_mesh
from panodic.surface.strain import smoothed_strain, triangle_strain


def _results(n_states=3):
    psi = np.linspace(-np.pi, np.pi, 40, endpoint=False)
    P, Z = np.meshgrid(psi, np.linspace(0, 5, 12))
    ref = np.column_stack([4 * np.cos(P.ravel()), 4 * np.sin(P.ravel()), Z.ravel()])
    axis = ([0, 0, 0], [0, 0, 1])
    tri = tube_mesh(ref, *axis)
    states = []
    for k in range(n_states):
        cur = ref * [1 + 0.02 * k, 1 + 0.02 * k, 1 + 0.01 * k]
        quality = {"zncc": np.linspace(0.9, 1.0, len(ref))}
        states.append(
            state_from_strain(
                f"s{k}",
                cur,
                triangle_strain(ref, cur, tri, axis=axis),
                smoothed_strain(ref, cur, 2.0, axis=axis),
                reference_points=ref,
                quality=quality,
            )
        )
    return SurfaceResults(triangles=tri, states=tuple(states))


def test_vtu_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(20, 3))
    tri = np.array([[0, 1, 2], [2, 3, 4], [5, 6, 7]])
    pd = {
        "E1": rng.normal(size=20),
        "dir": rng.normal(size=(20, 3)),
        "valid": rng.random(20) > 0.5,
        "tensor": rng.normal(size=(20, 2, 2)),
    }
    cd = {"area": rng.random(3), "n": np.arange(3, dtype=np.int32)}
    path = write_vtu(tmp_path / "m.vtu", pts, tri, pd, cd)
    m = meshio.read(path)
    np.testing.assert_allclose(m.points, pts, rtol=0, atol=0)
    np.testing.assert_array_equal(m.cells_dict["triangle"], tri)
    np.testing.assert_allclose(m.point_data["E1"], pd["E1"])
    np.testing.assert_allclose(m.point_data["dir"], pd["dir"])
    np.testing.assert_array_equal(m.point_data["valid"], pd["valid"].astype(np.uint8))
    np.testing.assert_allclose(m.point_data["tensor"], pd["tensor"].reshape(20, 4))
    np.testing.assert_allclose(m.cell_data["area"][0], cd["area"])
    with pytest.raises(InputError):
        write_vtu(tmp_path / "bad.vtu", pts, tri, {"E1": np.zeros(19)})


def test_time_series_every_state_and_field(tmp_path):
    res = _results()
    pvd = write_time_series(tmp_path / "vtk", res, times=[0.0, 1.5, 3.0])
    root = ET.parse(pvd).getroot()
    datasets = root.findall("./Collection/DataSet")
    assert root.attrib["type"] == "Collection" and len(datasets) == len(res.states)
    assert [float(d.attrib["timestep"]) for d in datasets] == [0.0, 1.5, 3.0]
    for d, state in zip(datasets, res.states, strict=True):
        m = meshio.read(pvd.parent / d.attrib["file"])
        assert len(m.points) == len(state.points)
        np.testing.assert_allclose(m.points, state.points)
        np.testing.assert_array_equal(m.cells_dict["triangle"], res.triangles)
        for k, v in state.point_fields.items():
            np.testing.assert_allclose(
                m.point_data[k], np.asarray(v, float).reshape(len(v), -1).squeeze(), equal_nan=True
            )
        for k, v in state.quality.items():
            np.testing.assert_allclose(m.point_data[f"quality_{k}"], v)
        for k, v in state.cell_fields.items():
            np.testing.assert_allclose(m.cell_data[k][0], v, equal_nan=True)
        np.testing.assert_allclose(
            m.point_data["displacement_from_reference_mm"], state.points - res.states[0].points
        )
    with pytest.raises(InputError):
        write_time_series(tmp_path / "x", res, times=[0.0])


def test_pvd_escapes_names(tmp_path):
    path = write_pvd(tmp_path / "a.pvd", [(0, 'we"ird&.vtu')])
    assert ET.parse(path).getroot().find("./Collection/DataSet").attrib["file"] == 'we"ird&.vtu'


def test_series_fills_missing_fields_and_leaves_nan_points_out_of_the_cells(tmp_path):
    full = _results(2)
    ref_pts = full.states[0].points.copy()
    ref_pts[5] = np.nan  # an unmeasured point
    tri = full.triangles
    bare = state_from_strain("reference", ref_pts)  # no strain fields at all
    res = SurfaceResults(triangles=tri, states=(bare, full.states[1]))
    pvd = write_time_series(tmp_path, res)
    m0 = meshio.read(tmp_path / "state_0000_reference.vtu")
    m1 = meshio.read(tmp_path / "state_0001_s1.vtu")
    assert set(m0.point_data) == set(m1.point_data) and set(m0.cell_data) == set(m1.cell_data)
    # the point keeps its row (same numbering in every step), NaN, flagged, in no cell
    assert len(m0.points) == len(ref_pts) and pvd.exists()
    for m in (m0, m1):
        assert np.isnan(m.points[5]).all() and m.point_data["valid"][5] == 0
        assert not np.isin(m.cells_dict["triangle"], 5).any()
        assert np.isfinite(np.delete(m.points, 5, axis=0)).all()
    assert len(m1.cells_dict["triangle"]) == np.all(np.arange(len(ref_pts))[tri] != 5, 1).sum()
    assert np.all(np.isnan(m0.cell_data["E1"][0])) and np.isfinite(m1.cell_data["E1"][0]).all()
