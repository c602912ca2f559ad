"""`panodic run` on a small conical digital twin: calibration file round trip, cache, resume.

The data set is ``panodic synth conical`` at 0.12 x the sensor (392 x 294 px, no supersampling:
the fast test only needs the pipeline's bookkeeping to be exact; accuracy against ground truth
is checked by the conical demo test).
"""

import json
import os
import shutil

import h5py
import numpy as np
import pytest

from panodic.errors import ConfigError
from panodic.io.calibration_files import RigCalibration, load_rig_calibration, save_rig_calibration
from panodic.io.config import load_config
from panodic.pipelines.run import run_config

SCALE = 0.12
#: the configuration's keys for this test: a coarser field than the scaled defaults
TUNED = {"step_px": "1", "control_points": "[8, 16]", "formats": '["hdf5"]', "report": "false"}


def make_conical_dataset(out, states=("ref", "inflate"), scale=SCALE):
    """A small conical twin data set with its panodic.toml; returns the config path."""
    from panodic.rigs import ConicalRig
    from panodic.synth.dataset import write_dataset
    from panodic.twin.dataset_config import write_dataset_config

    rig = ConicalRig().scaled(scale)
    write_dataset(rig, out, states=states, n_board_poses=0, supersample=1)
    return write_dataset_config(rig, out, list(states), (0.5, 3.4, 10.6), overrides=TUNED)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_conical_dataset(tmp_path_factory.mktemp("conical_twin"))


def _calibrate(cfg_path, exact=False):
    from panodic.io.config import load_rig
    from panodic.pipelines.conical_io import calibrate_cameras

    cfg = load_config(cfg_path)
    paths = [str(cfg.resolve(f"calibration/cone_dots_water/cam{k}.tif")) for k in range(1, 5)]
    return cfg, paths, calibrate_cameras(paths, load_rig(cfg), exact=exact)


def test_calibration_file_round_trip(dataset, tmp_path):
    # every view of the pipeline projects the same pixels after save + load (both models)
    from panodic.pipelines.run_conical import cone_calibrations, cone_rig_calibration

    cfg, _, cals = _calibrate(dataset, exact=True)
    names = ["cam1", "cam2", "cam3", "cam4"]
    save_rig_calibration(tmp_path / "c.json", cone_rig_calibration(cals, names, "exact"))
    back = cone_calibrations(load_rig_calibration(tmp_path / "c.json"), names)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.6, 0.6, (50, 2)), rng.uniform(4, 10, 50)])
    for a, b in zip(cals, back, strict=True):
        assert (a.index, a.flipped, a.n_dots) == (b.index, b.flipped, b.n_dots)
        assert b.rms_px == a.rms_px and b.exact_rms_px == a.exact_rms_px
        for model in ("dlt", "exact"):
            xa, oka = a.view(model).project(pts)
            xb, okb = b.view(model).project(pts)
            assert np.array_equal(oka, okb)
            assert np.allclose(xa[oka], xb[okb], atol=1e-9, rtol=0)  # JSON floats round-trip


def test_run_from_the_calibration_file_equals_the_in_memory_pipeline(dataset):
    from panodic.pipelines.run_conical import conical_settings
    from panodic.twin.conical_memory import run_conical

    summary = run_config(dataset, progress=False)
    assert summary["calibration_source"] == "new"
    out = load_config(dataset).resolve("panodic-output")
    assert (out / "calibration.json").is_file()
    # the same images and settings through the pipeline with the in-memory calibrations
    cfg, _, cals = _calibrate(dataset)
    ref = [str(cfg.image_path(f"cam{k}", "ref")) for k in range(1, 5)]
    s = conical_settings(cfg, 392)
    mem = run_conical({"ref": ref}, cals, settings=s).states["ref"]
    with h5py.File(out / "results.h5") as h5:
        name = {h5["states"][g].attrs["name"]: g for g in h5["states"]}
        pts = h5[f"states/{name['ref']}/points"][()]
        valid = h5[f"states/{name['ref']}/valid"][()]
        inflated_valid = h5[f"states/{name['inflate']}/valid"][()]
    assert np.array_equal(valid, mem.valid) and valid.sum() > 300
    assert np.allclose(pts[valid], mem.points[valid], atol=1e-9, rtol=0)
    assert inflated_valid.sum() > 0.8 * valid.sum()  # the inflated state is measurable
    # the inflation is measured: mean circumferential stretch > 1 (truth lambda_theta = 1.10)
    assert 0.05 < summary["E1_mean"]["inflate"] < 0.2


