"""Camera files: versioned JSON for :class:`Camera` and :class:`DLTCamera`.

A file looks like::

    {"format": "panodic-camera", "version": 1,
     "units": {"length": "mm", "image": "px"},
     "camera": {"model": "pinhole-brown", "K": [[...]], "dist": [...], "R": [[...]], "t": [...],
                "image_size": [w, h], "name": "cam0"}}

or, for a DLT camera, ``"camera": {"model": "dlt", "P": [[...]], "L": [...], ...}``. Poses are
``cam_from_world``. :func:`camera_to_document` / :func:`camera_from_document` give the same
structure as a dict so that rig and calibration files can embed cameras.
"""

from __future__ import annotations

import json
import os
from typing import Union

from panodic.camera.dlt import DLTCamera
from panodic.camera.pinhole import Camera
from panodic.errors import CalibrationError, PanodicError

__all__ = [
    "FORMAT",
    "VERSION",
    "UNITS",
    "save_camera_json",
    "load_camera_json",
    "camera_to_document",
    "camera_from_document",
    "camera_from_dict",
]

FORMAT = "panodic-camera"
VERSION = 1
UNITS = {"length": "mm", "image": "px"}

AnyCamera = Union[Camera, DLTCamera]
_MODELS = {"pinhole-brown": Camera, "dlt": DLTCamera}


def camera_from_dict(data: dict) -> AnyCamera:
    """Build a Camera or DLTCamera from its ``to_dict()`` form (dispatch on ``"model"``)."""
    if not isinstance(data, dict):
        raise CalibrationError(
            f"a camera description must be a JSON object; got {type(data).__name__}"
        )
    model = data.get("model")
    if model not in _MODELS:
        raise CalibrationError(f"unknown camera model {model!r}; expected one of {sorted(_MODELS)}")
    try:
        return _MODELS[model].from_dict(data)
    except PanodicError as exc:
        raise CalibrationError(f"invalid {model} camera description: {exc}") from exc


def camera_to_document(cam: AnyCamera) -> dict:
    """The versioned JSON document (a dict) of one camera."""
    if not hasattr(cam, "to_dict"):
        raise CalibrationError(f"cannot save a {type(cam).__name__}: expected Camera or DLTCamera")
    return {"format": FORMAT, "version": VERSION, "units": dict(UNITS), "camera": cam.to_dict()}


def camera_from_document(doc: dict, source: str = "camera document") -> AnyCamera:
    """Inverse of :func:`camera_to_document`; checks format, version and units."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CalibrationError(
            f'{source} is not a panodic camera file (missing "format": "{FORMAT}")'
        )
    version = doc.get("version")
    if not isinstance(version, int) or version < 1 or version > VERSION:
        raise CalibrationError(
            f"{source} has version {version!r}; this panodic reads versions 1..{VERSION} "
            "(upgrade panodic to read newer files)"
        )
    units = doc.get("units", UNITS)
    if units != UNITS:
        raise CalibrationError(f"{source} uses units {units}; panodic expects {UNITS}")
    if "camera" not in doc:
        raise CalibrationError(f'{source} has no "camera" member')
    return camera_from_dict(doc["camera"])


def save_camera_json(path: Union[str, os.PathLike], cam: AnyCamera) -> None:
    """Write ``cam`` to ``path`` as a versioned JSON camera file (floats written exactly)."""
    doc = camera_to_document(cam)
    text = json.dumps(doc, indent=2, allow_nan=False)
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    except OSError as exc:
        raise CalibrationError(f"cannot write camera file {path}: {exc.strerror}") from exc


def load_camera_json(path: Union[str, os.PathLike]) -> AnyCamera:
    """Read a camera file written by :func:`save_camera_json`."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except FileNotFoundError:
        raise CalibrationError(f"camera file not found: {path}") from None
    except OSError as exc:
        raise CalibrationError(f"cannot read camera file {path}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise CalibrationError(f"camera file {path} is not valid JSON: {exc}") from exc
    return camera_from_document(doc, source=str(path))
