"""Synthetic data sets: images per camera and state, calibration images, ground truth.

Layout written by :func:`write_dataset` under ``out_dir``::

    twin.json                        what the twin rendered (its record, not read by the
                                     measurement: a data set's rig is described in its
                                     panodic.toml): the rig's parameters and cameras (as the
                                     sensors see them), sample, states, render settings,
                                     calibration sets, file list, units
    images/<state>/cam<k>.tif        sample images (uint8 / uint16); object_id 0 = the sample,
                                     1 = the rig's fixtures (pDIC: the cone's dot band)
    calibration/<target>_<medium>/cam<k>[_pose<j>].tif    (medium: air | water | empty; the
                                     pose of a board posed for one camera, or of one seen by
                                     every camera at once: stereo)
    ground_truth.h5                  /states/<state>/cam<k>/{points, material, object_id, view_id}
                                     /states/<state>/deformation/{material, X, x, u, E, E1, E2}
                                     /calibration/<target>_<medium>/{features_world,
                                         cam<k>[_pose<j>]/{xy (V,M,2), visible (V,M)}}  (true
                                         feature pixels per view of the camera; speckle_prism_*:
                                         per-pixel points, material, object_id, view_id)
                                     /as_built attrs "bath" (biprism: the JSON of the bath the
                                         images were rendered through; twin.json and the
                                         configuration keep the nominal bath, as the user
                                         knows it)

Images are written with tifffile directly (this layer sits below ``panodic.io``).
"""

from __future__ import annotations

import json
import pathlib
import time
from dataclasses import dataclass

import h5py
import numpy as np
import tifffile

from panodic.errors import InputError
from panodic.synth.fastcam import fast
from panodic.synth.render import Defocus, Scene, render
from panodic.synth.scenes import (
    SampleState,
    calibration_targets,
    make_sample,
    make_states,
    rig_fixtures,
    scene_of,
)

_GRID = (24, 48)  # material grid of the deformation ground truth (u, v)
#: The twin's record of a data set (what it rendered; the measurement never reads it).
TWIN_RECORD = "twin.json"


@dataclass(frozen=True)
class DatasetSummary:
    out_dir: pathlib.Path
    n_images: int
    seconds: float
    files: tuple[str, ...]


def sample_views(rig) -> list[tuple]:
    """Per camera, the views a sample image is rendered through (biprism: the as-built bath)."""
    return scene_of(rig).sample_views(rig, fast)


def calibration_views(rig, medium: str) -> list[tuple]:
    """Per camera, the views of a calibration image in ``medium`` ("air" / "water" / "empty":
    the biprism bath raised but not filled); the biprism bath as built."""
    if medium not in ("air", "water", "empty"):
        raise InputError(f"calibration medium must be air, water or empty; got {medium!r}")
    return scene_of(rig).calibration_views(rig, medium, fast)


def focus_model(rig, view) -> Defocus:
    """Thin-lens defocus of ``view``'s camera focused at the sample axis (unfolded path length)."""
    lens = rig.lens
    return Defocus(lens.focal_length_mm, lens.f_number, scene_of(rig).focus_distance_mm(rig),
                   lens.pixel_pitch_mm, tuple(float(v) for v in view.center))


def _project_features(views, pts, objects):
    """True pixels of world features in each view, and whether each is seen there: inside the
    image and not occluded (the ray traced back from its pixel first hits the scene at the
    feature itself, within 1e-6 mm). Returns ``xy (V, M, 2)`` (NaN: not seen), ``visible (V, M)``.
    """
    xy = np.full((len(views), len(pts), 2), np.nan)
    visible = np.zeros((len(views), len(pts)), bool)
    if not len(pts):
        return xy, visible
    for k, v in enumerate(views):
        p, ok = v.project(pts)
        w, h = v.image_size
        ok &= (p[:, 0] >= 0) & (p[:, 0] <= w - 1) & (p[:, 1] >= 0) & (p[:, 1] <= h - 1)
        if not ok.any():
            continue
        idx = np.flatnonzero(ok)
        rays = v.rays(p[idx])
        best = np.full(len(idx), np.inf)
        first = np.full((len(idx), 3), np.nan)
        for obj in objects:
            hit = obj.intersect(rays.origins, rays.directions, rays.valid)
            closer = hit.valid & (hit.distance < best)
            best = np.where(closer, hit.distance, best)
            first[closer] = hit.points[closer]
        seen = np.linalg.norm(first - pts[idx], axis=1) < 1e-6
        xy[k, idx[seen]] = p[idx[seen]]
        visible[k, idx[seen]] = True
    return xy, visible


