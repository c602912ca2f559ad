"""The rig description a lab writes: the ``[rig]`` tables of a configuration (pydantic models).

Every quantity a lab knows about its rig is a key with its unit in its name, its default (the
paper's rig) and its range. The shared tables are here; each rig type adds its own in its module
(``rigs/<name>.py``: a :class:`RigDescription` subclass, named by its registry entry)::

    [rig]                          type, sample_radius_mm, sample_z_range_mm (this module)
    [rig.lens]                     every camera's sensor and lens (:class:`LensDescription`)
    [rig.cameras.NAME]             one table per camera of images.cameras: nominal position,
                                   aim point and image-up direction, or "unknown" (a camera
                                   without a table: all unknown); a lens key here overrides
                                   [rig.lens] for that camera
    [rig.bath] / [rig.cone] ...    the rig type's own tables

``panodic config --template RIG`` writes the description commented, ``panodic synth`` writes a
data set's rig in the same form, :meth:`RigDescription.rig` builds the geometry the calibration
and the measurement use (:mod:`panodic.rigs`), and :meth:`RigDescription.describe` is its
inverse. A description with a wrong value is refused with a message naming its key
(``rig.bath.wall_thickness_mm``) before any work.

Positions are nominal: they start the calibration (which camera sees which face of a target,
where the dot band images) and draw the rig (``panodic rig check``); the calibration measures
the real poses. An ``"unknown"`` position is assumed at the rig's default place for that camera
(``Rig.default_place``), and ``panodic rig check`` says so.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from panodic.rigs._common import CameraPlacement, Lens  # noqa: F401 (Lens: annotations)

__all__ = ["Described", "LensDescription", "CameraDescription", "RigDescription", "UNKNOWN",
           "vector_or_unknown", "finite_vector", "ring_layout", "describe_cameras", "mean_or"]

#: The word a lab writes for a position it does not know.
UNKNOWN = "unknown"


class Described(BaseModel):
    """A table of the description: unknown keys are errors, values are not coerced."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def finite_vector(v, n: int, what: str) -> list[float]:
    """``v`` as ``n`` finite floats; ValueError in words (``what``: "[x, y, z] in mm")."""
    if not isinstance(v, list) or len(v) != n or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in v):
        raise ValueError(f"must be {what} ({n} finite numbers)")
    return [float(x) for x in v]


def vector_or_unknown(v, what: str = "[x, y, z] in mm"):
    """A 3-vector, or the word ``"unknown"``; ValueError in words."""
    if v == UNKNOWN:
        return v
    if isinstance(v, str):
        raise ValueError(f'must be {what} or "{UNKNOWN}"')
    try:
        return finite_vector(v, 3, what)
    except ValueError:
        raise ValueError(f'must be {what} or "{UNKNOWN}"') from None


def _image_size(v):
    if not (isinstance(v, list) and len(v) == 2 and all(
            isinstance(x, int) and not isinstance(x, bool) and x >= 8 for x in v)):
        raise ValueError("must be [width, height] in pixels (two integers >= 8)")
    return v


class LensDescription(Described):
    """[rig.lens]: the sensor and lens of every camera (a camera's own table may override)."""

    image_size_px: list[int] = Field([3264, 2448], description="[width, height] of the "
                                     "camera's images")
    pixel_pitch_mm: float = Field(0.0014, gt=0.0, description="sensor pixel pitch (1.4 um = "
                                  "0.0014 mm); sensor size = image size x pitch")
    focal_length_mm: float = Field(8.0, gt=0.0, description="lens focal length")
    f_number: float = Field(8.0, gt=0.0, description="lens aperture (depth of field)")
    distortion: list[float] = Field([0.0, 0.0, 0.0, 0.0, 0.0], description="OpenCV k1, k2, "
                                    "p1, p2, k3 (zeros: none known)")

    @field_validator("image_size_px", mode="before")
    @classmethod
    def _size(cls, v):
        return _image_size(v)

    @field_validator("distortion", mode="before")
    @classmethod
    def _dist(cls, v):
        return finite_vector(v, 5, "[k1, k2, p1, p2, k3]")

    def lens(self) -> Lens:
        return Lens(self.focal_length_mm, self.pixel_pitch_mm, tuple(self.image_size_px),
                    tuple(self.distortion), self.f_number)

    @classmethod
    def of(cls, lens: Lens) -> LensDescription:
        return cls(image_size_px=[int(v) for v in lens.image_size],
                   pixel_pitch_mm=float(lens.pixel_pitch_mm),
                   focal_length_mm=float(lens.focal_length_mm), f_number=float(lens.f_number),
                   distortion=[float(v) for v in lens.dist])


