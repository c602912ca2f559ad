"""Configured digital-twin runs of the ring rigs (biprism, surround) and their accuracy.

``configured_twin_run(kind, out_dir, ...)`` is what ``panodic demo biprism`` (its configured-run
stage) and ``panodic demo surround`` do: render a ``panodic synth`` data set (images per camera
and state, calibration images, ground_truth.h5), write its ``panodic.toml`` (the rig described in
its [rig] tables), run it
with :func:`panodic.pipelines.run.run_config` exactly as ``panodic run`` does, and score the
run's results file against the ground truth:

- shape: 3-D distance (mm) of every reference point from the true surface point its master pixel
  images (ground_truth.h5), and of every later-state point from that material point's true
  position (the analytic deformation);
- displacement error (mm) against the analytic displacement of the same material point;
- strain: the smoothed E1 of every point against the analytic E1 at its material coordinates.

The data set is re-used when it exists with the same settings and was rendered by the same code
(``dataset/demo_settings.json``).
"""

from __future__ import annotations

import json
import math
import pathlib
import time

import numpy as np

from panodic.errors import InputError
from panodic.pipelines.ring_measure import stats
from panodic.rigs import rig_type

__all__ = ["configured_twin_run", "accuracy_against_truth", "format_accuracy", "bath_errors",
           "bath_accuracy"]


def _rig(kind: str, scale: float, n_cameras: int | None, bath_as_built: bool = False):
    """The rig of the registry's type ``kind`` with the paper's defaults, ``n_cameras`` cameras
    (where the rig's count is free) and, with ``bath_as_built``, the bath built off its drawing
    (a rig with a bath), at ``scale``."""
    import dataclasses

    cls = rig_type(kind).geometry
    fields = {f.name for f in dataclasses.fields(cls)}
    changes = {}
    if n_cameras is not None:
        if "n_cameras" not in fields:
            raise InputError(f"the {kind} rig has a fixed camera count")
        changes["n_cameras"] = n_cameras
    if bath_as_built:
        if "bath_error" not in fields:
            raise InputError(f"bath_as_built needs a rig with a bath; the {kind} rig has none")
        from panodic.rigs.biprism import BathError

        changes["bath_error"] = BathError()
    return cls(**changes).scaled(scale)


def _uses(kind: str, key: str) -> bool:
    """Whether the rig's configuration uses calibration.``key`` (its template shows it)."""
    return key in rig_type(kind).template_calibration_keys


def _write_dataset(kind, data_dir: pathlib.Path, settings: dict, log) -> None:
    from panodic._util import code_fingerprint
    from panodic.synth.dataset import write_dataset

    stamp = data_dir / "demo_settings.json"
    settings = {**settings, "code": code_fingerprint()}  # another code version renders anew
    if stamp.is_file() and json.loads(stamp.read_text()) == settings:
        log(f"[{kind} run] re-using the data set in {data_dir}")
        return
    if stamp.is_file():
        stamp.unlink()
    rig = _rig(kind, settings["scale"], settings["n_cameras"],
               settings.get("bath_as_built", False))
    t0 = time.perf_counter()
    log(f"[{kind} run] rendering the digital-twin data set ({rig.lens.image_size[0]} x "
        f"{rig.lens.image_size[1]} px, {rig.n_cameras} cameras) ...")
    write_dataset(rig, data_dir, sample=settings["sample"], states=tuple(settings["states"]),
                  n_board_poses=settings["board_poses"], seed=settings["seed"],
                  supersample=settings["supersample"],
                  prism_stage_mm=settings.get("prism_stage_mm", ()))
    log(f"[{kind} run] data set written in {time.perf_counter() - t0:.1f} s")
    stamp.write_text(json.dumps(settings))


