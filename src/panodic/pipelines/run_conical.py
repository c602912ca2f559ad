"""``panodic run`` runner of the four-camera conical-mirror pDIC rig (METHODS §5, §7, §10).

Calibration (:meth:`ConicalRunner.calibrate`): one cone-dot image per camera
(``calibration.images_pattern``) -> DLT per camera (``calibration.method = "dlt"``, the paper's
model: water absorbed by the DLT) and, for ``"exact"``, also the in-air camera whose pose is fitted
through the water surface. The calibration file (:func:`cone_rig_calibration`) holds the DLT
cameras under the configuration's camera names (common handedness) and, under ``refraction``, the
mirror model: ``{"model": "cone-mirror", "method", "cone": {apex_mm, axis, half_angle_rad,
h_range_mm}, "water_surface": {point_mm, normal} | null, "n_liquid", "flipped": {name: bool},
"exact_cameras": {name: camera dict} | null}``; ``report`` holds the per-camera RMS and dots.
:func:`cone_calibrations` rebuilds the pipeline's calibrations from such a file, so a run from a
saved file gives the same results as one calibrated in memory.

Measurement: the reference grid (camera-1 annulus ROI of the reference image) and the reference
image's SIFT features are prepared once, in ``__init__``, before the states are dispatched; each
state then needs only its own MIM matches (3 for the reference state, 4 for the others; SIFT
detection in its own images only) and the multi-parallax triangulation.
"""

from __future__ import annotations

import json

import numpy as np

from panodic.calib.cone import ConeCalibration
from panodic.camera import Camera, DLTCamera, DLTResult
from panodic.constants import N_WATER
from panodic.errors import CalibrationError, ConfigError, InputError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config, load_rig
from panodic.io.images import read_image
from panodic.io.result_fields import PointStatus
from panodic.io.results import SurfaceResults
from panodic.optics.surfaces import Cone, Plane
from panodic.pipelines.measurement import StateMeasurement
from panodic.pipelines.surface_results import surface_results
from panodic.surface.mesh import lattice_triangles

__all__ = ["ConicalRunner", "cone_rig_calibration", "cone_calibrations", "conical_settings",
           "scaled_options"]

MODEL = "cone-mirror"


def _vec(v) -> list:
    return [float(x) for x in np.asarray(v, float).ravel()]


def cone_rig_calibration(cals, names, method: str = "dlt") -> RigCalibration:
    """The calibration file form of 4 :class:`~panodic.calib.cone.ConeCalibration` (camera order).

    ``names``: the configuration's camera names; ``method``: "dlt" | "exact".
    """
    if not all(isinstance(c.camera, DLTCamera) for c in cals):
        raise CalibrationError("only plain DLT cone calibrations can be saved (no in-air "
                               "distortion model in the calibration file)")
    cone = cals[0].cone
    ws = cals[0].water_surface
    cameras = {n: DLTCamera(c.camera.P, tuple(c.camera.image_size), n)
               for n, c in zip(names, cals, strict=True)}
    exact = None
    if method == "exact":
        exact = {n: c.exact.to_dict() for n, c in zip(names, cals, strict=True)}
    refraction = {
        "model": MODEL,
        "method": method,
        "cone": {"apex_mm": _vec(cone.apex), "axis": _vec(cone.axis),
                 "half_angle_rad": float(cone.half_angle_rad),
                 "h_range_mm": [float(v) for v in cone.h_range]},
        "water_surface": None if ws is None else {"point_mm": _vec(ws.point),
                                                  "normal": _vec(ws.unit_normal)},
        "n_liquid": float(cals[0].n_liquid),
        "flipped": {n: bool(c.flipped) for n, c in zip(names, cals, strict=True)},
        "exact_cameras": exact,
    }

    def _num(v):
        return None if v is None or not np.isfinite(v) else float(v)

    report = {
        "method": method,
        "cameras": {n: {"rms_px": float(c.rms_px), "dots_used": c.n_dots,
                        "dots_expected": int(c.n_expected), "exact_rms_px": _num(c.exact_rms_px),
                        "source": str(c.source),
                        "center_mm": _vec(c.camera.center)}
                    for n, c in zip(names, cals, strict=True)},
        "dots": {n: {"xy_px": np.asarray(c.xy_px, float).tolist(),
                     "points_mm": np.asarray(c.points_world, float).tolist()}
                 for n, c in zip(names, cals, strict=True)},
    }
    world = "cone frame: origin at the mirror apex, z along the cone axis toward the cameras, mm"
    return RigCalibration(cameras, refraction, world, report)


