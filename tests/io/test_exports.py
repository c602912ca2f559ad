"""PLY and CSV exports read back (meshio for PLY, numpy for CSV)."""

import meshio
import numpy as np
import pytest

from panodic.errors import InputError
from panodic.io.exports import write_csv, write_ply


@pytest.mark.parametrize("binary", [True, False])
def test_ply_mesh_with_fields(tmp_path, binary):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(30, 3))
    tri = rng.integers(0, 30, size=(12, 3))
    fields = {"E1": rng.normal(size=30), "dir1": rng.normal(size=(30, 3))}
    path = write_ply(tmp_path / "m.ply", pts, tri, fields, binary=binary)
    m = meshio.read(path)
    np.testing.assert_allclose(m.points, pts, rtol=1e-15)
    np.testing.assert_array_equal(m.cells_dict["triangle"], tri)
    np.testing.assert_allclose(m.point_data["E1"], fields["E1"], rtol=1e-15)
    for k in range(3):
        np.testing.assert_allclose(m.point_data[f"dir1_{k}"], fields["dir1"][:, k], rtol=1e-15)


def test_ply_point_cloud_only(tmp_path):
    pts = np.arange(12.0).reshape(4, 3)
    m = meshio.read(write_ply(tmp_path / "c.ply", pts))
    np.testing.assert_array_equal(m.points, pts)


def test_csv_points_and_fields(tmp_path):
    pts = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.5]])
    fields = {
        "E1": np.array([0.001, np.nan]),
        "u_mm": np.array([[1, 2, 3], [4, 5, 6]], float),
        "valid": np.array([True, False]),
    }
    path = write_csv(tmp_path / "p.csv", pts, fields)
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["index", "x_mm", "y_mm", "z_mm", "E1", "u_mm_0", "u_mm_1", "u_mm_2", "valid"]
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    np.testing.assert_allclose(data[:, 1:4], pts)
    np.testing.assert_allclose(data[:, 4], fields["E1"], equal_nan=True)
    np.testing.assert_allclose(data[:, 5:8], fields["u_mm"])
    np.testing.assert_array_equal(data[:, 8], [1, 0])
    with pytest.raises(InputError):
        write_csv(tmp_path / "q.csv", pts, {"bad name": np.zeros(2)})
    with pytest.raises(InputError):
        write_csv(tmp_path / "q.csv", pts, {"E1": np.zeros(3)})
