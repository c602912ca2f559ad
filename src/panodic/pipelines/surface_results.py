"""The one assembly step of every rig: measured states -> :class:`SurfaceResults`.

:func:`surface_results` takes the states a runner measured (:class:`StateMeasurement`, the
reference first) on one mesh of the reference points and computes, for every state, the
displacements, the cylindrical coordinates about the sample axis, the per-triangle
Green–Lagrange strain, the smoothed strain over ``strain.gauge_length_mm`` and each point's
position SD from its own triangulation; each point keeps its measurement's status and, where
the runner records them, the views that matched it and their ZNCC (quality ``seen_per_view``,
``zncc_per_view``, (N, V), the views named in the metadata's ``views``). A point or
triangle not measured in the state or in the reference is NaN in every field, by the rule of
:class:`~panodic.io.results.SurfaceResults`. An open, flat surface (a plate, a stepped part: the
stereo rig's) is described in the frame of its plane instead (``plane=``): in-plane coordinates
and the strain components along the plane's axes. It is the only place where strain is computed in
``panodic run``; a rig whose points come in patches (the ring rigs: one patch per master view)
passes its own smoothed strain, computed here patch by patch
(:func:`panodic.pipelines.ring_measure.patch_strain`).
"""

from __future__ import annotations

import json
from collections.abc import Callable

import numpy as np

from panodic.io.calibration_files import RigCalibration
from panodic.io.config import Config
from panodic.io.results import Provenance, StateResult, SurfaceResults
from panodic.pipelines.measurement import StateMeasurement
from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder
from panodic.surface.smoothing import smoothed_strain
from panodic.surface.strain import triangle_strain
from panodic.surface.uncertainty import triangulation_position_sd

__all__ = ["surface_results", "cloud_smoothed_strain", "calibration_json"]

#: Smoothed strain of a state: ``(reference, state, gauge_length_mm, axis) -> {name: (N,)}``
#: (the point fields ``smoothed_<component>``).
SmoothedStrain = Callable[[StateMeasurement, StateMeasurement, float, tuple], dict]


def cloud_smoothed_strain(ref: StateMeasurement, cur: StateMeasurement, gauge_mm: float,
                          axis) -> dict:
    """The smoothed strain of the whole cloud (:func:`panodic.surface.smoothing.
    smoothed_strain`): E1, E2, E_cc, E_aa, E_ca and the fit order (2 quadratic, 1 linear at a
    one-sided window, 0 none) per point."""
    sm = smoothed_strain(ref.points, cur.points, gauge_mm, axis=axis, valid=ref.valid & cur.valid)
    out = {}
    for name in ("E1", "E2", "E_cc", "E_aa", "E_ca"):
        v = getattr(sm, name, None)
        if v is not None:
            out[f"smoothed_{name}"] = v
    if sm.fit_order is not None:
        out["smoothed_fit_order"] = np.asarray(sm.fit_order, np.float64)
    return out


#: Names of the strain components in a plane's frame (``plane=``), from those about an axis
#: along the plane's x (axial = x, circumferential = in-plane perpendicular = y).
PLANE_NAMES = {"E_aa": "E_xx", "E_cc": "E_yy", "E_ca": "E_xy"}


def _in_plane(fields: dict, shear_sign: float) -> dict:
    out = {}
    for k, v in fields.items():
        base = k.removeprefix("smoothed_")
        if base in PLANE_NAMES:
            if base == "E_ca" and k != base:
                continue  # the smoothed fits' normals are not oriented: no smoothed shear
            out[k.replace(base, PLANE_NAMES[base])] = shear_sign * v if base == "E_ca" else v
        else:
            out[k] = v
    return out


def _plane_points(points, plane) -> dict:
    origin, x, y, n = (np.asarray(v, float) for v in plane)
    d = np.asarray(points, float) - origin
    return {"plane_x_mm": d @ x, "plane_y_mm": d @ y, "height_mm": d @ n}


