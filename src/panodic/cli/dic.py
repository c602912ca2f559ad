"""``panodic dic``: 2-D subset DIC between two images, one CSV row per grid point.

Example::

    panodic dic ref.tif cur.tif --subset-px 31 --step-px 10 --out result.csv
    panodic dic ref.tif cur.tif --roi mask.png --order 2 --reverse-check-px 0.05 --seed features

The CSV has the columns ``x,y,u,v,ux,uy,vx,vy`` (``uxx,uxy,uyy,vxx,vxy,vyy`` follow with
``--order 2``; ``--order 0``, translation-only subsets, has no gradient columns), then
``zncc,valid,status,iterations,sd_u,sd_v``; ``valid`` is 1 or 0 and ``status`` names the reason
(``CONVERGED``, ``LOW_ZNCC``, ...). x, y, u, v in px (x = column, y = row, pixel centres at
integers), gradients dimensionless, second derivatives 1/px. ``sd_u``, ``sd_v`` are the
predicted SD of u and v at the point from the reference's texture and the image noise
(:func:`panodic.design.subset_noise.point_noise`, the IC-GN noise model of the chosen order; ``inf``
where the noise swamps the texture). The image noise is estimated from the speckled region of
the reference (:func:`panodic.design.image_noise.estimate_noise_sigma`: the background and the
framing do not enter) unless ``--noise-sigma`` gives it; on texture sharper than the pixel the
estimate takes in some texture and the prediction errs high (DIC Challenge Sample3: 2.5 grey on
its noise-free reference, sd_u 0.0087 px where the engine scatters by 0.0036 px): measure the
noise from two images of the static scene with ``panodic speckle IMAGE --noise-pair IMAGE2``.

Several current images make a sequence (``panodic dic ref.tif f1.tif f2.tif ... --out DIR``):
every frame is measured in the reference's points, started from the frames before, and with
``--incremental`` the reference moves to the previous frame where the solve degrades
(:mod:`panodic.cli.dic_sequence`, one CSV per frame).

Exit status: 0 when at least one point was measured, 2 for bad input (one line naming the file
or flag), 3 when no point could be measured (the CSV is still written, every row with its
status). The CSV is written (atomically) before anything is printed, so a reader that leaves
early (``panodic dic ... | head -1``) does not cost the results.
"""

from __future__ import annotations

import csv
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

from panodic.errors import InputError

_SECOND = ("uxx", "uxy", "uyy", "vxx", "vxy", "vyy")
#: Exit status of a run that measured no point at all (bad input is 2).
EXIT_NOTHING_MEASURED = 3


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "dic",
        description=__doc__.splitlines()[0],
        epilog="exit status: 0 = points measured, 2 = bad input, 3 = no point could be measured "
        "(the CSV is written all the same)",
    )
    p.add_argument("reference", help="reference image file (TIFF, PNG, JPEG, ...)")
    p.add_argument(
        "current",
        nargs="+",
        help="current (deformed) image file(s), same size as the reference; several: a sequence, "
        "each frame started from the one before (one CSV per frame in the --out folder)",
    )
    p.add_argument("--roi", metavar="MASK", help="ROI mask image (nonzero = inside)")
    p.add_argument("--subset-px", type=int, default=31, metavar="N", help="odd subset side (31)")
    p.add_argument("--step-px", type=int, default=10, metavar="S", help="grid step, px (10)")
    p.add_argument(
        "--order",
        type=int,
        choices=(0, 1, 2),
        default=1,
        help="shape function: 0 translation, 1 affine (default), 2 quadratic",
    )
    p.add_argument(
        "--weight-sigma-px",
        type=float,
        metavar="S",
        help="Gaussian subset weighting of SD S px (default: uniform); finer spatial resolution "
        "for more noise (benchmarks/dic_shape_noise.py prints the trade)",
    )
    p.add_argument(
        "--out",
        metavar="FILE.csv|DIR",
        help="write one row per point to this CSV file (a sequence: one CSV per current image, "
        "named after it, in this existing folder)",
    )
    p.add_argument(
        "--incremental",
        action="store_true",
        help="sequence: move the reference to the previous frame when the solve against it "
        "degrades (points lost, ZNCC falls); warps composed, errors accumulated per point",
    )
    p.add_argument(
        "--reverse-check-px",
        type=float,
        metavar="T",
        help="forward-backward check: points that do not return within T px are rejected",
    )
    p.add_argument(
        "--seed",
        choices=("auto", "fft", "features", "none"),
        default="auto",
        help="start values: FFT search, feature matches (large rotation), auto = FFT then features",
    )
    p.add_argument(
        "--interpolation", choices=("bspline5", "bspline3"), default="bspline5", help="B-spline"
    )
    p.add_argument("--zncc-min", type=float, default=0.9, help="ZNCC threshold (0.9)")
    p.add_argument(
        "--roi-fraction", type=float, default=0.95, help="subset fraction inside the ROI (0.95)"
    )
    p.add_argument(
        "--prefilter-sigma-px",
        type=float,
        default=0.0,
        metavar="S",
        help="Gaussian low-pass of both images before DIC, px (0 = none; ~0.8 for noisy images)",
    )
    p.add_argument(
        "--noise-sigma",
        type=float,
        metavar="G",
        help="image noise SD in grey levels for the sd_u / sd_v columns (default: estimated from "
        "the reference image)",
    )
    p.set_defaults(func=run)


