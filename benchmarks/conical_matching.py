"""Which matching works on airbrushed speckle in the cone mirror? The strategies side by side.

    .venv/bin/python benchmarks/conical_matching.py DATA [--states ref translate]
        [--strategies annulus-mim chart-mim chart-guided chart-point]

``DATA``: a conical data set (``panodic synth conical --out DATA --scale 0.3 --states ref
translate``: isotropic speckle, cone-dot calibration). Every strategy matches the reference
camera's reference image into the four cameras of each state, the points are triangulated
(joint least squares of all matched rays, ``recon.triangulate_rays``, no further checks) with
the DLT calibration of the data set's cone-dot images, and scored against the twin's truth:
fraction of the grid triangulated, radial shape error RMS / max, displacement error RMS (the
states after the first), seconds of matching per state.

Strategies:

* ``annulus-mim``: MIM in the image annulus (``morph.mim.match_image``, stiff field in polar
  coordinates about the annulus centre), square subsets of ``31 x scale`` px on a 6 x scale px
  grid: the conical pipeline before the chart;
* ``chart-mim``: MIM on the surface chart (``morph.panorama``), field periodic around the turn;
* ``chart-guided``: field-guided subset DIC on the chart (``morph.guided``): the pipeline's;
* ``chart-point``: as ``chart-guided`` but the chart point-sampled (one sample per chart pixel,
  no box filter over the ~10-30 image pixels a chart pixel spans around the circumference).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from panodic.calib.cone import project_ring, ring_band_mask
from panodic.dic import DICSettings, grid_points
from panodic.io.images import read_image
from panodic.morph.guided import match_guided
from panodic.morph.handedness import flip_points_x, normalize_handedness
from panodic.morph.mim import MorphSettings, match_image, reference_features
from panodic.morph.panorama import unwrap
from panodic.pipelines.conical import ConicalSettings, reference_grid
from panodic.pipelines.conical_chart import _periodic, chart_settings
from panodic.pipelines.conical_io import calibrate_cameras
from panodic.recon.triangulate import triangulate_rays
from panodic.synth.dataset import load_description
from panodic.synth.render import Scene, trace
from panodic.synth.scenes import make_sample, make_states
from panodic.twin.conical_eval import _rms, _shape_error

STRATEGIES = ("annulus-mim", "chart-mim", "chart-guided", "chart-point")


def _images(data, state, cals):
    return [normalize_handedness(read_image(f"{data}/images/{state}/cam{k + 1}.tif"),
                                 cals[k].flipped) for k in range(4)]


def annulus_matches(data, states, cals, views, scale, z_range):
    """The image-annulus MIM: grid (N, 2) px of camera 1 and {state: per camera (xy, ok)}."""
    s = 31 * scale
    subset = max(15, int(round(s))) | 1
    step = max(3, int(round(6 * scale)))
    cone = cals[0].cone
    ref = _images(data, states[0], cals)
    inner = project_ring(views[0], cone, z_range[0], 0.5)
    outer = project_ring(views[0], cone, z_range[1], 0.5)
    roi = ring_band_mask(ref[0].shape, inner, outer, margin_px=subset // 2 + 2)
    centre = np.nanmean(np.vstack([inner, outer]), axis=0)
    pts = grid_points(roi.shape, subset, step, roi=roi, roi_fraction=1.0)
    dic = DICSettings(subset_size_px=subset, order=2, reverse_check_px=0.1, zncc_min=0.9,
                      seed="none")
    ms = MorphSettings(dic=dic, control_points=(10, 24), polar_center_px=tuple(centre),
                       max_iterations=6, tolerance_px=0.05, field_change_px=0.02,
                       max_residual_px=max(2.0, subset / 8.0))
    feats = reference_features(ref[0], roi=roi, settings=ms)
    zr = z_range
    grown = (max(zr[0] - 0.15 * (zr[1] - zr[0]), cone.h_range[0] + 0.2),
             min(zr[1] + 0.15 * (zr[1] - zr[0]), cone.h_range[1] - 0.2))
    out, seconds = {}, {}
    for st in states:
        t0 = time.perf_counter()
        imgs = ref if st == states[0] else _images(data, st, cals)
        per = []
        for k in range(4):
            if st == states[0] and k == 0:
                per.append((pts, np.ones(len(pts), bool)))
                continue
            roi_t = ring_band_mask(ref[0].shape, project_ring(views[k], cone, grown[0], 0.75),
                                   project_ring(views[k], cone, grown[1], 0.75))
            try:
                c = match_image(ref[0], imgs[k], pts, roi=roi, roi_target=roi_t, settings=ms,
                                reference_features=feats)
                per.append((c.xy_target, c.valid))
            except Exception as exc:  # a failed match is a result here: nothing matched
                print(f"    annulus-mim {st} cam{k + 1}: {exc}")
                per.append((np.full((len(pts), 2), np.nan), np.zeros(len(pts), bool)))
        out[st] = per
        seconds[st] = time.perf_counter() - t0
    return pts, out, seconds


def chart_matches(data, states, cals, views, settings, how):
    """Chart strategies: grid (N, 2) px of camera 1 and {state: per camera (xy, ok)}."""
    ref = _images(data, states[0], cals)
    grid = reference_grid(ref[0], views, cals[0].cone, settings)
    counts = list(grid.counts)
    if how == "chart-point":  # one sample per chart pixel
        counts = [(np.ones_like(n_c), 1) for n_c, _ in counts]
        reference = unwrap(ref[0], grid.maps[0], counts=counts[0])
        grid = replace(grid, reference=reference.values,
                       features=reference_features(reference.values, roi=grid.roi,
                                                   settings=_periodic(chart_settings(settings),
                                                                      grid.chart)))
    morph = _periodic(chart_settings(settings), grid.chart)
    if how == "chart-mim":
        morph = replace(morph, max_iterations=6, tolerance_px=0.05, field_change_px=0.02)
    out, seconds = {}, {}
    n = len(grid.cr)
    for st in states:
        t0 = time.perf_counter()
        imgs = ref if st == states[0] else _images(data, st, cals)
        per = []
        for k in range(4):
            if st == states[0] and k == 0:
                per.append((grid.xy, np.ones(n, bool)))
                continue
            ch = unwrap(imgs[k], grid.maps[k], counts=counts[k])
            if how == "chart-mim":
                c = match_image(grid.reference, ch.values, grid.cr, roi=grid.roi,
                                roi_target=ch.valid, settings=morph,
                                reference_features=grid.features)
            else:
                c = match_guided(grid.reference, ch.values, grid.cr, roi=grid.roi,
                                 roi_target=ch.valid, settings=morph,
                                 reference_features=grid.features, rounds=3)
            xy, seen = grid.maps[k](grid.chart.wrap_cols(c.xy_target[:, 0]), c.xy_target[:, 1])
            per.append((xy, c.valid & seen))
        out[st] = per
        seconds[st] = time.perf_counter() - t0
    return grid.xy, out, seconds


def score(data, rig, grid_xy, matches, seconds, views, states):
    sample = make_sample(rig, "artery")
    truth = {s.name: s for s in make_states(sample, states)}
    raw = flip_points_x(grid_xy, rig.lens.image_size[0]) if rig.reflections[0] % 2 else grid_xy
    _, _, material, obj, _, _, _ = trace(rig.views()[0], Scene((sample,)), raw)
    on = obj == 0
    rows, ref_pts, ref_true = [], None, None
    for st in states:
        bundles = []
        for view, (xy, ok) in zip(views, matches[st], strict=True):
            ok = ok & np.all(np.isfinite(xy), axis=1)
            b = view.rays(np.where(ok[:, None], xy, 0.0))
            bundles.append(b.with_valid(b.valid & ok))
        tri = triangulate_rays(bundles)
        pts = np.where(tri.valid[:, None], tri.points, np.nan)
        true = np.full((len(pts), 3), np.nan)
        true[on] = truth[st].obj.point_at(material[on])
        good = tri.valid & on
        e = _shape_error(np.where(good[:, None], pts, np.nan), truth[st].obj)
        row = {"state": st, "points": int(on.sum()), "valid": float(tri.valid[on].mean()),
               "shape_rms_um": 1e3 * _rms(e[good]),
               "shape_max_um": 1e3 * float(np.nanmax(e[good])) if good.any() else math.nan,
               "seconds": seconds[st]}
        if ref_pts is None:
            ref_pts, ref_true = pts, true
        else:
            du = (pts - ref_pts) - (true - ref_true)
            row["displacement_rms_um"] = 1e3 * _rms(np.linalg.norm(du, axis=1))
        rows.append(row)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--states", nargs="+", default=["ref", "translate"])
    ap.add_argument("--strategies", nargs="+", default=list(STRATEGIES), choices=STRATEGIES)
    ap.add_argument("--z-range", nargs=2, type=float, default=(3.4, 10.6),
                    help="sample extent along the axis, mm (the data set's panodic.toml)")
    args = ap.parse_args()
    desc = load_description(args.data)
    rig = desc["rig_object"]
    scale = rig.lens.image_size[0] / 3264.0
    cals = calibrate_cameras([f"{args.data}/calibration/cone_dots_water/cam{k}.tif"
                              for k in range(1, 5)], rig)
    views = [c.view("dlt") for c in cals]
    settings = ConicalSettings.for_scale(scale, sample_z_range_mm=tuple(args.z_range))
    print(f"data set {args.data}: {rig.lens.image_size[0]} x {rig.lens.image_size[1]} px, "
          f"texture {desc['sample'].get('texture', 'isotropic')}, states {args.states}")
    for how in args.strategies:
        if how == "annulus-mim":
            grid, m, sec = annulus_matches(args.data, args.states, cals, views, scale,
                                           args.z_range)
        else:
            grid, m, sec = chart_matches(args.data, args.states, cals, views, settings, how)
        for r in score(args.data, rig, grid, m, sec, views, args.states):
            d = r.get("displacement_rms_um")
            print(f"  {how:>13} {r['state']:>10}: {r['points']:6d} points, valid "
                  f"{100 * r['valid']:6.2f} %, shape RMS {r['shape_rms_um']:6.2f} um, max "
                  f"{r['shape_max_um']:7.1f} um" + (f", displacement RMS {d:5.2f} um"
                                                      if d is not None else "")
                  + f", matching {r['seconds']:5.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
