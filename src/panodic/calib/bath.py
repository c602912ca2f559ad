"""Square-bath calibration through the biprism walls with the exact Snell model (method (c), §6).

Each camera of the multi-biprism rig looks at a vertical corner of a square liquid bath and sees
the target (its frame is the world frame) through two walls: one virtual view per face
(:func:`panodic.optics.biprism.biprism_views`). The bath -- centre (x, y), yaw (and optionally
the tilt of its axis), inner half width, wall thickness, liquid (and wall) index -- and the
camera poses are refined together by ``scipy.optimize.least_squares`` on the reprojection error,
every prediction made by the exact air -> wall -> liquid forward projection through the observed
face (:func:`panodic.calib.refractive.project_layered`, the 1-D invariant solve).

Observations are assigned to a face (the half of the image they were detected in), or to
``"air"``: the same target imaged before the bath was raised (central projection). The joint
air + water problem is the lab protocol of the rig (METHODS §8: the target is not moved between
air and water), and the in-air images are what tie the camera poses down.

Observability (``benchmarks/bath_calibration.py --analysis``: the paper's rig at 3264 x 2448 px,
the 25 x 80 mm dot prism, 0.05 px, 1-sigma from the Jacobian): the bath pose is well determined
by every protocol (centre 0.2 um, yaw 0.0003 deg, tilt 0.0002 deg), and so is the outer face
(outer half width 0.004 mm: a caliper measurement of it adds nothing). The inner face is not:
through water, thickness and inner half width trade along ``hw + t = const`` (correlation -1.000,
thickness 0.021 mm with or without the in-air images; 0.0065 mm with four more target poses
15 mm off-centre), because the wall index (~1.49) is close to the liquid's (~1.333); on rendered
images the estimate drifted 1.5 mm along that direction. Images of the unmoved target through
the raised but still empty bath (``filled=False``; air inside, so a thickness change moves the
rays about five times more) fix the thickness to 0.1 um and, with the water images, the inner
half width to 0.6 um; refining the wall index as well leaves the thickness at 3.4 um. That is
the protocol to use: in-air images (poses), empty-bath images, filled-bath images, target and
cameras untouched.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from panodic._util import as_points
from panodic.calib.bundle import validate_observation
from panodic.calib.refractive import project_layered
from panodic.camera.pinhole import Camera
from panodic.errors import ConvergenceError, InputError
from panodic.optics.biprism import SquareBath
from panodic.optics.flat import LayeredView, flat_layers

__all__ = ["BathObservation", "BathCalibration", "calibrate_square_bath", "face_view",
           "BATH_PARAMETERS"]

_FACES = ("+x", "-x", "+y", "-y")
_AIR = "air"
#: physical parameters reported in ``BathCalibration.std`` (mm, deg, index)
BATH_PARAMETERS = ("center_x_mm", "center_y_mm", "inner_half_width_mm", "wall_thickness_mm",
                   "outer_half_width_mm", "yaw_deg", "tilt_x_deg", "tilt_y_deg", "n_liquid",
                   "n_wall")
_PRIOR_NAMES = ("inner_half_width_mm", "wall_thickness_mm", "outer_half_width_mm", "n_liquid",
                "n_wall")


@dataclass(frozen=True)
class BathObservation:
    """Camera ``camera`` sees target points ``point_ids`` at ``xy_px`` through face ``face``
    (``"+x" | "-x" | "+y" | "-y"``, or ``"air"`` with the bath removed), the target in pose
    ``frame`` (-1: the world frame itself; k >= 0: ``target_poses[k]``). ``filled=False``: the
    bath was in place but empty (air inside: the walls alone, about five times as sensitive to
    the wall thickness as through water)."""

    camera: int
    face: str
    point_ids: np.ndarray
    xy_px: np.ndarray
    frame: int = -1
    filled: bool = True

    def __post_init__(self):
        if self.face not in _FACES + (_AIR,):
            raise InputError(f"face must be one of {_FACES + (_AIR,)}; got {self.face!r}")
        validate_observation(self)


@dataclass(frozen=True, eq=False)
class BathCalibration:
    """Outcome of :func:`calibrate_square_bath` (poses ``cam_from_world``, world = target).

    ``std`` holds the standard deviation of every entry of :data:`BATH_PARAMETERS` that moved
    (from the Jacobian at the solution and ``sigma_px``, or the residual RMS when it is None);
    ``target_poses`` the ``world_from_target`` (R, t) of frames >= 0; ``correlation`` the
    thickness / inner-half-width correlation coefficient.
    """

    cameras: tuple
    bath: SquareBath
    rms_px: float
    residuals_px: tuple
    n_evaluations: int
    std: dict = field(default_factory=dict)
    target_poses: tuple = ()
    correlation: float = float("nan")

    def to_dict(self) -> dict:
        return {"bath": self.bath.to_dict(), "rms_px": self.rms_px, "std": dict(self.std),
                "thickness_half_width_correlation": self.correlation,
                "n_evaluations": self.n_evaluations}


def face_view(camera, bath: SquareBath, face: str, filled: bool = True) -> LayeredView:
    """The flat-layer view of ``camera`` through ``face`` of ``bath`` (no half-image masks);
    ``filled=False``: the empty bath (air beyond the wall)."""
    normal = bath.outward_normal(face)
    outer = bath.center + bath.outer_half_width_mm * normal
    inside = bath.n_liquid if filled else bath.n_air
    layers = flat_layers(
        outer, -normal, [bath.wall_thickness_mm], [bath.n_air, bath.n_wall, inside]
    )
    return LayeredView(camera, layers)


_face_view = face_view  # the earlier private name


def _bath_names(flags):
    order = (("cx", "center"), ("cy", "center"), ("hw", "half_width"), ("t", "thickness"),
             ("yaw", "yaw"), ("ta", "tilt"), ("tb", "tilt"), ("nl", "n_liquid"),
             ("nw", "n_wall"))
    return [n for n, f in order if flags[f]]


def _physical(b: SquareBath) -> np.ndarray:
    """The :data:`BATH_PARAMETERS` of a bath (mm, deg)."""
    return np.array([b.center[0], b.center[1], b.inner_half_width_mm, b.wall_thickness_mm,
                     b.outer_half_width_mm, np.degrees(b.yaw_rad), np.degrees(b.tilt_rad[0]),
                     np.degrees(b.tilt_rad[1]), b.n_liquid, b.n_wall])


def calibrate_square_bath(
    cameras: Sequence[Camera],
    target_points,
    observations: Sequence[BathObservation],
    bath: SquareBath,
    *,
    fixed_cameras: Sequence[int] = (),
    refine_center: bool = True,
    refine_half_width: bool = True,
    refine_thickness: bool = True,
    refine_n_liquid: bool = True,
    refine_n_wall: bool = False,
    refine_yaw: bool = False,
    refine_tilt: bool = False,
    target_poses=None,
    refine_target_poses: bool = True,
    priors: dict | None = None,
    sigma_px: float | None = None,
    tol: float = 1e-15,
    max_nfev: int | None = 200,
) -> BathCalibration:
    """Refine camera poses and the square bath through its walls.

    Parameters
    ----------
    cameras : sequence of Camera (in-air intrinsics, kept; poses are the start)
    target_points : (P, 3) float array, mm, target frame, inside the liquid
    observations : sequence of BathObservation (water faces and optionally ``"air"``)
    bath : SquareBath, the initial (nominal) bath
    fixed_cameras : cameras whose pose is kept
    refine_* : which bath parameters move (thickness and half width as logarithms, indices as
        ``log(n - 1)``, so they stay physical). The wall index and the wall thickness are nearly
        interchangeable when ``n_wall`` is close to ``n_liquid``: refine one of them.
        ``refine_yaw``: the bath's rotation about the vertical axis (unknown in a real rig:
        the target's yaw relative to the walls); ``refine_tilt``: the tilt of its axis.
    target_poses : sequence of (R (3, 3), t (3,)) ``world_from_target`` for frames >= 0
        (the target moved in the bath); refined as 6-dof poses unless ``refine_target_poses``
        is False (known stage motions). Frame -1 (the world) must be observed to fix the gauge
        when the poses are refined.
    priors : dict name -> (value, sigma), measured quantities, names among
        ``inner_half_width_mm``, ``wall_thickness_mm``, ``outer_half_width_mm`` (the bath's
        outer width / 2 from calipers), ``n_liquid``, ``n_wall``
    sigma_px : detection noise (px): weights the priors against the pixels and scales the
        reported ``std``; None: the residual RMS per coordinate.

    Returns
    -------
    BathCalibration
    """
    cams = list(cameras)
    pts = as_points(target_points, 3, "target_points")
    obs = list(observations)
    frames = [] if target_poses is None else [
        (np.asarray(r, float).reshape(3, 3), np.asarray(t, float).reshape(3))
        for r, t in target_poses]
    for o in obs:
        if not 0 <= o.camera < len(cams):
            raise InputError(f"observation refers to camera {o.camera}; there are {len(cams)}")
        if o.point_ids.size and (o.point_ids.min() < 0 or o.point_ids.max() >= len(pts)):
            raise InputError("observation point ids exceed the target points")
        if o.frame >= len(frames) or o.frame < -1:
            raise InputError(f"observation refers to target pose {o.frame}; {len(frames)} "
                             "target_poses were given (frame -1 is the world frame)")
    priors = dict(priors or {})
    for name, val in priors.items():
        if name not in _PRIOR_NAMES or len(val) != 2 or not float(val[1]) > 0:
            raise InputError(f"priors: {name!r}: {val!r}; names are {_PRIOR_NAMES}, values "
                             "(value, sigma > 0)")
    if priors and sigma_px is None:
        raise InputError("priors need sigma_px (the detection noise) to weigh them")
    free = [c for c in range(len(cams)) if c not in set(fixed_cameras)]
    n_free_frames = len(frames) if refine_target_poses else 0
    names = _bath_names({"center": refine_center, "half_width": refine_half_width,
                         "thickness": refine_thickness, "yaw": refine_yaw, "tilt": refine_tilt,
                         "n_liquid": refine_n_liquid, "n_wall": refine_n_wall})
    start = {"cx": bath.center[0], "cy": bath.center[1], "hw": np.log(bath.inner_half_width_mm),
             "t": np.log(bath.wall_thickness_mm), "yaw": bath.yaw_rad, "ta": bath.tilt_rad[0],
             "tb": bath.tilt_rad[1], "nl": np.log(bath.n_liquid - 1.0),
             "nw": np.log(bath.n_wall - 1.0)}
    n_pose = 6 * len(free) + 6 * n_free_frames

    def unpack(x):
        out = list(cams)
        for k, c in enumerate(free):
            v = x[6 * k: 6 * k + 6]
            out[c] = cams[c].with_pose(Rotation.from_rotvec(v[:3]).as_matrix(), v[3:])
        poses = list(frames)
        for f in range(n_free_frames):
            v = x[6 * (len(free) + f): 6 * (len(free) + f) + 6]
            poses[f] = (Rotation.from_rotvec(v[:3]).as_matrix(), v[3:].copy())
        p = dict(start)
        p.update(zip(names, x[n_pose:], strict=True))
        b = SquareBath(
            center=[p["cx"], p["cy"], bath.center[2]],
            inner_half_width_mm=np.exp(p["hw"]),
            wall_thickness_mm=np.exp(p["t"]),
            n_wall=1.0 + np.exp(p["nw"]),
            n_liquid=1.0 + np.exp(p["nl"]),
            n_air=bath.n_air,
            height_range_mm=bath.height_range_mm,
            yaw_rad=p["yaw"],
            tilt_rad=(p["ta"], p["tb"]),
        )
        return out, poses, b

    def prior_residuals(b):
        phys = dict(zip(BATH_PARAMETERS, _physical(b), strict=True))
        return np.array([(phys[n] - v) / s * sigma_px for n, (v, s) in priors.items()])

    def residuals(x, blocks=False):
        out, poses, b = unpack(x)
        res = []
        views = {}
        for o in obs:
            p = pts[o.point_ids]
            if o.frame >= 0:
                r, t = poses[o.frame]
                p = p @ r.T + t
            if o.face == _AIR:
                xy, ok = out[o.camera].project(p)
            else:
                key = (o.camera, o.face, o.filled)
                if key not in views:
                    views[key] = face_view(out[o.camera], b, o.face, o.filled)
                xy, ok = project_layered(views[key], p)
            res.append(np.where(ok[:, None], xy - o.xy_px, 1e3))  # a lost point costs a lot
        if blocks:
            return res
        return np.concatenate([r.ravel() for r in res] + [prior_residuals(b)])

    x0 = [np.r_[Rotation.from_matrix(cams[c].R).as_rotvec(), cams[c].t] for c in free]
    x0 += [np.r_[Rotation.from_matrix(r).as_rotvec(), t] for r, t in frames[:n_free_frames]]
    x0 = np.concatenate(x0 + [np.array([start[n] for n in names], dtype=float)])
    n_rows = 2 * sum(len(o.point_ids) for o in obs) + len(priors)
    if n_rows < len(x0):
        raise InputError(f"{n_rows // 2} observed points for {len(x0)} unknowns; observe more "
                         "dots or refine fewer parameters")
    try:
        sol = least_squares(residuals, x0, method="lm", x_scale="jac", ftol=tol, xtol=tol,
                            gtol=tol, max_nfev=max_nfev)
    except ValueError as exc:
        raise ConvergenceError(f"bath calibration failed: {exc}") from None
    if sol.status < 0 or not np.all(np.isfinite(sol.x)):
        raise ConvergenceError(f"bath calibration did not converge: {sol.message}")
    out, poses, b = unpack(sol.x)
    res = residuals(sol.x, blocks=True)
    allres = np.vstack(res) if res else np.zeros((0, 2))
    rms = float(np.sqrt(np.mean(np.sum(allres**2, axis=1)))) if len(allres) else 0.0
    sigma = sigma_px if sigma_px is not None else rms / np.sqrt(2.0)
    std, corr = _parameter_std(sol, unpack, n_pose, len(names), sigma)
    return BathCalibration(tuple(out), b, rms, tuple(res), int(sol.nfev), std,
                           tuple(poses[:len(frames)]), corr)


def _parameter_std(sol, unpack, n_pose, n_bath, sigma):
    """Standard deviations of the physical bath parameters: cov_x = sigma^2 (J^T J)^-1, then the
    linearised map x -> :data:`BATH_PARAMETERS`."""
    if n_bath == 0 or sol.jac is None:
        return {}, float("nan")
    J = np.asarray(sol.jac)
    jtj = J.T @ J
    cov = sigma**2 * np.linalg.pinv(jtj, rcond=1e-15, hermitian=True)
    x = sol.x
    base = _physical(unpack(x)[2])
    D = np.zeros((len(base), len(x)))
    for i in range(n_pose, len(x)):
        h = 1e-7 * max(1.0, abs(x[i]))
        xp = x.copy()
        xp[i] += h
        D[:, i] = (_physical(unpack(xp)[2]) - base) / h
    cp = D @ cov @ D.T
    moved = np.abs(D).sum(axis=1) > 0
    std = {n: float(np.sqrt(max(cp[k, k], 0.0))) for k, n in enumerate(BATH_PARAMETERS)
           if moved[k]}
    corr = float("nan")
    if moved[2] and moved[3] and cp[2, 2] > 0 and cp[3, 3] > 0:
        corr = float(cp[2, 3] / np.sqrt(cp[2, 2] * cp[3, 3]))
    return std, corr
