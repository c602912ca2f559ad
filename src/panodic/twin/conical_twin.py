"""Digital twin of the 4-camera pDIC experiment of issue #7 (the paper's mouse aorta test).

A non-cylindrical 1 mm aorta-like segment, 6 mm long, stands on the cone axis (centred at
``rig.target_height_mm``), in the reference state and under a 120 mmHg-like inflation (40 %
circumferential, 10 % axial stretch). The twin renders, through the exact optics of
:class:`panodic.rigs.ConicalRig` (fold mirror, beam splitters, water surface, cone mirror): one
cone-dot calibration image per camera (bath filled) and the four sample images per state, and keeps
the analytic ground truth (surfaces, deformation, strain).

The speckle is isotropic on the wall, as a lab airbrushes it (``texture="isotropic"``, the default
of ``panodic synth conical`` too): the cone mirror magnifies the circumference about
``z (H - z) / (H r)`` (~13 x at mid height) more than the axis, so it images as long
circumferential streaks, ``speckle_px`` pixels across. ``texture="prestretched"`` paints dots
12 x narrower around the circumference (round in the image): not physical, kept for comparisons.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from panodic.errors import InputError
from panodic.rigs import ConicalRig
from panodic.synth.deform import Deformation, inflated_tube
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, render
from panodic.synth.samples import Pose, artery_segment
from panodic.synth.scene_conical import cone_speckle
from panodic.synth.targets import cone_dot_band

__all__ = ["ConicalTwin", "TwinImages", "make_twin", "render_twin"]


@dataclass(frozen=True, eq=False)
class ConicalTwin:
    """The twin: rig, dot band, sample states (name -> Deformation from the reference)."""

    rig: ConicalRig
    band: object
    states: dict
    scale: float
    sample_z_range_mm: tuple[float, float]
    sample_radius_mm: float
    render_options: dict = field(default_factory=dict)

    @property
    def reference(self):
        return next(iter(self.states.values())).reference


@dataclass(frozen=True, eq=False)
class TwinImages:
    """Rendered images in the sensors' own handedness.

    calibration : list of 4 (H, W) uint8 cone-dot images; states : name -> list of 4 images;
    truth : name -> list of 4 per-pixel ground-truth RenderResults (None when not kept).
    """

    calibration: list
    states: dict
    truth: dict


def make_twin(scale: float = 1.0, *, radius_mm: float = 0.5, length_mm: float = 6.0,
              lambda_theta: float = 1.4, lambda_z: float = 1.1, speckle_px: float = 4.0,
              texture: str = "isotropic", water: bool = True, seed: int = 0,
              rig: ConicalRig | None = None) -> ConicalTwin:
    """Build the twin at ``scale`` x the 3264 x 2448 px sensor (same field of view).

    The artery is :func:`panodic.synth.samples.artery_segment` (10 % taper, 5 % radius wave,
    slight bend); the inflated state is :func:`panodic.synth.deform.inflated_tube`.
    """
    base = rig or ConicalRig()
    if not water:
        from dataclasses import replace

        base = replace(base, water_level_mm=None)
    r = base.scaled(scale) if scale != 1.0 else base
    dot = speckle_px * r.mm_per_px_axial()
    tex = cone_speckle(dot, radius_mm, seed, texture)
    z0 = r.target_height_mm
    ref = artery_segment(radius_mm, length_mm, tex, pose=Pose(np.eye(3), [0.0, 0.0, z0]))
    r.check_sample(ref.bounding_points(), ref.name)
    infl = inflated_tube(ref, lambda_theta, lambda_z)
    r.check_sample(infl.current.bounding_points(), "inflated artery")
    band = cone_dot_band(r.half_angle_rad, r.dot_band_h_range_mm, r.dot_rings, r.dots_per_ring,
                         r.dot_diameter_mm)
    states = {"ref": Deformation(ref, ref), "inflated": infl}
    half = 0.5 * length_mm
    return ConicalTwin(r, band, states, float(scale), (z0 - half, z0 + half), float(radius_mm),
                       {"supersample": 2, "noise_sigma": 0.005, "bit_depth": 8})


def render_twin(twin: ConicalTwin, *, keep_truth: bool = False, states=None, progress=None,
                **options) -> TwinImages:
    """Render the calibration and sample images (``options`` override ``twin.render_options``).

    Sample images show the sample through the mirror and, directly, the dot band (outside the
    annulus), as a real pDIC frame does.
    """
    opts = dict(twin.render_options)
    opts.update(options)
    say = progress or (lambda msg: None)
    rig = twin.rig
    names = list(twin.states) if states is None else list(states)
    unknown = [n for n in names if n not in twin.states]
    if unknown:
        raise InputError(f"unknown twin states {unknown}; available: {list(twin.states)}")
    rng = np.random.default_rng(0)
    cal = []
    for k, views in enumerate(rig.calibration_views(fast)):
        cal.append(render(views, Scene((twin.band,)), rng=rng, **opts).image)
        say(f"calibration cam{k + 1}")
    out, truth = {}, {}
    sample_views = rig.views(fast)
    for name in names:
        obj = twin.states[name].current
        imgs, gts = [], []
        for k, views in enumerate(sample_views):
            res = render(views, Scene((obj, twin.band)), rng=rng, check_texture=True, **opts)
            imgs.append(res.image)
            gts.append(res if keep_truth else None)
            say(f"{name} cam{k + 1}")
        out[name], truth[name] = imgs, gts
    return TwinImages(cal, out, truth)
