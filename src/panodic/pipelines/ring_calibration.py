"""Calibration of the ring rigs (biprism, surround) from the images a configuration names.

Used by :mod:`panodic.pipelines.run_biprism` / :mod:`panodic.pipelines.run_surround`:

- :func:`camera_files`, :func:`ring_calibration_inputs`: the calibration images of
  ``[calibration]`` (errors name the key, the camera and the file);
- :func:`in_air_cameras`: intrinsics (rig description or Zhang on the checkerboards) and poses
  from the prismatic dot target in air (:func:`panodic.calib.prism_target.prism_pose`; a camera
  facing one face squarely sees coplanar dots: PnP pose, no DLT cross-check);
- :func:`bath_for_config`: the bath from the rig description or recovered from the in-water dot
  images (:func:`panodic.calib.bath_images.calibrate_bath_from_images`);
- :func:`fit_from_speckle_prism`: the dlt / warp half-views from the speckled prism in air and in
  water (:mod:`panodic.pipelines.biprism_refraction`);
- JSON forms of the bath and of the dlt / warp views (the calibration file's ``refraction``).
"""

from __future__ import annotations

import dataclasses
import glob
import pathlib

import numpy as np

from panodic.camera import Camera
from panodic.errors import CalibrationError, ConfigError, ImageError, PanodicError
from panodic.io.config import Config
from panodic.io.images import read_image

__all__ = ["camera_files", "ring_calibration_inputs", "read_calibration_image",
           "RingSettings", "sample_extent", "cylinder_outline", "in_air_cameras",
           "bath_for_config", "fit_from_speckle_prism", "bath_to_dict", "bath_from_dict",
           "view_to_dict", "view_from_dict"]


# ----------------------------------------------------------------------------- configuration
def camera_files(cfg: Config, key: str, *, what: str) -> list[pathlib.Path]:
    """One file per configured camera from ``calibration.<key>`` (a ``{camera}`` pattern)."""
    pattern = cfg["calibration"][key]
    if not pattern:
        raise ConfigError(f"calibration.{key} is required: {what}, one image per camera, e.g. "
                          f'"calibration/{key.replace("_pattern", "")}/{{camera}}.tif"')
    return _pattern_files(cfg, pattern, key)


_INPUT_KEYS = ("checkerboard_pattern", "prism_dots_air_pattern", "prism_dots_water_pattern",
               "prism_dots_empty_pattern", "speckle_prism_air_pattern",
               "speckle_prism_water_pattern")


def ring_calibration_inputs(cfg: Config) -> list[pathlib.Path]:
    """Every file a biprism / surround calibration may read (for the calibration cache key)."""
    files = []
    patterns = [cfg["calibration"][key] for key in _INPUT_KEYS]
    for pattern in patterns + list(cfg["calibration"]["speckle_prism_stage_patterns"]):
        if pattern:
            for cam in cfg["images"]["cameras"]:
                rel = pattern.format(camera=cam)
                files += [pathlib.Path(p) for p in sorted(glob.glob(str(cfg.resolve(rel))))]
    return files


def read_calibration_image(path, key: str, camera: str) -> np.ndarray:
    try:
        return read_image(path)
    except ImageError as exc:
        raise ImageError(f"calibration.{key}, camera {camera!r}: {exc}") from None


@dataclasses.dataclass(frozen=True)
class RingSettings:
    """Matching and strain settings of a ring runner, from the configuration (px, mm)."""

    subset_size_px: int
    step_px: int
    mm_per_px: float
    dic: object
    mim: object
    gauge_length_mm: float
    merge_radius_mm: float
    max_ray_mm: float = 0.1

    @classmethod
    def from_config(cls, cfg: Config, mm_per_px: float) -> RingSettings:
        from panodic.dic.settings import DICSettings
        from panodic.morph.mim import MorphSettings

        d, m = cfg["dic"], cfg["morph"]
        mim = MorphSettings(dic=DICSettings(subset_size_px=d["subset_size_px"], order=2,
                                            reverse_check_px=0.1, zncc_min=d["zncc_min"],
                                            seed="none"),
                            control_points=tuple(m["control_points"]),
                            max_iterations=m["max_iterations"], tolerance_px=m["tolerance_px"])
        # tracking: a subset may reach 40 % off the sample region (points matched near a
        # neighbour view's silhouette; ZNCC and the displacement outlier test guard them)
        dic = DICSettings(subset_size_px=d["subset_size_px"], step_px=d["step_px"],
                          order=d["order"], zncc_min=d["zncc_min"], seed="auto",
                          reverse_check_px=d["reverse_check_px"] or None, roi_fraction=0.6)
        gauge = cfg["strain"]["gauge_length_mm"] or 4 * d["step_px"] * mm_per_px
        return cls(d["subset_size_px"], d["step_px"], mm_per_px, dic, mim, gauge,
                   0.5 * d["step_px"] * mm_per_px)