def _deformation_truth(group, state, reference):
    grid = getattr(reference, "material_grid", None)  # a sample that says where its truth lies
    if grid is not None:
        m = grid(_GRID[1], _GRID[0])
    elif hasattr(reference, "shape"):
        r = reference.shape.radius_mm
        z0, z1 = reference.shape.z_range_mm
        u = np.linspace(-np.pi * r, np.pi * r, _GRID[0], endpoint=False)
        v = np.linspace(z0, z1, _GRID[1] + 2)[1:-1]
    else:
        u = np.linspace(0, reference.perimeter_mm, _GRID[0], endpoint=False) + 0.5
        v = np.linspace(-0.5 * reference.length_mm, 0.5 * reference.length_mm, _GRID[1] + 2)[1:-1]
    if grid is None:
        uu, vv = np.meshgrid(u, v)
        m = np.column_stack([uu.ravel(), vv.ravel()])
    d = state.deformation
    strain = d.strain(m)
    g = group.create_group("deformation")
    g["material"] = m
    g["X"] = d.reference.point_at(m)
    g["x"] = d.current.point_at(m)
    g["u"] = d.displacement(m)
    g["E"] = strain.E
    g["E1"] = strain.E1
    g["E2"] = strain.E2
    g.attrs["frame"] = "E in the reference tangent frame (e1 = material u / circumferential)"


def _save_truth(group, res):
    opts = {"compression": "gzip", "compression_opts": 4}
    group.create_dataset("points", data=res.points.astype(np.float64), **opts)
    group.create_dataset("material", data=res.material.astype(np.float64), **opts)
    group.create_dataset("object_id", data=res.object_id, **opts)
    group.create_dataset("view_id", data=res.view_id, **opts)


#: Reading error (mm, SD per axis) of the twin's translation stage: a micrometer stage's 10 µm.
STAGE_READING_SD_MM = 0.01


