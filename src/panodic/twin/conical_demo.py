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

#: The demo's states: reference, 10 % and 40 % circumferential inflation, a rigid shift.
DEMO_STATES = ("ref", "inflate", "inflate40", "translate")


def twin_dataset(out_dir, scale: float = 0.25, states=DEMO_STATES, *, supersample: int = 2,
                 texture: str = "isotropic", progress=None, **config_keys):
    """Write a conical digital-twin data set and its run configuration; returns the config path.

    The data set is what ``panodic synth conical --scale SCALE --states ... --texture TEXTURE``
    writes (the artery sample with airbrushed, isotropic speckle by default; cone-dot calibration
    images; no checkerboards: the conical rig is calibrated on the cone dots). ``config_keys``
    override configuration values (key -> TOML text, see
    :func:`panodic.twin.dataset_config.write_dataset_config`).
    """
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.synth.scenes import make_sample
    from panodic.twin.dataset_config import write_dataset_config

    rig = ConicalRig().scaled(scale) if scale != 1.0 else ConicalRig()
    write_dataset(rig, out_dir, states=tuple(states), supersample=supersample, n_board_poses=0,
                  texture=texture, progress=progress)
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
    """Accuracy of a ``panodic run`` of a twin data set against its analytic truth.

    Truth per grid point: the ray of camera 1's true optics (the data set's rig) through the grid
    pixel, traced to the reference sample, gives its material coordinates; every state's true
    position is the analytic surface point of those coordinates. Per state: valid points and
    their fraction of the grid, circumferential coverage (from the run's checks), shape RMS and
    max (radial distance from the true surface, mm), point RMS (distance from the true material
    point, mm), and for the other states the displacement error RMS / max (mm) and the RMS error
    of the smoothed (gauge) E1, E_cc, E_aa at the points and of the triangle E1 at the triangle
    centroids, with the mean measured and true E1; for the smoothed strains also the 95th
    percentile of the absolute error (``*_p95``).
    """
    from panodic.io.results import load_results
    from panodic.pipelines.sequence import load_state
    from panodic.synth.render import Scene, trace

    data_dir, run_dir = pathlib.Path(data_dir), pathlib.Path(run_dir)
    rig, states = _truth_objects(data_dir)
    res = results if results is not None else load_results(run_dir / "results.h5")
    ref_name = res.states[0].name
    from panodic.pipelines.measurement import StateMeasurement

    grid = StateMeasurement.from_arrays(load_state(run_dir, ref_name)).data["grid_xy"]
    raw = flip_points_x(grid, rig.lens.image_size[0]) if rig.reflections[0] % 2 else grid
    ref_obj = states[ref_name].deformation.reference
    _, _, material, obj_id, _, _, _ = trace(rig.views()[0], Scene((ref_obj,)),
                                            np.asarray(raw, float))
    material[obj_id != 0] = np.nan
    has = np.all(np.isfinite(material), axis=1)
    tri = np.asarray(res.triangles)
    checks = res.metadata.get("checks") or {}
    out = {"grid_points": int(len(grid)), "with_truth": int(has.sum()), "states": {}}
    true_ref = None
    for st in res.states:
        truth = states[st.name]
        ok = st.valid & has
        shape = _shape_error(np.where(ok[:, None], st.points, np.nan), truth.obj)
        true_pts = np.full((len(material), 3), np.nan)
        true_pts[has] = truth.obj.point_at(material[has])
        c = checks.get(st.name, {})
        e = {"valid_points": int(st.valid.sum()),
             "valid_fraction": float(st.valid.mean()),
             "covered_fraction": c.get("coverage", {}).get("covered_fraction"),
             "gaps_deg": c.get("coverage", {}).get("gaps_deg"),
             "rejected": c.get("rejected"),
             "shape_rms_mm": _rms(shape[ok]),
             "shape_max_mm": float(np.nanmax(shape[ok])) if ok.any() else float("nan"),
             "point_rms_mm": _rms(np.linalg.norm(st.points - true_pts, axis=1)[ok])}
        sd = st.point_fields.get("position_sd_mm")
        if sd is not None:  # the run's own prediction (triangulation residuals), no truth
            e["position_sd_rms_mm"] = _rms(sd[ok])
        if st is res.states[0]:
            true_ref = true_pts
        else:
            both = ok & res.states[0].valid
            du = (st.points - res.states[0].points) - (true_pts - true_ref)
            derr = np.linalg.norm(du, axis=1)[both]
            e["displacement_rms_mm"] = _rms(derr)
            e["displacement_max_mm"] = float(np.max(derr)) if derr.size else float("nan")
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
    from panodic.pipelines.conical import checked_cloud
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
        c = checked_cloud(views, runner.calibrations[0].cone, runner.grid,
                          list(m.data["xy_per_camera"]), list(m.data["matched_per_camera"]),
                          runner.settings)
        measured[state] = replace(
            m, points=c["points"], valid=c["valid"], status=c["status"],
            ray_gap_mm=c["ray_gap_mm"], conditioning=c["conditioning"], n_rays=c["n_rays"],
            data={**m.data, "ray_gate_mm": c["ray_gate_mm"]})
    return runner.assemble(measured)


