"""MultiDIC's real camera pair (201, 202) through the stereo rig's `panodic run`: calibration
accuracy on the 3-D target, the rigid-motion noise floor and the strain error (true strain 0).

Writes a ``panodic.toml`` for the stereo rig that reads the data set in place
(``../shared/data/multidic``): intrinsics from the real checkerboards
(``BAcheckerboardImages/{camera}/*.jpg``, 14 x 19 inner corners, 10 mm), one 11-parameter DLT
per camera on the cylindrical dot target (``calibration.target_file`` =
``exported_text/calibrationObject_P3d_20x14x3.csv``, 20 x 14 dots, the printed centre columns 6
and 9 as MultiDIC asks its user), the speckled cylinder in configurations 1-3 (1: the reference;
2, 3 declared rigid: ``strain.rigid_states``), MultiDIC's own ROI of camera 201
(``ROIMask_C_201_C_202.mat``, written as a PNG mask: the only conversion), and runs it as
``panodic run`` does. Prints:

- the calibration: DLT reprojection RMS per camera and the 3-D error of the dots both cameras
  see, triangulated through the run's cameras against the target's true coordinates
  (MultiDIC's figure on its shared dots: RMS 0.060 mm);
- the reference cloud: points, the fitted cylinder's radius and the radial scatter about it;
- per moved configuration: the noise floor the run reports (non-rigid displacement RMS after the
  best rigid motion) and every smoothed strain component's mean and SD (true 0).

DICe cannot be run here (no DICe binary in this environment), so no figure of DICe's on these
images is quoted.

Usage::

    python benchmarks/stereo_multidic.py [--out DIR] [--step 12] [--subset 31]
        [--checkerboard-step 2]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

DATA = pathlib.Path(__file__).resolve().parents[1].parent / "shared" / "data" / "multidic"

#: MultiDIC's reconstruction of its shared calibration dots (RMS 3-D error, mm; the manifest).
MULTIDIC_DOT_RMS_MM = 0.060


def write_config(out: pathlib.Path, data: pathlib.Path, *, step_px: int = 12,
                 subset_px: int = 31, checkerboard_step: int = 1, gauge_mm: float = 5.0,
                 states=("1", "2", "3")) -> pathlib.Path:
    """The stereo configuration of the MultiDIC sample (see the module docstring)."""
    import scipy.io

    from panodic.io.roi_files import write_roi_mask

    (out / "masks").mkdir(parents=True, exist_ok=True)
    mask = scipy.io.loadmat(data / "speckledObjectImages" / "ROIMask_C_201_C_202.mat")["ROImask"]
    write_roi_mask(out / "masks" / "201.png", mask != 0)
    write_roi_mask(out / "masks" / "202.png", np.ones_like(mask, bool))
    # fewer boards: the images whose number ends in every n-th digit (5: 05, 10, 15, 20, 25)
    board_glob = "*.jpg" if checkerboard_step <= 1 else "*[" + "".join(
        str(d) for d in range(0, 10, checkerboard_step)) + "].jpg"
    text = f"""[rig]
type = "stereo"

[calibration]
intrinsics = "checkerboard"
checkerboard_pattern = "{data}/BAcheckerboardImages/{{camera}}/{board_glob}"
checkerboard_inner_corners = [14, 19]
checkerboard_square_mm = 10.0
target_file = "{data}/exported_text/calibrationObject_P3d_20x14x3.csv"
target_grid = [20, 14]
target_center_columns = [6, 9]
images_pattern = "{data}/calibrationObjectImages/{{camera}}.jpg"
target_model = "dlt"

[images]
pattern = "{data}/speckledObjectImages/{{camera}}/{{camera}}_{{state}}.jpg"
cameras = ["201", "202"]
states = {json.dumps(list(states))}

[roi]
mask_pattern = "masks/{{camera}}.png"
auto = false

[dic]
subset_size_px = {subset_px}
step_px = {step_px}

[strain]
gauge_length_mm = {gauge_mm}
rigid_states = {json.dumps(list(states[1:]))}

[mechanics]
enabled = false