def sample_extent(cfg: Config) -> tuple[float, float, float]:
    radius, zr = cfg["rig"]["sample_radius_mm"], cfg["rig"]["sample_z_range_mm"]
    if not radius > 0 or not zr:
        raise ConfigError(
            f"rig.sample_radius_mm and rig.sample_z_range_mm are required for the "
            f"{cfg['rig']['type']} rig (the nominal sample radius and the measured axial extent "
            "[low, high] in mm: they place the sensor windows and the matching start)")
    return float(radius), float(zr[0]), float(zr[1])


def cylinder_outline(radius_mm: float, z0_mm: float, z1_mm: float, n: int = 72) -> np.ndarray:
    """Points on the silhouette of a cylinder about z between two heights (mm, world frame)."""
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.column_stack([radius_mm * np.cos(phi), radius_mm * np.sin(phi)])
    return np.vstack([np.column_stack([ring, np.full(n, z)]) for z in (z0_mm, z1_mm)])


# ----------------------------------------------------------------------------- in-air cameras
def _prism_geometry(cfg: Config):
    from panodic.calib.prism_target import prism_target_dots

    c = cfg["calibration"]
    try:
        return prism_target_dots(c["prism_target_side_mm"], c["prism_target_height_mm"],
                                 c["prism_dot_pitch_mm"], c["prism_dot_diameter_mm"])
    except PanodicError as exc:
        raise ConfigError(f"calibration.prism_target_*: {exc}") from None


def config_intrinsics(cfg: Config, nominal: list, say, flipped=None) -> tuple[list, dict]:
    """Nominal cameras with their intrinsics from the rig description or the checkerboards.

    ``flipped``: per camera, whether its images are seen through an odd number of plane mirrors
    (the conical rig's fold mirror); they are flipped in x before Zhang's method, so that the
    intrinsics are those of the proper camera (the common handedness of ``morph.handedness``).
    """
    c = cfg["calibration"]
    if c["intrinsics"] == "rig":
        return nominal, {"source": "rig description"}
    from panodic.calib.patterns import Pattern
    from panodic.calib.zhang import calibrate_intrinsics_from_images

    cols, rows = c["checkerboard_inner_corners"]
    pattern = Pattern("checkerboard", cols, rows, c["checkerboard_square_mm"])
    out, rep = [], {"source": "checkerboard", "cameras": {}}
    for cam, name in zip(nominal, cfg["images"]["cameras"], strict=True):
        rel = c["checkerboard_pattern"].format(camera=name)
        paths = sorted(glob.glob(str(cfg.resolve(rel))))
        if len(paths) < 3:
            raise ConfigError(f"calibration.checkerboard_pattern: camera {name!r}: "
                              f"{len(paths)} image(s) match {cfg.resolve(rel)}; Zhang's method "
                              "needs at least 3 board poses")
        images = [read_calibration_image(p, "checkerboard_pattern", name) for p in paths]
        if flipped is not None and flipped[len(out)]:
            images = [np.ascontiguousarray(np.fliplr(im)) for im in images]
        try:
            res = calibrate_intrinsics_from_images(images, pattern,
                                                   names=[pathlib.Path(p).name for p in paths],
                                                   name=name)
        except PanodicError as exc:
            raise CalibrationError(f"camera {name!r}: intrinsics from the checkerboards "
                                   f"failed: {exc}") from None
        k = res.camera
        if tuple(k.image_size) != tuple(cam.image_size):
            raise CalibrationError(f"camera {name!r}: checkerboard images are "
                                   f"{k.image_size[0]} x {k.image_size[1]} px but the rig's "
                                   f"sensor is {cam.image_size[0]} x {cam.image_size[1]} px")
        out.append(Camera(k.K, k.dist, cam.R, cam.t, cam.image_size, name))
        rep["cameras"][name] = {"rms_px": float(res.rms_px), "views": len(res.views_used),
                                "fx_px": float(k.K[0, 0])}
        say(f"[calibrate] {name}: intrinsics RMS {res.rms_px:.3f} px "
            f"({len(res.views_used)} boards)")
    return out, rep


