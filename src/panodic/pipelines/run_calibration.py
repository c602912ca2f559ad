"""Calibration of a configured rig for ``panodic run`` and ``panodic calibrate rig``.

- :func:`resolve_calibration`: the run's calibration: ``calibration.file`` when given; else the
  cached ``<output.directory>/calibration.json`` when it was made from the same calibration inputs
  (:func:`calibration_key`: SHA-256 of the [rig] and [calibration] sections and the calibration
  files' contents, stored in the file's ``report["inputs_sha256"]``); else
  ``Runner.calibrate(cfg)``, saved atomically there.
- :func:`calibrate_config`: what ``panodic calibrate rig CONFIG`` runs: with the lock of the
  folder it writes to (:func:`panodic.io.run_lock.output_lock`: not while a ``panodic run`` or
  another calibration works there), calibrate, write the file and the report
  (:func:`write_calibration_report`: JSON + self-contained HTML with the per-camera diagnostics,
  the refraction / mirror model and the dot reprojection residuals).

A calibration is written only when its input files are, once it is made, what they were before
it read them (:class:`panodic.io.digest.FileSnapshot`): one changed meanwhile is an
:class:`InputError` naming it, and the file is not written.

The calibration files of a runner: its ``calibration_inputs(cfg)`` classmethod when it has one,
else every file matched by ``calibration.images_pattern`` (``{camera}`` = each configured camera,
other fields = any); the rig's description is part of the hashed [rig] section.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import os
import pathlib
import string

import numpy as np

from panodic.errors import CalibrationError, ConfigError, InputError, PanodicError
from panodic.io.atomic import atomic_path, write_error
from panodic.io.calibration_files import (
    RigCalibration,
    load_rig_calibration,
    save_rig_calibration,
)
from panodic.io.calibration_formats import load_calibration
from panodic.io.config import Config, load_config
from panodic.io.digest import FileSnapshot, file_digest
from panodic.io.run_lock import output_lock

__all__ = [
    "CALIBRATION_NAME",
    "calibration_inputs",
    "calibration_key",
    "resolve_calibration",
    "calibrate_config",
    "write_calibration_report",
    "per_camera_diagnostics",
]

#: Name of the cached calibration in the output folder.
CALIBRATION_NAME = "calibration.json"


def _default_inputs(cfg: Config) -> list[pathlib.Path]:
    files: list[pathlib.Path] = []
    pattern = cfg["calibration"]["images_pattern"]
    if pattern:
        fields = {f for _, f, _, _ in string.Formatter().parse(pattern) if f}
        for cam in cfg["images"]["cameras"]:
            text = pattern.format(**{f: "*" for f in fields} | {"camera": cam})
            files += [pathlib.Path(p) for p in sorted(glob.glob(str(cfg.resolve(text))))]
    return files


def calibration_inputs(cfg: Config, cls=None) -> list[pathlib.Path]:
    """The files a calibration of ``cfg`` is made from (the runner's own list when it has one)."""
    hook = getattr(cls, "calibration_inputs", None)
    return [pathlib.Path(p) for p in (hook(cfg) if hook is not None else _default_inputs(cfg))]


def calibration_key(cfg: Config, cls=None, snapshot: FileSnapshot | None = None) -> str:
    """SHA-256 of the [rig] and [calibration] sections and the calibration files' contents
    (XXH3-128 digests: a replaced file is seen whatever its size and modification time; with
    ``snapshot``, the digests it recorded)."""
    base = pathlib.Path(cfg.path).parent if cfg.path else None
    files = []
    for p in calibration_inputs(cfg, cls):
        # named relative to the configuration: a moved experiment folder keeps its calibration
        name = os.path.relpath(p.resolve(), base) if base else str(p.resolve())
        if snapshot is not None and p in snapshot:
            files.append([name, snapshot.digest(p)])
            continue
        try:
            files.append([name, file_digest(p)])
        except PanodicError:
            files.append([name, "absent"])
    doc = {"rig": cfg["rig"], "calibration": cfg["calibration"], "files": files}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def _save_calibration(path: pathlib.Path, cal: RigCalibration) -> None:
    with atomic_path(path, suffix=".json") as tmp:
        try:
            save_rig_calibration(tmp, cal)
        except PanodicError as exc:
            if isinstance(exc.__context__, OSError):  # a write error: name the file, not tmp
                raise write_error(path, exc.__context__) from None
            raise


def _stamped(cal: RigCalibration, key: str, cfg: Config) -> RigCalibration:
    report = dict(cal.report or {})
    report["inputs_sha256"] = key
    report["config"] = str(cfg.path) if cfg.path else ""
    return dataclasses.replace(cal, report=report)


def resolve_calibration(cfg: Config, cls, out_dir, *, progress=None):
    """The run's calibration: ``(RigCalibration, path, how)``, how = "file" | "cached" | "new".

    ``calibration.file`` when given; else ``<out_dir>/calibration.json`` when its stored inputs
    hash matches this configuration; else ``cls.calibrate(cfg)``, saved atomically there.
    """
    name = cfg["calibration"]["file"]
    if name:
        path = cfg.resolve(name)
        return load_calibration(path), path, "file"
    path = pathlib.Path(out_dir) / CALIBRATION_NAME
    snapshot = FileSnapshot(calibration_inputs(cfg, cls))  # before the calibration reads them
    key = calibration_key(cfg, cls, snapshot)
    if path.is_file():
        try:
            cached = load_rig_calibration(path)
        except CalibrationError:
            cached = None  # damaged: recalibrate and replace it
        if cached is not None and (cached.report or {}).get("inputs_sha256") == key:
            return cached, path, "cached"
    cal = _stamped(cls.calibrate(cfg, progress=progress), key, cfg)
    _check_inputs_unchanged(snapshot, path)
    _save_calibration(path, cal)
    return load_rig_calibration(path), path, "new"


def _check_inputs_unchanged(snapshot: FileSnapshot, target) -> None:
    """InputError when a calibration input changed while the rig was calibrated: the
    calibration would be stored under the digest of content it was not made from."""
    changed = snapshot.changed()
    if changed:
        raise InputError(f"{', '.join(str(p) for p in changed)} changed while the rig was "
                         f"calibrated; {target} was not written: run again once the "
                         "calibration files no longer change")


def _flat(prefix: str, value, out: list) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (list, tuple)) and len(value) > 12:
        out.append((prefix, f"[{len(value)} values]"))
    else:
        out.append((prefix, value if not isinstance(value, float) else f"{value:.6g}"))


