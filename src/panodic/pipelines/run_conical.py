"""``panodic run`` runner of the four-camera conical-mirror pDIC rig (METHODS §5, §7, §10).

Calibration (:meth:`ConicalRunner.calibrate`): the in-air intrinsics (``calibration.intrinsics``:
"rig" = the rig description's lenses, or "checkerboard" = Zhang's method on each camera's in-air
checkerboard images, ``calibration.checkerboard_*``, flipped in x first where the camera looks
through the fold mirror), then one cone-dot image per camera (``calibration.images_pattern``) ->
DLT per camera on the undistorted dot pixels (``calibration.method = "dlt"``, the paper's model:
water absorbed by the DLT) and, for ``"exact"``, also the in-air camera whose pose is fitted
through the water surface. The calibration file (:func:`cone_rig_calibration`) holds the DLT
cameras under the configuration's camera names (common handedness) and, under ``refraction``, the
mirror model: ``{"model": "cone-mirror", "method", "cone": {apex_mm, axis, half_angle_rad,
h_range_mm}, "water_surface": {point_mm, normal} | null, "n_liquid", "flipped": {name: bool},
"exact_cameras": {name: camera dict} | null, "intrinsics": {name: camera dict} | null}``
(the in-air lenses whose distortion is undone before the DLT: checkerboard intrinsics);
``report`` holds the per-camera RMS and dots.
:func:`cone_calibrations` rebuilds the pipeline's calibrations from such a file, so a run from a
saved file gives the same results as one calibrated in memory.

Measurement: the surface chart, the four cameras' chart maps, the reference grid (on the reference
camera's chart of the reference image) and that chart's SIFT features are prepared once, in
``__init__``, before the states are dispatched; each state then needs only its own charts and
matches (3 for the reference state, 4 for the others) and the checked multi-parallax
triangulation (``pipelines.conical.measure_state``). :meth:`ConicalRunner.assemble` rejects the
deformed states' points whose displacement departs from their neighbours', meshes the grid
(closed around the turn) and records, per state, the rejected points by reason and the
circumferential coverage with its gaps (``SurfaceResults.metadata["checks"]``).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np

from panodic.calib.cone import ConeCalibration, DistortedDLTCamera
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

__all__ = ["ConicalRunner", "cone_rig_calibration", "cone_calibrations", "conical_settings",
           "scaled_options"]

MODEL = "cone-mirror"


def _vec(v) -> list:
    return [float(x) for x in np.asarray(v, float).ravel()]


def cone_rig_calibration(cals, names, method: str = "dlt",
                         intrinsics_report: dict | None = None) -> RigCalibration:
    """The calibration file form of 4 :class:`~panodic.calib.cone.ConeCalibration` (camera order).

    ``names``: the configuration's camera names; ``method``: "dlt" | "exact";
    ``intrinsics_report``: how the in-air intrinsics were found (kept in the report).
    """
    dlts, lenses = [], {}
    for n, c in zip(names, cals, strict=True):
        cam = c.camera
        if isinstance(cam, DistortedDLTCamera):
            lenses[n] = cam.intrinsics.to_dict()
            cam = cam.dlt
        if not isinstance(cam, DLTCamera):
            raise CalibrationError(f"camera {n!r}: a cone calibration holds a DLT camera; got "
                                   f"{type(cam).__name__}")
        dlts.append(cam)
    cone = cals[0].cone
    ws = cals[0].water_surface
    cameras = {n: DLTCamera(c.P, tuple(c.image_size), n)
               for n, c in zip(names, dlts, strict=True)}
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
        "intrinsics": lenses or None,
    }

    def _num(v):
        return None if v is None or not np.isfinite(v) else float(v)

    report = {
        "method": method,
        "intrinsics": intrinsics_report or {"source": "rig description"},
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
        lenses = ref.get("intrinsics") or {}
        rep = (cal.report or {}).get("cameras", {})
        dots = (cal.report or {}).get("dots", {})
        out = []
        for k, n in enumerate(names):
            cam = cal.cameras[n]
            if not isinstance(cam, DLTCamera):
                raise ConfigError(f"{where}: camera {n!r} is not a DLT camera")
            dlt_cam = cam
            if n in lenses:  # the DLT works on undistorted pixels behind the in-air lens
                cam = DistortedDLTCamera(cam, Camera.from_dict(lenses[n]))
            xy = np.asarray(dots.get(n, {}).get("xy_px", np.zeros((0, 2))), float).reshape(-1, 2)
            pw = np.asarray(dots.get(n, {}).get("points_mm", np.zeros((0, 3))), float)
            pw = pw.reshape(-1, 3)
            resid = cam.project(pw)[0] - xy if len(xy) else np.zeros((0, 2))
            r = rep.get(n, {})
            rms = float(r.get("rms_px", np.nan))
            dlt = DLTResult(dlt_cam.P, dlt_cam.L, rms, resid)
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
        if cfg["calibration"]["intrinsics"] == "checkerboard":
            import glob

            for c in cfg["images"]["cameras"]:
                rel = cfg["calibration"]["checkerboard_pattern"].format(camera=c)
                files += [pathlib.Path(p) for p in sorted(glob.glob(str(cfg.resolve(rel))))]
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
        from dataclasses import replace

        from panodic.pipelines.ring_calibration import config_intrinsics

        # the in-air lenses (common handedness): the description's, or Zhang's on the boards
        names = list(cfg["images"]["cameras"])
        nominal = [replace(c, name=n) for c, n in zip(rig.virtual_cameras(), names, strict=True)]
        intrinsics, rep_int = config_intrinsics(cfg, nominal, say,
                                                flipped=[bool(r % 2) for r in rig.reflections])
        say(f"calibrating 4 cameras from the cone dots ({method})")
        cals = calibrate_cameras([str(p) for p in paths], rig, sources=[str(p) for p in paths],
                                 exact=method == "exact", intrinsics=intrinsics)
        for name, c in zip(cfg["images"]["cameras"], cals, strict=True):
            say(f"  {name}: {c.n_dots}/{c.n_expected} dots, DLT RMS {c.rms_px:.3f} px")
        return cone_rig_calibration(cals, list(cfg["images"]["cameras"]), method, rep_int)

    def __init__(self, cfg: Config, calibration: RigCalibration):
        from panodic.pipelines.conical import reference_grid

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
        # the chart, its maps, the grid and the reference chart's SIFT features are prepared
        # once, before the states are dispatched (they pickle with the runner)
        self.grid = reference_grid(ref_img, views, self.calibrations[0].cone, self.settings,
                                   mask=mask, use_auto=cfg["roi"]["auto"])

    @property
    def reference(self) -> str:
        return self.cfg["images"]["reference_state"] or self.cfg["images"]["states"][0]

    def _reference_image(self):
        """The reference camera's reference image in the common handedness (the grid's)."""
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
        """One state's checked cloud: the reference grid matched into this state's images."""
        import time

        from panodic.pipelines.conical import _reason_counts, measure_state, normalised_images
        from panodic.pipelines.conical_checks import status_counts

        t0 = time.perf_counter()
        s, cals = self.settings, self.calibrations
        imgs = normalised_images(self._images(state), cals, f"state {state!r}")
        views = [c.view(s.model) for c in cals]
        ref_state = state == self.reference
        m = measure_state(imgs, self.grid, views, cals[0].cone, s, reference=ref_state,
                          what=(state, self.reference))
        rejected = {"points": status_counts(m["status"]),
                    "matching": {f"cam{k + 1}": _reason_counts(m["match_status"][k])
                                 for k in range(4) if not (ref_state and k == 0)}}
        return StateMeasurement(
            points=m["points"], valid=m["valid"], status=m["status"],
            ray_gap_mm=m["ray_gap_mm"], conditioning=m["conditioning"], n_rays=m["n_rays"],
            seconds=time.perf_counter() - t0,
            data={"grid_xy": self.grid.xy, "grid_shape": np.asarray(self.grid.shape),
                  "grid_index": self.grid.index, "xy_per_camera": m["xy_per_camera"],
                  "matched_per_camera": m["matched_per_camera"],
                  "match_status": m["match_status"], "rays_dropped": m["rays_dropped"],
                  "ray_gate_mm": m["ray_gate_mm"],
                  "rejected_json": np.array(json.dumps(rejected))}).with_views(
            self.cameras, m["matched_per_camera"].T, m["zncc_per_camera"].T)

    def assemble(self, measured: dict) -> SurfaceResults:
        """Every state on the chart grid's tube (closed around the turn): the deformed states'
        points whose displacement departs from their neighbours' rejected, the mesh of the
        points valid in every state, and per state the rejected points by reason and the
        circumference's coverage (``metadata["checks"]``)."""
        from dataclasses import replace

        from panodic.pipelines.conical import check_displacements, grid_coverage, grid_triangles
        from panodic.pipelines.conical_checks import status_counts

        # the configured states that were measured (the watch assembles those arrived so far)
        states = [self.reference] + [s for s in self.cfg["images"]["states"]
                                     if s != self.reference and s in measured]
        ref = measured[self.reference]
        checked = {}
        for s in states:
            m = measured[s]
            if s != self.reference:
                st = check_displacements(ref.points, m.points, m.status, self.grid,
                                         self.settings.neighbour_sd,
                                         float(m.data["ray_gate_mm"]))
                valid = st == PointStatus.MEASURED
                m = replace(m, status=st, valid=valid,
                            points=np.where(valid[:, None], m.points, np.nan))
            checked[s] = m
        valid_all = np.logical_and.reduce([checked[s].valid for s in states])
        triangles = grid_triangles(self.grid.shape, self.grid.index, valid_all)
        results = surface_results(self.cfg, states, checked, triangles, self.calibration)
        checks = {s: {"rejected": status_counts(checked[s].status),
                      "matching": json.loads(str(checked[s].data["rejected_json"])).get(
                          "matching", {}),
                      "coverage": grid_coverage(self.grid, checked[s].valid),
                      "grid_points": int(len(self.grid.cr))}
                  for s in states}
        return replace(results, metadata={**results.metadata, "checks": checks})


def scaled_options(width_px: int) -> dict:
    """Configuration values ([dic], [morph], [strain]) for conical images ``width_px`` wide.

    ``ConicalSettings.for_scale``: 21 chart px subsets / 2 px step at 3264 px wide, scaled
    (subsets >= 15 px, step >= 1); the stiff start field (10 x 24 control points, along x
    around), 3 guided-DIC rounds; 0.3 mm strain gauge.
    """
    from panodic.pipelines.conical import ConicalSettings

    s = ConicalSettings.for_scale(width_px / 3264.0)
    return {"subset_size_px": str(s.subset_size_px), "step_px": str(s.step_px),
            "control_points": f"[{s.control_points[0]}, {s.control_points[1]}]",
            "max_iterations": str(s.mim_iterations), "gauge_length_mm": f"{s.gauge_length_mm:g}"}