def in_air_cameras(cfg: Config, rig, *, progress=None) -> tuple[list, dict]:
    """Posed in-air cameras (config camera names) and a JSON-able report of their calibration."""
    from panodic.calib.prism_target import prism_pose

    say = progress or (lambda msg: None)
    names = cfg["images"]["cameras"]
    nominal = [dataclasses.replace(c, name=n) for c, n in zip(rig.cameras(), names, strict=True)]
    nominal, rep_int = config_intrinsics(cfg, nominal, say)
    paths = camera_files(cfg, "prism_dots_air_pattern",
                         what="the prismatic dot target in air (camera poses)")
    pts, normals = _prism_geometry(cfg)
    c = cfg["calibration"]
    cams, rep, obs = [], {"intrinsics": rep_int, "poses": {}}, []
    for cam, name, path in zip(nominal, names, paths, strict=True):
        image = read_calibration_image(path, "prism_dots_air_pattern", name)
        if tuple(image.shape[1::-1]) != tuple(cam.image_size):
            raise CalibrationError(f"calibration.prism_dots_air_pattern: {path} is "
                                   f"{image.shape[1]} x {image.shape[0]} px but camera {name!r} "
                                   f"has {cam.image_size[0]} x {cam.image_size[1]} px")
        mm_per_px = float(np.linalg.norm(cam.center)) / float(cam.K[0, 0])
        kw = {"pitch_mm": c["prism_dot_pitch_mm"],
              "dot_size_px": 1.6 * c["prism_dot_diameter_mm"] / mm_per_px}
        try:
            pp = prism_pose(image, cam, pts, normals, **kw)
        except CalibrationError as exc:
            raise CalibrationError(f"{path}: {exc}") from None
        # a camera facing one face squarely sees coplanar dots: PnP pose, no DLT cross-check
        posed, n_dots, rms = pp.camera, len(pp.point_ids), pp.rms_px
        dlt_rms = pp.dlt_rms_px if pp.dlt is not None else None  # (JSON: no NaN)
        obs.append((pp.point_ids, pp.xy_px))
        cams.append(dataclasses.replace(posed, name=name))
        rep["poses"][name] = {"dots": int(n_dots), "rms_px": float(rms),
                              "dlt_rms_px": None if dlt_rms is None else float(dlt_rms),
                              "image": str(path)}
        say(f"[calibrate] {name}: pose from {n_dots} dots, RMS {rms:.3f} px")
    rep["air_observations"] = obs  # (point_ids, xy_px) per camera; popped by the callers
    return cams, rep


# ----------------------------------------------------------------------------- refraction data
def bath_to_dict(bath) -> dict:
    return bath.to_dict()


def bath_from_dict(d: dict):
    from panodic.optics.biprism import SquareBath

    try:
        return SquareBath.from_dict(d)
    except (KeyError, TypeError, ValueError, PanodicError) as exc:
        raise CalibrationError(f"the calibration's refraction.bath is incomplete or wrong ({exc}); "
                               "recalibrate with `panodic calibrate rig`") from None


def _nan_to_none(a):
    return [[None if not np.isfinite(v) else float(v) for v in row] for row in np.asarray(a)]


def view_to_dict(name: str, view) -> dict:
    """JSON form of one calibrated half-view model (dlt: P; warp: P + spline warp; rays /
    depth_warp: their own, calib.ray_field)."""
    if name in ("rays", "depth_warp"):
        return view.to_dict()
    cam = view.camera
    d = {"P": np.asarray(cam.P).tolist(), "image_size": list(cam.image_size)}
    if name == "warp":
        w = view.warp
        d["warp"] = {"axis_x": [w.axis_x.lo, w.axis_x.hi, w.axis_x.n, bool(w.axis_x.periodic)],
                     "axis_y": [w.axis_y.lo, w.axis_y.hi, w.axis_y.n, bool(w.axis_y.periodic)],
                     "coef_shape": list(w.coef.shape),
                     "coef": _nan_to_none(np.asarray(w.coef).reshape(-1, w.coef.shape[-1]))}
    return d


