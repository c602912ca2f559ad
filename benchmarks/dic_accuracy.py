"""Accuracy of panodic's subset DIC: DIC Challenge 1.0 and rendered speckle with known answers.

Prints

1. DIC Challenge Sample3 (shifts 0.0–1.0 px in the file names): mean and SD of the u and v error
   per shift at subset 31 / step 10, and the S-curve amplitude of the real images;
2. Sample1 and Sample2 (frame k moved by (+0.05 k, −0.05 k) px): mean / SD error per frame, and
   for Sample2 the RMS of the frame means against the whole-frame noise limit of the images
   (:func:`panodic.design.subset_noise.translation_limit`): Sample2's, 0.005 px, is above the
   0.003 px bound;
3. Sample14 (u = 0.1 px sine of growing frequency): RMS error of the row-averaged u(x) profile
   against the commanded table per level (L1, L3, L5) and subset (21, 31, 41), over the whole
   profile and its last (highest-frequency) third, and the amplitude gain there;
4. the noise limit on rendered speckle (σ = 2 grey levels, 31 px subsets, first and second order):
   displacement SD against the bound √2 σ / √(Σ f_x²) (Wang et al. 2007), as a ratio;
5. the interpolation bias S-curve on rendered speckle (sub-pixel shifts 0–1 px), quintic and cubic.

Issue #3 bounds are shown beside the figures. The real data are read from ``../shared/data``
(sections whose data are absent are skipped). Usage::

    python benchmarks/dic_accuracy.py [--quick] [--sections s3 s12 s14 noise scurve]
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys
import time
import warnings

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "dic-challenge-1"
sys.path.insert(0, str(ROOT / "tests" / "dic"))

from panodic.design.image_noise import estimate_noise_sigma  # noqa: E402
from panodic.dic import DICSettings, correlate, grid_points  # noqa: E402
from panodic.io import read_image  # noqa: E402


def _interior(shape, subset, step, margin=3):
    xy = grid_points(shape, subset, step)
    lo = subset // 2 + margin
    keep = (
        (xy >= lo).all(axis=1) & (xy[:, 0] <= shape[1] - 1 - lo) & (xy[:, 1] <= shape[0] - 1 - lo)
    )
    return xy[keep]


def _stats(ref, cur, gt, subset=31, step=10, zncc_min=0.9, prefilter=0.0):
    st = DICSettings(
        subset_size_px=subset, step_px=step, zncc_min=zncc_min, prefilter_sigma_px=prefilter
    )
    res = correlate(ref, cur, _interior(ref.shape, subset, step), settings=st)
    ok = res.valid
    eu, ev = res.u[ok] - gt[0], res.v[ok] - gt[1]
    nan = float("nan")
    if not ok.any():
        return nan, nan, nan, nan, 0.0
    return eu.mean(), eu.std(), ev.mean(), ev.std(), ok.mean()


def sample3(step, prefilter=0.0):
    folder = DATA / "Sample3"
    if not folder.exists():
        print("Sample3: data absent, skipped")
        return
    ref = read_image(folder / "Sample3 Reference.tif")
    print(
        f"\n== DIC Challenge Sample3, subset 31, step {step}, prefilter {prefilter} px "
        "(bound |mean| <= 0.003, SD <= 0.01 px)"
    )
    print(f"{'shift':>6} {'mean u':>9} {'sd u':>8} {'mean v':>9} {'sd v':>8} {'valid':>6}")
    means = []
    for path in sorted(folder.glob("Sample3-*.tif")):
        m = re.search(r"X(-?[\d.]+) Y(-?[\d.]+)", path.name)
        sx, sy = float(m.group(1)), float(m.group(2))
        mu, su, mv, sv, frac = _stats(
            ref, read_image(path), (sx, sy), step=step, prefilter=prefilter
        )
        means.append((mu, mv))
        flag = (
            "" if max(abs(mu), abs(mv)) <= 0.003 and max(su, sv) <= 0.01 else "  <-- out of bound"
        )
        print(f"{sx:6.2f} {mu:+9.5f} {su:8.5f} {mv:+9.5f} {sv:8.5f} {frac:6.3f}{flag}")
    m = np.array(means)
    print(
        f"S-curve amplitude (max - min)/2 of the mean error: u {np.ptp(m[:, 0]) / 2:.5f} px, "
        f"v {np.ptp(m[:, 1]) / 2:.5f} px"
    )


def frames(sample, prefix, step, zncc_min, prefilter=0.0):
    folder = DATA / sample
    if not folder.exists():
        print(f"{sample}: data absent, skipped")
        return
    ref = read_image(folder / f"{prefix}_00.tif")
    print(
        f"\n== DIC Challenge {sample}, subset 31, step {step}, zncc_min {zncc_min}, prefilter "
        f"{prefilter} px (bound |mean| <= 0.003 px)"
    )
    print(
        f"{'frame':>5} {'gt u':>6} {'mean u':>9} {'sd u':>8} {'mean v':>9} {'sd v':>8} {'valid':>6}"
    )
    worst, means = 0.0, []
    for k in range(1, 21):
        gt = (0.05 * k, -0.05 * k)
        mu, su, mv, sv, frac = _stats(
            ref,
            read_image(folder / f"{prefix}_{k:02d}.tif"),
            gt,
            step=step,
            zncc_min=zncc_min,
            prefilter=prefilter,
        )
        worst = max(worst, abs(mu), abs(mv)) if np.isfinite(mu) else float("inf")
        means.append((mu, mv))
        print(f"{k:5d} {gt[0]:6.2f} {mu:+9.5f} {su:8.5f} {mv:+9.5f} {sv:8.5f} {frac:6.3f}")
    print(
        f"{sample}: worst |mean error| {worst:.5f} px ({'meets' if worst <= 0.003 else 'MISSES'} "
        "the 0.003 px bound)"
    )
    if sample == "Sample2":
        sample2_limit(folder, ref, step, means)


def sample2_limit(folder, ref, step, means):
    """What Sample2 allows: the Cramér-Rao limit of a translation over the area the subsets
    cover. Its frames 00 and 20 show the same pattern at the same contrast moved by exactly
    (+1, -1) px, so their difference is the noise (Sample1 changes its contrast between frames)."""
    from test_challenge import sample2_whole_frame_limit

    limit, sigma = sample2_whole_frame_limit(folder, step)
    rms = np.sqrt(np.nanmean(np.square(means), axis=0))
    print(
        f"Sample2: image noise {sigma:.3f} grey (frames 00/20; one image: "
        f"{estimate_noise_sigma(ref):.3f}); whole-frame noise limit u {limit[0]:.5f} v "
        f"{limit[1]:.5f} px; RMS of the frame means u {rms[0]:.5f} v {rms[1]:.5f} px = "
        f"{rms[0] / limit[0]:.2f}x / {rms[1] / limit[1]:.2f}x the limit"
    )


def sample14(rows_step):
    folder = DATA / "Sample14"
    if not folder.exists():
        print("Sample14: data absent, skipped")
        return
    table = np.genfromtxt(
        folder / "Sample 14 Commanded Displacement.csv", delimiter=",", skip_header=3
    )
    cmd = {"L1": table[:, 1], "L3": table[:, 3], "L5": table[:, 5]}
    ref = read_image(folder / "Sample14 Reference.tif")
    rows = np.arange(200.0, 389.0, rows_step)
    print(
        f"\n== DIC Challenge Sample14 (u = 0.1 px sine, frequency growing along x), u(x) averaged "
        f"over {len(rows)} rows, x step 4 px, zero start"
    )
    print(
        f"{'level':>5} {'subset':>6} {'RMS px':>8} {'RMS last 1/3':>12} {'gain last 1/3':>13} "
        f"{'valid':>6}"
    )
    for level in ("L1", "L3", "L5"):
        cur = read_image(folder / f"Sample 14 {level} Amp0.1.tif")
        for subset in (21, 31, 41):
            h = subset // 2
            xs = np.arange(h + 1, ref.shape[1] - h - 1, 4, dtype=np.float64)
            gx, gy = np.meshgrid(xs, rows)
            xy = np.column_stack([gx.ravel(), gy.ravel()])
            res = correlate(
                ref, cur, xy, settings=DICSettings(subset_size_px=subset), guess=np.zeros(2)
            )
            with warnings.catch_warnings():  # x columns at the border may have no valid point
                warnings.simplefilter("ignore", RuntimeWarning)
                u = np.nanmean(np.where(res.valid, res.u, np.nan).reshape(gx.shape), axis=0)
            gt = cmd[level][xs.astype(int)]
            last = xs >= xs[0] + 2 * (xs[-1] - xs[0]) / 3
            rms = np.sqrt(np.nanmean((u - gt) ** 2))
            rms_last = np.sqrt(np.nanmean((u[last] - gt[last]) ** 2))
            gain = np.nansum(u[last] * gt[last]) / np.sum(gt[last] ** 2)
            print(
                f"{level:>5} {subset:6d} {rms:8.4f} {rms_last:12.4f} {gain:13.3f} "
                f"{res.valid.mean():6.3f}"
            )


def noise_limit(realisations):
    from _speckle import Speckle, render

    from panodic.dic.interpolation import SplineImage

    shape, sigma, shift = (256, 256), 2.0, (0.4, 0.25)
    pat = Speckle(shape, seed=7)
    ref = render(pat, shape)
    clean = render(pat, shape, lambda x, y: (shift[0] + 0 * x, shift[1] + 0 * y))
    gx = SplineImage.from_image(ref, 5).gx
    rng = np.random.default_rng(11)
    noisy = [
        (ref + rng.normal(0, sigma, shape), clean + rng.normal(0, sigma, shape))
        for _ in range(realisations)
    ]
    print(
        f"\n== Noise limit: rendered speckle {shape[1]}x{shape[0]}, sigma {sigma} grey, shift "
        f"{shift} px, {realisations} noise realisations (bound: first order <= 1.15 x)"
    )
    print(f"{'subset':>6} {'order':>5} {'SD u px':>9} {'bound px':>9} {'ratio':>6}")
    for subset in (21, 31, 41):
        h = subset // 2
        for order in (1, 2):
            st = DICSettings(subset_size_px=subset, step_px=16, order=order)
            xy = _interior(shape, subset, 16)
            errs = []
            for f, g in noisy:
                r = correlate(f, g, xy, settings=st)
                errs.append((r.u - shift[0])[r.valid])
            b = np.array(
                [
                    np.sqrt(2)
                    * sigma
                    / np.sqrt(
                        np.sum(gx[int(y) - h : int(y) + h + 1, int(x) - h : int(x) + h + 1] ** 2)
                    )
                    for x, y in xy
                ]
            )
            sd, bound = np.std(np.concatenate(errs)), np.sqrt(np.mean(b**2))
            print(f"{subset:6d} {order:5d} {sd:9.5f} {bound:9.5f} {sd / bound:6.3f}")


def s_curve():
    from _speckle import Speckle, render

    shape = (192, 192)
    pat = Speckle(shape, seed=3)
    ref = render(pat, shape)
    shifts = np.linspace(0.0, 1.0, 11)
    curs = [render(pat, shape, lambda x, y, s=s: (s + 0 * x, 0.5 * s + 0 * y)) for s in shifts]
    print(
        "\n== Interpolation bias (S-curve), rendered noise-free speckle, subset 31, step 8, "
        "shift (s, s/2) px (bound: amplitude <= 0.001 px)"
    )
    print(f"{'shift':>6} " + " ".join(f"{n:>12}" for n in ("quintic u", "cubic u")))
    errs = {}
    for interp in ("bspline5", "bspline3"):
        st = DICSettings(subset_size_px=31, step_px=8, interpolation=interp)
        xy = _interior(shape, 31, 8)
        errs[interp] = np.array(
            [
                np.mean((r := correlate(ref, c, xy, settings=st)).u[r.valid]) - s
                for s, c in zip(shifts, curs, strict=True)
            ]
        )
    for i, s in enumerate(shifts):
        print(f"{s:6.2f} {errs['bspline5'][i]:+12.5f} {errs['bspline3'][i]:+12.5f}")
    print(
        "amplitude (max - min)/2: "
        + ", ".join(f"{k} {np.ptp(v) / 2:.5f} px" for k, v in errs.items())
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grids, fewer realisations")
    ap.add_argument("--sections", nargs="+", default=["s3", "s12", "s14", "noise", "scurve"])
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if "s3" in args.sections:
        sample3(step=20 if args.quick else 10)
        # a light low-pass trades a little noise for less bias (the images' own S-curve)
        sample3(step=20 if args.quick else 10, prefilter=0.6)
    if "s12" in args.sections:
        frames("Sample1", "trxy_s2", 20 if args.quick else 10, 0.9)
        # Sample2 is dark and noisy: the exact match has ZNCC ~0.72, so accept from 0.5
        frames("Sample2", "trs2_b8", 20 if args.quick else 10, 0.5)
        # ... and converges everywhere only after a light low-pass
        frames("Sample2", "trs2_b8", 20 if args.quick else 10, 0.5, prefilter=0.8)
    if "s14" in args.sections:
        sample14(rows_step=40.0 if args.quick else 10.0)
    if "noise" in args.sections:
        noise_limit(2 if args.quick else 6)
    if "scurve" in args.sections:
        s_curve()
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
