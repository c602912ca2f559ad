"""Ready-made samples, load states and calibration targets for each rig (the paper's objects).

``make_sample(rig, name)`` builds the reference state of a named sample with a speckle whose dots
image to ``speckle_px`` pixels on that rig; ``make_states`` gives the deformed / moved states with
their analytic :class:`~panodic.synth.deform.Deformation`; ``calibration_targets`` lists the
target images each rig's calibration needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panodic.errors import InputError
from panodic.synth.deform import Deformation, inflated_tube, rigid_motion
from panodic.synth.samples import Pose, artery_segment, cylinder
from panodic.synth.targets import (
    PrismSample,
    checkerboard_plate,
    cone_dot_band,
    prism_target,
)
from panodic.synth.texture import SpeckleTexture, StretchedTexture

#: Samples available per rig kind (the first is the default).
SAMPLES = {
    "biprism": ("post", "tube", "prism"),
    "surround": ("post", "tube", "prism"),
    "conical": ("artery", "cylinder"),
}
#: Load states: "ref" (undeformed), "inflate" (lambda_theta 1.10, lambda_z 1.05 + an asymmetric
#: bulge of 5 % of the radius, tubes only), "translate" (rigid translation along (1, -1, 1), 1.12 mm
#: total for the 12.7 mm post, scaled with the radius: the null-strain test), "rotate" (5° about z).
STATES = ("ref", "inflate", "translate", "rotate")
#: Circumferential narrowing of the conical rig's speckle (its mirror stretches the circumference
#: ~13 x more than the axis in the image; see :class:`~panodic.synth.texture.StretchedTexture`).
CONE_U_SCALE = 12.0


def object_mm_per_px(rig) -> float:
    """Approximate surface size of one pixel on the rig's sample, mm (coarser direction)."""
    if rig.kind == "conical":
        return rig.mm_per_px_axial()
    return rig.mm_per_px()


def cone_speckle(dot_mm: float, radius_mm: float, seed: int = 0,
                 u_scale: float = CONE_U_SCALE) -> StretchedTexture:
    """Speckle for a tube of ``radius_mm`` in the conical rig: dots of ``dot_mm`` along the axis,
    ``u_scale`` times narrower around the circumference (round in the image), periodic."""
    base = SpeckleTexture(dot_mm, density=0.6, seed=seed,
                          period_u_mm=2 * math.pi * radius_mm * u_scale)
    return StretchedTexture(base, u_scale)


def make_sample(rig, name: str | None = None, *, speckle_px: float = 4.0, seed: int = 0):
    """Reference state of sample ``name`` for ``rig`` (speckle of ``speckle_px`` image pixels)."""
    names = SAMPLES[rig.kind]
    name = name or names[0]
    if name not in names:
        raise InputError(f"sample {name!r} is not available for the {rig.kind} rig; choose one of "
                         f"{list(names)}")
    dot = speckle_px * object_mm_per_px(rig)
    if name == "post":  # the 12.7 mm steel post
        obj = cylinder(6.35, 80.0, SpeckleTexture(dot, period_u_mm=2 * math.pi * 6.35, seed=seed),
                       name="post")
    elif name == "tube":  # the ~15 mm latex tube
        obj = cylinder(7.5, 80.0, SpeckleTexture(dot, period_u_mm=2 * math.pi * 7.5, seed=seed),
                       name="tube")
    elif name == "prism":  # the speckled 25 x 25 x 80 mm refraction-calibration prism
        obj = PrismSample(SpeckleTexture(dot, period_u_mm=100.0, seed=seed), (25.0, 25.0), 80.0,
                          name="prism")  # periodic around the 100 mm perimeter
    elif name == "artery":  # a 1 mm murine aorta-like segment, 8 mm long, inside the cone
        obj = artery_segment(0.5, 8.0, cone_speckle(dot, 0.5, seed),
                             pose=Pose(np.eye(3), [0.0, 0.0, rig.target_height_mm]))
    else:  # "cylinder": a calibrated 1 mm cylinder in the cone
        obj = cylinder(0.5, 8.0, cone_speckle(dot, 0.5, seed),
                       Pose(np.eye(3), [0.0, 0.0, rig.target_height_mm]), name="cylinder")
    return obj


def rig_fixtures(rig) -> tuple:
    """Fixed, visible parts of the rig rendered with every sample image (pDIC: the cone's dots)."""
    if rig.kind == "conical":
        return (cone_dot_band(rig.half_angle_rad, rig.dot_band_h_range_mm, rig.dot_rings,
                              rig.dots_per_ring, rig.dot_diameter_mm),)
    return ()


@dataclass(frozen=True, eq=False)
class SampleState:
    """One load state: its name, the rendered object and the deformation from the reference."""

    name: str
    obj: object
    deformation: Deformation


