"""Two cameras in air looking at one surface: the stereo-DIC rig (planar biaxial, flat patches,
any surface both cameras see).

World frame of the nominal rig (the twin and ``panodic synth``): origin at the point both
optical axes meet, z toward the cameras (the normal of a flat sample), x along the baseline
(camera 1 on the -x side), y up in both images. Each camera sits at ``distance_mm`` from the
origin, its axis tilted by half the ``stereo_angle_deg`` about y. A measured rig takes its
cameras from its calibration (checkerboard or dot-grid pairs, a 3-D target, or an imported
VIC-3D / DICe / OpenCV / MultiDIC / pyvale file) and measures in that calibration's frame.

The defaults are a common laboratory pair: 5 MP sensors (2448 x 2048 px of 3.45 um), 35 mm
lenses at 300 mm (0.030 mm/px, a 72 x 61 mm field), 25 deg between the axes and a real lens'
barrel distortion (k1 = -0.05) that the calibration must find.

:class:`StereoCalibrationKeys` are the rig's own [calibration] keys (the 3-D target and the
board type); the multi-view rig (:mod:`panodic.rigs.multiview`) uses them too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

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
    mean_or,
)
from panodic.rigs.rig_type import RigKeys, RigType

__all__ = ["StereoRig", "StereoCalibrationKeys", "StereoStrainKeys", "RIG_TYPE",
           "MACHINE_VISION_LENS"]

#: A 5 MP machine-vision camera with a 35 mm lens and a little barrel distortion.
MACHINE_VISION_LENS = Lens(focal_length_mm=35.0, pixel_pitch_mm=0.00345, image_size=(2448, 2048),
                           dist=(-0.05, 0.0, 0.0, 0.0, 0.0), f_number=8.0)


@dataclass(frozen=True)
class StereoRig:
    """Nominal geometry of a stereo pair (all overridable; see the module docstring)."""

    distance_mm: float = 300.0
    stereo_angle_deg: float = 25.0
    lens: Lens = field(default_factory=lambda: MACHINE_VISION_LENS)
    #: the cameras as a lab describes them (:class:`~panodic.rigs._common.CameraPlacement`, in
    #: camera order); empty: the two cameras of the fields above
    placements: tuple = ()

    kind = "stereo"
    #: the sample is a tube about world z that the views surround (what ``panodic rig check``
    #: draws)
    panoramic = False
    n_cameras = 2
    #: one view per camera
    views_exclusive = True

    def __post_init__(self):
        object.__setattr__(self, "placements", placements_from_list(self.placements))
        if self.placements and len(self.placements) != 2:
            raise InputError(f"the stereo rig has 2 cameras; got {len(self.placements)}")
        if not self.distance_mm > 0:
            raise InputError(f"distance_mm must be positive; got {self.distance_mm}")
        if not 0 < self.stereo_angle_deg < 120:
            raise InputError(f"stereo_angle_deg must lie in (0, 120); got "
                             f"{self.stereo_angle_deg}")

    def default_place(self, k: int) -> tuple[list, list]:
        """(position, aim point) of camera ``k`` (0: the -x side): ``distance_mm`` from the
        origin, half the stereo angle off z, looking at the origin: where an unknown camera is
        assumed."""
        half = math.radians(0.5 * self.stereo_angle_deg)
        sign = -1.0 if k == 0 else 1.0
        return ([self.distance_mm * sign * math.sin(half), 0.0,
                 self.distance_mm * math.cos(half)], [0.0, 0.0, 0.0])

    def cameras(self) -> list:
        if self.placements:
            return [p.camera(*self.default_place(k)) for k, p in enumerate(self.placements)]
        return [look_at_camera(self.lens, *self.default_place(k), (0.0, 1.0, 0.0), f"cam{k + 1}")
                for k in range(2)]

    def views(self, wrap=None) -> list[tuple]:
        wrap = wrap or (lambda c: c)
        return [(CentralView(wrap(c)),) for c in self.cameras()]

    def check_sample(self, points, name: str = "sample") -> None:
        """Raise InputError when a camera sees none of the sample's points."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        for k, vs in enumerate(self.views()):
            require_visible(vs, pts, k, name, "distance_mm, stereo_angle_deg and "
                            "lens.focal_length_mm")

    def mm_per_px(self) -> float:
        """Object-side pixel size at the origin, mm."""
        return self.lens.pixel_pitch_mm * self.distance_mm / self.lens.focal_length_mm

    def field_of_view_mm(self) -> tuple[float, float]:
        """(width, height) of the field at the origin, mm."""
        w, h = self.lens.image_size
        return w * self.mm_per_px(), h * self.mm_per_px()

    def scaled(self, factor: float) -> StereoRig:
        """The same rig with ``factor`` times the pixels per side (fast tests: factor < 1)."""
        return replace(self, lens=self.lens.scaled(factor),
                       placements=tuple(p.scaled(factor) for p in self.placements))

    @classmethod
    def from_dict(cls, d: dict) -> StereoRig:
        """Inverse of :meth:`to_dict` (the derived camera list is ignored)."""
        return cls(**rig_fields_from_dict(cls, d))

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "distance_mm": self.distance_mm,
             "stereo_angle_deg": self.stereo_angle_deg, "lens": self.lens.to_dict(),
             "cameras": [c.to_dict() for c in self.cameras()]}
        if self.placements:
            d["placements"] = [p.to_dict() for p in self.placements]
        return d


