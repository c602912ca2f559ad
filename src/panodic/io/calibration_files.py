"""Calibration files: panodic's own rig calibration (JSON) and imports from other DIC tools.

- panodic rig calibration, JSON (:func:`save_rig_calibration`, :func:`load_rig_calibration`)::

    {"format": "panodic-rig-calibration", "version": 1,
     "units": {"length": "mm", "image": "px", "angle": "rad"},
     "world_frame": "target frame: origin ..., z along the sample axis",
     "cameras": [<Camera.to_dict() or DLTCamera.to_dict()>, ...],
     "refraction": null | {"model": "flat-layers", ...},   # free-form, units as above
     "report": {...}}                                       # free-form diagnostics

  Poses are ``cam_from_world``. A single-camera ``panodic-camera`` file (camera/io.py) loads too.
- Files of other tools (OpenCV FileStorage, DICe, VIC-3D, MultiDIC):
  :mod:`panodic.io.calibration_formats`.

:func:`load_calibration` dispatches on the file content. Every error names the file.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field

import numpy as np

from panodic.camera.io import FORMAT as CAMERA_FORMAT
from panodic.camera.io import camera_from_dict, camera_from_document
from panodic.errors import CalibrationError, PanodicError

__all__ = [
    "RIG_FORMAT",
    "RIG_VERSION",
    "RigCalibration",
    "save_rig_calibration",
    "load_rig_calibration",
    "load_calibration",
    "fail",
    "read_text",
    "unique_names",
]

RIG_FORMAT = "panodic-rig-calibration"
RIG_VERSION = 1
RIG_UNITS = {"length": "mm", "image": "px", "angle": "rad"}


@dataclass(frozen=True, eq=False)
class RigCalibration:
    """Cameras of one rig in one world frame (+ optional refraction parameters).

    Attributes
    ----------
    cameras : dict name -> Camera | DLTCamera (insertion ordered)
    refraction : dict or None
        Bath / interface parameters (mm, rad, indices), free-form.
    world_frame : str
        How the world frame is defined.
    report : dict
        Calibration diagnostics (RMS, views...).
    source : str
        Where it was read from ("" when built in memory).
    """

    cameras: dict
    refraction: dict | None = None
    world_frame: str = ""
    report: dict = field(default_factory=dict)
    source: str = ""


def fail(path, what: str) -> CalibrationError:
    """A CalibrationError that names the file."""
    return CalibrationError(f"calibration file {os.fspath(path)!r}: {what}")


def read_text(path) -> str:
    """A calibration file's text; a missing or unreadable file raises CalibrationError."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            return fh.read()
    except FileNotFoundError:
        raise CalibrationError(f"calibration file not found: {os.fspath(path)!r}") from None
    except OSError as exc:
        raise CalibrationError(
            f"cannot read calibration file {os.fspath(path)!r}: {exc.strerror}"
        ) from None


def unique_names(cams: list) -> dict:
    """{name: camera} with distinct names (unnamed -> cam<k>, repeats get _<k>)."""
    out = {}
    for k, cam in enumerate(cams):
        name = cam.name or f"cam{k}"
        if name in out:
            name = f"{name}_{k}"
        out[name] = cam
    return out


# ------------------------------------------------------------------------------ panodic JSON
def save_rig_calibration(path, rig: RigCalibration) -> None:
    """Write ``rig`` as a versioned panodic rig calibration JSON file."""
    doc = {
        "format": RIG_FORMAT,
        "version": RIG_VERSION,
        "units": dict(RIG_UNITS),
        "world_frame": rig.world_frame,
        "cameras": [dict(cam.to_dict(), name=name) for name, cam in rig.cameras.items()],
        "refraction": rig.refraction,
        "report": rig.report,
    }
    try:
        text = json.dumps(doc, indent=2, allow_nan=False, default=_json_default)
    except ValueError as exc:
        raise fail(path, f"cannot be written: {exc} (NaN or infinite values)") from None
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    except OSError as exc:
        raise fail(path, f"cannot be written: {exc.strerror}") from None


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def load_rig_calibration(path) -> RigCalibration:
    """Read a panodic rig calibration (or single-camera) JSON file."""
    try:
        doc = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise fail(path, f"is not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise fail(path, "must hold a JSON object")
    if doc.get("format") == CAMERA_FORMAT:
        try:
            cam = camera_from_document(doc, source=os.fspath(path))
        except PanodicError as exc:
            raise fail(path, str(exc)) from None
        return RigCalibration(unique_names([cam]), source=os.fspath(path))
    if doc.get("format") != RIG_FORMAT:
        raise fail(
            path,
            f'is not a panodic calibration (expected "format": "{RIG_FORMAT}" or '
            f'"{CAMERA_FORMAT}"; got {doc.get("format")!r})',
        )
    version = doc.get("version")
    if not isinstance(version, int) or not 1 <= version <= RIG_VERSION:
        raise fail(
            path, f"has version {version!r}; this panodic reads 1..{RIG_VERSION} (upgrade panodic)"
        )
    units = doc.get("units", RIG_UNITS)
    if units != RIG_UNITS:
        raise fail(path, f"uses units {units}; panodic expects {RIG_UNITS}")
    cams = doc.get("cameras")
    if not isinstance(cams, list) or not cams:
        raise fail(path, 'needs a non-empty "cameras" list')
    try:
        cameras = unique_names([camera_from_dict(c) for c in cams])
    except PanodicError as exc:
        raise fail(path, str(exc)) from None
    return RigCalibration(
        cameras,
        doc.get("refraction"),
        doc.get("world_frame", ""),
        doc.get("report") or {},
        os.fspath(path),
    )


# ------------------------------------------------------------------------------ dispatch
def load_calibration(path) -> RigCalibration:
    """Read any supported calibration file, recognised by its content.

    JSON -> panodic; ``DICe_xml_camera_system_file`` -> DICe; ``opencv_storage`` / ``%YAML`` ->
    OpenCV; ``INTRINSICS`` + ``ORIENTATION`` -> VIC-3D; 11 numbers -> MultiDIC DLT.
    """
    from panodic.io import calibration_formats as fmt  # (it builds on this module)

    text = read_text(path)
    head = text.lstrip()[:4000]
    if head.startswith("{"):
        return load_rig_calibration(path)
    if "DICe_xml_camera_system_file" in head:
        return fmt.read_dice_xml(path)
    if head.startswith("%YAML") or "opencv_storage" in head or "opencv-matrix" in text:
        return fmt.read_opencv_storage(path)
    if re.search(r"<INTRINSICS", text, re.I) and re.search(r"<ORIENTATION", text, re.I):
        return fmt.read_vic3d_xml(path)
    if len(fmt.numbers("\n".join(ln.split("#", 1)[0] for ln in text.splitlines()))) == 11:
        cam = fmt.read_multidic_dlt(path)
        return RigCalibration({cam.name: cam}, source=os.fspath(path))
    raise fail(
        path,
        "has an unknown format; supported: panodic JSON, OpenCV FileStorage YAML/XML, "
        "DICe camera-system XML, VIC-3D cal.xml, MultiDIC DLT_cam*_params.txt",
    )
