"""The report's figure set: unwrapped maps of every state (radius, strains, displacement,
position SD, coverage per camera) with the camera directions, ray-gap histograms, the 3-D view,
the load curves; and the fields the interactive view offers.

Per view (camera, or half-view of a biprism camera), of the reference and the last state, where
the results carry the views' matches (quality ``seen_per_view`` / ``zncc_per_view``): one PNG
(:func:`panodic.viz.figures.view_maps`) of the points of the measuring grid (the ROI) that the
view matched, the ZNCC of its matches and the position SD of the points it matched.

Every map is drawn in the reference state's cylindrical frame (axis fitted to the reference,
angle 0 along world +x, as :mod:`panodic.mechanics`), on the reference mesh, with each state's
valid mask (invalid points grey).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np

from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder
from panodic.viz.curves import compliance_bars, pressure_curves, regional_stretch
from panodic.viz.fields import STRAIN_FIELDS, label
from panodic.viz.figures import error_histogram, surface_view, unwrapped_map, view_maps

__all__ = ["reference_frame", "camera_angles", "report_figures", "interactive_fields",
           "load_curve", "roi_mesh"]

REFERENCE_DIR = np.array([1.0, 0.0, 0.0])
#: Maps drawn for deformed states (those present).
MAP_FIELDS = ("E_cc", "E_aa", "E_ca", "E1", "smoothed_E_cc", "smoothed_E_aa",
              "|displacement_mm|", "position_sd_mm")
#: Fields of the interactive view (those present in some state), strains first.
VIEW_FIELDS = STRAIN_FIELDS + ("|displacement_mm|", "radius_mm", "position_sd_mm",
                               "max_ray_distance_mm")


def reference_frame(results):
    """(axis point, axis direction) of the cylinder fitted to the valid reference points."""
    ref = results.states[0]
    ok = np.asarray(ref.valid, bool) & np.all(np.isfinite(ref.points), axis=1)
    if ok.sum() < 10:
        return None
    fit = fit_cylinder(ref.points[ok])
    return fit.point, fit.axis


def camera_angles(results, frame) -> list[tuple[str, float]]:
    """(camera name, angle ψ of its centre about the reference axis) from the provenance's
    calibration (pinhole cameras: centre = −Rᵀ t)."""
    try:
        cams = json.loads(results.provenance.calibration_json or "{}").get("cameras", {})
    except (ValueError, AttributeError):
        return []
    out = []
    for name, c in (cams.items() if isinstance(cams, dict) else ()):
        if not isinstance(c, dict) or "R" not in c or "t" not in c:
            continue
        centre = -np.asarray(c["R"], float).T @ np.asarray(c["t"], float)
        _, psi, _ = cylindrical_coordinates(centre[None], frame[0], frame[1], REFERENCE_DIR)
        out.append((str(name), float(psi[0])))
    return out


def _quality_fields(state) -> dict:
    return {k: np.asarray(v, float) for k, v in state.quality.items()
            if np.ndim(v) == 1 and k in ("max_ray_distance_mm", "ray_distance_mm", "n_rays")}


def report_figures(results, per_state, folder, mechanics=None) -> dict[str, pathlib.Path]:
    """Caption -> PNG of every figure of the report (see the module docstring)."""
    folder = pathlib.Path(folder)
    frame = reference_frame(results)
    figures: dict[str, pathlib.Path] = {}
    tri = np.asarray(results.triangles, int).reshape(-1, 3)
    ref = results.states[0]
    if frame is not None:
        _, angle, axial = cylindrical_coordinates(ref.points, frame[0], frame[1], REFERENCE_DIR)
        cams = camera_angles(results, frame)
        for k, s in enumerate(results.states):
            ok = np.asarray(s.valid, bool) & np.asarray(ref.valid, bool)
            fields = dict(per_state[k])
            r, _, _ = cylindrical_coordinates(s.points, frame[0], frame[1], REFERENCE_DIR)
            fields["radius_mm"] = r
            # every map for the last state; the first strain field for the others (the
            # interactive view shows every field of every state)
            present = [n for n in MAP_FIELDS if n in fields]
            if k == 0:
                names = ["radius_mm"] + [n for n in ("position_sd_mm",) if n in fields]
            elif k == len(results.states) - 1:
                names = ["radius_mm"] + present
            else:
                names = present[:1]
            for name in names:
                figures[f"{s.name}: {label(name)}"] = unwrapped_map(
                    folder / f"{s.name}_{name.strip('|')}.png", angle, axial, fields[name],
                    triangles=tri, valid=ok, cameras=cams, label=label(name, 40),
                    title=f"state {s.name}: {name.strip('|')}")
            src = s.quality.get("source_view", ref.quality.get("source_view"))
            if k == 0 and src is not None:
                figures[f"{s.name}: coverage"] = unwrapped_map(
                    folder / f"{s.name}_coverage.png", angle, axial,
                    np.asarray(src, float) + 1, triangles=tri, valid=ok, cameras=cams,
                    categories=int(np.nanmax(src)) + 1,
                    label="view whose image holds the point's subset (1-based)",
                    title=f"{s.name}: coverage — which view measured each point")
    if frame is not None:
        figures.update(_view_figures(results, frame, folder))
    for s in results.states:
        for qname, values in _quality_fields(s).items():
            if qname == "n_rays":
                continue
            figures[f"{s.name}: ray gap"] = error_histogram(
                folder / f"{s.name}_{qname}.png", values[np.asarray(s.valid, bool)],
                title=f"{s.name}: ray gap of the triangulation (valid points)",
                label="largest distance between a triangulated point and its rays (mm)")
    last = len(results.states) - 1
    colour_name = next((n for n in STRAIN_FIELDS if n in per_state[last]), None)
    values = (per_state[last][colour_name] if colour_name else
              np.linalg.norm(results.states[last].points - ref.points, axis=1))
    figures["3-D view"] = surface_view(
        folder / "surface_3d.png",
        np.where(np.asarray(results.states[last].valid, bool)[:, None],
                 results.states[last].points, np.nan),
        results.triangles, values,
        title=f"{results.states[last].name}: deformed surface, the half facing the viewer",
        label=label(colour_name or "|displacement_mm|", 40))
    if mechanics is not None:
        figures.update(_mechanics_figures(mechanics, folder))
    return figures


def roi_mesh(angle_rad, axial_mm, radius_mm: float, *, max_edge: float = 3.0) -> np.ndarray:
    """Triangles (T, 3) of the points with finite ``angle_rad`` / ``axial_mm``: Delaunay in the
    unwrapped plane (arc length at ``radius_mm`` x axial, mm), without triangles whose longest
    edge exceeds ``max_edge`` x the median edge (across holes, outside the grid)."""
    from scipy.spatial import Delaunay

    ok = np.flatnonzero(np.isfinite(angle_rad) & np.isfinite(axial_mm))
    if len(ok) < 3:
        return np.zeros((0, 3), np.int64)
    xy = np.column_stack([radius_mm * np.asarray(angle_rad)[ok], np.asarray(axial_mm)[ok]])
    tri = Delaunay(xy).simplices
    edges = np.linalg.norm(xy[tri] - xy[np.roll(tri, 1, axis=1)], axis=2)
    longest = edges.max(axis=1)
    return ok[tri[longest <= max_edge * np.median(edges)]]


def _view_figures(results, frame, folder) -> dict:
    """Caption -> PNG of every view's coverage / ZNCC / position SD maps of the reference and
    the last state (the results' ``seen_per_view`` / ``zncc_per_view``)."""
    views = list(results.metadata.get("views") or ())
    ref = results.states[0]
    if not views or "seen_per_view" not in ref.quality:
        return {}
    r, angle, axial = cylindrical_coordinates(ref.points, frame[0], frame[1], REFERENCE_DIR)
    roi = np.isfinite(angle) & np.isfinite(axial)
    tri = roi_mesh(angle, axial, float(np.nanmedian(r)))
    cams = camera_angles(results, frame)
    out = {}
    picked = results.states[:1] + (results.states[-1:] if len(results.states) > 1 else ())
    for s in picked:
        seen = np.asarray(s.quality.get("seen_per_view"), bool)
        zncc = np.asarray(s.quality.get("zncc_per_view"), float)
        sd = np.asarray(s.point_fields.get("position_sd_mm", np.full(len(roi), np.nan)), float)
        for v, view in enumerate(views):
            part = "".join(c if c.isalnum() or c in "-_." else "_" for c in view)
            out[f"{s.name}: {view}: coverage, ZNCC and position SD"] = view_maps(
                folder / f"{s.name}_view_{part}.png", angle, axial, view=view, state=s.name,
                roi=roi, seen=seen[:, v], zncc=zncc[:, v], position_sd_mm=sd,
                valid=np.asarray(s.valid, bool), triangles=tri, cameras=cams)
    return out


def _mechanics_figures(mechanics, folder) -> dict:
    out = {"load curves": pressure_curves(folder / "load_curves.png", mechanics)}
    p = mechanics.loads.get("pressure_kpa")
    if p is not None and np.isfinite(p).sum() >= 2:
        out["compliance and distensibility"] = compliance_bars(folder / "compliance.png",
                                                               mechanics)
        out["regional circumferential stretch"] = regional_stretch(
            folder / "regional_stretch.png", mechanics)
    return out


def interactive_fields(results, per_state) -> dict[str, list]:
    """Field name -> one (N,) array per state for the 3-D view: every field of
    :data:`VIEW_FIELDS` present in a deformed state; the reference state's strain is 0 (the
    reference against itself), other absent fields NaN; invalid points NaN."""
    n = results.n_points
    names = [f for f in VIEW_FIELDS if any(f in p for p in per_state[1:]) or
             (f in per_state[0] and len(per_state) == 1)]
    out = {}
    for name in names:
        per = []
        for k, s in enumerate(results.states):
            v = per_state[k].get(name)
            if v is None:
                v = np.zeros(n) if (k == 0 and name in STRAIN_FIELDS) else np.full(n, np.nan)
            per.append(np.where(np.asarray(s.valid, bool), np.asarray(v, float), np.nan))
        out[name] = per
    return out


def load_curve(mechanics) -> dict | None:
    """The report's pressure–diameter curve (or diameter per state without a pressure)."""
    if mechanics is None:
        return None
    d = mechanics.outer_diameter_mm
    p = mechanics.loads.get("pressure_kpa")
    if p is not None and np.isfinite(p).any():
        from panodic.mechanics.units import mmhg_from_kpa

        lz = mechanics.lambda_z_unloaded
        groups = []
        for k in np.argsort(lz, kind="stable"):
            if groups and abs(lz[k] - lz[groups[-1][0][0]]) <= 0.01 * lz[k]:
                groups[-1][0].append(int(k))
            else:
                groups.append(([int(k)], f"λz ≈ {lz[k]:.3f}"))
        return {"x": d, "y": mmhg_from_kpa(p), "states": mechanics.states, "groups": groups,
                "x_label": "outer diameter D (mm)", "y_label": "transmural pressure P (mmHg)"}
    return {"x": np.arange(len(d)), "y": d, "states": mechanics.states,
            "x_label": "state (acquisition order)", "y_label": "outer diameter D (mm)"}
