"""Square-bath calibration through the biprism walls with the exact Snell model (method (c), §6).

Each camera of the multi-biprism rig looks at a vertical corner of a square liquid bath and sees
the target (fixed in the liquid; its frame is the world frame) through two walls: one virtual view
per face (:func:`panodic.optics.biprism.biprism_views`). The bath -- centre (x, y), inner half
width, wall thickness, wall and liquid indices -- and the camera poses are refined together by
``scipy.optimize.least_squares`` on the reprojection error, every prediction made by the exact
air -> wall -> liquid forward projection through the observed face
(:func:`panodic.calib.refractive.project_layered`, the 1-D invariant solve). The bath axis is the
world z axis, as :class:`~panodic.optics.biprism.SquareBath` defines it.

Observations must already be assigned to a face (the half of the image they were detected in).

Observability: the wall thickness trades against the inner half width because the wall index
(~1.49) is close to the liquid's (~1.333). On a synthetic 4-camera rig with a 25 mm prism (288
dots) and 0.05 px noise, refining both leaves them ~0.1 mm off while the centre is good to a few
um; with the thickness measured (``refine_thickness=False``) the half width is good to ~5 um.
"""

from __future__ import annotations

from dataclasses import dataclass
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

__all__ = ["BathObservation", "BathCalibration", "calibrate_square_bath"]

_FACES = ("+x", "-x", "+y", "-y")


@dataclass(frozen=True)
class BathObservation:
    """Camera ``camera`` sees target points ``point_ids`` at ``xy_px`` through face ``face``."""

    camera: int
    face: str
    point_ids: np.ndarray
    xy_px: np.ndarray

    def __post_init__(self):
        if self.face not in _FACES:
            raise InputError(f"face must be one of {_FACES}; got {self.face!r}")
        validate_observation(self)


@dataclass(frozen=True, eq=False)
class BathCalibration:
    """Outcome of :func:`calibrate_square_bath` (poses ``cam_from_world``, world = target)."""

    cameras: tuple
    bath: SquareBath
    rms_px: float
    residuals_px: tuple
    n_evaluations: int


def _face_view(camera, bath: SquareBath, face: str) -> LayeredView:
    normal = SquareBath.face_normal(face)
    outer = bath.center + bath.outer_half_width_mm * normal
    layers = flat_layers(
        outer, -normal, [bath.wall_thickness_mm], [bath.n_air, bath.n_wall, bath.n_liquid]
    )
    return LayeredView(camera, layers)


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
    tol: float = 1e-15,
    max_nfev: int | None = 200,
) -> BathCalibration:
    """Refine camera poses and the square bath through its walls.

    Parameters
    ----------
    cameras : sequence of Camera (in-air intrinsics, kept)
    target_points : (P, 3) float array, mm, world (target) frame, inside the liquid
    observations : sequence of BathObservation
    bath : SquareBath, the initial (nominal) bath
    fixed_cameras : cameras whose pose is kept
    refine_* : which bath parameters move (thickness and half width as logarithms, indices as
        ``log(n - 1)``, so they stay physical). The wall index and the wall thickness are nearly
        interchangeable when ``n_wall`` is close to ``n_liquid``: refine one of them.

    Returns
    -------
    BathCalibration
    """
    cams = list(cameras)
    pts = as_points(target_points, 3, "target_points")
    obs = list(observations)
    for o in obs:
        if not 0 <= o.camera < len(cams):
            raise InputError(f"observation refers to camera {o.camera}; there are {len(cams)}")
        if o.point_ids.size and (o.point_ids.min() < 0 or o.point_ids.max() >= len(pts)):
            raise InputError("observation point ids exceed the target points")
    free = [c for c in range(len(cams)) if c not in set(fixed_cameras)]
    names = [
        n
        for n, on in (
            ("cx", refine_center),
            ("cy", refine_center),
            ("hw", refine_half_width),
            ("t", refine_thickness),
            ("nl", refine_n_liquid),
            ("nw", refine_n_wall),
        )
        if on
    ]
    start = {
        "cx": bath.center[0],
        "cy": bath.center[1],
        "hw": np.log(bath.inner_half_width_mm),
        "t": np.log(bath.wall_thickness_mm),
        "nl": np.log(bath.n_liquid - 1.0),
        "nw": np.log(bath.n_wall - 1.0),
    }

    def unpack(x):
        out = list(cams)
        for k, c in enumerate(free):
            v = x[6 * k : 6 * k + 6]
            out[c] = cams[c].with_pose(Rotation.from_rotvec(v[:3]).as_matrix(), v[3:])
        p = dict(start)
        p.update(zip(names, x[6 * len(free) :], strict=True))
        b = SquareBath(
            center=[p["cx"], p["cy"], bath.center[2]],
            inner_half_width_mm=np.exp(p["hw"]),
            wall_thickness_mm=np.exp(p["t"]),
            n_wall=1.0 + np.exp(p["nw"]),
            n_liquid=1.0 + np.exp(p["nl"]),
            n_air=bath.n_air,
            height_range_mm=bath.height_range_mm,
        )
        return out, b

    def residuals(x, blocks=False):
        out, b = unpack(x)
        res = []
        for o in obs:
            xy, ok = project_layered(_face_view(out[o.camera], b, o.face), pts[o.point_ids])
            res.append(np.where(ok[:, None], xy - o.xy_px, 1e3))  # a lost point costs a lot
        return res if blocks else np.concatenate([r.ravel() for r in res])

    x0 = [np.r_[Rotation.from_matrix(cams[c].R).as_rotvec(), cams[c].t] for c in free]
    x0 = np.concatenate(x0 + [np.array([start[n] for n in names], dtype=float)])
    try:
        sol = least_squares(
            residuals,
            x0,
            method="lm",
            x_scale="jac",
            ftol=tol,
            xtol=tol,
            gtol=tol,
            max_nfev=max_nfev,
        )
    except ValueError as exc:
        raise ConvergenceError(f"bath calibration failed: {exc}") from None
    if sol.status < 0 or not np.all(np.isfinite(sol.x)):
        raise ConvergenceError(f"bath calibration did not converge: {sol.message}")
    out, b = unpack(sol.x)
    res = residuals(sol.x, blocks=True)
    allres = np.vstack(res) if res else np.zeros((0, 2))
    rms = float(np.sqrt(np.mean(np.sum(allres**2, axis=1)))) if len(allres) else 0.0
    return BathCalibration(tuple(out), b, rms, tuple(res), int(sol.nfev))
