"""A twin data set measured from a rig description a person typed, beside the ``panodic synth``
path (issue #19: "a data set described only by numbers a person typed gives the same results").

The typed descriptions below are what a lab would write for the twin's rigs at 0.2 of the
paper's pixels per side (653 x 490 px): the numbers of the drawings and data sheets, rounded as a
person rounds them (camera positions to a millimetre or a tenth, the pixel pitch to 7 um, the
sample's nominal extent), not the twin's own 16-digit values. :func:`lab_copy` gives such a
description the data set's images only (no ``twin.json``, no ground truth) and the data set's
measuring options; :func:`typed_vs_synth` runs both configurations through ``panodic run`` and
scores each against the data set's ground truth.
"""

from __future__ import annotations

import pathlib
import shutil
import time

__all__ = ["TYPED", "TYPED_SCALE", "lab_copy", "typed_vs_synth", "format_comparison"]

#: The scale of the twin data sets the typed descriptions describe.
TYPED_SCALE = 0.2

_BIPRISM = """\
[rig]
type = "biprism"
sample_radius_mm = 7.5
sample_z_range_mm = [-4.0, 4.0]

[rig.lens]
image_size_px = [653, 490]
pixel_pitch_mm = 0.007
focal_length_mm = 8.0

[rig.cameras.cam1]
position_mm = [184.0, 184.0, 0.0]
aim_mm = [0.0, 0.0, 0.0]

[rig.cameras.cam2]
position_mm = [-184.0, 184.0, 0.0]
aim_mm = [0.0, 0.0, 0.0]

[rig.cameras.cam3]
position_mm = [-184.0, -184.0, 0.0]
aim_mm = [0.0, 0.0, 0.0]

[rig.cameras.cam4]
position_mm = [184.0, -184.0, 0.0]
aim_mm = [0.0, 0.0, 0.0]

[rig.bath]
inner_width_mm = 100.0
wall_thickness_mm = 5.0
height_mm = 100.0
n_wall = 1.49
n_liquid = 1.333
"""

_CONICAL = """\
[rig]
type = "conical"
sample_radius_mm = 0.5
sample_z_range_mm = [3.4, 10.6]

[rig.lens]
image_size_px = [653, 490]
pixel_pitch_mm = 0.007
focal_length_mm = 20.0
f_number = 11.0

[rig.cameras.cam1]
position_mm = [3.4, 0.0, 200.0]
aim_mm = [0.0, 0.0, 7.0]
up = [0.0, 1.0, 0.0]
mirrored = true

[rig.cameras.cam2]
position_mm = [0.0, 3.4, 200.0]
aim_mm = [0.0, 0.0, 7.0]
up = [0.0, 1.0, 0.0]

[rig.cameras.cam3]
position_mm = [-3.4, 0.0, 200.0]
aim_mm = [0.0, 0.0, 7.0]
up = [0.0, 1.0, 0.0]

[rig.cameras.cam4]
position_mm = [0.0, -3.4, 200.0]
aim_mm = [0.0, 0.0, 7.0]
up = [0.0, 1.0, 0.0]

[rig.cone]
half_angle_deg = 45.0
mirror_radius_range_mm = [1.5, 12.0]
dot_band_radius_range_mm = [12.5, 15.0]
dot_rings = 3
dots_per_ring = 36
dot_diameter_mm = 0.4

[rig.liquid]
level_mm = 16.0
n_liquid = 1.333
"""

#: rig type -> the [rig] tables a person typed for its twin at :data:`TYPED_SCALE`.
TYPED = {"biprism": _BIPRISM, "conical": _CONICAL}


def lab_copy(data_dir, lab_dir, rig_text: str) -> pathlib.Path:
    """What a lab has: the data set's images (``images/``, ``calibration/``) in ``lab_dir`` and
    a ``panodic.toml`` made of ``rig_text`` (the [rig] tables) and the data set configuration's
    other sections (its image patterns and measuring options); returns the configuration path.
    Neither the twin's record (``twin.json``) nor its ground truth is copied."""
    data_dir, lab_dir = pathlib.Path(data_dir), pathlib.Path(lab_dir)
    lab_dir.mkdir(parents=True, exist_ok=True)
    for sub in ("images", "calibration"):
        if (data_dir / sub).is_dir():
            shutil.copytree(data_dir / sub, lab_dir / sub, dirs_exist_ok=True)
    text = (data_dir / "panodic.toml").read_text()
    rest = text[text.index("\n[calibration]") + 1:]  # the sections after the [rig] tables
    path = lab_dir / "panodic.toml"
    path.write_text(rig_text.rstrip() + "\n\n" + rest)
    return path