def write_calibration_report(cal: RigCalibration, path) -> tuple[pathlib.Path, pathlib.Path]:
    """Write ``<path>.json`` and ``<path>.html`` (self-contained) of a calibration's diagnostics.

    The JSON holds ``cameras`` (name -> model, image size, centre mm), ``refraction`` and
    ``report`` (the runner's diagnostics: RMS px per camera, dots used, ...). Returns both paths.
    """
    import html

    base = pathlib.Path(path)
    cams = {
        name: {
            "model": type(c).__name__,
            "image_size_px": list(c.image_size),
            "center_mm": [float(v) for v in np.asarray(c.center)],
        }
        for name, c in cal.cameras.items()
    }
    doc = {
        "cameras": cams,
        "refraction": cal.refraction,
        "world_frame": cal.world_frame,
        "report": {k: v for k, v in (cal.report or {}).items() if k != "dots"},
    }
    js = base.with_suffix(".json")
    with atomic_path(js, suffix=".json") as tmp:
        tmp.write_text(json.dumps(doc, indent=1, default=_jsonable) + "\n")
    sections = []
    per_cam = per_camera_diagnostics(cal.report, cal.cameras)
    if any(per_cam.values()):
        keys = sorted({k for v in per_cam.values() for k in v})
        head = "".join(f"<th>{html.escape(k)}</th>" for k in ["camera", *keys])
        rows = "".join(
            "<tr>"
            + f"<td>{html.escape(n)}</td>"
            + "".join(f"<td>{html.escape(_cell(v.get(k)))}</td>" for k in keys)
            + "</tr>"
            for n, v in per_cam.items()
        )
        sections.append(f"<h2>cameras</h2><table><tr>{head}</tr>{rows}</table>")
    fig = _residual_figure(cal)
    if fig:
        sections.append(
            "<h2>dot reprojection residuals</h2><figure><img alt='residuals' "
            f"src='data:image/png;base64,{fig}'><figcaption>each calibration dot "
            "coloured by its reprojection error (px); arrows x 200</figcaption>"
            "</figure>"
        )
    for title, value in (
        ("camera models", cams),
        ("refraction / mirror model", cal.refraction),
        ("diagnostics", doc["report"]),
    ):
        items: list = []
        _flat("", value or {}, items)
        body = "".join(
            f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_cell(v))}</td></tr>"
            for k, v in items
        )
        sections.append(f"<h2>{html.escape(title)}</h2><table>{body}</table>")
    page = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>panodic "
        "calibration report</title><style>body{font-family:sans-serif;margin:1.5em}"
        "table{border-collapse:collapse;margin-bottom:1em}td,th{border:1px solid #ccc;"
        "padding:3px 8px}</style></head><body><h1>panodic calibration report</h1>"
        + "".join(sections)
        + "</body></html>\n"
    )
    page_path = base.with_suffix(".html")
    with atomic_path(page_path, suffix=".html") as tmp:
        tmp.write_text(page, encoding="utf-8")
    return js, page_path