def _h_range(v):
    lo, hi = (float(x) if x is not None else np.inf for x in v)
    return lo, hi


def cone_calibrations(cal: RigCalibration, names, *, where: str = "calibration") -> list:
    """The 4 ConeCalibrations (camera order of ``names``) of a conical calibration file."""
    ref = cal.refraction or {}
    if not isinstance(ref, dict) or ref.get("model") != MODEL:
        raise ConfigError(f"{where}: not a conical-rig calibration (no cone-mirror model); "
                          "write one with `panodic calibrate rig CONFIG`")
    missing = [n for n in names if n not in cal.cameras]
    if missing:
        raise ConfigError(f"{where}: no camera {missing[0]!r}; it has {list(cal.cameras)} (the "
                          "names must match images.cameras)")
    try:
        c = ref["cone"]
        cone = Cone(c["apex_mm"], c["axis"], c["half_angle_rad"], _h_range(c["h_range_mm"]))
        w = ref.get("water_surface")
        ws = None if w is None else Plane(w["point_mm"], w["normal"])
        exact = ref.get("exact_cameras") or {}
        rep = (cal.report or {}).get("cameras", {})
        dots = (cal.report or {}).get("dots", {})
        out = []
        for k, n in enumerate(names):
            cam = cal.cameras[n]
            if not isinstance(cam, DLTCamera):
                raise ConfigError(f"{where}: camera {n!r} is not a DLT camera")
            xy = np.asarray(dots.get(n, {}).get("xy_px", np.zeros((0, 2))), float).reshape(-1, 2)
            pw = np.asarray(dots.get(n, {}).get("points_mm", np.zeros((0, 3))), float)
            pw = pw.reshape(-1, 3)
            resid = cam.project(pw)[0] - xy if len(xy) else np.zeros((0, 2))
            r = rep.get(n, {})
            rms = float(r.get("rms_px", np.nan))
            dlt = DLTResult(cam.P, cam.L, rms, resid)
            ex = Camera.from_dict(exact[n]) if n in exact else None
            ex_rms = r.get("exact_rms_px")
            out.append(ConeCalibration(
                k, n, str(r.get("source", cal.source)), cam, dlt, rms, xy, pw,
                int(r.get("dots_expected", len(xy))), bool(ref["flipped"][n]), cone, ws,
                float(ref.get("n_liquid", N_WATER)), ex,
                np.nan if ex_rms is None else float(ex_rms)))
    except (KeyError, TypeError, ValueError, InputError) as exc:
        raise ConfigError(f"{where}: incomplete cone-mirror model ({exc!r}); recalibrate with "
                          "`panodic calibrate rig CONFIG`") from None
    return out


def conical_settings(cfg: Config, width_px: int):
    """ConicalSettings of a configuration for images ``width_px`` wide."""
    from panodic.pipelines.conical import ConicalSettings

    c = cfg
    d = c["dic"]
    return ConicalSettings.for_scale(
        width_px / 3264.0,
        sample_z_range_mm=tuple(float(v) for v in c["rig"]["sample_z_range_mm"]),
        sample_radius_mm=float(c["rig"]["sample_radius_mm"]),
        subset_size_px=d["subset_size_px"],
        step_px=d["step_px"],
        dic_order=d["order"],
        zncc_min=d["zncc_min"],
        reverse_check_px=d["reverse_check_px"] or None,  # 0 = no check
        control_points=tuple(c["morph"]["control_points"]),
        mim_iterations=c["morph"]["max_iterations"],
        model="exact" if c["calibration"]["method"] == "exact" else "dlt",
        gauge_length_mm=c["strain"]["gauge_length_mm"] or 0.3,
    )