# ----------------------------------------------------------------------------- the description
class StereoCameraDescription(CameraDescription):
    """[rig.cameras.NAME] of the stereo rig (image up: +y of the nominal frame)."""

    up: list[float] = Field([0.0, 1.0, 0.0], description="world direction that appears upward "
                            "in the image")


class StereoDescription(RigDescription):
    """[rig] of the stereo rig. World frame of the positions: origin where the optical axes
    meet, z toward the cameras, x along the baseline (camera 1 on the -x side); a calibration
    measures in its own frame."""

    camera_model = StereoCameraDescription

    lens: LensDescription = Field(LensDescription.of(MACHINE_VISION_LENS),
                                  description="every camera's sensor and lens")
    cameras: dict[str, StereoCameraDescription] = Field(
        {}, description="one per camera of images.cameras, named after it (none: all "
        "unknown)")

    def rig(self, names=None) -> StereoRig:
        cams = self.ordered(names)
        known = [np.subtract(c.position_mm, c.aim_mm if c.aim_mm != UNKNOWN else [0, 0, 0])
                 for _, c in cams if c.position_mm != UNKNOWN]
        dist = mean_or([np.linalg.norm(v) for v in known], 300.0)
        angle = 25.0
        if len(known) == 2:
            cos = float(known[0] @ known[1]) / (np.linalg.norm(known[0]) * np.linalg.norm(known[1]))
            angle = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
            if not 0 < angle < 120:
                raise ValueError(f"rig.cameras: the two cameras' optical axes are {angle:.1f} deg "
                                 "apart; a stereo pair needs between 0 and 120 deg")
        return StereoRig(dist, angle, self.lens.lens(),
                         tuple(c.placement(n, self.lens) for n, c in cams))

    @classmethod
    def describe(cls, rig: StereoRig, names=None) -> StereoDescription:
        names = list(names or ["cam1", "cam2"])
        return cls(type=rig.kind, lens=LensDescription.of(rig.lens),
                   cameras=describe_cameras(rig, names, StereoCameraDescription,
                                            (0.0, 1.0, 0.0)))


