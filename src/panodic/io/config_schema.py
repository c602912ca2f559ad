"""The measurement configuration's schema: every section, key, type, default, range and rule.

One pydantic model per TOML section (:class:`DicSection`, ...; [rig]: the rig type's
description) and one for the whole file (:class:`RunConfig`, with the cross-key rules). This is
the single source of the configuration: :func:`panodic.io.config.validate` checks a file
against it before any work, the error messages name the key (``dic.zncc_min``), and ``panodic
config --template`` writes its commented templates from the fields' descriptions
(:mod:`panodic.io.config_templates`).

How to add a key (one place): add a field to its section model here, with its type (the unit in
its name where one applies), its default, its range (``ge`` / ``gt`` / ``le`` / ``lt``, a
``Literal`` of choices, or a ``field_validator`` raising ``ValueError`` with the rule in words)
and a ``description`` (it is the template's comment). A rule across keys goes into
:meth:`RunConfig.cross_key_rules`. A new section is a new :class:`Section` subclass plus one
field of :class:`RunConfig`. Nothing else changes: validation, messages and templates follow.
Keys that only some rigs use are listed by that rig's template (``config_templates``); keys
that only one rig type has are that rig's own (:class:`panodic.rigs.rig_type.RigKeys` in its
``rigs/<name>.py``, named by its registry entry's ``config_keys``): :func:`rig_model` merges them
into their sections for that rig type, so a new rig adds keys without touching this file.

The ``[rig]`` tables (the rig description a lab writes: cameras, bath, cone, sample) are each
rig type's own model, :class:`~panodic.rigs.description.RigDescription` subclasses in
``rigs/<name>.py`` named by the registry entry: ``[rig]`` is validated by the model of its
``rig.type`` (:func:`rig_description`); a rig type's description keys are added there.
"""

from __future__ import annotations

import functools
import string
from typing import Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    create_model,
    field_validator,
    model_validator,
)

from panodic.rigs.description import RigDescription

__all__ = ["Section", "rig_description", "CalibrationSection", "ImagesSection", "RoiSection",
           "DicSection", "MorphSection", "StrainSection", "LoadsSection", "MechanicsSection",
           "OutputSection", "RunSection",
           "RunConfig", "SECTIONS", "FORMATS", "CALIBRATION_METHODS", "rig_model",
           "sections_of"]

#: Result file formats of [output].formats.
FORMATS = ("hdf5", "vtk", "csv", "ply")
#: Refraction / camera treatments of calibration.method (which apply depends on the rig).
CALIBRATION_METHODS = ("dlt", "warp", "rays", "depth_warp", "snell", "exact")


class Section(BaseModel):
    """A TOML table: unknown keys are errors, values are not coerced (``"31"`` is not 31)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def _fields_of(pattern: str) -> set[str]:
    return {f for _, f, _, _ in string.Formatter().parse(pattern) if f}


def rig_description(value):
    """The [rig] tables validated by the model of their rig type (the registry entry's
    ``description``: :mod:`panodic.rigs.description`); errors carry the keys' locations."""
    from panodic.rigs import RigDescription, rig_names, rig_type

    if isinstance(value, RigDescription) or not isinstance(value, dict) or "type" not in value:
        return value  # the base model reports what is missing or wrong
    kind = value["type"]
    names = rig_names()
    if kind not in names:
        raise ValueError(f"rig.type must be one of {', '.join(names)}; got {kind!r}")
    return rig_type(kind).description.model_validate(value)


_CAMERA_PATTERN_HELP = " (one image per camera: contains {camera})"