def write_dataset(rig, out_dir, *, sample: str | None = None, states=("ref", "inflate"),
                  supersample: int = 2, noise_sigma: float = 0.005, bit_depth: int = 8,
                  speckle_px: float = 4.0, seed: int = 0, calibration: bool = True,
                  n_board_poses: int = 5, defocus: bool = False, blur_sigma_px: float = 0.0,
                  texture: str = "isotropic", prism_stage_mm=(),
                  progress=None) -> DatasetSummary:
    """Render and write a complete synthetic data set for ``rig`` (see the module docstring).

    ``sample``: a sample name of ``rig`` (:data:`panodic.synth.scenes.SAMPLES`) or a sample
    object; ``states``: state names (:data:`panodic.synth.scenes.STATES`) or prepared
    :class:`~panodic.synth.scenes.SampleState` objects of that sample.
    ``texture``: the sample's speckle (``synth.scenes.CONE_TEXTURES``; "prestretched" is a
    non-physical convenience of the conical rig).

    ``defocus``: thin-lens depth-of-field blur with the rig lens' f-number, focused on the sample
    axis (see :func:`focus_model`); ``blur_sigma_px``: extra Gaussian MTF blur of every image.

    ``prism_stage_mm``: (dx, dy, dz) mm per further position of the speckled prism, imaged in the
    filled bath (biprism: the rays / depth_warp calibration). twin.json's calibration entry of
    each gives the true ``stage_mm`` and the ``stage_reading_mm`` a lab's stage would show (the
    truth plus a reading error of :data:`STAGE_READING_SD_MM` per axis).
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    rng = np.random.default_rng(seed)
    # a sample object and prepared SampleStates (twin experiments) are used as given
    reference = sample if hasattr(sample, "point_at") else make_sample(
        rig, sample, speckle_px=speckle_px, seed=seed, texture=texture)
    rig.check_sample(reference.bounding_points(), reference.name)
    state_list = (list(states) if states and all(isinstance(s, SampleState) for s in states)
                  else make_states(reference, states, rig))
    for st in state_list[1:]:
        rig.check_sample(st.obj.bounding_points(), f"{reference.name} ({st.name})")
    # the calibration targets before any rendering (a wrong request fails first)
    targets = (calibration_targets(rig, n_poses=n_board_poses, speckle_px=speckle_px, seed=seed,
                                   prism_stage_mm=prism_stage_mm) if calibration else [])
    views = sample_views(rig)
    fixtures = rig_fixtures(rig)
    files = []
    with h5py.File(out / "ground_truth.h5", "w") as h5:
        h5.attrs["units"] = "mm, px; points in the rig world frame"
        built = scene_of(rig).as_built(rig)
        if built:  # what the images were rendered through, where it differs from the nominal rig
            g_built = h5.create_group("as_built")
            for key, text in built.items():
                g_built.attrs[key] = text
        for st in state_list:
            (out / "images" / st.name).mkdir(parents=True, exist_ok=True)
            g_state = h5.create_group(f"states/{st.name}")
            for k, vs in enumerate(views):
                res = render(vs, Scene((st.obj, *fixtures)), supersample=supersample,
                             noise_sigma=noise_sigma, bit_depth=bit_depth, rng=rng,
                             exclusive_views=rig.views_exclusive, blur_sigma_px=blur_sigma_px,
                             defocus=focus_model(rig, vs[0]) if defocus else None)
                rel = f"images/{st.name}/cam{k + 1}.tif"
                tifffile.imwrite(out / rel, res.image)
                files.append(rel)
                _save_truth(g_state.create_group(f"cam{k + 1}"), res)
                say(f"{rel}: {int((res.object_id == 0).sum())} sample pixels")
            _deformation_truth(g_state, st, reference)
        cal_meta = []
        if calibration:
            reading_rng = np.random.default_rng(seed + 7919)  # (the images' noise unchanged)
            for tgt in targets:
                key = f"{tgt.name}_{tgt.medium}"
                folder = out / "calibration" / key
                folder.mkdir(parents=True, exist_ok=True)
                g = h5.require_group(f"calibration/{key}")
                if "features_world" not in g:
                    g["features_world"] = tgt.features_world.reshape(-1, 3)
                cams = range(rig.n_cameras) if tgt.camera is None else [tgt.camera]
                cviews = calibration_views(rig, tgt.medium)
                for k in cams:
                    posed = tgt.camera is not None or tgt.posed
                    stem = f"cam{k + 1}" + (f"_pose{tgt.pose_index}" if posed else "")
                    res = render(cviews[k], Scene(tgt.objects, background=0.05),
                                 supersample=supersample, noise_sigma=noise_sigma,
                                 bit_depth=bit_depth, rng=rng,
                                 exclusive_views=rig.views_exclusive)
                    rel = f"calibration/{key}/{stem}.tif"
                    tifffile.imwrite(out / rel, res.image)
                    files.append(rel)
                    xy, vis = _project_features(cviews[k], tgt.features_world, tgt.objects)
                    gg = g.create_group(stem)
                    gg["xy"] = xy
                    gg["visible"] = vis
                    if not len(tgt.features_world):  # speckled targets: per-pixel truth
                        _save_truth(gg, res)
                    say(f"{rel}: {vis.sum(axis=1).tolist()} features seen per view")
                meta = {"target": tgt.name, "medium": tgt.medium, "folder": key,
                        "camera": tgt.camera, "pose": tgt.pose_index,
                        "n_features": int(len(tgt.features_world))}
                if tgt.stage_mm is not None:
                    true = np.asarray(tgt.stage_mm, float)
                    meta["stage_mm"] = true.tolist()
                    meta["stage_reading_mm"] = (
                        true + reading_rng.normal(0.0, STAGE_READING_SD_MM, 3)).tolist()
                if tgt.name == "checkerboard":  # square side and inner corners (intrinsics)
                    f = np.asarray(tgt.features_world).reshape(-1, 3)
                    meta["square_mm"] = float(np.linalg.norm(f[1] - f[0]))
                    meta["inner_corners"] = _inner_corners(f)
                cal_meta.append(meta)
    desc = {
        "format": "panodic-synth-dataset", "version": 1,
        "units": {"length": "mm", "image": "px"},
        "rig": scene_of(rig).described(rig).to_dict(),
        "sample": {"name": reference.name, "type": type(reference).__name__,
                   "speckle_px": speckle_px, "seed": seed,
                   "texture": None if hasattr(sample, "point_at") else texture},
        "states": [s.name for s in state_list],
        "render": {"supersample": supersample, "noise_sigma": noise_sigma,
                   "bit_depth": bit_depth, "defocus": bool(defocus),
                   "blur_sigma_px": blur_sigma_px,
                   "bath_as_built": getattr(rig, "bath_error", None) is not None},
        "calibration": cal_meta,
        "files": files,
        "ground_truth": "ground_truth.h5",
    }
    (out / TWIN_RECORD).write_text(json.dumps(desc, indent=1, default=_json_default))
    return DatasetSummary(out, len(files), time.perf_counter() - t0, tuple(files))


def _inner_corners(corners) -> list[int]:
    """(columns, rows) of a checkerboard's inner corners listed row by row (OpenCV order)."""
    f = np.asarray(corners, float)
    step = np.linalg.norm(f[1] - f[0])
    jumps = np.flatnonzero(np.linalg.norm(np.diff(f, axis=0), axis=1) > 1.5 * step)
    cols = int(jumps[0] + 1) if len(jumps) else len(f)
    return [cols, len(f) // cols]


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    raise InputError(f"cannot write {type(obj).__name__} to {TWIN_RECORD}")


def load_description(out_dir) -> dict:
    """The twin.json of a data set written by :func:`write_dataset` (with the rig object rebuilt
    under ``"rig_object"``)."""
    from panodic.rigs import rig_from_dict

    path = pathlib.Path(out_dir) / TWIN_RECORD
    if not path.is_file():
        raise InputError(f"{path} not found: is {out_dir} a data set written by 'panodic synth'?")
    desc = json.loads(path.read_text())
    if desc.get("format") != "panodic-synth-dataset":
        raise InputError(f"{path} is not a panodic synth data set description")
    desc["rig_object"] = rig_from_dict(desc["rig"])
    return desc


def load_as_built_bath(out_dir):
    """The bath a biprism data set was rendered through (``ground_truth.h5`` /as_built), a
    ``SquareBath``; the nominal one of twin.json for data sets written before it was stored."""
    from panodic.optics.biprism import SquareBath

    path = pathlib.Path(out_dir) / "ground_truth.h5"
    with h5py.File(path, "r") as h5:
        text = h5["as_built"].attrs["bath"] if "as_built" in h5 else None
    if text is None:
        rig = load_description(out_dir)["rig_object"]
        if not hasattr(rig, "bath"):
            raise InputError(f"{out_dir} is a {rig.kind} data set: no bath")
        return rig.bath()
    return SquareBath.from_dict(json.loads(text))


def load_truth(out_dir, state: str, camera: int) -> dict:
    """Per-pixel ground truth of camera ``camera`` (1-based) in ``state``, plus the state's
    deformation truth: ``{"points", "material", "object_id", "view_id", "deformation": {...}}``."""
    path = pathlib.Path(out_dir) / "ground_truth.h5"
    with h5py.File(path, "r") as h5:
        key = f"states/{state}"
        if key not in h5:
            raise InputError(f"state {state!r} not in {path}; it has {sorted(h5['states'])}")
        g = h5[key]
        if f"cam{camera}" not in g:
            raise InputError(f"camera {camera} not in {path} (cameras are numbered from 1)")
        out = {k: g[f"cam{camera}/{k}"][...] for k in ("points", "material", "object_id",
                                                       "view_id")}
        out["deformation"] = {k: v[...] for k, v in g["deformation"].items()}
    return out