def load_grey(path, role: str, shape=None) -> np.ndarray:
    """One image as float grey; a size other than ``shape`` raises InputError naming the file."""
    from panodic.dic.images import as_grey_float
    from panodic.io.images import read_image

    img = as_grey_float(read_image(path), f"{role} {path}")
    if shape is not None and img.shape != tuple(shape):
        raise InputError(
            f"the images differ in size: the reference is {shape[1]}x{shape[0]} px, {path} is "
            f"{img.shape[1]}x{img.shape[0]} px; DIC needs images of one camera"
        )
    return img


def load_inputs(args, settings):
    """The reference, the ROI and the grid of subset centres; every problem raises a
    PanodicError (one line, exit 2) before any work."""
    from panodic.dic.grid import grid_points
    from panodic.io.images import read_mask

    ref = load_grey(args.reference, "reference")
    n = args.subset_px
    if n > min(ref.shape):
        raise InputError(
            f"--subset-px {n} is larger than the {ref.shape[1]}x{ref.shape[0]} px image; "
            "use a smaller subset"
        )
    roi = None
    if args.roi:
        roi = read_mask(args.roi, shape=ref.shape)
        if not roi.any():
            raise InputError(f"the ROI mask {args.roi} is empty (no nonzero pixel)")
    xy = grid_points(
        ref.shape, settings.subset_size_px, settings.step_px, roi, settings.roi_fraction
    )
    if len(xy) == 0:
        where = f"inside the ROI {args.roi} " if roi is not None else ""
        raise InputError(
            f"no {settings.subset_size_px} px subset fits {where}at step {settings.step_px} px "
            f"(with {settings.roi_fraction:.0%} of its pixels inside); use a smaller subset or a "
            "larger ROI"
        )
    return ref, roi, xy


def _settings(args):
    from panodic.dic.settings import DICSettings

    return DICSettings(
        subset_size_px=args.subset_px,
        step_px=args.step_px,
        order=args.order,
        weight_sigma_px=args.weight_sigma_px,
        interpolation=args.interpolation,
        zncc_min=args.zncc_min,
        reverse_check_px=args.reverse_check_px,
        roi_fraction=args.roi_fraction,
        seed=args.seed,
        prefilter_sigma_px=args.prefilter_sigma_px,
    )


def columns(order: int) -> list[str]:
    """CSV column names for a result of shape-function ``order``."""
    params = ["u", "v"] + (["ux", "uy", "vx", "vy"] if order >= 1 else [])
    params += list(_SECOND) if order == 2 else []
    return ["x", "y", *params, "zncc", "valid", "status", "iterations", "sd_u", "sd_v"]


def write_csv(path, result, noise=None, extra=None) -> pathlib.Path:
    """Write a :class:`~panodic.dic.result.SubsetResult` as CSV, atomically (temp file + rename).

    ``noise``: ``(sd_u, sd_v)`` arrays, px, or None (empty columns). ``extra``: ``{column: (N,)
    values}`` appended after them.
    """
    from panodic.dic.result import PARAM_NAMES
    from panodic.dic.status import Status

    p = pathlib.Path(path)
    if not p.parent.exists():
        raise InputError(f"--out folder {p.parent} does not exist; create it first")
    names = PARAM_NAMES[result.params.shape[1]]
    order = result.order
    extra = {} if extra is None else extra
    cols = columns(order) + list(extra)
    index = {name: i for i, name in enumerate(names)}
    status_names = {int(s): s.name for s in Status}

    def sd(k):
        return ["", ""] if noise is None else [f"{noise[0][k]:.6g}", f"{noise[1][k]:.6g}"]

    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=".csv", dir=p.parent)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for k in range(len(result)):
                row = [f"{result.xy[k, 0]:.10g}", f"{result.xy[k, 1]:.10g}"]
                row += [f"{result.params[k, index[c]]:.10g}" for c in cols[2 : 2 + len(names)]]
                st = int(result.status[k])
                row += [
                    f"{result.zncc[k]:.8f}",
                    "1" if result.valid[k] else "0",
                    status_names.get(st, str(st)),
                    str(int(result.iterations[k])),
                    *sd(k),
                    *(str(values[k]) for values in extra.values()),
                ]
                w.writerow(row)
        os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return p