def view_from_dict(name: str, d: dict, label: str):
    from panodic.calib.warp import WarpCorrectedView
    from panodic.camera.dlt import DLTCamera
    from panodic.morph.field import Axis, SplineField
    from panodic.optics.views import CentralView

    if name in ("rays", "depth_warp"):
        from panodic.calib.ray_field import ray_view_from_dict

        if not isinstance(d, dict) or d.get("model") != name:
            raise CalibrationError(f"the calibration's view {label!r} is not a {name} view "
                                   f"(its model is {d.get('model') if isinstance(d, dict) else d!r}"
                                   "); recalibrate with `panodic calibrate rig`")
        return ray_view_from_dict(d, label)
    try:
        cam = DLTCamera(np.asarray(d["P"], float), tuple(d["image_size"]), label)
        if name == "dlt":
            return CentralView(cam)
        w = d["warp"]
        coef = np.array([[np.nan if v is None else v for v in row] for row in w["coef"]], float)
        field = SplineField(Axis(*w["axis_x"]), Axis(*w["axis_y"]),
                            coef.reshape(tuple(w["coef_shape"])))
        return WarpCorrectedView(cam, field, label)
    except (KeyError, TypeError, ValueError, PanodicError) as exc:
        raise CalibrationError(f"the calibration's {name} view {label!r} is incomplete or wrong "
                               f"({exc}); recalibrate with `panodic calibrate rig`") from None


