"""``panodic run`` for the multi-biprism rig (and the shared ring runner the surround rig uses).

Calibration (:meth:`BiprismRunner.calibrate`) from the configured calibration images only:

1. intrinsics: the rig description's cameras (``calibration.intrinsics = "rig"``) or Zhang from
   each camera's in-air checkerboards (``"checkerboard"``, ``calibration.checkerboard_*``);
2. poses: each camera's image of the prismatic dot target in air
   (``calibration.prism_dots_air_pattern``, :func:`panodic.calib.prism_target.prism_pose`);
3. refraction (``calibration.method``): ``snell`` = the posed cameras traced through the bath
   (bath from the rig description); ``dlt`` / ``warp`` = one DLT per half-view (plus the spline
   warp) fitted on the control points of the speckled prism imaged in air and in water
   (``calibration.speckle_prism_*_pattern``; :mod:`panodic.pipelines.biprism_calib`).

A state (:meth:`measure`) is measured from its four full-sensor images: each camera's image is cut
into its two half-views (sensor crops around the configured sample extent, the other half masked),
the reference state is reconstructed on the ring of eight views (MIM between ring neighbours,
multi-view triangulation, one merged 360° cloud: :mod:`panodic.pipelines.biprism_experiments`),
and a later state is tracked view by view from the reference images, re-triangulated with the
same views and strained per patch (smoothed strain over ``strain.gauge_length_mm``).
:meth:`assemble` meshes the reference cloud as one closed tube and adds triangle strains.
"""

from __future__ import annotations

import dataclasses
import glob
import json
import pathlib
import time

import numpy as np

from panodic.camera import Camera
from panodic.errors import CalibrationError, ConfigError, ImageError, PanodicError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config
from panodic.io.images import read_image
from panodic.io.results import Provenance, StateResult, SurfaceResults

__all__ = ["BiprismRunner", "RingRunner", "RingSettings", "load_rig", "camera_files",
           "in_air_cameras", "bath_to_dict", "bath_from_dict"]

_FACE_NORMALS = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)


# ----------------------------------------------------------------------------- configuration
def load_rig(cfg: Config, kind: str):
    """The rig object of ``rig.description_file`` (a `panodic synth` rig.json or a bare rig)."""
    from panodic.rigs import rig_from_dict

    name = cfg["rig"]["description_file"]
    if not name:
        raise ConfigError(f"rig.description_file is required for the {kind} rig: the rig "
                          "geometry as JSON (written by `panodic synth`)")
    path = cfg.resolve(name)
    try:
        desc = json.loads(path.read_text())
        rig = rig_from_dict(desc["rig"] if "rig" in desc and "kind" not in desc else desc)
    except FileNotFoundError:
        raise ConfigError(f"rig.description_file not found: {path}") from None
    except (ValueError, KeyError, TypeError, PanodicError) as exc:
        raise ConfigError(f"rig.description_file {path} is not a panodic rig description: "
                          f"{exc}") from None
    if rig.kind != kind:
        raise ConfigError(f"rig.description_file {path} describes a {rig.kind} rig but rig.type "
                          f"is {kind!r}")
    n = len(cfg["images"]["cameras"])
    if n != rig.n_cameras:
        raise ConfigError(f"images.cameras lists {n} cameras but the rig description has "
                          f"{rig.n_cameras}")
    return rig


def camera_files(cfg: Config, key: str, *, what: str) -> list[pathlib.Path]:
    """One file per configured camera from ``calibration.<key>`` (a ``{camera}`` pattern)."""
    pattern = cfg["calibration"][key]
    if not pattern:
        raise ConfigError(f"calibration.{key} is required: {what}, one image per camera, e.g. "
                          f'"calibration/{key.replace("_pattern", "")}/{{camera}}.tif"')
    out = []
    for cam in cfg["images"]["cameras"]:
        rel = pattern.format(camera=cam)
        found = sorted(glob.glob(str(cfg.resolve(rel))))
        if len(found) != 1:
            what_found = "file not found" if not found else f"{len(found)} files match"
            raise ConfigError(f"calibration.{key}: camera {cam!r}: {what_found}: "
                              f"{cfg.resolve(rel)}")
        out.append(pathlib.Path(found[0]))
    return out


