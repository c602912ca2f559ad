"""``panodic run`` for the multi-biprism rig (on the ring runner, ``pipelines/ring_runner.py``).

Calibration (:meth:`BiprismRunner.calibrate`) from the configured calibration images only:

1. intrinsics: the rig description's cameras (``calibration.intrinsics = "rig"``) or Zhang from
   each camera's in-air checkerboards (``"checkerboard"``, ``calibration.checkerboard_*``);
2. poses: each camera's image of the prismatic dot target in air
   (``calibration.prism_dots_air_pattern``, :func:`panodic.calib.prism_target.prism_pose`);
3. refraction (``calibration.method``): ``snell`` = the posed cameras traced through the bath
   (bath from the rig description); ``dlt`` / ``warp`` = one DLT per half-view (plus the spline
   warp) fitted on the control points of the speckled prism imaged in air and in water
   (``calibration.speckle_prism_*_pattern``; :mod:`panodic.pipelines.biprism_refraction`);
   ``rays`` / ``depth_warp`` = model-free half-views that hold across the working volume: the
   same prism also imaged in the filled bath at further stage positions
   (``calibration.speckle_prism_stage_patterns`` / ``speckle_prism_stage_mm``), one liquid ray
   per pixel fitted on all positions (:mod:`panodic.calib.ray_field`; no bath model: the
   nominal bath only cuts each image into its two halves);
   the bath (``calibration.bath``): the rig description's, or ``"dots"`` = recovered with the
   poses from the unmoved dot prism imaged through the filled bath
   (``prism_dots_water_pattern``) and, to fix the wall thickness, through the raised EMPTY bath
   (``prism_dots_empty_pattern``; without it the report's ``thickness_observable`` is False and
   a warning is printed).

A state (:meth:`measure`) is measured from its four full-sensor images: each camera's image is cut
into its two half-views (sensor crops around the configured sample extent, the other half masked),
the reference state is reconstructed on the ring of eight views (MIM between ring neighbours,
multi-view triangulation, one merged 360° cloud: :mod:`panodic.pipelines.ring_measure`).
With the exact ``snell`` model MIM starts from the nominal cylinder of ``rig.sample_radius_mm``,
so that neighbouring cameras match too, and a camera whose image matches no neighbouring camera
(an image from another camera: its two halves still agree) stops the run; ``dlt`` / ``warp``
stay single-camera stereo (the two halves of each camera), as in the paper. A later state is
tracked view by view from the reference images and re-triangulated with the same views;
the assembly strains it patch by patch (smoothed strain over ``strain.gauge_length_mm``) on one
closed tube mesh of the reference cloud, with triangle strains.
"""

from __future__ import annotations

import time

from panodic.errors import CalibrationError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config, load_rig
from panodic.pipelines.ring_calibration import (
    bath_for_config,
    bath_from_dict,
    bath_to_dict,
    fit_from_speckle_prism,
    in_air_cameras,
    view_from_dict,
    view_to_dict,
)
from panodic.pipelines.ring_runner import RingRunner

__all__ = ["BiprismRunner"]


# ----------------------------------------------------------------------------- biprism
class BiprismRunner(RingRunner):
    """Measures states of the multi-biprism rig (four cameras, eight half-views) from a config."""

    kind = "biprism"
    views_per_camera = 2

    @classmethod
    def dataset_config(cls, rig, states, sample_extent, calibration_meta=()) -> dict:
        out = super().dataset_config(rig, states, sample_extent, calibration_meta)
        if calibration_meta and not any(c.get("target") == "prism_dots"
                                        and c.get("medium") == "empty" for c in calibration_meta):
            out["calibration.prism_dots_empty_pattern"] = '""'  # no empty-bath images
        stage = [c for c in calibration_meta if c.get("stage_reading_mm") is not None]
        if stage:  # the speckled prism moved by the stage: what its reading showed
            out["calibration.speckle_prism_stage_patterns"] = (
                "[" + ", ".join(f'"calibration/{c["folder"]}/{{camera}}.tif"' for c in stage)
                + "]")
            out["calibration.speckle_prism_stage_mm"] = (
                "[" + ", ".join("[" + ", ".join(f"{v:.4f}" for v in c["stage_reading_mm"]) + "]"
                                for c in stage) + "]")
        return out

    @classmethod
    def calibrate(cls, cfg: Config, *, progress=None) -> RigCalibration:
        """Cameras (in air, posed) and the refraction treatment from the calibration images."""
        from panodic.pipelines.biprism_refraction import snell_views

        say = progress or (lambda msg: None)
        t0 = time.perf_counter()
        rig = load_rig(cfg)
        method = cfg["calibration"]["method"]
        cams, report = in_air_cameras(cfg, rig, progress=say)
        air_obs = report.pop("air_observations")
        cams, bath, report["bath"] = bath_for_config(cfg, rig, cams, air_obs, say)
        band = float(rig.edge_band_px)
        refraction = {"model": "square-bath-biprism", "method": method,
                      "bath": bath_to_dict(bath), "edge_band_px": band, "views": None}
        if method in ("dlt", "warp", "rays", "depth_warp"):
            models, rep = fit_from_speckle_prism(cfg, cams, bath, band, snell_views, say)
            refraction["views"] = [view_to_dict(method, v) for v in models[method]]
            report["refraction"] = rep
        report["seconds"] = time.perf_counter() - t0
        return RigCalibration(
            {c.name: c for c in cams}, refraction,
            "prism dot target frame: origin on the target axis at its mid-height, z up "
            "(the bath axis)", report)

    def _setup(self):
        from panodic.pipelines.biprism_refraction import snell_views

        r = self.calibration.refraction or {}
        if r.get("model") != "square-bath-biprism":
            raise CalibrationError("the calibration has no biprism refraction data (refraction."
                                   "model must be 'square-bath-biprism'); calibrate with "
                                   "`panodic calibrate rig` on a biprism configuration")
        self.treatment = r.get("method", "snell")
        self.bath = bath_from_dict(r.get("bath") or {})
        self.band = float(r.get("edge_band_px", self.rig.edge_band_px))
        self.geometry = snell_views(self.cameras, self.bath, self.band)
        if self.treatment == "snell":
            self.views = self.geometry
        else:
            data = r.get("views") or []
            if len(data) != len(self.geometry):
                raise CalibrationError(f"the calibration holds {len(data)} {self.treatment} "
                                       f"views; the rig has {len(self.geometry)} half-views")
            self.views = [view_from_dict(self.treatment, d, f"view{j}")
                          for j, d in enumerate(data)]

    def _prior(self, crops):
        # neighbouring cameras are matched (and checked) with the exact model only: the dlt /
        # warp half-views of two cameras disagree by tenths of a mm, so cross-camera rays would
        # mix those offsets inside a patch; they stay single-camera stereo, as in the paper
        if self.treatment != "snell":
            return None
        from panodic.pipelines.ring_priors import visible_cylinder_prior

        return visible_cylinder_prior(self.geometry, crops, self.radius_mm)

    def _check_cross_camera(self, ref) -> None:
        if self.treatment == "snell":
            super()._check_cross_camera(ref)

    def _image_set(self, state: str):
        from panodic.pipelines.ring_crops import CroppedSet, crop_for_points, half_images

        if getattr(self, "_crops", None) is None:
            self._crops = crop_for_points(self.geometry, self.crop_outline(), self.margin_px())
            self._masks = None
        images, self._masks = half_images(self._read_state(state), self.geometry, self._crops,
                                          self._masks)
        return CroppedSet(tuple(images), tuple(self._crops))


