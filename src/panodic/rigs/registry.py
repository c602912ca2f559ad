"""The rig registry: every rig type panodic measures, in one list (:data:`REGISTRY`).

Nothing outside :mod:`panodic.rigs` branches on a rig's kind: the configuration schema, the
templates, ``panodic run`` / ``panodic calibrate rig`` (the runner), ``panodic synth`` and the twin
(the scene) all ask the registry. ``tests/rigs/test_registry.py`` runs every registered rig
through the same contract (as COLMAP's camera-model registry has one test for every model).

How to add a rig (its own files plus one line here):

1. ``rigs/<name>.py``: the geometry, a frozen dataclass implementing
   :class:`~panodic.rigs.rig_type.Rig` (``kind = "<name>"``, ``n_cameras``, ``views_exclusive``,
   ``cameras()``, ``views(wrap)``, ``check_sample``, ``scaled``, ``to_dict`` / ``from_dict``,
   ``default_place(k)`` and ``placements``: the cameras as described); its description, the
   ``[rig]`` tables a lab writes (a :class:`~panodic.rigs.description.RigDescription` subclass:
   one field per quantity with its unit, default, range and words; ``rig(names)`` -> geometry,
   ``describe(rig, names)`` its inverse; checks across its keys name them); and at its end
   ``RIG_TYPE = RigType(...)`` (:class:`~panodic.rigs.rig_type.RigType`: geometry, description,
   its runner and scene by dotted path, camera count, calibration methods, the [calibration] keys
   and example values of its template).
2. ``pipelines/run_<name>.py``: the runner (:class:`panodic.pipelines.run.Runner`):
   ``calibrate(cfg)`` from the configured calibration images, ``__init__(cfg, calibration)``
   (picklable), ``reference``, ``measure(state) -> StateMeasurement`` (one state from its own
   images) and ``assemble(measured) -> SurfaceResults`` (through
   :func:`panodic.pipelines.surface_results.surface_results`), plus
   ``dataset_config(rig, ...)`` (the key values of a ``panodic synth`` data set's
   configuration).
3. ``synth/scene_<name>.py``: the twin scene (:class:`panodic.synth.scenes.RigScene`): its
   samples, the views sample and calibration images are rendered through, its fixtures and its
   calibration targets.
4. One line: add ``<name>.RIG_TYPE`` to :data:`REGISTRY` below.

Keys describing the rig (what a lab knows of it) go into its description (``[rig]`` is
validated by the model of its ``rig.type``). Other configuration keys only this rig has are its
own: a :class:`~panodic.rigs.rig_type.RigKeys` subclass in ``rigs/<name>.py``, named by
``RigType.config_keys`` (the schema merges them into their section for this rig type only;
``rigs/stereo.py``'s target keys are an example). Keys every rig shares go into
:mod:`panodic.io.config_schema` (see its recipe).
"""

from __future__ import annotations

from panodic.errors import ConfigError
from panodic.rigs import biprism, conical, stereo, surround
from panodic.rigs.rig_type import RigType

__all__ = ["REGISTRY", "rig_type", "rig_names", "rig_from_dict"]

#: Every rig type, in the order help texts list them.
REGISTRY: tuple[RigType, ...] = (conical.RIG_TYPE, biprism.RIG_TYPE, surround.RIG_TYPE,
                               stereo.RIG_TYPE)

_BY_NAME = {t.name: t for t in REGISTRY}


def rig_names() -> tuple[str, ...]:
    """The rig types panodic knows (``rig.type`` of a configuration)."""
    return tuple(_BY_NAME)


def rig_type(name: str) -> RigType:
    """The registry entry of rig type ``name``; ConfigError naming the known ones."""
    try:
        return _BY_NAME[name]
    except (KeyError, TypeError):
        raise ConfigError(f"rig type must be one of {', '.join(_BY_NAME)}; got {name!r}") from None


def rig_from_dict(d: dict):
    """Rebuild a rig from its ``to_dict()`` (e.g. the "rig" entry of a data set's twin.json)."""
    if not isinstance(d, dict):
        raise ConfigError(f"a rig description is a JSON object; got {type(d).__name__}")
    return rig_type(d.get("kind")).geometry.from_dict(d)
