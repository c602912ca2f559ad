"""Ground-truth scoring of pDIC runs on the digital twin, and the ``panodic demo conical`` run.

``panodic demo conical`` (:func:`run_conical_demo`) = ``panodic synth conical`` data set
(``synth.dataset.write_dataset`` + its ``panodic.toml``) -> ``panodic run``
(:func:`panodic.pipelines.run.run_config`) -> accuracy of the run's SurfaceResults against the data
set's ``ground_truth.h5`` (:func:`evaluate_run`). :func:`evaluate` scores an in-memory
:class:`~panodic.pipelines.conical.ConicalResult` of the twin of ``conical_twin`` (benchmarks).

Truth per grid point: the ray of camera 1's exact (true) optics through the grid pixel is traced to
the reference sample, giving its material coordinates; every state's true position is the analytic
surface point of those material coordinates, and the true strain is the analytic Green–Lagrange
surface strain there (``synth.deform``).

Shape error = distance of a reconstructed point from the true surface of its state, measured
radially from the sample's centre line (the surface point at the point's own azimuth and axial
material coordinate; an upper bound of the normal distance, equal to it on a cylinder).
"""

from __future__ import annotations

import json as _json
import os
import pathlib
import time

import numpy as np

from panodic.morph.handedness import flip_points_x
from panodic.pipelines.conical import (
    ConicalSettings,
    calibrate_cameras,
    reconstruct,
    run_conical,
    write_vtk,
)
from panodic.pipelines.conical_twin import make_twin, render_twin
from panodic.synth.render import Scene, trace

__all__ = ["grid_truth", "evaluate", "format_summary", "twin_dataset", "evaluate_run",
           "format_run_summary", "run_conical_demo", "legacy_conical_demo"]


