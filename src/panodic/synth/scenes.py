"""Ready-made samples, load states and calibration targets for each rig (the paper's objects).

``make_sample(rig, name)`` builds the reference state of a named sample with a speckle whose dots
image to ``speckle_px`` pixels on that rig; ``make_states`` gives the deformed / moved states with
their analytic :class:`~panodic.synth.deform.Deformation`; ``calibration_targets`` lists the
target images each rig's calibration needs. What differs between rigs is the rig's *scene*
(:class:`RigScene`, one per rig type: ``synth/scene_<rig>.py``, named by the rig registry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from panodic.errors import InputError
from panodic.synth.deform import Deformation, inflated_tube, rigid_motion
from panodic.synth.samples import Pose
from panodic.synth.targets import checkerboard_plate

#: Load states: "ref" (undeformed), "inflate" (lambda_theta 1.10, lambda_z 1.05 + an asymmetric
#: bulge of 5 % of the radius, tubes only), "inflate40" (lambda_theta 1.40, lambda_z 1.10 + the
#: same bulge: a mouse aorta at 120 mmHg, tubes only), "translate" (rigid translation along
#: (1, -1, 1), 1.12 mm total for the 12.7 mm post, scaled with the radius: the null-strain test),
#: "rotate" (5° about z).
STATES = ("ref", "inflate", "inflate40", "translate", "rotate")


class RigScene(Protocol):
    """What the twin renders for one rig type (see :mod:`panodic.rigs.registry`).

    Optional members: ``states`` (tuple of the rig's own load-state names beyond
    :data:`STATES`) with ``make_state(reference, name) -> SampleState | None`` (None: not one
    of its own), and ``shared_boards = True`` when every checkerboard pose is seen by every
    camera at once (a stereo or multi-view calibration pairs them; the boards then face the
    mean viewing direction of ``checkerboard_cameras``).
    """

    samples: tuple[str, ...]  # sample names; the first is the default

    def object_mm_per_px(self, rig) -> float: ...  # sample surface per pixel (coarser direction)

    def make_sample(self, rig, name: str, dot_mm: float, seed: int): ...  # isotropic speckle

    def fixtures(self, rig) -> tuple: ...  # fixed visible parts rendered with every sample image

    def sample_views(self, rig, wrap) -> list[tuple]: ...  # per camera (the as-built optics)

    def calibration_views(self, rig, medium: str, wrap) -> list[tuple]: ...

    def focus_distance_mm(self, rig) -> float: ...  # unfolded path to the sample axis

    def checkerboard_cameras(self, rig) -> list: ...  # in-air boards are posed in front of these

    def rig_targets(self, rig, *, speckle_px: float, seed: int) -> list: ...  # CalibrationTarget

    def described(self, rig): ...  # the rig as a lab knows it (the configuration's [rig])

    def as_built(self, rig) -> dict: ...  # ground_truth.h5 /as_built attributes ({}: none)


def scene_of(rig) -> RigScene:
    """The twin scene of ``rig``'s type (the registry's ``scene``)."""
    from panodic.rigs import rig_type

    return rig_type(rig.kind).scene_object()


def samples_by_rig() -> dict[str, tuple[str, ...]]:
    """Rig type -> its sample names (the first is the default)."""
    from panodic.rigs import rig_names, rig_type

    return {name: rig_type(name).scene_object().samples for name in rig_names()}


def object_mm_per_px(rig) -> float:
    """Approximate surface size of one pixel on the rig's sample, mm (coarser direction)."""
    return scene_of(rig).object_mm_per_px(rig)


def make_sample(rig, name: str | None = None, *, speckle_px: float = 4.0, seed: int = 0,
                texture: str = "isotropic"):
    """Reference state of sample ``name`` for ``rig`` (speckle of ``speckle_px`` image pixels).

    ``texture``: the speckle, one of the rig scene's ``textures`` (default: isotropic, round
    dots as sprayed; the conical scene also offers a non-physical "prestretched" one).
    """
    scene = scene_of(rig)
    textures = getattr(scene, "textures", ("isotropic",))
    if texture not in textures:
        raise InputError(f"texture {texture!r} is not available for the {rig.kind} rig; its "
                         f"samples carry {list(textures)}")
    names = scene.samples
    name = name or names[0]
    if name not in names:
        raise InputError(f"sample {name!r} is not available for the {rig.kind} rig; choose one of "
                         f"{list(names)}")
    dot = speckle_px * scene.object_mm_per_px(rig)
    if texture == "isotropic":
        return scene.make_sample(rig, name, dot, seed)
    return scene.make_sample(rig, name, dot, seed, texture=texture)


def rig_fixtures(rig) -> tuple:
    """Fixed, visible parts of the rig rendered with every sample image (pDIC: the cone's dots)."""
    return scene_of(rig).fixtures(rig)


@dataclass(frozen=True, eq=False)
class SampleState:
    """One load state: its name, the rendered object and the deformation from the reference."""

    name: str
    obj: object
    deformation: Deformation


