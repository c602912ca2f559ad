"""Ground-truth scoring of a ``panodic run`` of a stereo twin data set (``panodic synth stereo``).

Truth per grid point: the grid is camera 1's reference lattice, so each point's true reference
position and material coordinates are camera 1's reference pixel in ``ground_truth.h5``; every
later state's true position is that material point through the analytic state
(``synth.scenes.make_states``), its true strain the analytic Green–Lagrange strain there.

The run measures in its calibration's frame (camera 1's, for boards); its points are mapped into
the twin's world frame through camera 1: the calibrated pose of camera 1 in the run's frame and
its true pose in the world (an error of the calibrated camera 1 therefore stays in the score).

Shape: the same error after the best rigid fit of the measured points onto the true ones
(``shape_rms_mm``: a calibration's frame error removed, its scale and distortion errors kept).

Coverage: the *speckled ROI* is every lattice point of camera 1's reference image (the run's
subset size and step) whose whole subset lies on the sample; its ``triangulated_fraction`` is the
part valid in every state (the mesh's nodes), ``triangulated_fraction_of_both`` that of the
points camera 2 sees too (within 1.5 px; the others, the step's wall and the strips the boss
hides from camera 2, cannot be triangulated by any method). Lost points are split by where they
lie: not seen by camera 2, within half a subset of a depth edge (the step's line, the boss's
rim: ``edge_distance_mm`` of the sample), or elsewhere.
"""

from __future__ import annotations

import pathlib

import numpy as np

__all__ = ["stereo_twin_run", "evaluate_stereo_run", "format_stereo_summary"]


def _rms(v) -> float:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def _to_world(points, calibrated_cam, true_cam) -> np.ndarray:
    """Points of the run's frame (N, 3 mm) in the twin's world frame, through camera 1."""
    in_cam = points @ np.asarray(calibrated_cam.R).T + np.asarray(calibrated_cam.t)
    return (in_cam - np.asarray(true_cam.t)) @ np.asarray(true_cam.R)


def stereo_twin_run(out_dir, *, scale: float = 0.3, sample: str = "relief",
                    states=("ref", "translate"), board_poses: int = 7, supersample: int = 2,
                    seed: int = 0, overrides=None, log=print) -> dict:
    """``panodic synth stereo`` data set -> its ``panodic.toml`` -> ``panodic run`` (as the CLI
    does) -> :func:`evaluate_stereo_run`. ``board_poses = 0``: no boards, the rig description's
    cameras (``calibration.intrinsics = "rig"``, the twin's convenience); ``overrides``: further
    configuration values (key -> TOML text). Returns ``{"accuracy", "run", "config",
    "dataset", "seconds"}``."""
    import time

    from panodic.pipelines.run import run_config
    from panodic.rigs.stereo import StereoRig
    from panodic.synth.dataset import write_dataset
    from panodic.twin.dataset_config import write_dataset_config

    log = log or (lambda msg: None)
    out = pathlib.Path(out_dir)
    data_dir = out / "dataset"
    rig = StereoRig().scaled(scale)
    t0 = time.perf_counter()
    log(f"[stereo twin] rendering {rig.lens.image_size[0]} x {rig.lens.image_size[1]} px, "
        f"sample {sample}, states {', '.join(states)}, {board_poses} board poses")
    write_dataset(rig, data_dir, sample=sample, states=tuple(states), n_board_poses=board_poses,
                  seed=seed, supersample=supersample)
    t_data = time.perf_counter() - t0
    values = {"output.directory": f'"{out / "run"}"', **dict(overrides or {})}
    cfg = write_dataset_config(rig, data_dir, list(states), (0.0, -1.0, 1.0), overrides=values)
    log(f"[stereo twin] panodic run {cfg}")
    t1 = time.perf_counter()
    run = run_config(cfg, progress=False)
    t_run = time.perf_counter() - t1
    acc = evaluate_stereo_run(data_dir, out / "run")
    return {"accuracy": acc, "run": run, "config": str(cfg), "dataset": str(data_dir),
            "seconds": {"dataset": t_data, "run": t_run}}