def make_states(reference, states=("ref", "inflate")) -> list[SampleState]:
    """The requested load states of ``reference`` (see :data:`STATES`)."""
    out = []
    # size of the sample: tube radius, or the 12.7 mm post's radius for the rigid prism
    size = getattr(getattr(reference, "shape", None), "radius_mm", 6.35)
    for s in states:
        if s == "ref":
            d = Deformation(reference, reference)
        elif s == "inflate":
            if not hasattr(reference, "shape"):
                raise InputError(f"state 'inflate' needs a tube sample; {reference.name!r} is "
                                 "rigid (use 'translate' or 'rotate')")
            d = inflated_tube(reference, 1.10, 1.05, bulge_amp_mm=0.05 * size,
                              bulge_theta_rad=0.5, bulge_width_mm=None)
        elif s == "translate":  # the paper's stage test: 1.12 mm total over 3 axes on the post
            step = 1.12 / math.sqrt(3.0) * size / 6.35
            d = rigid_motion(reference, Pose(np.eye(3), step * np.array([1, -1, 1.0])))
        elif s == "rotate":
            d = rigid_motion(reference, Pose.from_rotvec([0.0, 0.0, math.radians(5.0)]))
        else:
            raise InputError(f"unknown state {s!r}; choose from {list(STATES)}")
        out.append(SampleState(s, d.current, d))
    return out


@dataclass(frozen=True, eq=False)
class CalibrationTarget:
    """A calibration image set: ``objects`` seen by camera ``camera`` through ``medium`` views.

    ``features_world`` (M, 3) are the ground-truth dots / corners.
    """

    name: str
    medium: str  # "air", "water" or "empty" (biprism: bath walls present, air inside)
    camera: int | None  # None: every camera sees it
    pose_index: int
    objects: tuple
    features_world: np.ndarray


def _board_poses(rig, cam, n_poses: int):
    """Checkerboard poses in front of camera ``cam``: frontal, then tilted by +-25 deg."""
    centre = np.asarray(cam.center)
    target = np.array([0.0, 0.0, getattr(rig, "target_height_mm", 0.0)])
    axis = target - centre
    dist = np.linalg.norm(axis)
    z = axis / dist
    # board frame: local z toward the camera (facing it), x along the camera's x
    x = cam.R[0] - (cam.R[0] @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(-z, x)
    base = np.column_stack([x, y, -z])
    tilts = [(0, 0), (25, 0), (-25, 0), (0, 25), (0, -25), (15, 15), (-15, -15)]
    poses = []
    for ax, ay in tilts[:n_poses]:
        from scipy.spatial.transform import Rotation

        r = Rotation.from_euler("xy", [ax, ay], degrees=True).as_matrix()
        poses.append(Pose(base @ r, target))
    return poses, dist


def calibration_targets(rig, *, n_poses: int = 5, speckle_px: float = 4.0,
                        seed: int = 0) -> list[CalibrationTarget]:
    """The calibration images the rig's calibration needs (see ``panodic.calib``).

    Per camera: ``n_poses`` in-air checkerboards (intrinsics). pDIC: the cone dot band (in water
    when the rig has water). Biprism / surround: the prismatic dot target in air (relative poses);
    biprism also through the raised but empty bath ("empty": walls, air inside; it fixes the
    wall thickness in the bath calibration) and in water, plus the speckled 25 x 25 x 80 mm prism
    in air and in water (the model-free refraction correction, METHODS §8; per-pixel ground
    truth is saved for it).
    """
    out = []
    cams = rig.virtual_cameras() if rig.kind == "conical" else rig.cameras()
    for k, cam in enumerate(cams):  # in-air checkerboards for the intrinsics, per camera
        poses, dist = _board_poses(rig, cam, n_poses)
        fov_mm = cam.image_size[0] * dist / cam.K[0, 0]
        square = round(fov_mm / 16.0, 3)
        px_mm = dist / cam.K[0, 0]
        for j, pose in enumerate(poses):
            plate = checkerboard_plate((9, 6), square, pose=pose, edge_mm=2 * px_mm,
                                       name="checkerboard")
            out.append(CalibrationTarget("checkerboard", "air", k, j, (plate,),
                                         plate.corner_points()))
    if rig.kind == "conical":
        band = rig_fixtures(rig)[0]
        medium = "air" if rig.water_level_mm is None else "water"
        out.append(CalibrationTarget("cone_dots", medium, None, 0, (band,), band.dot_points()))
    else:
        prism = prism_target(25.0, 80.0, pitch_mm=2.5, dot_diameter_mm=1.25)
        out.append(CalibrationTarget("prism_dots", "air", None, 0, (prism,), prism.dot_points()))
        if rig.kind == "biprism":
            for medium in ("empty", "water"):  # the bath raised, then filled; target unmoved
                out.append(CalibrationTarget("prism_dots", medium, None, 0, (prism,),
                                             prism.dot_points()))
            # the speckled refraction-calibration prism, unmoved, bath empty and filled (§8)
            speckled = make_sample(rig, "prism", speckle_px=speckle_px, seed=seed + 1)
            for medium in ("air", "water"):
                out.append(CalibrationTarget("speckle_prism", medium, None, 0, (speckled,),
                                             np.zeros((0, 3))))
    return out
