"""``panodic run``: a configured measurement from images to files and report.

One configuration file (``panodic.io.config``) names the rig, its calibration inputs, the images
per camera and state, and the options. A *runner* per rig type (named by the rig registry,
:mod:`panodic.rigs.registry`, imported on first use) implements the protocol :class:`Runner`:

- ``Runner.calibrate(cfg, progress=None) -> RigCalibration``: calibrate from the calibration images
  the configuration names (no sample images needed);
- ``Runner(cfg, calibration)``: picklable (sent to Dask workers);
- ``runner.reference``: the reference state; ``runner.measure(state) -> StateMeasurement``
  (:mod:`panodic.pipelines.measurement`): one state from its own images;
  ``runner.assemble(measured) -> SurfaceResults``: every state (``{state: StateMeasurement}``)
  through :func:`panodic.pipelines.surface_results.surface_results`;
- ``Runner.dataset_config(rig, states, sample_extent, calibration_meta) -> {key: TOML text}``:
  the configuration values of a ``panodic synth`` data set of the rig.

:func:`run_config` locks the output folder (:mod:`panodic.io.run_lock`), resolves the
calibration (``calibration.file``; else the cached ``<output.directory>/calibration.json`` when it
was made from the same calibration inputs; else ``Runner.calibrate``, saved atomically there),
measures every state whose stored result has another run key (:mod:`panodic.pipelines.run_key`:
configuration, calibration, its inputs, masks, code and the content of the state's and the
reference's images; in parallel, resumable through :mod:`panodic.pipelines.sequence`),
assembles, removes the previous run's output files and writes the files and the report
(:func:`panodic.report.outputs.write_outputs`; ``outputs.json`` lists them).
:func:`calibrate_config` is what ``panodic calibrate rig CONFIG`` runs (the calibration half is
in ``run_calibration.py``, re-exported here).

A runner may define ``calibration_inputs(cfg) -> list[Path]`` (classmethod): the files whose
content decides whether a cached calibration is still valid. The default is every
file matched by ``calibration.images_pattern`` (``{camera}`` = each configured camera, other
fields = any); the rig's description is part of the hashed [rig] section.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
import time
from typing import Protocol

import numpy as np

from panodic.errors import ConfigError, ImageError
from panodic.io.atomic import atomic_path, remove_stale_temporaries
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config, load_config
from panodic.io.images import read_image
from panodic.io.results import SurfaceResults
from panodic.io.run_lock import output_lock
from panodic.pipelines.measurement import ArraysOf, StateMeasurement
from panodic.pipelines.run_calibration import (  # re-exported: the calibration half of the API
    CALIBRATION_NAME,
    calibrate_config,
    calibration_inputs,
    calibration_key,
    per_camera_diagnostics,
    resolve_calibration,
    write_calibration_report,
)
from panodic.pipelines.run_key import (
    check_unchanged,
    mask_digests,
    run_snapshot,
    settings_digest,
    state_keys,
)
from panodic.pipelines.run_mechanics import (
    check_loads,
    mechanics_summary,
    run_mechanics,
    write_mechanics_csv,
)
from panodic.pipelines.run_rigid import apply_rigid_options
from panodic.pipelines.run_rigid import report_tables as rigid_tables
from panodic.pipelines.sequence import plan_states, run_states
from panodic.report.outputs import write_outputs
from panodic.rigs import rig_type

__all__ = [
    "CALIBRATION_NAME",
    "Runner",
    "calibration_inputs",
    "calibration_key",
    "resolve_calibration",
    "calibrate_config",
    "write_calibration_report",
    "per_camera_diagnostics",
    "run_config",
    "run_key",
    "mask_digests",
    "check_images",
    "read_state_images",
]

class Runner(Protocol):
    """What every rig's runner provides (see the module docstring)."""

    @classmethod
    def calibrate(cls, cfg: Config, *, progress=None) -> RigCalibration: ...

    def __init__(self, cfg: Config, calibration: RigCalibration): ...

    @property
    def reference(self) -> str: ...

    def measure(self, state: str) -> StateMeasurement: ...

    def assemble(self, measured: dict[str, StateMeasurement]) -> SurfaceResults: ...

    @classmethod
    def dataset_config(cls, rig, states, sample_extent, calibration_meta=()) -> dict: ...