def per_camera_diagnostics(report: dict, names) -> dict:
    """Per-camera scalar diagnostics gathered from a calibration report: ``{camera: {key:
    value}}`` from every entry keyed by camera name (``report["cameras"]``, or e.g.
    ``report["poses"]`` / ``report["intrinsics"]["cameras"]`` as ``"poses.rms_px"``)."""
    names = list(names)
    out = {n: {} for n in names}
    for key, val in (report or {}).items():
        if not isinstance(val, dict):
            continue
        sub = val["cameras"] if isinstance(val.get("cameras"), dict) else val
        if not set(names) & set(sub):
            continue
        for n in names:
            for k, v in (sub.get(n) or {}).items():
                if v is None or isinstance(v, (bool, int, float, str)):
                    out[n][k if key == "cameras" else f"{key}.{k}"] = v
    return out


def _residual_figure(cal: RigCalibration) -> str:
    """Base64 PNG of the calibration dots' reprojection residuals per camera ("" when the report
    has no ``dots`` = {camera: {"xy_px", "points_mm"}})."""
    import base64
    import io

    dots = (cal.report or {}).get("dots") or {}
    names = [n for n in cal.cameras if n in dots and len(dots[n].get("xy_px", []))]
    if not names:
        return ""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.0), squeeze=False)
    for ax, n in zip(axes[0], names, strict=True):
        xy = np.asarray(dots[n]["xy_px"], float).reshape(-1, 2)
        proj, ok = cal.cameras[n].project(np.asarray(dots[n]["points_mm"], float).reshape(-1, 3))
        r = np.where(ok[:, None], proj - xy, np.nan)
        mag = np.linalg.norm(r, axis=1)
        sc = ax.scatter(xy[:, 0], xy[:, 1], c=mag, s=8, cmap="viridis")
        ax.quiver(
            xy[:, 0],
            xy[:, 1],
            r[:, 0],
            -r[:, 1],
            angles="xy",
            scale_units="xy",
            scale=1 / 200.0,
            width=0.004,
        )
        w, h = cal.cameras[n].image_size
        ax.set(
            xlim=(0, w),
            ylim=(h, 0),
            aspect="equal",
            title=f"{n}: RMS {np.sqrt(np.nanmean(mag**2)):.3f} px",
        )
        ax.tick_params(labelsize=7)
        fig.colorbar(sc, ax=ax, shrink=0.7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _cell(v) -> str:
    """A table cell: numbers to 6 significant digits (lists too), None as "—" (not set)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_cell(x) for x in v) + "]"
    return str(v)


def _jsonable(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


def _config_for_calibration(path) -> Config:
    """The validated configuration; ``calibration.file`` need not exist yet (it is the output)."""
    return load_config(path, check_calibration_file=False)


def calibrate_config(path, *, out=None, progress=None):
    """Calibrate the configured rig: ``(RigCalibration, calibration_path, report_path)``.

    Writes the calibration (``out``; default ``calibration.file`` when the configuration names
    one, else ``<output.directory>/calibration.json``; atomically;
    stamped with the inputs hash so a later ``panodic run`` of the same configuration reuses it)
    and the report (``<calibration stem>_report.html`` + ``.json`` next to it).
    """
    from panodic.rigs import rig_type

    cfg = _config_for_calibration(path)
    cls = rig_type(cfg["rig"]["type"]).runner_class()
    if out:
        target = pathlib.Path(out)
    elif cfg["calibration"]["file"]:
        target = cfg.resolve(cfg["calibration"]["file"])
    else:
        target = cfg.resolve(cfg["output"]["directory"]) / CALIBRATION_NAME
    try:  # fail before the work when the file cannot be written
        target.parent.mkdir(parents=True, exist_ok=True)
        if not os.access(target.parent, os.W_OK):
            raise PermissionError(13, "Permission denied")
    except OSError as exc:
        raise ConfigError(
            f"cannot write the calibration file {target}: {exc.strerror}; choose "
            "a writable place with --out"
        ) from None
    # one panodic at a time writes in a folder (a `panodic run` there, or another calibration)
    key = "--out" if out else "calibration.file" if cfg["calibration"]["file"] else ""
    subject = f"the folder {target.parent} of {key} {target}" if key else None
    with output_lock(target.parent, key=key or "output.directory", subject=subject):
        snapshot = FileSnapshot(calibration_inputs(cfg, cls))  # before the calibration reads
        cal = _stamped(cls.calibrate(cfg, progress=progress),
                       calibration_key(cfg, cls, snapshot), cfg)
        _check_inputs_unchanged(snapshot, target)
        try:
            _save_calibration(target, cal)
        except PanodicError as exc:
            raise ConfigError(f"calibration file {target}: {exc}") from None
        cal = load_rig_calibration(target)
        _, report = write_calibration_report(cal, target.with_name(target.stem + "_report"))
    return cal, target, report