#: Targets of issue #18 at full resolution (3264 x 2448 px).
TARGETS = {"valid_fraction_min": 0.97, "covered_fraction_min": 1.0, "grid_points_min": 35000,
           "shape_rms_mm_max": 0.003, "shape_max_mm_max": 0.015,
           "displacement_rms_mm_max": 0.002, "smoothed_E1_rms_max": 0.003,
           "triangle_E1_rms_max": 0.01, "seconds_per_state_max": 60.0}


def target_checks(summary: dict) -> list:
    """The targets against the demo's figures: rows ``(what, measured, limit, passed)``.

    At ``scale`` s < 1 the targets are scaled: every error in mm or in strain (over the same
    gauge length) by 1 / s, the pixel being 1 / s times larger; the point count by s^2 (the
    same grid step in pixels); valid and covered fractions unchanged; the time per state only
    at full resolution.
    """
    sc = float(summary["scale"])
    t, k = TARGETS, 1.0 / sc
    rows = [("grid points", summary["grid_points"], t["grid_points_min"] * sc * sc, ">=")]
    models = [("", summary)] + ([("exact ", summary["exact_model"])]
                                if summary.get("exact_model") else [])
    for n, e in summary["states"].items():
        rows.append((f"{n}: valid fraction", e["valid_fraction"], t["valid_fraction_min"], ">="))
        if e.get("covered_fraction") is not None:
            rows.append((f"{n}: circumference covered", e["covered_fraction"],
                         t["covered_fraction_min"], ">="))
        for tag, ev in models:
            em = ev["states"][n]
            rows.append((f"{n}: {tag}shape RMS mm", em["shape_rms_mm"],
                         t["shape_rms_mm_max"] * k, "<="))
            rows.append((f"{n}: {tag}shape max mm", em["shape_max_mm"],
                         t["shape_max_mm_max"] * k, "<="))
        if n == "translate" and "displacement_rms_mm" in e:
            rows.append((f"{n}: displacement RMS mm", e["displacement_rms_mm"],
                         t["displacement_rms_mm_max"] * k, "<="))
        if n.startswith("inflate") and "E1_rms" in e:
            rows.append((f"{n}: smoothed E1 error RMS", e["E1_rms"],
                         t["smoothed_E1_rms_max"] * k, "<="))
        if n.startswith("inflate") and "triangle_E1_rms" in e:
            rows.append((f"{n}: triangle E1 error RMS", e["triangle_E1_rms"],
                         t["triangle_E1_rms_max"] * k, "<="))
    if sc == 1.0:
        rows.append(("seconds per state (measuring)", summary["measure_seconds_per_state"],
                     t["seconds_per_state_max"], "<="))
    out = []
    for what, v, lim, op in rows:
        ok = bool(np.isfinite(v) and (v >= lim if op == ">=" else v <= lim))
        out.append((what, float(v), float(lim), op, ok))
    return out