_INPUT_KEYS = ("checkerboard_pattern", "prism_dots_air_pattern", "prism_dots_water_pattern",
               "speckle_prism_air_pattern", "speckle_prism_water_pattern")


def ring_calibration_inputs(cfg: Config) -> list[pathlib.Path]:
    """Every file a biprism / surround calibration may read (for the calibration cache key)."""
    files = []
    for key in _INPUT_KEYS:
        pattern = cfg["calibration"][key]
        if pattern:
            for cam in cfg["images"]["cameras"]:
                rel = pattern.format(camera=cam)
                files += [pathlib.Path(p) for p in sorted(glob.glob(str(cfg.resolve(rel))))]
    desc = cfg["rig"]["description_file"]
    if desc and cfg.resolve(desc).is_file():
        files.append(cfg.resolve(desc))
    return files


def read_calibration_image(path, key: str, camera: str) -> np.ndarray:
    try:
        return read_image(path)
    except ImageError as exc:
        raise ImageError(f"calibration.{key}, camera {camera!r}: {exc}") from None


@dataclasses.dataclass(frozen=True)
class RingSettings:
    """Matching and strain settings of a ring runner, from the configuration (px, mm)."""

    subset_px: int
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


def _sample_extent(cfg: Config) -> tuple[float, float, float]:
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
    from panodic.synth.targets import prism_target

    c = cfg["calibration"]
    try:
        tgt = prism_target(c["prism_target_side_mm"], c["prism_target_height_mm"],
                           pitch_mm=c["prism_dot_pitch_mm"],
                           dot_diameter_mm=c["prism_dot_diameter_mm"])
    except PanodicError as exc:
        raise ConfigError(f"calibration.prism_target_*: {exc}") from None
    return tgt.dot_points(), _FACE_NORMALS[tgt.dot_faces()]


def _intrinsics(cfg: Config, nominal: list, say) -> tuple[list, dict]:
    """Nominal cameras with their intrinsics from the rig description or the checkerboards."""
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
    nominal, rep_int = _intrinsics(cfg, nominal, say)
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
            posed, n_dots, rms, dlt_rms = pp.camera, len(pp.point_ids), pp.rms_px, pp.dlt_rms_px
            obs.append((pp.point_ids, pp.xy_px))
        except CalibrationError as exc:
            if "coplanar" not in str(exc):
                raise CalibrationError(f"{path}: {exc}") from None
            # a camera facing one face squarely sees coplanar dots only: the pose (PnP with the
            # known intrinsics) is fine, only prism_pose's DLT cross-check cannot be fitted
            posed, n_dots, rms, ids, xy = _single_face_pose(image, cam, pts, normals, path, **kw)
            obs.append((ids, xy))
            dlt_rms = None  # (JSON: no NaN in a calibration file)
        cams.append(dataclasses.replace(posed, name=name))
        rep["poses"][name] = {"dots": int(n_dots), "rms_px": float(rms),
                              "dlt_rms_px": None if dlt_rms is None else float(dlt_rms),
                              "image": str(path)}
        say(f"[calibrate] {name}: pose from {n_dots} dots, RMS {rms:.3f} px")
    rep["air_observations"] = obs  # (point_ids, xy_px) per camera; popped by the callers
    return cams, rep


def _single_face_pose(image, cam, pts, normals, path, *, pitch_mm, dot_size_px,
                      max_rms_px: float = 0.5, rounds: int = 8):
    """Pose from dots of one prism face (coplanar): prism_pose's assign / PnP loop, no DLT."""
    from panodic.calib.bundle import Observations, pnp_pose
    from panodic.calib.dots import detect_dots
    from panodic.calib.prism_target import assign_dots, visible_dots

    det = detect_dots(image, dot_size_px=dot_size_px).xy
    prev, ids, xy = None, np.zeros(0, int), np.zeros((0, 2))
    for _ in range(rounds):
        vis = np.flatnonzero(visible_dots(cam, pts, normals))
        pred, ok = cam.project(pts[vis])
        vis, pred = vis[ok], pred[ok]
        spacing = pitch_mm * cam.K[0, 0] / np.linalg.norm(cam.center)
        ip, idt = assign_dots(pred, det, 0.45 * spacing)
        if len(ip) < 12:
            raise CalibrationError(f"{path}: only {len(ip)} of {len(det)} detected dots match the "
                                   "prism target's predicted dots; check the nominal pose")
        ids, xy = vis[ip], det[idt]
        cam = pnp_pose(cam, pts, Observations(ids, xy))
        if tuple(ids) == prev:
            break
        prev = tuple(ids)
    proj, _ = cam.project(pts[ids])
    rms = float(np.sqrt(np.mean(np.sum((proj - xy) ** 2, axis=1))))
    if not rms < max_rms_px:
        raise CalibrationError(f"{path}: the pose calibration did not converge (PnP RMS "
                               f"{rms:.3f} px > {max_rms_px} px)")
    return cam, len(ids), rms, ids, xy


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