def _config(kind, data_dir: pathlib.Path, settings: dict) -> pathlib.Path:
    from panodic.twin.dataset_config import write_dataset_config

    rig = _rig(kind, settings["scale"], settings["n_cameras"])
    radius = {"tube": 7.5, "post": 6.35}.get(settings["sample"], 7.5)
    zr = settings["z_range_mm"]
    overrides = {"rig.sample_z_range_mm": f"[{zr[0]:g}, {zr[1]:g}]",
                 "output.directory": f'"{settings["run_dir"]}"',
                 "run.workers": str(settings["workers"])}
    if _uses(kind, "method"):
        overrides["calibration.method"] = f'"{settings["method"]}"'
    if _uses(kind, "bath"):
        overrides["calibration.bath"] = f'"{settings["bath"]}"'
    if _uses(kind, "prism_dots_empty_pattern") and not settings["empty_bath_images"]:
        overrides["calibration.prism_dots_empty_pattern"] = '""'
    return write_dataset_config(rig, data_dir, settings["states"], (radius, -40.0, 40.0),
                                overrides=overrides)


def configured_twin_run(kind: str, out_dir, *, scale: float = 0.3, sample: str = "tube",
                        states=("ref", "inflate"), z_range_mm=(-5.0, 5.0),
                        method: str = "snell", n_cameras: int | None = None,
                        board_poses: int = 5, seed: int = 0, workers: int = 1,
                        supersample: int = 2, bath_as_built: bool = False, bath: str = "rig",
                        empty_bath_images: bool = True, prism_stage_mm=(),
                        log=print) -> dict:
    """Twin data set -> ``run_config`` -> accuracy against ground truth; returns the summary.

    Biprism: ``bath_as_built`` renders through a real bath that differs from the nominal one
    (``rigs.biprism.BathError()``; the configuration describes the nominal bath); ``bath`` is
    ``calibration.bath`` ("rig": the nominal bath, "dots": recovered from the dot images, with
    the empty-bath images unless ``empty_bath_images`` is False); ``prism_stage_mm``: the
    speckled prism also imaged at these stage positions ((dx, dy, dz) mm each; the rays /
    depth_warp methods need one or more).

    Summary keys: ``accuracy`` (:func:`accuracy_against_truth`), ``run`` (run_config's summary),
    ``config``, ``dataset``, ``settings``, ``seconds``, ``report`` (the run's HTML report).
    """
    from panodic.io.results import load_results
    from panodic.pipelines.run import run_config

    log = log or (lambda msg: None)
    out = pathlib.Path(out_dir)
    data_dir = out / "dataset"
    data_dir.mkdir(parents=True, exist_ok=True)
    settings = {"kind": kind, "scale": float(scale), "sample": sample, "states": list(states),
                "z_range_mm": [float(v) for v in z_range_mm], "method": method,
                "n_cameras": n_cameras, "board_poses": int(board_poses), "seed": int(seed),
                "workers": int(workers), "run_dir": "run", "supersample": int(supersample),
                "bath": bath, "empty_bath_images": bool(empty_bath_images)}
    if bath_as_built:  # (absent when off: data sets written before stay re-usable)
        settings["bath_as_built"] = True
    if len(prism_stage_mm):
        settings["prism_stage_mm"] = [[float(v) for v in p] for p in prism_stage_mm]
    t0 = time.perf_counter()
    _write_dataset(kind, data_dir, {k: v for k, v in settings.items()
                                    if k not in ("method", "workers", "run_dir", "z_range_mm",
                                                 "bath", "empty_bath_images")},
                   log)
    t_data = time.perf_counter() - t0
    cfg_path = _config(kind, data_dir, settings)
    log(f"[{kind} run] panodic run {cfg_path}")
    t1 = time.perf_counter()
    run = run_config(cfg_path, progress=False)
    t_run = time.perf_counter() - t1
    results = load_results(run["files"]["hdf5"])
    acc = accuracy_against_truth(data_dir, results)
    if bath == "dots":  # the bath recovered from the dot images
        acc["bath"] = bath_accuracy(data_dir, run["calibration"])
    return {"format": "panodic-configured-twin-run", "version": 1, "kind": kind,
            "settings": settings, "dataset": str(data_dir), "config": str(cfg_path),
            "accuracy": acc, "run": run, "report": run["files"].get("report", ""),
            "seconds": {"dataset": t_data, "run": t_run, "total": time.perf_counter() - t0}}


