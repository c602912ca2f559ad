"""The stereo rig's twin scene: speckled plates in front of the pair, boards seen by both cameras.

Samples (sized to the rig's field of view, so a scaled rig keeps them):

- ``relief`` (the default): a plate with a step across it and a raised round boss
  (:class:`panodic.synth.relief.ReliefPlate`: 5 % and 5.5 % of the field width high), the depth
  discontinuities a stereo matcher must cross, the step wall facing camera 1 only;
- ``plate``: a flat speckled patch (a planar biaxial or flat-patch test).

States beyond :data:`panodic.synth.scenes.STATES`: ``stretch``, the homogeneous in-plane
biaxial stretch of a planar biaxial test (lambda_x = 1.04, lambda_y = 1.02 about the plate's
centre, :class:`panodic.synth.relief.AffineMapped`). ``translate`` and ``rotate`` are the rigid
motions every rig has.

Calibration: checkerboards seen by both cameras at once in 7 poses (a stereo calibration pairs
them), named ``calibration/checkerboard_air/cam<k>_pose<j>.tif``.
"""

from __future__ import annotations

import numpy as np

from panodic.errors import InputError
from panodic.synth.deform import Deformation
from panodic.synth.relief import AffineMapped, ReliefPlate, SpeckledPlate
from panodic.synth.scenes import SampleState
from panodic.synth.texture import SpeckleTexture

__all__ = ["StereoScene", "STEREO_SCENE", "STRETCH"]

#: In-plane stretches (x, y) of the ``stretch`` state.
STRETCH = (1.04, 1.02)


class StereoScene:
    """:class:`panodic.synth.scenes.RigScene` of :class:`panodic.rigs.StereoRig`."""

    samples = ("relief", "plate")
    states = ("stretch",)
    #: every board pose is seen by every camera (the boards of a stereo calibration)
    shared_boards = True

    def object_mm_per_px(self, rig) -> float:
        return rig.mm_per_px()

    def make_sample(self, rig, name: str, dot_mm: float, seed: int):
        w, h = rig.field_of_view_mm()
        ext = ((-0.4 * w, 0.4 * w), (-0.4 * h, 0.4 * h))
        tex = SpeckleTexture(dot_mm, seed=seed)
        if name == "plate":
            return SpeckledPlate(tex, ext, name="plate")
        # the step 2/3 of the way across; the boss on the lower part, left of the middle
        return ReliefPlate(tex, ext, step_x_mm=0.18 * w, step_height_mm=0.05 * w,
                           boss_center_mm=(-0.15 * w, 0.05 * h), boss_radius_mm=0.11 * w,
                           boss_height_mm=0.055 * w, name="relief")

    def make_state(self, reference, name: str):
        """The rig's own states (``stretch``); None for the others (scenes.make_states)."""
        if name == "inflate":
            raise InputError("state 'inflate' needs a tube; the stereo rig's samples are plates: "
                             "use stretch (in-plane 1.04 x 1.02), translate or rotate")
        if name != "stretch":
            return None
        centre = np.mean(reference.bounding_points()[[0, 1, 2, 3]], axis=0)
        A = np.diag([STRETCH[0], STRETCH[1], 1.0])
        current = AffineMapped(reference, A, centre - A @ centre)
        return SampleState("stretch", current, Deformation(reference, current))

    def fixtures(self, rig) -> tuple:
        return ()

    def sample_views(self, rig, wrap) -> list[tuple]:
        return rig.views(wrap)

    def calibration_views(self, rig, medium: str, wrap) -> list[tuple]:
        if medium not in ("air", "water", "empty"):
            raise InputError(f"unknown medium {medium!r}")
        return rig.views(wrap)  # in air: the medium makes no difference

    def focus_distance_mm(self, rig) -> float:
        return rig.distance_mm

    def checkerboard_cameras(self, rig) -> list:
        return rig.cameras()

    def rig_targets(self, rig, *, speckle_px: float, seed: int) -> list:
        return []

    def described(self, rig):
        return rig

    def as_built(self, rig) -> dict:
        return {}


STEREO_SCENE = StereoScene()
