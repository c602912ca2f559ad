"""Set-up design, speckle noise prediction and alignment: the figures behind issues #2 and #11.

Prints

1. ``design``: the paper's Fig. 2b case (12.7 mm post, M = 0.18, w = 107.5 mm): the recommended
   set-up and the best common ROI of four cameras; the Fig. 3 set-up (4 cameras, D = 260 mm,
   f = 7.6 mm); a Monte Carlo visibility count beside the closed form;
2. ``speckle``: DIC Challenge Sample3 / Sample4: the predicted displacement noise for 21 / 31 / 41
   px subsets (first-order ZNSSD IC-GN model, and the textbook sqrt(2) sigma / sqrt(SSSIG))
   beside the SD of u, v that panodic.dic measures on the zero- and 1 px-shift pairs, with the
   noise from the pair (Reference, X0.00) and from the reference image alone;
3. ``align``: SIFT similarity recovery on analytically warped speckle for random perturbations
   (max errors in shift px, rotation deg, scale).

Usage::

    python benchmarks/lab_helpers.py [--sections design speckle align] [--trials N]
"""

from __future__ import annotations

import argparse
import glob
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "dic-challenge-1"
sys.path.insert(0, str(ROOT / "tests" / "design"))

from panodic.design import DesignSpec, analyse_design, evaluate_setup  # noqa: E402
from panodic.design import geometry as geo  # noqa: E402


def design() -> None:
    spec = DesignSpec(diameter_mm=12.7, magnification=0.18, body_width_mm=107.5)
    res = analyse_design(spec)
    rec = res.recommended
    print("== design (paper Fig. 2b / Fig. 3) ==")
    print(
        f"recommended: {rec.n_cameras} cameras at D = {rec.distance_mm:.2f} mm "
        f"(paper: 5 at ~74 mm), common ROI {math.degrees(rec.common_roi_rad):.2f} deg (98.2)"
    )
    print(
        f"4 cameras, best common ROI over the feasible range: "
        f"{math.degrees(res.summary(4).max_common_roi_rad):.2f} deg (< 90)"
    )
    fig3 = evaluate_setup(spec, 4, 260.0, 7.6)
    print(
        f"Fig. 3: {math.degrees(fig3.common_roi_rad):.2f} deg (87.2), "
        f"{fig3.common_roi_px:.2f} px (129.3)"
    )
    from test_geometry import _monte_carlo

    for d, n, f in ((260.0, 4, 7.6), (74.0, 5, 13.32)):
        phi_mc, width_mc, _ = _monte_carlo(d, 2 * np.pi / n, f)
        phi = geo.common_roi_angle(d, 6.35, 2 * np.pi / n)
        print(
            f"Monte Carlo (2e6 points) D = {d:g}, n = {n}: {math.degrees(phi_mc):.3f} deg vs "
            f"closed form {math.degrees(phi):.3f} deg; width {width_mc:.2f} px vs "
            f"{geo.common_roi_width_px(d, 6.35, 2 * np.pi / n, f, 0.0014):.2f} px"
        )


def _robust_sd(v):
    med = np.median(v)
    mad = 1.4826 * np.median(np.abs(v - med))
    return float(np.std(v[np.abs(v - med) < 6 * mad]))


def speckle() -> None:
    import tifffile

    from panodic.design.image_noise import estimate_noise_sigma
    from panodic.design.speckle import analyse_speckle
    from panodic.dic import DICSettings, correlate

    print("== speckle: predicted vs measured displacement noise (px) ==")
    cases = {
        "Sample3": ("Sample3 Reference.tif", "Sample3-000", "Sample3-010"),
        "Sample4": ("Sample 4 Reference.tif", "Sample4-000", "Sample4-010"),
    }
    for sample, (ref_name, zero_pat, one_pat) in cases.items():
        root = DATA / sample
        if not root.exists():
            print(f"{sample}: data absent, skipped")
            continue
        ref = tifffile.imread(root / ref_name)
        zero = tifffile.imread(glob.glob(str(root / f"{zero_pat}*"))[0])
        one = tifffile.imread(glob.glob(str(root / f"{one_pat}*"))[0])
        pair = analyse_speckle(ref, second_image=zero)
        single = analyse_speckle(ref)
        print(
            f"{sample}: noise sigma {pair.noise_sigma:.3f} (pair), "
            f"{estimate_noise_sigma(ref):.3f} (reference alone), speckle "
            f"{pair.speckle_diameter_px:.2f} px, MIG {pair.mean_intensity_gradient:.2f}"
        )
        print(
            f"  {'subset':>6} {'model':>8} {'SSSIG':>8} {'model*':>8} {'DIC 0px':>8} "
            f"{'DIC 1px':>8} {'ratio':>6}   (model*: noise from the reference alone)"
        )
        for n in (21, 31, 41):
            meas = []
            for cur in (zero, one):
                r = correlate(
                    ref,
                    cur,
                    settings=DICSettings(
                        subset_size_px=n, step_px=8, zncc_min=0.0, order=1, interpolation="bspline5"
                    ),
                )
                meas.append(0.5 * (_robust_sd(r.u[r.valid]) + _robust_sd(r.v[r.valid])))
            s, t = pair.subset(n), single.subset(n)
            model = 0.5 * (s.sigma_u_px + s.sigma_v_px)
            print(
                f"  {n:>6} {model:>8.5f} {0.5 * (s.sssig_u_px + s.sssig_v_px):>8.5f} "
                f"{0.5 * (t.sigma_u_px + t.sigma_v_px):>8.5f} {meas[0]:>8.5f} {meas[1]:>8.5f} "
                f"{model / np.mean(meas):>6.3f}"
            )


def align(trials: int) -> None:
    from test_align import SIZE, _render, _similarity

    from panodic.design.align import align_images

    print("== align: similarity recovery on analytically warped speckle ==")
    rng = np.random.default_rng(5)
    n = int(0.03 * (SIZE + 120) ** 2)
    dots, amps = rng.uniform(-60, SIZE + 60, (n, 2)), rng.uniform(0.4, 1.0, n)
    pivot = np.array([(SIZE - 1) / 2, (SIZE - 1) / 2])
    a = np.rint(_render(dots, amps, 1.6)).clip(0, 255).astype(np.uint8)
    errs = []
    t0 = time.perf_counter()
    for _ in range(trials):
        shift = rng.uniform(-5, 5, 2)
        rot = rng.uniform(-3, 3)
        scale = 1 + rng.uniform(-5e-3, 5e-3)
        b = np.rint(_render(dots, amps, 1.6, _similarity(shift, rot, scale, pivot)))
        f = align_images(a, b.clip(0, 255).astype(np.uint8)).fit
        errs.append(
            (np.abs(f.shift_px - shift).max(), abs(f.rotation_deg - rot), abs(f.scale - scale))
        )
    e = np.array(errs)
    print(
        f"{trials} trials ({(time.perf_counter() - t0) / trials:.1f} s each): max |shift error| "
        f"{e[:, 0].max():.4f} px (0.05), |rotation error| {e[:, 1].max():.5f} deg (0.01), "
        f"|scale error| {e[:, 2].max():.2e} (1e-4)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--sections",
        nargs="+",
        default=["design", "speckle", "align"],
        choices=["design", "speckle", "align"],
    )
    ap.add_argument("--trials", type=int, default=5)
    args = ap.parse_args()
    if "design" in args.sections:
        design()
    if "speckle" in args.sections:
        speckle()
    if "align" in args.sections:
        align(args.trials)


if __name__ == "__main__":
    main()
