"""The ``panodic run`` configuration a ``panodic synth`` data set ships with.

The rig's template (``panodic config --template RIG``) with the data set's rig described in its
``[rig]`` tables (the nominal rig, as a lab would type it: no other rig file), its images,
cameras and states, and the values its runner gives for such a data set
(``Runner.dataset_config``: the calibration images it holds, the sample extent, matching sizes
for the rig's scale).
"""

from __future__ import annotations

import json
import pathlib

from panodic.io.config import load_config
from panodic.io.config_templates import set_key, template
from panodic.rigs import rig_type
from panodic.synth.dataset import TWIN_RECORD
from panodic.synth.scenes import scene_of

__all__ = ["dataset_config_text", "write_dataset_config"]


def dataset_config_text(rig, states, sample_extent=None, *, calibration_meta=(),
                        overrides=None) -> str:
    """The configuration text of a data set of ``rig`` with ``states``.

    ``sample_extent``: (radius_mm, z_low_mm, z_high_mm) of the sample; ``calibration_meta``:
    twin.json's "calibration" list (the calibration images the twin rendered); ``overrides``:
    further ``key -> TOML text`` values (``key`` as :func:`panodic.io.config_templates.set_key`
    takes it).
    """
    cams = ", ".join(f'"cam{k + 1}"' for k in range(rig.n_cameras))
    values = {"images.pattern": '"images/{state}/{camera}.tif"', "images.cameras": f"[{cams}]",
              "images.states": "[" + ", ".join(f'"{s}"' for s in states) + "]",
              "images.reference_state": f'"{states[0]}"'}
    spec = rig_type(rig.kind)
    values |= spec.runner_class().dataset_config(rig, list(states), sample_extent,
                                                 list(calibration_meta))
    values |= dict(overrides or {})
    names = [f"cam{k + 1}" for k in range(rig.n_cameras)]
    text = template(rig.kind, spec.describe(scene_of(rig).described(rig), names))
    for key, value in values.items():
        text = set_key(text, key, value)
    return text


def write_dataset_config(rig, out_dir, states, sample_extent=None, *, path=None,
                         overrides=None) -> pathlib.Path:
    """Write (and validate) the configuration of the data set in ``out_dir`` (its twin.json's
    calibration list is read there); returns its path (default ``<out_dir>/panodic.toml``)."""
    out_dir = pathlib.Path(out_dir)
    desc = out_dir / TWIN_RECORD
    meta = json.loads(desc.read_text()).get("calibration", []) if desc.is_file() else []
    target = pathlib.Path(path) if path else out_dir / "panodic.toml"
    target.write_text(dataset_config_text(rig, states, sample_extent, calibration_meta=meta,
                                          overrides=overrides))
    load_config(target)  # the written file is valid
    return target
