"""``panodic calibrate``: camera intrinsics from checkerboard / circle-grid images, and comparisons.

Subcommands::

    panodic calibrate intrinsics IMAGE... --checkerboard 9x6 --square-mm 1 [--out cam.json] [--json]
    panodic calibrate stereo --left L... --right R... --checkerboard 9x6 --square-mm 1 [--out F]
    panodic calibrate compare OLD.json NEW.json [--threshold-mm 0.02] [--volume-center-mm X Y Z]
        [--json]
    panodic calibrate rig CONFIG [--out FILE] [--json]
    panodic calibrate import FILE [--extrinsics FILE] [--image-size WxH] [--out cal.json] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from panodic.calib.compare import compare_calibrations
from panodic.calib.zhang import Pattern, calibrate_intrinsics, calibrate_stereo, detect_in_images
from panodic.camera.io import save_camera_json
from panodic.errors import InputError
from panodic.io.calibration_files import RigCalibration, save_rig_calibration
from panodic.io.calibration_formats import load_calibration, write_opencv_yaml
from panodic.io.images import read_grey_image, write_image

EPILOG = """examples:
  panodic calibrate intrinsics left*.jpg --checkerboard 9x6 --square-mm 25 --out left.json
  panodic calibrate intrinsics cam0/*.png --circles 7x5 --square-mm 4 --json
  panodic calibrate stereo --left l*.png --right r*.png --checkerboard 9x6 --square-mm 5 \\
      --out rig.json
  panodic calibrate compare monday.json friday.json --threshold-mm 0.02
  panodic calibrate rig panodic.toml --out calibration.json
  panodic calibrate import cal.xml --out rig.json          # VIC-3D, DICe, OpenCV, MultiDIC, pyvale
  panodic calibrate import intrinsics.yml --extrinsics extrinsics.yml --image-size 640x480"""


def _grid(text: str) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected COLSxROWS such as 9x6, got {text!r}") from None
    return cols, rows


def _pattern_options(q) -> None:
    kind = q.add_mutually_exclusive_group(required=True)
    kind.add_argument(
        "--checkerboard", type=_grid, metavar="COLSxROWS", help="inner corners, e.g. 9x6"
    )
    kind.add_argument("--circles", type=_grid, metavar="COLSxROWS", help="symmetric circle grid")
    kind.add_argument(
        "--asymmetric-circles", type=_grid, metavar="COLSxROWS", help="asymmetric circle grid"
    )
    kind.add_argument(
        "--dot-grid", type=_grid, metavar="COLSxROWS",
        help="dot grid found by panodic (partial views, marker dots, either polarity)"
    )
    q.add_argument("--asymmetric", action="store_true", help="--dot-grid: OpenCV's asymmetric "
                   "layout")
    q.add_argument("--markers", metavar="OX,OY,TOX,TOY", help="--dot-grid: marker dots (hollow or "
                   "larger) at dot (OX, OY) and TOX dots along +x, TOY along +y from it (VIC-3D / "
                   "DICe targets)")
    q.add_argument("--dot-size-px", type=float, default=None, help="--dot-grid: largest dot "
                   "diameter in the images, px (default: 1/15 of the image)")
    q.add_argument("--polarity", choices=("auto", "dark", "bright"), default="auto",
                   help="--dot-grid: dark dots on white, bright on black, or either (auto)")
    q.add_argument("--figures", metavar="DIR", help="--dot-grid: write a PNG per view with its "
                   "detected (green), rejected (red) and marker (blue) dots")
    q.add_argument(
        "--square-mm", type=float, required=True, help="square size / circle spacing, mm"
    )
    q.add_argument("--k3", action="store_true", help="also estimate k3 (wide-angle lenses)")
    q.add_argument(
        "--reject-factor",
        type=float,
        default=3.0,
        help="drop views with RMS > this x the median (3; 0 disables)",
    )
    q.add_argument("--json", action="store_true", help="print the JSON summary")


def _pattern(args) -> Pattern:
    if not args.square_mm > 0:
        raise InputError(f"--square-mm must be positive; got {args.square_mm}")
    for board in ("checkerboard", "circles", "asymmetric_circles"):
        grid = getattr(args, board)
        if grid:
            return Pattern(board, grid[0], grid[1], args.square_mm)
    raise InputError("give one of --checkerboard, --circles, --asymmetric-circles, --dot-grid")


def _dot_grid(args):
    from panodic.calib.dot_grid import DotGrid

    cols, rows = args.dot_grid
    if not args.markers:
        return DotGrid(cols, rows, args.square_mm, asymmetric=args.asymmetric)
    try:
        ox, oy, tx, ty = (int(v) for v in args.markers.split(","))
    except ValueError:
        raise InputError(f"--markers expects OX,OY,TOX,TOY (four integers); got "
                         f"{args.markers!r}") from None
    if args.asymmetric:
        raise InputError("--markers goes with a symmetric --dot-grid")
    return DotGrid.with_l_markers(cols, rows, args.square_mm, (ox, oy), tx, ty)


def _calibrate(images, args, name: str):
    notes: list[str] = []
    arrays = [read_grey_image(p, notes=notes) for p in images]  # any TIFF codec / bit depth
    if notes:
        sys.stderr.write(f"panodic calibrate: {len(notes)} colour image(s) converted to grey\n")
    names = [os.path.basename(str(p)) for p in images]
    if getattr(args, "dot_grid", None):
        from panodic.calib.dot_grid import detect_grid_in_images, draw_grid_view

        if not args.square_mm > 0:
            raise InputError(f"--square-mm must be positive; got {args.square_mm}")
        detections, views = detect_grid_in_images(arrays, _dot_grid(args), names,
                                                  dot_size_px=args.dot_size_px,
                                                  polarity=args.polarity)
        args.view_summaries = [v.summary() for v in views]
        if args.figures:
            folder = pathlib.Path(args.figures)
            folder.mkdir(parents=True, exist_ok=True)
            for arr, view in zip(arrays, views, strict=True):
                write_image(folder / f"{pathlib.Path(view.name).stem}_dots.png",
                            draw_grid_view(arr, view))
    else:
        detections = detect_in_images(arrays, _pattern(args), names=names)
    for view, reason in detections.skipped:
        sys.stderr.write(f"panodic calibrate: skipped {view}: {reason}\n")
    return calibrate_intrinsics(
        detections, fix_k3=not args.k3, reject_factor=args.reject_factor or None, name=name
    )


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate",
        description=__doc__.splitlines()[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="calibrate_command", metavar="WHAT", parser_class=type(p))
    q = sub.add_parser("intrinsics", help="Zhang calibration of one camera from pattern images")
    q.add_argument(
        "images", nargs="+", metavar="IMAGE", help="images of the pattern from one camera"
    )
    _pattern_options(q)
    q.add_argument("--name", default="", help="camera name stored in the file")
    q.add_argument(
        "--out", metavar="FILE", help="write the camera (.json panodic, .yml/.yaml OpenCV)"
    )
    q.set_defaults(func=run_intrinsics)
    st = sub.add_parser("stereo", help="intrinsics of two cameras and their relative pose")
    st.add_argument("--left", nargs="+", required=True, metavar="IMAGE", help="first camera")
    st.add_argument(
        "--right",
        nargs="+",
        required=True,
        metavar="IMAGE",
        help="second camera, same order (pair k = the k-th image of each)",
    )
    _pattern_options(st)
    st.add_argument("--out", metavar="FILE", help="rig calibration (.json panodic, .yml OpenCV)")
    st.set_defaults(func=run_stereo)
    c = sub.add_parser("compare", help="how far the cameras moved between two calibrations")
    c.add_argument("old", help="earlier calibration file (any supported format)")
    c.add_argument("new", help="later calibration file, same world frame")
    c.add_argument("--threshold-mm", type=float, default=None, help="warn above this 3-D error, mm")
    c.add_argument(
        "--volume-mm", type=float, default=20.0, help="edge of the working volume cube, mm (20)"
    )
    c.add_argument(
        "--volume-center-mm", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
        help="centre of the working volume, mm, in the calibrations' world frame (default: "
        "where the old cameras' optical axes converge; needed for a single camera)",
    )
    c.add_argument(
        "--relative-to", metavar="CAMERA", help="express both rigs in this camera's frame"
    )
    c.add_argument(
        "--by-order", action="store_true", help="pair the cameras by position, not by name"
    )
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(func=run_compare)
    r = sub.add_parser(
        "rig",
        help="calibrate a configured rig from its calibration images (writes file + report)",
        description="Calibrate every camera of the rig configured in CONFIG (`panodic config "
        "--template RIG`) from the calibration images it names; write the panodic calibration "
        "file and a report (HTML + JSON). A later `panodic run CONFIG` reuses the calibration.",
    )
    r.add_argument("config", metavar="CONFIG", help="TOML configuration file")
    r.add_argument(
        "--out",
        metavar="FILE",
        help="calibration file to write (default: calibration.file of CONFIG, else "
        "<output.directory>/calibration.json)",
    )
    r.add_argument("--json", action="store_true", help="print the JSON summary")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    r.set_defaults(func=run_rig)
    im = sub.add_parser(
        "import",
        help="read another tool's calibration file, print its cameras, write panodic JSON",
        description="Read a calibration file of VIC-3D, DICe, OpenCV (stereo_calib's "
        "intrinsics.yml + extrinsics.yml, the calibration samples), MultiDIC (DLT text / .mat) or "
        "pyvale; print each camera (focal lengths, principal point, image size), the baseline and "
        "stereo angle of a pair, and what the import changed; write it as a panodic calibration.",
    )
    im.add_argument("file", help="the calibration file (recognised by its content)")
    im.add_argument("--extrinsics", metavar="FILE", help="OpenCV extrinsics.yml for intrinsics.yml")
    im.add_argument("--image-size", type=_grid, metavar="WxH",
                    help="image size in px, for files that do not store it")
    im.add_argument("--out", metavar="FILE", help="panodic calibration JSON to write")
    im.add_argument("--json", action="store_true", help="print the JSON summary")
    im.set_defaults(func=run_import)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def run_intrinsics(args) -> int:
    result = _calibrate(args.images, args, args.name)
    if args.out:
        if str(args.out).lower().endswith((".yml", ".yaml")):
            write_opencv_yaml(args.out, {args.name or "cam0": result.camera})
        else:
            save_camera_json(args.out, result.camera)
    summary = result.summary()
    if getattr(args, "view_summaries", None):
        summary["dot_grid_views"] = args.view_summaries
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    k = result.camera.K
    print(
        f"views used: {len(result.views_used)} of {len(args.images)}; RMS {result.rms_px:.4f} px; "
        f"sensor coverage {100 * result.coverage:.0f} %"
    )
    print(f"fx {k[0, 0]:.3f}  fy {k[1, 1]:.3f}  cx {k[0, 2]:.3f}  cy {k[1, 2]:.3f} px")
    print("dist (k1 k2 p1 p2 k3): " + " ".join(f"{v:.6g}" for v in result.camera.dist))
    for name, err in zip(result.views_used, result.per_view_rms_px, strict=True):
        print(f"  {name}: {err:.4f} px")
    for name, reason in result.views_rejected:
        print(f"  rejected {name}: {reason}")
    if result.rms_px > 0.5:
        print("warning: RMS above 0.5 px: check focus, motion blur and the pattern size")
    if result.coverage < 0.5:
        print("warning: corners cover less than half of the sensor: add views near the corners")
    if args.out:
        print(f"wrote {args.out}")
    return 0


def run_stereo(args) -> int:
    if len(args.left) != len(args.right):
        raise InputError(
            f"--left has {len(args.left)} images but --right has {len(args.right)}; "
            "give the pairs in the same order"
        )
    left, right = _calibrate(args.left, args, "left"), _calibrate(args.right, args, "right")
    keys = []
    for images, result in ((args.left, left), (args.right, right)):
        index = {os.path.basename(str(path)): f"pair {k}" for k, path in enumerate(images)}
        keys.append([index[v] for v in result.views_used])
    stereo = calibrate_stereo(left, right, (keys[0], keys[1]))
    summary = {
        "stereo_rms_px": stereo.rms_px,
        "R": stereo.R.tolist(),
        "t_mm": stereo.t.tolist(),
        "pairs_used": list(stereo.views_used),
        "left": left.summary(),
        "right": right.summary(),
    }
    if args.out:
        cams = {"left": stereo.camera_a, "right": stereo.camera_b}
        if str(args.out).lower().endswith((".yml", ".yaml")):
            write_opencv_yaml(args.out, cams)
        else:
            rig = RigCalibration(cams, world_frame="left camera frame", report=summary)
            save_rig_calibration(args.out, rig)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    angle = np.degrees(Rotation.from_matrix(stereo.R).magnitude())
    print(
        f"left RMS {left.rms_px:.4f} px ({len(left.views_used)} views), "
        f"right RMS {right.rms_px:.4f} px ({len(right.views_used)} views)"
    )
    print(f"stereo RMS {stereo.rms_px:.4f} px over {len(stereo.views_used)} pairs")
    t = " ".join(f"{v:.4f}" for v in stereo.t)
    print(f"right_from_left: t = ({t}) mm, rotation {angle:.4f} deg")
    if args.out:
        print(f"wrote {args.out}")
    return 0


def run_compare(args) -> int:
    old, new = load_calibration(args.old).cameras, load_calibration(args.new).cameras
    if args.by_order:
        if len(old) != len(new):
            raise InputError(
                f"--by-order needs as many cameras in both files ({len(old)} vs {len(new)})"
            )
        new = dict(zip(old, new.values(), strict=True))
    result = compare_calibrations(
        old,
        new,
        volume_center=args.volume_center_mm,
        volume_half_size_mm=args.volume_mm / 2,
        relative_to=args.relative_to,
        threshold_mm=args.threshold_mm,
    )
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        head = ("camera", "moved mm", "rot deg", "focal %", "pp px", "image px")
        print(f"{head[0]:<12}" + "".join(f" {h:>10}" for h in head[1:]))
        for c in result.cameras:
            values = (
                c.translation_mm,
                c.rotation_deg,
                c.focal_change_pct,
                c.principal_point_shift_px,
                c.image_shift_px,
            )
            print(f"{c.name:<12}" + "".join(f" {v:10.4f}" for v in values))
        if np.isfinite(result.error_3d_rms_mm):
            print(
                f"3-D error over a {args.volume_mm:g} mm cube at "
                f"{np.round(result.volume_center, 2).tolist()}: "
                f"RMS {result.error_3d_rms_mm:.4f} mm, max {result.error_3d_max_mm:.4f} mm"
            )
    if result.exceeds_threshold:
        sys.stderr.write(
            f"panodic calibrate compare: warning: 3-D error {result.error_3d_max_mm:.4f} mm "
            f"exceeds {args.threshold_mm:g} mm; recalibrate before measuring\n"
        )
    return 0


def run_rig(args) -> int:
    from panodic.pipelines.run import calibrate_config, per_camera_diagnostics

    say = None if (args.quiet or args.json) else (lambda m: print(m, file=sys.stderr))
    cal, path, report = calibrate_config(args.config, out=args.out, progress=say)
    per_cam = per_camera_diagnostics(cal.report, cal.cameras)
    summary = {
        "calibration": str(path),
        "report": str(report),
        "report_json": str(report.with_suffix(".json")),
        "cameras": per_cam,
        "refraction": {k: v for k, v in (cal.refraction or {}).items() if k != "exact_cameras"},
    }
    if args.json:
        print(json.dumps(summary, indent=2, default=str))
        return 0
    keys = dict.fromkeys(k for v in per_cam.values() for k in v)
    cols = [k for k in keys if all(isinstance(v.get(k), (int, float, type(None)))
                                   for v in per_cam.values())]
    width = {k: max(len(k), 9) for k in cols}
    print(f"{'camera':<8}" + "".join(f" {k:>{width[k]}}" for k in cols) + "  centre mm")
    for name, cam in cal.cameras.items():
        c = per_cam.get(name, {})
        centre = " ".join(f"{v:.2f}" for v in np.asarray(cam.center))
        print(f"{name:<8}" + "".join(f" {_num(c.get(k)):>{width[k]}}" for k in cols)
              + f"  ({centre})")
    ref = cal.refraction or {}
    if ref.get("model"):
        print(f"model {ref['model']}, method {ref.get('method', '?')}"
              + (f", n_liquid {ref['n_liquid']:.4f}" if "n_liquid" in ref else ""))
    print(f"wrote {path}\nreport {report}")
    return 0


def run_import(args) -> int:
    rig = load_calibration(args.file, extrinsics=args.extrinsics, image_size=args.image_size)
    cams = []
    for name, cam in rig.cameras.items():
        entry = {"name": name, "image_size": list(cam.image_size),
                 "centre_mm": np.asarray(cam.center).tolist()}
        if hasattr(cam, "K"):
            entry |= {"fx_px": float(cam.K[0, 0]), "fy_px": float(cam.K[1, 1]),
                      "cx_px": float(cam.K[0, 2]), "cy_px": float(cam.K[1, 2]),
                      "skew_px": float(cam.K[0, 1]), "dist": cam.dist.tolist()}
        cams.append(entry)
    summary = {"file": str(args.file), "cameras": cams, "notes": rig.notes}
    values = list(rig.cameras.values())
    if len(values) == 2 and all(hasattr(c, "R") for c in values):
        a, b = values
        summary["baseline_mm"] = float(np.linalg.norm(a.center - b.center))
        summary["stereo_angle_deg"] = float(
            np.degrees(Rotation.from_matrix(b.R @ a.R.T).magnitude()))
    if args.out:
        report = dict(rig.report, imported_from=str(args.file))
        save_rig_calibration(args.out, RigCalibration(rig.cameras, rig.refraction, rig.world_frame,
                                                      report))
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    for c in cams:
        line = f"{c['name']:<10} {c['image_size'][0]}x{c['image_size'][1]} px"
        if "fx_px" in c:
            line += (f"  fx {c['fx_px']:.3f}  fy {c['fy_px']:.3f}  c ({c['cx_px']:.2f}, "
                     f"{c['cy_px']:.2f})  skew {c['skew_px']:.4g}  dist "
                     + " ".join(f"{v:.5g}" for v in c["dist"]))
        print(line)
    if "baseline_mm" in summary:
        print(f"baseline {summary['baseline_mm']:.4f} mm, stereo angle "
              f"{summary['stereo_angle_deg']:.4f} deg")
    for note in rig.notes:
        print(f"note: {note}")
    if args.out:
        print(f"wrote {args.out}")
    return 0


def _num(v) -> str:
    if v is None:
        return "-"
    return str(v) if isinstance(v, int) else f"{v:.4f}"
