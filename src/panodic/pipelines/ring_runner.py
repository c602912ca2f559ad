"""The ring runner of ``panodic run``: what the biprism and surround rigs share.

A state (:meth:`RingRunner.measure`) is measured from its full-sensor images: each camera's image
is cut into its views (sensor windows around the configured sample extent: the biprism's two
half-views, a surround camera's one view), the reference state is reconstructed on the ring of
views (MIM between ring neighbours, multi-view triangulation, one merged 360° cloud:
:mod:`panodic.pipelines.ring_measure`); a later state is tracked view by view from the reference
images and triangulated again with the same views, patch by patch. :meth:`assemble` meshes the
reference cloud as one closed tube and computes every state's strain there
(:func:`panodic.pipelines.surface_results.surface_results`; the smoothed strain patch by patch,
:func:`panodic.pipelines.ring_measure.patch_strain`).
"""

from __future__ import annotations

import dataclasses
import pathlib
import time

import numpy as np

from panodic.errors import CalibrationError, ImageError, InputError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config, load_rig
from panodic.io.images import read_image
from panodic.io.result_fields import PointStatus
from panodic.io.results import SurfaceResults
from panodic.pipelines.measurement import StateMeasurement
from panodic.pipelines.ring_calibration import (
    RingSettings,
    cylinder_outline,
    ring_calibration_inputs,
    sample_extent,
)

__all__ = ["RingRunner"]


