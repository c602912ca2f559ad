"""``panodic synth``: render a synthetic data set (images, calibration images, ground truth, rig).

Examples::

    panodic synth biprism --out data/biprism --sample post --states ref translate --scale 0.25
    panodic synth conical --out data/pdic --sample artery --states ref inflate
    panodic synth surround --out data/ring --cameras 5 --distance-mm 74 --focal-mm 13.32

The rig's paper defaults apply unless overridden; ``--scale F`` renders F times the pixels per
side with the same field of view (F < 1 for fast tests).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from panodic.errors import InputError


def register(subparsers) -> None:
    from panodic.synth.scenes import SAMPLES, STATES

    p = subparsers.add_parser(
        "synth",
        help="render a synthetic data set with ground truth through a rig (digital twin)",
        description=__doc__.splitlines()[0],
        epilog=__doc__.split("Examples::")[1].split("The rig's")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rig", choices=sorted(SAMPLES), help="rig type")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument(
        "--sample",
        help="sample name: " + "; ".join(f"{k}: {', '.join(v)}" for k, v in SAMPLES.items()),
    )
    p.add_argument(
        "--states",
        nargs="+",
        default=["ref", "inflate"],
        metavar="STATE",
        help=f"load states, from {', '.join(STATES)} (ref inflate)",
    )
    p.add_argument(
        "--scale",
        type=float,
        default=1.0,
        metavar="F",
        help="pixels per side relative to the real sensor (1.0)",
    )
    p.add_argument("--supersample", type=int, default=2, metavar="N", help="N x N rays/pixel (2)")
    p.add_argument(
        "--noise",
        type=float,
        default=0.005,
        metavar="SIGMA",
        help="sensor noise, fraction of full range (0.005)",
    )
    p.add_argument("--bit-depth", type=int, choices=(8, 16), default=8, help="image bit depth")
    p.add_argument(
        "--speckle-px",
        type=float,
        default=4.0,
        metavar="PX",
        help="speckle dot size in image pixels (4)",
    )
    p.add_argument("--seed", type=int, default=0, help="texture and noise seed (0)")
    p.add_argument("--no-calibration", action="store_true", help="skip calibration images")
    p.add_argument(
        "--board-poses", type=int, default=5, metavar="N", help="checkerboard poses per camera (5)"
    )
    p.add_argument("--cameras", type=int, metavar="N", help="camera count (surround/biprism)")
    p.add_argument("--distance-mm", type=float, help="camera distance from the axis")
    p.add_argument("--focal-mm", type=float, help="lens focal length")
    p.add_argument("--defocus", action="store_true",
                   help="thin-lens depth-of-field blur (lens f-number, focus on the sample axis)")
    p.add_argument("--blur-px", type=float, default=0.0, metavar="SIGMA",
                   help="Gaussian MTF blur of every image, px (0)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def _build_rig(args):
    from panodic.rigs import RIGS

    cls = RIGS[args.rig]
    rig = cls()
    changes = {}
    if args.cameras is not None:
        if args.rig == "conical":
            raise InputError("--cameras: the conical rig always has 4 cameras")
        changes["n_cameras"] = args.cameras
    if args.distance_mm is not None:
        if args.rig == "conical":
            raise InputError("--distance-mm does not apply to the conical rig")
        changes["distance_mm"] = args.distance_mm
    if args.focal_mm is not None:
        changes["lens"] = dataclasses.replace(rig.lens, focal_length_mm=args.focal_mm)
    if changes:
        rig = dataclasses.replace(rig, **changes)
    if args.scale <= 0:
        raise InputError(f"--scale must be positive; got {args.scale}")
    return rig.scaled(args.scale) if args.scale != 1.0 else rig


def run(args) -> int:
    from panodic.synth.dataset import write_dataset

    rig = _build_rig(args)
    say = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    summary = write_dataset(
        rig,
        args.out,
        sample=args.sample,
        states=tuple(args.states),
        supersample=args.supersample,
        noise_sigma=args.noise,
        bit_depth=args.bit_depth,
        speckle_px=args.speckle_px,
        seed=args.seed,
        calibration=not args.no_calibration,
        n_board_poses=args.board_poses,
        defocus=args.defocus,
        blur_sigma_px=args.blur_px,
        progress=say,
    )
    config = _write_config(rig, summary.out_dir, list(args.states), _sample_extent(rig, args))
    print(
        f"wrote {summary.n_images} images, ground_truth.h5, rig.json and {config.name} to "
        f"{summary.out_dir} in {summary.seconds:.1f} s"
    )
    return 0


def _sample_extent(rig, args):
    """(radius_mm, z_low_mm, z_high_mm) of the reference sample, for the run configuration."""
    import numpy as np

    from panodic.synth.scenes import make_sample

    sample = make_sample(rig, args.sample, speckle_px=args.speckle_px, seed=args.seed)
    pts = sample.bounding_points()
    radius = float(np.median(np.hypot(pts[:, 0], pts[:, 1])))
    z0, z1 = float(pts[:, 2].min()), float(pts[:, 2].max())
    trim = 0.05 * (z1 - z0)  # stay off the open ends (the ligatures of a real sample)
    return radius, z0 + trim, z1 - trim


def _write_config(rig, out_dir, states, sample_extent=None):
    """A ``panodic run`` configuration for the data set (from the commented template)."""
    import pathlib
    import re

    from panodic.errors import ConfigError
    from panodic.io.config import load_config, template

    text = template(rig.kind)
    cams = ", ".join(f'"cam{k + 1}"' for k in range(rig.n_cameras))
    sts = ", ".join(f'"{s}"' for s in states)
    subs = [
        (r'^pattern = "[^"]*"', 'pattern = "images/{state}/{camera}.tif"'),
        (r"^cameras = \[[^\]]*\]", f"cameras = [{cams}]"),
        (r"^states = \[[^\]]*\]", f"states = [{sts}]"),
        (r'^reference_state = "[^"]*"', f'reference_state = "{states[0]}"'),
    ]
    for pattern, repl in subs:
        text, n = re.subn(pattern, lambda _m, r=repl: r, text, count=1, flags=re.M)
        if n != 1:
            raise InputError(f"the configuration template changed ({pattern!r} not found)")
    if rig.kind == "conical":
        subs_c = [(r'^sample_radius_mm = [^#\n]*',
                   f"sample_radius_mm = {sample_extent[0]:.6g}     "),
                  (r'^sample_z_range_mm = \[[^\]]*\]',
                   f"sample_z_range_mm = [{sample_extent[1]:.6g}, {sample_extent[2]:.6g}]")]
        for pattern, repl in subs_c:
            text, n = re.subn(pattern, lambda _m, r=repl: r, text, count=1, flags=re.M)
            if n != 1:
                raise InputError(f"the configuration template changed ({pattern!r} not found)")
    if rig.kind in ("biprism", "surround"):
        text = _ring_config(text, rig, pathlib.Path(out_dir), sample_extent)
    path = pathlib.Path(out_dir) / "panodic.toml"
    path.write_text(text)
    try:
        load_config(path)
    except ConfigError as exc:  # the calibration file is made later by `panodic calibrate`
        if "calibration.file" not in str(exc):
            raise
    return path


#: Axial extent measured by a synth data set's configuration (the central part of the 80 mm
#: sample, as the biprism demo; widen rig.sample_z_range_mm to measure more).
RING_Z_RANGE_MM = (-8.0, 8.0)


def _set_key(text: str, key: str, value: str) -> str:
    """Replace the value of the first line ``key = ...`` (keeping its comment)."""
    import re

    pattern = rf"^{re.escape(key)} = (\[[^\]]*\]|\"[^\"]*\"|[^\s#]+)"
    text, n = re.subn(pattern, lambda _m: f"{key} = {value}", text, count=1, flags=re.M)
    if n != 1:
        raise InputError(f"the configuration template changed ({key!r} not found)")
    return text


def _ring_config(text: str, rig, out_dir, sample_extent, z_range_mm=RING_Z_RANGE_MM) -> str:
    """Biprism / surround keys of a synth data set's configuration: sample extent, calibration
    images written by ``write_dataset``, checkerboard geometry from rig.json, matching sizes in
    pixels for the rig's scale (1.9 mm subsets, 0.5 mm step: the paper's 42 px / 11 px)."""
    import json

    radius = sample_extent[0] if sample_extent else 7.5
    text = _set_key(text, "sample_radius_mm", f"{radius:.6g}")
    text = _set_key(text, "sample_z_range_mm", f"[{z_range_mm[0]:g}, {z_range_mm[1]:g}]")
    boards = []
    desc = out_dir / "rig.json"
    if desc.is_file():
        boards = [c for c in json.loads(desc.read_text()).get("calibration", [])
                  if c.get("target") == "checkerboard" and "square_mm" in c]
    if boards:
        cols, rows = boards[0]["inner_corners"]
        text = _set_key(text, "intrinsics", '"checkerboard"')
        text = _set_key(text, "checkerboard_inner_corners", f"[{cols}, {rows}]")
        text = _set_key(text, "checkerboard_square_mm", f"{boards[0]['square_mm']:.6g}")
    mm_per_px = rig.mm_per_px()
    subset = max(11, int(round(1.9 / mm_per_px)) | 1)
    step = max(2, int(round(0.5 / mm_per_px)))
    text = _set_key(text, "subset_size_px", str(subset))
    text = _set_key(text, "step_px", str(step))
    if rig.kind == "surround":  # views 90 degrees apart: strongly foreshortened matches
        text = _set_key(text, "zncc_min", "0.8")
    return text
