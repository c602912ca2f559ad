"""The multi-biprism four-camera 360° DIC pipeline, end to end on its digital twin (issue #8).

Stages (each stored under ``out_dir/stages/<name>.json`` as soon as it finishes, so an error in a
later stage, or an interrupted run, loses nothing already computed and a re-run resumes):

1. ``poses``   in-air poses of the four cameras from the prismatic dot target (calib.prism_target);
2. ``prism``   the speckled prism in air and in water: control points (X_air by stereo, MIM air ->
   water), the three refraction treatments (plain DLT in water, model-free warps, exact Snell),
   air-vs-water 3-D distance per treatment (single-camera stereo: the two halves of each camera,
   as the paper; all views in ``prism_air_water_all_views_mm``) and the bath self-check. The
   plain-DLT treatment is the paper's: one DLT per half-view from the dot target in water over
   its whole 80 mm height;
3. ``post``    the 12.7 mm post: one-axis nominal-radius cylinder fit of the 360° cloud per
   treatment, and the rigid translation (1.12 mm total) null-strain test;
4. ``tube``    the 15 mm latex tube inflated with an asymmetric bulge: E1 against the truth and the
   E1 with - without correction map. Strain everywhere is the smoothed strain over a
   ``gauge_mm`` window (per patch, bad tracks removed; pipelines.ring_measure.state_strain); the raw
   triangle strain is kept for the record;
5. ``sweep``   calibration depth vs test depth (model level);
6. ``air``     the four cameras in air, 90° apart, on the post: the usable angle (Fig. 3), always
   at the paper's pixels (3264 x 2448 px, 42 px subsets).

``run_biprism_demo(out_dir, scale=0.5, quick=False)`` runs them and returns the JSON summary.
``scale`` is the fraction of the paper's pixels per side (1.0 = 3264 x 2448 px, f = 8 mm); the
field of view, the speckle size in mm and the subset size in mm stay the paper's.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time
from dataclasses import asdict, dataclass

import numpy as np

from panodic._util import code_fingerprint
from panodic.calib.prism_target import prism_pose
from panodic.dic.settings import DICSettings
from panodic.errors import InputError, PanodicError
from panodic.io.atomic import atomic_path
from panodic.morph.mim import MorphSettings
from panodic.optics.views import CentralView
from panodic.pipelines.biprism_rays import fit_ray_treatments, moved_control_points
from panodic.pipelines.biprism_refraction import (
    RAY_TREATMENTS,
    TREATMENTS,
    air_water_control_points,
    control_errors,
    fit_treatments,
    snell_views,
    support_region,
)
from panodic.pipelines.ring_crops import crop_for_points, sample_crops, sample_outline
from panodic.pipelines.ring_measure import reconstruct_reference, state_strain, stats
from panodic.rigs import BiprismRig
from panodic.synth.deform import rigid_motion
from panodic.synth.samples import Pose
from panodic.synth.scenes import make_sample, make_states
from panodic.synth.targets import prism_target
from panodic.twin.biprism_table import PAPER
from panodic.twin.biprism_twin import perturbed_cameras, render_air, render_water
from panodic.twin.refraction_experiments import (
    check_bath,
    pairwise_control_errors,
    target_dlt_views,
)
from panodic.twin.ring_eval import cylinder_metrics

__all__ = ["BiprismDemoConfig", "run_biprism_demo", "PAPER"]

_FACE_NORMALS = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)


@dataclass(frozen=True)
class BiprismDemoConfig:
    """Settings of one demo run (paper values at ``scale`` = 1)."""

    scale: float = 0.5
    height_mm: float = 16.0  # axial extent of the samples imaged (crop)
    subset_size_mm: float = 1.9  # 42 px at full scale on the post (Fig. 3)
    step_mm: float = 0.5
    gauge_mm: float = 2.0  # smoothed-strain gauge length (4 grid steps)
    reverse_check_px: float | None = 0.1  # forward-backward check of the tracked subsets
    speckle_px: float = 4.0
    supersample: int = 2
    noise_sigma: float = 0.005
    translation_mm: float = 1.12
    #: stage offsets (mm) of the speckled prism's further positions in the filled bath (the
    #: model-free ray treatments); the method is given them with ``stage_reading_sd_mm`` errors
    prism_stage_mm: tuple = ((6.0, 0.0, 0.0), (0.0, 6.0, 0.0))
    stage_reading_sd_mm: float = 0.01
    #: how far the true camera poses are off the rig drawing (the nominal poses the dot matching
    #: starts from). The prism's dots are a periodic grid without a marked origin, so the nominal
    #: pose must put each dot within half the image dot spacing of its image (11.6 px on the
    #: diagonal cameras' slanted faces at 0.3 scale, a 5.2 px assignment radius): 0.5 mm and
    #: 0.1 deg put cam2 5.5 px off, where a half-pitch layout error and a pose error cannot be
    #: told apart, and its pose calibration fails (as it must) - 0.25 mm / 0.05 deg: 2-3 px
    pose_shift_mm: float = 0.25
    pose_angle_deg: float = 0.05
    seed: int = 0

    def rig(self) -> BiprismRig:
        return BiprismRig().scaled(self.scale)

    def subset_size_px(self, rig) -> int:
        s = int(round(self.subset_size_mm / rig.mm_per_px()))
        return max(11, s | 1)

    def step_px(self, rig) -> int:
        return max(2, int(round(self.step_mm / rig.mm_per_px())))


def _stage_path(out_dir, name):
    return pathlib.Path(out_dir) / "stages" / f"{name}.json"


def _load_stage(out_dir, name):
    p = _stage_path(out_dir, name)
    if p.is_file():
        try:
            return json.loads(p.read_text())
        except (OSError, ValueError):
            return None
    return None


def _save_stage(out_dir, name, data):
    with atomic_path(_stage_path(out_dir, name)) as tmp:
        pathlib.Path(tmp).write_text(json.dumps(data, indent=1, default=_json_default))


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return str(obj)


class _Context:
    """Everything the stages share within one run (in memory; the JSON stages are the record)."""

    def __init__(self, cfg: BiprismDemoConfig, log):
        self.cfg = cfg
        self.log = log
        self.rig = cfg.rig()
        self.nominal = self.rig.cameras()
        self.true_cameras = perturbed_cameras(self.nominal, shift_mm=cfg.pose_shift_mm,
                                              angle_deg=cfg.pose_angle_deg, seed=cfg.seed)
        self.bath = self.rig.bath()
        self.band = self.rig.edge_band_px
        self.subset = cfg.subset_size_px(self.rig)
        self.step = cfg.step_px(self.rig)
        self.mim = MorphSettings(dic=DICSettings(subset_size_px=self.subset, order=2,
                                                 reverse_check_px=0.1, zncc_min=0.9,
                                                 seed="none"))
        self.dic = DICSettings(subset_size_px=self.subset, step_px=self.step, order=2,
                               zncc_min=0.9, seed="auto", reverse_check_px=cfg.reverse_check_px)
        self.cameras = None  # calibrated
        self.models = None

    def state_strain(self, ref, ref_set, cur_set, axis_fit, treatments=("snell",)):
        return state_strain(ref, ref_set, cur_set, self.models, self.dic, axis_fit=axis_fit,
                            treatments=treatments, gauge_length_mm=self.cfg.gauge_mm)

    def crops(self, shape: str, size_mm: float, *, air: bool = False):
        """Water half-crops (and the air crops) of one sample, all of one size."""
        outline = sample_outline(shape, size_mm, self.cfg.height_mm)
        return sample_crops(self.true_cameras, self.bath, self.band, outline, 1.5 * self.subset,
                            air=air)

    def render_water(self, crops, obj, seed):
        c = self.cfg
        return render_water(self.true_cameras, self.bath, self.band, crops, obj,
                            supersample=c.supersample, noise_sigma=c.noise_sigma, seed=seed)


def _stage_poses(ctx: _Context) -> dict:
    tgt = prism_target(25.0, 80.0, pitch_mm=2.5, dot_diameter_mm=1.25)
    crops = crop_for_points([CentralView(c) for c in ctx.true_cameras],
                            sample_outline("prism", 12.5, ctx.cfg.height_mm), 20)
    air = render_air(ctx.true_cameras, crops, tgt, supersample=ctx.cfg.supersample,
                     noise_sigma=ctx.cfg.noise_sigma, seed=ctx.cfg.seed + 11)
    normals = _FACE_NORMALS[tgt.dot_faces()]
    dot_px = 1.6 * 1.25 / ctx.rig.mm_per_px()
    out, cams = {"cameras": []}, []
    for k, nominal in enumerate(ctx.nominal):
        pp = prism_pose(air.images[k], nominal, tgt.dot_points(), normals, pitch_mm=2.5,
                        dot_size_px=dot_px, offset_px=crops[k].offset_px)
        cams.append(pp.camera)
        true = ctx.true_cameras[k]
        out["cameras"].append({
            "name": nominal.name, "dots": int(len(pp.point_ids)), "rms_px": pp.rms_px,
            "dlt_rms_px": pp.dlt_rms_px, "iterations": pp.iterations,
            "centre_error_mm": float(np.linalg.norm(pp.camera.center - true.center)),
            "camera": pp.camera.to_dict()})
    ctx.cameras = cams
    return out


def _stage_prism(ctx: _Context) -> dict:
    cfg = ctx.cfg
    prism = make_sample(ctx.rig, "prism", speckle_px=cfg.speckle_px, seed=cfg.seed)
    wc, ac = ctx.crops("prism", 12.5, air=True)
    air = render_air(ctx.true_cameras, ac, prism, supersample=cfg.supersample,
                     noise_sigma=cfg.noise_sigma, seed=cfg.seed + 21)
    water = ctx.render_water(wc, prism, cfg.seed + 22)
    control = air_water_control_points(air, water, ctx.cameras, subset_size_px=ctx.subset,
                                       step_px=ctx.step, settings=ctx.mim,
                                       height_mm=cfg.height_mm)
    from panodic.pipelines.ring_recon import sample_roi

    rois = [sample_roi(im, ctx.subset) for im in water.images]
    models = fit_treatments(control, ctx.cameras, ctx.bath, ctx.band, water_rois=rois, crops=wc)
    miss, off = check_bath(control, models["snell"])
    rays, moved = _ray_treatments(ctx, prism, air, control, wc, rois)
    models.update(rays)
    # the paper's uncorrected model: plain DLT per half-view from the dot target in water, over
    # its whole 80 mm height (the DLT fitted on the control points themselves is kept apart)
    tgt = prism_target(25.0, 80.0, pitch_mm=2.5, dot_diameter_mm=1.25)
    exact = snell_views(ctx.true_cameras, ctx.bath, ctx.band)
    models["dlt_control"] = models["dlt"]
    models["dlt"] = target_dlt_views(exact, tgt.dot_points(), _FACE_NORMALS[tgt.dot_faces()],
                                     seed=cfg.seed + 23)
    ctx.models = models
    out = {"n_control_points": int(len(control.X_air)),
           "x_air_vs_truth_mm": stats(np.linalg.norm(control.X_air - control.truth, axis=1)),
           "bath_check": {"ray_miss_mm": miss, "offset_mm": off},
           "warp_fits": [{"dlt_rms_px": f.dlt_rms_px, "disparity_max_px": f.disparity_max_px,
                          "residual_rms_px": f.residual_rms_px} for f in models["warp_fits"]]}
    # the table's numbers: single-camera stereo (the two halves of each camera), as the paper
    out["prism_air_water_mm"] = {name: stats(pairwise_control_errors(control, models[name]))
                                 for name in (*TREATMENTS, *RAY_TREATMENTS)}
    out["prism_air_water_all_views_mm"] = {name: stats(control_errors(control, models[name]))
                                           for name in (*TREATMENTS, "dlt_control",
                                                        *RAY_TREATMENTS)}
    out["ray_fits"] = {m: [{"dlt_rms_px": f.dlt_rms_px, "residual_rms": f.residual_rms,
                            "depth_range_mm": f.depth_range_mm,
                            "inlier_fraction": float(f.inliers.mean())} for f in fits]
                       for m, fits in models["ray_fits"].items()}
    out["prism_positions"] = moved
    out["prism_air_water_mm"]["dlt_control_points"] = stats(
        pairwise_control_errors(control, models["dlt_control"]))
    return out


def _ray_treatments(ctx: _Context, prism, air, control, water_crops, water_rois):
    """The speckled prism moved by the stage (``cfg.prism_stage_mm``) and rendered in the filled
    bath; control points of every position; the model-free ray half-views fitted on them all.

    The method gets each offset as a stage reading with ``cfg.stage_reading_sd_mm`` error.
    Returns ``(models, positions)`` with the positions' record (offsets, matched points).
    """
    from panodic.pipelines.ring_recon import sample_roi

    cfg = ctx.cfg
    rng = np.random.default_rng(cfg.seed + 24)
    controls = [control]
    regions = [[support_region(r, c)] for r, c in zip(water_rois, water_crops, strict=True)]
    exact = snell_views(ctx.true_cameras, ctx.bath, ctx.band)
    record = []
    for i, offset in enumerate(cfg.prism_stage_mm):
        true = np.asarray(offset, float)
        reading = true + rng.normal(0.0, cfg.stage_reading_sd_mm, 3)
        outline = sample_outline("prism", 12.5, cfg.height_mm) + true
        crops = crop_for_points(exact, outline, 1.5 * ctx.subset, size=water_crops[0].size)
        moved = rigid_motion(prism, Pose(np.eye(3), true)).current
        water = ctx.render_water(crops, moved, cfg.seed + 25 + i)
        c = moved_control_points(control, air, water, reading, subset_size_px=ctx.subset,
                                 settings=ctx.mim)
        c = dataclasses.replace(c, truth=control.truth + true)  # the twin's truth: true offset
        controls.append(c)
        for j, im in enumerate(water.images):
            regions[j].append(support_region(sample_roi(im, ctx.subset), crops[j]))
        err = []  # the matches' error: water pixels against the exact images of the truth
        for j, v in enumerate(exact):
            q, okq = v.project(c.truth)
            e = np.linalg.norm(c.water_xy[j] - q, axis=1)[okq & c.water_valid[j]]
            err.append(float(np.median(e)) if len(e) else float("nan"))
        record.append({"true_mm": true.tolist(), "reading_mm": reading.tolist(),
                       "matched_per_view": c.water_valid.sum(axis=1).tolist(),
                       "water_px_error_median": err})
    models = fit_ray_treatments(controls, tuple(ctx.cameras[0].image_size),
                                regions=[np.vstack(r) for r in regions])
    return models, record


def _stage_post(ctx: _Context) -> dict:
    cfg = ctx.cfg
    post = make_sample(ctx.rig, "post", speckle_px=cfg.speckle_px, seed=cfg.seed + 1)
    crops, _ = ctx.crops("cylinder", 6.35 + 1.0)
    ref_set = ctx.render_water(crops, post, cfg.seed + 31)
    _require_half_views(ref_set.images, len(ctx.cameras))
    ref = reconstruct_reference(ref_set, ctx.models, subset_size_px=ctx.subset, step_px=ctx.step,
                                mim_settings=ctx.mim,
                                merge_radius_mm=0.5 * ctx.step * ctx.rig.mm_per_px())
    cyl = cylinder_metrics(ref, 6.35)
    shift = cfg.translation_mm / math.sqrt(3.0) * np.array([1.0, -1.0, 1.0])
    moved = rigid_motion(post, Pose(np.eye(3), shift)).current
    cur_set = ctx.render_water(crops, moved, cfg.seed + 32)
    st = ctx.state_strain(ref, ref_set, cur_set, cyl["snell"]["fit"])
    s = st["snell"]
    disp = np.linalg.norm(s["cur"] - s["ref"], axis=1)
    ts = s["strain"]
    ok = ts.valid
    truth_err = np.linalg.norm(ref.cloud.points - ref.truth, axis=1)
    out = {"n_points": int(len(ref.cloud.points)), "reference_s": ref.seconds,
           "points_vs_truth_mm": stats(truth_err),
           "ray_miss_mm": stats(ref.cloud.ray_mm),
           "seam_spread_mm": stats(ref.cloud.seam_mm[ref.cloud.n_merged > 1]),
           "post_radius_mm": {n: {"mean": c["mean"], "sd": c["sd"]} for n, c in cyl.items()},
           "post_axis_error_mm": {n: c["axis_error_mm"] for n, c in cyl.items()},
           "patch_offsets_mm": {n: c.get("patch_offsets_mm") for n, c in cyl.items()},
           "null_strain": {"imposed_mm": cfg.translation_mm,
                           "displacement_mean_mm": stats(disp)["mean"],
                           "displacement_sd_mm": stats(disp)["sd"],
                           "E1_mean": stats(ts.E1[ok])["mean"], "E1_sd": stats(ts.E1[ok])["sd"],
                           "trace_mean": stats(ts.trace[ok])["mean"],
                           "trace_sd": stats(ts.trace[ok])["sd"],
                           "n_points": int(ok.sum()), "n_outliers": st["n_outliers"],
                           "gauge_length_mm": cfg.gauge_mm},
           "seconds_per_state": st["seconds"],
           "state_split_s": {k: v for k, v in st.items() if k.endswith("_s")} |
           {"strain_s": s["strain_s"]}}
    return out


def _stage_tube(ctx: _Context, out_dir) -> dict:
    cfg = ctx.cfg
    tube = make_sample(ctx.rig, "tube", speckle_px=cfg.speckle_px, seed=cfg.seed + 2)
    states = make_states(tube, ("ref", "inflate"))
    crops, _ = ctx.crops("cylinder", 7.5 * 1.12 + 0.6)
    ref_set = ctx.render_water(crops, tube, cfg.seed + 41)
    _require_half_views(ref_set.images, len(ctx.cameras))
    ref = reconstruct_reference(ref_set, ctx.models, subset_size_px=ctx.subset, step_px=ctx.step,
                                mim_settings=ctx.mim,
                                merge_radius_mm=0.5 * ctx.step * ctx.rig.mm_per_px())
    cyl = cylinder_metrics(ref, 7.5)
    cur_set = ctx.render_water(crops, states[1].obj, cfg.seed + 42)
    st = ctx.state_strain(ref, ref_set, cur_set, cyl["snell"]["fit"],
                          treatments=("snell", "dlt", "warp"))
    truth = states[1].deformation.strain(ref.material).E1
    out = {"n_points": int(len(ref.cloud.points)), "n_tracked": st["n_tracked"],
           "n_outliers": st["n_outliers"], "gauge_length_mm": cfg.gauge_mm,
           "truth_E1": stats(truth)}
    for name in ("snell", "dlt", "warp"):
        e1 = st[name]["strain"].E1
        d = e1 - truth
        out[f"E1_{name}"] = stats(e1)
        out[f"E1_rms_error_{name}"] = float(np.sqrt(np.nanmean(d**2)))
        out[f"E1_error_{name}"] = stats(d)
        if "triangle_strain" in st[name]:  # raw triangles: for the record (noisy, biased)
            tri = st["triangles"]
            dt = st[name]["triangle_strain"].E1 - np.nanmean(truth[tri], axis=1)
            out[f"E1_rms_error_{name}_triangles"] = float(np.sqrt(np.nanmean(dt**2)))
    diff = st["snell"]["strain"].E1 - st["dlt"]["strain"].E1
    out["E1_with_minus_without"] = stats(diff)
    out["tube_E1_rms"] = out["E1_rms_error_snell"]
    pts = ref.cloud.points
    path = pathlib.Path(out_dir) / "tube_E1_map.npz"
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, points=pts, E1_snell=st["snell"]["strain"].E1,
                     E1_dlt=st["dlt"]["strain"].E1, E1_warp=st["warp"]["strain"].E1,
                     E1_truth=truth, with_minus_without=diff)
    out["map_file"] = path.name
    _plot_map(pathlib.Path(out_dir) / "tube_E1_map.png", pts, diff)
    return out


def _plot_map(path, centroid, values):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - matplotlib is a declared dependency
        return
    psi = np.degrees(np.arctan2(centroid[:, 1], centroid[:, 0]))
    fig, ax = plt.subplots(figsize=(8, 3))
    lim = float(np.nanpercentile(np.abs(values), 98)) or 1e-3
    sc = ax.scatter(psi, centroid[:, 2], c=values, s=4, cmap="RdBu_r", vmin=-lim, vmax=lim)
    ax.set_xlabel("azimuth (deg)")
    ax.set_ylabel("z (mm)")
    ax.set_title("latex tube: E1 with (Snell) - without (plain DLT) correction")
    fig.colorbar(sc, ax=ax)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_biprism_demo(out_dir, scale: float = 0.5, quick: bool = False, *, log=print,
                     config: BiprismDemoConfig | None = None, stages=None) -> dict:
    """Render the digital-twin experiments, run the pipeline and return the JSON summary.

    ``quick`` = reduced pixels (scale 0.3) and axial extent for smoke runs. Finished stages are
    re-used from ``out_dir/stages``; a failing stage is recorded with its message and the summary
    keeps every other result.
    """
    cfg = config or BiprismDemoConfig(scale=0.3 if quick else scale,
                                      height_mm=10.0 if quick else 16.0)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg_file = out_dir / "stages" / "config.json"
    # stages made with other settings or by another version of the code are recomputed
    stamp = {**asdict(cfg), "code": code_fingerprint()}
    if cfg_file.is_file() and json.loads(cfg_file.read_text()) != stamp:
        for p in (out_dir / "stages").glob("*.json"):
            p.unlink()
    with atomic_path(cfg_file) as tmp:
        pathlib.Path(tmp).write_text(json.dumps(stamp))
    ctx = _Context(cfg, log or (lambda m: None))
    wanted = stages or ("poses", "prism", "post", "tube", "sweep", "air")
    results, errors, timing = {}, {}, {}
    # poses and prism rebuild in-memory models when later stages need them
    order = ["poses", "prism", "post", "tube", "sweep", "air"]
    needs_models = any(s in wanted for s in ("post", "tube"))
    for name in order:
        if name not in wanted and not (needs_models and name in ("poses", "prism")):
            continue
        cached = _load_stage(out_dir, name)
        in_memory_needed = name in ("poses", "prism") and needs_models
        if cached is not None and not in_memory_needed:
            results[name] = cached
            continue
        if name in ("post", "tube") and ctx.models is None:
            errors[name] = "skipped: the calibration (poses / prism stage) did not finish"
            continue
        t0 = time.perf_counter()
        ctx.log(f"[biprism] stage {name} ...")
        try:
            if name == "poses":
                res = _stage_poses(ctx)
            elif name == "prism":
                res = _stage_prism(ctx)
            elif name == "post":
                res = _stage_post(ctx)
            elif name == "tube":
                res = _stage_tube(ctx, out_dir)
            elif name == "sweep":
                from panodic.twin.biprism_sweep import depth_sweep

                res = depth_sweep(ctx.rig, ctx.cameras or ctx.true_cameras, ctx.true_cameras,
                                  ctx.bath)
            else:
                from panodic.twin.usable_angle import usable_angle_demo

                # the paper's pixels (42 px subsets, second order): cheap, so at any demo scale
                res = usable_angle_demo(scale=1.0, seed=cfg.seed)
        except PanodicError as exc:
            errors[name] = f"{type(exc).__name__}: {exc}"
            ctx.log(f"[biprism] stage {name} failed: {errors[name]}")
            continue
        timing[name] = time.perf_counter() - t0
        res["seconds"] = timing[name]
        _save_stage(out_dir, name, res)
        results[name] = res
        ctx.log(f"[biprism] stage {name} done in {timing[name]:.1f} s")
    summary = _summary(cfg, ctx, results, errors)
    with atomic_path(out_dir / "summary.json") as tmp:
        pathlib.Path(tmp).write_text(json.dumps(summary, indent=1, default=_json_default))
    return summary


def _summary(cfg, ctx, results, errors) -> dict:
    nan = float("nan")
    empty = {"mean": nan, "sd": nan}
    prism = results.get("prism", {})
    post = results.get("post", {})
    tube = results.get("tube", {})
    pa = prism.get("prism_air_water_mm", {})
    pr = post.get("post_radius_mm", {})
    return {
        "format": "panodic-biprism-demo", "version": 1,
        "settings": {**asdict(cfg), "image_size_px": list(ctx.rig.lens.image_size),
                     "subset_size_px": ctx.subset, "step_px": ctx.step,
                     "mm_per_px": ctx.rig.mm_per_px()},
        "prism_air_water_mm": {n: {k: pa.get(n, empty)[k] for k in ("mean", "sd")}
                               for n in (*TREATMENTS, *RAY_TREATMENTS)},
        "post_radius_mm": {n: pr.get(n, empty) for n in (*TREATMENTS, *RAY_TREATMENTS)},
        "post_axis_error_mm": post.get("post_axis_error_mm", {}).get("snell", nan),
        "post_axis_error_by_treatment_mm": post.get("post_axis_error_mm", {}),
        "null_strain": post.get("null_strain", {}),
        "tube_E1_rms": tube.get("tube_E1_rms", nan),
        "tube_E1_with_minus_without": tube.get("E1_with_minus_without", empty),
        "tube": tube,
        "depth_sweep": results.get("sweep", {}),
        "usable_angle_in_air_deg": results.get("air", {}).get("usable_angle_deg", nan),
        "in_air": results.get("air", {}),
        "seconds_per_state": post.get("seconds_per_state", nan),
        "state_split_s": post.get("state_split_s", {}),
        "poses": results.get("poses", {}),
        "prism": prism,
        "post": post,
        "paper": PAPER,
        "errors": errors,
    }


def _require_half_views(images, n_cameras: int):
    """Raise InputError naming the missing half-view (None entry or wrong count)."""
    if len(images) != 2 * n_cameras:
        raise InputError(f"{len(images)} half-images for {n_cameras} cameras (need "
                         f"{2 * n_cameras}: left and right half of every camera)")
    for j, im in enumerate(images):
        if im is None:
            raise InputError(f"half-view {j} (camera {j // 2 + 1}, "
                             f"{'left' if j % 2 == 0 else 'right'}) is missing")


