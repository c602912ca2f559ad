"""Null-strain benchmark on MultiDIC's real speckled cylinder (cameras 201/202, configurations 1–3).

The cylinder was moved rigidly between configurations, so the true strain is 0 and every strain
measured is error (METHODS §11.3). Steps:

1. Calibration (calib.multidic): checkerboard intrinsics + 11-parameter DLT per camera against the
   cylindrical dot target; DLT cameras work on undistorted pixels.
2. Points: the regular DIC lattice of camera 201 inside MultiDIC's ROI for the pair 201–202.
3. Stereo DIC 201_1 -> 202_1 (feature-seeded: the views differ by a large angle), temporal DIC
   201_1 -> 201_k and 202_1 -> 202_k (k = 2, 3) from the stereo-matched points.
4. Undistort, triangulate (linear DLT), fit a cylinder to the reference cloud.
5. Lattice triangles (reference connectivity for every state), triangle strain (constant-strain
   triangles) and smoothed strain (gauge length), configurations 2 and 3 against 1.

Prints the fitted radius, the rigid motion and E1, E2, trace, E_cc, E_aa mean ± SD
(goal: SD <= 0.001;
DuoDIC reports (3.4 ± 2.3)·10⁻⁴ on its own rigid test). Run:

    .venv/bin/python benchmarks/multidic_null_strain.py [--step 10] [--subset 31] [--gauge 5]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import cv2
import numpy as np
import scipy.io

from panodic.calib.multidic import calibrate_multidic
from panodic.camera.dlt import triangulate_dlt
from panodic.dic.api import correlate
from panodic.dic.grid import grid_axes
from panodic.dic.settings import DICSettings
from panodic.dic.status import Status
from panodic.io.results import Provenance, SurfaceResults, save_results, state_from_strain
from panodic.io.vtk import write_time_series
from panodic.optics.views import CentralView
from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder
from panodic.recon.triangulate import triangulate_views
from panodic.surface.mesh import lattice_triangles, remove_slivers
from panodic.surface.rigid import kabsch
from panodic.surface.strain import nodal_average, smoothed_strain, triangle_strain
from panodic.surface.uncertainty import triangle_strain_sigma, triangulation_position_sd

DATA = pathlib.Path(__file__).resolve().parents[1].parent / "shared" / "data" / "multidic"


def _grey(path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        sys.exit(f"cannot read {path}")
    return image


def _lattice(shape, mask, settings):
    """Full (rows x cols) lattice over the ROI's bounding box, row-major, and its shape."""
    xs, ys = grid_axes(shape, settings.subset_size_px, settings.step_px)
    r, c = np.nonzero(mask)
    h = settings.subset_size_px // 2
    xs = xs[(xs >= c.min() - h) & (xs <= c.max() + h)]
    ys = ys[(ys >= r.min() - h) & (ys <= r.max() + h)]
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()]), (len(ys), len(xs))


def _lattice_noise(resid, shape, valid) -> float:
    """SD of white noise in a (rows x cols) lattice field from its discrete Laplacian.

    For independent noise of SD σ, ``r_ij − mean of its 4 neighbours`` has SD σ·√(1 + 1/4); a
    smooth (systematic) field contributes almost nothing, so this isolates the random part.
    """
    r = np.where(valid[:, None], resid, np.nan).reshape(shape + (3,))
    lap = r[1:-1, 1:-1] - 0.25 * (r[:-2, 1:-1] + r[2:, 1:-1] + r[1:-1, :-2] + r[1:-1, 2:])
    lap = lap[np.all(np.isfinite(lap), axis=2)]
    return float(np.sqrt(np.mean(lap**2)) / np.sqrt(1.25))


def _json(obj):
    return obj.tolist() if hasattr(obj, "tolist") else str(obj)


def _stats(name, values):
    v = values[np.isfinite(values)]
    return f"{name} {v.mean():+.5f} ± {v.std(ddof=1):.5f}"