# ----------------------------------------------------------------------------- the ring runner
class RingRunner:
    """What the biprism and surround runners share: reference reconstruction, tracking, strain.

    Subclasses provide ``kind``, ``_setup()`` (``self.views`` the measuring models per view,
    ``self.geometry`` the exact views used for the crops, ``self.treatment``), and
    ``_image_set(state)``. Picklable: the per-process reference cache is not pickled.
    """

    kind = ""
    #: Axial extent a ``panodic synth`` data set's configuration measures (the central part of
    #: the 80 mm sample, as the biprism demo; widen rig.sample_z_range_mm to measure more).
    dataset_z_range_mm = (-8.0, 8.0)

    @classmethod
    def dataset_config(cls, rig, states, sample_extent, calibration_meta=()) -> dict:
        """Configuration values (key -> TOML text) of a ``panodic synth`` data set: the nominal
        radius (``sample_extent[0]``, else 7.5 mm), :attr:`dataset_z_range_mm`, intrinsics from
        the data set's checkerboards when it has them (``calibration_meta``: twin.json's
        "calibration" list), and matching sizes in pixels for the rig's scale (1.9 mm subsets,
        0.5 mm step: the paper's 42 / 11 px)."""
        z0, z1 = cls.dataset_z_range_mm
        out = {"rig.sample_radius_mm": f"{sample_extent[0] if sample_extent else 7.5:.6g}",
               "rig.sample_z_range_mm": f"[{z0:g}, {z1:g}]"}
        boards = [c for c in calibration_meta
                  if c.get("target") == "checkerboard" and "square_mm" in c]
        if boards:
            cols, rows = boards[0]["inner_corners"]
            out["calibration.intrinsics"] = '"checkerboard"'
            out["calibration.checkerboard_inner_corners"] = f"[{cols}, {rows}]"
            out["calibration.checkerboard_square_mm"] = f"{boards[0]['square_mm']:.6g}"
        mm_per_px = rig.mm_per_px()
        out["dic.subset_size_px"] = str(max(11, int(round(1.9 / mm_per_px)) | 1))
        out["dic.step_px"] = str(max(2, int(round(0.5 / mm_per_px))))
        return out

    @classmethod
    def calibration_inputs(cls, cfg: Config) -> list[pathlib.Path]:
        """The calibration files of ``cfg`` (pipelines.run hashes them to reuse a calibration)."""
        return ring_calibration_inputs(cfg)

    def __init__(self, cfg: Config, calibration: RigCalibration):
        self.cfg = cfg
        self.calibration = calibration
        self.rig = load_rig(cfg)
        names = cfg["images"]["cameras"]
        missing = [n for n in names if n not in calibration.cameras]
        if missing:
            raise CalibrationError(f"the calibration has no camera(s) {missing} (it has "
                                   f"{list(calibration.cameras)}); recalibrate for this "
                                   "configuration")
        self.cameras = [calibration.cameras[n] for n in names]
        self.radius_mm, self.z0_mm, self.z1_mm = sample_extent(cfg)
        mm_per_px = float(np.linalg.norm(self.cameras[0].center)) / float(self.cameras[0].K[0, 0])
        self.settings = RingSettings.from_config(cfg, mm_per_px)
        self._cache = None
        self._setup()

    def __getstate__(self):
        # a shipped runner (a Dask task) carries the reference reconstruction, made once here,
        # but not the reference images: the worker reads them again (cheap next to the MIM)
        _, ref, fit = self._reference_data()
        state = dict(self.__dict__)
        state["_cache"] = None
        state["_shipped"] = (ref, fit)
        return state

    @property
    def reference(self) -> str:
        return self.cfg["images"]["reference_state"] or self.cfg["images"]["states"][0]

    # -- subclass hooks
    def _setup(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _image_set(self, state: str):  # pragma: no cover - abstract
        raise NotImplementedError

    def _prior(self, crops):
        return None

    def _read_state(self, state: str) -> list:
        out = []
        for cam, c in zip(self.cfg["images"]["cameras"], self.cameras, strict=True):
            path = self.cfg.image_path(cam, state)
            try:
                im = read_image(path)
            except ImageError as exc:
                raise ImageError(f"state {state!r}, camera {cam!r}: {exc}") from None
            if tuple(im.shape[1::-1]) != tuple(c.image_size):
                raise ImageError(f"state {state!r}, camera {cam!r}: {path} is {im.shape[1]} x "
                                 f"{im.shape[0]} px but the calibrated camera has "
                                 f"{c.image_size[0]} x {c.image_size[1]} px")
            out.append(im)
        return out

    def crop_outline(self) -> np.ndarray:
        """The sample region the sensor windows must hold in every state (a deformed sample
        grows: 15 % + 0.5 mm radial margin)."""
        return cylinder_outline(1.15 * self.radius_mm + 0.5, self.z0_mm, self.z1_mm)

    def margin_px(self) -> float:
        """Margin of the sensor windows around the sample extent (px)."""
        return 1.5 * self.settings.subset_size_px

    def _reference_data(self):
        """(reference image set, Reference, cylinder fit), computed once (a shipped runner brings
        the reconstruction and reads only the images)."""
        shipped = self.__dict__.get("_shipped")
        if self._cache is None and shipped is not None:
            self._cache = (self._image_set(self.reference), *shipped)
        if self._cache is None:
            from panodic.io.roi_files import combine_roi, config_masks, crop_mask
            from panodic.pipelines.ring_measure import reconstruct_reference
            from panodic.pipelines.ring_recon import sample_roi
            from panodic.recon.cylinder import fit_cylinder

            s = self.settings
            ref_set = self._image_set(self.reference)
            # grid: on the sample by half a subset and inside the configured extent (the crop's
            # margin band, where the sample runs on past z0 / z1, holds no grid point)
            b = int(self.margin_px())
            names = list(self.cfg["images"]["cameras"])
            # the user's ROI masks (roi.mask_pattern; sensor pixels of each camera)
            masks = config_masks(self.cfg, {n: (c.image_size[1], c.image_size[0])
                                            for n, c in zip(names, self.cameras, strict=True)})
            grid_rois = []
            for v, im in enumerate(ref_set.images):
                roi = sample_roi(im, s.subset_size_px)
                if masks is not None:
                    crop = ref_set.crops[v]
                    user = crop_mask(masks[names[v // self.views_per_camera]], crop.offset_px,
                                     crop.size)
                    roi = combine_roi(roi, user, self.cfg["roi"]["auto"])
                roi[:b], roi[-b:], roi[:, :b], roi[:, -b:] = False, False, False, False
                grid_rois.append(roi)
            ref = reconstruct_reference(ref_set, {self.treatment: self.views},
                                        subset_size_px=s.subset_size_px, step_px=s.step_px,
                                        mim_settings=s.mim, merge_radius_mm=s.merge_radius_mm,
                                        max_ray_mm=s.max_ray_mm, primary=self.treatment,
                                        prior=self._prior(ref_set.crops), rois=grid_rois)
            # tracking: the subsets may use the whole sample region (points matched near a
            # neighbour's silhouette are within half a subset of its edge)
            ref = dataclasses.replace(ref, rois=[sample_roi(im, 1) for im in ref_set.images])
            if len(ref.cloud.points) < 20:
                raise InputError(f"reference state {self.reference!r}: only "
                                 f"{len(ref.cloud.points)} points reconstructed; check the "
                                 "sample extent (rig.sample_*), the images and the calibration")
            self._check_cross_camera(ref)
            fit = fit_cylinder(ref.cloud.points, axis_guess=[0.0, 0.0, 1.0])
            self._cache = (ref_set, ref, fit)
        return self._cache

    views_per_camera = 1
    #: Fewest of a camera's master grid points matched in another camera's view.
    min_cross_camera_fraction = 0.01

    def _check_cross_camera(self, ref) -> None:
        """InputError when a camera's image matches no other camera's: its two biprism halves
        agree with each other (one camera's image), so a wrong camera's image would otherwise
        give a self-consistent but misplaced patch."""
        vpc = self.views_per_camera
        names = self.cfg["images"]["cameras"]
        for k, name in enumerate(names):
            n_grid, n_cross = 0, 0
            for p in ref.patches:
                if p.views[0] // vpc != k:
                    continue
                other = [i for i, v in enumerate(p.views) if v // vpc != k]
                n_grid += p.xy.shape[1]
                if other:
                    n_cross += int(np.any(p.valid[other], axis=0).sum())
            if n_grid and n_cross < self.min_cross_camera_fraction * n_grid:
                raise InputError(
                    f"state {self.reference!r}, camera {name!r}: its image matches none of the "
                    f"neighbouring cameras' images ({n_cross} of {n_grid} points); is "
                    f"{self.cfg.image_path(name, self.reference)} from another camera, or does "
                    "it not show the sample?")

    def measure(self, state: str) -> StateMeasurement:
        """One state on the reference's merged points: the reference cloud itself, or the points
        tracked into this state and triangulated again patch by patch (kept in ``data`` for the
        patch-wise strain of :meth:`assemble`); per view, whether its source patch matched the
        point in this view (MIM from the master in the reference, tracking later) and how well
        (:func:`panodic.pipelines.ring_recon.view_matches`)."""
        from panodic.pipelines.ring_recon import view_matches

        t0 = time.perf_counter()
        ref_set, ref, fit = self._reference_data()
        cloud = ref.cloud
        n = len(cloud.points)
        if state == self.reference:
            src = [(ref.patches[p].views[0], ref.patches[p].xy[0][r])
                   for p, r in zip(cloud.source_patch, cloud.source_row, strict=True)]
            data = {"cloud_source_patch": np.asarray(cloud.source_patch, np.int64),
                    "cloud_source_row": np.asarray(cloud.source_row, np.int64),
                    "seam_mm": np.asarray(cloud.seam_mm, float),
                    "source_view": np.array([v for v, _ in src], np.int64),
                    "source_xy_px": np.array([xy for _, xy in src], float).reshape(-1, 2),
                    "axis_point": np.asarray(fit.point, float),
                    "axis_dir": np.asarray(fit.axis, float),
                    "reference_seconds": np.array(ref.seconds)}
            return StateMeasurement(cloud.points, np.ones(n, bool), np.zeros(n, np.int8),
                                    cloud.ray_mm, cloud.quality, cloud.n_rays.astype(np.int64),
                                    time.perf_counter() - t0, np.zeros_like(cloud.points),
                                    data).with_views(self.view_names(),
                                                     *view_matches(ref.patches, cloud,
                                                                   len(self.views)))
        from panodic.pipelines.ring_measure import track_state
        from panodic.pipelines.ring_recon import patch_points, patch_quality

        s = self.settings
        tracked = track_state(ref, ref_set, self._image_set(state), {self.treatment: self.views},
                              s.dic, treatments=(self.treatment,), max_ray_mm=s.max_ray_mm)
        ref_tris, cur_tris, _ = tracked[self.treatment]
        disp = patch_points(cur_tris, cloud) - patch_points(ref_tris, cloud)
        ok = np.all(np.isfinite(disp), axis=1)
        q = patch_quality(cur_tris, cloud)  # this state's own triangulation quality
        data = {"patch_sizes": np.array([len(t.points) for t in ref_tris], np.int64),
                "patch_ref_points": np.vstack([t.points for t in ref_tris]),
                "patch_ref_valid": np.concatenate([t.valid for t in ref_tris]),
                "patch_cur_points": np.vstack([t.points for t in cur_tris]),
                "patch_cur_valid": np.concatenate([t.valid for t in cur_tris]),
                "track_seconds": np.array(tracked["track_s"])}
        status = np.where(ok, PointStatus.MEASURED, PointStatus.NOT_TRACKED).astype(np.int8)
        return StateMeasurement(np.where(ok[:, None], cloud.points + disp, np.nan), ok, status,
                                q["ray_gap_mm"], q["conditioning"], q["n_rays"],
                                time.perf_counter() - t0, np.where(ok[:, None], disp, np.nan),
                                data).with_views(self.view_names(),
                                                 *view_matches(tracked["patches"], cloud,
                                                               len(self.views)))

    def view_names(self) -> list[str]:
        """The views' names: the cameras', ``<camera>_half<k>`` (k = 1, 2) for a camera cut
        into two half-views."""
        vpc = self.views_per_camera
        return [c if vpc == 1 else f"{c}_half{h + 1}"
                for c in self.cfg["images"]["cameras"] for h in range(vpc)]

    def _patch_smoothed_strain(self, cloud):
        """The smoothed strain of a state patch by patch (ring_measure.patch_strain), as the
        point fields of surface_results."""
        from panodic.pipelines.ring_measure import patch_strain

        def smoothed(ref, cur, gauge_mm, axis) -> dict:
            d = cur.data
            cuts = np.cumsum(d["patch_sizes"])[:-1]
            ref_tris = [_PatchPoints(p, v) for p, v in zip(
                np.split(d["patch_ref_points"], cuts), np.split(d["patch_ref_valid"], cuts),
                strict=True)]
            cur_tris = [_PatchPoints(p, v) for p, v in zip(
                np.split(d["patch_cur_points"], cuts), np.split(d["patch_cur_valid"], cuts),
                strict=True)]
            cs, _ = patch_strain(ref_tris, cur_tris, cloud, gauge_mm, axis)
            return {f"smoothed_{k}": np.where(cs.valid, getattr(cs, k), np.nan)
                    for k in ("E1", "E2", "trace", "E_cc", "E_aa", "E_ca")}

        return smoothed

    def assemble(self, measured: dict) -> SurfaceResults:
        """Closed tube mesh of the reference cloud; every state on it (surface_results), the
        smoothed strain patch by patch."""
        from panodic.pipelines.ring_recon import PatchCloud
        from panodic.pipelines.surface_results import surface_results
        from panodic.surface.mesh import tube_mesh

        # the configured states that were measured (the watch assembles those arrived so far)
        states = [self.reference] + [s for s in self.cfg["images"]["states"]
                                     if s != self.reference and s in measured]
        ref = measured[self.reference]
        d = ref.data
        ap, ad = np.asarray(d["axis_point"], float), np.asarray(d["axis_dir"], float)
        tri = tube_mesh(ref.points, ap, ad, valid=ref.valid)
        cloud = PatchCloud(ref.points, d["cloud_source_patch"], d["cloud_source_row"],
                           ref.conditioning, ref.ray_gap_mm, ref.n_rays, d["seam_mm"])
        # seams and sources: the reference's merged cloud, which later states are tracked from
        quality = {k: np.asarray(d[k]) for k in ("seam_mm", "source_view", "source_xy_px")}
        s = self.settings
        return surface_results(
            self.cfg, states, measured, tri, self.calibration, axis=(ap, ad),
            smoothed=self._patch_smoothed_strain(cloud), gauge_length_mm=s.gauge_length_mm,
            quality=quality,
            metadata={"treatment": self.treatment, "gauge_length_mm": s.gauge_length_mm,
                      "subset_size_px": s.subset_size_px, "step_px": s.step_px})


class _PatchPoints:
    """One patch's triangulated points and validity (what patch_strain reads of a
    Triangulation)."""

    def __init__(self, points, valid):
        self.points = np.asarray(points, float)
        self.valid = np.asarray(valid, bool)