def bath_errors(bath, true) -> dict:
    """Recovered minus true square bath: centre (largest of x, y; mm), yaw (deg), tilt of the
    axis (deg), wall thickness and inner half width (mm)."""
    return {"centre_mm": float(np.abs(bath.center[:2] - true.center[:2]).max()),
            "yaw_deg": math.degrees(bath.yaw_rad - true.yaw_rad),
            "tilt_deg": math.degrees(math.acos(min(1.0, float(bath.axis @ true.axis)))),
            "thickness_mm": bath.wall_thickness_mm - true.wall_thickness_mm,
            "half_width_mm": bath.inner_half_width_mm - true.inner_half_width_mm}


def bath_accuracy(data_dir, calibration_path) -> dict:
    """The calibrated bath of a run (its calibration file) against the bath the data set was
    rendered through (ground_truth.h5 /as_built), plus whether the calibration could observe
    the wall thickness (it needs the empty-bath images)."""
    from panodic.io.calibration_formats import load_calibration
    from panodic.optics.biprism import SquareBath
    from panodic.synth.dataset import load_as_built_bath

    cal = load_calibration(calibration_path)
    err = bath_errors(SquareBath.from_dict(cal.refraction["bath"]), load_as_built_bath(data_dir))
    err["thickness_observable"] = bool(cal.report.get("bath", {}).get("thickness_observable"))
    return err


def _truth_lookup(data_dir, state: str, views_per_camera: int, source_view, source_xy):
    """True points and material coordinates of the master pixels (ground_truth.h5)."""
    import h5py

    xy = np.rint(np.asarray(source_xy, float)).astype(int)
    cam = np.asarray(source_view, int) // views_per_camera
    pts = np.full((len(cam), 3), np.nan)
    mat = np.full((len(cam), 2), np.nan)
    with h5py.File(pathlib.Path(data_dir) / "ground_truth.h5", "r") as h5:
        for k in np.unique(cam):
            g = h5[f"states/{state}/cam{k + 1}"]
            sel = cam == k
            p, m = g["points"][...], g["material"][...]
            pts[sel] = p[xy[sel, 1], xy[sel, 0]]
            mat[sel] = m[xy[sel, 1], xy[sel, 0]]
    return pts, mat


def _rms(v) -> float:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v**2))) if len(v) else float("nan")


def _predicted(state, ok) -> float:
    """RMS of the run's own position SD (``position_sd_mm``) over ``ok`` points, mm (NaN: none)."""
    sd = state.point_fields.get("position_sd_mm")
    return _rms(sd[ok]) if sd is not None else math.nan


def accuracy_against_truth(data_dir, results) -> dict:
    """Shape, displacement and strain errors of a run's SurfaceResults against the data set's
    ground truth (see the module docstring). Lengths in mm, strains dimensionless."""
    from panodic.synth.dataset import load_description
    from panodic.synth.scenes import make_sample, make_states

    desc = load_description(data_dir)
    rig = desc["rig_object"]
    smp = desc["sample"]
    reference = make_sample(rig, smp["name"], speckle_px=smp["speckle_px"], seed=smp["seed"])
    truth_states = {s.name: s for s in make_states(reference, desc["states"])}
    ref = results.states[0]
    vpc = rig_type(rig.kind).views_per_camera
    true_pts, mat = _truth_lookup(data_dir, ref.name, vpc, ref.quality["source_view"],
                                  ref.quality["source_xy_px"])
    err0 = np.linalg.norm(ref.points - true_pts, axis=1)
    on_sample = np.all(np.isfinite(mat), axis=1)
    out = {"n_points": int(len(ref.points)), "n_on_sample": int(on_sample.sum()),
           "states": {ref.name: {"shape_error_mm": stats(err0[ref.valid]),
                                 "shape_rms_mm": _rms(err0[ref.valid]),
                                 "position_sd_rms_mm": _predicted(ref, ref.valid)}}}
    for s in results.states[1:]:
        st = truth_states.get(s.name)
        if st is None:
            continue
        x_true = st.deformation.current.point_at(np.where(on_sample[:, None], mat, 0.0))
        u_true = x_true - st.deformation.reference.point_at(np.where(on_sample[:, None], mat,
                                                                     0.0))
        ok = s.valid & on_sample
        e = np.linalg.norm(s.points - x_true, axis=1)
        du = np.linalg.norm(s.point_fields["displacement_mm"] - u_true, axis=1)
        e1_true = st.deformation.strain(np.where(on_sample[:, None], mat, 0.0)).E1
        e1 = s.point_fields.get("smoothed_E1", np.full(len(e), np.nan))
        d = np.where(ok, e1 - e1_true, np.nan)
        out["states"][s.name] = {
            "valid_fraction": float(ok.mean()),
            "shape_error_mm": stats(e[ok]), "shape_rms_mm": _rms(e[ok]),
            "position_sd_rms_mm": _predicted(s, ok),
            "displacement_error_mm": stats(du[ok]), "displacement_rms_mm": _rms(du[ok]),
            "E1_truth": stats(e1_true[ok]), "E1_measured": stats(e1[ok]),
            "E1_error": stats(d), "E1_rms_error": _rms(d),
            "E1_strained_fraction": float(np.isfinite(d).mean())}
    return out


