"""What a rig type declares to the registry (:mod:`panodic.rigs.registry`): :class:`RigType`.

A rig type is the geometry class of :mod:`panodic.rigs` plus what the other layers need to know
about it, named here once: its runner (``panodic run``: calibration and measurement), its scene
in the digital twin (samples, calibration targets, the views images are rendered through), the
configuration rules that depend on the rig, and its configuration template. The runner and the
scene live in higher layers (``pipelines``, ``synth``) and are named by dotted path
``"module:attribute"``, imported on first use, so this layer imports neither.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Protocol

from pydantic import BaseModel, ConfigDict

from panodic.errors import ConfigError

__all__ = ["Rig", "RigKeys", "RigType", "load_object"]


class RigKeys(BaseModel):
    """Configuration keys a rig type adds to one section (:attr:`RigType.config_keys`).

    A subclass declares them as pydantic fields, each with its type (the unit in its name), its
    default, its range or rule and a ``description`` (the template's comment), exactly as the
    schema's own sections do (:mod:`panodic.io.config_schema`); the schema merges them into the
    section for configurations of that rig type only (other rigs reject them as unknown keys).
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class Rig(Protocol):
    """The geometry object of a rig type (a frozen dataclass with the paper's defaults)."""

    kind: str  # the rig type's name
    n_cameras: int
    views_exclusive: bool  # at most one of a camera's views is valid at any pixel

    def cameras(self) -> list: ...  # the real cameras (Camera), in order

    def views(self, wrap=None) -> list[tuple]: ...  # per camera, the views that see the sample

    def check_sample(self, points, name: str = "sample") -> None: ...

    def scaled(self, factor: float) -> Rig: ...  # the same field of view, factor x the pixels

    def to_dict(self) -> dict: ...  # JSON form, with "kind"

    @classmethod
    def from_dict(cls, d: dict) -> Rig: ...


def load_object(spec: str, what: str):
    """The object a ``"module:attribute"`` path names (imported now); ConfigError naming
    ``what`` when the module or the attribute is missing."""
    module, _, name = spec.partition(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and module.startswith(exc.name):
            raise ConfigError(f"{what}: {module} is missing from this panodic") from None
        raise
    obj = getattr(mod, name, None)
    if obj is None:
        raise ConfigError(f"{what}: {module} has no {name}")
    return obj


@dataclass(frozen=True)
class RigType:
    """One rig type of the registry.

    name : str
        ``rig.type`` in a configuration, ``kind`` of the geometry, ``panodic synth NAME``.
    geometry : type
        The :class:`Rig` class (``from_dict`` rebuilds its ``to_dict``).
    description : type
        The model of the rig's ``[rig]`` tables (a
        :class:`~panodic.rigs.description.RigDescription` subclass: every quantity a lab knows
        about the rig, with its unit, default and range; ``rig()`` builds the geometry,
        ``describe(rig)`` writes it).
    runner : str
        ``"module:Class"`` of its ``panodic run`` runner (:class:`panodic.pipelines.run.Runner`).
    scene : str
        ``"module:object"`` of its twin scene (:class:`panodic.synth.scenes.RigScene`).
    summary : str
        One line for help texts.
    views_per_camera : int
        Views of one camera's image (the biprism's two halves: 2).
    n_cameras : int or None
        The fixed camera count (``images.cameras`` must list that many), None for any.
    calibration_methods : tuple of str
        The ``calibration.method`` values the rig accepts (empty: the key is not used).
    template_calibration_keys : tuple of str
        The [calibration] keys its template shows (every other section shows all its keys).
    template_values : dict
        ``"section.key" -> value`` its template shows where the schema's default is not the
        example; ``template_notes``: ``"section.key" -> comment`` replacing the description.
    config_keys : dict
        ``section -> RigKeys subclass``: the rig's own configuration keys (list those of
        [calibration] in ``template_calibration_keys`` to show them in the template).
    """

    name: str
    geometry: type
    description: type
    runner: str
    scene: str
    summary: str
    views_per_camera: int = 1
    n_cameras: int | None = None
    calibration_methods: tuple[str, ...] = ()
    template_calibration_keys: tuple[str, ...] = ("file",)
    template_values: dict = field(default_factory=dict)
    template_notes: dict = field(default_factory=dict)
    config_keys: dict = field(default_factory=dict)

    def describe(self, rig, names=None):
        """The ``[rig]`` description of geometry ``rig`` (camera names ``names``)."""
        return self.description.describe(rig, names).model_copy(update={"type": self.name})

    def runner_class(self) -> type:
        """The runner class (imported on first use)."""
        return load_object(self.runner, f"rig.type {self.name!r}: its runner")

    def scene_object(self):
        """The twin scene (imported on first use)."""
        return load_object(self.scene, f"rig {self.name!r}: its twin scene")

    def config_problem(self, cameras: list, method: str, method_given: bool) -> str | None:
        """What is wrong with a configuration for this rig (camera count, calibration method),
        in words naming the keys; None when nothing."""
        if self.n_cameras is not None and len(cameras) != self.n_cameras:
            return (f"images.cameras: the {self.name} rig has {self.n_cameras} cameras; got "
                    f"{len(cameras)}")
        if self.calibration_methods and method not in self.calibration_methods:
            return (f"calibration.method must be one of {', '.join(self.calibration_methods)} "
                    f"for the {self.name} rig; got {method!r}"
                    + ("" if method_given else " (the default: set calibration.method)"))
        return None
