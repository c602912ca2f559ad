"""The ring rigs' twin scenes (surround: cameras in air; biprism: through the square bath): the
12.7 mm steel post, the ~15 mm latex tube and the speckled 25 x 25 x 80 mm prism; the prismatic
dot target (and, for the biprism, its images through the empty and the filled bath and the
speckled refraction-calibration prism, METHODS §8) as calibration targets.
"""

from __future__ import annotations

import json
import math

import numpy as np

from panodic.synth.deform import rigid_motion
from panodic.synth.samples import Pose, cylinder
from panodic.synth.scenes import CalibrationTarget, make_sample
from panodic.synth.targets import PrismSample, prism_target
from panodic.synth.texture import SpeckleTexture

__all__ = ["SurroundScene", "BiprismScene", "SURROUND_SCENE", "BIPRISM_SCENE"]


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")


class SurroundScene:
    """:class:`panodic.synth.scenes.RigScene` of :class:`panodic.rigs.SurroundRig`."""

    samples = ("post", "tube", "prism")

    def object_mm_per_px(self, rig) -> float:
        return rig.mm_per_px()

    def make_sample(self, rig, name: str, dot_mm: float, seed: int):
        if name == "post":  # the 12.7 mm steel post
            return cylinder(6.35, 80.0, SpeckleTexture(dot_mm, period_u_mm=2 * math.pi * 6.35,
                                                       seed=seed), name="post")
        if name == "tube":  # the ~15 mm latex tube
            return cylinder(7.5, 80.0, SpeckleTexture(dot_mm, period_u_mm=2 * math.pi * 7.5,
                                                      seed=seed), name="tube")
        # "prism": the speckled 25 x 25 x 80 mm refraction-calibration prism, periodic around
        # its 100 mm perimeter
        return PrismSample(SpeckleTexture(dot_mm, period_u_mm=100.0, seed=seed), (25.0, 25.0),
                           80.0, name="prism")

    def fixtures(self, rig) -> tuple:
        return ()

    def sample_views(self, rig, wrap) -> list[tuple]:
        return rig.views(wrap)

    def calibration_views(self, rig, medium: str, wrap) -> list[tuple]:
        return rig.air_views(wrap)

    def focus_distance_mm(self, rig) -> float:
        return rig.distance_mm

    def checkerboard_cameras(self, rig) -> list:
        return rig.cameras()

    def rig_targets(self, rig, *, speckle_px: float, seed: int) -> list:
        prism = prism_target(25.0, 80.0, pitch_mm=2.5, dot_diameter_mm=1.25)
        return [CalibrationTarget("prism_dots", "air", None, 0, (prism,), prism.dot_points())]

    def described(self, rig):
        return rig

    def as_built(self, rig) -> dict:
        return {}


class BiprismScene(SurroundScene):
    """:class:`panodic.synth.scenes.RigScene` of :class:`panodic.rigs.BiprismRig`: images through
    the bath as built (``rig.bath_error``); the data set's configuration describes the nominal
    bath."""

    def sample_views(self, rig, wrap) -> list[tuple]:
        return rig.views(wrap, as_built=True)

    def calibration_views(self, rig, medium: str, wrap) -> list[tuple]:
        if medium == "water":
            return rig.views(wrap, as_built=True)
        if medium == "empty":
            return rig.empty_bath_views(wrap, as_built=True)
        return rig.air_views(wrap)

    #: calibration_targets(prism_stage_mm=...): the speckled prism on a stage in the bath
    prism_stage_positions = True

    def rig_targets(self, rig, *, speckle_px: float, seed: int, prism_stage_mm=()) -> list:
        out = super().rig_targets(rig, speckle_px=speckle_px, seed=seed)
        prism = out[0].objects[0]
        for medium in ("empty", "water"):  # the bath raised, then filled; target unmoved
            out.append(CalibrationTarget("prism_dots", medium, None, 0, (prism,),
                                         prism.dot_points()))
        # the speckled refraction-calibration prism, unmoved, bath empty and filled (§8)
        speckled = make_sample(rig, "prism", speckle_px=speckle_px, seed=seed + 1)
        for medium in ("air", "water"):
            out.append(CalibrationTarget("speckle_prism", medium, None, 0, (speckled,),
                                         np.zeros((0, 3))))
        for i, offset in enumerate(prism_stage_mm):  # moved by the stage, bath filled
            moved = rigid_motion(speckled, Pose(np.eye(3), np.asarray(offset, float))).current
            rig.check_sample(moved.bounding_points(), f"speckled prism at stage {offset} mm")
            out.append(CalibrationTarget(f"speckle_prism_stage{i + 1}", "water", None, 0,
                                         (moved,), np.zeros((0, 3)),
                                         stage_mm=tuple(offset)))
        return out

    def described(self, rig):
        return rig.nominal()

    def as_built(self, rig) -> dict:
        return {"bath": json.dumps(rig.as_built_bath().to_dict(), default=_json_default),
                "bath_error": json.dumps(None if rig.bath_error is None
                                         else rig.bath_error.to_dict())}


SURROUND_SCENE = SurroundScene()
BIPRISM_SCENE = BiprismScene()
