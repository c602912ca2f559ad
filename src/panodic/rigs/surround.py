"""n cameras in air on a circle around the sample (paper Fig. 2b / Fig. 3 settings).

World frame: z = sample axis. Camera k sits at azimuth ``azimuth0_deg + k * 360 / n`` at
``distance_mm`` from the axis, looking at the axis (image up = +z). Defaults: the Fig. 3 setting,
four cameras 90° apart at WD 260 mm with f = 7.6 mm on the IMX179 sensor; ``fig2_point_m()``
gives the Fig. 2b optimum (five cameras at D = 74 mm, M = f / D = 0.18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import Field, model_validator

from panodic.errors import InputError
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
    LensDescription,
    RigDescription,
    describe_cameras,
    ring_layout,
)
from panodic.rigs.rig_type import RigType


@dataclass(frozen=True)
class SurroundRig:
    """Parameters of a ring of cameras in air (all overridable)."""

    n_cameras: int = 4
    distance_mm: float = 260.0
    camera_height_mm: float = 0.0
    azimuth0_deg: float = 0.0
    lens: Lens = field(default_factory=lambda: Lens(focal_length_mm=7.6))
    #: the cameras as a lab describes them (:class:`~panodic.rigs._common.CameraPlacement`, in
    #: camera order); empty: ``n_cameras`` cameras evenly on the circle (the fields above)
    placements: tuple = ()

    kind = "surround"
    #: the sample is a tube about world z that the views surround (what ``panodic rig check``
    #: draws)
    panoramic = True
    #: at most one of a camera's views is valid at any pixel (render(..., exclusive_views=))
    views_exclusive = True

    def __post_init__(self):
        object.__setattr__(self, "placements", placements_from_list(self.placements))
        if self.placements:
            object.__setattr__(self, "n_cameras", len(self.placements))
        if int(self.n_cameras) < 1:
            raise InputError(f"n_cameras must be >= 1; got {self.n_cameras}")
        if not self.distance_mm > 0:
            raise InputError(f"distance_mm must be positive; got {self.distance_mm}")

    @classmethod
    def fig2_point_m(cls) -> SurroundRig:
        """Five cameras at D = 74 mm with M = 0.18 (f = 13.32 mm), the paper's point M."""
        return cls(n_cameras=5, distance_mm=74.0, lens=Lens(focal_length_mm=0.18 * 74.0))

    def default_place(self, k: int) -> tuple[list, list]:
        """(position, aim point) of camera ``k`` on the circle (``distance_mm``, at
        ``camera_height_mm``, looking at the axis): where an unknown camera is assumed."""
        phi = math.radians(self.azimuth0_deg + k * 360.0 / self.n_cameras)
        return ([self.distance_mm * math.cos(phi), self.distance_mm * math.sin(phi),
                 self.camera_height_mm], [0.0, 0.0, self.camera_height_mm])

    def cameras(self) -> list:
        if self.placements:
            return [p.camera(*self.default_place(k)) for k, p in enumerate(self.placements)]
        return [look_at_camera(self.lens, *self.default_place(k), (0.0, 0.0, 1.0), f"cam{k + 1}")
                for k in range(self.n_cameras)]

    def views(self, wrap=None) -> list[tuple]:
        wrap = wrap or (lambda c: c)
        return [(CentralView(wrap(c)),) for c in self.cameras()]

    air_views = views

    def check_sample(self, points, name: str = "sample") -> None:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if np.hypot(pts[:, 0], pts[:, 1]).max() >= self.distance_mm:
            raise InputError(f"sample '{name}' reaches the camera circle (distance_mm = "
                             f"{self.distance_mm})")
        for k, vs in enumerate(self.views()):
            require_visible(vs, pts, k, name, "distance_mm, camera_height_mm and "
                            "lens.focal_length_mm")

    def mm_per_px(self) -> float:
        return self.lens.pixel_pitch_mm * self.distance_mm / self.lens.focal_length_mm

    def scaled(self, factor: float) -> SurroundRig:
        return replace(self, lens=self.lens.scaled(factor),
                       placements=tuple(p.scaled(factor) for p in self.placements))

    @classmethod
    def from_dict(cls, d: dict) -> SurroundRig:
        """Inverse of :meth:`to_dict` (the derived camera lists are ignored)."""
        return cls(**rig_fields_from_dict(cls, d))

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "n_cameras": self.n_cameras, "distance_mm": self.distance_mm,
             "camera_height_mm": self.camera_height_mm, "azimuth0_deg": self.azimuth0_deg,
             "lens": self.lens.to_dict(), "cameras": [c.to_dict() for c in self.cameras()]}
        if self.placements:
            d["placements"] = [p.to_dict() for p in self.placements]
        return d



# ----------------------------------------------------------------------------- the description
class SurroundDescription(RigDescription):
    """[rig] of the surround rig. World frame: the target's (z = the sample axis), as the
    calibration measures it."""

    lens: LensDescription = Field(LensDescription(focal_length_mm=7.6),
                                  description="every camera's sensor and lens")

    @model_validator(mode="after")
    def _outside_the_sample(self):
        for name, cam in self.cameras.items():
            if cam.position_mm != UNKNOWN and \
                    math.hypot(*cam.position_mm[:2]) <= self.sample_radius_mm:
                raise ValueError(f"rig.cameras.{name}.position_mm {cam.position_mm} is inside "
                                 f"the sample (rig.sample_radius_mm {self.sample_radius_mm:g} "
                                 "about the z axis)")
        return self

    def rig(self, names=None) -> SurroundRig:
        cams = self.ordered(names)
        dist, height, az0 = ring_layout(cams, (0.0, 0.0), (260.0, 0.0, 0.0))
        return SurroundRig(len(cams), dist, height, az0, self.lens.lens(),
                           tuple(c.placement(n, self.lens) for n, c in cams))

    @classmethod
    def describe(cls, rig: SurroundRig, names=None) -> SurroundDescription:
        names = list(names or [f"cam{k + 1}" for k in range(rig.n_cameras)])
        return cls(type=rig.kind, lens=LensDescription.of(rig.lens),
                   cameras=describe_cameras(rig, names, CameraDescription, (0.0, 0.0, 1.0)))


RIG_TYPE = RigType(
    name="surround",
    geometry=SurroundRig,
    description=SurroundDescription,
    runner="panodic.pipelines.run_surround:SurroundRunner",
    scene="panodic.synth.scene_ring:SURROUND_SCENE",
    summary="n cameras in air on a circle around the sample",
    template_calibration_keys=(
        "file", "intrinsics", "checkerboard_pattern", "checkerboard_inner_corners",
        "checkerboard_square_mm", "prism_dots_air_pattern", "prism_target_side_mm",
        "prism_target_height_mm", "prism_dot_pitch_mm", "prism_dot_diameter_mm"),
    template_values={
        "rig.sample_radius_mm": 6.35, "rig.sample_z_range_mm": [-3.0, 3.0],
        "calibration.checkerboard_pattern": "calibration/checkerboard_air/{camera}_pose*.tif",
        "calibration.checkerboard_square_mm": 9.3,
        "calibration.prism_dots_air_pattern": "calibration/prism_dots_air/{camera}.tif",
        "dic.subset_size_px": 41, "dic.step_px": 11, "strain.gauge_length_mm": 2.0},
    template_notes={"rig.sample_radius_mm": "nominal sample radius (crops, matching start)"},
)
