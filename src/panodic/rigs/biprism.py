"""The multi-biprism rig: four cameras on the diagonals of a square water bath (paper Fig. 10).

World frame: origin at the bath centre, z up along the bath (and nominal sample) axis. Camera k
(k = 0..n-1) sits at azimuth ``azimuth0_deg + k * 360 / n`` (45°, 135°, ... = the diagonals) at
``distance_mm`` from the axis and ``camera_height_mm``, looking at the axis point at the same
height with image up = +z. Each camera gives two virtual views (one per bath face it looks through,
left half first); with the bath removed, each camera is one central view (in-air calibration).
Defaults are the paper's: 100 mm inner bath, (assumed) 5 mm acrylic walls n = 1.49, water 1.333,
WD 260 mm, f 8 mm, IMX179 3264 x 2448 px of 1.4 µm.

As built: ``bath_error`` (:class:`BathError`, default None = the bath is exactly the nominal one)
offsets, turns and tilts the real bath and changes its wall thickness, width and liquid index.
:meth:`BiprismRig.bath` stays the nominal bath (what the user knows and writes in the rig
description); :meth:`BiprismRig.as_built_bath` is the one the digital twin renders through
(``views(..., as_built=True)``), the ground truth the bath calibration must recover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np
from pydantic import Field, field_validator, model_validator

from panodic._util import require_positive
from panodic.constants import N_ACRYLIC, N_WATER
from panodic.errors import InputError
from panodic.optics.biprism import SquareBath, biprism_views
from panodic.optics.views import CentralView
from panodic.rigs._common import (
    Lens,
    look_at_camera,
    placements_from_list,
    require_visible,
    rig_fields_from_dict,
)
from panodic.rigs.description import (
    UNKNOWN,
    CameraDescription,
    Described,
    LensDescription,
    RigDescription,
    describe_cameras,
    finite_vector,
    ring_layout,
)
from panodic.rigs.rig_type import RigType


def bath_frame_xy(point_mm, center_mm, yaw_deg: float) -> tuple[float, float]:
    """(u, v) of a world point in the frame of a square bath centred at ``center_mm`` and turned
    by ``yaw_deg`` about z (its faces normal to u and v), mm."""
    rel = np.asarray(point_mm, float).reshape(3) - np.asarray(center_mm, float).reshape(3)
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return float(c * rel[0] + s * rel[1]), float(-s * rel[0] + c * rel[1])


def inside_square(point_mm, center_mm, yaw_deg: float, half_width_mm: float,
                  height_mm: float) -> bool:
    """Whether a point lies within a square of ``half_width_mm`` about a vertical axis through
    ``center_mm`` (turned by ``yaw_deg``), within ``height_mm / 2`` of the centre's height."""
    u, v = bath_frame_xy(point_mm, center_mm, yaw_deg)
    dz = float(np.asarray(point_mm, float).reshape(3)[2] - np.asarray(center_mm, float)[2])
    return bool(max(abs(u), abs(v)) < half_width_mm and abs(dz) <= 0.5 * height_mm)


@dataclass(frozen=True)
class BathError:
    """How the real bath differs from the nominal one (defaults: the bath benchmark's twin,
    benchmarks/bath_calibration.py).

    offset_mm : (dx, dy) of the bath axis, mm; yaw_deg : turn about world z; tilt_deg : (about x,
    about y) of the bath axis, deg; thickness_mm, half_width_mm : added to the wall thickness and
    the inner half width, mm; n_liquid : added to the liquid index.
    """

    offset_mm: tuple[float, float] = (0.35, -0.25)
    yaw_deg: float = 0.35
    tilt_deg: tuple[float, float] = (0.05, -0.03)
    thickness_mm: float = -0.07
    half_width_mm: float = 0.04
    n_liquid: float = 0.0005

    def __post_init__(self):
        for name in ("offset_mm", "tilt_deg"):
            v = tuple(float(x) for x in np.asarray(getattr(self, name), float).reshape(-1))
            if len(v) != 2 or not np.all(np.isfinite(v)):
                raise InputError(f"BathError.{name} must be two finite numbers; got "
                                 f"{getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        for name in ("yaw_deg", "thickness_mm", "half_width_mm", "n_liquid"):
            v = float(getattr(self, name))
            if not np.isfinite(v):
                raise InputError(f"BathError.{name} must be finite; got {v}")
            object.__setattr__(self, name, v)

    def apply(self, bath: SquareBath) -> SquareBath:
        """The as-built bath: ``bath`` moved, turned, tilted, resized by this error."""
        return SquareBath(bath.center + np.array([*self.offset_mm, 0.0]),
                          bath.inner_half_width_mm + self.half_width_mm,
                          bath.wall_thickness_mm + self.thickness_mm, bath.n_wall,
                          bath.n_liquid + self.n_liquid, bath.n_air, bath.height_range_mm,
                          bath.yaw_rad + math.radians(self.yaw_deg),
                          tuple(math.radians(v) for v in self.tilt_deg))

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("offset_mm", "yaw_deg", "tilt_deg",
                                              "thickness_mm", "half_width_mm", "n_liquid")}

    @classmethod
    def from_dict(cls, d: dict) -> BathError:
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise InputError(f"unknown BathError keys {sorted(unknown)}")
        return cls(**d)


