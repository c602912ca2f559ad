"""Plain-data (JSON) and table forms of the design results; degrees appear only here."""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from panodic.design import geometry as geo
from panodic.design.analysis import CameraCountSummary, DesignAnalysis, DesignSpec, SetupEvaluation


def _deg(value):
    return None if value is None else round(math.degrees(value), 6)


def _num(value, digits: int = 6):
    if value is None:
        return None
    if math.isinf(value):
        return None  # JSON has no infinity; null means "unbounded / never"
    return round(float(value), digits)


def spec_to_dict(spec: DesignSpec) -> dict:
    d = {
        "diameter_mm": spec.diameter_mm,
        "magnification": spec.magnification,
        "focal_range_mm": list(spec.focal_range_mm),
        "sensor_px": list(spec.sensor_px),
        "pixel_um": round(spec.pixel_mm * 1000.0, 9),
        "body_width_mm": spec.body_width_mm,
        "front_offset_mm": spec.front_offset_mm,
        "f_number": spec.f_number,
        "coc_px": spec.coc_px,
        "required_common_roi_deg": _deg(spec.required_roi_rad),
        "camera_counts": list(spec.camera_counts),
        "require_dof": spec.require_dof,
        "distance_range_mm": [_num(v) for v in spec.distance_range_mm],
    }
    return d


def setup_to_dict(ev: SetupEvaluation) -> dict:
    """JSON-ready dict of one set-up (angles in degrees)."""
    dof = {k: _num(v) if isinstance(v, float) else v for k, v in asdict(ev.dof).items()}
    return {
        "cameras": ev.n_cameras,
        "stereo_angle_deg": _deg(ev.stereo_angle_rad),
        "distance_mm": _num(ev.distance_mm),
        "focal_mm": _num(ev.focal_mm),
        "magnification": _num(ev.magnification),
        "visible_sector_deg": _deg(ev.visible_sector_rad),
        "common_roi_deg": _deg(ev.common_roi_rad),
        "common_roi_px": _num(ev.common_roi_px),
        "silhouette_px": _num(ev.silhouette_px),
        "min_distance_bodies_mm": _num(ev.min_distance_bodies_mm),
        "bodies_fit": ev.bodies_fit,
        "focal_in_range": ev.focal_in_range,
        "silhouette_fits": ev.silhouette_fits,
        "covers_full_circle": ev.covers_full_circle,
        "meets_required_roi": ev.meets_required_roi,
        "feasible": ev.feasible,
        "depth_of_field": dof,
        "warnings": list(ev.warnings),
    }


def count_to_dict(s: CameraCountSummary) -> dict:
    return {
        "cameras": s.n_cameras,
        "stereo_angle_deg": _deg(s.stereo_angle_rad),
        "min_distance_bodies_mm": _num(s.min_distance_bodies_mm),
        "feasible_range_mm": None
        if s.feasible_range_mm is None
        else [_num(v) for v in s.feasible_range_mm],
        "common_roi_at_min_distance_deg": _deg(s.roi_at_min_distance_rad),
        "max_common_roi_deg": _deg(s.max_common_roi_rad),
        "min_distance_for_required_roi_mm": _num(s.min_distance_for_roi_mm),
        "best_distance_mm": _num(s.best_distance_mm),
    }


def analysis_to_dict(result: DesignAnalysis) -> dict:
    """JSON-ready dict: inputs, per-count rows, recommended, ``cameras_<n>_max_common_roi_deg``."""
    out = {
        "format": "panodic-design",
        "version": 1,
        "inputs": spec_to_dict(result.spec),
        "per_cameras": [count_to_dict(s) for s in result.counts],
        "recommended": None if result.recommended is None else setup_to_dict(result.recommended),
    }
    for s in result.counts:
        out[f"cameras_{s.n_cameras}_max_common_roi_deg"] = _deg(s.max_common_roi_rad)
    out["curves"] = curves(result)
    return out


def curves(result: DesignAnalysis, n_points: int = 60) -> dict:
    """Common ROI (deg, px at f = M D) versus working distance for each camera count.

    ``feasible`` marks the distances where the bodies fit, f is in the lens range and the
    silhouette fits the sensor. Distances run from just outside the cylinder to f_max / M.
    """
    spec = result.spec
    r = spec.radius_mm
    d = np.linspace(max(r * 1.05, 1.0), spec.distance_range_mm[1], n_points)
    per = {}
    for s in result.counts:
        theta = s.stereo_angle_rad
        rng = s.feasible_range_mm
        feasible = np.zeros(d.shape, bool) if rng is None else (d >= rng[0]) & (d <= rng[1])
        per[str(s.n_cameras)] = {
            "common_roi_deg": [
                round(float(v), 4) for v in np.degrees(geo.common_roi_angle(d, r, theta))
            ],
            "common_roi_px": [
                round(float(v), 3)
                for v in geo.common_roi_width_px(d, r, theta, spec.magnification * d, spec.pixel_mm)
            ],
            "feasible": [bool(v) for v in feasible],
        }
    return {"distance_mm": [round(float(v), 4) for v in d], "cameras": per}