def _view_to_dict(name: str, view) -> dict:
    """JSON form of one calibrated half-view model (dlt: P; warp: P + spline warp)."""
    cam = view.camera
    d = {"P": np.asarray(cam.P).tolist(), "image_size": list(cam.image_size)}
    if name == "warp":
        w = view.warp
        d["warp"] = {"axis_x": [w.axis_x.lo, w.axis_x.hi, w.axis_x.n, bool(w.axis_x.periodic)],
                     "axis_y": [w.axis_y.lo, w.axis_y.hi, w.axis_y.n, bool(w.axis_y.periodic)],
                     "coef_shape": list(w.coef.shape),
                     "coef": _nan_to_none(np.asarray(w.coef).reshape(-1, w.coef.shape[-1]))}
    return d


def _view_from_dict(name: str, d: dict, label: str):
    from panodic.calib.warp import WarpCorrectedView
    from panodic.camera.dlt import DLTCamera
    from panodic.morph.field import Axis, SplineField
    from panodic.optics.views import CentralView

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


# ----------------------------------------------------------------------------- the ring runner
class RingRunner:
    """What the biprism and surround runners share: reference reconstruction, tracking, strain.

    Subclasses provide ``kind``, ``_setup()`` (``self.views`` the measuring models per view,
    ``self.geometry`` the exact views used for the crops, ``self.treatment``), and
    ``_image_set(state)``. Picklable: the per-process reference cache is not pickled.
    """

    kind = ""

    @classmethod
    def calibration_inputs(cls, cfg: Config) -> list[pathlib.Path]:
        """The calibration files of ``cfg`` (pipelines.run hashes them to reuse a calibration)."""
        return ring_calibration_inputs(cfg)

    def __init__(self, cfg: Config, calibration: RigCalibration):
        self.cfg = cfg
        self.calibration = calibration
        self.rig = load_rig(cfg, self.kind)
        names = cfg["images"]["cameras"]
        missing = [n for n in names if n not in calibration.cameras]
        if missing:
            raise CalibrationError(f"the calibration has no camera(s) {missing} (it has "
                                   f"{list(calibration.cameras)}); recalibrate for this "
                                   "configuration")
        self.cameras = [calibration.cameras[n] for n in names]
        self.radius_mm, self.z0_mm, self.z1_mm = _sample_extent(cfg)
        mm_per_px = float(np.linalg.norm(self.cameras[0].center)) / float(self.cameras[0].K[0, 0])
        self.settings = RingSettings.from_config(cfg, mm_per_px)
        self._cache = None
        self._setup()

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_cache"] = None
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
        return 1.5 * self.settings.subset_px

    def _reference_data(self):
        """(reference image set, Reference, cylinder fit), computed once per process."""
        if self._cache is None:
            from panodic.pipelines.biprism_experiments import reconstruct_reference
            from panodic.pipelines.biprism_recon import sample_roi
            from panodic.recon.cylinder import fit_cylinder

            s = self.settings
            ref_set = self._image_set(self.reference)
            # grid: on the sample by half a subset and inside the configured extent (the crop's
            # margin band, where the sample runs on past z0 / z1, holds no grid point)
            b = int(self.margin_px())
            grid_rois = []
            for im in ref_set.images:
                roi = sample_roi(im, s.subset_px)
                roi[:b], roi[-b:], roi[:, :b], roi[:, -b:] = False, False, False, False
                grid_rois.append(roi)
            ref = reconstruct_reference(ref_set, {self.treatment: self.views},
                                        subset_px=s.subset_px, step_px=s.step_px,
                                        mim_settings=s.mim, merge_radius_mm=s.merge_radius_mm,
                                        max_ray_mm=s.max_ray_mm, primary=self.treatment,
                                        prior=self._prior(ref_set.crops), rois=grid_rois)
            # tracking: the subsets may use the whole sample region (points matched near a
            # neighbour's silhouette are within half a subset of its edge)
            ref = dataclasses.replace(ref, rois=[sample_roi(im, 1) for im in ref_set.images])
            if len(ref.cloud.points) < 20:
                raise PanodicError(f"reference state {self.reference!r}: only "
                                   f"{len(ref.cloud.points)} points reconstructed; check the "
                                   "sample extent (rig.sample_*), the images and the calibration")
            fit = fit_cylinder(ref.cloud.points, axis_guess=[0.0, 0.0, 1.0])
            self._cache = (ref_set, ref, fit)
        return self._cache

    def measure(self, state: str) -> dict:
        """One state's cloud on the reference's merged points (numpy arrays only)."""
        t0 = time.perf_counter()
        ref_set, ref, fit = self._reference_data()
        cloud = ref.cloud
        src = [(ref.patches[p].views[0], ref.patches[p].xy[0][r])
               for p, r in zip(cloud.source_patch, cloud.source_row, strict=True)]
        out = {"reference_points": cloud.points, "ray_gap_mm": cloud.ray_mm,
               "conditioning": cloud.quality, "n_rays": cloud.n_rays.astype(np.int64),
               "seam_mm": np.asarray(cloud.seam_mm, float),
               "source_view": np.array([v for v, _ in src], np.int64),
               "source_xy_px": np.array([xy for _, xy in src], float).reshape(-1, 2),
               "axis_point": np.asarray(fit.point, float), "axis_dir": np.asarray(fit.axis, float),
               "reference_seconds": np.array(ref.seconds)}
        if state == self.reference:
            out.update(points=cloud.points, valid=np.ones(len(cloud.points), bool),
                       displacement_mm=np.zeros_like(cloud.points))
        else:
            from panodic.pipelines.biprism_experiments import state_strain

            s = self.settings
            cur_set = self._image_set(state)
            st = state_strain(ref, ref_set, cur_set, {self.treatment: self.views}, s.dic,
                              axis_fit=fit, treatments=(self.treatment,), max_ray_mm=s.max_ray_mm,
                              gauge_length_mm=s.gauge_length_mm, triangles=False)
            m = st[self.treatment]
            disp = m["cur"] - m["ref"]
            ok = np.all(np.isfinite(disp), axis=1)
            cs = m["strain"]
            out.update(points=np.where(ok[:, None], cloud.points + disp, cloud.points), valid=ok,
                       displacement_mm=np.where(ok[:, None], disp, np.nan),
                       strain_valid=np.asarray(cs.valid, bool),
                       n_outliers=np.array(int(m["n_outliers"])),
                       track_seconds=np.array(st["track_s"]))
            for k in ("E1", "E2", "trace", "E_cc", "E_aa", "E_ca"):
                out[f"smoothed_{k}"] = np.where(cs.valid, getattr(cs, k), np.nan)
        out["seconds"] = np.array(time.perf_counter() - t0)
        return out

    def assemble(self, measured: dict) -> SurfaceResults:
        """Closed tube mesh of the reference cloud, displacements, strains, quality per state."""
        from panodic.recon.cylinder import cylindrical_coordinates
        from panodic.surface.mesh import tube_mesh
        from panodic.surface.strain import triangle_strain

        states = [self.reference] + [s for s in self.cfg["images"]["states"]
                                     if s != self.reference]
        ref = measured[self.reference]
        pts0 = np.asarray(ref["points"], float)
        ap, ad = np.asarray(ref["axis_point"], float), np.asarray(ref["axis_dir"], float)
        tri = tube_mesh(pts0, ap, ad, valid=np.asarray(ref["valid"], bool))
        out = []
        for s in states:
            m = measured[s]
            pts = np.asarray(m["points"], float)
            ok = np.asarray(m["valid"], bool)
            r, psi, z = cylindrical_coordinates(pts, ap, ad)
            pf = {"displacement_mm": np.nan_to_num(np.asarray(m["displacement_mm"], float)),
                  "radius_mm": r, "angle_rad": psi, "axial_mm": z}
            cf = {}
            if s != self.reference:
                for k in ("E1", "E2", "trace", "E_cc", "E_aa", "E_ca"):
                    pf[f"smoothed_{k}"] = np.asarray(m[f"smoothed_{k}"], float)
                ts = triangle_strain(pts0, pts, tri, axis=(ap, ad))
                bad = ~np.all(ok[tri], axis=1)
                for k, v in ts.fields().items():
                    if np.ndim(v) == 1:
                        cf[k] = np.where(bad, np.nan, v)
            quality = {"ray_gap_mm": np.asarray(ref["ray_gap_mm"], float),
                       "conditioning": np.asarray(ref["conditioning"], float),
                       "n_rays": np.asarray(ref["n_rays"]),
                       "seam_mm": np.asarray(ref["seam_mm"], float),
                       "source_view": np.asarray(ref["source_view"]),
                       "source_xy_px": np.asarray(ref["source_xy_px"], float)}
            out.append(StateResult(s, pts, ok, pf, cf, quality))
        cal = self.calibration
        cal_json = json.dumps({"cameras": {n: c.to_dict() for n, c in cal.cameras.items()},
                               "refraction": cal.refraction}, default=str)
        return SurfaceResults(
            np.asarray(tri, np.int64), tuple(out),
            Provenance(config_text=self.cfg.text, calibration_json=cal_json),
            {"rig": self.kind, "treatment": self.treatment, "axis_point": ap.tolist(),
             "axis_dir": ad.tolist(), "gauge_length_mm": self.settings.gauge_length_mm,
             "subset_px": self.settings.subset_px, "step_px": self.settings.step_px})