class CalibrationSection(Section):
    file: str = Field("", description="a panodic calibration file (`panodic calibrate rig`), or:")
    images_pattern: str = Field(
        "", description="calibration target images ({camera}; conical: the cone dots)")
    method: Literal[CALIBRATION_METHODS] = Field(
        "snell", description="refraction treatment: dlt | warp | rays | depth_warp | snell | "
        "exact (per rig)")
    intrinsics: Literal["rig", "checkerboard"] = Field(
        "rig", description="rig (the [rig.lens] keys: focal length, pixel pitch) | checkerboard")
    checkerboard_pattern: str = Field("", description="glob per camera of the in-air boards")
    checkerboard_inner_corners: list[int] = Field(
        [9, 6], description="inner corners per row, per column")
    checkerboard_square_mm: float = Field(0.0, ge=0.0, description="square side")
    prism_dots_air_pattern: str = Field(
        "", description="the prismatic dot target in air: the camera poses")
    prism_dots_water_pattern: str = Field(
        "", description="the same target in the filled bath: bath recovery")
    prism_dots_empty_pattern: str = Field(
        "", description="bath = \"dots\": the unmoved target through the raised but EMPTY bath "
        "(air inside); without it (\"\") the wall thickness trades against the inner width "
        "(not observable; the report says so)")
    prism_target_side_mm: float = Field(25.0, gt=0.0, description="the prismatic dot target: "
                                        "square side,")
    prism_target_height_mm: float = Field(80.0, gt=0.0, description="  height,")
    prism_dot_pitch_mm: float = Field(2.5, gt=0.0, description="  dot pitch on every face")
    prism_dot_diameter_mm: float = Field(1.25, gt=0.0, description="  and dot diameter")
    speckle_prism_air_pattern: str = Field(
        "", description="dlt / warp: the speckled prism, bath empty")
    speckle_prism_water_pattern: str = Field(
        "", description="  and the same prism, not moved, bath filled")
    speckle_prism_side_mm: float = Field(
        25.0, gt=0.0, description="side of the speckled refraction-calibration prism")
    speckle_prism_stage_patterns: list[str] = Field(
        [], description="rays / depth_warp: the same prism moved by the stage, bath filled, one "
        "pattern per further position ({camera})")
    speckle_prism_stage_mm: list[list[float]] = Field(
        [], description="  the stage readings [dx, dy, dz] of those positions, mm (the prism "
        "translated, not turned, from where it was imaged in air)")
    bath: Literal["rig", "dots"] = Field(
        "rig", description="bath geometry: rig (the [rig.bath] keys) | dots (in-water dots)")
    bath_refine_tilt: bool = Field(True, description="bath = \"dots\": refine the tilt of the "
                                   "bath axis too")

    @field_validator("checkerboard_pattern", "prism_dots_air_pattern",
                     "prism_dots_water_pattern", "prism_dots_empty_pattern",
                     "speckle_prism_air_pattern", "speckle_prism_water_pattern")
    @classmethod
    def _camera_pattern(cls, v):
        if v and "camera" not in _fields_of(v):
            raise ValueError("must contain {camera} (one image per camera, e.g. "
                             "\"calibration/prism_dots_air/{camera}.tif\")")
        return v

    @field_validator("speckle_prism_stage_patterns")
    @classmethod
    def _stage_patterns(cls, v):
        if any("camera" not in _fields_of(pattern) for pattern in v):
            raise ValueError("every entry must contain {camera} (one image per camera and "
                             "position, e.g. \"calibration/speckle_prism_stage1_water/"
                             "{camera}.tif\")")
        return v

    @field_validator("speckle_prism_stage_mm")
    @classmethod
    def _stage_mm(cls, v):
        if any(len(row) != 3 for row in v):
            raise ValueError("must be a list of [dx, dy, dz] stage readings in mm, one per "
                             "speckle_prism_stage_patterns entry")
        return v

    @field_validator("checkerboard_inner_corners", mode="before")
    @classmethod
    def _corners(cls, v):
        if not (isinstance(v, list) and len(v) == 2
                and all(isinstance(x, int) and not isinstance(x, bool) and x >= 2 for x in v)):
            raise ValueError("must be a list of two integers >= 2 (inner corners per row and "
                             "per column, e.g. [9, 6])")
        return v

    @model_validator(mode="after")
    def _rules(self):
        if self.prism_dot_diameter_mm >= self.prism_dot_pitch_mm:
            raise ValueError(
                "calibration.prism_dot_diameter_mm must be smaller than calibration."
                f"prism_dot_pitch_mm; got {self.prism_dot_diameter_mm} >= "
                f"{self.prism_dot_pitch_mm}")
        if len(self.speckle_prism_stage_mm) != len(self.speckle_prism_stage_patterns):
            raise ValueError(
                f"calibration.speckle_prism_stage_mm has {len(self.speckle_prism_stage_mm)} "
                f"readings for {len(self.speckle_prism_stage_patterns)} "
                "calibration.speckle_prism_stage_patterns; give one [dx, dy, dz] per position")
        if self.method in ("rays", "depth_warp") and not self.speckle_prism_stage_patterns:
            raise ValueError(
                f'calibration.method = "{self.method}" needs the speckled prism at one or more '
                "further stage positions in the filled bath: calibration."
                'speckle_prism_stage_patterns (e.g. ["calibration/speckle_prism_stage1_water/'
                '{camera}.tif"]) and calibration.speckle_prism_stage_mm (e.g. [[6.0, 0.0, 0.0]])')
        if self.intrinsics == "checkerboard":
            if not self.checkerboard_pattern:
                raise ValueError('calibration.intrinsics = "checkerboard" needs calibration.'
                                 'checkerboard_pattern (e.g. "calibration/checkerboard_air/'
                                 '{camera}_pose*.tif")')
            if not self.checkerboard_square_mm > 0:
                raise ValueError('calibration.intrinsics = "checkerboard" needs calibration.'
                                 "checkerboard_square_mm > 0 (the square size, mm); got "
                                 f"{self.checkerboard_square_mm}")
        return self