class StereoCalibrationKeys(RigKeys):
    """[calibration] keys of the stereo and multi-view rigs: the board type and a 3-D target."""

    board_type: Literal["checkerboard", "dot_grid"] = Field(
        "checkerboard", description="the boards of checkerboard_pattern, each seen by every "
        "camera in one pose: checkerboard (inner corners) | dot_grid (a grid of dots found by "
        "panodic; checkerboard_inner_corners = dots per row, per column; checkerboard_square_mm "
        "= their pitch)")
    target_file: str = Field(
        "", description="a 3-D calibration target instead of boards: its dots as CSV (id, x, y, "
        "z mm, e.g. MultiDIC's calibrationObject_P3d_20x14x3.csv); one image per camera: "
        "images_pattern")
    target_grid: list[int] = Field(
        [], description="[rows, columns] of the target's dots, the file listing them row by row "
        "(the columns of a cylinder target, as MultiDIC's)")
    target_center_columns: list[int] = Field(
        [], description="per camera (images.cameras order), the printed 1-based label of the "
        "target column nearest the image centre (the columns look alike)")
    target_dot_size_px: float = Field(
        0.0, ge=0.0, description="largest dot diameter in the target images (0 = 1/40 of the "
        "image width)")
    target_model: Literal["pinhole", "dlt"] = Field(
        "pinhole", description="pinhole: PnP from the intrinsics, then K, distortion and pose "
        "refined on the target (measured pixels) | dlt: one 11-parameter DLT per camera on the "
        "undistorted dots (MultiDIC's model)")

    @field_validator("target_grid", mode="before")
    @classmethod
    def _grid(cls, v):
        if v and not (isinstance(v, list) and len(v) == 2 and all(
                isinstance(x, int) and not isinstance(x, bool) and x >= 2 for x in v)):
            raise ValueError("must be [rows, columns], two integers >= 2 (e.g. [20, 14])")
        return v

    @model_validator(mode="after")
    def _target_rules(self):
        if self.target_file:
            missing = [k for k in ("target_grid", "target_center_columns")
                       if not getattr(self, k)]
            if missing or not getattr(self, "images_pattern", "x"):
                names = ", ".join(f"calibration.{k}" for k in
                                  [*missing, *([] if getattr(self, "images_pattern", "x")
                                               else ["images_pattern"])])
                raise ValueError(f"calibration.target_file needs {names} (the target's images, "
                                 "its dot grid and each camera's centre column)")
        return self


class StereoStrainKeys(RigKeys):
    """[strain] keys of the stereo rig: which surface the strain components refer to."""

    surface: Literal["auto", "plane", "cylinder"] = Field(
        "auto", description="plane: components along the reference surface's plane (E_xx, E_yy,"
        " E_xy; a plate, a stepped part) | cylinder: about a fitted axis (E_cc, E_aa; a tube) | "
        "auto: cylinder when a fitted cylinder leaves under a fifth of a plane's residual")


RIG_TYPE = RigType(
    name="stereo",
    geometry=StereoRig,
    description=StereoDescription,
    runner="panodic.pipelines.run_stereo:StereoRunner",
    scene="panodic.synth.scene_stereo:STEREO_SCENE",
    summary="two cameras in air looking at one surface (stereo DIC: planar biaxial, flat "
            "patches)",
    n_cameras=2,
    template_calibration_keys=(
        "file", "intrinsics", "checkerboard_pattern", "checkerboard_inner_corners",
        "checkerboard_square_mm", "board_type", "images_pattern", "target_file", "target_grid",
        "target_center_columns", "target_dot_size_px", "target_model"),
    template_values={
        "images.cameras": ["cam1", "cam2"],
        "calibration.intrinsics": "checkerboard",
        "calibration.checkerboard_pattern": "calibration/checkerboard_air/{camera}_pose*.tif",
        "calibration.checkerboard_square_mm": 4.5,
        "dic.subset_size_px": 31, "dic.step_px": 10, "strain.gauge_length_mm": 2.0,
        "mechanics.enabled": False},
    template_notes={
        "calibration.file": "a calibration file: panodic's (`panodic calibrate rig`) or "
        "another tool's (VIC-3D, DICe, OpenCV, MultiDIC, pyvale), or calibrate from the boards "
        "or the 3-D target below",
        "calibration.intrinsics": "checkerboard: calibrate from the boards of "
        "checkerboard_pattern (each pose seen by both cameras, paired by file name) | rig: the "
        "[rig] tables' cameras as they are (a twin's exact cameras: a convenience of panodic "
        "synth)",
        "calibration.images_pattern": "the 3-D target's image per camera ({camera})",
        "mechanics.enabled": "a tube's diameter, stretches and stresses: false for a plate or "
        "a patch (true only for a tube both cameras see)"},
    config_keys={"calibration": StereoCalibrationKeys, "strain": StereoStrainKeys},
)
