"""PNG figures of measured surfaces: unwrapped maps, 3-D views and histograms (matplotlib).

Conventions of every figure: the colour bar names the field's definition and unit
(:mod:`panodic.viz.fields`); one-signed fields get a sequential map, signed fields a diverging
map centred on 0; invalid points are never coloured: maps draw the measured triangles only
(flat, one colour per triangle from its corners) over a grey background, so a failed region is
grey, not interpolated over.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from panodic.io.atomic import atomic_path  # noqa: E402
from panodic.viz.fields import colour_scale  # noqa: E402

INVALID_GREY = "0.82"


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def _scale(values, cmap, symmetric):
    if cmap is None:
        name, lo, hi = colour_scale(values, signed=True if symmetric else None)
    else:
        name, lo, hi = colour_scale(values, signed=bool(symmetric))
        name = cmap
    return name, lo, hi


def _draw_map(fig, ax, angle_rad, axial_mm, values, *, title, label, triangles=None,
              valid=None, cameras=None, cmap=None, symmetric=None, categories=0,
              tick_labels=None):
    """:func:`unwrapped_map` drawn on ``ax`` of ``fig`` (``tick_labels``: names of the
    categories on the colour bar)."""
    a = np.degrees(np.asarray(angle_rad, float))
    z = np.asarray(axial_mm, float)
    v = np.asarray(values, float)
    ok = np.isfinite(a) & np.isfinite(z) & np.isfinite(v)
    if valid is not None:
        ok &= np.asarray(valid, bool)
    if categories:
        name = matplotlib.colors.ListedColormap(
            [plt.get_cmap("tab10")(k % 10) for k in range(categories)])
        norm = matplotlib.colors.BoundaryNorm(np.arange(categories + 1) + 0.5, categories)
    else:
        name, lo, hi = _scale(v[ok], cmap, symmetric)
        norm = Normalize(lo, hi)
    ax.set_facecolor(INVALID_GREY)
    tri = None if triangles is None else np.asarray(triangles, int).reshape(-1, 3)
    if tri is not None and len(tri):
        keep = ok[tri].all(axis=1) & (np.ptp(a[tri], axis=1) < 180.0)
        tri = tri[keep]
    if tri is not None and len(tri):
        face = v[tri[:, 0]] if categories else v[tri].mean(axis=1)
        mappable = ax.tripcolor(a, z, tri, facecolors=face, cmap=name, norm=norm,
                                shading="flat", edgecolors="none")
    elif ok.any():
        mappable = ax.scatter(a[ok], z[ok], c=v[ok], s=4, cmap=name, norm=norm, linewidths=0)
    else:
        mappable = plt.cm.ScalarMappable(norm=norm, cmap=name)
        ax.text(0.5, 0.5, "no valid point", transform=ax.transAxes, ha="center")
    bar = fig.colorbar(mappable, ax=ax, label=label)
    if categories:
        bar.set_ticks(np.arange(1, categories + 1),
                      labels=list(tick_labels) if tick_labels else None)
    zs = z[np.isfinite(z)]
    if zs.size:
        ax.set_ylim(zs.min(), zs.max())
    ax.set_xlim(-180, 180)
    ax.set_xticks(np.arange(-180, 181, 45))
    for cam, ang in cameras or ():
        x = float(np.degrees(ang))
        ax.axvline(x, color="k", ls="--", lw=0.8, alpha=0.6)
        ax.text(x, 0.98, cam, transform=ax.get_xaxis_transform(), ha="center", va="top",
                fontsize=7, bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                                  "alpha": 0.8})
    ax.set_xlabel("angle ψ about the reference axis (deg; dashed: camera directions)"
                  if cameras else "angle ψ about the reference axis (deg)")
    ax.set_ylabel("axial position z (mm)")
    ax.set_title(title + ("\n(grey: no valid measurement)" if not ok.all() else ""),
                 fontsize=10, pad=4)


def unwrapped_map(
    path,
    angle_rad,
    axial_mm,
    values,
    *,
    title: str,
    label: str,
    triangles=None,
    valid=None,
    cameras=None,
    cmap: str | None = None,
    symmetric: bool | None = None,
    categories: int = 0,
) -> pathlib.Path:
    """A per-point field over the unwrapped surface: angle (deg) across, axial position up.

    Parameters
    ----------
    angle_rad, axial_mm, values : (N,) per point (the reference configuration's coordinates)
    triangles : (T, 3) mesh; drawn flat where all three corners are valid and finite (triangles
        across the ±180° seam are left out); without a mesh the points are drawn as dots
    valid : (N,) bool, optional; invalid points are grey
    cameras : optional list of (name, angle_rad) drawn as labelled dashed lines at the top
    cmap, symmetric : override the automatic colour scale (:func:`colour_scale`)
    categories : > 0 for integer labels 1..categories (one colour each; a triangle takes its
        first corner's label, never a mean)
    """
    fig, ax = plt.subplots(figsize=(8.4, 3.8))
    _draw_map(fig, ax, angle_rad, axial_mm, values, title=title, label=label,
              triangles=triangles, valid=valid, cameras=cameras, cmap=cmap, symmetric=symmetric,
              categories=categories)
    return _save(fig, path)


def view_maps(path, angle_rad, axial_mm, *, view: str, state: str, roi, seen, zncc,
              position_sd_mm, valid, triangles=None, cameras=None) -> pathlib.Path:
    """One view's three maps of one state over the unwrapped surface (one PNG, stacked).

    Parameters
    ----------
    angle_rad, axial_mm : (N,) the reference positions of the points (rad, mm)
    view, state : names for the titles
    roi : (N,) bool, the points of the measuring grid (the ROI) that have a reference position
    seen : (N,) bool, the view matched the point in this state
    zncc : (N,) its ZNCC (NaN where not matched)
    position_sd_mm : (N,) the point's position SD (mm); drawn where the point is ``valid`` and
        the view matched it
    valid : (N,) bool, the point is measured in this state
    triangles : (T, 3), a mesh of the ROI's points (a triangle is drawn where its corners are
        drawn); cameras : (name, angle_rad) as in :func:`unwrapped_map`

    Coverage: matched / in the ROI but not matched by the view (outside the ROI grey); ZNCC and
    position SD: grey where the view did not match the point (or it is not measured).
    """
    roi, seen = np.asarray(roi, bool), np.asarray(seen, bool)
    n_roi = int(roi.sum())
    n_seen = int((seen & roi).sum())
    fig, axes = plt.subplots(3, 1, figsize=(8.4, 10.6))
    share = f"{n_seen} of {n_roi} points ({100.0 * n_seen / max(n_roi, 1):.1f} %)"
    _draw_map(fig, axes[0], angle_rad, axial_mm, np.where(seen, 1.0, 2.0), valid=roi,
              triangles=triangles, cameras=cameras, categories=2,
              tick_labels=("matched", "not matched"),
              label="the view's match of the ROI's points",
              title=f"{state}, {view}: coverage, {share} of the ROI matched (grey: outside "
                    "the ROI)")
    z = np.asarray(zncc, float)
    own = bool(np.any(seen & roi)) and bool(np.all(z[seen & roi] == 1.0))
    _draw_map(fig, axes[1], angle_rad, axial_mm, z, valid=seen & roi, triangles=triangles,
              cameras=cameras, label="zero-normalised cross-correlation\nof the match (1)",
              title=f"{state}, {view}: ZNCC of each match"
                    + (" (the view whose grid defines the points: 1)" if own else ""))
    use = seen & roi & np.asarray(valid, bool)
    _draw_map(fig, axes[2], angle_rad, axial_mm, position_sd_mm, valid=use,
              triangles=triangles, cameras=cameras,
              label="position SD (mm, worst direction,\nfrom the ray residuals)",
              title=f"{state}, {view}: position SD of the points it matched")
    fig.tight_layout()
    return _save(fig, path)


def surface_view(
    path, points_mm, triangles, values, *, title: str, label: str, cmap: str | None = None,
    symmetric: bool | None = None,
) -> pathlib.Path:
    """A 3-D view of the triangulated surface, each triangle coloured by the mean of its
    corners' values (NaN corners: the triangle is grey; invalid points leave holes); of a
    closed surface, the half that faces the viewer."""
    p = np.asarray(points_mm, float)
    tri = np.asarray(triangles, int).reshape(-1, 3)
    v = np.asarray(values, float)
    fig = plt.figure(figsize=(6.4, 6))
    ax = fig.add_subplot(projection="3d")
    finite = np.all(np.isfinite(p), axis=1)
    if len(tri):
        tri = tri[finite[tri].all(axis=1)]  # invalid points leave holes
    name, lo, hi = _scale(v[np.isfinite(v) & finite], cmap, symmetric)
    norm = Normalize(lo, hi)
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=name)
    if len(tri):
        # matplotlib sorts polygons by mean depth only, so parts of the far side of a closed
        # tube paint over the near side: draw the half whose centroids face the viewer
        # (azimuth of the default view, -60 deg; the interactive report shows the whole)
        azim = np.radians(-60.0)
        eye = np.array([np.cos(azim), np.sin(azim), 0.0])
        used = p[np.unique(tri)]
        centre = 0.5 * (used.max(axis=0) + used.min(axis=0))
        depth = (p[tri].mean(axis=1) - centre) @ eye
        tri = tri[depth >= -0.05 * np.ptp(used, axis=0).max()]
    if len(tri):
        face = v[tri].mean(axis=1)
        colours = mappable.to_rgba(np.where(np.isfinite(face), face, lo))
        colours[~np.isfinite(face)] = matplotlib.colors.to_rgba(INVALID_GREY)
        coll = Poly3DCollection(p[tri], facecolors=colours, edgecolors="none", linewidths=0)
        ax.add_collection3d(coll)
        used = p[np.unique(tri)]
        span = np.ptp(used, axis=0).max() / 2
        mid = (used.max(axis=0) + used.min(axis=0)) / 2
        for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=True):
            setter(m - span, m + span)
    mappable.set_array([])
    fig.colorbar(mappable, ax=ax, shrink=0.6, label=label, pad=0.1)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


def error_histogram(path, errors, *, title: str, label: str, bins: int = 60) -> pathlib.Path:
    """Histogram of a sample with its mean and SD in the legend; ``label`` is the quantity in
    words with its unit (the x axis); y: number of points."""
    e = np.asarray(errors, float)
    e = e[np.isfinite(e)]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    if e.size:
        ax.hist(
            e,
            bins=bins,
            color="#3b6ea8",
            alpha=0.85,
            label=f"mean {e.mean():.4g}, SD {e.std():.4g}, n = {e.size}",
        )
        ax.legend()
    ax.set_xlabel(label)
    ax.set_ylabel("number of points")
    ax.set_title(title, fontsize=10)
    return _save(fig, path)