def _biprism(out: pathlib.Path) -> dict:
    from panodic.io.results import load_results
    from panodic.pipelines.run import run_config
    from panodic.twin.configured_run import accuracy_against_truth, configured_twin_run

    t0 = time.perf_counter()
    synth = configured_twin_run("biprism", out / "synth", scale=TYPED_SCALE,
                                z_range_mm=(-4.0, 4.0), board_poses=0, supersample=1, log=None)
    t1 = time.perf_counter()
    data_dir = pathlib.Path(synth["dataset"])
    cfg = lab_copy(data_dir, out / "lab", TYPED["biprism"])
    run = run_config(cfg, progress=False)
    typed = accuracy_against_truth(data_dir, load_results(run["files"]["hdf5"]))
    return {"synth": synth["accuracy"], "typed": typed, "config": str(cfg),
            "seconds": {"synth": synth["seconds"]["run"], "typed": time.perf_counter() - t1,
                        "dataset": t1 - t0 - synth["seconds"]["run"]}}


def _conical(out: pathlib.Path) -> dict:
    from panodic.pipelines.run import run_config
    from panodic.twin.conical_demo import evaluate_run, twin_dataset

    t0 = time.perf_counter()
    data_dir = out / "synth" / "dataset"
    data_dir.mkdir(parents=True, exist_ok=True)
    synth_cfg = twin_dataset(data_dir, scale=TYPED_SCALE, supersample=1)
    t1 = time.perf_counter()
    run = run_config(synth_cfg, progress=False)
    synth = evaluate_run(data_dir, run["output_directory"])
    t2 = time.perf_counter()
    cfg = lab_copy(data_dir, out / "lab", TYPED["conical"])
    run = run_config(cfg, progress=False)
    typed = evaluate_run(data_dir, run["output_directory"])
    return {"synth": synth, "typed": typed, "config": str(cfg),
            "seconds": {"dataset": t1 - t0, "synth": t2 - t1, "typed": time.perf_counter() - t2}}


def typed_vs_synth(kind: str, out_dir) -> dict:
    """Render the ``kind`` twin at :data:`TYPED_SCALE`, run it from the configuration
    ``panodic synth`` writes and from the typed description (:func:`lab_copy`), and score both
    against its ground truth. Returns ``{"synth": accuracy, "typed": accuracy, "config": the
    typed configuration, "seconds": ...}`` (accuracy: the rig's twin scoring,
    :func:`panodic.twin.configured_run.accuracy_against_truth` for the biprism,
    :func:`panodic.twin.conical_demo.evaluate_run` for the conical rig)."""
    if kind not in TYPED:
        raise ValueError(f"no typed description of the {kind} twin; typed: {', '.join(TYPED)}")
    return {"biprism": _biprism, "conical": _conical}[kind](pathlib.Path(out_dir))


def _figures(kind: str, acc: dict) -> dict:
    """The compared figures of one path (mm, dimensionless strain)."""
    if kind == "biprism":
        ref, inf = acc["states"]["ref"], acc["states"]["inflate"]
        return {"points": acc["n_points"], "valid (inflate)": inf["valid_fraction"],
                "shape RMS ref (mm)": ref["shape_rms_mm"],
                "shape RMS inflate (mm)": inf["shape_rms_mm"],
                "displacement RMS (mm)": inf["displacement_rms_mm"],
                "E1 error mean": inf["E1_error"]["mean"], "E1 error RMS": inf["E1_rms_error"]}
    ref, inf = acc["states"]["ref"], acc["states"]["inflate"]
    return {"points": ref["valid_points"], "valid (inflate)": inf["valid_points"],
            "shape RMS ref (mm)": ref["shape_rms_mm"],
            "shape RMS inflate (mm)": inf["shape_rms_mm"],
            "point RMS inflate (mm)": inf["point_rms_mm"],
            "E1 mean - true": inf["E1_mean"] - inf["E1_true_mean"], "E1 error RMS": inf["E1_rms"]}


def format_comparison(kind: str, result: dict) -> str:
    """The side-by-side table of :func:`typed_vs_synth`'s result."""
    a, b = _figures(kind, result["synth"]), _figures(kind, result["typed"])
    lines = [f"{kind} twin at scale {TYPED_SCALE}: synth-written [rig] vs typed [rig]",
             f"{'figure':<26}{'synth':>12}{'typed':>12}"]
    for key in a:
        fmt = "{:>12d}" if isinstance(a[key], int) else "{:>12.5f}"
        lines.append(f"{key:<26}" + fmt.format(a[key]) + fmt.format(b[key]))
    s = result["seconds"]
    lines.append(f"seconds: data set {s['dataset']:.0f}, synth run {s['synth']:.0f}, typed run "
                 f"{s['typed']:.0f}; typed configuration {result['config']}")
    return "\n".join(lines)