class ConicalRunner:
    """Measures states of the four-camera conical rig from a configuration (see module doc)."""

    @classmethod
    def dataset_config(cls, rig, states, sample_extent, calibration_meta=()) -> dict:
        """Configuration values (key -> TOML text) of a ``panodic synth`` conical data set: the
        cone-dot images it holds, the sample extent (radius_mm, z_low_mm, z_high_mm) when
        known, and matching sizes for its sensor (:func:`scaled_options`)."""
        water = rig.water_level_mm is not None
        out = {"calibration.images_pattern": '"calibration/cone_dots_water/{camera}.tif"' if water
               else '"calibration/cone_dots_air/{camera}.tif"'}
        if sample_extent:
            out["rig.sample_radius_mm"] = f"{sample_extent[0]:.6g}"
            out["rig.sample_z_range_mm"] = f"[{sample_extent[1]:.6g}, {sample_extent[2]:.6g}]"
        return out | scaled_options(rig.lens.image_size[0])

    @classmethod
    def calibration_inputs(cls, cfg: Config) -> list:
        pattern = cfg["calibration"]["images_pattern"]
        files = [cfg.resolve(pattern.format(camera=c)) for c in cfg["images"]["cameras"]] \
            if pattern else []
        if cfg["rig"]["description_file"]:
            files.append(cfg.resolve(cfg["rig"]["description_file"]))
        return files

    @classmethod
    def calibrate(cls, cfg: Config, *, progress=None) -> RigCalibration:
        """DLT (or exact) calibration of the 4 cameras from their cone-dot images."""
        from panodic.pipelines.conical_io import calibrate_cameras

        say = progress or (lambda msg: None)
        rig = load_rig(cfg)
        pattern = cfg["calibration"]["images_pattern"]
        if not pattern:
            raise ConfigError(
                "calibration.images_pattern is required for the conical rig: one "
                "image per camera of the dot pattern on the cone, e.g. "
                '"calibration/cone_dots_water/{camera}.tif"'
            )
        if "{camera}" not in pattern:
            raise ConfigError(f"calibration.images_pattern {pattern!r} needs the field {{camera}}")
        paths = []
        for cam in cfg["images"]["cameras"]:
            p = cfg.resolve(pattern.format(camera=cam))
            if not p.is_file():
                raise ConfigError(
                    f"calibration.images_pattern: camera {cam!r}: file not found: {p}"
                )
            paths.append(p)
        method = cfg["calibration"]["method"]
        say(f"calibrating 4 cameras from the cone dots ({method})")
        cals = calibrate_cameras([str(p) for p in paths], rig, sources=[str(p) for p in paths],
                                 exact=method == "exact")
        for name, c in zip(cfg["images"]["cameras"], cals, strict=True):
            say(f"  {name}: {c.n_dots}/{c.n_expected} dots, DLT RMS {c.rms_px:.3f} px")
        return cone_rig_calibration(cals, list(cfg["images"]["cameras"]), method)

    def __init__(self, cfg: Config, calibration: RigCalibration):
        from panodic.pipelines.conical import grid_features, reference_grid

        radius, zr = cfg["rig"]["sample_radius_mm"], cfg["rig"]["sample_z_range_mm"]
        if radius <= 0 or not zr:
            raise ConfigError(
                "rig.sample_radius_mm and rig.sample_z_range_mm are required for "
                "the conical rig (they bound the panoramic annulus ROI)"
            )
        self.cfg = cfg
        self.calibration = calibration
        # images.reference_camera first: its reference image defines the grid (the MIM source)
        names = list(cfg["images"]["cameras"])
        first = cfg["images"]["reference_camera"] or names[0]
        self.cameras = names = [first] + [n for n in names if n != first]
        where = f"calibration {calibration.source}" if calibration.source else "calibration"
        self.calibrations = cone_calibrations(calibration, names, where=where)
        if cfg["calibration"]["method"] == "exact" and self.calibrations[0].exact is None:
            raise ConfigError(f"{where} has no exact camera model; calibration.method = 'exact' "
                              "needs a calibration made with method 'exact'")
        ref_img = self._reference_image()
        self.settings = conical_settings(cfg, ref_img.shape[1])
        views = [c.view(self.settings.model) for c in self.calibrations]
        # the user's ROI mask (roi.mask_pattern) of the grid camera, in the common handedness
        from panodic.io.roi_files import config_masks
        from panodic.morph.handedness import normalize_handedness

        masks = config_masks(cfg, {names[0]: ref_img.shape[:2]})
        mask = None if masks is None else normalize_handedness(masks[names[0]],
                                                               self.calibrations[0].flipped)
        # the reference grid is prepared once, before the states are dispatched
        self.grid = reference_grid(ref_img, views, self.calibrations[0].cone, self.settings,
                                   mask=mask, use_auto=cfg["roi"]["auto"])
        # and so are the reference image's SIFT features (morph.mim.ReferenceFeatures, pickled
        # with the runner as uint8 descriptors): each state then detects SIFT in its own images
        self.features = grid_features(ref_img, self.grid, self.settings)

    @property
    def reference(self) -> str:
        return self.cfg["images"]["reference_state"] or self.cfg["images"]["states"][0]

    def _reference_image(self):
        """The reference camera's reference image in the common handedness (the MIM source)."""
        from panodic.errors import ImageError
        from panodic.morph.handedness import normalize_handedness

        cam = self.cameras[0]
        path = self.cfg.image_path(cam, self.reference)
        try:
            img = read_image(path)
        except ImageError as exc:
            raise ImageError(f"state {self.reference!r}, camera {cam!r}: {exc}") from None
        size = tuple(self.calibrations[0].camera.image_size)
        if img.shape[:2][::-1] != size:
            raise ImageError(f"{path}: image is {img.shape[1]} x {img.shape[0]} px, the "
                             f"calibration {size[0]} x {size[1]} px")
        return normalize_handedness(img, self.calibrations[0].flipped)

    def _images(self, state: str) -> list:
        from panodic.pipelines.run import read_state_images

        return read_state_images(self.cfg, state, self.cameras)

    def measure(self, state: str) -> StateMeasurement:
        """One state's cloud: the reference grid matched into this state's four images."""
        import time

        from panodic.pipelines.conical import (
            _reason_counts,
            match_state,
            normalised_images,
            triangulate_multiparallax,
        )

        t0 = time.perf_counter()
        s, cals = self.settings, self.calibrations
        ref_img = self._reference_image()
        imgs = normalised_images(self._images(state), cals, f"state {state!r}")
        views = [c.view(s.model) for c in cals]
        pts = self.grid[0]
        corr = match_state(ref_img, imgs, self.grid, views, cals[0].cone, s,
                           skip_first=state == self.reference, what=(state, self.reference),
                           features=self.features)
        xy = [corr[k].xy_target if k in corr else pts for k in range(4)]
        ok = [corr[k].valid if k in corr else np.ones(len(pts), bool) for k in range(4)]
        multi, _, _, _ = triangulate_multiparallax(views, xy, ok, s.min_rays)
        valid = multi.valid.copy()
        if s.max_ray_gap_mm is not None:
            valid &= multi.max_ray_distance_mm <= s.max_ray_gap_mm
        rejected = {f"cam{k + 1}": _reason_counts(c.status) for k, c in corr.items()}
        status = np.where(valid, PointStatus.MEASURED,
                          np.where(multi.valid, PointStatus.RAY_GAP, PointStatus.NOT_MATCHED))
        return StateMeasurement(
            points=np.where(valid[:, None], multi.points, np.nan), valid=valid,
            status=status.astype(np.int8), ray_gap_mm=multi.max_ray_distance_mm,
            conditioning=multi.conditioning, n_rays=multi.n_rays,
            seconds=time.perf_counter() - t0,
            data={"grid_xy": pts, "grid_shape": np.asarray(self.grid[1]),
                  "grid_index": self.grid[2],
                  "xy_per_camera": np.stack([np.asarray(v, float) for v in xy]),
                  "matched_per_camera": np.stack([np.asarray(v, bool) for v in ok]),
                  "rejected_json": np.array(json.dumps(rejected))})

    def assemble(self, measured: dict) -> SurfaceResults:
        """The lattice tube of the grid points valid in every state, and every state on it."""
        states = [self.reference] + [s for s in self.cfg["images"]["states"]
                                     if s != self.reference]
        ref = measured[self.reference].data
        rows, cols = (int(v) for v in ref["grid_shape"])
        valid_all = np.logical_and.reduce([measured[s].valid for s in states])
        full = np.zeros(rows * cols, bool)
        full[ref["grid_index"]] = valid_all
        lookup = np.full(full.size, -1, np.int64)
        lookup[ref["grid_index"]] = np.arange(len(measured[self.reference].points))
        triangles = lookup[lattice_triangles((rows, cols), full)]
        return surface_results(self.cfg, states, measured, triangles, self.calibration)


def scaled_options(width_px: int) -> dict:
    """Configuration values ([dic], [morph], [strain]) for conical images ``width_px`` wide.

    The paper's 31 px subsets / 6 px step at 3264 px wide, scaled (subsets >= 15 px); the stiff
    polar MIM field of the pipeline (10 x 24 control points, 6 iterations); 0.3 mm strain gauge.
    """
    from panodic.pipelines.conical import ConicalSettings

    s = ConicalSettings.for_scale(width_px / 3264.0)
    return {"subset_size_px": str(s.subset_size_px), "step_px": str(s.step_px),
            "control_points": f"[{s.control_points[0]}, {s.control_points[1]}]",
            "max_iterations": str(s.mim_iterations), "gauge_length_mm": f"{s.gauge_length_mm:g}"}
