"""write_outputs: every requested file exists, reads back, and the report embeds the figures."""

import numpy as np

from panodic.io.results import StateResult, SurfaceResults, load_results
from panodic.report.outputs import write_outputs
from panodic.surface.mesh import lattice_triangles
from panodic.surface.strain import triangle_strain


def _tube_results():
    th, z = np.meshgrid(np.linspace(0, 2 * np.pi, 48), np.linspace(0, 6, 20))
    ref = np.column_stack([0.5 * np.cos(th.ravel()), 0.5 * np.sin(th.ravel()), z.ravel()])
    tri = lattice_triangles(th.shape)
    cur = ref * [1.4, 1.4, 1.1]
    ts = triangle_strain(ref, cur, tri, axis=((0, 0, 0), (0, 0, 1)))
    states = (
        StateResult(
            "ref",
            ref,
            np.ones(len(ref), bool),
            quality={"ray_distance_mm": np.full(len(ref), 1e-3)},
        ),
        StateResult(
            "p120",
            cur,
            np.ones(len(ref), bool),
            point_fields={"displacement_mm": cur - ref},
            cell_fields={"E1": ts.E1, "E_cc": ts.E_cc, "E_aa": ts.E_aa},
        ),
    )
    return SurfaceResults(tri, states), ts


def test_write_outputs_writes_every_format_and_the_report(tmp_path):
    results, ts = _tube_results()
    written = write_outputs(results, tmp_path, formats=("hdf5", "vtk", "csv", "ply"))
    back = load_results(written["hdf5"])
    assert [s.name for s in back.states] == ["ref", "p120"]
    assert (tmp_path / "vtk" / "state.pvd").is_file()
    assert (tmp_path / "csv" / "p120.csv").read_text().splitlines()[0].startswith("index,x_mm")
    assert (tmp_path / "ply" / "ref.ply").is_file()
    page = written["report"].read_text()
    assert page.count("data:image/png;base64") >= 4  # radius maps, strain maps, histogram, 3-D
    # Exact inflation: the circumferential strain in the report is (1.4^2 - 1)/2 = 0.48.
    assert np.allclose(ts.E_cc[ts.valid], 0.48, atol=1e-9)