def test_the_runner_carries_the_reference_features_and_they_change_nothing(dataset):
    # the chart, its maps, the grid and the reference chart's SIFT features are made once in
    # __init__ and pickled with the runner (uint8 descriptors); a state measured by the shipped
    # runner equals matches that detect the reference chart's features again: exactly
    import pickle

    from panodic.morph.guided import match_guided
    from panodic.morph.mim import ReferenceFeatures
    from panodic.pipelines.conical import normalised_images
    from panodic.pipelines.conical_chart import _periodic, chart_images, chart_settings
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration

    cfg, _, cals = _calibrate(dataset)
    runner = ConicalRunner(cfg, cone_rig_calibration(cals, list(cfg["images"]["cameras"])))
    grid = runner.grid
    assert isinstance(grid.features, ReferenceFeatures) and len(grid.features) > 50
    shipped = pickle.loads(pickle.dumps(runner))
    got = shipped.measure("inflate")
    s, cs = runner.settings, runner.calibrations
    imgs = normalised_images(runner._images("inflate"), cs, "inflate")
    morph = _periodic(chart_settings(s), grid.chart)
    for k, ch in chart_images(imgs, grid).items():
        plain = match_guided(grid.reference, ch.values, grid.cr, roi=grid.roi,
                             roi_target=ch.valid, settings=morph, rounds=s.mim_iterations)
        xy, seen = grid.maps[k](grid.chart.wrap_cols(plain.xy_target[:, 0]),
                                plain.xy_target[:, 1])
        assert np.array_equal(got.data["xy_per_camera"][k], xy, equal_nan=True)
        assert np.array_equal(got.data["matched_per_camera"][k], plain.valid & seen)