class CameraDescription(Described):
    """[rig.cameras.NAME]: where one camera is (world frame of the rig type) and, optionally,
    its own lens keys."""

    position_mm: list[float] | str = Field(
        UNKNOWN, description='nominal centre of projection [x, y, z], or "unknown" (assumed at '
        "the rig's default place for this camera)")
    aim_mm: list[float] | str = Field(
        UNKNOWN, description='a point on the optical axis [x, y, z], or "unknown" (the rig\'s '
        "default aim point)")
    up: list[float] = Field([0.0, 0.0, 1.0], description="world direction that appears upward "
                            "in the image")
    image_size_px: list[int] | None = Field(None, description="this camera's own [rig.lens] "
                                            "keys (default: [rig.lens])")
    pixel_pitch_mm: float | None = Field(None, gt=0.0, description="")
    focal_length_mm: float | None = Field(None, gt=0.0, description="")
    f_number: float | None = Field(None, gt=0.0, description="")
    distortion: list[float] | None = Field(None, description="")

    @field_validator("position_mm", "aim_mm", mode="before")
    @classmethod
    def _where(cls, v):
        return vector_or_unknown(v)

    @field_validator("up", mode="before")
    @classmethod
    def _up(cls, v):
        u = finite_vector(v, 3, "a direction [x, y, z]")
        if not np.linalg.norm(u) > 0:
            raise ValueError("must not be the zero vector")
        return u

    @field_validator("image_size_px", mode="before")
    @classmethod
    def _size(cls, v):
        return v if v is None else _image_size(v)

    @field_validator("distortion", mode="before")
    @classmethod
    def _dist(cls, v):
        return v if v is None else finite_vector(v, 5, "[k1, k2, p1, p2, k3]")

    def lens_of(self, shared: LensDescription) -> Lens:
        """This camera's lens: its own keys, else the shared [rig.lens]."""
        keys = {k: getattr(self, k) for k in LensDescription.model_fields
                if getattr(self, k) is not None}
        return shared.model_copy(update=keys).lens() if keys else shared.lens()

    def placement(self, name: str, shared: LensDescription, offset=(0.0, 0.0, 0.0),
                  mirrored: bool = False) -> CameraPlacement:
        """The geometry's form; ``offset`` is subtracted from the position and aim point."""
        o = np.asarray(offset, float)
        pos = None if self.position_mm == UNKNOWN else tuple(np.asarray(self.position_mm) - o)
        aim = None if self.aim_mm == UNKNOWN else tuple(np.asarray(self.aim_mm) - o)
        return CameraPlacement(name, self.lens_of(shared), pos, aim, tuple(self.up), mirrored)