def bath_for_config(cfg: Config, rig, cameras, air_observations, say):
    """(cameras, bath, report): the rig description's bath, or the bath recovered from the
    in-water dot images (and, with ``calibration.prism_dots_empty_pattern``, the empty-bath
    images that fix the wall thickness) with the poses refined jointly (calib.bath_images).

    Without empty-bath images the wall thickness trades against the inner half width:
    ``report["thickness_observable"]`` is False and a warning is printed through ``say``.
    """
    if cfg["calibration"]["bath"] == "rig":
        say("[calibrate] bath geometry from the rig description")
        return cameras, rig.bath(), {"source": "rig description"}
    from panodic.calib.bath_images import DotTarget, calibrate_bath_from_images

    c = cfg["calibration"]
    names = cfg["images"]["cameras"]
    paths = camera_files(cfg, "prism_dots_water_pattern",
                         what="the prismatic dot target in the filled bath (bath = \"dots\")")
    images = [read_calibration_image(p, "prism_dots_water_pattern", n)
              for p, n in zip(paths, names, strict=True)]
    empty = None
    if c["prism_dots_empty_pattern"]:
        e_paths = camera_files(cfg, "prism_dots_empty_pattern",
                               what="the unmoved dot target through the raised, empty bath")
        empty = [read_calibration_image(p, "prism_dots_empty_pattern", n)
                 for p, n in zip(e_paths, names, strict=True)]
    pts, normals = _prism_geometry(cfg)
    target = DotTarget(pts, normals, c["prism_dot_diameter_mm"], c["prism_dot_pitch_mm"])
    say("[calibrate] bath from the " + ("empty- and filled-bath" if empty else "in-water")
        + " dot images ...")
    try:
        res = calibrate_bath_from_images(images, cameras, rig.bath(), target,
                                         air_observations=air_observations, empty_images=empty,
                                         refine_tilt=bool(c["bath_refine_tilt"]),
                                         edge_band_px=float(rig.edge_band_px))
    except CalibrationError as exc:
        key = ("prism_dots_empty_pattern" if empty is not None and "empty-bath" in str(exc)
               else "prism_dots_water_pattern")
        raise CalibrationError(f"calibration.{key}: {exc}") from None
    cams = [dataclasses.replace(cam, name=old.name)
            for cam, old in zip(res.cameras, cameras, strict=True)]
    rep = {"source": "dot images (" + res.protocol + ")", **res.report()}
    b = res.bath
    say(f"[calibrate] bath: half width {b.inner_half_width_mm:.4f} mm, wall "
        f"{b.wall_thickness_mm:.4f} mm, yaw {np.degrees(b.yaw_rad):.4f} deg, n_liquid "
        f"{b.n_liquid:.5f}, RMS {res.calibration.rms_px:.3f} px")
    if not rep["thickness_observable"]:
        msg = ("the wall thickness is not observable from water images alone (it trades "
               "against the inner half width); the bath optics are still fitted, but for the "
               "thickness itself add images of the unmoved target through the raised, EMPTY "
               "bath (calibration.prism_dots_empty_pattern)")
        rep["warnings"] = [msg]
        say(f"[calibrate] WARNING: {msg}")
    return cams, b, _jsonable(rep)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def fit_from_speckle_prism(cfg: Config, cams, bath, band, snell_views, say):
    """DLT and warp half-views from the speckled prism in air and in water (METHODS §8); with
    ``calibration.method`` rays / depth_warp also the prism at its further stage positions and
    those half-views (:func:`panodic.pipelines.biprism_rays.stage_ray_views`)."""
    from panodic.pipelines.biprism_refraction import (
        air_water_control_points,
        control_errors,
        fit_treatments,
    )
    from panodic.pipelines.ring_crops import (
        CroppedSet,
        crop_image,
        half_images,
        sample_crops,
        sample_outline,
    )
    from panodic.pipelines.ring_measure import stats
    from panodic.pipelines.ring_recon import sample_roi

    c = cfg["calibration"]
    names = cfg["images"]["cameras"]
    air_p = camera_files(cfg, "speckle_prism_air_pattern",
                         what="the speckled prism with the bath empty (dlt / warp treatments)")
    water_p = camera_files(cfg, "speckle_prism_water_pattern",
                           what="the same speckled prism with the bath filled (dlt / warp)")
    mm_per_px = float(np.linalg.norm(cams[0].center)) / float(cams[0].K[0, 0])
    s = RingSettings.from_config(cfg, mm_per_px)
    _, z0, z1 = sample_extent(cfg)
    height = 2.0 * max(abs(z0), abs(z1))
    half = 0.5 * c["speckle_prism_side_mm"]
    wc, ac = sample_crops(cams, bath, band, sample_outline("prism", half, height),
                          1.5 * s.subset_size_px, air=True)
    air = [crop_image(read_calibration_image(p, "speckle_prism_air_pattern", n), cr)
           for p, n, cr in zip(air_p, names, ac, strict=True)]
    full_w = [read_calibration_image(p, "speckle_prism_water_pattern", n)
              for p, n in zip(water_p, names, strict=True)]
    water, _ = half_images(full_w, snell_views(cams, bath, band), wc)
    say("[calibrate] speckled prism: control points air -> water (MIM) ...")
    control = air_water_control_points(CroppedSet(tuple(air), tuple(ac)),
                                       CroppedSet(tuple(water), tuple(wc)), cams,
                                       subset_size_px=s.subset_size_px, step_px=s.step_px,
                                       settings=s.mim, half_mm=half, height_mm=height)
    rois = [sample_roi(im, s.subset_size_px) for im in water]
    models = fit_treatments(control, cams, bath, band, water_rois=rois, crops=wc)
    rep = {"n_control_points": int(len(control.X_air)),
           "air_ray_miss_mm": stats(control.air_ray_mm),
           "air_water_mm": {n: stats(control_errors(control, models[n]))
                            for n in ("dlt", "warp", "snell")},
           "warp_fits": [{"dlt_rms_px": float(f.dlt_rms_px),
                          "residual_rms_px": float(f.residual_rms_px)}
                         for f in models["warp_fits"]]}
    say(f"[calibrate] {rep['n_control_points']} control points; air vs water "
        + ", ".join(f"{n} {v['mean']:.4f} mm" for n, v in rep["air_water_mm"].items()))
    method = c["method"]
    if method in ("rays", "depth_warp"):
        from panodic.pipelines.biprism_rays import stage_ray_views

        stage = []
        for i, pattern in enumerate(c["speckle_prism_stage_patterns"]):
            key = f"speckle_prism_stage_patterns[{i}]"
            stage.append([read_calibration_image(p, key, n)
                          for p, n in zip(_pattern_files(cfg, pattern, key), names, strict=True)])
        try:
            views, rep["stage_positions"] = stage_ray_views(
                method, control, CroppedSet(tuple(air), tuple(ac)),
                CroppedSet(tuple(water), tuple(wc)), stage, c["speckle_prism_stage_mm"],
                snell_views(cams, bath, band), sample_outline("prism", half, height),
                subset_size_px=s.subset_size_px, settings=s.mim, say=say)
        except CalibrationError as exc:
            raise CalibrationError(f"calibration.speckle_prism_stage_patterns: {exc}") from None
        models[method] = views
        rep["air_water_mm"][method] = stats(control_errors(control, views))
    return models, rep


def _pattern_files(cfg: Config, pattern: str, key: str) -> list[pathlib.Path]:
    """One file per configured camera from a ``{camera}`` pattern of ``calibration.<key>``."""
    out = []
    for cam in cfg["images"]["cameras"]:
        found = sorted(glob.glob(str(cfg.resolve(pattern.format(camera=cam)))))
        if len(found) != 1:
            what = "file not found" if not found else f"{len(found)} files match"
            raise ConfigError(f"calibration.{key}: camera {cam!r}: {what}: "
                              f"{cfg.resolve(pattern.format(camera=cam))}")
        out.append(pathlib.Path(found[0]))
    return out