def _rms(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def grid_truth(result, twin, calibrations):
    """Material coordinates (N, 2) of the grid points (NaN where camera 1's ray misses)."""
    rig = twin.rig
    xy = result.grid_xy
    raw = flip_points_x(xy, rig.lens.image_size[0]) if calibrations[0].flipped else xy
    views = rig.views()[0]
    ref = twin.reference
    _, points, material, obj_id, _, _, _ = trace(views, Scene((ref,)), raw)
    material[obj_id != 0] = np.nan
    return material


def _shape_error(points, obj):
    """Radial distance (N,) of points from ``obj``'s surface (NaN for NaN points)."""
    out = np.full(len(points), np.nan)
    ok = np.all(np.isfinite(points), axis=1)
    if ok.any():
        q = obj.point_at(obj.material_at(points[ok]))
        out[ok] = np.linalg.norm(points[ok] - q, axis=1)
    return out


def evaluate(result, twin, calibrations, *, azimuth_bins: int = 12) -> dict:
    """Compare a run with the twin's truth: shape, point and strain errors per state."""
    material = grid_truth(result, twin, calibrations)
    has_truth = np.all(np.isfinite(material), axis=1)
    out = {"states": {}}
    axis = result.axis
    for name, cloud in result.states.items():
        d = twin.states[name]
        obj = d.current
        ok = cloud.valid & has_truth
        shape = _shape_error(np.where(ok[:, None], cloud.points, np.nan), obj)
        pair = _shape_error(np.where(ok[:, None], cloud.pair_points, np.nan), obj)
        true_pts = np.full((len(material), 3), np.nan)
        true_pts[has_truth] = obj.point_at(material[has_truth])
        point_err = np.linalg.norm(cloud.points - true_pts, axis=1)
        st = {"valid_points": int(cloud.n_valid), "shape_rms_mm": _rms(shape[ok]),
              "shape_max_mm": float(np.nanmax(shape[ok])) if ok.any() else float("nan"),
              "pairwise_shape_rms_mm": _rms(pair[ok]),
              "point_rms_mm": _rms(point_err[ok]),
              "ray_gap_rms_mm": _rms(cloud.ray_gap_mm[ok])}
        # error map along the circumference: the pairwise cloud degrades on its stereo line
        psi = cloud.angle if cloud.angle is not None else np.zeros(len(ok))
        edges = np.linspace(-np.pi, np.pi, azimuth_bins + 1)
        b = np.clip(np.digitize(psi, edges) - 1, 0, azimuth_bins - 1)
        st["azimuth_deg"] = [round(float(np.degrees(0.5 * (edges[i] + edges[i + 1]))), 1)
                             for i in range(azimuth_bins)]
        st["shape_rms_by_azimuth_mm"] = [_rms(shape[ok & (b == i)]) for i in range(azimuth_bins)]
        st["pairwise_rms_by_azimuth_mm"] = [_rms(pair[ok & (b == i)])
                                            for i in range(azimuth_bins)]
        for j, (p, q) in enumerate(((1, 3), (2, 4))):
            st[f"pair_{p}{q}_fraction"] = float(np.mean(cloud.pair_used[ok] == j)) if ok.any() \
                else 0.0
            if cloud.pair_each_points is not None:
                e = _shape_error(np.where(ok[:, None], cloud.pair_each_points[j], np.nan), obj)
                st[f"pair_{p}{q}_shape_rms_mm"] = _rms(e[ok])
                st[f"pair_{p}{q}_rms_by_azimuth_mm"] = [_rms(e[ok & (b == i)])
                                                       for i in range(azimuth_bins)]
        if cloud.strain is not None and name != next(iter(result.states)):
            sm = cloud.strain
            good = sm.valid & has_truth
            truth = d.strain(material[good])
            st["strain_E1_rms"] = _rms(sm.E1[good] - truth.E1)
            st["strain_E2_rms"] = _rms(sm.E2[good] - truth.E2)
            st["strain_Ecc_rms"] = _rms(sm.E_cc[good] - truth.E[:, 0, 0])
            st["strain_Eaa_rms"] = _rms(sm.E_aa[good] - truth.E[:, 1, 1])
            st["strain_E1_mean"] = float(np.mean(sm.E1[good]))
            st["strain_E1_true_mean"] = float(np.mean(truth.E1))
            st["strain_E2_mean"] = float(np.mean(sm.E2[good]))
            st["strain_E2_true_mean"] = float(np.mean(truth.E2))
            st["strain_Ecc_mean"] = float(np.mean(sm.E_cc[good]))
            st["strain_Eaa_mean"] = float(np.mean(sm.E_aa[good]))
            st["strain_nodes"] = int(good.sum())
            ts = cloud.triangle_strain
            if ts is not None and len(result.triangles):
                cen = np.nanmean(material[result.triangles], axis=1)
                tg = ts.valid & np.all(np.isfinite(cen), axis=1)
                tt = d.strain(cen[tg])
                st["triangle_E1_rms"] = _rms(ts.E1[tg] - tt.E1)
                st["triangle_E2_rms"] = _rms(ts.E2[tg] - tt.E2)
        out["states"][name] = st
    out["axis_point_mm"] = [float(v) for v in axis.point]
    out["axis_dir"] = [float(v) for v in axis.axis]
    return out


def _summary(result, ev, ev_exact, calibrations, twin, seconds) -> dict:
    states = ev["states"]
    deformed = [n for n in states if "strain_E1_rms" in states[n]]
    summary = {
        "scale": twin.scale,
        "image_size_px": list(twin.rig.lens.image_size),
        "grid_points": result.n_points,
        "valid_points": {n: s["valid_points"] for n, s in states.items()},
        "rejected_fraction": result.rejected["fraction"],
        "rejected_reasons": result.rejected["reasons"],
        "shape_rms_mm": {n: s["shape_rms_mm"] for n, s in states.items()},
        "pairwise_shape_rms_mm": {n: s["pairwise_shape_rms_mm"] for n, s in states.items()},
        "point_rms_mm": {n: s["point_rms_mm"] for n, s in states.items()},
        "pair_13_shape_rms_mm": {n: s.get("pair_13_shape_rms_mm") for n, s in states.items()},
        "pair_24_shape_rms_mm": {n: s.get("pair_24_shape_rms_mm") for n, s in states.items()},
        "strain_E1_rms": max((states[n]["strain_E1_rms"] for n in deformed), default=None),
        "strain_E2_rms": max((states[n]["strain_E2_rms"] for n in deformed), default=None),
        "strain_Ecc_rms": max((states[n]["strain_Ecc_rms"] for n in deformed), default=None),
        "strain_Eaa_rms": max((states[n]["strain_Eaa_rms"] for n in deformed), default=None),
        "seconds_per_state": result.timings["seconds_per_state"],
        "timings_s": result.timings,
        "calibration_rms_px": [c.rms_px for c in calibrations],
        "model": result.settings.model,
        "gauge_length_mm": result.settings.gauge_length_mm,
        "states": states,
        "seconds_total": seconds,
    }
    if ev_exact is not None:
        summary["shape_rms_mm_exact"] = {n: s["shape_rms_mm"]
                                         for n, s in ev_exact["states"].items()}
        summary["pairwise_shape_rms_mm_exact"] = {n: s["pairwise_shape_rms_mm"]
                                                  for n, s in ev_exact["states"].items()}
        summary["strain_E1_rms_exact"] = max((ev_exact["states"][n]["strain_E1_rms"]
                                              for n in deformed), default=None)
        summary["strain_E2_rms_exact"] = max((ev_exact["states"][n]["strain_E2_rms"]
                                              for n in deformed), default=None)
    return summary


def format_summary(s: dict) -> str:
    """The human-readable comparison with ground truth."""
    lines = [f"pDIC digital twin, {s['image_size_px'][0]} x {s['image_size_px'][1]} px "
             f"(scale {s['scale']}), model {s['model']}: {s['grid_points']} grid points",
             f"rejected {100 * s['rejected_fraction']:.2f} %: {s['rejected_reasons']}"]
    for n, st in s["states"].items():
        line = (f"  {n:>9}: {st['valid_points']} valid, shape RMS {1e3 * st['shape_rms_mm']:.2f}"
                f" um (pairwise {1e3 * st['pairwise_shape_rms_mm']:.2f} um")
        if "shape_rms_mm_exact" in s:
            line += f", exact model {1e3 * s['shape_rms_mm_exact'][n]:.2f} um"
        lines.append(line + ")")
        if "strain_E1_rms" in st:
            lines.append(f"             strain RMS error E1 {st['strain_E1_rms']:.4f}  E2 "
                         f"{st['strain_E2_rms']:.4f}  Ecc {st['strain_Ecc_rms']:.4f}  Eaa "
                         f"{st['strain_Eaa_rms']:.4f} (mean E1 {st['strain_E1_mean']:.4f} vs "
                         f"{st['strain_E1_true_mean']:.4f}, E2 {st['strain_E2_mean']:.4f} vs "
                         f"{st['strain_E2_true_mean']:.4f})")
        az = " ".join(f"{a:>6.0f}" for a in st["azimuth_deg"])
        m = " ".join(f"{1e3 * v:6.2f}" for v in st["shape_rms_by_azimuth_mm"])
        p = " ".join(f"{1e3 * v:6.2f}" for v in st["pairwise_rms_by_azimuth_mm"])
        lines += [f"             azimuth deg  {az}", f"             4-camera um  {m}",
                  f"         better pair  um  {p}"]
        for pq in ("13", "24"):
            if f"pair_{pq}_rms_by_azimuth_mm" in st:
                v = " ".join(f"{1e3 * x:6.2f}" for x in st[f"pair_{pq}_rms_by_azimuth_mm"])
                lines.append(f"          pair {pq[0]}-{pq[1]} only um  {v}")
    t = s["timings_s"]
    lines.append(f"time per state {s['seconds_per_state']:.1f} s (setup {t['setup_s']:.1f}, MIM "
                 f"{t['mim_s']:.1f}, triangulation {t['triangulation_s']:.1f}, strain "
                 f"{t['strain_s']:.1f} s in all)")
    return "\n".join(lines)


def legacy_conical_demo(out_dir, scale: float = 0.25, json: bool = False, *, exact: bool = True,
                        progress=None, settings: ConicalSettings | None = None) -> dict:
    """Render the twin, run the whole pipeline from its images and compare with ground truth.

    Writes ``conical_summary.json`` and ``conical_summary.txt`` into ``out_dir``. Returns the
    summary dict (keys of issue #7: valid_points, rejected_fraction, shape_rms_mm (per state),
    strain_E1_rms, strain_E2_rms, pairwise_shape_rms_mm, seconds_per_state, ...) plus ``table``
    (the printed text) and ``files``. ``json`` only selects what the CLI prints.
    """
    t0 = time.perf_counter()
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    twin = make_twin(scale)
    images = render_twin(twin, progress=progress)
    t_render = time.perf_counter() - t0
    cals = calibrate_cameras(images.calibration, twin.rig, exact=exact)
    s = settings or ConicalSettings.for_scale(scale, sample_z_range_mm=twin.sample_z_range_mm,
                                              sample_radius_mm=twin.sample_radius_mm)
    result = run_conical(images.states, cals, settings=s, progress=progress)
    ev = evaluate(result, twin, cals)
    ev_exact = None
    if exact:
        ev_exact = evaluate(reconstruct(result, cals, model="exact"), twin, cals)
    summary = _summary(result, ev, ev_exact, cals, twin, time.perf_counter() - t0)
    summary["render_s"] = t_render
    table = format_summary(summary)
    files = {"json": out / "conical_summary.json", "table": out / "conical_summary.txt"}
    files["json"].write_text(_json.dumps(summary, indent=1, default=float) + "\n")
    files["table"].write_text(table + "\n")
    for path in write_vtk(result, out):
        files[path.stem if path.suffix == ".vtu" else "pvd"] = path
    summary["table"] = table
    summary["files"] = {k: str(v) for k, v in files.items()}
    summary["printed"] = _json.dumps({k: v for k, v in summary.items() if k != "table"},
                                     default=float) if json else table
    return summary


# ------------------------------------------------------------------------- `panodic demo conical`
def twin_dataset(out_dir, scale: float = 0.25, states=("ref", "inflate"), *, supersample: int = 2,
                 progress=None, **config_keys):
    """Write a conical digital-twin data set and its run configuration; returns the config path.

    The data set is what ``panodic synth conical --scale SCALE --states ...`` writes (the artery
    sample, cone-dot calibration images; no checkerboards: the conical rig is calibrated on the
    cone dots). ``config_keys`` override configuration values (see
    :func:`panodic.pipelines.run_conical.write_conical_config`).
    """
    from panodic.pipelines.run_conical import write_conical_config
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.synth.scenes import make_sample

    rig = ConicalRig().scaled(scale) if scale != 1.0 else ConicalRig()
    write_dataset(rig, out_dir, states=tuple(states), supersample=supersample, n_board_poses=0,
                  progress=progress)
    pts = make_sample(rig).bounding_points()
    radius = float(np.median(np.hypot(pts[:, 0], pts[:, 1])))
    z0, z1 = float(pts[:, 2].min()), float(pts[:, 2].max())
    trim = 0.05 * (z1 - z0)  # stay off the open ends (the ligatures of a real sample)
    return write_conical_config(rig, out_dir, list(states), (radius, z0 + trim, z1 - trim),
                                **config_keys)


def _truth_objects(data_dir):
    from panodic.synth.dataset import load_description
    from panodic.synth.scenes import make_sample, make_states

    desc = load_description(data_dir)
    rig = desc["rig_object"]
    smp = desc["sample"]
    ref = make_sample(rig, smp["name"], speckle_px=smp["speckle_px"], seed=smp["seed"])
    return rig, {st.name: st for st in make_states(ref, desc["states"])}


def evaluate_run(data_dir, run_dir, results=None) -> dict:
    """Accuracy of a ``panodic run`` of a twin data set against its ``ground_truth.h5``.

    Truth per grid point: the material coordinates of camera 1's reference pixel (ground_truth.h5,
    sensor handedness), mapped through the analytic sample states. Per state: shape RMS (radial
    distance from the true surface, mm), point RMS (distance from the true material point, mm),
    and for deformed states the RMS error of the smoothed (gauge) E1, E_cc, E_aa at the points
    and of the triangle E1 at the triangle centroids, with the mean measured and true E1; for the
    smoothed strains also the 95th percentile of the absolute error (``*_p95``: the RMS is
    dominated by a few points on the sample's ends, where the gauge window is one-sided).
    """
    import h5py

    from panodic.io.results import load_results
    from panodic.pipelines.sequence import load_state

    data_dir, run_dir = pathlib.Path(data_dir), pathlib.Path(run_dir)
    rig, states = _truth_objects(data_dir)
    res = results if results is not None else load_results(run_dir / "results.h5")
    ref_name = res.states[0].name
    grid = load_state(run_dir, ref_name)["grid_xy"]
    with h5py.File(data_dir / "ground_truth.h5", "r") as h5:
        mat_px = h5[f"states/{ref_name}/cam1/material"][...]
        obj_px = h5[f"states/{ref_name}/cam1/object_id"][...]
    w = mat_px.shape[1]
    raw = flip_points_x(grid, w) if rig.reflections[0] % 2 else np.asarray(grid, float)
    ix, iy = (np.rint(raw[:, 0]).astype(int), np.rint(raw[:, 1]).astype(int))
    material = mat_px[iy, ix].astype(float)
    material[obj_px[iy, ix] != 0] = np.nan
    has = np.all(np.isfinite(material), axis=1)
    tri = np.asarray(res.triangles)
    out = {"grid_points": int(len(grid)), "with_truth": int(has.sum()), "states": {}}
    for st in res.states:
        truth = states[st.name]
        ok = st.valid & has
        shape = _shape_error(np.where(ok[:, None], st.points, np.nan), truth.obj)
        true_pts = np.full((len(material), 3), np.nan)
        true_pts[has] = truth.obj.point_at(material[has])
        e = {"valid_points": int(st.valid.sum()), "shape_rms_mm": _rms(shape[ok]),
             "shape_max_mm": float(np.nanmax(shape[ok])) if ok.any() else float("nan"),
             "point_rms_mm": _rms(np.linalg.norm(st.points - true_pts, axis=1)[ok])}
        if st is not res.states[0]:
            good = ok & np.isfinite(st.point_fields.get("smoothed_E1", np.full(len(ok), np.nan)))
            if good.any():
                ts = truth.deformation.strain(material[good])
                pf = st.point_fields
                for key, err in (("E1", pf["smoothed_E1"][good] - ts.E1),
                                 ("E_cc", pf["smoothed_E_cc"][good] - ts.E[:, 0, 0]),
                                 ("E_aa", pf["smoothed_E_aa"][good] - ts.E[:, 1, 1])):
                    e[f"{key}_rms"] = _rms(err)
                    e[f"{key}_p95"] = float(np.percentile(np.abs(err), 95))
                e["E1_mean"] = float(np.mean(pf["smoothed_E1"][good]))
                e["E1_true_mean"] = float(np.mean(ts.E1))
                e["strain_points"] = int(good.sum())
            if len(tri) and "E1" in st.cell_fields:
                cen = np.nanmean(material[tri], axis=1)
                tg = np.isfinite(st.cell_fields["E1"]) & np.all(np.isfinite(cen), axis=1)
                if tg.any():
                    tt = truth.deformation.strain(cen[tg])
                    e["triangle_E1_rms"] = _rms(st.cell_fields["E1"][tg] - tt.E1)
        out["states"][st.name] = e
    return out


def exact_model_results(cfg_path, run_dir):
    """The run's stored matches triangulated again with the exact model (refraction at the water
    surface + cone reflection; in-air camera pose fitted through the water on the cone dots):
    SurfaceResults on the same correspondences, for the DLT-vs-exact comparison."""
    from dataclasses import replace

    from panodic.io.config import load_config
    from panodic.pipelines.conical import triangulate_multiparallax
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration
    from panodic.pipelines.sequence import load_state

    cfg = load_config(cfg_path)
    names = list(cfg["images"]["cameras"])
    paths = [str(cfg.resolve(cfg["calibration"]["images_pattern"].format(camera=c)))
             for c in names]
    from panodic.pipelines.run import load_rig

    cals = calibrate_cameras(paths, load_rig(cfg), sources=paths, exact=True)
    runner = ConicalRunner(cfg, cone_rig_calibration(cals, names, "exact"))
    runner.settings = replace(runner.settings, model="exact")
    views = [c.view("exact") for c in runner.calibrations]
    measured = {}
    for state in dict.fromkeys([runner.reference, *cfg["images"]["states"]]):
        m = dict(load_state(run_dir, state))
        multi, _, _, _ = triangulate_multiparallax(views, list(m["xy_per_camera"]),
                                                   list(m["matched_per_camera"]))
        m.update(points=np.where(multi.valid[:, None], multi.points, np.nan), valid=multi.valid,
                 ray_gap_mm=multi.max_ray_distance_mm, conditioning=multi.conditioning,
                 n_rays=multi.n_rays)
        measured[state] = m
    return runner.assemble(measured)


def format_run_summary(s: dict) -> str:
    """The accuracy table of the conical demo."""
    lines = [f"pDIC digital twin through `panodic run`: {s['image_size_px'][0]} x "
             f"{s['image_size_px'][1]} px (scale {s['scale']}), {s['grid_points']} grid points "
             f"({s['with_truth']} on the sample)",
             f"{'state':>10} {'valid':>6} {'shape RMS':>10} {'point RMS':>10} {'E1 err':>15} "
             f"{'E_cc err':>15} {'E_aa err':>15} {'tri E1 err':>10} {'E1 mean (true)':>16}",
             f"{'':>10} {'':>6} {'um':>10} {'um':>10} {'RMS / p95':>15} {'RMS / p95':>15} "
             f"{'RMS / p95':>15} {'RMS':>10}"]

    def f(v, k=1.0, fmt="{:.4f}"):
        return "-" if v is None or not np.isfinite(v) else fmt.format(k * v)

    def two(e, key):
        return "-" if f"{key}_rms" not in e else f"{e[key + '_rms']:.4f} / {e[key + '_p95']:.4f}"

    rows = [(n, e) for n, e in s["states"].items()]
    if s.get("exact_model"):
        rows.append(("exact model, same matches", None))
        rows += list(s["exact_model"]["states"].items())
    for n, e in rows:
        if e is None:
            lines.append(f"  {n}:")
            continue
        mean = "-" if "E1_mean" not in e else f"{e['E1_mean']:.4f} ({e['E1_true_mean']:.4f})"
        lines.append(f"{n:>10} {e['valid_points']:>6} {f(e['shape_rms_mm'], 1e3, '{:.2f}'):>10} "
                     f"{f(e['point_rms_mm'], 1e3, '{:.2f}'):>10} {two(e, 'E1'):>15} "
                     f"{two(e, 'E_cc'):>15} {two(e, 'E_aa'):>15} "
                     f"{f(e.get('triangle_E1_rms')):>10} {mean:>16}")
    lines.append(f"model: {s['model']} (the paper's: water absorbed by the DLT); strain smoothed "
                 f"over {s['gauge_length_mm']:g} mm; calibration DLT RMS "
                 + ", ".join(f"{v:.3f}" for v in s["calibration_rms_px"]) + " px")
    lines.append(f"time: data set {s['dataset_s']:.1f} s, run {s['run_s']:.1f} s "
                 f"({s['run_s'] / max(len(s['states']), 1):.1f} s per state)")
    return "\n".join(lines)


def run_conical_demo(out_dir, scale: float = 0.25, json: bool = False, *, progress=None,
                     exact: bool = True) -> dict:
    """``panodic demo conical``: twin data set -> ``panodic run`` -> accuracy vs ground truth.

    Writes ``<out_dir>/data`` (the data set and ``panodic.toml``), ``<out_dir>/run`` (the run's
    files and HTML report), ``conical_summary.json`` and ``conical_summary.txt``. Returns the
    summary (``states`` -> per-state accuracy, see :func:`evaluate_run`) plus ``table``,
    ``files`` (name -> path, with ``report``) and ``printed`` (the JSON text when ``json``, else
    the table: what the CLI prints). ``exact``: also score the exact camera model on the
    run's matches (``exact_model``; re-triangulation only, no new matching).
    """
    import shutil

    from panodic.io.calibration_files import load_rig_calibration
    from panodic.pipelines.run import run_config

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data, run = out / "data", out / "run"
    if (run / "states" / "index.json").is_file():
        shutil.rmtree(run)  # a previous demo run: measure afresh
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    say(f"rendering the conical twin at scale {scale} into {data}")
    cfg = twin_dataset(data, scale, directory='"../run"')
    t1 = time.perf_counter()
    say("running `panodic run` on it")
    summary_run = run_config(cfg, progress=progress is not None)
    t2 = time.perf_counter()
    ev = evaluate_run(data, run)
    cal = load_rig_calibration(summary_run["calibration"])
    from panodic.io.config import load_config

    c = load_config(cfg)
    first = c.image_path("cam1", c["images"]["states"][0])
    import tifffile

    h, w = tifffile.imread(first).shape[:2]
    summary = {
        "scale": scale,
        "image_size_px": [int(w), int(h)],
        **ev,
        "gauge_length_mm": c["strain"]["gauge_length_mm"],
        "calibration_rms_px": [v["rms_px"] for v in cal.report["cameras"].values()],
        "dataset_s": t1 - t0,
        "run_s": t2 - t1,
        "seconds_total": time.perf_counter() - t0,
        "config": str(cfg),
        "run": {k: v for k, v in summary_run.items() if k != "files"},
    }
    summary["model"] = c["calibration"]["method"]
    if exact and c["calibration"]["method"] != "exact":
        summary["exact_model"] = evaluate_run(data, run, exact_model_results(cfg, run))
    shape = {n: e["shape_rms_mm"] for n, e in ev["states"].items()}
    summary["shape_rms_mm"] = shape
    table = format_run_summary(summary)
    run_files = {k: pathlib.Path(os.path.normpath(v)) for k, v in summary_run["files"].items()
                 if not k.startswith("csv:")}
    files = {"json": out / "conical_summary.json", "table": out / "conical_summary.txt",
             "config": cfg, **run_files}
    summary["files"] = {k: str(v) for k, v in files.items()}
    files["json"].write_text(_json.dumps(summary, indent=1, default=float) + "\n")
    files["table"].write_text(table + "\n")
    summary["table"] = table
    summary["printed"] = _json.dumps(summary, default=float) if json else table
    return summary
