"""Text, JSON and PNG forms of an alignment check (``panodic align``)."""

from __future__ import annotations

import math
import pathlib

import numpy as np

from panodic.design.align import Alignment, SimilarityFit
from panodic.design.annulus import AnnulusFit
from panodic.errors import InputError


def _r(v, nd=6):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


def fit_to_dict(fit: SimilarityFit) -> dict:
    return {
        "shift_px": [_r(v) for v in fit.shift_px],
        "rotation_deg": _r(fit.rotation_deg, 7),
        "scale": _r(fit.scale, 8),
        "pivot_px": [_r(v) for v in fit.pivot_xy],
        "matrix_b_from_a": [[_r(v, 9) for v in row] for row in fit.matrix],
        "inliers": int(fit.inliers.sum()),
        "rms_px": _r(fit.rms_px, 4),
    }


def annulus_to_dict(a: AnnulusFit) -> dict:
    return {
        "centre_px": [_r(v, 4) for v in a.centre_xy],
        "axis_px": [_r(v, 4) for v in a.axis_xy],
        "offset_px": [_r(v, 4) for v in a.offset_px],
        "inner_radius_px": _r(a.inner_radius_px, 3),
        "outer_radius_px": _r(a.outer_radius_px, 3),
        "rms_px": _r(a.rms_px, 4),
        "edge_points": a.n_edge_points,
    }


def alignment_to_dict(al: Alignment, *, annuli=None, halves=None) -> dict:
    out = {
        "format": "panodic-align",
        "version": 1,
        **fit_to_dict(al.fit),
        "matches": al.n_matches,
        "difference_rms_before": _r(al.rms_before, 4),
        "difference_rms_after": _r(al.rms_after, 4),
        "refined": al.refined,
    }
    if annuli is not None:
        a, b = annuli
        out["annulus"] = {
            "a": annulus_to_dict(a),
            "b": annulus_to_dict(b),
            "centre_shift_b_minus_a_px": [_r(v, 4) for v in b.centre_xy - a.centre_xy],
        }
    if halves is not None:
        out["halves"] = {name: fit_to_dict(f) for name, f in halves.items()}
    return out


def _fit_line(name: str, fit: SimilarityFit) -> str:
    return (
        f"{name}shift ({fit.shift_px[0]:+.3f}, {fit.shift_px[1]:+.3f}) px, rotation "
        f"{fit.rotation_deg:+.4f} deg, scale {fit.scale:.6f} (about ({fit.pivot_xy[0]:.1f}, "
        f"{fit.pivot_xy[1]:.1f}); {int(fit.inliers.sum())} inliers, rms {fit.rms_px:.3f} px)"
    )


def format_alignment(al: Alignment, *, annuli=None, halves=None) -> str:
    lines = [
        _fit_line("B relative to A: ", al.fit),
        f"SIFT matches {al.n_matches}; difference RMS {al.rms_before:.2f} before, "
        f"{al.rms_after:.2f} after aligning (grey levels)",
    ]
    if annuli is not None:
        for tag, a in zip(("A", "B"), annuli, strict=True):
            radii = (
                f"r {a.inner_radius_px:.1f}-{a.outer_radius_px:.1f} px"
                if a.inner_radius_px
                else f"r {a.outer_radius_px:.1f} px"
            )
            lines.append(
                f"annulus {tag}: centre ({a.centre_xy[0]:.2f}, {a.centre_xy[1]:.2f}) px, "
                f"offset from axis ({a.offset_px[0]:+.2f}, {a.offset_px[1]:+.2f}) px, {radii}"
            )
    if halves is not None:
        for name, f in halves.items():
            lines.append(_fit_line(f"{name} half: ", f))
    return "\n".join(lines)


def plot_differences(al: Alignment, path) -> pathlib.Path:
    """PNG with B - A before and after the alignment, on one symmetric colour scale."""
    from matplotlib.figure import Figure

    out = pathlib.Path(path)
    if out.suffix.lower() != ".png":
        raise InputError(
            f"the difference image is written as PNG; give a name ending in .png, not {out.name!r}"
        )
    before, after = al.difference_before, al.difference_after
    finite = np.concatenate([before[np.isfinite(before)], after[np.isfinite(after)]])
    lim = float(np.percentile(np.abs(finite), 99)) if finite.size else 1.0
    fig = Figure(figsize=(12, 5.6), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, img, title in (
        (axes[0], before, f"before: B - A (RMS {al.rms_before:.2f})"),
        (axes[1], after, f"after: B aligned - A (RMS {al.rms_after:.2f})"),
    ):
        im = ax.imshow(img, cmap="RdBu_r", vmin=-lim, vmax=lim)
        ax.set_title(title)
        ax.set_xlabel("x [px]")
    axes[0].set_ylabel("y [px]")
    fig.colorbar(im, ax=axes, label="grey-level difference", shrink=0.8)
    f = al.fit
    fig.suptitle(
        f"residual: shift ({f.shift_px[0]:+.3f}, {f.shift_px[1]:+.3f}) px, "
        f"rotation {f.rotation_deg:+.4f}°, scale {f.scale:.6f}"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    return out
