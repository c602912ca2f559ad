"""``panodic synth``: render a synthetic data set (images, calibration images, ground truth, rig).

Examples::

    panodic synth biprism --out data/biprism --sample post --states ref translate --scale 0.25
    panodic synth conical --out data/pdic --sample artery --states ref inflate
    panodic synth surround --out data/ring --cameras 5 --distance-mm 74 --focal-mm 13.32
    panodic synth biprism --out data/bath --bath-as-built --scale 0.5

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
    p.add_argument("--bath-as-built", action="store_true",
                   help="biprism: render through a real bath that differs from the nominal one "
                        "(offset 0.35/-0.25 mm, yaw 0.35 deg, tilt 0.05/-0.03 deg, wall -0.07 "
                        "mm, half width +0.04 mm); rig.json keeps the nominal bath, "
                        "ground_truth.h5 /as_built the real one")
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
    if getattr(args, "bath_as_built", False):
        if args.rig != "biprism":
            raise InputError("--bath-as-built applies to the biprism rig only")
        from panodic.rigs.biprism import BathError

        changes["bath_error"] = BathError()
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
    """A ``panodic run`` configuration for the data set: conical from
    :func:`panodic.pipelines.run_conical.write_conical_config` (subset, step and control points
    scaled to the sensor), the ring rigs from :func:`panodic.io.config.dataset_config_text`."""
    import json
    import pathlib

    from panodic.errors import ConfigError
    from panodic.io.config import load_config
    from panodic.io.config_templates import dataset_config_text

    out_dir = pathlib.Path(out_dir)
    if rig.kind == "conical" and sample_extent:
        from panodic.pipelines.run_conical import write_conical_config

        return write_conical_config(rig, out_dir, states, sample_extent)
    desc = out_dir / "rig.json"
    meta = json.loads(desc.read_text()).get("calibration", []) if desc.is_file() else []
    path = out_dir / "panodic.toml"
    path.write_text(dataset_config_text(rig, states, sample_extent, calibration_meta=meta))
    try:
        load_config(path)
    except ConfigError as exc:  # the calibration file is made later by `panodic calibrate`
        if "calibration.file" not in str(exc):
            raise
    return path