class RigDescription(Described):
    """[rig]: the rig type and the sample; subclasses add the rig's own tables.

    Subclasses implement :meth:`rig` (description -> geometry) and :meth:`describe` (geometry
    -> description) and may check their own keys in a ``model_validator`` whose messages name
    the keys (``rig.bath.wall_thickness_mm``)."""

    #: the model of one [rig.cameras.NAME] table (a rig type may extend it)
    camera_model: ClassVar[type] = CameraDescription

    type: str = Field(description="the rig (a name of panodic.rigs.REGISTRY)")
    sample_radius_mm: float = Field(0.0, ge=0.0, description="nominal sample radius (0 = "
                                    "unknown)")
    sample_z_range_mm: list[float] = Field(
        [], description="[low, high] measured extent along the axis (the ligatures)")
    lens: LensDescription = Field(LensDescription(), description="every camera's sensor and "
                                  "lens")
    cameras: dict[str, CameraDescription] = Field(
        {}, description="one per camera of images.cameras, named after it (none: all "
        "unknown)")

    @field_validator("sample_z_range_mm")
    @classmethod
    def _z_range(cls, v):
        if v and (len(v) != 2 or not v[1] > v[0]):
            raise ValueError("must be [low, high] in mm, increasing")
        return v

    @model_validator(mode="after")
    def _camera_tables(self):
        empty = [n for n in self.cameras if not n]
        if empty:
            raise ValueError("rig.cameras: a camera table needs a name ([rig.cameras.cam1])")
        for name, cam in self.cameras.items():
            if cam.position_mm == UNKNOWN or cam.aim_mm == UNKNOWN:
                continue
            axis = np.subtract(cam.aim_mm, cam.position_mm)
            key = f"rig.cameras.{name}"
            if not np.linalg.norm(axis) > 0:
                raise ValueError(f"{key}.aim_mm {cam.aim_mm} is the camera's own position: give "
                                 "a point the camera looks at")
            up = np.asarray(cam.up, float)
            if np.linalg.norm(np.cross(axis, up)) <= 1e-9 * np.linalg.norm(axis) * \
                    np.linalg.norm(up):
                raise ValueError(f"{key}.up {cam.up} is along the optical axis (from position_mm "
                                 f"to aim_mm): give the world direction that appears upward in "
                                 "the image")
        return self

    def camera_names(self) -> list[str]:
        return list(self.cameras)

    def ordered(self, names=None) -> list[tuple[str, CameraDescription]]:
        """The camera tables in the order of ``names`` (images.cameras; default: file order); a
        camera without a table is wholly unknown (its position, aim and up assumed)."""
        names = list(self.cameras) if names is None else list(names)
        return [(n, self.cameras.get(n) or self.camera_model()) for n in names]

    def known_positions(self) -> np.ndarray:
        """(K, 3) the positions the lab gave, mm (file order)."""
        pts = [c.position_mm for c in self.cameras.values() if c.position_mm != UNKNOWN]
        return np.asarray(pts, float).reshape(-1, 3)

    def summary_lines(self) -> list[str]:
        """Printed lines of the rig's own tables (``panodic rig check``)."""
        return []

    # -- implemented by each rig type
    def rig(self, names=None):  # pragma: no cover - abstract
        """The geometry object (:mod:`panodic.rigs`) with the cameras in ``names``' order."""
        raise NotImplementedError

    @classmethod
    def describe(cls, rig, names=None) -> RigDescription:  # pragma: no cover - abstract
        """The description of geometry ``rig`` (camera names ``names``, default cam1..camN)."""
        raise NotImplementedError


def mean_or(values, default: float) -> float:
    """The mean of ``values``, ``default`` when there are none."""
    v = [float(x) for x in values]
    return float(np.mean(v)) if v else float(default)


def ring_layout(cams, center_xy, defaults) -> tuple[float, float, float]:
    """(distance_mm, height_mm, azimuth0_deg) of a ring of cameras about a vertical axis at
    ``center_xy``: the means over the cameras whose position is known (azimuth0: of the first
    known camera, less its index's share of 360°), ``defaults`` (the same three) otherwise."""
    n = len(cams)
    dist, height, az0 = [], [], []
    for k, (_, c) in enumerate(cams):
        if c.position_mm == UNKNOWN:
            continue
        x, y, z = (float(v) for v in c.position_mm)
        dist.append(math.hypot(x - center_xy[0], y - center_xy[1]))
        height.append(z)
        az0.append(math.degrees(math.atan2(y - center_xy[1], x - center_xy[0])) - k * 360.0 / n)
    return (mean_or(dist, defaults[0]), mean_or(height, defaults[1]),
            az0[0] if az0 else float(defaults[2]))


def describe_cameras(rig, names, model: type, up, extra=None) -> dict:
    """``name -> model`` tables describing ``rig``'s cameras: its placements as given, or its
    default places (``rig.default_place(k)``, image up ``up``) when it has none; a camera's own
    lens keys only where its lens differs from ``rig.lens``. ``extra``: per camera index, more
    field values (e.g. ``mirrored``)."""
    out = {}
    shared = LensDescription.of(rig.lens).model_dump()
    for k, name in enumerate(names):
        if rig.placements:
            p = rig.placements[k]
            fields = {"position_mm": list(p.position_mm) if p.known else UNKNOWN,
                      "aim_mm": list(p.aim_mm) if p.aim_mm is not None else UNKNOWN,
                      "up": list(p.up)}
            own = LensDescription.of(p.lens).model_dump()
            fields |= {key: v for key, v in own.items() if shared[key] != v}
        else:
            pos, aim = rig.default_place(k)
            fields = {"position_mm": [float(v) for v in pos], "aim_mm": [float(v) for v in aim],
                      "up": [float(v) for v in up]}
        out[name] = model(**fields, **(extra(k) if extra else {}))
    return out