def format_distance_table(result: DesignAnalysis, distances_mm=None) -> str:
    """Common ROI (deg / px) versus working distance, one column per camera count.

    ``-`` marks distances where that count is not feasible (bodies collide, focal length outside
    the lens range or silhouette wider than the sensor).
    """
    spec = result.spec
    r = spec.radius_mm
    d_lo, d_hi = spec.distance_range_mm
    if distances_mm is None:
        marks = [s.min_distance_bodies_mm for s in result.counts] + [d_hi]
        if result.recommended is not None:
            marks.append(result.recommended.distance_mm)
        marks = sorted(v for v in marks if d_lo <= v <= d_hi and v > r)
        distances_mm = [v for k, v in enumerate(marks) if k == 0 or v - marks[k - 1] > 0.05]
    head = f"{'D [mm]':>8} " + " ".join(f"{'n=' + str(s.n_cameras):>13}" for s in result.counts)
    rows = ["common ROI [deg / px] versus working distance (f = M D):", head]
    for d in distances_mm:
        cells = []
        for s in result.counts:
            rng = s.feasible_range_mm
            if rng is None or not rng[0] - 1e-6 <= d <= rng[1] + 1e-6:
                cells.append(f"{'-':>13}")
                continue
            phi = math.degrees(float(geo.common_roi_angle(d, r, s.stereo_angle_rad)))
            px = float(
                geo.common_roi_width_px(
                    d, r, s.stereo_angle_rad, spec.magnification * d, spec.pixel_mm
                )
            )
            cells.append(f"{phi:>6.1f} /{px:>5.0f}")
        rows.append(f"{d:>8.1f} " + " ".join(cells))
    return "\n".join(rows)


def _fmt(value, spec: str, none: str = "-") -> str:
    if value is None or (isinstance(value, float) and math.isinf(value)):
        return none
    return format(value, spec)


def format_setup(ev: SetupEvaluation, spec: DesignSpec) -> str:
    """A few readable lines describing one set-up."""
    theta, phi = math.degrees(ev.stereo_angle_rad), math.degrees(ev.common_roi_rad)
    seen, need = math.degrees(ev.visible_sector_rad), math.degrees(spec.required_roi_rad)
    avail = _fmt(ev.dof.available_mm, ".2f", "inf")
    lines = [
        f"{ev.n_cameras} cameras, {theta:.1f} deg apart, D = {ev.distance_mm:.1f} mm, "
        f"f = {ev.focal_mm:.2f} mm (M = {ev.magnification:.3f})",
        f"  common ROI of neighbours: {phi:.1f} deg = {ev.common_roi_px:.1f} px wide "
        f"(one camera sees {seen:.1f} deg; silhouette {ev.silhouette_px:.0f} px)",
        f"  bodies ({spec.body_width_mm:g} mm) need D >= {ev.min_distance_bodies_mm:.1f} mm: "
        f"{'fit' if ev.bodies_fit else 'DO NOT FIT'}; required ROI {need:g} deg: "
        f"{'met' if ev.meets_required_roi else 'NOT MET'}",
        f"  depth of field: required {ev.dof.required_mm:.2f} mm, available {avail} mm "
        f"at f/{spec.f_number:g}, c = {spec.coc_px:g} px (f/{ev.dof.f_number_needed:.1f} needed)",
    ]
    lines += [f"  warning: {w}" for w in ev.warnings]
    return "\n".join(lines)


def format_table(result: DesignAnalysis) -> str:
    """The readable table ``panodic design`` prints."""
    spec = result.spec
    d_lo, d_hi = spec.distance_range_mm
    f_lo, f_hi = spec.focal_range_mm
    head = (
        f"Set-up design: cylinder {spec.diameter_mm:g} mm, M = {spec.magnification:g}, "
        f"f {f_lo:g}-{f_hi:g} mm -> D in [{d_lo:.1f}, {d_hi:.1f}] mm, "
        f"body width {spec.body_width_mm:g} mm, "
        f"required common ROI {math.degrees(spec.required_roi_rad):g} deg"
    )
    names = (
        "n",
        "theta",
        "D_min",
        "feasible D [mm]",
        "Phi(D_min)",
        "Phi max",
        "D for ROI",
        "best D",
    )
    widths = (3, 7, 7, 17, 10, 8, 9, 7)
    cols = " ".join(f"{n:>{w}}" for n, w in zip(names, widths, strict=True))
    rows = [head, "", cols, "-" * len(cols)]
    for s in result.counts:
        rng = (
            "none"
            if s.feasible_range_mm is None
            else f"{s.feasible_range_mm[0]:.1f}-{s.feasible_range_mm[1]:.1f}"
        )
        cells = (
            str(s.n_cameras),
            f"{math.degrees(s.stereo_angle_rad):.1f}",
            f"{s.min_distance_bodies_mm:.1f}",
            rng,
            _fmt(_deg(s.roi_at_min_distance_rad), ".1f"),
            _fmt(_deg(s.max_common_roi_rad), ".1f"),
            _fmt(s.min_distance_for_roi_mm, ".1f", "never"),
            _fmt(s.best_distance_mm, ".1f"),
        )
        rows.append(" ".join(f"{c:>{w}}" for c, w in zip(cells, widths, strict=True)))
    rows += ["", format_distance_table(result), ""]
    if result.recommended is None:
        rows.append(
            "Recommended: none of these camera counts meets the requirement (try more cameras, "
            "a longer lens range or a smaller required ROI)"
        )
    else:
        rows.append("Recommended: " + format_setup(result.recommended, spec))
    return "\n".join(rows)
