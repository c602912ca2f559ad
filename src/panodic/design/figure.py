"""Fig. 2b-style figure of the design analysis (matplotlib, Agg backend, PNG)."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from panodic.design import geometry as geo
from panodic.design.analysis import DesignAnalysis, SetupEvaluation
from panodic.design.dof import depth_of_field
from panodic.errors import InputError


def plot_design(result: DesignAnalysis, path, setup: SetupEvaluation | None = None) -> pathlib.Path:
    """Write the design figure to ``path`` (PNG) and return the path.

    Panels: (a) common ROI angle versus working distance for each camera count, solid over the
    feasible range, with the body-limit curve D_min(n) dashed, the required ROI and the recommended
    point "M" (or ``setup``, when given); (b) the width of that ROI in one camera's image, px;
    (c) depth of field required versus available.
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure  # no pyplot: no global state, Agg canvas for PNG

    out = pathlib.Path(path)
    if out.suffix.lower() != ".png":
        raise InputError(
            f"the design plot is written as PNG; give a file name ending in .png, not {out.name!r}"
        )
    spec = result.spec
    r = spec.radius_mm
    d_lo, d_hi = spec.distance_range_mm
    d_plot_hi = max(d_hi, setup.distance_mm if setup else 0.0) * 1.05
    grid = np.linspace(r * 1.0005, d_plot_hi, 800)
    fig = Figure(figsize=(15, 4.8), layout="constrained")
    axes = fig.subplots(1, 3)
    ax_phi, ax_px, ax_dof = axes
    colours = colormaps["viridis"](np.linspace(0, 0.9, len(result.counts)))
    for s, colour in zip(result.counts, colours, strict=True):
        theta = s.stereo_angle_rad
        phi = np.degrees(geo.common_roi_angle(grid, r, theta))
        px = geo.common_roi_width_px(grid, r, theta, spec.magnification * grid, spec.pixel_mm)
        ok = np.zeros_like(grid, dtype=bool)
        if s.feasible_range_mm is not None:
            ok = (grid >= s.feasible_range_mm[0]) & (grid <= s.feasible_range_mm[1])
        label = f"n = {s.n_cameras} ({math.degrees(theta):.0f}°)"
        ax_phi.plot(grid, phi, ":", color=colour, lw=0.8)
        ax_phi.plot(np.where(ok, grid, np.nan), phi, "-", color=colour, lw=2, label=label)
        ax_px.plot(grid, px, ":", color=colour, lw=0.8)
        ax_px.plot(np.where(ok, grid, np.nan), px, "-", color=colour, lw=2, label=label)
    d_min = np.array([s.min_distance_bodies_mm for s in result.counts])
    phi_min = [
        math.degrees(float(geo.common_roi_angle(max(d, r * 1.0005), r, s.stereo_angle_rad)))
        for d, s in zip(d_min, result.counts, strict=True)
    ]
    ax_phi.plot(d_min, phi_min, "k--", lw=1.2, label="D_min(n) (bodies touch)")
    ax_phi.axhline(
        math.degrees(spec.required_roi_rad), color="r", lw=1, label="required common ROI"
    )
    for ax in (ax_phi, ax_px, ax_dof):
        ax.axvspan(0, d_lo, color="0.9", zorder=0)
        ax.axvspan(d_hi, d_plot_hi, color="0.9", zorder=0)
        ax.set_xlim(0, d_plot_hi)
        ax.set_xlabel("working distance D (pinhole to axis) [mm]")
        ax.grid(alpha=0.3)
    mark = setup or result.recommended
    if mark is not None:
        tag = "setup" if setup else "M"
        ax_phi.plot(mark.distance_mm, math.degrees(mark.common_roi_rad), "r*", ms=14)
        ax_phi.annotate(
            f"{tag}: n={mark.n_cameras}, D={mark.distance_mm:.0f} mm, "
            f"Φ={math.degrees(mark.common_roi_rad):.1f}°",
            (mark.distance_mm, math.degrees(mark.common_roi_rad)),
            xytext=(8, -16),
            textcoords="offset points",
            fontsize=8,
        )
        ax_px.plot(mark.distance_mm, mark.common_roi_px, "r*", ms=14)
    ax_phi.set_ylim(0, 180)
    ax_phi.set_ylabel("common ROI Φ [deg]")
    ax_phi.set_title(f"(a) common ROI, Ø {spec.diameter_mm:g} mm, M = {spec.magnification:g}")
    ax_phi.legend(fontsize=7, loc="lower right")
    ax_px.set_ylabel("common ROI width in one image [px]")
    ax_px.set_title("(b) common ROI on the sensor (f = M·D)")
    dof = [depth_of_field(d, r, spec.magnification * d, spec.f_number, spec.coc_mm) for d in grid]
    ax_dof.plot(grid, [x.required_mm for x in dof], "k-", lw=2, label="required r(1 − r/D)")
    avail = np.array([x.available_mm for x in dof])
    ax_dof.plot(
        grid,
        np.where(np.isfinite(avail), avail, np.nan),
        "b-",
        lw=2,
        label=f"available, f/{spec.f_number:g}, c = {spec.coc_px:g} px",
    )
    ax_dof.set_ylim(0, max(2.0 * r, 1.2 * np.nanmax(np.where(np.isfinite(avail), avail, 0.0))))
    ax_dof.set_ylabel("depth of field [mm]")
    ax_dof.set_title("(c) depth of field (thin lens)")
    ax_dof.legend(fontsize=8)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    return out