def evaluate_stereo_run(data_dir, run_dir) -> dict:
    """Coverage, shape, displacement and strain errors of a stereo run against the data set's
    truth (see the module docstring). Lengths mm, strains dimensionless."""
    import h5py

    from panodic.dic.grid import grid_points
    from panodic.io.calibration_files import load_rig_calibration
    from panodic.io.config import load_config
    from panodic.io.results import load_results
    from panodic.pipelines.measurement import StateMeasurement
    from panodic.pipelines.sequence import load_state
    from panodic.synth.dataset import load_description
    from panodic.synth.scenes import make_sample, make_states

    data_dir, run_dir = pathlib.Path(data_dir), pathlib.Path(run_dir)
    desc = load_description(data_dir)
    rig = desc["rig_object"]
    smp = desc["sample"]
    reference = make_sample(rig, smp["name"], speckle_px=smp["speckle_px"], seed=smp["seed"])
    truth = {s.name: s for s in make_states(reference, desc["states"], rig)}
    res = load_results(run_dir / "results.h5")
    cal = load_rig_calibration(run_dir / "calibration.json")
    cfg = load_config(data_dir / "panodic.toml")
    ref_name = res.states[0].name
    ref_state = StateMeasurement.from_arrays(load_state(run_dir, ref_name))
    grid = np.asarray(ref_state.data["grid_xy"], float)
    cam1_name = cfg["images"]["reference_camera"] or cfg["images"]["cameras"][0]
    cam2_name = [c for c in cfg["images"]["cameras"] if c != cam1_name][0]
    true_cams = dict(zip(cfg["images"]["cameras"], rig.cameras(), strict=True))
    with h5py.File(data_dir / "ground_truth.h5", "r") as h5:
        g = h5[f"states/{ref_name}/cam{cfg['images']['cameras'].index(cam1_name) + 1}"]
        pts_px, mat_px, obj_px = g["points"][...], g["material"][...], g["object_id"][...]
        g2 = h5[f"states/{ref_name}/cam{cfg['images']['cameras'].index(cam2_name) + 1}"]
        mat2 = g2["material"][...][g2["object_id"][...] == 0]
    subset, step = cfg["dic"]["subset_size_px"], cfg["dic"]["step_px"]
    ix, iy = np.rint(grid[:, 0]).astype(int), np.rint(grid[:, 1]).astype(int)
    material = mat_px[iy, ix].astype(float)
    on = obj_px[iy, ix] == 0
    material[~on] = np.nan
    true_ref = np.where(on[:, None], pts_px[iy, ix], np.nan)

    # the speckled ROI on the run's lattice, and where its lost points lie
    speckled = grid_points(obj_px.shape, subset, step, roi=obj_px == 0, roi_fraction=1.0)
    key = lambda xy: np.rint(xy[:, 1]).astype(np.int64) * obj_px.shape[1] + np.rint(  # noqa: E731
        xy[:, 0]).astype(np.int64)
    valid_all = np.logical_and.reduce([s.valid for s in res.states])
    valid_keys = set(key(grid[valid_all]).tolist())
    grid_keys = set(key(grid).tolist())
    sk = key(speckled)
    got = np.array([k in valid_keys for k in sk.tolist()], bool)
    in_grid = np.array([k in grid_keys for k in sk.tolist()], bool)
    sx, sy = np.rint(speckled[:, 0]).astype(int), np.rint(speckled[:, 1]).astype(int)
    mat_s = mat_px[sy, sx].astype(float)
    edge = getattr(reference, "edge_distance_mm", None)
    half_subset_mm = 0.5 * subset * rig.mm_per_px()
    near_s = (edge(mat_s) <= half_subset_mm) if edge is not None else np.zeros(len(sk), bool)
    seen2 = _seen_by(mat_s, mat2, 1.5 * rig.mm_per_px())
    both = seen2
    out = {"speckled_roi_points": int(len(speckled)),
           "in_run_grid": int(in_grid.sum()),
           "seen_by_both": int(both.sum()),
           "triangulated_fraction": _fraction(got),
           "triangulated_fraction_of_both": _fraction(got[both]),
           "lost_not_seen_by_camera_2": int((~got & ~both).sum()),
           "lost_near_edges": int((~got & both & near_s).sum()),
           "lost_elsewhere": int((~got & both & ~near_s).sum()),
           "triangulated_fraction_away_from_edges": _fraction(got[both & ~near_s]),
           "states": {}}
    c1 = cal.cameras[cam1_name] if cam1_name in cal.cameras else list(cal.cameras.values())[0]
    t1 = true_cams[cam1_name]
    has = np.all(np.isfinite(material), axis=1)
    for st in res.states:
        p = _to_world(np.asarray(st.points, float), c1, t1)
        ok = st.valid & has
        tr = truth[st.name]
        x_true = np.full_like(p, np.nan)
        x_true[has] = tr.deformation.current.point_at(material[has])
        x0_true = np.full_like(p, np.nan)
        x0_true[has] = tr.deformation.reference.point_at(material[has])
        e = {"valid_points": int(st.valid.sum()),
             "point_rms_mm": _rms(np.linalg.norm(p - x_true, axis=1)[ok]),
             "shape_rms_mm": _rigid_fit_rms(p, x_true, ok),
             "reference_truth_check_mm": _rms(np.linalg.norm(x0_true - true_ref, axis=1)[has])}
        sd = st.point_fields.get("position_sd_mm")
        if sd is not None:
            e["position_sd_rms_mm"] = _rms(sd[ok])
        if st is not res.states[0]:
            p0 = _to_world(np.asarray(res.states[0].points, float), c1, t1)
            u = p - p0
            both = ok & res.states[0].valid
            e["displacement_rms_mm"] = _rms(np.linalg.norm(u - (x_true - x0_true), axis=1)[both])
            e["true_displacement_mm"] = float(np.nanmedian(np.linalg.norm(
                x_true - x0_true, axis=1)[both])) if both.any() else float("nan")
            _strain_errors(e, st, material, both, tr)
        out["states"][st.name] = e
    return out