# ---------------------------------------------------------------------------------- images
def read_state_images(cfg: Config, state: str, cameras=None) -> list[np.ndarray]:
    """The images of one state in camera order (``cameras``, default images.cameras); errors name
    the state, camera and file."""
    out = []
    for cam in cfg["images"]["cameras"] if cameras is None else cameras:
        path = cfg.image_path(cam, state)
        try:
            out.append(read_image(path))
        except ImageError as exc:
            raise ImageError(f"state {state!r}, camera {cam!r}: {exc}") from None
    return out


def image_shape(path) -> tuple[int, ...]:
    """Image size (rows, columns) from the file header where possible (TIFF), else by reading
    the image; a file that cannot be read raises ImageError naming it."""
    path = pathlib.Path(path)
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        try:
            with tifffile.TiffFile(path) as tf:
                return tuple(tf.pages[0].shape[:2])
        except Exception as exc:  # tifffile raises several types for damaged files
            raise ImageError(
                f"{path}: not a readable TIFF image ({exc}); re-export the image"
            ) from None
    return tuple(read_image(path).shape[:2])


def check_images(cfg: Config) -> None:
    """Every configured image exists and is readable, and each camera's images share one size.

    Runs before any computation, so a bad sequence fails at once instead of after hours. The
    subset (``dic.subset_size_px``) must be smaller than every image.
    """
    subset = cfg["dic"]["subset_size_px"]
    for cam in cfg["images"]["cameras"]:
        first = None
        for state in cfg["images"]["states"]:
            path = cfg.image_path(cam, state)
            shape = image_shape(path)
            if first is None:
                first = (state, shape)
                if subset >= min(shape):
                    raise ConfigError(
                        f"dic.subset_size_px = {subset} is not smaller than camera {cam!r}'s "
                        f"images ({shape[1]} x {shape[0]} px, {path}); choose a smaller subset")
            elif shape != first[1]:
                raise ImageError(
                    f"camera {cam!r}: image {path} is {shape[1]} x {shape[0]} px but state "
                    f"{first[0]!r} is {first[1][1]} x {first[1][0]} px; one camera's images must "
                    "all have the same size"
                )




# ---------------------------------------------------------------------------------- run
def run_key(cfg: Config, calibration: RigCalibration) -> str:
    """The ``settings`` part of every stored state's run key
    (:func:`panodic.pipelines.run_key.settings_digest`: configuration, calibration, rig
    description, masks and code; the images are the other parts)."""
    return settings_digest(cfg, calibration)


#: file name of the list of output files a run wrote (removed before the next run writes)
OUTPUTS_NAME = "outputs.json"


