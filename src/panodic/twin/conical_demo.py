"""``panodic demo conical``: the conical digital twin measured through ``panodic run``.

Data set = ``panodic synth conical`` (``synth.dataset.write_dataset`` of the artery in the cone,
reference and inflated, cone-dot calibration images) + its ``panodic.toml``
(:func:`panodic.twin.dataset_config.write_dataset_config`) -> :func:`panodic.pipelines.run.
run_config` -> accuracy of the run's SurfaceResults against the data set's ``ground_truth.h5``
(:func:`evaluate_run`): shape and point RMS, smoothed-strain errors; the exact camera model is
scored on the same matches (:func:`exact_model_results`). The run's HTML report is rewritten with
the accuracy tables.
"""

from __future__ import annotations

import json as _json
import os
import pathlib
import time

import numpy as np

from panodic.morph.handedness import flip_points_x
from panodic.pipelines.conical_io import calibrate_cameras
from panodic.twin.conical_eval import _rms, _shape_error

__all__ = ["twin_dataset", "evaluate_run", "exact_model_results", "format_run_summary",
           "run_conical_demo"]

def twin_dataset(out_dir, scale: float = 0.25, states=("ref", "inflate"), *, supersample: int = 2,
                 progress=None, **config_keys):
    """Write a conical digital-twin data set and its run configuration; returns the config path.

    The data set is what ``panodic synth conical --scale SCALE --states ...`` writes (the artery
    sample, cone-dot calibration images; no checkerboards: the conical rig is calibrated on the
    cone dots). ``config_keys`` override configuration values (key -> TOML text, see
    :func:`panodic.twin.dataset_config.write_dataset_config`).
    """
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.synth.scenes import make_sample
    from panodic.twin.dataset_config import write_dataset_config

    rig = ConicalRig().scaled(scale) if scale != 1.0 else ConicalRig()
    write_dataset(rig, out_dir, states=tuple(states), supersample=supersample, n_board_poses=0,
                  progress=progress)
    pts = make_sample(rig).bounding_points()
    radius = float(np.median(np.hypot(pts[:, 0], pts[:, 1])))
    z0, z1 = float(pts[:, 2].min()), float(pts[:, 2].max())
    trim = 0.05 * (z1 - z0)  # stay off the open ends (the ligatures of a real sample)
    return write_dataset_config(rig, out_dir, list(states), (radius, z0 + trim, z1 - trim),
                                overrides=config_keys)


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
    smoothed strains also the 95th percentile of the absolute error (``*_p95``; the nodes at the
    sample's ends, where the gauge window is one-sided, use the linear fallback fit).
    """
    import h5py

    from panodic.io.results import load_results
    from panodic.pipelines.sequence import load_state

    data_dir, run_dir = pathlib.Path(data_dir), pathlib.Path(run_dir)
    rig, states = _truth_objects(data_dir)
    res = results if results is not None else load_results(run_dir / "results.h5")
    ref_name = res.states[0].name
    from panodic.pipelines.measurement import StateMeasurement

    grid = StateMeasurement.from_arrays(load_state(run_dir, ref_name)).data["grid_xy"]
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
        sd = st.point_fields.get("position_sd_mm")
        if sd is not None:  # the run's own prediction (triangulation residuals), no truth
            e["position_sd_rms_mm"] = _rms(sd[ok])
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
    from panodic.io.result_fields import PointStatus
    from panodic.pipelines.conical import triangulate_multiparallax
    from panodic.pipelines.measurement import StateMeasurement
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration
    from panodic.pipelines.sequence import load_state

    cfg = load_config(cfg_path)
    names = list(cfg["images"]["cameras"])
    paths = [str(cfg.resolve(cfg["calibration"]["images_pattern"].format(camera=c)))
             for c in names]
    from panodic.io.config import load_rig

    cals = calibrate_cameras(paths, load_rig(cfg), sources=paths, exact=True)
    runner = ConicalRunner(cfg, cone_rig_calibration(cals, names, "exact"))
    runner.settings = replace(runner.settings, model="exact")
    views = [c.view("exact") for c in runner.calibrations]
    measured = {}
    for state in dict.fromkeys([runner.reference, *cfg["images"]["states"]]):
        m = StateMeasurement.from_arrays(load_state(run_dir, state))
        multi, _, _, _ = triangulate_multiparallax(views, list(m.data["xy_per_camera"]),
                                                   list(m.data["matched_per_camera"]))
        status = np.where(multi.valid, PointStatus.MEASURED, PointStatus.NOT_MATCHED)
        measured[state] = replace(
            m, points=np.where(multi.valid[:, None], multi.points, np.nan), valid=multi.valid,
            status=status.astype(np.int8), ray_gap_mm=multi.max_ray_distance_mm,
            conditioning=multi.conditioning, n_rays=multi.n_rays)
    return runner.assemble(measured)


def format_run_summary(s: dict) -> str:
    """The accuracy table of the conical demo."""
    lines = [f"pDIC digital twin through `panodic run`: {s['image_size_px'][0]} x "
             f"{s['image_size_px'][1]} px (scale {s['scale']}), {s['grid_points']} grid points "
             f"({s['with_truth']} on the sample)",
             f"{'state':>10} {'valid':>6} {'shape RMS':>10} {'point RMS':>10} {'pred. SD':>9} "
             f"{'E1 err':>15} {'E_cc err':>15} {'E_aa err':>15} {'tri E1 err':>10} "
             f"{'E1 mean (true)':>16}",
             f"{'':>10} {'':>6} {'um':>10} {'um':>10} {'um':>9} {'RMS / p95':>15} "
             f"{'RMS / p95':>15} {'RMS / p95':>15} {'RMS':>10}"]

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
                     f"{f(e['point_rms_mm'], 1e3, '{:.2f}'):>10} "
                     f"{f(e.get('position_sd_rms_mm'), 1e3, '{:.2f}'):>9} {two(e, 'E1'):>15} "
                     f"{two(e, 'E_cc'):>15} {two(e, 'E_aa'):>15} "
                     f"{f(e.get('triangle_E1_rms')):>10} {mean:>16}")
    lines.append("pred. SD: RMS of the run's own position SD (position_sd_mm, from the "
                 "triangulation residuals; no truth used)")
    lines.append(f"model: {s['model']} (the paper's: water absorbed by the DLT); strain smoothed "
                 f"over {s['gauge_length_mm']:g} mm; calibration DLT RMS "
                 + ", ".join(f"{v:.3f}" for v in s["calibration_rms_px"]) + " px")
    lines.append(f"time: data set {s['dataset_s']:.1f} s, run {s['run_s']:.1f} s "
                 f"({s['run_s'] / max(len(s['states']), 1):.1f} s per state)")
    return "\n".join(lines)


def _report_with_accuracy(run_dir, summary: dict, table: str) -> None:
    """Write the run's HTML report again with the accuracy tables of the demo."""
    from panodic.io.results import load_results
    from panodic.report.outputs import write_outputs

    def rows(ev):
        out = {}
        for n, e in ev["states"].items():
            for k, v in e.items():
                out[f"{n}: {k}"] = v
        return out

    tables = {"accuracy against ground_truth.h5 (DLT model, as configured)": rows(summary)}
    if summary.get("exact_model"):
        tables["exact camera model on the same matches"] = rows(summary["exact_model"])
    tables["printed table"] = [(line,) for line in table.splitlines()]
    write_outputs(load_results(pathlib.Path(run_dir) / "results.h5"), run_dir, formats=(),
                  report=True, title="panodic demo conical: digital twin through panodic run",
                  tables=tables)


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
    _report_with_accuracy(run, summary, table)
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