def format_accuracy(summary: dict) -> str:
    """The configured run's accuracy table (text)."""
    def ms(d, f="{:+.4f}"):
        return f"{f.format(d.get('mean', math.nan))} +- {d.get('sd', math.nan):.4f}"

    s = summary
    acc = s["accuracy"]
    st = s["settings"]
    lines = [f"panodic run on the {s['kind']} twin data set (scale {st['scale']}, sample "
             f"{st['sample']}, z {st['z_range_mm']} mm"
             + (f", method {st['method']})" if _uses(s["kind"], "method") else ")"),
             f"{'state':10s} {'points':>13s} {'shape error [mm]':>22s} {'RMS':>7s} "
             f"{'pred.SD':>7s} "
             f"{'displ. error [mm]':>22s} {'E1 truth':>9s} {'E1 error':>20s} {'RMS':>7s}"]
    for name, a in acc["states"].items():
        n = s["run"]["valid_points"].get(name, 0)
        if "E1_error" not in a:
            lines.append(f"{name:10s} {n:>6d} / {acc['n_points']:<6d}"
                         f"{ms(a['shape_error_mm'], '{:.4f}'):>22s} {a['shape_rms_mm']:7.4f} "
                         f"{a.get('position_sd_rms_mm', math.nan):7.4f}")
            continue
        lines.append(f"{name:10s} {n:>6d} / {acc['n_points']:<6d}"
                     f"{ms(a['shape_error_mm'], '{:.4f}'):>22s} {a['shape_rms_mm']:7.4f} "
                     f"{a.get('position_sd_rms_mm', math.nan):7.4f} "
                     f"{ms(a['displacement_error_mm'], '{:.4f}'):>22s} "
                     f"{a['E1_truth']['mean']:9.4f} {ms(a['E1_error']):>20s} "
                     f"{a['E1_rms_error']:7.4f}")
    b = acc.get("bath")
    if b:
        lines.append(f"bath recovered from the dot images vs as built: centre {b['centre_mm']:.4f} "
                     f"mm, yaw {b['yaw_deg']:+.4f} deg, tilt {b['tilt_deg']:.4f} deg, wall "
                     f"thickness {b['thickness_mm']:+.4f} mm, half width {b['half_width_mm']:+.4f}"
                     f" mm (thickness observable: {'yes' if b['thickness_observable'] else 'no'})")
    sec = s["seconds"]
    lines.append("pred.SD: RMS of the run's own position SD (position_sd_mm, from the "
                 "triangulation residuals), to compare with the shape error RMS beside it")
    lines.append(f"data set {sec['dataset']:.1f} s, panodic run {sec['run']:.1f} s "
                 f"(calibration: {s['run'].get('calibration_source', '?')})")
    return "\n".join(lines)
