"""The biprism demo's results as a text table, beside the paper's figures."""

from __future__ import annotations

import math

from panodic.pipelines.biprism_refraction import RAY_TREATMENTS, TREATMENTS

__all__ = ["PAPER", "format_table"]

#: The paper's numbers (Genovese et al. 2021, Figs. 3, 11-13) for the table.
PAPER = {
    "prism_air_water_mm": "0.36 +- 0.21 (before)",
    "post_radius_mm": "-0.087 +- 0.28 before, -0.003 +- 0.05 after",
    "null_strain": "1.12 +- 0.02 mm, E1 0.0042 +- 0.008",
    "tube": "E1 with - without 0.0018 +- 0.006",
    "usable_angle_in_air_deg": "23 of 87",
}


def format_table(summary: dict) -> str:
    """The demo's results against the issue's targets and the paper, as text."""
    def ms(d):
        return f"{d.get('mean', math.nan):+.4f} +- {d.get('sd', math.nan):.4f}"

    s = summary
    ns = s.get("null_strain", {}) or {}
    lines = [f"multi-biprism digital twin ({s['settings']['image_size_px'][0]} x "
             f"{s['settings']['image_size_px'][1]} px, subset "
             f"{s['settings']['subset_size_px']} px)",
             f"{'experiment':38s} {'result':44s} paper"]
    # rays / depth_warp: model-free, the speckled prism at several stage positions (no paper
    # figure: the paper's warp is fitted at one depth)
    names = (*TREATMENTS, *RAY_TREATMENTS)
    for n in names:
        lines.append(f"{'prism air vs water [mm] ' + n:38s} "
                     f"{ms(s['prism_air_water_mm'].get(n, {})):44s} "
                     f"{PAPER['prism_air_water_mm'] if n in TREATMENTS else ''}")
    for n in names:
        lines.append(f"{'post radius deviation [mm] ' + n:38s} "
                     f"{ms(s['post_radius_mm'].get(n, {})):44s} "
                     f"{PAPER['post_radius_mm'] if n in TREATMENTS else ''}")
    lines.append(f"{'post axis error [mm] (snell)':38s} {s['post_axis_error_mm']:.4f}")
    if ns:
        lines.append(f"{'null strain |u| [mm]':38s} {ns.get('displacement_mean_mm', math.nan):.4f}"
                     f" +- {ns.get('displacement_sd_mm', math.nan):.4f}{'':22s}"
                     f"{PAPER['null_strain']}")
        lines.append(f"{'null strain E1 / trace':38s} {ns.get('E1_mean', math.nan):+.4f} +- "
                     f"{ns.get('E1_sd', math.nan):.4f} / {ns.get('trace_mean', math.nan):+.5f} +- "
                     f"{ns.get('trace_sd', math.nan):.4f}")
    tube = s.get("tube", {}) or {}
    lines.append(f"{'tube E1 RMS error vs truth (snell)':38s} {s['tube_E1_rms']:.4f}"
                 f"   (dlt {tube.get('E1_rms_error_dlt', math.nan):.4f}, warp "
                 f"{tube.get('E1_rms_error_warp', math.nan):.4f}, snell raw triangles "
                 f"{tube.get('E1_rms_error_snell_triangles', math.nan):.4f})")
    lines.append(f"{'tube E1 with - without':38s} {ms(s['tube_E1_with_minus_without']):44s} "
                 f"{PAPER['tube']}")
    air = s.get("in_air", {}) or {}
    lines.append(f"{'usable angle in air [deg]':38s} {s['usable_angle_in_air_deg']:.1f} of "
                 f"{air.get('common_roi_measured_deg', math.nan):.0f} measured "
                 f"({air.get('usable_angle_80pct_deg', math.nan):.0f} at 80 % matched)"
                 f"{'':6s}{PAPER['usable_angle_in_air_deg']}")
    lines.append(f"{'seconds per state':38s} {s['seconds_per_state']:.1f}")
    for k, v in (s.get("errors") or {}).items():
        lines.append(f"stage {k}: {v}")
    return "\n".join(lines)