# ----------------------------------------------------------------------------- biprism
class BiprismRunner(RingRunner):
    """Measures states of the multi-biprism rig (four cameras, eight half-views) from a config."""

    kind = "biprism"

    @classmethod
    def calibrate(cls, cfg: Config, *, progress=None) -> RigCalibration:
        """Cameras (in air, posed) and the refraction treatment from the calibration images."""
        from panodic.pipelines.biprism_calib import snell_views

        say = progress or (lambda msg: None)
        t0 = time.perf_counter()
        rig = load_rig(cfg, cls.kind)
        method = cfg["calibration"]["method"]
        if method not in ("dlt", "warp", "snell"):
            raise ConfigError(f"calibration.method must be dlt, warp or snell for the biprism "
                              f"rig; got {method!r}")
        cams, report = in_air_cameras(cfg, rig, progress=say)
        air_obs = report.pop("air_observations")
        cams, bath, report["bath"] = _bath(cfg, rig, cams, air_obs, say)
        band = float(rig.edge_band_px)
        refraction = {"model": "square-bath-biprism", "method": method,
                      "bath": bath_to_dict(bath), "edge_band_px": band, "views": None}
        if method in ("dlt", "warp"):
            models, rep = _fit_from_speckle_prism(cfg, cams, bath, band, snell_views, say)
            refraction["views"] = [_view_to_dict(method, v) for v in models[method]]
            report["refraction"] = rep
        report["seconds"] = time.perf_counter() - t0
        return RigCalibration(
            {c.name: c for c in cams}, refraction,
            "prism dot target frame: origin on the target axis at its mid-height, z up "
            "(the bath axis)", report)

    def _setup(self):
        from panodic.pipelines.biprism_calib import snell_views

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
            self.views = [_view_from_dict(self.treatment, d, f"view{j}")
                          for j, d in enumerate(data)]

    def _image_set(self, state: str):
        from panodic.pipelines.biprism_twin import CroppedSet, crop_for_points, half_images

        if getattr(self, "_crops", None) is None:
            self._crops = crop_for_points(self.geometry, self.crop_outline(), self.margin_px())
            self._masks = None
        images, self._masks = half_images(self._read_state(state), self.geometry, self._crops,
                                          self._masks)
        return CroppedSet(tuple(images), tuple(self._crops))


