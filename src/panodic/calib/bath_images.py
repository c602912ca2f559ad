"""Square-bath calibration from images of the dot target in the bath (method (c), issue #5).

The lab protocol (METHODS §8): the cameras are posed in air on the prismatic dot target
(:func:`panodic.calib.prism_target.prism_pose`); the bath is raised around the target, which is
not moved, and filled; each camera then images the target through the two walls of its corner.
:func:`calibrate_bath_from_images` detects the dots in each water image
(:func:`panodic.calib.dots.detect_dots`), predicts where every target dot images through each
face of the current bath model, assigns each detection to the face half whose prediction it
matches (mutual nearest neighbour within a third of the local dot spacing; dots whose rim comes
near the split line or a wall edge are left out), and refines the bath -- centre, yaw, thickness,
inner half width, liquid index (optionally the tilt) -- with the camera poses
(:func:`panodic.calib.bath.calibrate_square_bath`), jointly with the in-air dots when given.
Prediction, assignment and refinement repeat until the assignment stops changing.

Dot centres: the detector returns the centroid of the imaged dot, which is not the image of the
dot's centre under perspective and refraction (0.01-0.02 px at the paper's pixels). Every
observation is corrected by the model's own offset (centroid of the projected dot rim minus the
projected centre), recomputed each round.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points, require_positive
from panodic.calib.bath import BathCalibration, BathObservation, calibrate_square_bath
from panodic.calib.dots import detect_dots
from panodic.calib.prism_target import assign_dots
from panodic.errors import CalibrationError, InputError
from panodic.optics.biprism import SquareBath, biprism_views
from panodic.optics.views import CentralView

__all__ = ["DotTarget", "BathImageCalibration", "predict_dots", "empty_bath",
           "calibrate_bath_from_images"]


@dataclass(frozen=True, eq=False)
class DotTarget:
    """A 3-D dot target: dot centres (P, 3) mm and their face normals (P, 3), target frame.

    ``dot_diameter_mm`` is the printed dot diameter (rims for the centroid correction and the
    edge test); ``pitch_mm`` the grid spacing.
    """

    points: np.ndarray
    normals: np.ndarray
    dot_diameter_mm: float
    pitch_mm: float

    def __post_init__(self):
        p = as_points(self.points, 3, "points")
        n = as_points(self.normals, 3, "normals")
        if n.shape != p.shape:
            raise InputError(f"{len(n)} normals for {len(p)} dot points")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n / np.linalg.norm(n, axis=1, keepdims=True))
        require_positive(self.dot_diameter_mm, "dot_diameter_mm")
        require_positive(self.pitch_mm, "pitch_mm")

    @classmethod
    def from_prism(cls, prism) -> DotTarget:
        """From a dot prism (``synth.targets.prism_target`` or any object with ``dot_points()``,
        ``dot_faces()`` (0 +x, 1 +y, 2 -x, 3 -y, local), ``pose.R`` and a dot-grid ``texture``
        with ``dot_diameter_mm`` and ``pitch_mm``)."""
        local = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
        normals = local[np.asarray(prism.dot_faces(), int)] @ np.asarray(prism.pose.R).T
        tex = prism.texture
        return cls(prism.dot_points(), normals, float(tex.dot_diameter_mm),
                   float(np.min(tex.pitch_mm)))


@dataclass(frozen=True, eq=False)
class BathImageCalibration:
    """Outcome of :func:`calibrate_bath_from_images`.

    calibration : BathCalibration (bath, refined cameras, RMS, std)
    observations : the face-assigned, centroid-corrected water (and air) observations used
    dots_per_view : (2 C,) dots used per half-view (view ``2 k + h``, h = 0 the left half),
        then (2 C,) more for the empty-bath images when given
    n_detected : (C,) dots detected per water image (then per empty-bath image); rounds :
        assignment rounds
    """

    calibration: BathCalibration
    observations: tuple
    dots_per_view: np.ndarray
    n_detected: np.ndarray
    rounds: int
    protocol: str = ""

    @property
    def bath(self) -> SquareBath:
        return self.calibration.bath

    @property
    def cameras(self) -> tuple:
        return self.calibration.cameras

    def report(self) -> dict:
        """JSON-able diagnostics."""
        return {**self.calibration.to_dict(), "dots_per_view": self.dots_per_view.tolist(),
                "n_detected": self.n_detected.tolist(), "rounds": self.rounds,
                "protocol": self.protocol,
                "thickness_observable": "empty bath" in self.protocol}


def _rims(points, normals, radius_mm, n=12):
    """(P, n, 3) points on each dot's rim (its face plane)."""
    up = np.where(np.abs(normals[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(up, normals)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(normals, u)
    phi = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return (points[:, None, :] + radius_mm * (np.cos(phi)[None, :, None] * u[:, None, :]
                                              + np.sin(phi)[None, :, None] * v[:, None, :]))


def _polygon_centroid(poly):
    x, y = poly[..., 0], poly[..., 1]
    x1, y1 = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    c = x * y1 - x1 * y
    area = 0.5 * c.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.column_stack([((x + x1) * c).sum(axis=1) / (6 * area),
                                ((y + y1) * c).sum(axis=1) / (6 * area)])


def predict_dots(view, target: DotTarget, *, min_cos: float = 0.2, clear_factor: float = 1.8,
                 margin_px: float = 3.0):
    """Dots of ``target`` that ``view`` sees whole, their projected centres and centroid offsets.

    Parameters
    ----------
    view : a view (``project``, ``rays``, ``image_size``): a biprism half-view or CentralView
    target : DotTarget (in the world frame of the view)
    min_cos : least cos of the angle between the dot's face normal and the liquid/air ray
    clear_factor : a dot counts only when a ring of ``clear_factor`` times its radius projects
        validly through this view (keeps dots off the split line, wall edges and the sensor edge)

    Returns
    -------
    ids (M,), xy_px (M, 2) projected centres, offset_px (M, 2) = rim centroid - centre
    """
    pts, nrm = target.points, target.normals
    r = 0.5 * target.dot_diameter_mm
    xy, ok = view.project(pts)
    w, h = view.image_size
    ok &= np.all(np.isfinite(xy), axis=1)
    ok &= (xy[:, 0] > margin_px) & (xy[:, 0] < w - 1 - margin_px)
    ok &= (xy[:, 1] > margin_px) & (xy[:, 1] < h - 1 - margin_px)
    if ok.any():
        rays = view.rays(np.where(ok[:, None], xy, 0.0))
        ok &= rays.valid & (np.sum(-rays.directions * nrm, axis=1) > min_cos)
    ids = np.flatnonzero(ok)
    if not len(ids):
        return ids, np.zeros((0, 2)), np.zeros((0, 2))
    n_rim = 12
    clear = _rims(pts[ids], nrm[ids], clear_factor * r, n_rim).reshape(-1, 3)
    cxy, cok = view.project(clear)
    cok &= (cxy[:, 0] > margin_px) & (cxy[:, 0] < w - 1 - margin_px)
    cok &= (cxy[:, 1] > margin_px) & (cxy[:, 1] < h - 1 - margin_px)
    whole = cok.reshape(len(ids), n_rim).all(axis=1)
    rim = _rims(pts[ids], nrm[ids], r, n_rim).reshape(-1, 3)
    rxy, rok = view.project(rim)
    whole &= rok.reshape(len(ids), n_rim).all(axis=1)
    ids = ids[whole]
    cen = xy[ids]
    off = _polygon_centroid(rxy.reshape(-1, n_rim, 2)[whole]) - cen
    return ids, cen, off


def _spacing(xy):
    """Median nearest-neighbour distance of predicted dots (px)."""
    from scipy.spatial import cKDTree

    if len(xy) < 2:
        return np.inf
    d, _ = cKDTree(xy).query(xy, k=2)
    return float(np.median(d[:, 1]))


def empty_bath(bath: SquareBath) -> SquareBath:
    """``bath`` with air instead of the liquid (the bath raised but not yet filled)."""
    return SquareBath(bath.center, bath.inner_half_width_mm, bath.wall_thickness_mm, bath.n_wall,
                      bath.n_air, bath.n_air, bath.height_range_mm, bath.yaw_rad, bath.tilt_rad)


def _water_observations(detected, cameras, bath, target, edge_band_px, eccentric, filled):
    obs, counts = [], []
    optical = bath if filled else empty_bath(bath)
    for k, (cam, det) in enumerate(zip(cameras, detected, strict=True)):
        for view in biprism_views(cam, optical, edge_band_px):
            ids, cen, off = predict_dots(view, target)
            ip, idt = assign_dots(cen, det, 0.33 * _spacing(cen))
            counts.append(len(ip))
            if len(ip):
                xy = det[idt] - (off[ip] if eccentric else 0.0)
                obs.append(BathObservation(k, view.face, ids[ip], xy, filled=filled))
    return obs, np.array(counts)


def _detect(images, offsets, dot_size_px):
    detected, n_det = [], []
    offs = [np.zeros(2)] * len(images) if offsets is None else [
        np.asarray(o, float).reshape(2) for o in offsets]
    if len(offs) != len(images):
        raise InputError(f"{len(offs)} crop offsets for {len(images)} images")
    for k, im in enumerate(images):
        d = detect_dots(im, dot_size_px=dot_size_px)
        detected.append(d.xy + offs[k])
        n_det.append(len(d))
    return detected, n_det


def calibrate_bath_from_images(
    images,
    cameras,
    nominal_bath: SquareBath,
    target: DotTarget,
    *,
    offsets_px=None,
    air_observations=None,
    empty_images=None,
    empty_offsets_px=None,
    priors: dict | None = None,
    sigma_px: float = 0.05,
    refine_cameras: bool = True,
    refine_tilt: bool = False,
    refine_n_liquid: bool = True,
    edge_band_px: float = 5.0,
    dot_size_px: float | None = None,
    eccentricity: bool = True,
    max_rounds: int = 4,
    min_dots_per_view: int = 20,
) -> BathImageCalibration:
    """Calibrate the square bath (and refine the camera poses) from water images of a dot target.

    Parameters
    ----------
    images : sequence of (H, W) arrays, one water image per camera (both halves), or crops
    cameras : sequence of Camera, the in-air calibrated cameras (full-sensor intrinsics, poses
        in the target frame, e.g. ``PrismPose.camera``)
    nominal_bath : SquareBath, the design bath (centre, half width, thickness, indices); its
        yaw is the start value
    target : DotTarget, the dots in the target (world) frame
    offsets_px : per image (x0, y0) of a crop in the sensor (None: full-sensor images)
    air_observations : optional per camera ``(point_ids, xy_px)`` of the same target in air
        (``PrismPose.point_ids`` / ``.xy_px``): the joint air + water adjustment (recommended;
        it is what pins the camera poses)
    empty_images, empty_offsets_px : optional images of the unmoved target through the raised
        but still empty bath (one per camera): they fix the wall thickness ~100 times better
        than the water images (the recommended protocol; benchmarks/bath_calibration.py).
        Without them the split of the optical path between wall and liquid (thickness vs inner
        half width) is not observable: the model still reconstructs as well (3-D error on the
        twin 0.0012 vs 0.0011 mm) but the thickness itself may be off by tenths of a mm
        (``report()["thickness_observable"]`` is False)
    priors : measured quantities for :func:`calibrate_square_bath`, e.g.
        ``{"outer_half_width_mm": (55.0, 0.01)}`` (outer width / 2 from calipers)
    sigma_px : dot detection noise, px (weights the priors, scales ``std``)
    refine_cameras : refine the camera poses (True) or keep the in-air ones
    dot_size_px : largest expected dot diameter in the images (default from the nominal model)

    Raises
    ------
    CalibrationError
        Too few dots matched in a half-view (names camera and half).
    """
    cams = list(cameras)
    if len(images) != len(cams):
        raise InputError(f"{len(images)} water images for {len(cams)} cameras (one per camera)")
    if empty_images is not None and len(empty_images) != len(cams):
        raise InputError(f"{len(empty_images)} empty-bath images for {len(cams)} cameras")
    if dot_size_px is None:
        f = float(np.mean([c.K[0, 0] for c in cams]))
        dist = float(np.mean([np.linalg.norm(c.center - nominal_bath.center) for c in cams]))
        dot_size_px = 2.2 * target.dot_diameter_mm * f / dist
    sets = [(True, *_detect(images, offsets_px, dot_size_px))]
    if empty_images is not None:
        sets.append((False, *_detect(empty_images, empty_offsets_px, dot_size_px)))
    n_det = np.concatenate([s[2] for s in sets])
    air = []
    if air_observations is not None:
        if len(air_observations) != len(cams):
            raise InputError(f"air_observations: {len(air_observations)} entries for "
                             f"{len(cams)} cameras (one (point_ids, xy_px) per camera)")
        for k, (ids, xy) in enumerate(air_observations):
            air.append((k, np.asarray(ids, int), as_points(xy, 2, "air xy_px")))
    bath, cur, prev, cal = nominal_bath, cams, None, None
    for rounds in range(1, max_rounds + 1):  # noqa: B007 (reported after the loop)
        obs, counts = [], []
        for filled, detected, _ in sets:
            o, c = _water_observations(detected, cur, bath, target, edge_band_px, eccentricity,
                                       filled)
            obs += o
            counts.append(c)
            what = "filled" if filled else "empty"
            for j, n in enumerate(c):
                if n < min_dots_per_view:
                    cam_name = cams[j // 2].name or "unnamed"
                    raise CalibrationError(
                        f"{what}-bath image of camera {j // 2 + 1} ({cam_name}), "
                        f"{'left' if j % 2 == 0 else 'right'} half: only {n} dots "
                        f"matched the predicted target dots through the bath (need "
                        f"{min_dots_per_view}); check the nominal bath (centre, width, "
                        f"thickness), the in-air poses and that the image shows the dot target "
                        f"in the {what} bath")
        counts = np.concatenate(counts)
        for k, ids, xy in air:
            corr = xy
            if eccentricity:
                pid, _, off = predict_dots(CentralView(cur[k]), target)
                lookup = dict(zip(pid.tolist(), range(len(pid)), strict=True))
                keep = np.array([i in lookup for i in ids], bool)
                ids, xy = ids[keep], xy[keep]
                corr = xy - off[[lookup[i] for i in ids]]
            obs.append(BathObservation(k, "air", ids, corr))
        key = tuple((o.camera, o.face, tuple(o.point_ids)) for o in obs)
        if key == prev:
            break
        cal = calibrate_square_bath(
            cur, target.points, obs, bath, fixed_cameras=() if refine_cameras else
            tuple(range(len(cams))), refine_yaw=True, refine_tilt=refine_tilt,
            refine_n_liquid=refine_n_liquid, priors=priors, sigma_px=sigma_px)
        bath, cur, prev = cal.bath, list(cal.cameras), key
    water = sum(len(o.point_ids) for o in obs if o.face != "air")
    if water == 0:  # pragma: no cover - guarded by min_dots_per_view
        raise CalibrationError("no dots matched in the water images")
    protocol = " + ".join(p for p, on in (("air", bool(air)), ("empty bath", len(sets) > 1),
                                           ("water", True)) if on)
    return BathImageCalibration(cal, tuple(obs), counts, n_det, rounds, protocol)
