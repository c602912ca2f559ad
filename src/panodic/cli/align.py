"""``panodic align IMAGE_A IMAGE_B``: residual camera misalignment, rerun while turning a knob."""

from __future__ import annotations

import json

import numpy as np

from panodic.design.align import align_images, fit_similarity
from panodic.design.align_report import alignment_to_dict, format_alignment, plot_differences
from panodic.design.annulus import fit_annulus
from panodic.errors import InputError
from panodic.io.images import read_image, read_mask


def _xy(text: str, option: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(
            f"{option} must be two numbers X,Y in px, e.g. 1631.5,1223.5; got {text!r}"
        ) from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise InputError(f"{option} must be finite; got {text!r}")
    return x, y


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "align",
        description="Measure how image B is misaligned relative to image A: SIFT matches, RANSAC "
        "and least-squares similarity (shift of the centre pixel, rotation, scale), the RMS "
        "difference before/after, and for the conical rig the centre of the panoramic annulus "
        "relative to the cone-axis pixel; for the biprism rig each half of the sensor separately.",
    )
    p.add_argument("image_a", metavar="IMAGE_A", help="reference image")
    p.add_argument("image_b", metavar="IMAGE_B", help="image to compare")
    p.add_argument("--rig", choices=("conical", "biprism"), help="rig-specific checks")
    p.add_argument("--roi", metavar="MASK", help="mask (nonzero = inside) for the keypoints")
    p.add_argument(
        "--axis-px", metavar="X,Y", help="cone-axis pixel for --rig conical (image centre)"
    )
    p.add_argument("--pivot-px", metavar="X,Y", help="pivot of shift/rotation (image centre)")
    p.add_argument("--ratio", type=float, default=0.75, help="SIFT ratio test (0.75)")
    p.add_argument(
        "--sift-only",
        action="store_true",
        help="skip the grey-level refinement of the SIFT similarity",
    )
    p.add_argument("--diff", metavar="FILE.png", help="write the before/after difference image")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=run)


def _halves(al, width_px):
    """Similarity of each biprism half (left x < W/2, right x >= W/2) of image B relative to A."""
    xy_a, xy_b, pivot = al.matches_a, al.matches_b, al.fit.pivot_xy
    mid = width_px / 2.0
    out = {}
    for name, sel in (("left", xy_a[:, 0] < mid), ("right", xy_a[:, 0] >= mid)):
        out[name] = fit_similarity(xy_a[sel], xy_b[sel], pivot_xy=pivot)
    return out


def run(args) -> int:
    if not 0 < args.ratio < 1:
        raise InputError(f"--ratio must be in (0, 1); got {args.ratio:g}")
    if args.diff and not args.diff.lower().endswith(".png"):
        raise InputError(f"--diff writes a PNG; give a file name ending in .png, not {args.diff!r}")
    a = read_image(args.image_a)
    b = read_image(args.image_b)
    roi = read_mask(args.roi, a.shape[:2]) if args.roi else None
    pivot = _xy(args.pivot_px, "--pivot-px") if args.pivot_px else None
    axis = _xy(args.axis_px, "--axis-px") if args.axis_px else None
    if axis is not None and args.rig != "conical":
        raise InputError("--axis-px is used with --rig conical only")
    al = align_images(a, b, roi=roi, pivot_xy=pivot, ratio=args.ratio, refine=not args.sift_only)
    annuli = halves = None
    if args.rig == "conical":
        annuli = (fit_annulus(a, axis_xy=axis), fit_annulus(b, axis_xy=axis))
    elif args.rig == "biprism":
        halves = _halves(al, a.shape[1])
    if args.diff:
        plot_differences(al, args.diff)
    if args.json:
        data = alignment_to_dict(al, annuli=annuli, halves=halves)
        if args.diff:
            data["diff_file"] = str(args.diff)
        print(json.dumps(data, indent=2))
    else:
        print(format_alignment(al, annuli=annuli, halves=halves))
        if args.diff:
            print(f"difference image: {args.diff}")
    return 0
