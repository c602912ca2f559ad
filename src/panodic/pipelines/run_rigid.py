"""Rigid motion in `panodic run`: each state's best-fit rigid motion, its removal from the
displacements, and the noise floor measured on states where the sample only moved rigidly.

Green–Lagrange strain ignores rigid motion, so nothing here changes a strain. What it adds:

- ``strain.remove_rigid_motion = true``: every deformed state's ``displacement_mm`` becomes the
  displacement without its best-fit (Kabsch) rigid motion; the motion (translation, rotation)
  and the RMS of what is left are reported per state.
- ``strain.rigid_states = [...]``: states in which the sample moved as a rigid body (a shift or a
  turn of the stage, or a repeated image of the unloaded sample). Their true strain is 0 and their
  non-rigid displacement is 0, so what the run measures there is its noise floor: the RMS of the
  non-rigid displacement and of the strain components, and the mean E1 (a noisy strain tensor's
  largest eigenvalue is biased positive). This is the null-strain check of the paper (rigid shift
  of the tube) and of MultiDIC, reported for the whole run.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from panodic.io.config import Config
from panodic.io.results import SurfaceResults
from panodic.surface.rigid import remove_rigid_motion

__all__ = ["apply_rigid_options"]

#: Strain components of the noise floor, smoothed (point fields ``smoothed_<name>``) and per
#: triangle (cell fields ``<name>``); those present in a state are used.
NOISE_FIELDS = ("E_cc", "E_aa", "E_ca", "E1")


def _rms(v) -> float:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def _motion(ref, state) -> tuple[np.ndarray, dict]:
    """(non-rigid displacement (N, 3) mm, description) of one state against the reference."""
    ok = ref.valid & state.valid & np.all(np.isfinite(state.points), axis=1)
    if ok.sum() < 3:
        nan = float("nan")
        return np.full_like(state.points, np.nan), {"translation_mm": [nan] * 3,
                                                    "rotation_deg": nan, "residual_rms_mm": nan}
    cur_in_ref, motion = remove_rigid_motion(ref.points, state.points, valid=ok)
    residual = np.where(ok[:, None], cur_in_ref - ref.points, np.nan)
    angle = np.degrees(np.arccos(np.clip((np.trace(motion.R) - 1.0) / 2.0, -1.0, 1.0)))
    return residual, {"translation_mm": [float(v) for v in motion.t],
                      "rotation_deg": float(angle), "residual_rms_mm": motion.rms_mm}


def _noise_floor(state, residual) -> dict:
    """RMS of the non-rigid displacement (mm) and of each strain component, mean E1."""
    out = {"displacement_rms_mm": _rms(np.linalg.norm(residual, axis=1))}
    fields = [(f"smoothed_{n}", np.where(state.valid, v, np.nan))
              for n in NOISE_FIELDS if (v := state.point_fields.get(f"smoothed_{n}")) is not None]
    fields += [(f"triangle_{n}", v) for n in NOISE_FIELDS
               if (v := state.cell_fields.get(n)) is not None]
    for key, v in fields:  # E1 of pure noise is biased positive: its mean is the figure
        out[f"{key}_mean" if key.endswith("E1") else f"{key}_rms"] = (
            float(np.nanmean(v)) if key.endswith("E1") else _rms(v)
        )
    return out


def apply_rigid_options(cfg: Config, results: SurfaceResults) -> tuple[SurfaceResults, dict]:
    """The run's results after the [strain] rigid-motion options, and what they report.

    Returns
    -------
    results : SurfaceResults
        With ``report`` in its metadata; the deformed states' ``displacement_mm`` are their
        non-rigid part when ``strain.remove_rigid_motion`` (``metadata["rigid_motion_removed"]``),
        as measured otherwise.
    report : dict
        ``"rigid_motion"``: state -> translation (mm), rotation (deg), RMS left (mm), for every
        deformed state; ``"noise_floor"``: state -> RMS of the non-rigid displacement (mm) and of
        the strain components, mean E1, for each of ``strain.rigid_states`` (absent when none).
    """
    remove = bool(cfg["strain"]["remove_rigid_motion"])
    rigid_states = list(cfg["strain"]["rigid_states"])
    ref = results.states[0]
    motions, floors, states = {}, {}, [ref]
    for st in results.states[1:]:
        residual, motions[st.name] = _motion(ref, st)
        if st.name in rigid_states:
            floors[st.name] = _noise_floor(st, residual)
        if remove:
            fields = {**st.point_fields, "displacement_mm": residual}  # NaN: not measured
            st = dataclasses.replace(st, point_fields=fields)
        states.append(st)
    report = {"rigid_motion": motions}
    if floors:
        report["noise_floor"] = floors
    meta = {**results.metadata, **report}  # kept in results.h5 with the run
    if remove:
        meta["rigid_motion_removed"] = True
    return dataclasses.replace(results, states=tuple(states), metadata=meta), report


def report_tables(report: dict) -> dict:
    """The HTML report's tables: {title: {row: value}} (strings, for display)."""
    tables = {}
    rows = {}
    for name, m in report.get("rigid_motion", {}).items():
        t = ", ".join(f"{v:+.4f}" for v in m["translation_mm"])
        rows[name] = (f"translation ({t}) mm, rotation {m['rotation_deg']:.4f} deg, "
                      f"non-rigid RMS {m['residual_rms_mm']:.4f} mm")
    if rows:
        tables["rigid motion per state (best fit)"] = rows
    for name, floor in report.get("noise_floor", {}).items():
        tables[f"noise floor: rigid state {name}"] = {
            k: f"{v:.3g}" for k, v in floor.items()
        }
    return tables
