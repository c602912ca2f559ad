"""The drawing of a described rig (``panodic rig check``): top view, side view and the sample
angles each view sees (:func:`draw_rig`).

Top view (world x-y): the sample's circle, the bath's walls or the cone's bands, each camera
(a hollow marker where its position is "unknown" and assumed), its optical axis and, per view,
the rays of the image's middle row that reach the sample region (the view's field of view at
the sample's mid-height; refracted or reflected rays drawn as they travel). Side view (distance
from the sample axis against height): the sample's extent, the bath's walls or the cone's
profile and liquid level, and the rays of each camera's middle image column. Coverage: per view,
the azimuths it sees over the whole measured length (dark) or over part of it (light), and the
common ROI of neighbouring views (the paper's Fig. 2).
"""

from __future__ import annotations

import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from panodic.io.atomic import atomic_path  # noqa: E402
from panodic.rigs.coverage import measuring_views  # noqa: E402

__all__ = ["draw_rig"]

_RAYS = 25  # rays drawn per view and image line


def _colours(n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]


def _traced(view, xy):
    """(origins, ends) of the rays of pixels ``xy`` through ``view``: the last segment from its
    origin to its closest approach to the sample axis (world z)."""
    rays = view.rays(np.asarray(xy, float))
    o = np.asarray(rays.origins, float)
    d = np.asarray(rays.directions, float)
    ok = np.asarray(rays.valid, bool) & np.all(np.isfinite(d), axis=1)
    dxy = np.einsum("ij,ij->i", d[:, :2], d[:, :2])
    s = np.where(dxy > 1e-12, -np.einsum("ij,ij->i", o[:, :2], d[:, :2]) / np.maximum(dxy, 1e-12),
                 0.0)
    s = np.where(s > 0, s, 0.0)
    return o[ok], (o + s[:, None] * d)[ok]


def _bath_outline(ax, rig):
    bath = rig.bath()
    c = np.asarray(bath.center, float)
    rot = np.asarray(bath.world_from_bath, float)
    for half in (bath.inner_half_width_mm, bath.outer_half_width_mm):
        sq = np.array([[1, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 0], [1, 1, 0]], float) * half
        w = c + sq @ rot.T
        ax.plot(w[:, 0], w[:, 1], color="0.35", lw=1.2)