class ImagesSection(Section):
    pattern: str = Field(description="{camera}, {state}: the names below")
    cameras: list[str] = Field(min_length=1, description="camera names")
    states: list[str] = Field(min_length=1, description="in acquisition order")
    reference_state: str = Field("", description="default: the first state")
    reference_camera: str = Field(
        "", description="conical: the camera whose image defines the grid (default: the first); "
        "ring rigs (biprism, surround) measure each camera's own patch and ignore it")

    @field_validator("cameras", "states")
    @classmethod
    def _unique(cls, v):
        seen = [x for i, x in enumerate(v) if x in v[:i]]
        if seen:
            raise ValueError(f"must list each name once; {seen[0]!r} is repeated")
        if any(not x for x in v):
            raise ValueError("names must not be empty")
        return v

    @model_validator(mode="after")
    def _listed(self):
        for key, names in (("reference_state", "states"), ("reference_camera", "cameras")):
            value = getattr(self, key)
            if value and value not in getattr(self, names):
                raise ValueError(f"images.{key} {value!r} is not one of images.{names} "
                                 f"{getattr(self, names)}")
        if "camera" not in _fields_of(self.pattern) and len(self.cameras) > 1:
            raise ValueError(f"images.pattern {self.pattern!r} must contain {{camera}} (one "
                             "image per camera and state)")
        if "state" not in _fields_of(self.pattern) and len(self.states) > 1:
            raise ValueError(f"images.pattern {self.pattern!r} must contain {{state}} (one "
                             "image per camera and state)")
        return self


class RoiSection(Section):
    mask_pattern: str = Field(
        "", description='e.g. "masks/{camera}.png" (white = sample, sensor pixels); empty = '
        "the rig's own region only (the cone annulus, the sample's silhouette)")
    auto: bool = Field(True, description="with masks: true = the rig's own region within the "
                       "mask, false = the mask alone")

    @field_validator("mask_pattern")
    @classmethod
    def _camera(cls, v):
        if v and "camera" not in _fields_of(v):
            raise ValueError('must contain {camera}: one mask image per camera, e.g. '
                             '"masks/{camera}.png"')
        return v

    @model_validator(mode="after")
    def _needs_masks(self):
        if not self.auto and not self.mask_pattern:
            raise ValueError("roi.auto = false needs roi.mask_pattern (the masks to measure "
                             "in); set the pattern or leave roi.auto = true")
        return self


class DicSection(Section):
    subset_size_px: int = Field(31, ge=5, description="odd (the subset is centred on its point)")
    step_px: int = Field(8, ge=1, description="grid spacing")
    order: Literal[1, 2] = Field(2, description="1 or 2 (second order for curved samples)")
    zncc_min: float = Field(0.9, gt=0.0, le=1.0, description="least zero-normalised "
                            "cross-correlation of a valid point, in (0, 1]")
    reverse_check_px: float = Field(0.1, ge=0.0, description="forward-backward consistency "
                                    "threshold (0 = no check)")

    @field_validator("subset_size_px")
    @classmethod
    def _odd(cls, v):
        if v % 2 == 0:
            raise ValueError("must be odd (the subset is centred on its point)")
        return v


