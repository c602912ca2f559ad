"""The conical rig's twin scene: the murine artery (or a calibrated 1 mm cylinder) inside the
cone, the cone's dot band rendered with every image, the cone dots as calibration target.

The speckle is isotropic on the wall, as an airbrush paints it (``texture="isotropic"``, the
default): the cone mirror magnifies the circumference about ``z / r`` (~14 x at mid height) more
than the axis, so it images as circumferential streaks (:func:`cone_speckle_size` gives their
size in um and px). ``texture="prestretched"`` paints dots ``CONE_U_SCALE`` times narrower
around the circumference (:class:`~panodic.synth.texture.StretchedTexture`), which image as
round blobs: no lab can paint that on an artery; it is kept for comparisons only.
"""

from __future__ import annotations

import math

import numpy as np

from panodic.errors import InputError
from panodic.optics.views import CentralView
from panodic.synth.samples import Pose, artery_segment, cylinder
from panodic.synth.scenes import CalibrationTarget
from panodic.synth.targets import cone_dot_band
from panodic.synth.texture import SpeckleTexture, StretchedTexture

__all__ = ["CONE_TEXTURES", "CONE_U_SCALE", "cone_speckle", "cone_speckle_size",
           "describe_cone_speckle", "ConicalScene", "SCENE"]

#: Speckle textures of the conical rig's samples (the first is the default): "isotropic" =
#: round dots on the wall, as an airbrush paints them; "prestretched" = dots ``CONE_U_SCALE`` x
#: narrower around the circumference, round in the image (not physical).
CONE_TEXTURES = ("isotropic", "prestretched")
#: Circumferential narrowing of the "prestretched" texture.
CONE_U_SCALE = 12.0


def cone_speckle(dot_mm: float, radius_mm: float, seed: int = 0, texture: str = "isotropic",
                 u_scale: float = CONE_U_SCALE):
    """Speckle for a tube of ``radius_mm`` in the conical rig, periodic around it.

    ``texture`` "isotropic" (default): round dots of ``dot_mm`` FWHM, as airbrushed on the wall.
    "prestretched": dots of ``dot_mm`` along the axis, ``u_scale`` times narrower around the
    circumference, so that they image as round blobs (not physical; see :data:`CONE_TEXTURES`).
    """
    if texture not in CONE_TEXTURES:
        raise InputError(f"texture must be one of {list(CONE_TEXTURES)}; got {texture!r}")
    if texture == "isotropic":
        return SpeckleTexture(dot_mm, density=0.6, seed=seed, period_u_mm=2 * math.pi * radius_mm)
    base = SpeckleTexture(dot_mm, density=0.6, seed=seed,
                          period_u_mm=2 * math.pi * radius_mm * u_scale)
    return StretchedTexture(base, u_scale)


def cone_speckle_size(rig, speckle_px: float, radius_mm: float = 0.5,
                      z_range_mm: tuple[float, float] | None = None,
                      texture: str = "isotropic") -> dict:
    """The conical sample's dot size on the wall (um) and in the image (px) along and across
    the circumferential streaks, at the sample's two ends and its middle.

    ``speckle_px``: the dot size across the streaks (axially) at ``rig.target_height_mm``.
    Far-camera 45 deg approximation (METHODS §5): a sample point at height z is seen via the
    mirror at radius ~z, so one axial mm spans ``1 / mm_per_px_axial(z)`` px radially in the
    image and one circumferential mm ``z / radius`` times more tangentially.
    """
    dot_um = 1e3 * speckle_px * rig.mm_per_px_axial()
    z0, z1 = z_range_mm or (rig.target_height_mm - 4.0, rig.target_height_mm + 4.0)
    u_scale = CONE_U_SCALE if texture == "prestretched" else 1.0
    out = {"texture": texture, "dot_fwhm_um": dot_um,
           "dot_fwhm_around_um": dot_um / u_scale, "z_mm": [], "across_streak_px": [],
           "along_streak_px": []}
    for z in (z0, 0.5 * (z0 + z1), z1):
        px_per_mm = 1.0 / rig.mm_per_px_axial(z)
        out["z_mm"].append(float(z))
        out["across_streak_px"].append(1e-3 * dot_um * px_per_mm)
        out["along_streak_px"].append(1e-3 * dot_um / u_scale * px_per_mm * z / radius_mm)
    return out


def describe_cone_speckle(info: dict) -> str:
    """One line for :func:`cone_speckle_size`'s figures."""
    px = ", ".join(f"{a:.1f} x {c:.0f} px at z {z:.1f} mm" for z, a, c in
                   zip(info["z_mm"], info["across_streak_px"], info["along_streak_px"],
                       strict=True))
    if info["texture"] == "isotropic":
        what = f"isotropic (airbrushed) speckle, dots {info['dot_fwhm_um']:.0f} um FWHM"
    else:
        what = (f"PRE-STRETCHED speckle (not physical), dots {info['dot_fwhm_um']:.0f} um axially "
                f"x {info['dot_fwhm_around_um']:.1f} um around")
    return f"{what}; in the image (across x along the streaks): {px}"


class ConicalScene:
    """:class:`panodic.synth.scenes.RigScene` of :class:`panodic.rigs.ConicalRig`."""

    samples = ("artery", "cylinder")
    textures = CONE_TEXTURES

    def object_mm_per_px(self, rig) -> float:
        return rig.mm_per_px_axial()

    def make_sample(self, rig, name: str, dot_mm: float, seed: int, texture: str = "isotropic"):
        tex = cone_speckle(dot_mm, 0.5, seed, texture)
        if name == "artery":  # a 1 mm murine aorta-like segment, 8 mm long, inside the cone
            return artery_segment(0.5, 8.0, tex,
                                  pose=Pose(np.eye(3), [0.0, 0.0, rig.target_height_mm]))
        # "cylinder": a calibrated 1 mm cylinder in the cone
        return cylinder(0.5, 8.0, tex, Pose(np.eye(3), [0.0, 0.0, rig.target_height_mm]),
                        name="cylinder")

    def describe_speckle(self, rig, speckle_px: float, extent, texture: str) -> str:
        """The dot size in um and px along / across the streaks (``extent`` = (radius_mm,
        z_low_mm, z_high_mm))."""
        return describe_cone_speckle(cone_speckle_size(rig, speckle_px, extent[0], extent[1:],
                                                       texture))

    def fixtures(self, rig) -> tuple:
        return (cone_dot_band(rig.half_angle_rad, rig.dot_band_h_range_mm, rig.dot_rings,
                              rig.dots_per_ring, rig.dot_diameter_mm),)

    def sample_views(self, rig, wrap) -> list[tuple]:
        return rig.views(wrap)

    def calibration_views(self, rig, medium: str, wrap) -> list[tuple]:
        if medium == "air":
            return [(CentralView(rig._camera_like(k, wrap)),) for k in range(rig.n_cameras)]
        return rig.calibration_views(wrap)

    def focus_distance_mm(self, rig) -> float:
        return rig.camera_height_mm - rig.target_height_mm

    def checkerboard_cameras(self, rig) -> list:
        return rig.virtual_cameras()

    def rig_targets(self, rig, *, speckle_px: float, seed: int) -> list:
        band = self.fixtures(rig)[0]
        medium = "air" if rig.water_level_mm is None else "water"
        return [CalibrationTarget("cone_dots", medium, None, 0, (band,), band.dot_points())]

    def described(self, rig):
        return rig

    def as_built(self, rig) -> dict:
        return {}


SCENE = ConicalScene()