def format_run_summary(s: dict) -> str:
    """The accuracy table of the conical demo, with the targets."""
    lines = [f"pDIC digital twin through `panodic run`: {s['image_size_px'][0]} x "
             f"{s['image_size_px'][1]} px (scale {s['scale']}), {s['grid_points']} grid points "
             f"({s['with_truth']} on the sample)",
             f"texture: {s['texture_line']}",
             f"{'state':>10} {'valid':>6} {'valid%':>6} {'covered':>7} {'shape RMS':>9} "
             f"{'max':>6} {'point RMS':>9} {'pred. SD':>8} {'disp RMS':>8} "
             f"{'E1 err':>15} {'E_cc err':>15} {'E_aa err':>15} {'tri E1 err':>10} "
             f"{'E1 mean (true)':>16}",
             f"{'':>10} {'':>6} {'':>6} {'%':>7} {'um':>9} {'um':>6} {'um':>9} {'um':>8} "
             f"{'um':>8} {'RMS / p95':>15} {'RMS / p95':>15} {'RMS / p95':>15} {'RMS':>10}"]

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
        lines.append(f"{n:>10} {e['valid_points']:>6}"
                     f" {f(e.get('valid_fraction'), 100, '{:.2f}'):>6}"
                     f" {f(e.get('covered_fraction'), 100, '{:.1f}'):>7}"
                     f" {f(e['shape_rms_mm'], 1e3, '{:.2f}'):>9}"
                     f" {f(e['shape_max_mm'], 1e3, '{:.1f}'):>6}"
                     f" {f(e['point_rms_mm'], 1e3, '{:.2f}'):>9}"
                     f" {f(e.get('position_sd_rms_mm'), 1e3, '{:.2f}'):>8}"
                     f" {f(e.get('displacement_rms_mm'), 1e3, '{:.2f}'):>8} {two(e, 'E1'):>15} "
                     f"{two(e, 'E_cc'):>15} {two(e, 'E_aa'):>15} "
                     f"{f(e.get('triangle_E1_rms')):>10} {mean:>16}")
        if e.get("rejected"):
            lines.append(f"{'':>12}rejected: " + ", ".join(f"{v} {k}"
                                                          for k, v in e["rejected"].items()))
        if e.get("gaps_deg"):
            lines.append(f"{'':>12}circumference gaps: " + ", ".join(
                f"{a:.1f} to {b:.1f} deg" for a, b in e["gaps_deg"]))
    lines.append("pred. SD: RMS of the run's own position SD (position_sd_mm, from the "
                 "triangulation residuals; no truth used); disp RMS: displacement error")
    lines.append(f"model: {s['model']} (the paper's: water absorbed by the DLT); strain smoothed "
                 f"over {s['gauge_length_mm']:g} mm; calibration DLT RMS "
                 + ", ".join(f"{v:.3f}" for v in s["calibration_rms_px"]) + " px")
    lines.append(f"time: data set {s['dataset_s']:.1f} s, run {s['run_s']:.1f} s "
                 f"({s['run_s'] / max(len(s['states']), 1):.1f} s per state with calibration, "
                 f"set-up and outputs; measuring alone {s['measure_seconds_per_state']:.1f} s "
                 f"per state)")
    checks = s.get("targets") or []
    if checks:
        note = "" if s["scale"] == 1.0 else (
            f" (scaled to {s['scale']}: errors x {1 / s['scale']:.2f}, points x "
            f"{s['scale'] ** 2:.3f})")
        lines.append(f"targets{note}: {sum(c[4] for c in checks)}/{len(checks)} met")
        for what, v, lim, op, ok in checks:
            lines.append(f"  {'ok  ' if ok else 'MISS'} {what}: {v:.5g} ({op} {lim:.5g})")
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
                     exact: bool = True, texture: str = "isotropic") -> dict:
    """``panodic demo conical``: twin data set -> ``panodic run`` -> accuracy vs ground truth.

    Writes ``<out_dir>/data`` (the data set and ``panodic.toml``), ``<out_dir>/run`` (the run's
    files and HTML report), ``conical_summary.json`` and ``conical_summary.txt``. Returns the
    summary (``states`` -> per-state accuracy, see :func:`evaluate_run`) plus ``table``,
    ``files`` (name -> path, with ``report``) and ``printed`` (the JSON text when ``json``, else
    the table: what the CLI prints). ``exact``: also score the exact camera model on the
    run's matches (``exact_model``; re-triangulation only, no new matching). ``texture``: the
    sample's speckle ("isotropic", airbrushed; "prestretched" is not physical, see
    ``synth.scenes.CONE_TEXTURES``). The summary's ``targets`` are :func:`target_checks`.
    """
    import shutil

    from panodic.io.calibration_files import load_rig_calibration
    from panodic.pipelines.run import run_config
    from panodic.pipelines.sequence import load_state

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data, run = out / "data", out / "run"
    if (run / "states" / "index.json").is_file():
        shutil.rmtree(run)  # a previous demo run: measure afresh
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    from panodic.rigs import ConicalRig
    from panodic.synth.scene_conical import cone_speckle_size, describe_cone_speckle

    rig = ConicalRig().scaled(scale) if scale != 1.0 else ConicalRig()
    speckle = cone_speckle_size(rig, 4.0, texture=texture)
    say(f"rendering the conical twin at scale {scale} into {data}: "
        f"{describe_cone_speckle(speckle)}")
    cfg = twin_dataset(data, scale, texture=texture, directory='"../run"')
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
        "texture": texture,
        "speckle": speckle,
        "texture_line": describe_cone_speckle(speckle),
        "measure_seconds_per_state": float(np.mean([
            float(load_state(run, n)["seconds"]) for n in summary_run["states"]])),
    }
    summary["model"] = c["calibration"]["method"]
    if exact and c["calibration"]["method"] != "exact":
        summary["exact_model"] = evaluate_run(data, run, exact_model_results(cfg, run))
    shape = {n: e["shape_rms_mm"] for n, e in ev["states"].items()}
    summary["shape_rms_mm"] = shape
    summary["targets"] = target_checks(summary)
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
