"""HTML report of the biprism digital-twin demo: accuracy tables and the tube strain surface."""

from __future__ import annotations

import pathlib

import numpy as np

from panodic.recon.cylinder import fit_cylinder
from panodic.report.html import write_html_report
from panodic.surface.mesh import tube_mesh


def _flatten(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (int, float, str, bool)) or value is None:
        out[prefix] = value


def biprism_report(out_dir, summary: dict, table: str) -> pathlib.Path | None:
    """Write ``out_dir/report/report.html``; the 3-D surface is the tube with its E1 maps."""
    out = pathlib.Path(out_dir)
    keys = (
        "prism_air_water_mm",
        "post_radius_mm",
        "post_axis_error_mm",
        "null_strain",
        "tube_E1_rms",
        "usable_angle_in_air_deg",
        "seconds_per_state",
    )
    flat: dict = {}
    for k in keys:
        _flatten(k, summary.get(k), flat)
    tables = {
        "accuracy against ground truth": flat,
        "stage errors": summary.get("errors") or {"none": ""},
    }
    figures = {p.stem.replace("_", " "): p for p in sorted(out.glob("*.png"))}
    npz = out / "tube_E1_map.npz"
    if npz.is_file():
        with np.load(npz) as data:
            pts = data["points"]
            fields = {
                k: [data[k]] for k in data.files if k != "points" and data[k].shape == (len(pts),)
            }
        ok = np.all(np.isfinite(pts), axis=1)
        fit = fit_cylinder(pts[ok])
        tri = tube_mesh(np.where(ok[:, None], pts, 0.0), fit.point, fit.axis, valid=ok)
        state, points = "tube (reference, coloured by strain at inflation)", [pts]
    else:  # no tube stage: a placeholder triangle keeps the page valid
        pts = np.zeros((3, 3))
        pts[1, 0], pts[2, 1] = 1.0, 1.0
        tri, state, points, fields = np.array([[0, 1, 2]]), "no tube result", [pts], {}
    tables["printed table"] = [(line,) for line in table.splitlines()]
    run = summary.get("configured_run") or {}
    if run:  # the `panodic run` stage on a synth data set, scored against its ground truth
        acc: dict = {}
        _flatten("", run.get("accuracy") or {"error": run.get("error", "")}, acc)
        tables["configured run (panodic run) vs ground truth"] = acc
        tables["configured run table"] = [(line,) for line in run.get("table", "").splitlines()]
        if run.get("report"):
            tables["configured run files"] = {"report": run["report"],
                                              "config": run.get("config", "")}
    return write_html_report(
        out / "report" / "report.html",
        title="panodic biprism digital-twin demo",
        states=[state],
        points=[np.nan_to_num(p) for p in points],
        triangles=tri,
        fields=fields,
        tables=tables,
        figures=figures,
    )