@dataclass(frozen=True)
class BiprismRig:
    """Parameters of the multi-biprism rig (all overridable; see the module docstring)."""

    inner_width_mm: float = 100.0
    wall_thickness_mm: float = 5.0
    bath_height_mm: float = 100.0
    n_wall: float = N_ACRYLIC
    n_liquid: float = N_WATER
    n_cameras: int = 4
    distance_mm: float = 260.0
    camera_height_mm: float = 0.0
    azimuth0_deg: float = 45.0
    lens: Lens = field(default_factory=lambda: Lens(focal_length_mm=8.0))
    edge_band_px: float = 5.0
    bath_error: BathError | None = None
    bath_center_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bath_yaw_deg: float = 0.0
    #: the cameras as a lab describes them (:class:`~panodic.rigs._common.CameraPlacement`, in
    #: camera order); empty: ``n_cameras`` cameras on the diagonals (the fields above)
    placements: tuple = ()

    kind = "biprism"
    #: the sample is a tube about world z that the views surround (what ``panodic rig check``
    #: draws)
    panoramic = True
    #: at most one of a camera's views is valid at any pixel (render(..., exclusive_views=))
    views_exclusive = True

    def __post_init__(self):
        require_positive(self.inner_width_mm, "inner_width_mm")
        require_positive(self.wall_thickness_mm, "wall_thickness_mm")
        require_positive(self.bath_height_mm, "bath_height_mm")
        object.__setattr__(self, "placements", placements_from_list(self.placements))
        object.__setattr__(self, "bath_center_mm",
                           tuple(float(v) for v in self.bath_center_mm))
        if self.placements:
            object.__setattr__(self, "n_cameras", len(self.placements))
        if int(self.n_cameras) < 1:
            raise InputError(f"n_cameras must be >= 1; got {self.n_cameras}")
        if isinstance(self.bath_error, dict):
            object.__setattr__(self, "bath_error", BathError.from_dict(self.bath_error))
        elif self.bath_error is not None and not isinstance(self.bath_error, BathError):
            raise InputError(f"bath_error must be a BathError, a dict or None; got "
                             f"{type(self.bath_error).__name__}")
        outer = 0.5 * self.inner_width_mm + self.wall_thickness_mm
        if not self.placements and self.distance_mm <= outer * math.sqrt(2.0):
            raise InputError(f"distance_mm ({self.distance_mm}) must put the cameras outside the "
                             f"bath (> {outer * math.sqrt(2):.1f} mm on the diagonals)")
        for p in self.placements:
            if p.known and self.inside_bath(p.position_mm):
                raise InputError(f"camera {p.name!r} at {list(p.position_mm)} mm is inside the "
                                 "bath (its walls' outer square and height)")

    def bath(self) -> SquareBath:
        """The nominal bath (design values; what the rig description tells the user)."""
        h = 0.5 * self.bath_height_mm
        return SquareBath(np.array(self.bath_center_mm, float), 0.5 * self.inner_width_mm,
                          self.wall_thickness_mm, self.n_wall, self.n_liquid, 1.0, (-h, h),
                          math.radians(self.bath_yaw_deg))

    def inside_bath(self, point_mm) -> bool:
        """Whether a world point lies within the nominal bath's outer square and wall height."""
        return inside_square(point_mm, self.bath_center_mm, self.bath_yaw_deg,
                             0.5 * self.inner_width_mm + self.wall_thickness_mm,
                             self.bath_height_mm)

    def as_built_bath(self) -> SquareBath:
        """The real bath: the nominal one changed by ``bath_error`` (the nominal one without)."""
        nominal = self.bath()
        return nominal if self.bath_error is None else self.bath_error.apply(nominal)

    def nominal(self) -> BiprismRig:
        """This rig as the user knows it (no ``bath_error``)."""
        return replace(self, bath_error=None)

    def azimuths_rad(self) -> np.ndarray:
        return np.deg2rad(self.azimuth0_deg + np.arange(self.n_cameras) * 360.0 / self.n_cameras)

    def default_place(self, k: int) -> tuple[list, list]:
        """(position, aim point) of camera ``k`` on its diagonal (``distance_mm`` from the bath
        axis, ``camera_height_mm``, looking at the axis): where an unknown camera is assumed."""
        phi = self.azimuths_rad()[k]
        cx, cy, _ = self.bath_center_mm
        return ([cx + self.distance_mm * math.cos(phi), cy + self.distance_mm * math.sin(phi),
                 self.camera_height_mm], [cx, cy, self.camera_height_mm])

    def cameras(self) -> list:
        if self.placements:
            return [p.camera(*self.default_place(k)) for k, p in enumerate(self.placements)]
        return [look_at_camera(self.lens, *self.default_place(k), (0.0, 0.0, 1.0), f"cam{k + 1}")
                for k in range(self.n_cameras)]

    def views(self, wrap=None, *, as_built: bool = False) -> list[tuple]:
        """Per camera ``(view_left, view_right)`` through the water bath.

        ``wrap`` (e.g. ``panodic.synth.fastcam.fast``) is applied to each camera first;
        ``as_built``: through :meth:`as_built_bath` (rendering) instead of the nominal bath.
        """
        wrap = wrap or (lambda c: c)
        bath = self.as_built_bath() if as_built else self.bath()
        return [tuple(biprism_views(wrap(c), bath, self.edge_band_px)) for c in self.cameras()]

    def empty_bath_views(self, wrap=None, *, as_built: bool = False) -> list[tuple]:
        """Per camera ``(view_left, view_right)`` through the raised but empty bath (air inside:
        the walls alone refract; the calibration image that fixes the wall thickness)."""
        wrap = wrap or (lambda c: c)
        b = self.as_built_bath() if as_built else self.bath()
        empty = replace(b, n_liquid=b.n_air)
        return [tuple(biprism_views(wrap(c), empty, self.edge_band_px)) for c in self.cameras()]

    def air_views(self, wrap=None) -> list[tuple]:
        """Per camera ``(CentralView,)``: the bath removed (in-air calibration and references)."""
        wrap = wrap or (lambda c: c)
        return [(CentralView(wrap(c)),) for c in self.cameras()]

    def check_sample(self, points, name: str = "sample", in_liquid: bool = True) -> None:
        """Raise InputError when the sample's points do not fit in the bath or a camera misses
        it."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if in_liquid:
            half = 0.5 * self.inner_width_mm
            hz = 0.5 * self.bath_height_mm
            rel = pts - np.asarray(self.bath_center_mm, float)
            yaw = math.radians(self.bath_yaw_deg)
            u = math.cos(yaw) * rel[:, 0] + math.sin(yaw) * rel[:, 1]
            v = -math.sin(yaw) * rel[:, 0] + math.cos(yaw) * rel[:, 1]
            reach = float(np.max(np.maximum(np.abs(u), np.abs(v))))
            if reach >= half or np.abs(rel[:, 2]).max() > hz:
                raise InputError(
                    f"sample '{name}' does not fit in the bath: it reaches {reach:.1f} mm from "
                    f"the bath axis across a face, {np.abs(rel[:, 2]).max():.1f} mm from its "
                    f"mid-height, but inner_width_mm / 2 = {half} and bath_height_mm / 2 = {hz}")
        views = self.views(as_built=True) if in_liquid else self.air_views()
        for k, vs in enumerate(views):
            require_visible(vs, pts, k, name, "distance_mm, camera_height_mm, azimuth0_deg and "
                            "lens.focal_length_mm")

    def mm_per_px(self) -> float:
        """Approximate object-side pixel size at the axis (in air), mm."""
        return self.lens.pixel_pitch_mm * self.distance_mm / self.lens.focal_length_mm

    def scaled(self, factor: float) -> BiprismRig:
        """The same rig with ``factor`` times the pixels per side (fast tests: factor < 1)."""
        return replace(self, lens=self.lens.scaled(factor),
                       edge_band_px=max(1.0, self.edge_band_px * factor),
                       placements=tuple(p.scaled(factor) for p in self.placements))

    @classmethod
    def from_dict(cls, d: dict) -> BiprismRig:
        """Inverse of :meth:`to_dict` (the derived camera lists are ignored)."""
        return cls(**rig_fields_from_dict(cls, d))

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("inner_width_mm", "wall_thickness_mm",
                                           "bath_height_mm", "n_wall", "n_liquid", "n_cameras",
                                           "distance_mm", "camera_height_mm", "azimuth0_deg",
                                           "edge_band_px")}
        d["lens"] = self.lens.to_dict()
        d["bath_center_mm"] = list(self.bath_center_mm)
        d["bath_yaw_deg"] = self.bath_yaw_deg
        if self.placements:
            d["placements"] = [p.to_dict() for p in self.placements]
        if self.bath_error is not None:
            d["bath_error"] = self.bath_error.to_dict()
        d["kind"] = self.kind
        d["cameras"] = [c.to_dict() for c in self.cameras()]
        return d



# ----------------------------------------------------------------------------- the description
class BathDescription(Described):
    """[rig.bath]: the square bath as drawn (its nominal place in the target frame)."""

    inner_width_mm: float = Field(100.0, gt=0.0, description="inside width of the square (the "
                                  "liquid)")
    wall_thickness_mm: float = Field(5.0, gt=0.0, description="wall thickness")
    height_mm: float = Field(100.0, gt=0.0, description="height of the walls")
    n_wall: float = Field(N_ACRYLIC, ge=1.0, description="refractive index of the walls "
                          "(acrylic 1.49, glass 1.52)")
    n_liquid: float = Field(N_WATER, ge=1.0, description="refractive index of the liquid (water "
                            "1.333)")
    center_mm: list[float] = Field([0.0, 0.0, 0.0], description="nominal centre [x, y, z] (z: "
                                   "mid-height of the walls), target frame")
    yaw_deg: float = Field(0.0, description="nominal turn of the square about z (0: faces "
                           "normal to x and y)")
    edge_band_px: float = Field(5.0, ge=0.0, description="pixels either side of the image of "
                                "the bath's corner edge left out of both half-views")

    @field_validator("center_mm", mode="before")
    @classmethod
    def _center(cls, v):
        return finite_vector(v, 3, "[x, y, z] in mm")

    @field_validator("yaw_deg")
    @classmethod
    def _yaw(cls, v):
        if not math.isfinite(v):
            raise ValueError("must be a finite angle in degrees")
        return v


class BiprismDescription(RigDescription):
    """[rig] of the biprism rig. World frame: the prismatic dot target's (origin on its axis at
    mid-height, z up along the bath axis), as the calibration measures it."""

    lens: LensDescription = Field(LensDescription(focal_length_mm=8.0),
                                  description="every camera's sensor and lens")
    bath: BathDescription = Field(BathDescription(), description="the square bath")

    @model_validator(mode="after")
    def _in_the_bath(self):
        b = self.bath
        outer = 0.5 * b.inner_width_mm + b.wall_thickness_mm
        for name, cam in self.cameras.items():
            if cam.position_mm != UNKNOWN and inside_square(cam.position_mm, b.center_mm,
                                                            b.yaw_deg, outer, b.height_mm):
                raise ValueError(
                    f"rig.cameras.{name}.position_mm {cam.position_mm} is inside the bath "
                    f"(outer half width {outer:g} mm about rig.bath.center_mm {b.center_mm}, "
                    f"walls {b.height_mm:g} mm high); a camera looks through the walls from "
                    "outside")
            if cam.position_mm != UNKNOWN:
                u, v = bath_frame_xy(cam.position_mm, b.center_mm, b.yaw_deg)
                if min(abs(u), abs(v)) <= outer:
                    raise ValueError(
                        f"rig.cameras.{name}.position_mm {cam.position_mm} does not face a corner "
                        f"of the bath: a biprism camera sees the sample through the two faces "
                        f"of a corner, so it lies beyond both (|x| and |y| > {outer:g} mm from "
                        f"rig.bath.center_mm in the bath's frame; here {u:.1f}, {v:.1f} mm)")
        if self.sample_radius_mm >= 0.5 * self.bath.inner_width_mm:
            raise ValueError(f"rig.sample_radius_mm {self.sample_radius_mm:g} does not fit in the "
                             f"bath (rig.bath.inner_width_mm / 2 = "
                             f"{0.5 * self.bath.inner_width_mm:g})")
        return self

    def summary_lines(self) -> list[str]:
        b = self.bath
        c = ", ".join(f"{v:.2f}" for v in b.center_mm)
        return [f"bath: inner width {b.inner_width_mm:.2f} mm, walls {b.wall_thickness_mm:.2f} mm "
                f"(n {b.n_wall:.3f}) x {b.height_mm:.1f} mm high, liquid n {b.n_liquid:.4f}, "
                f"centre ({c}) mm, yaw {b.yaw_deg:.2f} deg"]

    def rig(self, names=None) -> BiprismRig:
        cams = self.ordered(names)
        b = self.bath
        dist, height, az0 = ring_layout(cams, b.center_mm[:2], (260.0, b.center_mm[2], 45.0))
        return BiprismRig(b.inner_width_mm, b.wall_thickness_mm, b.height_mm, b.n_wall,
                          b.n_liquid, len(cams), dist, height, az0, self.lens.lens(),
                          b.edge_band_px, None, tuple(b.center_mm), b.yaw_deg,
                          tuple(c.placement(n, self.lens) for n, c in cams))

    @classmethod
    def describe(cls, rig: BiprismRig, names=None) -> BiprismDescription:
        rig = rig.nominal()
        names = list(names or [f"cam{k + 1}" for k in range(rig.n_cameras)])
        bath = BathDescription(inner_width_mm=rig.inner_width_mm,
                               wall_thickness_mm=rig.wall_thickness_mm,
                               height_mm=rig.bath_height_mm, n_wall=rig.n_wall,
                               n_liquid=rig.n_liquid, center_mm=list(rig.bath_center_mm),
                               yaw_deg=rig.bath_yaw_deg, edge_band_px=rig.edge_band_px)
        return cls(type=rig.kind, lens=LensDescription.of(rig.lens), bath=bath,
                   cameras=describe_cameras(rig, names, CameraDescription,
                                                  (0.0, 0.0, 1.0)))


RIG_TYPE = RigType(
    name="biprism",
    geometry=BiprismRig,
    description=BiprismDescription,
    runner="panodic.pipelines.run_biprism:BiprismRunner",
    scene="panodic.synth.scene_ring:BIPRISM_SCENE",
    summary="four cameras on the diagonals of a square water bath (eight biprism half-views)",
    views_per_camera=2,
    calibration_methods=("dlt", "warp", "rays", "depth_warp", "snell"),
    template_calibration_keys=(
        "file", "method", "intrinsics", "checkerboard_pattern", "checkerboard_inner_corners",
        "checkerboard_square_mm", "prism_dots_air_pattern", "prism_dots_water_pattern",
        "prism_dots_empty_pattern", "prism_target_side_mm", "prism_target_height_mm",
        "prism_dot_pitch_mm", "prism_dot_diameter_mm", "speckle_prism_air_pattern",
        "speckle_prism_water_pattern", "speckle_prism_side_mm", "speckle_prism_stage_patterns",
        "speckle_prism_stage_mm", "bath", "bath_refine_tilt"),
    template_values={
        "rig.sample_radius_mm": 7.5, "rig.sample_z_range_mm": [-8.0, 8.0],
        "calibration.checkerboard_pattern": "calibration/checkerboard_air/{camera}_pose*.tif",
        "calibration.checkerboard_square_mm": 9.3,
        "calibration.prism_dots_air_pattern": "calibration/prism_dots_air/{camera}.tif",
        "calibration.prism_dots_water_pattern": "calibration/prism_dots_water/{camera}.tif",
        "calibration.prism_dots_empty_pattern": "calibration/prism_dots_empty/{camera}.tif",
        "calibration.speckle_prism_air_pattern": "calibration/speckle_prism_air/{camera}.tif",
        "calibration.speckle_prism_water_pattern":
            "calibration/speckle_prism_water/{camera}.tif",
        "dic.subset_size_px": 41, "dic.step_px": 11, "strain.gauge_length_mm": 2.0},
    template_notes={
        "calibration.method": "refraction treatment: dlt | warp | snell; snell: the posed "
        "in-air cameras traced through the bath walls (exact vector Snell); dlt: one DLT per "
        "half-view fitted in water on the speckled prism's control points; warp: that DLT + the "
        "model-free spline warp of the paper (exact at the prism's depth only); rays / "
        "depth_warp: model-free too, with the prism also imaged at further stage positions "
        "(speckle_prism_stage_*): one liquid ray per pixel (rays), or the warp made linear in "
        "inverse depth and solved with the triangulation (depth_warp); they hold across the "
        "working volume",
        "rig.sample_radius_mm": "nominal sample radius (crops, axis fit)"},
)