def run(argv=None) -> dict:
    """Run the benchmark (arguments as on the command line), print it, return the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DATA))
    ap.add_argument("--step", type=int, default=10, help="DIC grid step, px")
    ap.add_argument("--subset", type=int, default=31, help="DIC subset size, px")
    ap.add_argument(
        "--gauge",
        type=float,
        default=None,
        help="smoothed-strain gauge length, mm (default: 5 grid steps)",
    )
    ap.add_argument("--checkerboard-step", type=int, default=1)
    ap.add_argument("--zncc-min", type=float, default=0.9)
    ap.add_argument("--out", default=None, help="write results.h5 and a VTK series (.pvd) here")
    ap.add_argument("--left-margin", type=int, default=450, help="crop margin left of the ROI, px")
    args = ap.parse_args(argv)
    data = pathlib.Path(args.data)
    if not data.exists():
        raise SystemExit(f"MultiDIC data not found at {data}; see ../shared/data/MANIFEST.md")
    t0 = time.perf_counter()
    cal = calibrate_multidic(data, checkerboard_step=args.checkerboard_step)
    cams = cal.cameras
    print(
        f"calibration: DLT rms {cal.dlt_rms_px['201']:.3f} / {cal.dlt_rms_px['202']:.3f} px, "
        f"shared-dot 3-D rms {cal.rms_3d_mm:.4f} mm (MultiDIC 0.060 mm)  "
        f"[{time.perf_counter() - t0:.0f} s]"
    )

    speck = data / "speckledObjectImages"
    img = {
        (cam, k): _grey(speck / cam / f"{cam}_{k}.jpg") for cam in ("201", "202") for k in (1, 2, 3)
    }
    mask = scipy.io.loadmat(speck / "ROIMask_C_201_C_202.mat")["ROImask"] != 0
    # one crop window for all six images (ROI box + margins; 202 sees the ROI ~300 px further
    # left): B-spline prefiltering and seeding of the full 8 Mpx frames cost ~15x more
    rows, cols = np.nonzero(mask)
    y0, y1 = max(rows.min() - 60, 0), rows.max() + 60
    x0, x1 = max(cols.min() - args.left_margin, 0), cols.max() + 60
    img = {key: im[y0:y1, x0:x1] for key, im in img.items()}
    mask = mask[y0:y1, x0:x1]
    offset = np.array([x0, y0], float)
    settings = DICSettings(subset_size_px=args.subset, step_px=args.step, zncc_min=args.zncc_min)
    xy, shape = _lattice(img["201", 1].shape, mask, settings)

    t1 = time.perf_counter()
    stereo = correlate(img["201", 1], img["202", 1], xy, settings=settings, roi=mask)
    valid = stereo.valid.copy()
    xy202 = stereo.displaced_xy
    tracks = {("201", 1): xy, ("202", 1): xy202}
    for k in (2, 3):
        t201 = correlate(img["201", 1], img["201", k], xy, settings=settings, roi=mask)
        # only the stereo-matched points (correlate's neighbour graph needs finite points)
        idx = np.flatnonzero(valid)
        t202 = correlate(img["202", 1], img["202", k], xy202[idx], settings=settings)
        ok202 = np.zeros(len(xy), bool)
        ok202[idx] = t202.valid
        xy202_k = np.full_like(xy, np.nan)
        xy202_k[idx] = t202.displaced_xy
        valid &= t201.valid & ok202
        tracks["201", k], tracks["202", k] = t201.displaced_xy, xy202_k
    print(
        f"DIC: {valid.sum()} of {np.count_nonzero(stereo.status != Status.OUTSIDE_ROI)} ROI points "
        "tracked in all "
        f"images (stereo {stereo.valid.sum()})  [{time.perf_counter() - t1:.0f} s]"
    )

    X, und_ref = {}, None
    for k in (1, 2, 3):
        und = [
            cal.undistort(c, np.where(valid[:, None], tracks[c, k] + offset, np.nan))
            for c in ("201", "202")
        ]
        X[k] = triangulate_dlt([cams["201"], cams["202"]], und)
        und_ref = und if k == 1 else und_ref
    valid &= np.all(np.isfinite(X[1]) & np.isfinite(X[2]) & np.isfinite(X[3]), axis=1)
    fit = fit_cylinder(X[1][valid])
    print(
        f"reference cloud: {valid.sum()} points, fitted radius {fit.radius:.3f} mm, "
        f"radial residual {fit.mean:+.4f} ± {fit.sd:.4f} mm"
    )
    # the position SD panodic run reports (triangulation residuals, no truth) against the radial
    # scatter about the fitted cylinder (the real tube's form error and the noise together)
    views = [CentralView(cams[c]) for c in ("201", "202")]
    rays = triangulate_views(views, und_ref, [valid, valid])
    pos_sd, lat = triangulation_position_sd(
        rays.max_ray_distance_mm, rays.n_rays, rays.conditioning, valid & rays.valid
    )
    radial = cylindrical_coordinates(X[1][valid], fit.point, fit.axis)[0] - fit.radius
    print(
        f"position SD from the triangulation residuals: lateral ray SD {lat:.4f} mm, point SD "
        f"median {np.nanmedian(pos_sd[valid]):.4f} mm (worst direction); radial scatter "
        f"{np.std(radial):.4f} mm; true 3-D error of the calibration dots {cal.rms_3d_mm:.4f} mm"
    )

    tri = lattice_triangles(shape, valid)
    tri, _ = remove_slivers(X[1], tri, max_edge_factor=3.0, min_angle_deg=20.0)
    step_mm = np.median(np.linalg.norm(X[1][tri[:, 1]] - X[1][tri[:, 0]], axis=1))
    gauge = args.gauge if args.gauge is not None else 5.0 * step_mm
    print(f"mesh: {len(tri)} lattice triangles, median edge {step_mm:.3f} mm")
    summary = {
        "radius_mm": fit.radius,
        "radial_sd_mm": fit.sd,
        "n_points": int(valid.sum()),
        "edge_mm": float(step_mm),
        "calibration_rms_3d_mm": cal.rms_3d_mm,
        "position_sd_median_mm": float(np.nanmedian(pos_sd[valid])),
        "ray_lateral_sd_mm": lat,
    }
    states = [state_from_strain("config_1", X[1], valid=valid)]
    for k in (2, 3):
        motion = kabsch(X[1], X[k], valid=valid)
        disp = np.linalg.norm(X[k] - X[1], axis=1)[valid]
        s = triangle_strain(X[1], X[k], tri, axis=fit)
        sm = smoothed_strain(X[1], X[k], gauge, axis=fit, valid=valid)
        angle = np.rad2deg(np.arccos(np.clip((np.trace(motion.R) - 1) / 2, -1, 1)))
        print(
            f"config {k} vs 1: |u| {disp.mean():.3f} ± {disp.std():.3f} mm, "
            f"rigid rotation {angle:.3f} deg, "
            f"rigid-fit residual rms {motion.rms_mm * 1000:.1f} um"
        )
        print(
            "  triangles: "
            + ", ".join(_stats(n, getattr(s, n)) for n in ("E1", "E2", "trace", "E_cc", "E_aa"))
        )
        nod = nodal_average(s.E1, tri, s.area, len(X[1]))
        print("  nodal E1 (area-weighted): " + _stats("E1", nod[valid]))
        print(
            f"  smoothed (gauge {gauge:.2f} mm): "
            + ", ".join(
                _stats(n, getattr(sm, n)[sm.valid]) for n in ("E1", "E2", "trace", "E_cc", "E_aa")
            )
        )
        # point noise from the roughness of the residual displacement (rigid part removed): the
        # difference of each point from the mean of its 4 lattice neighbours, per component
        resid = motion.inverse_apply(X[k]) - X[1]
        sigma = _lattice_noise(resid, shape, valid)
        pred = triangle_strain_sigma(X[1], tri, sigma / np.sqrt(2.0)).sigma_E
        print(
            f"  point noise from the residual displacement {sigma * 1000:.2f} um per component "
            f"-> predicted triangle strain SD {np.nanmedian(pred):.5f}"
        )
        summary[k] = {
            n: (float(np.nanmean(getattr(s, n))), float(np.nanstd(getattr(s, n), ddof=1)))
            for n in ("E1", "E2", "trace", "E_cc", "E_aa")
        }
        summary[k]["smoothed_E1"] = (
            float(np.mean(sm.E1[sm.valid])),
            float(np.std(sm.E1[sm.valid], ddof=1)),
        )
        summary[k]["displacement_mm"] = (float(disp.mean()), float(disp.std()))
        states.append(
            state_from_strain(f"config_{k}", X[k], s, sm, reference_points=X[1], valid=valid)
        )
    # the offset of the mean trace is common to configs 2 and 3: compare them with each other
    s32 = triangle_strain(X[2], X[3], tri, axis=fit)
    print(
        "config 3 vs 2 (reference 2): "
        + ", ".join(_stats(n, getattr(s32, n)) for n in ("E1", "E2", "trace", "E_cc", "E_aa"))
    )
    summary["3v2"] = {
        n: (float(np.nanmean(getattr(s32, n))), float(np.nanstd(getattr(s32, n), ddof=1)))
        for n in ("E1", "E2", "trace", "E_cc", "E_aa")
    }
    if args.out:
        out = pathlib.Path(args.out)
        calibration = {name: cam.to_dict() for name, cam in cams.items()}
        calibration["intrinsics"] = {name: c.to_dict() for name, c in cal.intrinsics.items()}
        res = SurfaceResults(
            triangles=tri,
            states=tuple(states),
            provenance=Provenance(
                config_text=" ".join(sys.argv) + "\n" + json.dumps(vars(args)),
                calibration_json=json.dumps(calibration, default=_json),
            ),
            metadata={
                "axis_point": fit.point,
                "axis": fit.axis,
                "radius_mm": fit.radius,
                "dic": vars(args),
            },
        )
        save_results(out / "results.h5", res)
        print(f"wrote {out / 'results.h5'} and {write_time_series(out / 'vtk', res)}")
    print(f"total {time.perf_counter() - t0:.0f} s")
    return summary


def main(argv=None) -> int:
    run(argv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