def _fraction(flags) -> float:
    return float(np.mean(flags)) if len(flags) else float("nan")


def _rigid_fit_rms(points, truth, ok) -> float:
    """RMS distance of ``points`` from ``truth`` after their best rigid fit (the calibration's
    frame error removed, its scale error kept), mm."""
    from panodic.surface.rigid import kabsch

    if ok.sum() < 3:
        return float("nan")
    m = kabsch(points[ok], truth[ok])
    moved = points[ok] @ np.asarray(m.R).T + np.asarray(m.t)
    return _rms(np.linalg.norm(moved - truth[ok], axis=1))


def _seen_by(material, material_other, tol_mm: float) -> np.ndarray:
    """Whether each material point (N, 2) is within ``tol_mm`` of a pixel the other camera sees
    on the sample."""
    from scipy.spatial import cKDTree

    m = np.asarray(material, float)
    other = np.asarray(material_other, float)
    other = other[np.all(np.isfinite(other), axis=1)]
    if not len(other):
        return np.zeros(len(m), bool)
    d, _ = cKDTree(other).query(np.where(np.isfinite(m), m, 1e12))
    return d <= tol_mm


def _strain_errors(e: dict, st, material, ok, truth_state) -> None:
    """Smoothed E_xx, E_yy (the plane's components) against the truth's in-plane E (material
    x, y = world x, y of the plate) at the valid points."""
    pf = st.point_fields
    if "smoothed_E_xx" not in pf:
        return
    good = ok & np.isfinite(pf["smoothed_E_xx"]) & np.isfinite(pf["smoothed_E_yy"])
    tops = material[:, 0] < 1000.0  # material u of the walls is offset (synth.relief)
    good &= tops
    if not good.any():
        return
    ts = truth_state.deformation.strain(material[good])
    for name, meas, true in (("E_xx", pf["smoothed_E_xx"][good], ts.E[:, 0, 0]),
                             ("E_yy", pf["smoothed_E_yy"][good], ts.E[:, 1, 1])):
        err = meas - true
        e[f"{name}_true_mean"] = float(np.mean(true))
        e[f"{name}_mean"] = float(np.mean(meas))
        e[f"{name}_rms_error"] = _rms(err)
        e[f"{name}_p95_error"] = float(np.percentile(np.abs(err), 95))
    e["strain_points"] = int(good.sum())


def format_stereo_summary(s: dict) -> str:
    """The evaluation as text lines."""
    lines = [f"speckled ROI (camera 1, whole subset on the sample): {s['speckled_roi_points']} "
             f"lattice points ({s['in_run_grid']} in the run's ROI, {s['seen_by_both']} seen by "
             f"camera 2 too); triangulated in every state: "
             f"{100 * s['triangulated_fraction']:.1f} % of all, "
             f"{100 * s['triangulated_fraction_of_both']:.1f} % of those both cameras see, "
             f"{100 * s['triangulated_fraction_away_from_edges']:.1f} % of those away from the "
             "depth edges",
             f"  lost: {s['lost_not_seen_by_camera_2']} not seen by camera 2, "
             f"{s['lost_near_edges']} within half a subset of a depth edge, "
             f"{s['lost_elsewhere']} elsewhere"]
    for name, e in s["states"].items():
        line = (f"{name}: {e['valid_points']} valid, point RMS {1000 * e['point_rms_mm']:.2f} um"
                f" ({1000 * e['shape_rms_mm']:.2f} um after a rigid fit; pred. SD "
                f"{1000 * e.get('position_sd_rms_mm', np.nan):.2f} um)")
        if "displacement_rms_mm" in e:
            line += (f", displacement error RMS {1000 * e['displacement_rms_mm']:.2f} um of "
                     f"{e['true_displacement_mm']:.3f} mm")
        if "E_xx_rms_error" in e:
            line += (f", E_xx {e['E_xx_mean']:+.5f} (true {e['E_xx_true_mean']:+.5f}, RMS error "
                     f"{e['E_xx_rms_error']:.5f}), E_yy {e['E_yy_mean']:+.5f} (true "
                     f"{e['E_yy_true_mean']:+.5f}, RMS error {e['E_yy_rms_error']:.5f})")
        lines.append(line)
    return "\n".join(lines)
