"""``panodic speckle IMAGE``: speckle quality, image noise, subset size for a noise target."""

from __future__ import annotations

import json

from panodic.design.speckle import CANDIDATE_SUBSETS, analyse_speckle, noise_map
from panodic.design.speckle_report import format_speckle, plot_noise_map, speckle_to_dict
from panodic.errors import InputError
from panodic.io.images import read_image, read_mask


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise InputError(
            f"--subsets must be comma-separated odd integers, e.g. 21,31,41; got {text!r}"
        ) from None
    if not sizes or any(n < 5 or n % 2 == 0 for n in sizes):
        raise InputError(f"--subsets must be odd integers >= 5; got {text!r}")
    return sizes


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "speckle",
        description="Judge a speckle image before a test: speckle size (autocorrelation), mean "
        "intensity gradient, contrast, saturation, image noise, and the displacement noise each "
        "subset size will give (SSSIG and the first-order ZNSSD IC-GN model), with the smallest "
        "subset that meets a target noise and a PNG map of the predicted noise.",
    )
    p.add_argument("image", metavar="IMAGE", help="reference speckle image (tif, png, ...)")
    p.add_argument("--roi", metavar="MASK", help="ROI mask image (nonzero = inside)")
    p.add_argument("--noise-sigma", type=float, metavar="S", help="image noise SD, grey levels")
    p.add_argument(
        "--noise-pair",
        metavar="IMAGE2",
        help="second image of the same static scene: noise = SD(I1 - I2) / sqrt(2)",
    )
    p.add_argument(
        "--reference-noise-sigma",
        type=float,
        metavar="S",
        help="noise of IMAGE itself when it differs (0 for an averaged reference)",
    )
    p.add_argument("--subsets", default="21,31,41", help="subset sizes to report, px (21,31,41)")
    p.add_argument(
        "--target-noise-px",
        type=float,
        default=0.01,
        metavar="T",
        help="displacement noise wanted, px (0.01): picks the recommended subset",
    )
    p.add_argument("--map", metavar="FILE.png", help="write the predicted-noise map")
    p.add_argument(
        "--map-subset",
        type=int,
        metavar="N",
        help="subset size of the map, px (default: the recommended one, else 31)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.noise_sigma is not None and args.noise_pair is not None:
        raise InputError("give either --noise-sigma or --noise-pair, not both")
    if args.map and not args.map.lower().endswith(".png"):
        raise InputError(f"--map writes a PNG; give a file name ending in .png, not {args.map!r}")
    sizes = _sizes(args.subsets)
    image = read_image(args.image)
    roi = read_mask(args.roi, image.shape[:2]) if args.roi else None
    second = read_image(args.noise_pair) if args.noise_pair else None
    rep = analyse_speckle(
        image,
        roi=roi,
        noise_sigma=args.noise_sigma,
        second_image=second,
        reference_noise_sigma=args.reference_noise_sigma,
        subset_sizes=sizes,
        candidate_subsets=CANDIDATE_SUBSETS,
        target_noise_px=args.target_noise_px,
    )
    data = speckle_to_dict(rep)
    if args.map:
        n = args.map_subset or rep.recommended_subset_px or 31
        centres, sigma = noise_map(
            image, n, rep.noise_sigma, roi=roi, reference_noise_sigma=rep.reference_noise_sigma
        )
        plot_noise_map(image, centres, sigma, n, args.map)
        data["map"] = {"file": str(args.map), "subset_size_px": n}
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(format_speckle(rep))
        if args.map:
            print(f"noise map ({data['map']['subset_size_px']} px subsets): {args.map}")
    return 0
