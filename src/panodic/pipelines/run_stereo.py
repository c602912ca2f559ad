"""``panodic run`` for the stereo rig: two cameras, one reference grid, any surface both see.

Calibration (:meth:`StereoRunner.calibrate`, :mod:`panodic.pipelines.stereo_calibration`):
boards seen by both cameras, a 3-D dot target, or the rig description; or any calibration file
(``calibration.file``: panodic's, VIC-3D, DICe, OpenCV, MultiDIC, pyvale).

Measurement (VIC-3D's scheme: every image matched from the reference camera's reference image):

- prepared once, before the states are dispatched (:meth:`StereoRunner.__init__`): the ROI of
  the reference camera's reference image (the user's mask, restricted to the speckled region
  unless ``roi.auto = false``), the DIC grid in it and the stereo match of the grid into the
  other camera's reference image (:mod:`panodic.morph.grid_match`: feature starts checked
  against the calibration, then neighbour waves: it crosses steps and raised features);
- a state (:meth:`StereoRunner.measure`): the grid matched into camera 1's image of the state
  (started from the features between the two states of camera 1) and into camera 2's (started
  from the reference stereo match composed with the features between the two states of camera
  2), both from the reference image of camera 1, then two-ray triangulation; a point whose
  triangulated position reprojects further than :data:`MAX_REPROJECTION_PX` from what was
  matched is rejected (``RAY_GAP``).

:meth:`StereoRunner.assemble`: the lattice of the grid points valid in every state, cut where
the surface jumps in depth (a triangle with an edge over 3 grid steps or an angle under 20 deg:
the step walls and the boss's side are not meshed across), and every state's strain on it
(:func:`panodic.pipelines.surface_results.surface_results`): in the plane of the reference
surface (``E_xx``, ``E_yy``, ``E_xy``: x along camera 1's image rows) for a flat or stepped
sample, or about a fitted cylinder axis when the reference surface is a cylinder (MultiDIC's;
``strain.surface``).
"""

from __future__ import annotations

import time

import numpy as np

from panodic.calib.stereo_rig import measuring_cameras
from panodic.dic import DICSettings
from panodic.dic.grid import grid_axes, grid_points
from panodic.errors import ImageError, InputError, PanodicError
from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config
from panodic.io.images import read_image
from panodic.io.result_fields import PointStatus
from panodic.io.results import SurfaceResults
from panodic.morph.grid_match import (
    MatchSettings,
    feature_matches,
    local_starts,
    match_grid,
)
from panodic.optics.views import CentralView
from panodic.pipelines.measurement import StateMeasurement
from panodic.pipelines.stereo_calibration import calibrate_cameras, calibration_files
from panodic.pipelines.surface_results import surface_results
from panodic.recon.triangulate import triangulate_views
from panodic.surface.mesh import lattice_triangles, remove_slivers

__all__ = ["StereoRunner", "MAX_REPROJECTION_PX", "surface_frame"]

#: A triangulated point must reproject within this of its matched pixel in every camera (px):
#: a wrong match off the epipolar line misses by more; calibrations of real pairs reproject
#: within a few tenths.
MAX_REPROJECTION_PX = 2.0
#: ``strain.surface = "auto"``: a cylinder when its fit leaves under this fraction of the RMS
#: residual of the best plane (a tube patch: ~0.01; a plate with a step: ~1).
CYLINDER_RESIDUAL_RATIO = 0.2


def _grey(img) -> np.ndarray:
    from panodic.dic.images import as_grey_float

    return as_grey_float(img)


