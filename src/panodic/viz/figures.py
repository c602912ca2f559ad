"""PNG figures of measured surfaces: unwrapped maps, 3-D views and error histograms (matplotlib)."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from panodic.io.atomic import atomic_path  # noqa: E402


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def unwrapped_map(
    path,
    angle_rad,
    axial_mm,
    values,
    *,
    title: str,
    label: str,
    cmap: str = "viridis",
    symmetric: bool = False,
) -> pathlib.Path:
    """A field over the unwrapped surface: angle (deg) horizontally, axial position vertically."""
    a = np.degrees(np.asarray(angle_rad, float))
    z = np.asarray(axial_mm, float)
    v = np.asarray(values, float)
    ok = np.isfinite(a) & np.isfinite(z) & np.isfinite(v)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    kw = {}
    if symmetric and ok.any():
        lim = np.nanpercentile(np.abs(v[ok]), 99) or 1.0
        kw = {"vmin": -lim, "vmax": lim}
    if ok.sum() >= 3:
        sc = ax.tricontourf(a[ok], z[ok], v[ok], levels=24, cmap=cmap, **kw)
        fig.colorbar(sc, ax=ax, label=label)
    ax.set_xlabel("angle about the axis (deg)")
    ax.set_ylabel("axial position (mm)")
    ax.set_title(title)
    return _save(fig, path)


def surface_view(
    path, points_mm, triangles, values, *, title: str, label: str, cmap: str = "viridis"
) -> pathlib.Path:
    """A 3-D view of the triangulated surface coloured by a per-point field."""
    p = np.asarray(points_mm, float)
    tri = np.asarray(triangles, int)
    v = np.asarray(values, float)
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    finite = np.all(np.isfinite(p), axis=1)
    if len(tri):
        tri = tri[finite[tri].all(axis=1)]  # invalid points leave holes
    if len(tri):
        vt = v[tri]
        counts = np.isfinite(vt).sum(axis=1)
        # mean of the finite corner values; a triangle whose corners are all NaN stays NaN
        face = np.where(counts > 0, np.nansum(vt, axis=1) / np.maximum(counts, 1), np.nan)
        good = np.isfinite(face)
        q = np.where(finite[:, None], p, 0.0)
        coll = ax.plot_trisurf(
            q[:, 0],
            q[:, 1],
            q[:, 2],
            triangles=tri[good],
            cmap=cmap,
            linewidth=0,
            antialiased=False,
        )
        coll.set_array(face[good])
        fig.colorbar(coll, ax=ax, shrink=0.6, label=label)
        used = p[np.unique(tri)]
        span = np.ptp(used, axis=0).max() / 2
        mid = (used.max(axis=0) + used.min(axis=0)) / 2
        for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, strict=False):
            setter(m - span, m + span)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title)
    return _save(fig, path)


def error_histogram(path, errors, *, title: str, label: str, bins: int = 60) -> pathlib.Path:
    """Histogram of an error sample with its mean and SD in the legend."""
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
    ax.set_ylabel("count")
    ax.set_title(title)
    return _save(fig, path)
