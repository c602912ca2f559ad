"""Write everything a measurement produces: HDF5, VTK series, CSV/PLY, PNG figures, HTML report.

Input is a :class:`panodic.io.results.SurfaceResults` (state 0 = reference); every rig pipeline
produces one, so the files and the report look the same for every rig.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping

import numpy as np

from panodic.io.exports import write_csv, write_ply
from panodic.io.results import SurfaceResults, save_results
from panodic.io.vtk import write_time_series
from panodic.recon.cylinder import fit_cylinder
from panodic.report.figures import interactive_fields, load_curve, report_figures
from panodic.report.html import write_html_report
from panodic.surface.mesh import triangle_quality
from panodic.surface.strain import nodal_average


def _components(name: str) -> list[str]:
    """Column names of a world-frame 3-vector field: ``displacement_mm`` ->
    ``displacement_x_mm, displacement_y_mm, displacement_z_mm``."""
    stem, sep, unit = name.rpartition("_")
    if not sep or unit not in ("mm", "rad", "px"):
        stem, unit = name, ""
    return [f"{stem}_{c}" + (f"_{unit}" if unit else "") for c in "xyz"]


def _nodal_fields(results: SurfaceResults, k: int) -> dict[str, np.ndarray]:
    """Per-point fields of state k: its point fields (3-vectors as x, y, z components and
    magnitude) plus area-weighted nodal cell fields; NaN where the point is not valid."""
    state = results.states[k]
    tri = np.asarray(results.triangles, int)
    out = {}
    for name, v in state.point_fields.items():
        v = np.asarray(v, float)
        if v.ndim == 1:
            out[name] = v
        elif v.ndim == 2 and v.shape[1] == 3:
            for c, col in zip(_components(name), v.T, strict=True):
                out[c] = col
            out[f"|{name}|"] = np.linalg.norm(v, axis=1)
    if state.cell_fields and len(tri):
        ref = np.nan_to_num(np.asarray(results.states[0].points, float))
        areas = triangle_quality(ref, tri)[2]
        for name, v in state.cell_fields.items():
            v = np.asarray(v, float)
            if v.ndim == 1 and len(v) == len(tri):
                out[name] = np.where(state.valid, nodal_average(v, tri, areas,
                                                                len(state.points)), np.nan)
    return out


def _flags(state) -> dict[str, np.ndarray]:
    """The ``valid`` and ``status`` columns of a state (first in every table)."""
    return {"valid": np.asarray(state.valid, bool), "status": np.asarray(state.status, np.int8)}


def write_outputs(
    results: SurfaceResults,
    out_dir,
    *,
    formats=("hdf5", "vtk", "csv"),
    report: bool = True,
    title: str = "panodic measurement",
    tables: Mapping[str, Mapping] | None = None,
    mechanics=None,
) -> dict[str, pathlib.Path]:
    """Write the requested files under ``out_dir``; returns what was written, by kind.

    ``mechanics``: the run's :class:`~panodic.mechanics.table.MechanicsTable` (curves and a
    table in the report), or None."""
    out = pathlib.Path(out_dir)
    written: dict[str, pathlib.Path] = {}
    if "hdf5" in formats:
        written["hdf5"] = save_results(out / "results.h5", results)
    if "vtk" in formats:
        written["vtk"] = write_time_series(out / "vtk", results)
    per_state = [_nodal_fields(results, k) for k in range(len(results.states))]
    if "csv" in formats:
        for s, fields in zip(results.states, per_state, strict=False):
            written[f"csv:{s.name}"] = write_csv(out / "csv" / f"{s.name}.csv", s.points,
                                                 {**_flags(s), **fields})
    if "ply" in formats:
        for s, fields in zip(results.states, per_state, strict=False):
            written[f"ply:{s.name}"] = write_ply(
                out / "ply" / f"{s.name}.ply", s.points, results.triangles,
                {**_flags(s), **{k: v for k, v in fields.items() if not k.startswith("|")}},
                valid=s.valid,
            )
    if report:
        written.update(_report(results, per_state, out / "report", title, tables or {},
                               mechanics))
    return written


def _report(results, per_state, folder: pathlib.Path, title: str, tables, mechanics=None) -> dict:
    ref = results.states[0]
    ok = np.asarray(ref.valid, bool) & np.all(np.isfinite(ref.points), axis=1)
    figures = report_figures(results, per_state, folder, mechanics)
    quality = {
        "states": len(results.states),
        "points per state": results.n_points,
        "valid points (reference)": int(ok.sum()),
    }
    if ok.sum() >= 10:
        fit = fit_cylinder(ref.points[ok])
        quality["reference cylinder radius (mm)"] = float(fit.radius)
        quality["reference radial SD (mm)"] = float(fit.sd)
    sd = ref.point_fields.get("position_sd_mm")
    if sd is not None and np.isfinite(sd[ok]).any():
        # from the triangulation residuals (panodic.surface.uncertainty): the worst direction
        quality["position SD, median / 95th percentile (reference, mm)"] = (
            f"{np.nanmedian(sd[ok]):.4g} / {np.nanpercentile(sd[ok], 95):.4g}"
        )
    html = write_html_report(
        folder / "report.html",
        title=title,
        states=[s.name for s in results.states],
        points=[np.where(np.asarray(s.valid, bool)[:, None] & np.isfinite(s.points), s.points,
                         np.nan) for s in results.states],
        triangles=results.triangles,
        fields=interactive_fields(results, per_state),
        tables={"quality": quality, **tables, **_mechanics_tables(mechanics)},
        figures=figures,
        curves=load_curve(mechanics),
    )
    return {"report": html, **{f"figure:{k}": v for k, v in figures.items()}}


def _mechanics_tables(mechanics) -> dict:
    """The mechanics per state as a report table (values with their SD, units in the header)."""
    if mechanics is None:
        return {}
    header, rows = mechanics.rows()
    keep = [k for k, h in enumerate(header) if not h.endswith("_sd")]
    sd_of = {h: header.index(f"{h}_sd") for h in header if f"{h}_sd" in header}
    sd_of["outer_diameter_mm"] = header.index("outer_diameter_sd_mm")
    keep = [k for k in keep if header[k] != "outer_diameter_sd_mm"]
    out = [tuple(header[k] for k in keep)]
    for r in rows:
        cells = []
        for k in keep:
            v = r[k]
            if isinstance(v, str):
                cells.append(v)
            elif header[k] in sd_of and np.isfinite(r[sd_of[header[k]]]):
                cells.append(f"{v:.5g} ± {r[sd_of[header[k]]]:.2g}")
            else:
                cells.append("—" if not np.isfinite(v) else f"{v:.5g}")
        out.append(tuple(cells))
    return {"mechanics per state (whole tube; ± SD from the position SD)": out}