def surface_frame(points, view=None, surface: str = "auto") -> dict:
    """How the reference cloud (N, 3 mm, valid points) is strained: ``{"plane": (origin, x, y,
    normal)}`` for a plane (a plate, a stepped part), ``{}`` for a cylinder (the axis fitted by
    :func:`surface_results`). ``surface``: "plane", "cylinder", or "auto": a cylinder when a
    fitted cylinder leaves under :data:`CYLINDER_RESIDUAL_RATIO` of the plane's RMS residual.
    With ``view`` (camera 1's), x is the in-plane direction along its image rows and the normal
    faces the camera."""
    from panodic.recon.cylinder import fit_cylinder

    p = np.asarray(points, float)
    c = p.mean(axis=0)
    _, sv, vt = np.linalg.svd(p - c, full_matrices=False)
    if surface == "cylinder":
        return {}
    if surface == "auto":
        plane_rms = sv[2] / np.sqrt(len(p))
        try:
            fit = fit_cylinder(p[:: max(1, len(p) // 5000)])
            if fit.sd < CYLINDER_RESIDUAL_RATIO * plane_rms:
                return {}
        except PanodicError:
            pass  # no cylinder fits: the plane
    e1, e2, n = vt[0], vt[1], vt[2]
    if view is not None:  # image-x direction of the plane: invert the projection's Jacobian
        h = 1e-3 * np.ptp((p - c) @ e1)
        xy, _ = view.project(np.array([c, c + h * e1, c + h * e2]))
        J = np.column_stack([xy[1] - xy[0], xy[2] - xy[0]]) / h  # px per mm along e1, e2
        if np.all(np.isfinite(J)) and abs(np.linalg.det(J)) > 0:
            a = np.linalg.solve(J, [1.0, 0.0])
            x = a[0] * e1 + a[1] * e2
            x /= np.linalg.norm(x)
            if (view.center - c) @ n < 0:  # the normal toward the camera
                n = -n
            return {"plane": (c, x, np.cross(n, x), n)}
    return {"plane": (c, e1, e2, n)}


class StereoRunner:
    """Measures states of a two-camera rig from a configuration (see the module docstring)."""

    #: cameras of the rig (the multi-view runner: any number)
    n_cameras = 2

    @classmethod
    def dataset_config(cls, rig, states, sample_extent, calibration_meta=()) -> dict:
        """Configuration values (key -> TOML text) of a ``panodic synth`` data set: its boards
        (stereo calibration) and matching sizes for the rig's scale (31 px subsets every 10 px
        at 2448 px wide, at least 11 / 3 px)."""
        out = {}
        boards = [c for c in calibration_meta
                  if c.get("target") == "checkerboard" and "square_mm" in c]
        if boards:
            cols, rows = boards[0]["inner_corners"]
            out["calibration.intrinsics"] = '"checkerboard"'
            out["calibration.checkerboard_pattern"] = \
                '"calibration/checkerboard_air/{camera}_pose*.tif"'
            out["calibration.checkerboard_inner_corners"] = f"[{cols}, {rows}]"
            out["calibration.checkerboard_square_mm"] = f"{boards[0]['square_mm']:.6g}"
        else:
            out["calibration.intrinsics"] = '"rig"'
            out["calibration.checkerboard_pattern"] = '""'
        scale = rig.lens.image_size[0] / 2448.0
        subset = max(11, int(round(31 * scale)) | 1)
        out["dic.subset_size_px"] = str(subset)
        out["dic.step_px"] = str(max(3, int(round(10 * scale))))
        out["strain.gauge_length_mm"] = f"{max(2.0, 5 * subset * rig.mm_per_px()):.3g}"
        out["mechanics.enabled"] = "false"  # a plate: no tube mechanics
        return out

    @classmethod
    def calibration_inputs(cls, cfg: Config) -> list:
        return calibration_files(cfg)

    @classmethod
    def calibrate(cls, cfg: Config, *, progress=None) -> RigCalibration:
        return calibrate_cameras(cfg, progress=progress)

    def __init__(self, cfg: Config, calibration: RigCalibration):
        self.cfg = cfg
        self.calibration = calibration
        names = list(cfg["images"]["cameras"])
        first = cfg["images"]["reference_camera"] or names[0]
        self.cameras = [first] + [n for n in names if n != first]
        # the calibration's cameras by name, else in the configuration's order
        by_name = dict(zip(names, measuring_cameras(calibration, names), strict=True))
        self.models = [by_name[n] for n in self.cameras]
        self.views = [CentralView(m) for m in self.models]
        d = cfg["dic"]
        dic = DICSettings(subset_size_px=d["subset_size_px"], step_px=d["step_px"],
                          order=d["order"], zncc_min=d["zncc_min"],
                          reverse_check_px=d["reverse_check_px"] or None, seed="none")
        self.settings = MatchSettings(dic)
        ref = self._image(self.cameras[0], self.reference)
        self.roi = self._roi(ref)
        self.grid, self.grid_shape, self.grid_index = self._grid(self.roi)
        # the reference stereo matches are made once, before the states are dispatched
        self.stereo = {}
        for k in range(1, len(self.cameras)):
            self.stereo[k] = self._stereo_match(ref, k)

    @property
    def reference(self) -> str:
        return self.cfg["images"]["reference_state"] or self.cfg["images"]["states"][0]

    # -- preparation
    def _image(self, cam: str, state: str) -> np.ndarray:
        path = self.cfg.image_path(cam, state)
        try:
            img = read_image(path)
        except ImageError as exc:
            raise ImageError(f"state {state!r}, camera {cam!r}: {exc}") from None
        k = self.cameras.index(cam)
        size = tuple(self.models[k].image_size)
        if img.shape[:2][::-1] != size:
            raise ImageError(f"{path}: image is {img.shape[1]} x {img.shape[0]} px, the "
                             f"calibration's camera {cam!r} {size[0]} x {size[1]} px")
        return _grey(img)

    def _roi(self, ref: np.ndarray) -> np.ndarray:
        from panodic.dic.roi import keep_largest_cores, texture_region
        from panodic.io.roi_files import combine_roi, config_masks

        subset = self.settings.dic.subset_size_px
        auto = keep_largest_cores(texture_region(ref, window_px=9), 2 * subset, 1)
        masks = config_masks(self.cfg, {self.cameras[0]: ref.shape[:2]})
        roi = auto if masks is None else combine_roi(auto, masks[self.cameras[0]],
                                                     self.cfg["roi"]["auto"])
        if not roi.any():
            raise InputError(f"camera {self.cameras[0]!r}: the ROI of the reference image is "
                             "empty (no speckled region found; give roi.mask_pattern)")
        return roi

    def _grid(self, roi):
        s = self.settings.dic
        pts = grid_points(roi.shape, s.subset_size_px, s.step_px, roi=roi, roi_fraction=1.0)
        if len(pts) < 50:
            raise InputError(f"only {len(pts)} grid points fit the ROI of camera "
                             f"{self.cameras[0]!r}; use a smaller dic.subset_size_px / step_px "
                             "or a larger ROI")
        xs, ys = grid_axes(roi.shape, s.subset_size_px, s.step_px)
        col = np.rint((pts[:, 0] - xs[0]) / s.step_px).astype(int)
        row = np.rint((pts[:, 1] - ys[0]) / s.step_px).astype(int)
        return pts, (len(ys), len(xs)), row * len(xs) + col

    def _stereo_match(self, ref, k: int):
        """The grid matched into camera ``k``'s reference image (feature starts checked against
        the calibration)."""
        tar = self._image(self.cameras[k], self.reference)
        m = feature_matches(ref, tar, self.settings, roi=self.roi,
                            views=(self.views[0], self.views[k]))
        if len(m) < 12:
            raise InputError(f"cameras {self.cameras[0]!r} and {self.cameras[k]!r}: only "
                             f"{len(m)} feature matches agree with the calibration in the "
                             f"reference state {self.reference!r}; check the calibration and "
                             "the camera order")
        return match_grid(ref, tar, self.grid, local_starts(self.grid, m, self.settings),
                          self.settings, roi=self.roi)

    # -- measurement
    def _temporal(self, ref, cur, xy_ref, params_ref, state: str, cam: str):
        """Starts of the grid in camera ``cam``'s image of ``state``: the reference position
        (``xy_ref``, warp ``params_ref`` from the grid) moved by the local feature motion of
        that camera between the two states."""
        from panodic.dic.shape import compose

        m = feature_matches(ref, cur, self.settings)
        if len(m) < 12:
            raise InputError(f"state {state!r}, camera {cam!r}: only {len(m)} feature matches "
                             f"with the reference state {self.reference!r}; is it the same "
                             "sample in view?")
        ok = np.all(np.isfinite(xy_ref), axis=1)
        motion = np.full((len(xy_ref), 6), np.nan)
        motion[ok] = local_starts(xy_ref[ok], m, self.settings)
        if params_ref is None:
            return motion
        out = np.full_like(motion, np.nan)
        first = params_ref[:, [0, 1, 2, params_ref.shape[1] // 2, params_ref.shape[1] // 2 + 1,
                               params_ref.shape[1] // 2 + 2]]
        good = np.flatnonzero(np.all(np.isfinite(motion), axis=1) & np.all(np.isfinite(first),
                                                                           axis=1))
        for i in good:
            out[i] = compose(motion[i], first[i])
        return out

    def measure(self, state: str) -> StateMeasurement:
        """One state's cloud: the reference grid matched into every camera's image of the state
        and triangulated."""
        t0 = time.perf_counter()
        ref = self._image(self.cameras[0], self.reference)
        n = len(self.grid)
        xy, ok, zncc = [self.grid], [np.ones(n, bool)], [np.ones(n)]  # the grid itself: 1
        counts = {}
        if state != self.reference:
            cur = self._image(self.cameras[0], state)
            starts = self._temporal(ref, cur, self.grid, None, state, self.cameras[0])
            gm = match_grid(ref, cur, self.grid, starts, self.settings, roi=self.roi)
            xy, ok, zncc = [gm.xy], [gm.valid], [gm.zncc]
            counts[self.cameras[0]] = gm.counts()
        for k in range(1, len(self.cameras)):
            st = self.stereo[k]
            if state == self.reference:
                gm = st
            else:
                ref_k = self._image(self.cameras[k], self.reference)
                cur_k = self._image(self.cameras[k], state)
                starts = self._temporal(ref_k, cur_k, st.xy, st.params, state, self.cameras[k])
                gm = match_grid(ref, cur_k, self.grid, starts, self.settings, roi=self.roi)
            xy.append(gm.xy)
            ok.append(gm.valid)
            zncc.append(gm.zncc)
            counts[self.cameras[k]] = gm.counts()
        return self._triangulated(xy, ok, time.perf_counter() - t0, counts).with_views(
            self.cameras, np.column_stack(ok), np.column_stack(zncc))

    def _triangulated(self, xy, ok, seconds, counts) -> StateMeasurement:
        import json

        tri = triangulate_views(self.views, xy, ok)
        valid = tri.valid.copy()
        pts = np.where(valid[:, None], tri.points, 0.0)
        worst = np.zeros(len(pts))
        for v, x, o in zip(self.views, xy, ok, strict=True):
            proj, front = v.project(pts)
            err = np.linalg.norm(proj - x, axis=1)
            use = valid & o
            worst[use] = np.fmax(worst[use], np.where(front[use], err[use], np.inf))
        gap = valid & ~(worst <= MAX_REPROJECTION_PX)
        good = valid & ~gap
        status = np.where(good, PointStatus.MEASURED,
                          np.where(gap, PointStatus.RAY_GAP, PointStatus.NOT_MATCHED))
        return StateMeasurement(
            points=np.where(good[:, None], tri.points, np.nan), valid=good,
            status=status.astype(np.int8), ray_gap_mm=tri.max_ray_distance_mm,
            conditioning=tri.conditioning, n_rays=tri.n_rays, seconds=seconds,
            data={"grid_xy": self.grid, "grid_shape": np.asarray(self.grid_shape),
                  "grid_index": self.grid_index,
                  "xy_per_camera": np.stack([np.asarray(v, float) for v in xy]),
                  "matched_per_camera": np.stack([np.asarray(v, bool) for v in ok]),
                  "reprojection_px": np.where(valid, worst, np.nan),
                  "dic_status_json": np.array(json.dumps(counts))})

    # -- assembly
    def states(self) -> list[str]:
        return [self.reference] + [s for s in self.cfg["images"]["states"] if s != self.reference]

    def assemble(self, measured: dict) -> SurfaceResults:
        """The lattice of the grid points valid in every state, cut at depth jumps, and every
        state's strain on it (see the module docstring)."""
        states = self.states()
        ref = measured[self.reference]
        rows, cols = (int(v) for v in ref.data["grid_shape"])
        index = np.asarray(ref.data["grid_index"], np.int64)
        valid_all = np.logical_and.reduce([measured[s].valid for s in states])
        full = np.zeros(rows * cols, bool)
        full[index] = valid_all
        lookup = np.full(full.size, -1, np.int64)
        lookup[index] = np.arange(len(ref.points))
        tri = lookup[lattice_triangles((rows, cols), full)]
        if len(tri):
            tri, _ = remove_slivers(ref.points, tri, max_edge_factor=3.0, min_angle_deg=20.0)
        frame = (surface_frame(ref.points[ref.valid], self.views[0],
                               self.cfg["strain"]["surface"]) if ref.valid.sum() >= 10 else {})
        return surface_results(self.cfg, states, measured, tri, self.calibration, **frame)