class MorphSection(Section):
    control_points: list[int] = Field(
        [7, 7], description="stiffness of the disparity field (fewer = stiffer)")
    max_iterations: int = Field(10, ge=1, description="MIM iterations")
    tolerance_px: float = Field(0.01, gt=0.0, description="MIM convergence")

    @field_validator("control_points", mode="before")
    @classmethod
    def _pair(cls, v):
        if not (isinstance(v, list) and len(v) == 2
                and all(isinstance(x, int) and not isinstance(x, bool) and x >= 4 for x in v)):
            raise ValueError("must be a list of two integers >= 4")
        return v


class StrainSection(Section):
    gauge_length_mm: float = Field(
        0.0, ge=0.0, description="0 = constant-strain triangles; > 0 = smoothed strain")
    remove_rigid_motion: bool = Field(
        False, description="true: displacements without each state's best-fit rigid motion "
        "(the motion is reported; strain is unaffected, Green-Lagrange strain ignores rigid "
        "motion)")
    rigid_states: list[str] = Field(
        [], description='states where the sample only moved rigidly (e.g. ["shift"]): their '
        "strain and non-rigid displacement are the noise floor, reported for the whole run")


class LoadsSection(Section):
    file: str = Field(
        "", description="the lab's load log (CSV; \"\" = none): a header row with units in the "
        "names (time_s, pressure_mmHg, axial_force_mN, length_mm, temperature_C, state) or a "
        "units row under it; see panodic.io.loads for every accepted name and unit")
    match: Literal["name", "index", "time"] = Field(
        "name", description="name: its 'state' column | index: one row per state, in order | "
        "time: each image's time located in the log's time / timestamp column (interpolated)")
    image_times: str = Field(
        "file", description='match = "time": "file" = each state\'s image file time, or a CSV '
        "with columns state, time_s (or timestamp) on the log's clock")
    time_offset_s: float = Field(0.0, description="added to the image times (camera clock -> "
                                 "log clock)")
    time_tolerance_s: float = Field(1.0, gt=0.0, description="the nearest log row must be this "
                                    "close to an image time")


class MechanicsSection(Section):
    enabled: bool = Field(True, description="diameter, stretches, twist, sector strains "
                          "(+ stresses)")
    sectors: int = Field(8, ge=1, description="angular sectors (sector 1 faces the world x "
                         "direction)")
    axial_bins: int = Field(8, ge=1, description="rings along the axis")
    unloaded_outer_radius_mm: float = Field(
        0.0, ge=0.0, description="unloaded tube (0: the reference state is the unloaded tube)")
    unloaded_thickness_mm: float = Field(
        0.0, ge=0.0, description="unloaded wall thickness (or the inner radius below; 0 = none: "
        "no stresses)")
    unloaded_inner_radius_mm: float = Field(0.0, ge=0.0, description="unloaded inner radius")
    unloaded_length_mm: float = Field(
        0.0, ge=0.0, description="unloaded length between ligatures (with a logged length_mm)")
    reference_axial_stretch: float = Field(
        0.0, ge=0.0, description="axial stretch of the reference state (0: from the log, else 1)")
    wall: Literal["thick", "thin"] = Field("thick", description="thick | thin: mean Cauchy "
                                           "stresses of the wall")

    @model_validator(mode="after")
    def _one_wall_size(self):
        if self.unloaded_thickness_mm and self.unloaded_inner_radius_mm:
            raise ValueError("give mechanics.unloaded_thickness_mm or "
                             "mechanics.unloaded_inner_radius_mm, not both")
        return self