def _bath(cfg: Config, rig, cameras, air_observations, say):
    """(cameras, bath, report): the rig description's bath, or the bath recovered from the
    in-water dot images with the poses refined jointly (calib.bath_images)."""
    if cfg["calibration"]["bath"] == "rig":
        say("[calibrate] bath geometry from the rig description")
        return cameras, rig.bath(), {"source": "rig description"}
    from panodic.calib.bath_images import DotTarget, calibrate_bath_from_images

    c = cfg["calibration"]
    paths = camera_files(cfg, "prism_dots_water_pattern",
                         what="the prismatic dot target in the filled bath (bath = \"dots\")")
    images = [read_calibration_image(p, "prism_dots_water_pattern", n)
              for p, n in zip(paths, cfg["images"]["cameras"], strict=True)]
    pts, normals = _prism_geometry(cfg)
    target = DotTarget(pts, normals, c["prism_dot_diameter_mm"], c["prism_dot_pitch_mm"])
    say("[calibrate] bath from the in-water dot images ...")
    try:
        res = calibrate_bath_from_images(images, cameras, rig.bath(), target,
                                         air_observations=air_observations,
                                         edge_band_px=float(rig.edge_band_px))
    except CalibrationError as exc:
        raise CalibrationError(f"calibration.prism_dots_water_pattern: {exc}") from None
    cams = [dataclasses.replace(cam, name=old.name)
            for cam, old in zip(res.cameras, cameras, strict=True)]
    rep = {"source": "in-water dot images", **res.report()}
    b = res.bath
    say(f"[calibrate] bath: half width {b.inner_half_width_mm:.4f} mm, wall "
        f"{b.wall_thickness_mm:.4f} mm, n_liquid {b.n_liquid:.5f}, RMS "
        f"{res.calibration.rms_px:.3f} px")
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