def rig_states(rig) -> tuple[str, ...]:
    """The load states ``rig``'s twin offers: :data:`STATES` and its scene's own."""
    return STATES + tuple(getattr(scene_of(rig), "states", ()))


def make_states(reference, states=("ref", "inflate"), rig=None) -> list[SampleState]:
    """The requested load states of ``reference`` (see :data:`STATES`; with ``rig``, also its
    scene's own states)."""
    out = []
    own = getattr(scene_of(rig), "make_state", None) if rig is not None else None
    # size of the sample: tube radius, or the 12.7 mm post's radius for the rigid prism
    size = getattr(getattr(reference, "shape", None), "radius_mm", 6.35)
    for s in states:
        state = own(reference, s) if own is not None else None
        if state is not None:
            out.append(state)
            continue
        if s == "ref":
            d = Deformation(reference, reference)
        elif s in ("inflate", "inflate40"):
            if not hasattr(reference, "shape"):
                raise InputError(f"state {s!r} needs a tube sample; {reference.name!r} is "
                                 "rigid (use 'translate' or 'rotate')")
            lam = (1.10, 1.05) if s == "inflate" else (1.40, 1.10)
            d = inflated_tube(reference, *lam, bulge_amp_mm=0.05 * size,
                              bulge_theta_rad=0.5, bulge_width_mm=None)
        elif s == "translate":  # the paper's stage test: 1.12 mm total over 3 axes on the post
            step = 1.12 / math.sqrt(3.0) * size / 6.35
            d = rigid_motion(reference, Pose(np.eye(3), step * np.array([1, -1, 1.0])))
        elif s == "rotate":
            d = rigid_motion(reference, Pose.from_rotvec([0.0, 0.0, math.radians(5.0)]))
        else:
            names = list(STATES) if rig is None else list(rig_states(rig))
            raise InputError(f"unknown state {s!r}; choose from {names}")
        out.append(SampleState(s, d.current, d))
    return out


@dataclass(frozen=True, eq=False)
class CalibrationTarget:
    """A calibration image set: ``objects`` seen by camera ``camera`` through ``medium`` views.

    ``features_world`` (M, 3) are the ground-truth dots / corners. ``posed``: one of several
    poses of a target every camera sees (``camera`` None; its files carry the pose).
    """

    name: str
    medium: str  # "air", "water" or "empty" (biprism: bath walls present, air inside)
    camera: int | None  # None: every camera sees it
    pose_index: int
    objects: tuple
    features_world: np.ndarray
    posed: bool = False
    stage_mm: tuple | None = None  # the target moved by a stage by this much (mm)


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
                        seed: int = 0, prism_stage_mm=()) -> list[CalibrationTarget]:
    """The calibration images the rig's calibration needs (see ``panodic.calib``).

    Per camera: ``n_poses`` in-air checkerboards (intrinsics); then the rig's own targets
    (its scene's ``rig_targets``: pDIC the cone dot band; biprism / surround the prismatic dot
    target, and for the biprism its empty- and filled-bath images and the speckled prism, and
    with ``prism_stage_mm`` ((dx, dy, dz) mm per position) that prism moved by the stage to each
    position in the filled bath: the rays / depth_warp calibration).
    """
    out = []
    scene = scene_of(rig)
    stage = {}
    if len(prism_stage_mm):
        if not getattr(scene, "prism_stage_positions", False):
            raise InputError(f"the {rig.kind} rig's twin has no speckled prism on a stage "
                             "(prism_stage_mm is for the biprism rig)")
        stage = {"prism_stage_mm": tuple(tuple(float(v) for v in p) for p in prism_stage_mm)}
    cams = list(scene.checkerboard_cameras(rig))
    shared = bool(getattr(scene, "shared_boards", False)) and len(cams) > 0
    if shared:  # one board pose for every camera: posed in front of their mean viewpoint
        centre = np.mean([c.center for c in cams], axis=0)
        target = np.array([0.0, 0.0, getattr(rig, "target_height_mm", 0.0)])
        mean = cams[0].__class__.look_at(cams[0].K, centre, target,
                                         up=-cams[0].R[1], image_size=cams[0].image_size)
        cams = [mean]
    for k, cam in enumerate(cams):  # in-air boards, per camera (or shared)
        poses, dist = _board_poses(rig, cam, n_poses)
        fov_mm = cam.image_size[0] * dist / cam.K[0, 0]
        square = round(fov_mm / 16.0, 3)
        px_mm = dist / cam.K[0, 0]
        for j, pose in enumerate(poses):
            plate = checkerboard_plate((9, 6), square, pose=pose, edge_mm=2 * px_mm,
                                       name="checkerboard")
            out.append(CalibrationTarget("checkerboard", "air", None if shared else k, j,
                                         (plate,), plate.corner_points(), posed=shared))
    return out + list(scene.rig_targets(rig, speckle_px=speckle_px, seed=seed, **stage))
