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

from panodic.constants import N_WATER
from panodic.errors import InputError
from panodic.optics.cone_mirror import ConeMirrorView
from panodic.optics.flat import FlatInterface, LayeredView
from panodic.optics.surfaces import Cone, Plane
from panodic.optics.views import CentralView, MirroredCamera
from panodic.rigs._common import (
    Lens,
    look_at_camera,
    require_visible,
    rig_fields_from_dict,
    unmirror_camera,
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

    kind = "conical"
    #: at most one of a camera's views is valid at any pixel (render(..., exclusive_views=))
    views_exclusive = False
    n_cameras = 4

    def __post_init__(self):
        if not 0 < self.half_angle_deg < 90:
            raise InputError(f"half_angle_deg must lie in (0, 90); got {self.half_angle_deg}")
        h0, h1 = self.mirror_h_range_mm
        d0, d1 = self.dot_band_h_range_mm
        if not 0 <= h0 < h1 <= d0 < d1:
            raise InputError("need 0 <= mirror_h_range_mm[0] < [1] <= dot_band_h_range_mm[0] < [1];"
                             f" got {self.mirror_h_range_mm}, {self.dot_band_h_range_mm}")
        if self.camera_height_mm <= d1 + self.fold_offset_mm:
            raise InputError("camera_height_mm must exceed the cone top + fold_offset_mm")
        if self.water_level_mm is not None and not (d1 < self.water_level_mm
                                                   < self.camera_height_mm - self.fold_offset_mm):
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

    def fold_plane(self) -> Plane:
        z = self.camera_height_mm - self.fold_offset_mm
        return Plane([0.0, 0.0, z], [-1.0 / math.sqrt(2), 0.0, 1.0 / math.sqrt(2)])

    @property
    def parallax_mm(self) -> float:
        lever = self.camera_height_mm - self.target_height_mm
        return lever * math.tan(math.radians(self.tilt_deg))

    def virtual_cameras(self) -> list:
        """The unfolded pinholes above the cone (proper cameras, unflipped images)."""
        b = self.parallax_mm
        cams = []
        for k, phi in enumerate(np.deg2rad([0.0, 90.0, 180.0, 270.0])):
            c = [b * math.cos(phi), b * math.sin(phi), self.camera_height_mm]
            cams.append(look_at_camera(self.lens, c, [0.0, 0.0, self.target_height_mm],
                                       (0.0, 1.0, 0.0), f"cam{k + 1}"))
        return cams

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
        return replace(self, lens=self.lens.scaled(factor))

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
        d["kind"] = self.kind
        d["virtual_cameras"] = [c.to_dict() for c in self.virtual_cameras()]
        d["cameras"] = [c.to_dict() for c in self.cameras()]
        d["image_flipped_x"] = [bool(n % 2) for n in self.reflections]
        return d


RIG_TYPE = RigType(
    name="conical",
    geometry=ConicalRig,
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