def summary(result, seconds: float, noise=None) -> str:
    """A few lines describing a result: counts by status, displacement statistics, predicted
    noise, speed."""
    n = len(result)
    ok = result.valid
    lines = [f"points: {n}, valid: {int(ok.sum())} ({100.0 * ok.mean() if n else 0:.1f} %)"]
    counts = result.status_counts()
    lines.append("status: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if ok.any():
        u, v, z = result.u[ok], result.v[ok], result.zncc[ok]
        lines.append(
            f"u px: mean {u.mean():+.4f} sd {u.std():.4f} [{u.min():+.3f}, {u.max():+.3f}]; "
            f"v px: mean {v.mean():+.4f} sd {v.std():.4f} [{v.min():+.3f}, {v.max():+.3f}]"
        )
        lines.append(f"zncc: median {np.median(z):.4f}, min {z.min():.4f}")
        if noise is not None:
            su, sv = noise[0][ok], noise[1][ok]
            weak = ~(np.isfinite(su) & np.isfinite(sv))
            if (~weak).any():
                lines.append(
                    f"predicted noise px (sd_u, sd_v): median {np.median(su[~weak]):.4f}, "
                    f"{np.median(sv[~weak]):.4f}; {int(weak.sum())} valid points with texture "
                    "below the noise"
                )
    rate = n / seconds if seconds > 0 else float("inf")
    lines.append(f"time: {seconds:.2f} s ({rate:,.0f} points/s)")
    return "\n".join(lines)


def say(text: str = "", err: bool = False) -> None:
    """Print a line; when the reader of stdout has left (``panodic dic ... | head -1``) the rest
    of the output goes to the null device and the work goes on (the CSV is still written)."""
    stream = sys.stderr if err else sys.stdout
    try:
        print(text, file=stream, flush=True)
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stream.fileno())
        os.close(devnull)


def nothing_measured(result) -> str:
    """The one-line message of a run with no valid point (the CLI exits with status 3)."""
    counts = ", ".join(f"{k} {v}" for k, v in sorted(result.status_counts().items()))
    return (
        f"no point could be measured (0 of {len(result)} valid: {counts}); if the current image "
        "is far more deformed than the reference, follow it through intermediate images with "
        "--incremental, or try a larger --subset-px or --seed features"
    )


def run(args) -> int:
    sigma_given = args.noise_sigma
    if sigma_given is not None and not (np.isfinite(sigma_given) and sigma_given >= 0):
        raise InputError(f"--noise-sigma must be a grey-level SD >= 0; got {sigma_given}")
    settings = _settings(args)
    if len(args.current) > 1 or args.incremental:
        from panodic.cli.dic_sequence import run_sequence

        return run_sequence(args, settings)
    ref, roi, xy = load_inputs(args, settings)
    cur = load_grey(args.current[0], "current", ref.shape)
    import warnings

    from panodic.dic.api import correlate

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # a run without any converged seed is reported below, with its exit status
        warnings.filterwarnings("ignore", message="no seed point converged")
        result = correlate(ref, cur, xy, settings=settings, roi=roi)
    seconds = time.perf_counter() - t0
    from panodic.design.image_noise import estimate_noise_sigma
    from panodic.design.subset_noise import point_noise

    sigma = sigma_given if sigma_given is not None else estimate_noise_sigma(ref, roi)
    noise = point_noise(ref, result.xy, settings.subset_size_px, sigma, settings.spline_degree,
                        settings.order, settings.weight_sigma_px)
    # the file first: whatever happens to stdout afterwards, the results are on disk
    path = write_csv(args.out, result, noise) if args.out else None
    source = "given" if sigma_given is not None else "estimated from the reference's speckle"
    say(f"image noise: {sigma:.3f} grey levels ({source})")
    say(summary(result, seconds, noise))
    if path is not None:
        say(f"wrote {path} ({len(result)} rows)")
    else:
        say("(no --out FILE.csv given: per-point results not written)", err=True)
    if not result.valid.any():
        say(f"panodic dic: error: {nothing_measured(result)}", err=True)
        return EXIT_NOTHING_MEASURED
    return 0
