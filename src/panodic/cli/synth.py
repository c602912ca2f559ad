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
    from panodic.rigs import rig_names, rig_type
    from panodic.synth.scenes import STATES, samples_by_rig

    samples = samples_by_rig()
    own_states = {k: v for k in rig_names()
                  if (v := getattr(rig_type(k).scene_object(), "states", ()))}

    p = subparsers.add_parser(
        "synth",
        description=__doc__.splitlines()[0],
        epilog=__doc__.split("Examples::")[1].split("The rig's")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("rig", choices=rig_names(), help="rig type")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument(
        "--sample",
        help="sample name: " + "; ".join(f"{k}: {', '.join(v)}" for k, v in samples.items()),
    )
    p.add_argument(
        "--states",
        nargs="+",
        default=["ref", "inflate"],
        metavar="STATE",
        help=f"load states, from {', '.join(STATES)} and a rig's own ("
        + "; ".join(f"{k}: {', '.join(v)}" for k, v in own_states.items()) + ") (ref inflate)",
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
    p.add_argument(
        "--texture",
        choices=("isotropic", "prestretched"),
        default="isotropic",
        help="conical rig: the sample's speckle. isotropic (default): round dots on the wall, as "
        "an airbrush paints them (the mirror images them as circumferential streaks); "
        "prestretched: dots 12x narrower around the circumference so that they image round - "
        "NOT PHYSICAL (no lab can paint it), a convenience for matcher studies only",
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
                        "mm, half width +0.04 mm); panodic.toml describes the nominal bath, "
                        "ground_truth.h5 /as_built the real one")
    p.add_argument("--prism-stage-mm", type=_stage_positions, default=(), metavar="X,Y,Z;...",
                   help="biprism: also image the speckled prism in the filled bath moved by the "
                        "stage to these positions (mm, e.g. \"6,0,0;0,6,0\"; the rays / "
                        "depth_warp calibration; twin.json and panodic.toml get each position's "
                        "stage reading, the truth + 0.01 mm reading error)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def _stage_positions(text: str) -> tuple:
    """``"6,0,0;0,6,0"`` -> ((6, 0, 0), (0, 6, 0)) mm (argparse: a clear error otherwise)."""
    import argparse

    try:
        out = tuple(tuple(float(v) for v in item.split(",")) for item in text.split(";") if item)
    except ValueError:
        out = ((),)
    if not out or any(len(p) != 3 for p in out):
        raise argparse.ArgumentTypeError(f"{text!r}: give x,y,z in mm per position, positions "
                                         "separated by ';' (e.g. \"6,0,0;0,6,0\")")
    return out


def _build_rig(args):
    from panodic.rigs import rig_type

    cls = rig_type(args.rig).geometry
    fields = {f.name for f in dataclasses.fields(cls)}
    rig = cls()
    changes = {}
    for flag, value, field in (("--cameras", args.cameras, "n_cameras"),
                               ("--distance-mm", args.distance_mm, "distance_mm")):
        if value is not None:
            if field not in fields:
                raise InputError(f"{flag} does not apply to the {args.rig} rig")
            changes[field] = value
    if getattr(args, "bath_as_built", False):
        if "bath_error" not in fields:
            raise InputError(f"--bath-as-built applies to a rig with a bath; the {args.rig} rig "
                             "has none")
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
        texture=args.texture,
        prism_stage_mm=args.prism_stage_mm,
        progress=say,
    )
    extent = _sample_extent(rig, args)
    config = _write_config(rig, summary.out_dir, list(args.states), extent)
    from panodic.synth.scenes import scene_of

    describe = getattr(scene_of(rig), "describe_speckle", None)
    if describe is not None and extent:  # the dot size where the optics stretch it (conical)
        print(describe(rig, args.speckle_px, extent, args.texture))
    print(
        f"wrote {summary.n_images} images, ground_truth.h5, twin.json and {config.name} (the "
        "rig described in its [rig] tables) to "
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
    """The data set's ``panodic run`` configuration (:mod:`panodic.twin.dataset_config`: the
    rig's template with the images, the sample extent, matching sizes for the rig's scale)."""
    from panodic.twin.dataset_config import write_dataset_config

    return write_dataset_config(rig, out_dir, states, sample_extent)
