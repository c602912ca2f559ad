"""Per-view coverage / ZNCC / position-SD maps: the views' matches go from the results into
every export and one figure per view and state, listed in the outputs and shown in the report."""

import numpy as np

from panodic.io.results import StateResult, SurfaceResults, load_results
from panodic.report.figures import roi_mesh
from panodic.report.outputs import write_outputs
from panodic.surface.mesh import lattice_triangles


def _results():
    th, z = np.meshgrid(np.linspace(0, 2 * np.pi, 48, endpoint=False), np.linspace(0, 6, 20))
    th, z = th.ravel(), z.ravel()
    ref = np.column_stack([0.5 * np.cos(th), 0.5 * np.sin(th), z])
    tri = lattice_triangles((20, 48))
    # view "a" sees the half x > 0, view "b" the half y > 0 (ZNCC falls off to the side)
    seen = np.column_stack([ref[:, 0] > 0, ref[:, 1] > 0])
    zncc = np.where(seen, 0.9 + 0.1 * np.abs(np.column_stack([np.cos(th), np.sin(th)])),
                    np.nan)
    q = {"seen_per_view": seen, "zncc_per_view": zncc}
    sd = {"position_sd_mm": np.full(len(ref), 2e-3)}
    states = (StateResult("ref", ref, np.ones(len(ref), bool), point_fields=dict(sd), quality=q),
              StateResult("p1", ref * [1.1, 1.1, 1.0], np.ones(len(ref), bool),
                          point_fields={"displacement_mm": ref * [0.1, 0.1, 0.0], **sd},
                          quality=q))
    return SurfaceResults(tri, states, metadata={"views": ["a", "b"]})


def test_every_view_has_its_maps_in_the_outputs_and_the_report(tmp_path):
    written = write_outputs(_results(), tmp_path, formats=("hdf5", "vtk", "csv", "ply"))
    back = load_results(written["hdf5"])
    seen = back.states[1].quality["seen_per_view"]
    assert seen.dtype == bool and seen.shape == (960, 2) and back.metadata["views"] == ["a", "b"]
    assert np.array_equal(np.isnan(back.states[1].quality["zncc_per_view"]), ~seen)
    for state in ("ref", "p1"):
        for view in ("a", "b"):
            path = written[f"figure:{state}: {view}: coverage, ZNCC and position SD"]
            assert path.name == f"{state}_view_{view}.png" and path.stat().st_size > 10000
    page = written["report"].read_text()
    assert page.count("coverage, ZNCC and position SD") >= 4


def test_roi_mesh_spans_the_grid_but_not_its_holes():
    # a 0.2 mm grid at radius 1 mm (0.2 rad = 0.2 mm) with a hole of 5 x 5 points
    th, z = np.meshgrid(np.linspace(-3.0, 3.0, 31), np.linspace(0, 2.4, 13))
    th, z = th.ravel(), z.ravel()
    z = np.where((np.abs(th) < 0.5) & (np.abs(z - 1.2) < 0.5), np.nan, z)
    tri = roi_mesh(th, z, 1.0)
    assert np.all(np.isfinite(z[tri]))
    centre = np.column_stack([th[tri].mean(axis=1), z[tri].mean(axis=1)])
    inside = (np.abs(centre[:, 0]) < 0.4) & (np.abs(centre[:, 1] - 1.2) < 0.4)
    assert not inside.any()  # no triangle across the hole
    assert len(tri) >= 2 * 30 * 12 - 2 * 6 * 6  # every cell of the grid outside it
