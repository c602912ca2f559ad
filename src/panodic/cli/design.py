"""``panodic design``: how many cameras, how far, which lens (the paper's Fig. 2b analysis)."""

from __future__ import annotations

import json
import math

from panodic.design import (
    DesignSpec,
    analyse_design,
    analysis_to_dict,
    evaluate_setup,
    format_setup,
    format_table,
    plot_design,
    setup_to_dict,
)
from panodic.design.report import spec_to_dict
from panodic.errors import InputError

EPILOG = """examples:
  panodic design --diameter-mm 12.7 --magnification 0.18 --body-width-mm 107.5
  panodic design --diameter-mm 12.7 --cameras 4 --distance-mm 260 --focal-mm 7.6 --json
  panodic design --diameter-mm 2 --magnification 0.5 --plot design.png"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "design",
        description="Set-up design analysis for n cameras evenly spaced around a cylinder "
        "(METHODS §2). Without --distance-mm/--focal-mm it sweeps the camera count and recommends "
        "the fewest cameras, then the smallest distance, meeting the required common ROI; "
        "with them it scores that set-up.",
        epilog=EPILOG,
        formatter_class=__import__("argparse").RawDescriptionHelpFormatter,
    )
    p.add_argument("--diameter-mm", type=float, required=True, help="cylinder diameter, mm")
    p.add_argument(
        "--magnification", type=float, default=0.18, help="M = f/D kept in the sweep (0.18)"
    )
    p.add_argument(
        "--focal-range-mm",
        type=float,
        nargs=2,
        default=(5.0, 50.0),
        metavar=("MIN", "MAX"),
        help="lens focal range, mm (5 50)",
    )
    p.add_argument(
        "--sensor-px",
        type=int,
        nargs=2,
        default=(3264, 2448),
        metavar=("W", "H"),
        help="sensor size, px (3264 2448)",
    )
    p.add_argument("--pixel-um", type=float, default=1.4, help="pixel pitch, um (1.4)")
    p.add_argument(
        "--body-width-mm", type=float, default=107.5, help="camera body width, mm (107.5)"
    )
    p.add_argument(
        "--front-offset-mm", type=float, default=0.0, help="pinhole to body front, mm (0)"
    )
    p.add_argument(
        "--f-number", type=float, default=8.0, help="lens f-number for the depth of field (8)"
    )
    p.add_argument("--coc-px", type=float, default=2.0, help="circle of confusion, px (2)")
    p.add_argument(
        "--required-roi-deg", type=float, default=90.0, help="common ROI needed, deg (90)"
    )
    p.add_argument("--min-cameras", type=int, default=3, help="smallest camera count swept (3)")
    p.add_argument("--max-cameras", type=int, default=8, help="largest camera count swept (8)")
    p.add_argument(
        "--require-dof", action="store_true", help="the recommendation must also have enough DOF"
    )
    p.add_argument("--cameras", type=int, help="a fixed camera count")
    p.add_argument("--distance-mm", type=float, help="fixed working distance, pinhole to axis, mm")
    p.add_argument("--focal-mm", type=float, help="fixed focal length, mm (default M * D)")
    p.add_argument("--plot", metavar="FILE.png", help="write the Fig. 2b-style figure")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.set_defaults(func=run)


def spec_from_args(args, counts=None) -> DesignSpec:
    """Build the :class:`DesignSpec` from parsed arguments (degrees and um converted here)."""
    if counts is None:
        if args.min_cameras < 2 or args.max_cameras < args.min_cameras:
            raise InputError(
                "--min-cameras/--max-cameras must satisfy 2 <= min <= max; "
                f"got {args.min_cameras}, {args.max_cameras}"
            )
        counts = tuple(range(args.min_cameras, args.max_cameras + 1))
    if not math.isfinite(args.required_roi_deg) or not 0 <= args.required_roi_deg < 180:
        raise InputError(f"--required-roi-deg must be in [0, 180); got {args.required_roi_deg:g}")
    if not math.isfinite(args.pixel_um) or args.pixel_um <= 0:
        raise InputError(f"--pixel-um must be a positive number; got {args.pixel_um:g}")
    return DesignSpec(
        diameter_mm=args.diameter_mm,
        magnification=args.magnification,
        focal_range_mm=tuple(args.focal_range_mm),
        sensor_px=tuple(args.sensor_px),
        pixel_mm=args.pixel_um * 1e-3,
        body_width_mm=args.body_width_mm,
        front_offset_mm=args.front_offset_mm,
        f_number=args.f_number,
        coc_px=args.coc_px,
        required_roi_rad=math.radians(args.required_roi_deg),
        camera_counts=counts,
        require_dof=args.require_dof,
    )


def _fixed(args) -> int:
    if args.cameras is None:
        raise InputError(
            "a fixed set-up needs --cameras N together with --distance-mm and/or --focal-mm"
        )
    spec = spec_from_args(args)
    if args.distance_mm is None:
        if args.focal_mm <= 0:
            raise InputError(f"--focal-mm must be a positive number; got {args.focal_mm:g}")
        distance = args.focal_mm / spec.magnification  # D = f / M
    else:
        distance = args.distance_mm
    setup = evaluate_setup(spec, args.cameras, distance, args.focal_mm)
    if args.plot:
        counts = tuple(sorted(set(spec.camera_counts) | {args.cameras}))
        plot_design(analyse_design(spec_from_args(args, counts)), args.plot, setup=setup)
    if args.json:
        print(
            json.dumps(
                {
                    "format": "panodic-design-setup",
                    "version": 1,
                    "inputs": spec_to_dict(spec),
                    **setup_to_dict(setup),
                },
                indent=2,
            )
        )
    else:
        print(format_setup(setup, spec))
        if args.plot:
            print(f"figure: {args.plot}")
    return 0


def run(args) -> int:
    if args.distance_mm is not None or args.focal_mm is not None:
        return _fixed(args)
    if args.cameras is not None and args.cameras < 2:
        raise InputError(f"--cameras must be at least 2; got {args.cameras}")
    spec = spec_from_args(args, None if args.cameras is None else (args.cameras,))
    result = analyse_design(spec)
    if args.plot:
        plot_design(result, args.plot)
    if args.json:
        print(json.dumps(analysis_to_dict(result), indent=2))
    else:
        print(format_table(result))
        if args.plot:
            print(f"figure: {args.plot}")
    return 0