def _top(ax, rig, coverage, colours, names):
    r = coverage.radius_mm
    t = np.linspace(0, 2 * math.pi, 181)
    ax.fill(r * np.cos(t), r * np.sin(t), color="0.75", zorder=3, label="sample")
    if hasattr(rig, "bath"):
        _bath_outline(ax, rig)
    if hasattr(rig, "mirror"):
        tb = math.tan(rig.half_angle_rad)
        for h, style in ((rig.mirror_h_range_mm, "-"), (rig.dot_band_h_range_mm, ":")):
            for z in h:
                ax.plot(z * tb * np.cos(t), z * tb * np.sin(t), style, color="0.35", lw=1.0)
    cams = getattr(rig, "virtual_cameras", rig.cameras)()
    zmid = 0.5 * sum(coverage.z_range_mm)
    k_view = 0
    for k, (name, cam, vs) in enumerate(zip(names, cams, measuring_views(rig), strict=True)):
        c = np.asarray(cam.center, float)
        known = coverage.cameras[k].known
        for view in vs:
            col = colours[k_view]
            k_view += 1
            w, h = view.image_size
            row = _middle_row(view, zmid)
            xy = np.column_stack([np.linspace(0, w - 1, _RAYS), np.full(_RAYS, row)])
            o, e = _traced(view, xy)
            for a, b in zip(o, e, strict=True):
                ax.plot([c[0], a[0], b[0]], [c[1], a[1], b[1]], color=col, lw=0.6, alpha=0.7)
        ax.plot(*c[:2], marker="s", ms=8, mfc="k" if known else "w", mec="k", zorder=5)
        ax.annotate(name + ("" if known else " (assumed)"), c[:2], textcoords="offset points",
                    xytext=(6, 6), fontsize=8)
        axis = np.asarray(cam.R, float)[2]
        L = 0.25 * max(float(np.linalg.norm(c[:2])), 4 * r)
        ax.plot([c[0], c[0] + L * axis[0]], [c[1], c[1] + L * axis[1]], "k-.", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("top view (rays of each view's middle image row)")
    ax.grid(alpha=0.3)


def _middle_row(view, zmid):
    """The image row through which the view sees the sample's mid-height (the centre row when
    the axis point does not project)."""
    xy, ok = view.project(np.array([[0.0, 0.0, zmid]]))
    h = view.image_size[1]
    if ok[0] and np.isfinite(xy[0, 1]) and 0 <= xy[0, 1] <= h - 1:
        return float(xy[0, 1])
    return 0.5 * (h - 1)


def _side(ax, rig, coverage, colours, names):
    r = coverage.radius_mm
    z0, z1 = coverage.z_range_mm
    ax.fill([-r, r, r, -r], [z0, z0, z1, z1], color="0.75", zorder=3, label="sample")
    top = None
    if hasattr(rig, "bath"):
        b = rig.bath()
        lo, hi = (b.center[2] + v for v in b.height_range_mm)
        for x in (b.inner_half_width_mm, b.outer_half_width_mm):
            ax.plot([x, x], [lo, hi], color="0.35", lw=1.2)
            ax.plot([-x, -x], [lo, hi], color="0.35", lw=1.2)
    if hasattr(rig, "mirror"):
        tb = math.tan(rig.half_angle_rad)
        for (a, b), style in ((rig.mirror_h_range_mm, "-"), (rig.dot_band_h_range_mm, ":")):
            for s in (1, -1):
                ax.plot([s * a * tb, s * b * tb], [a, b], style, color="0.2", lw=2)
        ax.plot([0, rig.dot_band_h_range_mm[1] * tb], [0, rig.dot_band_h_range_mm[1]], color="0.6",
                lw=0.6)
        ax.plot([0, -rig.dot_band_h_range_mm[1] * tb], [0, rig.dot_band_h_range_mm[1]],
                color="0.6", lw=0.6)
        if rig.water_level_mm is not None:
            ax.axhline(rig.water_level_mm, color="tab:blue", lw=0.8, ls="--")
        top = 1.6 * max(rig.dot_band_h_range_mm[1], rig.water_level_mm or 0.0)
    cams = getattr(rig, "virtual_cameras", rig.cameras)()
    k_view = 0
    for k, (name, cam, vs) in enumerate(zip(names, cams, measuring_views(rig), strict=True)):
        c = np.asarray(cam.center, float)
        az = math.atan2(c[1], c[0]) if math.hypot(c[0], c[1]) > 1e-9 else 0.0
        e = np.array([math.cos(az), math.sin(az), 0.0])

        def rz(p, e=e):
            return float(np.asarray(p) @ e), float(p[2])

        for view in vs:
            col = colours[k_view]
            k_view += 1
            w, h = view.image_size
            xy, ok = view.project(np.array([[r * e[0], r * e[1], 0.5 * (z0 + z1)]]))
            col_px = float(xy[0, 0]) if ok[0] and np.isfinite(xy[0, 0]) else 0.5 * (w - 1)
            px = np.column_stack([np.full(_RAYS, col_px), np.linspace(0, h - 1, _RAYS)])
            o, ends = _traced(view, px)
            for a, b in zip(o, ends, strict=True):
                pts = [rz(c), rz(a), rz(b)]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], color=col, lw=0.6, alpha=0.7)
        cx, cz = rz(c)
        if top is None or cz <= top:
            ax.plot(cx, cz, marker="s", ms=8, mfc="k" if coverage.cameras[k].known else "w",
                    mec="k", zorder=5)
            ax.annotate(name, (cx, cz), textcoords="offset points", xytext=(6, 6), fontsize=8)
        else:
            ax.annotate(f"{name} at z = {cz:.0f} mm", (cx, top), textcoords="offset points",
                        xytext=(0, -12 - 10 * k), fontsize=7, ha="center")
    if top is not None:
        ax.set_ylim(-0.05 * top, top)
        ax.set_xlim(-0.8 * top, 0.8 * top)
    ax.set_xlabel("distance from the sample axis, toward each camera (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title("side view (rays of each view's middle image column)")
    ax.set_aspect("equal", adjustable="box" if top is not None else "datalim")
    ax.grid(alpha=0.3)


def _coverage(ax, coverage, colours):
    az = coverage.azimuth_deg
    step = 360.0 / len(az)
    for i, v in enumerate(coverage.views):
        y = len(coverage.views) - 1 - i
        ax.bar(az[v.seen_any], 0.8, width=step, bottom=y - 0.4, color=colours[i], alpha=0.3,
               align="center", linewidth=0)
        ax.bar(az[v.seen], 0.8, width=step, bottom=y - 0.4, color=colours[i], align="center",
               linewidth=0)
        ax.text(361, y, f"{v.arc_deg:.0f} deg", va="center", fontsize=7)
    ax.set_yticks(range(len(coverage.views)))
    ax.set_yticklabels([v.name for v in coverage.views][::-1], fontsize=7)
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("sample azimuth about the axis (deg, from +x counter-clockwise)")
    rois = ", ".join(f"{coverage.views[c.views[0]].name} & {coverage.views[c.views[1]].name} "
                     f"{c.deg:.0f}" for c in coverage.neighbours[:4])
    more = " ..." if len(coverage.neighbours) > 4 else ""
    ax.set_title(f"sample angles each view sees (dark: the whole length); seen by >= 2 views: "
                 f"{coverage.multi_view_deg:.0f} deg\ncommon ROI (deg): {rois}{more}",
                 fontsize=8)
    ax.grid(axis="x", alpha=0.3)


def draw_rig(rig, coverage, names, path, title: str = "") -> pathlib.Path:
    """Write the rig drawing (module docstring) of ``rig`` with its ``coverage``
    (:func:`panodic.rigs.coverage.rig_coverage`) to the PNG ``path``."""
    colours = _colours(len(coverage.views))
    fig = plt.figure(figsize=(15, 9.5))
    grid = fig.add_gridspec(2, 2, height_ratios=(3, 2))
    _top(fig.add_subplot(grid[0, 0]), rig, coverage, colours, names)
    _side(fig.add_subplot(grid[0, 1]), rig, coverage, colours, names)
    _coverage(fig.add_subplot(grid[1, :]), coverage, colours)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return path