def _clear_outputs(out_dir: pathlib.Path) -> None:
    """Remove the previous run's output files (those its outputs.json lists, else the fixed
    names), so a run that cannot write all of its own leaves none from other inputs."""
    manifest = out_dir / OUTPUTS_NAME
    names = ["results.h5", "vtk/state.pvd", "report/report.html"]
    try:
        names += json.loads(manifest.read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    for name in [OUTPUTS_NAME, *names]:
        path = out_dir / name
        if path.is_file() and path.resolve().is_relative_to(out_dir.resolve()):
            path.unlink()
    (out_dir / "states" / "run_key.txt").unlink(missing_ok=True)  # the former one-key marker


def _say_plan(say, plan) -> None:
    if plan.reused:
        say(f"reusing {len(plan.reused)} finished state(s): {', '.join(plan.reused)}")
    if plan.todo:
        say(f"measuring {len(plan.todo)} state(s): "
            + "; ".join(f"{s} ({why})" for s, why in plan.todo.items()))


def run_config(
    path, *, scheduler: str = "", workers: int | None = None, progress: bool = True
) -> dict:
    """Run the measurement configured in ``path``; returns paths and summary figures.

    Summary keys: ``states``, ``valid_points`` (per state), ``triangles``, ``seconds`` (of
    which ``measuring_seconds`` the states and ``writing_seconds`` assembly and files),
    ``calibration`` (path) and ``calibration_source`` ("file" | "cached" | "new"), ``files``
    (kind -> path), ``position_sd_median_mm`` (per state, from the triangulation residuals),
    ``E1_mean`` (per deformed state), ``rigid_motion`` and ``noise_floor``
    (:func:`panodic.pipelines.run_rigid.apply_rigid_options`), ``measured`` and ``reused`` (the
    states measured by this run and those reused from ``states/``: same run key,
    :mod:`panodic.pipelines.run_key`) and ``why_measured`` (state -> reason).

    One run works in an output folder at a time (:func:`panodic.io.run_lock.output_lock`).
    """
    t0 = time.perf_counter()
    cfg, cls, out_dir = prepare_run(path)
    with output_lock(out_dir):  # one run per output folder; released by the OS if we die
        remove_run_temporaries(out_dir)
        check_images(cfg)  # every image exists, is readable and has its camera's size
        loads = check_loads(cfg)  # the load log matches every state (before any work)
        say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else None
        calibration = resolve_calibration(cfg, cls, out_dir, progress=say)
        return measure_and_write(cfg, cls, out_dir, calibration, loads, scheduler=scheduler,
                                 workers=workers, progress=progress, t0=t0)


def prepare_run(path) -> tuple[Config, type, pathlib.Path]:
    """The validated configuration of ``path``, its rig's runner class and its output folder
    (created)."""
    cfg = load_config(path)
    cls = rig_type(cfg["rig"]["type"]).runner_class()
    out_dir = cfg.resolve(cfg["output"]["directory"])
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output.directory {out_dir} cannot be created: {exc.strerror}") from None
    return cfg, cls, out_dir


def remove_run_temporaries(out_dir: pathlib.Path) -> None:
    """Remove what killed runs left in the output folder; only with its lock held."""
    for sub in ("", "states", "vtk", "csv", "ply", "report"):
        remove_stale_temporaries(out_dir / sub)


def measure_and_write(cfg, cls, out_dir, calibration, loads, *, scheduler: str = "",
                      workers: int | None = None, progress: bool = True, t0=None,
                      runner=None, snapshot=None) -> dict:
    """The states of ``cfg`` measured (those stored under their run key reused), assembled and
    written (results, exports, report, outputs.json); returns :func:`run_config`'s summary.

    ``calibration``: :func:`resolve_calibration`'s ``(RigCalibration, path, how)``; ``loads``:
    :func:`check_loads`'s; ``runner``: a ``cls`` runner already made (its reference work
    done) for a configuration with these states and more, else one is made; ``snapshot``: the
    input files (:func:`panodic.pipelines.run_key.run_snapshot`) as they were before that
    runner read any, else taken here before the runner is made. Call it with the output
    folder's lock held, after :func:`check_images` (what :func:`run_config` and the watch,
    :mod:`panodic.pipelines.watch`, do).
    """
    t0 = time.perf_counter() if t0 is None else t0
    kind = cfg["rig"]["type"]
    say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else None
    cal, cal_path, how = calibration
    # the input files as they are before the runner reads any: the keys name this content, and
    # a state is stored only if its files are still so once it is measured
    snapshot = run_snapshot(cfg) if snapshot is None else snapshot
    runner = cls(cfg, cal) if runner is None else runner
    states = list(dict.fromkeys([runner.reference, *cfg["images"]["states"]]))
    keys = state_keys(cfg, states, runner.reference, run_key(cfg, cal), snapshot)
    plan = plan_states(states, out_dir, keys)
    if say:
        _say_plan(say, plan)
    t_measure = time.perf_counter()
    stored = run_states(
        states,
        ArraysOf(runner),
        out_dir,
        workers=workers or cfg["run"]["workers"],
        scheduler=scheduler or cfg["run"]["scheduler"],
        progress=progress,
        keys=keys,
        plan=plan,
        check=lambda s: check_unchanged(snapshot, cfg, s, runner.reference),
    )
    t_assemble = time.perf_counter()
    measured = {s: StateMeasurement.from_arrays(a) for s, a in stored.items()}
    results, rigid = apply_rigid_options(cfg, runner.assemble(measured))
    mech = run_mechanics(cfg, results, loads)
    if mech is not None:
        results = dataclasses.replace(results, mechanics=mech.arrays())
    results = dataclasses.replace(results, metadata={
        **results.metadata, "run_keys": {s: k.key for s, k in keys.items()}})
    _clear_outputs(out_dir)
    files = write_outputs(
        results,
        out_dir,
        formats=cfg["output"]["formats"],
        report=cfg["output"]["report"],
        title=f"panodic {kind} measurement",
        tables={**rigid_tables(rigid), **check_tables(results)},
        mechanics=mech,
    )
    if mech is not None:
        files["mechanics_csv"] = write_mechanics_csv(out_dir / "mechanics.csv", mech)
    paths = [*files.values(), *(out_dir / "vtk").glob("state_*.vtu")]  # the .pvd's steps too
    listed = sorted({str(pathlib.Path(p).resolve().relative_to(out_dir.resolve())) for p in paths
                     if pathlib.Path(p).resolve().is_relative_to(out_dir.resolve())})
    with atomic_path(out_dir / OUTPUTS_NAME, suffix=".json") as tmp:
        tmp.write_text(json.dumps({"files": listed,
                                   "run_keys": {s: k.key for s, k in keys.items()}}, indent=1))
    summary = {
        "states": [s.name for s in results.states],
        "valid_points": {s.name: int(s.valid.sum()) for s in results.states},
        "triangles": int(len(results.triangles)),
        "seconds": time.perf_counter() - t0,
        "measuring_seconds": t_assemble - t_measure,  # the states not reused
        "writing_seconds": time.perf_counter() - t_assemble,  # assembly, strain, files, report
        "calibration": str(cal_path),
        "calibration_source": how,
        "output_directory": str(out_dir),
        "files": {k: str(v) for k, v in files.items() if not k.startswith("figure:")},
        "measured": list(plan.todo),
        "reused": list(plan.reused),
        "why_measured": dict(plan.todo),
    }
    summary.update(rigid)  # "rigid_motion", and "noise_floor" with strain.rigid_states
    if mech is not None:
        summary["mechanics"] = mechanics_summary(mech)
    for s in results.states:
        sd = s.point_fields.get("position_sd_mm")
        if sd is not None and np.isfinite(sd[s.valid]).any():
            summary.setdefault("position_sd_median_mm", {})[s.name] = float(
                np.nanmedian(sd[s.valid])
            )
    for s in results.states[1:]:
        for key, (mean, sd, n) in strain_means(s).items():
            summary.setdefault(f"{key}_mean", {})[s.name] = mean
            summary.setdefault(f"{key}_sd", {})[s.name] = sd
            summary.setdefault("strain_points", {})[s.name] = n
    checks = results.metadata.get("checks")
    if checks:  # the runner's point checks: rejected points by reason, circumferential gaps
        summary["rejected"] = {n: c["rejected"] for n, c in checks.items()}
        summary["coverage"] = {n: c["coverage"] for n, c in checks.items()}
    return summary


def check_tables(results) -> dict:
    """Report tables of the runner's point checks (``metadata["checks"]``, absent: none):
    rejected points per state and reason, the circumferential coverage and its gaps, and the
    headline strains (mean and SD of the smoothed field over the valid points)."""
    out = {}
    checks = results.metadata.get("checks") or {}
    if checks:
        rows = {}
        for name, c in checks.items():
            n = c.get("grid_points", 0)
            rej = c.get("rejected", {})
            total = sum(rej.values())
            rows[f"{name}: rejected points"] = (
                f"{total} of {n} ({100.0 * total / max(n, 1):.2f} %)"
                + (": " + ", ".join(f"{v} {k}" for k, v in rej.items()) if rej else ""))
            for cam, reasons in (c.get("matching") or {}).items():
                if reasons:
                    rows[f"{name}: {cam} unmatched"] = ", ".join(f"{v} {k}"
                                                                 for k, v in reasons.items())
            cov = c.get("coverage") or {}
            gaps = cov.get("gaps_deg") or []
            rows[f"{name}: circumference covered"] = (
                f"{100.0 * cov.get('covered_fraction', float('nan')):.1f} % of "
                f"{cov.get('columns', 0)} grid columns"
                + ("; GAPS " + ", ".join(f"{a:.1f} to {b:.1f} deg" for a, b in gaps)
                   if gaps else "; no gap"))
        out["point checks (rejected points are NaN with a status)"] = rows
    strains = {}
    for s in results.states[1:]:
        for key, (mean, sd, n) in strain_means(s).items():
            strains[f"{s.name}: {key}"] = f"{mean:.4f} (SD {sd:.4f}, {n} points)"
    if strains:
        out["mean strains (smoothed field, valid points)"] = strains
    return out


def strain_means(state) -> dict:
    """Headline strains of a deformed state: ``{name: (mean, sd, n)}`` of the smoothed field
    (``smoothed_E1``, ...) over its valid points; without a smoothed field, of the triangle
    strains (``E1``, ...) over the finite triangles. A mean of raw triangle strains is only a
    fallback: noise biases their E1 upward (METHODS §10)."""
    out = {}
    pf, cf = state.point_fields, state.cell_fields
    for key in ("E1", "E2", "E_cc", "E_aa"):
        v = pf.get(f"smoothed_{key}")
        v = v[np.asarray(state.valid, bool)] if v is not None else cf.get(key)
        if v is None:
            continue
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        if v.size:
            out[key] = (float(np.mean(v)), float(np.std(v)), int(v.size))
    return out
