"""The 4-camera conical-mirror panoramic DIC rig (pDIC, paper Fig. 4).

World frame: origin at the cone apex, z along the cone axis toward the cameras. The concave 45°
mirror occupies ``mirror_h_range_mm``; above it an unpolished band of the same cone
(``dot_band_h_range_mm``) carries rings of calibration dots, seen directly by the cameras, outside
the panoramic annulus. A shallow water layer fills the cone up to ``water_level_mm`` (default 16 mm
above the apex: mirror and dots under water, ≈ 9 mm of water above the middle of the 3–11 mm
sample, the paper's "bath depth ≈ 10 mm"; ``None``: dry).

The four cameras are optically co-located through a 45° fold mirror and three beam splitters.
Each is modelled by its virtual (unfolded) pinhole above the apex at ``camera_height_mm``, moved
by ``b = (H - target) tan(tilt)`` along its own parallax direction (cameras 1..4: +x, +y, -x, -y)
and tilted by ``tilt_deg`` so that its axis meets the cone axis at ``target_height_mm``. A camera
whose path has an odd number of plane reflections (``reflections``; default: the fold mirror for
camera 1, fold mirror + one splitter reflection for cameras 2–4 **[proposal]**) is built as the
real camera behind the fold mirror (``optics.views.MirroredCamera``): its image is flipped in x,
exactly as a real fold mirror flips it. Each camera has two views: via the cone mirror (the
annulus) and direct (the dot band and the central top view).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import Field, field_validator, model_validator

from panodic.constants import N_WATER
from panodic.errors import InputError
from panodic.optics.cone_mirror import ConeMirrorView
from panodic.optics.flat import FlatInterface, LayeredView
from panodic.optics.surfaces import Cone, Plane
from panodic.optics.views import CentralView, MirroredCamera
from panodic.rigs._common import (
    Lens,
    look_at_camera,
    placements_from_list,
    require_visible,
    rig_fields_from_dict,
    unmirror_camera,
)
from panodic.rigs.description import (
    UNKNOWN,
    CameraDescription,
    Described,
    LensDescription,
    RigDescription,
    describe_cameras,
    finite_vector,
    mean_or,
)
from panodic.rigs.rig_type import RigType


@dataclass(frozen=True)
class ConicalRig:
    """Parameters of the pDIC rig (all overridable; see the module docstring)."""

    half_angle_deg: float = 45.0
    mirror_h_range_mm: tuple[float, float] = (1.5, 12.0)
    dot_band_h_range_mm: tuple[float, float] = (12.5, 15.0)
    dot_rings: int = 3
    dots_per_ring: int = 36
    dot_diameter_mm: float = 0.4
    camera_height_mm: float = 200.0
    target_height_mm: float = 7.0
    tilt_deg: float = 1.0
    water_level_mm: float | None = 16.0
    n_liquid: float = N_WATER
    reflections: tuple[int, int, int, int] = (1, 2, 2, 2)
    fold_offset_mm: float = 60.0
    lens: Lens = field(default_factory=lambda: Lens(focal_length_mm=20.0, f_number=11.0))
    #: the cameras as a lab describes them (:class:`~panodic.rigs._common.CameraPlacement`: the
    #: unfolded pinholes above the apex, ``mirrored`` for an odd number of plane mirrors), in
    #: camera order; empty: the four parallax cameras of the fields above
    placements: tuple = ()

    kind = "conical"
    #: the sample is a tube about world z that the views surround (what ``panodic rig check``
    #: draws)
    panoramic = True
    #: at most one of a camera's views is valid at any pixel (render(..., exclusive_views=))
    views_exclusive = False
    n_cameras = 4

    def __post_init__(self):
        object.__setattr__(self, "placements", placements_from_list(self.placements))
        if self.placements:
            if len(self.placements) != 4:
                raise InputError(f"the conical rig has 4 cameras; got {len(self.placements)}")
            object.__setattr__(self, "reflections",
                               tuple(1 if p.mirrored else 0 for p in self.placements))
        if not 0 < self.half_angle_deg < 90:
            raise InputError(f"half_angle_deg must lie in (0, 90); got {self.half_angle_deg}")
        h0, h1 = self.mirror_h_range_mm
        d0, d1 = self.dot_band_h_range_mm
        if not 0 <= h0 < h1 <= d0 < d1:
            raise InputError("need 0 <= mirror_h_range_mm[0] < [1] <= dot_band_h_range_mm[0] < [1];"
                             f" got {self.mirror_h_range_mm}, {self.dot_band_h_range_mm}")
        if self.fold_height_mm() <= d1:
            raise InputError("camera_height_mm must exceed the cone top + fold_offset_mm")
        if self.water_level_mm is not None and not (d1 < self.water_level_mm
                                                   < self.fold_height_mm()):
            raise InputError(f"water_level_mm ({self.water_level_mm}) must lie above the cone "
                             f"({d1} mm) and below the fold mirror (or be None: no water)")
        if len(self.reflections) != 4:
            raise InputError("reflections must give 4 counts (cameras 1..4)")

    @property
    def half_angle_rad(self) -> float:
        return math.radians(self.half_angle_deg)

    def mirror(self) -> Cone:
        return Cone(np.zeros(3), np.array([0.0, 0.0, 1.0]), self.half_angle_rad,
                    tuple(self.mirror_h_range_mm))

    def water_surface(self) -> Plane | None:
        if self.water_level_mm is None:
            return None
        return Plane([0.0, 0.0, self.water_level_mm], [0.0, 0.0, 1.0])

    def fold_height_mm(self) -> float:
        """Height of the fold mirror on the axis: ``fold_offset_mm`` below the lowest camera.
        (Where it is does not change the images: a camera behind it is built as the mirror
        image of its unfolded pinhole.)"""
        if not self.placements:
            return self.camera_height_mm - self.fold_offset_mm
        low = min(float(c.center[2]) for c in self.virtual_cameras())
        top = max(self.dot_band_h_range_mm[1], self.water_level_mm or 0.0)
        return max(low - self.fold_offset_mm, 0.5 * (top + low))

    def fold_plane(self) -> Plane:
        z = self.fold_height_mm()
        return Plane([0.0, 0.0, z], [-1.0 / math.sqrt(2), 0.0, 1.0 / math.sqrt(2)])

    @property
    def parallax_mm(self) -> float:
        lever = self.camera_height_mm - self.target_height_mm
        return lever * math.tan(math.radians(self.tilt_deg))

    def default_place(self, k: int) -> tuple[list, list]:
        """(position, aim point) of camera ``k`` (0..3): its pinhole at ``camera_height_mm``,
        ``parallax_mm`` off the axis toward +x, +y, -x, -y, aiming at the axis point at
        ``target_height_mm``: where an unknown camera is assumed."""
        b, phi = self.parallax_mm, float(np.deg2rad(90.0 * k))
        return ([b * math.cos(phi), b * math.sin(phi), self.camera_height_mm],
                [0.0, 0.0, self.target_height_mm])

    def virtual_cameras(self) -> list:
        """The unfolded pinholes above the cone (proper cameras, unflipped images)."""
        if self.placements:
            return [p.camera(*self.default_place(k)) for k, p in enumerate(self.placements)]
        return [look_at_camera(self.lens, *self.default_place(k), (0.0, 1.0, 0.0), f"cam{k + 1}")
                for k in range(4)]

    def cameras(self) -> list:
        """Camera-like models as the sensors see: flipped (behind the fold mirror) where odd."""
        out = []
        for cam, n_refl in zip(self.virtual_cameras(), self.reflections, strict=True):
            out.append(cam if n_refl % 2 == 0 else unmirror_camera(cam, self.fold_plane()))
        return out

    def _camera_like(self, k, wrap):
        cam = wrap(self.cameras()[k])
        return cam if self.reflections[k] % 2 == 0 else MirroredCamera(cam, self.fold_plane())

    def direct_view(self, cam):
        ws = self.water_surface()
        if ws is None:
            return CentralView(cam)
        return LayeredView(cam, [FlatInterface(ws, 1.0, self.n_liquid)])

    def views(self, wrap=None) -> list[tuple]:
        """Per camera ``(cone-mirror view, direct view)`` (render with the list: mirror first)."""
        wrap = wrap or (lambda c: c)
        out = []
        for k in range(4):
            cam = self._camera_like(k, wrap)
            out.append((ConeMirrorView(cam, self.mirror(), self.water_surface(), self.n_liquid),
                        self.direct_view(cam)))
        return out

    def measuring_views(self, wrap=None) -> list[tuple]:
        """Per camera ``(cone-mirror view,)``: the view the sample is measured in."""
        return [vs[:1] for vs in self.views(wrap)]

    def calibration_views(self, wrap=None) -> list[tuple]:
        """Per camera ``(direct view,)``: what the dot-band calibration image is made of."""
        wrap = wrap or (lambda c: c)
        return [(self.direct_view(self._camera_like(k, wrap)),) for k in range(4)]

    def check_sample(self, points, name: str = "sample") -> None:
        """The sample must sit inside the mirror (rho < h tan beta), under water, in view."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        rho = np.hypot(pts[:, 0], pts[:, 1])
        h0, h1 = self.mirror_h_range_mm
        if np.any(rho >= pts[:, 2] * math.tan(self.half_angle_rad)) or pts[:, 2].max() > h1:
            raise InputError(f"sample '{name}' does not fit inside the cone mirror: it must stay "
                             f"within rho < z tan(half_angle_deg) and z <= mirror_h_range_mm[1] = "
                             f"{h1} mm (reaches rho {rho.max():.2f} mm, z {pts[:, 2].min():.2f}.."
                             f"{pts[:, 2].max():.2f} mm)")
        if self.water_level_mm is not None and pts[:, 2].max() >= self.water_level_mm:
            raise InputError(f"sample '{name}' sticks out of the water (water_level_mm = "
                             f"{self.water_level_mm})")
        for k, vs in enumerate(self.views()):
            require_visible(vs[:1], pts, k, name, "camera_height_mm, tilt_deg, target_height_mm "
                            "and lens.focal_length_mm")

    def mm_per_px_axial(self, z_mm: float | None = None) -> float:
        """Approximate sample-axial mm per image pixel via the 45° mirror at height z."""
        z = self.target_height_mm if z_mm is None else z_mm
        return self.lens.pixel_pitch_mm * (self.camera_height_mm - z) / self.lens.focal_length_mm

    def scaled(self, factor: float) -> ConicalRig:
        return replace(self, lens=self.lens.scaled(factor),
                       placements=tuple(p.scaled(factor) for p in self.placements))

    @classmethod
    def from_dict(cls, d: dict) -> ConicalRig:
        """Inverse of :meth:`to_dict` (the derived camera lists are ignored)."""
        return cls(**rig_fields_from_dict(cls, d))

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in (
            "half_angle_deg", "mirror_h_range_mm", "dot_band_h_range_mm", "dot_rings",
            "dots_per_ring", "dot_diameter_mm", "camera_height_mm", "target_height_mm",
            "tilt_deg", "water_level_mm", "n_liquid", "reflections", "fold_offset_mm")}
        d = {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
        d["lens"] = self.lens.to_dict()
        if self.placements:
            d["placements"] = [p.to_dict() for p in self.placements]
        d["kind"] = self.kind
        d["virtual_cameras"] = [c.to_dict() for c in self.virtual_cameras()]
        d["cameras"] = [c.to_dict() for c in self.cameras()]
        d["image_flipped_x"] = [bool(n % 2) for n in self.reflections]
        return d



# ----------------------------------------------------------------------------- the description
def _r(v: float) -> float:
    """A derived length as a person would type it (12 significant digits)."""
    return float(f"{v:.12g}")


class ConeDescription(Described):
    """[rig.cone]: the machined cone: its polished mirror band and, above it, the unpolished
    band engraved with rings of calibration dots (radii about the cone axis)."""

    half_angle_deg: float = Field(45.0, gt=0.0, lt=90.0, description="half-angle of the cone "
                                  "(45: the mirror shows the sample's side to the cameras above)")
    mirror_radius_range_mm: list[float] = Field(
        [1.5, 12.0], description="radius of the mirror band at its lower and upper edge")
    dot_band_radius_range_mm: list[float] = Field(
        [12.5, 15.0], description="radius of the dot band at its lower and upper edge")
    dot_rings: int = Field(3, ge=1, description="rings of dots, equally spaced across the band")
    dots_per_ring: int = Field(36, ge=3, description="dots per ring, equally spaced (the first "
                               "half a spacing past -x, counter-clockwise seen from above)")
    dot_diameter_mm: float = Field(0.4, gt=0.0, description="dot diameter")
    apex_mm: list[float] = Field([0.0, 0.0, 0.0], description="position of the apex [x, y, z] "
                                 "in the frame of the camera positions (the cone axis is +z)")

    @field_validator("mirror_radius_range_mm", "dot_band_radius_range_mm", mode="before")
    @classmethod
    def _range(cls, v):
        lo, hi = finite_vector(v, 2, "[lower, upper] radius in mm")
        if not 0.0 <= lo < hi:
            raise ValueError("must be [lower, upper] radius in mm, 0 <= lower < upper")
        return [lo, hi]

    @field_validator("apex_mm", mode="before")
    @classmethod
    def _apex(cls, v):
        return finite_vector(v, 3, "[x, y, z] in mm")

    def heights_mm(self, radii) -> tuple[float, float]:
        t = math.tan(math.radians(self.half_angle_deg))
        return (radii[0] / t, radii[1] / t)


class LiquidDescription(Described):
    """[rig.liquid]: the liquid layer in the cone (mirror and dots under it)."""

    filled: bool = Field(True, description="the cone holds a liquid layer (false: dry)")
    level_mm: float = Field(16.0, gt=0.0, description="height of the liquid surface above the "
                            "apex")
    n_liquid: float = Field(N_WATER, ge=1.0, description="refractive index of the liquid "
                            "(water 1.333)")


class ConicalCameraDescription(CameraDescription):
    """[rig.cameras.NAME] of the conical rig: the camera's unfolded pinhole (as if the fold
    mirror and beam splitters were not there) above the cone."""

    position_mm: list[float] | str = Field(
        UNKNOWN, description='unfolded centre of projection [x, y, z] above the apex, or '
        '"unknown" (assumed at its default place)')
    up: list[float] = Field([0.0, 1.0, 0.0], description="world direction that appears upward "
                            "in the image (unfolded)")
    mirrored: bool = Field(False, description="the image is seen through an odd number of "
                           "plane mirrors (flipped left-right)")


class ConicalDescription(RigDescription):
    """[rig] of the conical-mirror rig. World frame of the positions: any, with the cone's apex
    at ``rig.cone.apex_mm`` and its axis along +z (the calibration's frame is the cone's)."""

    camera_model = ConicalCameraDescription

    lens: LensDescription = Field(LensDescription(focal_length_mm=20.0, f_number=11.0),
                                  description="every camera's sensor and lens")
    cameras: dict[str, ConicalCameraDescription] = Field(
        {}, description="one per camera of images.cameras, named after it (none: all "
        "unknown)")
    cone: ConeDescription = Field(ConeDescription(), description="the cone mirror")
    liquid: LiquidDescription = Field(LiquidDescription(), description="the liquid layer")

    @model_validator(mode="after")
    def _fits(self):
        c = self.cone
        if c.mirror_radius_range_mm[1] > c.dot_band_radius_range_mm[0]:
            raise ValueError(f"rig.cone.mirror_radius_range_mm {c.mirror_radius_range_mm} must "
                             "end at or below the start of rig.cone.dot_band_radius_range_mm "
                             f"{c.dot_band_radius_range_mm} (the dot band lies above the mirror)")
        h0, h1 = c.heights_mm(c.mirror_radius_range_mm)
        top = c.heights_mm(c.dot_band_radius_range_mm)[1]
        level = self.liquid.level_mm if self.liquid.filled else None
        if level is not None and level <= top:
            raise ValueError(f"rig.liquid.level_mm {level:g} must lie above the cone's top "
                             f"({top:.3g} mm above the apex: the dot band's upper edge)")
        apex = np.asarray(c.apex_mm)
        for name, cam in self.cameras.items():
            if cam.position_mm != UNKNOWN and cam.position_mm[2] - apex[2] <= (level or top):
                raise ValueError(f"rig.cameras.{name}.position_mm {cam.position_mm} must lie "
                                 f"above the {'liquid' if level else 'cone'} "
                                 f"({(level or top):.3g} mm above rig.cone.apex_mm)")
        if self.sample_z_range_mm:
            z0, z1 = self.sample_z_range_mm
            r = self.sample_radius_mm
            t = math.tan(math.radians(c.half_angle_deg))
            if z0 < h0 or z1 > h1:
                raise ValueError(f"rig.sample_z_range_mm {self.sample_z_range_mm} lies outside "
                                 f"the mirror band ({h0:.3g} to {h1:.3g} mm above the apex, from "
                                 "rig.cone.mirror_radius_range_mm): the mirror shows only the "
                                 "sample's part at the band's heights")
            if r >= z0 * t:
                raise ValueError(f"rig.sample_radius_mm {r:g} does not fit inside the cone at "
                                 f"the sample's lowest height {z0:g} mm (the cone's radius there "
                                 f"is {z0 * t:.3g} mm)")
            if level is not None and z1 >= level:
                raise ValueError(f"rig.sample_z_range_mm {self.sample_z_range_mm} sticks out of "
                                 f"the liquid (rig.liquid.level_mm {level:g})")
        return self

    def summary_lines(self) -> list[str]:
        c, q = self.cone, self.liquid
        h = c.heights_mm(c.mirror_radius_range_mm)
        d = c.heights_mm(c.dot_band_radius_range_mm)
        liquid = (f"liquid n {q.n_liquid:.4f} up to {q.level_mm:.2f} mm" if q.filled
                  else "dry (no liquid)")
        return [f"cone: half-angle {c.half_angle_deg:.2f} deg, mirror radius "
                f"{c.mirror_radius_range_mm[0]:.2f}..{c.mirror_radius_range_mm[1]:.2f} mm (heights "
                f"{h[0]:.2f}..{h[1]:.2f} mm), dot band {c.dot_rings} x {c.dots_per_ring} dots of "
                f"{c.dot_diameter_mm:.2f} mm at heights {d[0]:.2f}..{d[1]:.2f} mm; {liquid}"]

    def rig(self, names=None) -> ConicalRig:
        cams = self.ordered(names)
        c = self.cone
        apex = np.asarray(c.apex_mm, float)
        known = [(np.asarray(d.position_mm) - apex, None if d.aim_mm == UNKNOWN else
                  np.asarray(d.aim_mm) - apex) for _, d in cams if d.position_mm != UNKNOWN]
        height = mean_or([p[2] for p, _ in known], 200.0)
        target = mean_or([a[2] for _, a in known if a is not None], 7.0)
        tilt = mean_or([math.degrees(math.atan2(math.hypot(p[0], p[1]), p[2] - target))
                        for p, _ in known], 1.0)
        return ConicalRig(
            half_angle_deg=c.half_angle_deg,
            mirror_h_range_mm=c.heights_mm(c.mirror_radius_range_mm),
            dot_band_h_range_mm=c.heights_mm(c.dot_band_radius_range_mm),
            dot_rings=c.dot_rings, dots_per_ring=c.dots_per_ring,
            dot_diameter_mm=c.dot_diameter_mm, camera_height_mm=height,
            target_height_mm=target, tilt_deg=tilt,
            water_level_mm=self.liquid.level_mm if self.liquid.filled else None,
            n_liquid=self.liquid.n_liquid, lens=self.lens.lens(),
            placements=tuple(d.placement(n, self.lens, apex, d.mirrored) for n, d in cams))

    @classmethod
    def describe(cls, rig: ConicalRig, names=None) -> ConicalDescription:
        names = list(names or [f"cam{k + 1}" for k in range(4)])
        t = math.tan(rig.half_angle_rad)
        cone = ConeDescription(
            half_angle_deg=rig.half_angle_deg,
            mirror_radius_range_mm=[_r(h * t) for h in rig.mirror_h_range_mm],
            dot_band_radius_range_mm=[_r(h * t) for h in rig.dot_band_h_range_mm],
            dot_rings=rig.dot_rings, dots_per_ring=rig.dots_per_ring,
            dot_diameter_mm=rig.dot_diameter_mm)
        water = rig.water_level_mm
        liquid = LiquidDescription(filled=water is not None,
                                   level_mm=16.0 if water is None else float(water),
                                   n_liquid=rig.n_liquid)
        return cls(type=rig.kind, lens=LensDescription.of(rig.lens), cone=cone, liquid=liquid,
                   cameras=describe_cameras(rig, names, ConicalCameraDescription,
                                            (0.0, 1.0, 0.0),
                                            lambda k: {"mirrored": bool(rig.reflections[k] % 2)}))


RIG_TYPE = RigType(
    name="conical",
    geometry=ConicalRig,
    description=ConicalDescription,
    runner="panodic.pipelines.run_conical:ConicalRunner",
    scene="panodic.synth.scene_conical:SCENE",
    summary="four cameras and a conical mirror (pDIC of murine arteries)",
    n_cameras=4,
    calibration_methods=("dlt", "exact"),
    template_calibration_keys=("file", "images_pattern", "method", "intrinsics",
                               "checkerboard_pattern", "checkerboard_inner_corners",
                               "checkerboard_square_mm"),
    template_values={"rig.sample_radius_mm": 0.0, "rig.sample_z_range_mm": [],
                     "calibration.images_pattern": "calibration/cone_dots_water/{camera}.tif",
                     "calibration.method": "dlt",
                     "calibration.checkerboard_pattern":
                         "calibration/checkerboard_air/{camera}_pose*.tif",
                     "dic.subset_size_px": 21, "dic.step_px": 2,
                     "morph.control_points": [10, 24], "morph.max_iterations": 3,
                     "strain.gauge_length_mm": 0.3},
    template_notes={"calibration.method": "conical: dlt | exact",
                    "calibration.intrinsics": "in-air lenses: rig (the description file's) | "
                    "checkerboard (Zhang on each camera's boards; images through the fold "
                    "mirror are flipped first)",
                    "rig.sample_radius_mm": "nominal sample radius (0 = unknown; the cone ROI "
                    "needs it)",
                    "dic.subset_size_px": "odd; conical: surface-chart px (one chart px = one "
                    "image px along the sample's axis and the same length around it)",
                    "dic.step_px": "grid spacing, chart px",
                    "morph.control_points": "the stiff start field's control points (along "
                    "the sample's axis, around it)",
                    "morph.max_iterations": "conical: rounds of the field-guided DIC"},
)