class OutputSection(Section):
    directory: str = Field("panodic-output", description="results, report, cached calibration")
    formats: list[str] = Field(["hdf5", "vtk", "csv"], description=" | ".join(FORMATS))
    report: bool = Field(True, description="PNG figures and one self-contained HTML page")

    @field_validator("formats")
    @classmethod
    def _formats(cls, v):
        for f in v:
            if f not in FORMATS:
                raise ValueError(f"unknown format {f!r}; choose from {', '.join(FORMATS)}")
        return v


class RunSection(Section):
    workers: int = Field(1, ge=1, description="states measured in parallel on this machine")
    scheduler: str = Field("", description='"tcp://HOST:PORT" for a Dask distributed cluster')
    watch_poll_s: float = Field(0.25, gt=0.0, description="panodic run --watch: how often the "
                                "image folders are looked at")
    watch_settle_s: float = Field(1.0, ge=0.0, description="  an image is complete once its size "
                                  "and time have not changed for this long")


class RunConfig(BaseModel):
    """A whole configuration file; sections left out take their defaults."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    rig: SerializeAsAny[RigDescription]
    calibration: CalibrationSection = CalibrationSection()
    images: ImagesSection
    roi: RoiSection = RoiSection()
    dic: DicSection = DicSection()
    morph: MorphSection = MorphSection()
    strain: StrainSection = StrainSection()
    loads: LoadsSection = LoadsSection()
    mechanics: MechanicsSection = MechanicsSection()
    output: OutputSection = OutputSection()
    run: RunSection = RunSection()

    @field_validator("rig", mode="before")
    @classmethod
    def _rig_type(cls, v):
        return rig_description(v)

    @model_validator(mode="after")
    def cross_key_rules(self):
        from panodic.rigs import rig_names, rig_type

        names = rig_names()
        if self.rig.type not in names:
            raise ValueError(f"rig.type must be one of {', '.join(names)}; got "
                             f"{self.rig.type!r}")
        problem = rig_type(self.rig.type).config_problem(
            self.images.cameras, self.calibration.method,
            "method" in self.calibration.model_fields_set)
        if problem:
            raise ValueError(problem)
        listed = list(self.images.cameras)
        extra = [n for n in self.rig.cameras if n not in listed]
        if extra:
            raise ValueError(f"[rig.cameras.{extra[0]}] describes a camera that images.cameras "
                             f"does not list ({listed}): rename the table after its camera")
        images = self.images
        ref_state = images.reference_state or images.states[0]
        for name in self.strain.rigid_states:
            if name not in images.states or name == ref_state:
                raise ValueError(
                    f"strain.rigid_states: {name!r} must be one of images.states other than the "
                    f"reference {ref_state!r} (a state where the sample only moved rigidly)")
        return self


#: Section name -> its model, in file order.
SECTIONS: dict[str, type[Section]] = {
    name: f.annotation for name, f in RunConfig.model_fields.items()
}


@functools.lru_cache(maxsize=None)
def rig_model(kind: str | None) -> type[RunConfig]:
    """The schema of a ``rig.type = kind`` configuration: :class:`RunConfig` with the rig's own
    keys (its registry entry's ``config_keys``) merged into their sections; :class:`RunConfig`
    itself for a rig without own keys or an unknown type (whose check then names the types)."""
    from panodic.rigs import rig_names, rig_type

    if kind not in rig_names():
        return RunConfig
    own = rig_type(kind).config_keys
    if not own:
        return RunConfig
    fields = {}
    for section, keys in own.items():
        if section not in SECTIONS:
            raise ValueError(f"rig {kind!r}: config_keys names an unknown section [{section}]")
        base = SECTIONS[section]
        merged = create_model(f"{base.__name__}_{kind}", __base__=(base, keys))
        required = RunConfig.model_fields[section].is_required()
        fields[section] = (merged, ... if required else merged())
    return create_model(f"RunConfig_{kind}", __base__=RunConfig, **fields)


def sections_of(kind: str | None) -> dict[str, type[BaseModel]]:
    """Section name -> its model for a ``rig.type = kind`` configuration, in file order ([rig]:
    the rig type's description, where ``kind`` is one)."""
    from panodic.rigs import rig_names, rig_type

    out = {name: f.annotation for name, f in rig_model(kind).model_fields.items()}
    if kind in rig_names():
        out["rig"] = rig_type(kind).description
    return out
