"""The multi-biprism measurements (METHODS §11): post radius, null strain, tube inflation.

Each function takes the reference (and current) image sets of one sample, the per-view models of
the three treatments and the DIC settings, and returns plain numbers (mm, strain) plus the arrays
a report needs. Ground truth (``ImageSet.points`` / ``.material``) is only used for scoring.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from panodic.pipelines.ring_recon import (
    build_patches,
    merge_patches,
    patch_points,
    patch_quality,
    ring_order,
    sample_roi,
    track_patches,
    triangulate_patches,
)
from panodic.surface.mesh import tube_mesh
from panodic.surface.smoothing import smoothed_strain
from panodic.surface.strain import triangle_strain

__all__ = ["Reference", "reconstruct_reference", "track_state", "state_strain", "stats",
           "displacement_outliers",
           "patch_strain", "CloudStrain", "MODEL_RAY_LIMIT_MM"]


#: Ray miss limit (mm) of the approximate treatments: a plain DLT / warp in water is wrong by tenths
#: of a millimetre, so its rays miss each other by that much; a tight limit would drop their points
#: and hide the very error being measured.
MODEL_RAY_LIMIT_MM = 1.0
#: Treatments whose rays meet exactly (the Snell bath model, central views in air, the model-free
#: ray fields of calib.ray_field): they keep the tight ray limit.
EXACT_MODELS = ("snell", "air", "rays", "depth_warp")


def _ray_limit(name, snell_limit):
    return snell_limit if name in EXACT_MODELS else max(snell_limit, MODEL_RAY_LIMIT_MM)


def stats(values) -> dict:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if not len(v):
        return {"mean": float("nan"), "sd": float("nan"), "n": 0}
    return {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1) if len(v) > 1 else 0.0),
            "n": int(len(v))}


@dataclass(frozen=True, eq=False)
class Reference:
    """Reference-state reconstruction shared by every treatment and later state."""

    patches: list
    rois: list
    ring: list
    tris: dict  # treatment -> list of Triangulation per patch
    cloud: object  # PatchCloud of the Snell (reference) treatment
    truth: np.ndarray  # (M, 3) true points of the merged cloud (NaN when unknown)
    material: np.ndarray  # (M, 2) their material coordinates
    seconds: float


def reconstruct_reference(images, models: dict, *, subset_size_px: int, step_px: int, mim_settings,
                          merge_radius_mm: float, max_ray_mm: float = 0.1, primary: str = "snell",
                          prior=None, rois=None) -> Reference:
    """Patches, triangulation with every treatment, the merged 360° cloud (``primary``) + truth.

    ``models`` maps treatment names ("dlt", "warp", "rays", "depth_warp", "snell"; "air" for
    central views in air) to per-view models; the ring order and the merged cloud come from
    ``models[primary]``. ``max_ray_mm`` bounds the ray miss distance of the models whose rays
    meet (:data:`EXACT_MODELS`: Snell, air, the model-free ray fields); the uncorrected
    treatments (DLT, warp) get :data:`MODEL_RAY_LIMIT_MM` (their rays do not meet exactly by
    construction). ``prior`` gives MIM geometric start matches (ring_recon.prior_matches);
    ``rois`` the sample regions (default: :func:`sample_roi` of each image).
    """
    t0 = time.perf_counter()
    if rois is None:
        rois = [sample_roi(im, subset_size_px) for im in images.images]
    ring = ring_order(models[primary])
    patches = build_patches(images.images, images.crops, rois, ring, step_px, mim_settings,
                            prior=prior)
    tris = {name: triangulate_patches(patches, m, max_ray_distance_mm=_ray_limit(name, max_ray_mm))
            for name, m in models.items() if name in ("dlt", "warp", *EXACT_MODELS)}
    cloud = merge_patches(tris[primary], merge_radius_mm)
    truth = np.full((len(cloud.points), 3), np.nan)
    mat = np.full((len(cloud.points), 2), np.nan)
    if getattr(images, "points", None) is not None:
        g_pts, g_mat = [], []
        for p in patches:
            gi = p.grid_crop.astype(int)
            g_pts.append(images.points[p.views[0]][gi[:, 1], gi[:, 0]])
            g_mat.append(images.material[p.views[0]][gi[:, 1], gi[:, 0]])
        truth, mat = cloud.gather(g_pts), cloud.gather(g_mat)
    return Reference(patches, rois, ring, tris, cloud, truth, mat, time.perf_counter() - t0)


def displacement_outliers(ref_points, cur_points, valid, radius_mm: float, *,
                          threshold: float = 3.0, floor_mm: float = 0.003) -> np.ndarray:
    """Local normalized residual test of the 3-D displacement: True where a point is an outlier.

    The displacement of each point's neighbours within ``radius_mm`` (reference positions, the
    point itself left out) is fitted by an affine function of position; the point's residual from
    that prediction, normalised by the neighbours' median residual plus ``floor_mm``, above
    ``threshold`` flags it (a bad tracked point or bad match). The affine fit, unlike a plain
    median, follows the displacement gradient of a strongly strained sample (10 % strain moves
    neighbours 1 mm apart by 0.1 mm relative to each other). Points with fewer than 5 neighbours
    are flagged too.
    """
    ref = np.asarray(ref_points, float)
    u = np.asarray(cur_points, float) - ref
    ok = np.asarray(valid, bool)
    out = np.zeros(len(ref), bool)
    idx = np.flatnonzero(ok)
    if len(idx) < 6:
        return out
    pr, ui = ref[idx], u[idx]
    nbrs = cKDTree(pr).query_ball_point(pr, r=radius_mm)
    for a, nb in enumerate(nbrs):
        nb = [b for b in nb if b != a]
        if len(nb) < 5:
            out[idx[a]] = True
            continue
        A = np.column_stack([np.ones(len(nb)), (pr[nb] - pr[a]) / radius_mm])
        coef, *_ = np.linalg.lstsq(A, ui[nb], rcond=1e-6)
        res_n = np.median(np.linalg.norm(ui[nb] - A @ coef, axis=1))
        out[idx[a]] = np.linalg.norm(ui[a] - coef[0]) / (res_n + floor_mm) > threshold
    return out


@dataclass(frozen=True, eq=False)
class CloudStrain:
    """Smoothed strain of the merged cloud's points (M,): each value from the point's own patch.

    E1, E2 principal Green-Lagrange strains, ``trace`` E11 + E22, E_cc / E_aa / E_ca
    circumferential, axial and shear components about the fitted axis; ``valid`` (M,) bool.
    """

    E1: np.ndarray
    E2: np.ndarray
    trace: np.ndarray
    E_cc: np.ndarray
    E_aa: np.ndarray
    E_ca: np.ndarray
    valid: np.ndarray


def _interior(points, ok, h, max_offset: float = 0.3, min_count_fraction: float = 0.6,
              min_spread: float = 0.3):
    """Nodes whose gauge window is well filled: neighbour centroid within ``max_offset`` h of the
    node, at least ``min_count_fraction`` of the median neighbour count and an in-plane spread
    ratio (second / first eigenvalue of the neighbours' scatter) above ``min_spread`` (a
    quadratic fit at a patch edge or on a lone column of points extrapolates: its strain is
    noise)."""
    out = np.zeros(len(points), bool)
    idx = np.flatnonzero(ok)
    if len(idx) < 4:
        return out
    p = points[idx]
    nb = cKDTree(p).query_ball_point(p, r=h)
    cnt = np.array([len(n) for n in nb])
    off = np.empty(len(p))
    spread = np.empty(len(p))
    for a, (n, q) in enumerate(zip(nb, p, strict=True)):
        d = p[n] - p[n].mean(axis=0)
        off[a] = np.linalg.norm(p[n].mean(axis=0) - q)
        ev = np.linalg.eigvalsh(d.T @ d) if len(n) > 2 else np.zeros(3)
        spread[a] = ev[1] / ev[2] if ev[2] > 0 else 0.0  # in-plane aspect (1: round window)
    out[idx] = ((off < max_offset * h) & (cnt >= min_count_fraction * np.median(cnt))
                & (spread > min_spread))
    return out


def patch_strain(ref_tris, cur_tris, cloud, gauge_length_mm: float, axis, *,
                 outlier_radius_mm: float | None = None, fill_radius_mm: float | None = None):
    """Smoothed strain of every patch on its own points, gathered onto the merged cloud.

    Strain is computed patch by patch (one master view and its matched neighbours), so a gauge
    window never mixes points of two patches whose small calibration offsets would read as strain.
    Points missing in either state and points failing the displacement median test
    (:func:`displacement_outliers`) are left out, and so are nodes whose gauge window is not
    filled (patch edges, holes: their quadratic fit extrapolates); a merged point left without a
    value takes that of the nearest valid point of another patch within ``fill_radius_mm``
    (default 0.25 gauge lengths). Returns ``(CloudStrain, n_outliers)``.
    """
    radius = outlier_radius_mm or 0.5 * gauge_length_mm
    keys = ("E1", "E2", "trace", "E_cc", "E_aa", "E_ca")
    per = {k: [] for k in keys}
    per_valid, n_bad = [], 0
    for rt, ct in zip(ref_tris, cur_tris, strict=False):
        ok = rt.valid & ct.valid
        bad = displacement_outliers(rt.points, ct.points, ok, radius)
        ok &= ~bad
        n_bad += int(bad.sum())
        n = len(rt.points)
        if ok.sum() >= 10:
            sm = smoothed_strain(np.where(ok[:, None], rt.points, 0.0),
                                 np.where(ok[:, None], ct.points, 0.0), gauge_length_mm,
                                 axis=axis, valid=ok)
            vals = {"E1": sm.E1, "E2": sm.E2, "trace": sm.trace, "E_cc": sm.E_cc,
                    "E_aa": sm.E_aa, "E_ca": sm.E_ca}
            good = sm.valid & ok & _interior(rt.points, ok, 0.5 * gauge_length_mm)
        else:
            vals = {k: np.full(n, np.nan) for k in keys}
            good = np.zeros(n, bool)
        for k in keys:
            per[k].append(np.where(good, vals[k], np.nan))
        per_valid.append(good)
    fields = {k: cloud.gather(per[k]) for k in keys}
    valid = cloud.gather(per_valid).astype(bool)
    # a merged point at the edge of its own patch takes the strain of the nearest valid point of
    # another patch within ``fill_radius_mm`` (where that patch's window is well filled)
    fill = 0.25 * gauge_length_mm if fill_radius_mm is None else fill_radius_mm
    todo = np.flatnonzero(~valid & np.all(np.isfinite(cloud.points), axis=1))
    best = np.full(len(todo), np.inf)
    for pi, (rt, good) in enumerate(zip(ref_tris, per_valid, strict=True)):
        if not len(todo) or not good.any():
            continue
        rows = np.flatnonzero(good)
        d, j = cKDTree(rt.points[rows]).query(cloud.points[todo], distance_upper_bound=fill)
        take = np.isfinite(d) & (d < best)
        for k in keys:
            fields[k][todo[take]] = per[k][pi][rows[j[take]]]
        best[take] = d[take]
    valid[todo[np.isfinite(best)]] = True
    return CloudStrain(**fields, valid=valid), n_bad


def track_state(ref: Reference, ref_images, cur_images, models: dict, dic_settings, *,
                treatments=("snell",), max_ray_mm: float = 0.1) -> dict:
    """Track one state from the reference and triangulate both with the same views.

    Returns ``{"track_s": seconds, "patches": the tracked patches (their ``zncc`` the
    tracking's), name: (ref_tris, cur_tris, seconds)}`` per treatment: the
    per-patch triangulations (:func:`panodic.pipelines.ring_recon.triangulate_patches`) of the
    reference and of the state, each point from the views that tracked it in both (a change of
    the ray set moves a point by the small inconsistency between views, which would read as
    strain). Points whose rays miss by more than ``max_ray_mm`` (Snell; :data:`MODEL_RAY_LIMIT_MM`
    for DLT / warp) are invalid.
    """
    t0 = time.perf_counter()
    cur_patches = track_patches(ref.patches, ref_images.images, cur_images.images,
                                ref_images.crops, ref.rois, dic_settings)
    out = {"track_s": time.perf_counter() - t0, "patches": cur_patches}
    both = [p.valid & c.valid for p, c in zip(ref.patches, cur_patches, strict=True)]
    ref_same = [replace(p, xy=np.where(b[:, :, None], p.xy, np.nan))
                for p, b in zip(ref.patches, both, strict=True)]
    cur_same = [replace(c, xy=np.where(b[:, :, None], c.xy, np.nan))
                for c, b in zip(cur_patches, both, strict=True)]
    for name in treatments:
        t1 = time.perf_counter()
        limit = _ray_limit(name, max_ray_mm)
        ref_tris = triangulate_patches(ref_same, models[name], max_ray_distance_mm=limit)
        cur_tris = triangulate_patches(cur_same, models[name], max_ray_distance_mm=limit)
        out[name] = (ref_tris, cur_tris, time.perf_counter() - t1)
    return out


def state_strain(ref: Reference, ref_images, cur_images, models: dict, dic_settings, *,
                 axis_fit, treatments=("snell",), max_ray_mm: float = 0.1,
                 gauge_length_mm: float = 2.0, outlier_radius_mm: float | None = None,
                 triangles: bool = True) -> dict:
    """Track one state (:func:`track_state`), triangulate it, and compute its strain.

    The default strain (``out[name]["strain"]``, a :class:`CloudStrain`) is the smoothed strain of
    every merged point: a quadratic fit of the displacement within ``gauge_length_mm``
    (surface.smoothed_strain) on the point's own patch (:func:`patch_strain`), after dropping
    points whose displacement fails the normalized median test. ``triangles=True`` adds the raw
    per-triangle strain of the merged cloud on the reference mesh (``"triangle_strain"``; noisy,
    and E1 of a noisy triangle is biased positive).
    """
    t0 = time.perf_counter()
    tracked = track_state(ref, ref_images, cur_images, models, dic_settings,
                          treatments=treatments, max_ray_mm=max_ray_mm)
    out = {"track_s": tracked["track_s"]}
    axis = (axis_fit.point, axis_fit.axis)
    for name in treatments:
        ref_tris, cur_tris, tri_s = tracked[name]
        out[f"{name}_triangulate_s"] = tri_s
        t2 = time.perf_counter()
        cs, n_bad = patch_strain(ref_tris, cur_tris, ref.cloud, gauge_length_mm, axis,
                                 outlier_radius_mm=outlier_radius_mm)
        out[name] = {"strain": cs, "ref": patch_points(ref_tris, ref.cloud),
                     "cur": patch_points(cur_tris, ref.cloud), "n_outliers": n_bad,
                     "cur_quality": patch_quality(cur_tris, ref.cloud),
                     "strain_s": time.perf_counter() - t2}
    first = out[treatments[0]]
    finite = np.all(np.isfinite(first["ref"]), axis=1) & np.all(np.isfinite(first["cur"]), axis=1)
    out["n_tracked"] = int(finite.sum())
    out["n_outliers"] = first["n_outliers"]
    out["valid"] = first["strain"].valid
    if triangles:
        t3 = time.perf_counter()
        rp, _cp = first["ref"], first["cur"]
        out["triangles"] = tube_mesh(rp, axis_fit.point, axis_fit.axis, valid=finite)
        for name in treatments:
            out[name]["triangle_strain"] = triangle_strain(out[name]["ref"], out[name]["cur"],
                                                           out["triangles"], axis=axis)
        out["mesh_s"] = time.perf_counter() - t3
    out["seconds"] = time.perf_counter() - t0
    return out
