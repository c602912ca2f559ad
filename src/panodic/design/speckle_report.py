"""Text, JSON and PNG forms of a :class:`~panodic.design.speckle.SpeckleReport`."""

from __future__ import annotations

import math
import pathlib
from dataclasses import asdict

import numpy as np

from panodic.design.speckle import SpeckleReport
from panodic.errors import InputError


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return (
            None  # JSON has no inf / nan: null = "unbounded" (texture too weak) or "not measured"
        )
    if isinstance(value, float):
        return round(value, 7)
    return value


def speckle_to_dict(rep: SpeckleReport) -> dict:
    """JSON-ready dict of a speckle report (px, grey levels of the image)."""
    out = {
        k: _clean(v) for k, v in asdict(rep).items() if k not in ("subsets", "candidates", "shape")
    }
    out["format"] = "panodic-speckle"
    out["version"] = 1
    out["shape"] = {"rows": rep.shape[0], "cols": rep.shape[1]}
    out["subsets"] = [{k: _clean(v) for k, v in asdict(s).items()} for s in rep.subsets]
    out["candidates"] = [{k: _clean(v) for k, v in asdict(s).items()} for s in rep.candidates]
    return out


def format_speckle(rep: SpeckleReport) -> str:
    """Readable multi-line summary (the ``panodic speckle`` output)."""
    src = {"given": "given", "pair": "from the image pair", "image": "estimated from the image"}
    lines = [
        f"image {rep.shape[1]} x {rep.shape[0]} px, ROI {rep.roi_pixels} px",
        f"speckle size (autocorrelation FWHM): {rep.speckle_diameter_px:.2f} px "
        f"(x {rep.speckle_diameter_x_px:.2f}, y {rep.speckle_diameter_y_px:.2f})",
        f"mean intensity {rep.mean_intensity:.1f}, mean intensity gradient "
        f"{rep.mean_intensity_gradient:.2f} /px, contrast (SD/mean) {rep.contrast:.3f}",
        f"saturated pixels {100 * rep.saturated_fraction:.3f} % "
        f"(low {100 * rep.saturated_low_fraction:.3f} %, "
        f"high {100 * rep.saturated_high_fraction:.3f} %)",
        f"image noise sigma {rep.noise_sigma:.3f} grey levels ({src[rep.noise_source]})",
        "",
        " ".join(
            f"{h:>9}"
            for h in ("subset", "sigma_u", "sigma_v", "SSSIG u", "SSSIG v", "limit u", "limit v")
        )
        + "      weak   [px]",
    ]
    for s in rep.subsets:
        lines.append(
            f"{s.subset_size_px:>9} {s.sigma_u_px:>9.4f} {s.sigma_v_px:>9.4f} {s.sssig_u_px:>9.4f} "
            f"{s.sssig_v_px:>9.4f} {s.limit_u_px:>9.4f} {s.limit_v_px:>9.4f} "
            f"{100 * s.weak_fraction:>8.1f}%"
        )
    lines.append(
        "(sigma: first-order ZNSSD IC-GN model; SSSIG: sqrt(2) sigma / sqrt(SSSIG) with the noisy "
        "gradients; limit: the Cramér-Rao limit of any estimator, noise gradients removed)"
    )
    if rep.target_noise_px is not None:
        if rep.recommended_subset_px is None:
            lines.append(
                f"no candidate subset reaches {rep.target_noise_px:g} px; use a larger subset, "
                "a finer / higher-contrast speckle or less image noise"
            )
        else:
            best = rep.recommended_subset_px
            lines.append(f"recommended subset for {rep.target_noise_px:g} px noise: {best} px")
    if rep.saturated_fraction > 0.01:
        lines.append("warning: more than 1 % of the ROI is saturated; reduce exposure or gain")
    if rep.speckle_diameter_px < 3.0:
        lines.append(
            "warning: speckles smaller than 3 px alias; defocus slightly or use a coarser pattern"
        )
    return "\n".join(lines)


def plot_noise_map(image, centres_xy, sigma_px, subset_size_px: int, path) -> pathlib.Path:
    """PNG: the image in grey with the predicted noise of each subset centre in colour.

    Parameters
    ----------
    image : (H, W) array
    centres_xy : (M, 2) int array
        Subset centres on a regular grid (:func:`panodic.design.speckle.noise_map`).
    sigma_px : (M,) float array
        Predicted noise per centre, px (inf = texture too weak, drawn in black).
    """
    from matplotlib.figure import Figure

    out = pathlib.Path(path)
    if out.suffix.lower() != ".png":
        raise InputError(
            f"the noise map is written as PNG; give a name ending in .png, not {out.name!r}"
        )
    img = np.asarray(image, dtype=np.float64)
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    ax = fig.subplots()
    ax.imshow(img, cmap="gray")
    c = np.asarray(centres_xy)
    if len(c):
        xs, ys = np.unique(c[:, 0]), np.unique(c[:, 1])
        grid = np.full((len(ys), len(xs)), np.nan)
        grid[np.searchsorted(ys, c[:, 1]), np.searchsorted(xs, c[:, 0])] = sigma_px
        finite = np.isfinite(grid)
        vmin, vmax = np.nanpercentile(grid[finite], [2, 98]) if finite.any() else (0.0, 1.0)
        dx = xs[1] - xs[0] if len(xs) > 1 else 1
        dy = ys[1] - ys[0] if len(ys) > 1 else 1
        extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[-1] + dy / 2, ys[0] - dy / 2)
        weak = np.where(np.isinf(grid), 1.0, np.nan)
        ax.imshow(
            np.where(finite, grid, np.nan),
            extent=extent,
            cmap="viridis",
            alpha=0.75,
            vmin=vmin,
            vmax=vmax,
            interpolation="nearest",
        )
        im = ax.images[-1]
        ax.imshow(
            weak, extent=extent, cmap="gray_r", vmin=0, vmax=1, alpha=0.9, interpolation="nearest"
        )
        fig.colorbar(
            im, ax=ax, label=f"predicted displacement noise [px] ({subset_size_px} px subsets)"
        )
    ax.set_title("panodic speckle: predicted noise (worse of u, v); black = texture too weak")
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    return out