[output]
directory = "{out / "run"}"
formats = ["hdf5", "csv"]
report = false
"""
    path = out / "panodic.toml"
    path.write_text(text)
    return path


def dot_errors(calibration) -> dict:
    """3-D error (mm) of the target dots both cameras found, triangulated through the
    calibration's measuring cameras, against the target file's coordinates."""
    from panodic.calib.stereo_rig import measuring_cameras
    from panodic.optics.views import CentralView
    from panodic.recon.triangulate import triangulate_views

    names = list(calibration.cameras)
    dots = calibration.report["dots"]
    key = [{tuple(np.round(p, 6)): i for i, p in enumerate(dots[n]["points_mm"])} for n in names]
    shared = sorted(set(key[0]) & set(key[1]))
    xy = [np.asarray(dots[n]["xy_px"], float)[[key[k][s] for s in shared]]
          for k, n in enumerate(names)]
    views = [CentralView(c) for c in measuring_cameras(calibration, names)]
    tri = triangulate_views(views, xy)
    true = np.asarray(shared)
    err = np.linalg.norm(tri.points - true, axis=1)
    # MultiDIC's shared dots: printed columns 5-9 (the columns are 156.8 / 13 deg apart)
    column = np.rint(np.degrees(np.arctan2(true[:, 1], true[:, 0])) / (156.8 / 13)) + 1
    its = (column >= 5) & (column <= 9)
    return {"shared_dots": len(shared), "rms_mm": float(np.sqrt(np.mean(err ** 2))),
            "max_mm": float(err.max()), "multidic_columns_dots": int(its.sum()),
            "multidic_columns_rms_mm": float(np.sqrt(np.mean(err[its] ** 2)))}


def main(argv=None) -> dict:
    from panodic.io.calibration_files import load_rig_calibration
    from panodic.io.results import load_results
    from panodic.pipelines.run import run_config
    from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DATA))
    ap.add_argument("--out", default=None)
    ap.add_argument("--step", type=int, default=12, help="dic.step_px")
    ap.add_argument("--subset", type=int, default=31, help="dic.subset_size_px")
    ap.add_argument("--gauge", type=float, default=5.0, help="strain.gauge_length_mm")
    ap.add_argument("--checkerboard-step", type=int, default=1,
                    help="the checkerboard images whose number ends in every n-th digit "
                    "(faster intrinsics; 5: five per camera)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    data = pathlib.Path(args.data)
    if not data.is_dir():
        raise SystemExit(f"MultiDIC data not found at {data}; see ../shared/data/MANIFEST.md")
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix="panodic-stereo-multidic-"))
    cfg = write_config(out, data, step_px=args.step, subset_px=args.subset,
                       checkerboard_step=args.checkerboard_step, gauge_mm=args.gauge)
    t0 = time.perf_counter()
    run = run_config(cfg, progress=False)
    seconds = time.perf_counter() - t0
    cal = load_rig_calibration(out / "run" / "calibration.json")
    res = load_results(run["files"]["hdf5"])
    dots = dot_errors(cal)
    ref = res.states[0]
    fit = fit_cylinder(ref.points[ref.valid])
    radial = cylindrical_coordinates(ref.points[ref.valid], fit.point, fit.axis)[0] - fit.radius
    summary = {"calibration": {c: {"dlt_rms_px": e["rms_px"], "dots": e["dots_used"],
                                   "checkerboard_rms_px": e.get("checkerboard_rms_px")}
                               for c, e in cal.report["cameras"].items()},
               "dots_3d": dots, "reference_points": int(ref.valid.sum()),
               "grid_points": int(len(ref.valid)),
               "radius_mm": float(fit.radius), "radial_sd_mm": float(np.std(radial)),
               "noise_floor": run.get("noise_floor"), "strain": {}, "seconds": seconds}
    for st in res.states[1:]:
        comp = {}
        for k in ("smoothed_E_cc", "smoothed_E_aa", "smoothed_E_ca", "smoothed_E1", "smoothed_E2"):
            v = st.point_fields.get(k)
            if v is not None and np.isfinite(v).any():
                comp[k] = {"mean": float(np.nanmean(v)), "sd": float(np.nanstd(v)),
                           "rms": float(np.sqrt(np.nanmean(v ** 2)))}
        comp["valid_points"] = int(st.valid.sum())
        summary["strain"][st.name] = comp
    for c, e in summary["calibration"].items():
        print(f"camera {c}: {e['dots']} target dots, DLT reprojection RMS {e['dlt_rms_px']:.3f} "
              f"px (checkerboard RMS {e['checkerboard_rms_px']:.3f} px)")
    print(f"target dots seen by both cameras: {dots['shared_dots']}, 3-D error RMS "
          f"{dots['rms_mm']:.4f} mm, max {dots['max_mm']:.4f} mm; in MultiDIC's printed columns "
          f"5-9: {dots['multidic_columns_dots']} dots, RMS {dots['multidic_columns_rms_mm']:.4f} "
          f"mm (MultiDIC: RMS {MULTIDIC_DOT_RMS_MM:.3f} mm on its 100 shared dots)")
    print(f"reference: {summary['reference_points']} of {summary['grid_points']} grid points, "
          f"cylinder radius {fit.radius:.3f} mm, radial scatter SD {summary['radial_sd_mm']:.4f} "
          "mm (form error of the real cylinder and the noise together)")
    nf = summary["noise_floor"] or {}
    for name, comp in summary["strain"].items():
        line = f"configuration {name}: {comp['valid_points']} points"
        floor = nf.get(name) if isinstance(nf, dict) else None
        if isinstance(floor, dict):
            d = floor.get("displacement_rms_mm")
            if d is not None:
                line += f", non-rigid displacement RMS {1000 * d:.1f} um"
        for k, v in comp.items():
            if isinstance(v, dict):
                line += f", {k.removeprefix('smoothed_')} {v['mean']:+.5f} +- {v['sd']:.5f}"
        print(line + " (true strain 0)")
    print(f"panodic run: {seconds:.0f} s")
    if args.json:
        print(json.dumps(summary, indent=1, default=str))
    return summary


if __name__ == "__main__":
    main()