def _fit_from_speckle_prism(cfg: Config, cams, bath, band, snell_views, say):
    """DLT and warp half-views from the speckled prism in air and in water (METHODS §8)."""
    from panodic.pipelines.biprism_calib import (
        air_water_control_points,
        control_errors,
        fit_treatments,
    )
    from panodic.pipelines.biprism_experiments import stats
    from panodic.pipelines.biprism_recon import sample_roi
    from panodic.pipelines.biprism_twin import (
        CroppedSet,
        crop_image,
        half_images,
        sample_crops,
        sample_outline,
    )

    c = cfg["calibration"]
    names = cfg["images"]["cameras"]
    air_p = camera_files(cfg, "speckle_prism_air_pattern",
                         what="the speckled prism with the bath empty (dlt / warp treatments)")
    water_p = camera_files(cfg, "speckle_prism_water_pattern",
                           what="the same speckled prism with the bath filled (dlt / warp)")
    mm_per_px = float(np.linalg.norm(cams[0].center)) / float(cams[0].K[0, 0])
    s = RingSettings.from_config(cfg, mm_per_px)
    _, z0, z1 = _sample_extent(cfg)
    height = 2.0 * max(abs(z0), abs(z1))
    half = 0.5 * c["speckle_prism_side_mm"]
    wc, ac = sample_crops(cams, bath, band, sample_outline("prism", half, height),
                          1.5 * s.subset_px, air=True)
    air = [crop_image(read_calibration_image(p, "speckle_prism_air_pattern", n), cr)
           for p, n, cr in zip(air_p, names, ac, strict=True)]
    full_w = [read_calibration_image(p, "speckle_prism_water_pattern", n)
              for p, n in zip(water_p, names, strict=True)]
    water, _ = half_images(full_w, snell_views(cams, bath, band), wc)
    say("[calibrate] speckled prism: control points air -> water (MIM) ...")
    control = air_water_control_points(CroppedSet(tuple(air), tuple(ac)),
                                       CroppedSet(tuple(water), tuple(wc)), cams,
                                       subset_px=s.subset_px, step_px=s.step_px,
                                       settings=s.mim, half_mm=half, height_mm=height)
    rois = [sample_roi(im, s.subset_px) for im in water]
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
    return models, rep