def surface_results(cfg: Config, states, measured: dict, triangles, calibration, *,
                    axis=None, plane=None, smoothed: SmoothedStrain = cloud_smoothed_strain,
                    gauge_length_mm: float | None = None, quality=None,
                    metadata=None) -> SurfaceResults:
    """Mesh, displacements, strains and quality of every state on the reference connectivity.

    Parameters
    ----------
    cfg : Config
        The run's configuration (``strain.gauge_length_mm``: 0 = no smoothed strain).
    states : list of str
        State names, the reference first.
    measured : dict state -> StateMeasurement
    triangles : (T, 3) int array
        The mesh of the reference points.
    calibration : RigCalibration
        Its JSON goes into the provenance.
    axis : (point (3,), direction (3,)), optional
        The sample axis (mm, world frame); default: a cylinder fitted to the valid reference.
    plane : (origin (3,), x (3,), y (3,), normal (3,)), optional
        An open flat surface's frame (mm, unit vectors, world frame) instead of an axis: the
        point fields ``plane_x_mm``, ``plane_y_mm``, ``height_mm`` (along the normal) replace the
        cylindrical ones and the strain components are ``E_xx``, ``E_yy``, ``E_xy`` (the
        smoothed ones without the shear).
    smoothed : callable
        The smoothed strain of a state (default :func:`cloud_smoothed_strain`).
    gauge_length_mm : float, optional
        Its gauge length (default ``strain.gauge_length_mm``; 0 = no smoothed strain).
    quality : dict name -> (N,) array, optional
        Per-point quality of the reference kept with every state (e.g. the ring rigs' seams).
    metadata : dict, optional
        Added to the results' metadata (rig, axis).
    """
    ref = measured[states[0]]
    triangles = np.asarray(triangles, np.int64)
    shear_sign = 1.0
    if plane is not None:  # components about an axis along the plane's x, renamed
        origin, x_dir = np.asarray(plane[0], float), np.asarray(plane[1], float)
        axis = (origin, x_dir)
        if len(triangles):  # circumferential = x × normal: -y for normals along +n
            p = ref.points[triangles]
            nrm = np.nansum(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=0)
            shear_sign = -1.0 if nrm @ np.asarray(plane[3], float) > 0 else 1.0
    elif axis is None:
        fit = fit_cylinder(ref.points[ref.valid])
        axis = (fit.point, fit.axis)
    axis = (np.asarray(axis[0], float), np.asarray(axis[1], float))
    gauge = cfg["strain"]["gauge_length_mm"] if gauge_length_mm is None else gauge_length_mm
    out = []
    for s in states:
        m = measured[s]
        disp = m.displacement_mm if m.displacement_mm is not None else m.points - ref.points
        pf = {"displacement_mm": disp}
        if plane is None:
            r, psi, z = cylindrical_coordinates(m.points, *axis)
            pf.update({"radius_mm": r, "angle_rad": psi, "axial_mm": z})
        else:
            pf.update(_plane_points(m.points, plane))
        cf = {}
        if s != states[0]:
            # NaN on the triangles with a corner not measured in either state: StateResult /
            # SurfaceResults (the one place of that rule)
            ts = triangle_strain(ref.points, m.points, triangles,
                                 axis=axis if plane is None else axis[1])
            cf = {k: v for k, v in ts.fields().items() if np.ndim(v) == 1}
            if gauge > 0:
                pf.update(smoothed(ref, m, gauge, axis if plane is None else axis[1]))
            if plane is not None:
                cf, pf = _in_plane(cf, shear_sign), _in_plane(pf, shear_sign)
        pf["position_sd_mm"], _ = triangulation_position_sd(m.ray_gap_mm, m.n_rays,
                                                            m.conditioning, m.valid)
        q = {"max_ray_distance_mm": m.ray_gap_mm,  # recon's name for the largest ray gap
             "conditioning": m.conditioning, "n_rays": m.n_rays, **(quality or {})}
        if m.view_names:  # which views matched each point and how well (metadata "views")
            q.update({"seen_per_view": m.seen_per_view, "zncc_per_view": m.zncc_per_view})
        out.append(StateResult(s, m.points, m.valid, pf, cf, q, m.status))
    prov = Provenance(config_text=cfg.text, calibration_json=calibration_json(calibration))
    meta = {"rig": cfg["rig"]["type"], **(metadata or {})}
    if ref.view_names:
        meta["views"] = list(ref.view_names)
    if plane is None:
        meta.update({"axis_point": axis[0].tolist(), "axis_dir": axis[1].tolist()})
    else:
        meta.update({"surface": "plane", "plane_origin": np.asarray(plane[0]).tolist(),
                     "plane_x": np.asarray(plane[1]).tolist(),
                     "plane_y": np.asarray(plane[2]).tolist(),
                     "plane_normal": np.asarray(plane[3]).tolist()})
    return SurfaceResults(triangles, tuple(out), prov, meta)


def calibration_json(calibration) -> str:
    """The JSON of a calibration's cameras, refraction model, world frame and source."""
    if isinstance(calibration, RigCalibration):
        return json.dumps({"cameras": {n: c.to_dict() for n, c in calibration.cameras.items()},
                           "refraction": calibration.refraction,
                           "world_frame": calibration.world_frame,
                           "source": calibration.source}, default=_jsonable)
    return json.dumps([c.to_dict() if hasattr(c, "to_dict") else repr(c) for c in calibration],
                      default=str)


def _jsonable(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)