def test_cached_calibration_is_reused_and_renewed_when_its_inputs_change(dataset):
    out = load_config(dataset).resolve("panodic-output")
    run_config(dataset, progress=False)  # finished states and calibration exist after this
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")}
    again = run_config(dataset, progress=False)
    assert again["calibration_source"] == "cached"
    assert {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")} == stamps
    # a calibration image touched (new mtime, same bytes): nothing changes
    img = dataset.parent / "calibration" / "cone_dots_water" / "cam2.tif"
    st = img.stat()
    os.utime(img, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    assert run_config(dataset, progress=False)["calibration_source"] == "cached"
    # the same pixels written again with other bytes (a tag): recalibrated; the same cameras
    # come out, so the states are kept
    import tifffile

    original = img.read_bytes()
    tifffile.imwrite(img, tifffile.imread(img), description="re-exported")
    try:
        renewed = run_config(dataset, progress=False)
    finally:
        img.write_bytes(original)
    assert renewed["calibration_source"] == "new" and renewed["measured"] == []
    assert {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")} == stamps
    cal = json.loads((out / "calibration.json").read_text())
    assert cal["refraction"]["model"] == "cone-mirror" and len(cal["report"]["inputs_sha256"]) == 64


def test_a_calibration_file_of_another_rig_is_refused(dataset, tmp_path):
    from panodic.camera import Camera

    cam = Camera(np.diag([500.0, 500.0, 1.0]), None, np.eye(3), [0, 0, 100.0], (392, 294), "cam1")
    save_rig_calibration(tmp_path / "stereo.json", RigCalibration({"cam1": cam}))
    cfg = dataset.parent / "other_cal.toml"
    cfg.write_text(
        dataset.read_text().replace('file = ""', f'file = "{tmp_path / "stereo.json"}"', 1)
    )
    with pytest.raises(ConfigError, match="stereo.json.*not a conical-rig calibration"):
        run_config(cfg, progress=False)


def test_the_calibration_file_is_used_as_given_and_keeps_finished_states(dataset):
    out = load_config(dataset).resolve("panodic-output")
    run_config(dataset, progress=False)
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")}
    shutil.copy(out / "calibration.json", dataset.parent / "saved_cal.json")
    cfg = dataset.parent / "with_file.toml"
    cfg.write_text(dataset.read_text().replace('file = ""', 'file = "saved_cal.json"', 1))
    summary = run_config(cfg, progress=False)
    assert summary["calibration_source"] == "file"
    assert summary["calibration"] == str(dataset.parent / "saved_cal.json")
    # the same cameras as the states were measured with: nothing is measured again
    assert {p.name: p.stat().st_mtime_ns for p in (out / "states").glob("*.npz")} == stamps


def test_changed_options_or_calibration_invalidate_finished_states(dataset, tmp_path):
    from panodic.io.config import validate
    from panodic.pipelines.run import run_key

    cfg = load_config(dataset)
    cal = load_rig_calibration(cfg.resolve("panodic-output") / "calibration.json")
    key = run_key(cfg, cal)
    import tomllib

    data = tomllib.loads(dataset.read_text())
    data["output"]["formats"] = ["csv"]
    data["images"]["states"] = ["ref"]
    assert run_key(validate(data, cfg.path), cal) == key  # outputs and state list do not count
    data["dic"]["step_px"] = 5
    assert run_key(validate(data, cfg.path), cal) != key
    moved = RigCalibration({**cal.cameras}, {**cal.refraction, "n_liquid": 1.34}, cal.world_frame)
    assert run_key(cfg, moved) != key
    # a repainted ROI mask (same configuration text) re-measures the states
    from panodic.io.config import validate as _validate

    masks = tmp_path / "masks"
    masks.mkdir()
    (masks / "cam1.png").write_bytes(b"first")
    data = tomllib.loads(dataset.read_text())
    data["roi"]["mask_pattern"] = str(masks / "{camera}.png")
    masked = _validate(data, cfg.path)
    k1 = run_key(masked, cal)
    assert k1 != key and run_key(masked, cal) == k1
    (masks / "cam1.png").write_bytes(b"repainted")
    assert run_key(masked, cal) != k1


@pytest.mark.slow
def test_two_dask_workers_give_the_local_points(dataset, tmp_path):
    # the runner (calibration, views, grid) is pickled to the workers; Dask workers run BLAS
    # single-threaded, so the linear solves round differently: equal to 1e-9 mm (2e-12 seen)
    out = load_config(dataset).resolve("panodic-output")
    local = run_config(dataset, progress=False)
    cfg = dataset.parent / "dask.toml"
    cfg.write_text(dataset.read_text().replace('directory = "panodic-output"',
                                               f'directory = "{tmp_path / "dask"}"'))
    dist = run_config(cfg, workers=2, progress=False)
    assert dist["valid_points"] == local["valid_points"]
    with h5py.File(out / "results.h5") as a, h5py.File(tmp_path / "dask" / "results.h5") as b:
        for k in a["states"]:
            pa, pb = a[f"states/{k}/points"][()], b[f"states/{k}/points"][()]
            assert np.allclose(pa, pb, atol=1e-9, rtol=0, equal_nan=True)


@pytest.mark.slow
def test_a_run_killed_during_a_state_resumes_to_the_uninterrupted_results(dataset, tmp_path):
    import signal
    import subprocess
    import sys
    import textwrap

    clean_dir = load_config(dataset).resolve("panodic-output")
    run_config(dataset, progress=False)  # the uninterrupted run (reused when already done)
    cfg = dataset.parent / "killed.toml"
    cfg.write_text(dataset.read_text().replace('directory = "panodic-output"',
                                               f'directory = "{tmp_path / "killed"}"'))
    script = textwrap.dedent(f"""
        import os, signal
        from panodic.pipelines import run_conical
        from panodic.pipelines.run import run_config
        measure = run_conical.ConicalRunner.measure
        def dying(self, state):
            if state == "inflate":
                os.kill(os.getpid(), signal.SIGKILL)  # killed during the second state
            return measure(self, state)
        run_conical.ConicalRunner.measure = dying
        run_config({str(cfg)!r}, progress=False)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()[-2000:]
    states = tmp_path / "killed" / "states"
    assert (states / "ref.npz").is_file() and not (states / "inflate.npz").exists()
    assert not (tmp_path / "killed" / "results.h5").exists()  # nothing that looks complete
    before = (states / "ref.npz").stat().st_mtime_ns
    summary = run_config(cfg, progress=False)
    assert summary["calibration_source"] == "cached"
    assert (states / "ref.npz").stat().st_mtime_ns == before  # only the unfinished state ran
    # identical valid points; positions equal to 1e-9 mm: states measured in other processes
    # (the killed one, Dask workers) may round BLAS solves differently (~1e-12 mm seen)
    with h5py.File(clean_dir / "results.h5") as a, h5py.File(summary["files"]["hdf5"]) as b:
        for k in a["states"]:
            assert np.array_equal(a[f"states/{k}/valid"][()], b[f"states/{k}/valid"][()])
            pa, pb = a[f"states/{k}/points"][()], b[f"states/{k}/points"][()]
            assert np.allclose(pa, pb, atol=1e-9, rtol=0, equal_nan=True)


def test_user_roi_mask_restricts_the_reference_grid(dataset, tmp_path):
    """roi.mask_pattern: the grid keeps only points inside the user's mask (camera 1's sensor
    pixels, mapped to the common handedness), within the sample region with roi.auto = true."""
    from panodic.io.roi_files import write_roi_mask
    from panodic.morph.handedness import normalize_handedness
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration

    cfg, _, cals = _calibrate(dataset)
    names = list(cfg["images"]["cameras"])
    cal = cone_rig_calibration(cals, names)
    full = ConicalRunner(cfg, cal)
    h, w = full._reference_image().shape[:2]
    mask = np.zeros((h, w), bool)
    mask[:, : w // 2] = True  # the left half of camera 1's sensor
    (dataset.parent / "masks").mkdir(exist_ok=True)
    write_roi_mask(dataset.parent / "masks" / f"{names[0]}.png", mask)
    text = dataset.read_text().replace('mask_pattern = ""', 'mask_pattern = "masks/{camera}.png"')
    masked_path = dataset.parent / "masked.toml"
    masked_path.write_text(text)
    part = ConicalRunner(load_config(masked_path), cal)
    pts = part.grid.xy
    inside = normalize_handedness(mask, part.calibrations[0].flipped)
    ij = np.rint(pts).astype(int)
    assert inside[ij[:, 1], ij[:, 0]].all()
    # the annulus is centred in the image, so about half of the grid is left (tolerance: the
    # annulus is not exactly centred and the grid columns are discrete)
    assert 0.35 < len(pts) / len(full.grid.xy) < 0.65
    # every masked-grid point is a point of the full grid (the same lattice, restricted)
    full_set = {tuple(p) for p in np.round(full.grid.xy, 6)}
    assert all(tuple(p) in full_set for p in np.round(pts, 6))


def test_reference_camera_defines_the_grid(dataset):
    """images.reference_camera: that camera's reference image is the MIM source and its sensor
    holds the grid; the reconstructed reference surface is the same cylinder either way."""
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration
    from panodic.recon.cylinder import fit_cylinder

    cfg, _, cals = _calibrate(dataset)
    cal = cone_rig_calibration(cals, list(cfg["images"]["cameras"]))
    text = dataset.read_text()
    assert 'reference_camera = "cam1"' in text
    other = dataset.parent / "refcam3.toml"
    other.write_text(text.replace('reference_camera = "cam1"', 'reference_camera = "cam3"'))
    runs = {}
    for name, path in (("cam1", dataset), ("cam3", other)):
        runner = ConicalRunner(load_config(path), cal)
        assert runner.cameras[0] == name and sorted(runner.cameras) == ["cam1", "cam2", "cam3",
                                                                         "cam4"]
        m = runner.measure(runner.reference)
        runs[name] = fit_cylinder(m.points[m.valid]), int(m.valid.sum())
    (fit1, n1), (fit3, n3) = runs["cam1"], runs["cam3"]
    print(f"reference camera cam1: {n1} points, radius {fit1.radius:.4f} mm; cam3: {n3} points, "
          f"radius {fit3.radius:.4f} mm")
    # the same sample from another camera's grid: the radius to 1 % (392 x 294 px images, the
    # grid of a 0.12-scale twin) and a comparable number of points
    assert fit3.radius == pytest.approx(fit1.radius, rel=0.01)
    assert 0.8 < n3 / n1 < 1.25
    bad = dataset.parent / "refcam9.toml"
    bad.write_text(text.replace('reference_camera = "cam1"', 'reference_camera = "cam9"'))
    with pytest.raises(ConfigError, match="images.reference_camera 'cam9'"):
        load_config(bad)


def test_state_keys_follow_the_image_contents(dataset, tmp_path):
    # a state's key changes with its own images and the reference's, not with another state's
    import shutil as sh

    from panodic.pipelines.run_key import state_keys, why_remeasured

    src = dataset.parent
    copy = tmp_path / "copy"
    sh.copytree(src / "images", copy / "images")
    sh.copy(dataset, copy / "panodic.toml")
    sh.copy(src / "twin.json", copy / "twin.json")
    cfg = load_config(copy / "panodic.toml")
    keys = state_keys(cfg, ["ref", "inflate"], "ref", "settings")
    img = copy / "images" / "inflate" / "cam3.tif"
    img.write_bytes(img.read_bytes() + b"\0")  # one byte more: other content
    changed = state_keys(cfg, ["ref", "inflate"], "ref", "settings")
    assert changed["ref"] == keys["ref"] and changed["inflate"].key != keys["inflate"].key
    assert why_remeasured(keys["inflate"].parts, changed["inflate"]) == "its images changed"
    ref = copy / "images" / "ref" / "cam1.tif"
    ref.write_bytes(ref.read_bytes() + b"\0")
    again = state_keys(cfg, ["ref", "inflate"], "ref", "settings")
    assert all(again[s].key != changed[s].key for s in ("ref", "inflate"))
    assert why_remeasured(changed["inflate"].parts, again["inflate"]) == (
        "the reference images changed")
    assert why_remeasured(keys["ref"].parts, state_keys(cfg, ["ref"], "ref", "other")["ref"]) == (
        "the configuration, calibration, masks or code changed")


def test_reference_images_copied_over_a_state_remeasure_only_that_state(dataset, tmp_path):
    # the stale-result case: the inflated state's images replaced by the reference's (same
    # size; copied with their timestamps) printed the old inflation strain (mean E1 0.1258)
    import shutil as sh

    src = dataset.parent
    copy = tmp_path / "copy"
    for d in ("images", "calibration"):
        sh.copytree(src / d, copy / d)
    for f in ("panodic.toml", "twin.json"):
        sh.copy(src / f, copy / f)
    if (src / "panodic-output" / "states").is_dir():  # the module's finished states
        sh.copytree(src / "panodic-output", copy / "panodic-output")
    cfg = copy / "panodic.toml"
    first = run_config(cfg, progress=False)
    assert first["E1_mean"]["inflate"] > 0.05
    for cam in ("cam1", "cam2", "cam3", "cam4"):
        sh.copy2(copy / "images" / "ref" / f"{cam}.tif", copy / "images" / "inflate" / f"{cam}.tif")
    again = run_config(cfg, progress=False)
    assert again["reused"] == ["ref"] and again["measured"] == ["inflate"]
    assert again["why_measured"] == {"inflate": "its images changed"}
    # the same images as the reference: no strain (exactly matched, up to the solver's noise)
    assert abs(again["E1_mean"]["inflate"]) < 1e-3


#: Issue #18's targets for the whole grid (full resolution: >= 97 % valid in every state, the
#: circumference covered).
VALID_FRACTION_MIN = 0.97
#: Match errors in image px against the true pixels of the same material points. Radial (along
#: the sample's axis): 0.037-0.048 px RMS measured. Tangential (along the streaks, where one
#: axial pixel of wall spans z / r = 7-21 px): 0.09-0.77 px measured. Twice those; the shape is
#: scored by the 0.3-scale demo test (this twin's DLT, fitted on unsupersampled 392 px dot images,
#: is off the true optics by ~2.6 px in the annulus).
RADIAL_RMS_PX = 0.1
TANGENTIAL_RMS_PX = 1.5


def test_airbrushed_speckle_is_measured_around_the_whole_circumference(dataset):
    """Isotropic (airbrushed) speckle, which the mirror images as circumferential streaks:
    every state >= 97 % valid, every 15 deg sector of the circumference at least half valid,
    every camera's matches on the true pixels (MIM in the image annulus left 9-24 % of a
    0.3-scale twin's grid valid on this texture)."""
    from panodic.morph.handedness import flip_points_x
    from panodic.pipelines.measurement import StateMeasurement
    from panodic.pipelines.sequence import load_state
    from panodic.synth.dataset import load_description
    from panodic.synth.render import Scene, trace
    from panodic.synth.scenes import make_sample, make_states

    summary = run_config(dataset, progress=False)
    out = load_config(dataset).resolve("panodic-output")
    desc = load_description(dataset.parent)
    assert desc["sample"].get("texture", "isotropic") == "isotropic"
    rig = desc["rig_object"]
    w, h = rig.lens.image_size
    sample = make_sample(rig, "artery")
    truth = {s.name: s for s in make_states(sample, desc["states"])}
    grid = StateMeasurement.from_arrays(load_state(out, "ref")).data["grid_xy"]
    _, _, material, obj, _, _, _ = trace(rig.views()[0], Scene((sample,)),
                                         flip_points_x(grid, w))  # camera 1: via the fold
    on = obj == 0
    # 15 deg sectors (the 0.12-scale chart grid has a column every 12.9 deg)
    sector = np.floor((material[:, 0] / 0.5 + np.pi) / (2 * np.pi) * 24).astype(int) % 24
    centre = np.array([(w - 1) / 2, (h - 1) / 2])
    with h5py.File(out / "results.h5") as h5:
        name = {h5["states"][g].attrs["name"]: g for g in h5["states"]}
        for state in ("ref", "inflate"):
            valid = h5[f"states/{name[state]}/valid"][()]
            frac = [valid[on & (sector == k)].mean() for k in range(24)]
            print(f"{state}: {valid.mean():.3f} valid, worst 15 deg sector {min(frac):.3f}")
            assert valid.mean() >= VALID_FRACTION_MIN
            assert min(frac) >= 0.5
            m = StateMeasurement.from_arrays(load_state(out, state)).data
            pts = truth[state].obj.point_at(material[on])
            for k in range(4):
                xt, ok = rig.views()[k][0].project(pts)
                xt = flip_points_x(xt, w) if rig.reflections[k] % 2 else xt
                good = m["matched_per_camera"][k][on] & ok
                d = m["xy_per_camera"][k][on] - xt
                e_r = (xt - centre) / np.linalg.norm(xt - centre, axis=1)[:, None]
                radial = np.sum(d * e_r, axis=1)[good]
                tangential = (d[:, 1] * e_r[:, 0] - d[:, 0] * e_r[:, 1])[good]
                assert np.sqrt(np.mean(radial**2)) <= RADIAL_RMS_PX
                assert np.sqrt(np.mean(tangential**2)) <= TANGENTIAL_RMS_PX
    assert not summary["coverage"]["inflate"]["gaps_deg"]


def test_any_axial_range_inside_the_mirror_is_accepted(dataset):
    """The sample's extent may reach close to the mirror's ends (the 15 % wider band the targets
    are searched in is clipped to the mirror); beyond them it is a clear error."""
    from panodic.pipelines.run_conical import ConicalRunner, cone_rig_calibration

    cfg, _, cals = _calibrate(dataset)
    cal = cone_rig_calibration(cals, list(cfg["images"]["cameras"]))
    lo, hi = cals[0].cone.h_range  # 1.5 .. 12 mm
    text = dataset.read_text()
    near = dataset.parent / "near_ends.toml"
    near.write_text(text.replace("sample_z_range_mm = [3.4, 10.6]",
                                 f"sample_z_range_mm = [{lo + 0.5}, {hi - 0.5}]"))
    runner = ConicalRunner(load_config(near), cal)
    z = runner.grid.chart.z(np.array([0, runner.grid.chart.n_rows - 1]))
    assert lo <= z[0] < lo + 0.5 and hi - 0.5 < z[1] <= hi
    out = dataset.parent / "past_end.toml"
    out.write_text(text.replace("sample_z_range_mm = [3.4, 10.6]",
                                f"sample_z_range_mm = [{lo - 0.5}, 10.6]"))
    with pytest.raises(ConfigError, match="rig.sample_z_range_mm"):
        ConicalRunner(load_config(out), cal)


def test_a_blanked_part_of_one_camera_is_missing_from_that_camera_only(dataset, tmp_path):
    # The bottom quarter of camera 3's image of 'inflate' blanked (no light there): camera 3
    # matches no point whose pixel lies there (coverage 0, ZNCC NaN); the other cameras'
    # matches and the reference state are those of the intact run, bit for bit (every camera's
    # chart is matched to the reference grid on its own).
    import tifffile

    from panodic.io.images import read_image
    from panodic.io.results import load_results
    from panodic.pipelines.sequence import load_state

    folder = tmp_path / "twin"
    shutil.copytree(dataset.parent, folder)
    cfg = folder / dataset.name
    run_config(cfg, progress=False)
    out = load_config(cfg).resolve("panodic-output")
    intact = load_results(out / "results.h5")
    xy3 = load_state(out, "inflate")["data.xy_per_camera"][2]  # common handedness: same rows
    path = load_config(cfg).image_path("cam3", "inflate")
    img = read_image(path)
    rows = img.shape[0]
    img[3 * rows // 4:] = 0
    tifffile.imwrite(path, img)
    run_config(cfg, progress=False)
    blanked = load_results(out / "results.h5")
    assert intact.metadata["views"] == blanked.metadata["views"] == ["cam1", "cam2", "cam3",
                                                                     "cam4"]
    for k in (0, 1):
        a, b = intact.states[k].quality, blanked.states[k].quality
        for v in range(4):
            if (k, v) == (1, 2):
                continue
            assert np.array_equal(a["seen_per_view"][:, v], b["seen_per_view"][:, v])
            assert np.array_equal(a["zncc_per_view"][:, v], b["zncc_per_view"][:, v],
                                  equal_nan=True)
    seen = blanked.states[1].quality["seen_per_view"][:, 2]
    zncc = blanked.states[1].quality["zncc_per_view"][:, 2]
    dark = xy3[:, 1] >= 3 * rows // 4  # 44 of the 1400 grid points
    assert dark.sum() >= 40 and not seen[dark].any() and np.all(np.isnan(zncc[dark]))
    assert np.array_equal(np.isnan(zncc), ~seen)
    assert np.all(zncc[seen] >= 0.9)  # dic.zncc_min of the configuration
    assert intact.states[1].quality["seen_per_view"][dark, 2].all()  # seen when intact
