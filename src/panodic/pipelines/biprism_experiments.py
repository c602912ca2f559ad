"""The multi-biprism measurements (METHODS §11): post radius, null strain, tube inflation.

Each function takes the reference (and current) image sets of one sample, the per-view models of
the three treatments and the DIC settings, and returns plain numbers (mm, strain) plus the arrays
a report needs. Ground truth (``ImageSet.points`` / ``.material``) is only used for scoring.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from panodic.errors import DegenerateInputError
from panodic.pipelines.biprism_recon import (
    build_patches,
    merge_patches,
    patch_points,
    ring_order,
    sample_roi,
    seam_offsets,
    track_patches,
    triangulate_patches,
)
from panodic.recon.cylinder import fit_cylinder
from panodic.surface.mesh import tube_mesh
from panodic.surface.strain import triangle_strain

__all__ = ["Reference", "reconstruct_reference", "cylinder_metrics", "state_strain",
           "axis_offset_mm", "stats"]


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


def reconstruct_reference(images, models: dict, *, subset_px: int, step_px: int, mim_settings,
                          merge_radius_mm: float, max_ray_mm: float = 0.1) -> Reference:
    """Patches, triangulation with every treatment, the merged 360° cloud (Snell) + truth."""
    t0 = time.perf_counter()
    rois = [sample_roi(im, subset_px) for im in images.images]
    ring = ring_order(models["snell"])
    patches = build_patches(images.images, images.crops, rois, ring, step_px, mim_settings)
    tris = {name: triangulate_patches(patches, m, max_ray_distance_mm=max_ray_mm)
            for name, m in models.items() if name in ("dlt", "warp", "snell")}
    cloud = merge_patches(tris["snell"], merge_radius_mm)
    truth = np.full((len(cloud.points), 3), np.nan)
    mat = np.full((len(cloud.points), 2), np.nan)
    if images.points is not None:
        g_pts, g_mat = [], []
        for p in patches:
            gi = p.grid_crop.astype(int)
            g_pts.append(images.points[p.views[0]][gi[:, 1], gi[:, 0]])
            g_mat.append(images.material[p.views[0]][gi[:, 1], gi[:, 0]])
        truth, mat = cloud.gather(g_pts), cloud.gather(g_mat)
    return Reference(patches, rois, ring, tris, cloud, truth, mat, time.perf_counter() - t0)


def axis_offset_mm(fit, true_point=(0.0, 0.0, 0.0), true_axis=(0.0, 0.0, 1.0), z_mm=None) -> float:
    """Distance between the fitted and the true axis at height ``z_mm`` (default: fit point)."""
    a, p = np.asarray(fit.axis, float), np.asarray(fit.point, float)
    ta, tp = np.asarray(true_axis, float), np.asarray(true_point, float)
    z = p[2] if z_mm is None else z_mm
    q = p + a * (z - p[2]) / a[2]
    d = q - tp
    return float(np.linalg.norm(d - (d @ ta) * ta))


def cylinder_metrics(ref: Reference, radius_mm: float) -> dict:
    """Nominal-radius one-axis cylinder fit of the whole 360° cloud, per treatment."""
    out = {}
    for name, tris in ref.tris.items():
        pts = patch_points(tris, ref.cloud)
        ok = np.all(np.isfinite(pts), axis=1)
        if ok.sum() < 10:
            out[name] = {"mean": float("nan"), "sd": float("nan"), "axis_error_mm": float("nan")}
            continue
        try:
            fit = fit_cylinder(pts[ok], radius=radius_mm, axis_guess=[0.0, 0.0, 1.0])
        except DegenerateInputError:
            out[name] = {"mean": float("nan"), "sd": float("nan"), "axis_error_mm": float("nan")}
            continue
        seams = seam_offsets(tris, ref.cloud, fit.point, fit.axis, radius_mm)
        out[name] = {"mean": float(fit.mean), "sd": float(fit.sd),
                     "axis_error_mm": axis_offset_mm(fit), "n_points": int(ok.sum()),
                     "patch_offsets_mm": [round(float(s), 5) for s in seams],
                     "fit": fit}
    return out


def state_strain(ref: Reference, ref_images, cur_images, models: dict, dic_settings, *,
                 axis_fit, treatments=("snell",), max_ray_mm: float = 0.1) -> dict:
    """Track one state, triangulate it, and compute triangle strain on the reference mesh."""
    t0 = time.perf_counter()
    cur_patches = track_patches(ref.patches, ref_images.images, cur_images.images,
                                ref_images.crops, ref.rois, dic_settings)
    t_track = time.perf_counter() - t0
    ref_pts = ref.cloud.points
    out = {"track_s": t_track}
    tri_cache = {}
    for name in treatments:
        t1 = time.perf_counter()
        cur_tris = triangulate_patches(cur_patches, models[name], max_ray_distance_mm=max_ray_mm)
        rp = ref_pts if name == "snell" else patch_points(ref.tris[name], ref.cloud)
        cp = patch_points(cur_tris, ref.cloud)
        tri_cache[name] = (rp, cp)
        out[f"{name}_triangulate_s"] = time.perf_counter() - t1
    rp, cp = tri_cache["snell"] if "snell" in tri_cache else next(iter(tri_cache.values()))
    ok = np.all(np.isfinite(rp), axis=1) & np.all(np.isfinite(cp), axis=1)
    t2 = time.perf_counter()
    triangles = tube_mesh(rp, axis_fit.point, axis_fit.axis, valid=ok)
    out["mesh_s"] = time.perf_counter() - t2
    out["triangles"] = triangles
    out["valid"] = ok
    for name, (rp_n, cp_n) in tri_cache.items():
        t3 = time.perf_counter()
        ts = triangle_strain(rp_n, cp_n, triangles, axis=(axis_fit.point, axis_fit.axis))
        out[name] = {"strain": ts, "ref": rp_n, "cur": cp_n,
                     "strain_s": time.perf_counter() - t3}
    out["seconds"] = time.perf_counter() - t0
    return out
