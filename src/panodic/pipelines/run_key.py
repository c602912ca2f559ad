"""What a stored state of ``panodic run`` depends on: its run key.

A finished state (``states/<state>.npz``) is reused only when its key is the one this run would
give it. The key is a digest of three parts:

- ``settings``: every configuration section but [output], [run], [loads], [mechanics] and
  [calibration] (of which only ``method`` counts) and the list of states (adding a state
  re-measures nothing), the calibration's cameras and refraction / mirror model (the
  calibration input files count through the calibration they make: a changed input is
  calibrated again, :func:`panodic.pipelines.run_calibration.calibration_key`, and a calibration
  that comes out different re-measures; the rig's description is the [rig] section), the
  content of the ROI mask images (``roi.mask_pattern``), and the code: panodic's source
  fingerprint and the versions of the libraries that compute (numpy, scipy, OpenCV, numba, ...);
- ``reference_images``: the content of the reference state's image of every camera (every state
  is measured against them);
- ``images``: the content of the state's own images.

So changed images re-measure exactly the states they belong to, changed reference images every
state, and any other change every state; :func:`why_remeasured` says which part changed.
Contents are XXH3-128 digests (:mod:`panodic.io.digest`), whatever the files' names, sizes or
modification times.

A key names the content the state was measured from: the run takes a snapshot of its input
files (:func:`run_snapshot`: every state's images and the masks) before it
reads any of them, keys the states with the snapshot's digests, and stores a measured state only
when none of its files changed since (:func:`check_unchanged`, after the state is measured); a
file written, replaced or touched meanwhile stops the run with an :class:`InputError` naming it,
and that state is not stored.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass, field

from panodic.errors import InputError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config
from panodic.io.digest import FileSnapshot, bytes_digest, file_digest
from panodic.pipelines.surface_results import calibration_json

__all__ = ["StateKey", "settings_digest", "state_keys", "why_remeasured", "mask_digests",
           "run_snapshot", "check_unchanged"]

#: the parts of a key, in the order :func:`why_remeasured` names them
PARTS = ("settings", "reference_images", "images")


@dataclass(frozen=True)
class StateKey:
    """The run key of one state: ``key`` (hex) and its ``parts`` (part name -> hex)."""

    key: str
    parts: dict = field(default_factory=dict)


def _code_version() -> dict:
    from panodic._util import code_fingerprint
    from panodic.io.results import software_versions

    versions = dict(software_versions())
    try:
        import numba

        versions["numba"] = numba.__version__
    except ImportError:  # pragma: no cover - numba is a dependency
        versions["numba"] = "absent"
    return {"panodic_source": code_fingerprint(), **versions}


def _mask_files(cfg: Config) -> list[pathlib.Path]:
    """Every file that ``roi.mask_pattern`` matches (any camera)."""
    pattern = cfg["roi"]["mask_pattern"]
    if not pattern or "{camera}" not in pattern:
        return []
    where = cfg.resolve(pattern.format(camera="*"))
    return [p for p in sorted(where.parent.glob(where.name)) if p.is_file()]


def mask_digests(cfg: Config) -> dict[str, str]:
    """Content digest of every file that ``roi.mask_pattern`` matches (any camera), by name."""
    return {p.name: file_digest(p) for p in _mask_files(cfg)}


def settings_digest(cfg: Config, calibration: RigCalibration) -> str:
    """The ``settings`` part of every state's key (see the module docstring)."""
    # [loads] and [mechanics] act on the assembled results, not on a state's measurement
    sections = {k: v for k, v in cfg.sections.items()
                if k not in ("output", "run", "loads", "mechanics")}
    sections["images"] = {k: v for k, v in sections["images"].items() if k != "states"}
    # [calibration] counts through the calibration it gives (below), and its method
    sections["calibration"] = {"method": cfg["calibration"]["method"]}
    cal = json.loads(calibration_json(calibration))
    cal.pop("source", None)
    doc = {  # the rig's description is the [rig] section, part of "config"
        "config": sections,
        "calibration": cal,
        "masks": mask_digests(cfg),
        "code": _code_version(),
    }
    return bytes_digest(json.dumps(doc, sort_keys=True, default=str))


def _images(cfg: Config, state: str) -> list[pathlib.Path]:
    return [cfg.image_path(cam, state) for cam in cfg["images"]["cameras"]]


def _shared_inputs(cfg: Config) -> list[pathlib.Path]:
    """The input files every state is measured with: the ROI masks (the rig's description is
    the configuration's [rig] section)."""
    return list(_mask_files(cfg))


def run_snapshot(cfg: Config, states=None) -> FileSnapshot:
    """The input files of a run as they are before it reads them: the images of every state
    (default: ``images.states``) of every camera and the ROI masks."""
    states = cfg["images"]["states"] if states is None else states
    return FileSnapshot([*(p for s in states for p in _images(cfg, s)), *_shared_inputs(cfg)])


def check_unchanged(snapshot: FileSnapshot, cfg: Config, state: str, reference: str) -> None:
    """Raise :class:`InputError` when a file ``state`` was measured from (its images, the
    reference's, the masks) is not what ``snapshot`` recorded: the result
    is then not the result of the content its key names, and must not be stored."""
    files = [*_images(cfg, state), *_images(cfg, reference), *_shared_inputs(cfg)]
    changed = snapshot.changed(dict.fromkeys(files))
    if changed:
        names = ", ".join(str(p) for p in changed)
        raise InputError(f"{names} changed while state {state!r} was measured, so its result "
                         "would not be the result of the files as they are now; the state was "
                         "not stored (the finished states are kept): run again once the files "
                         "no longer change")


def _images_digest(cfg: Config, state: str, cache: dict, snapshot=None) -> str:
    parts = []
    for cam, path in zip(cfg["images"]["cameras"], _images(cfg, state), strict=True):
        if path not in cache:
            in_snapshot = snapshot is not None and path in snapshot
            cache[path] = snapshot.digest(path) if in_snapshot else file_digest(path)
        parts.append([cam, cache[path]])
    return bytes_digest(json.dumps(parts))


def state_keys(cfg: Config, states, reference: str, settings: str,
               snapshot: FileSnapshot | None = None) -> dict[str, StateKey]:
    """The run key of every state (each image file is read once; with ``snapshot`` its digests,
    those of the files as they were before the run read them)."""
    cache: dict = {}
    ref = _images_digest(cfg, reference, cache, snapshot)
    out = {}
    for s in states:
        parts = {"settings": settings, "reference_images": ref,
                 "images": _images_digest(cfg, s, cache, snapshot)}
        out[s] = StateKey(bytes_digest(json.dumps([parts[p] for p in PARTS])), parts)
    return out


def why_remeasured(stored_parts: dict | None, key: StateKey) -> str:
    """Why a stored state with ``stored_parts`` is not reused under ``key`` (a phrase)."""
    if not stored_parts:
        return "stored without a run key"
    if stored_parts.get("settings") != key.parts["settings"]:
        return "the configuration, calibration, masks or code changed"
    if stored_parts.get("reference_images") != key.parts["reference_images"]:
        return "the reference images changed"
    if stored_parts.get("images") != key.parts["images"]:
        return "its images changed"
    return "its run key changed"
