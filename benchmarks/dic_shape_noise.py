"""Subset shape function × weighting × subset size: noise against the Cramér–Rao bound, bias,
spatial resolution, and the disparity noise of a real stereo pair.

Shape functions: zero order (u, v), first order (affine), second order (quadratic). Weighting:
uniform, or a Gaussian window of SD ``s × h`` on the ZNSSD residual and Hessian (h = half subset;
s = 0.5, 1.0). Prints

1. rendered speckle (tests/dic/_speckle.py) moved by (0.4, 0.25) px with white noise σ = 2 grey
   in both images, over R noise realisations: SD of u against the translation Cramér–Rao bound
   ``√2 σ / √Σ f_x²`` of the clean subset (no estimator can beat it), the bias (mean error of
   the same noise-free pair) and the IC-GN noise model's prediction;
2. DIC Challenge Sample14 (u = 0.1 px sine of growing frequency): the amplitude gain over the
   last third of the profile (the finest wavelengths, 10–20 px) — the spatial resolution;
3. MultiDIC's real stereo pair (cameras 201/202, speckled cylinder, DLT calibration): the
   matched points' distance to their epipolar line, whose scatter about a smooth fit (lattice
   Laplacian, step = subset, so neighbours share no pixel) is disparity noise, against the
   bound of the translation along the epipolar normal — with the sensor noise of the JPEG
   images (patch PCA) and with the noise the match itself shows (σ_eff from 1 − ZNCC: the two
   views differ by more than sensor noise).

Usage::

    python benchmarks/dic_shape_noise.py [--quick] [--sections rendered s14 stereo]
"""

from __future__ import annotations

import argparse
import pathlib
import pickle
import sys
import time
import warnings

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
sys.path.insert(0, str(ROOT / "tests" / "dic"))

from _speckle import Speckle, render  # noqa: E402

from panodic.design.image_noise import (  # noqa: E402
    estimate_noise_sigma,
    gradient_noise_gain,
    spline_gradients,
)
from panodic.design.subset_noise import point_noise, translation_limit  # noqa: E402
from panodic.dic import DICSettings, correlate  # noqa: E402
from panodic.dic.grid import grid_axes, grid_points  # noqa: E402
from panodic.io import read_image  # noqa: E402

ORDERS = (0, 1, 2)
WEIGHTS = (None, 1.0, 0.5)  # Gaussian SD as a fraction of the half subset; None = uniform


def _settings(subset, order, w, step):
    sigma = None if w is None else w * (subset // 2)
    return DICSettings(subset_size_px=subset, step_px=step, order=order, weight_sigma_px=sigma)


def _label(order, w):
    return f"{order}  {'uniform' if w is None else f'gauss {w:.1f}h'}"


def rendered(subsets, realisations):
    shape, sigma, shift = (256, 256), 2.0, (0.4, 0.25)
    pat = Speckle(shape, seed=7)
    ref = render(pat, shape)
    cur = render(pat, shape, lambda x, y: (shift[0] + 0 * x, shift[1] + 0 * y))
    gx, _ = spline_gradients(ref)
    rng = np.random.default_rng(11)
    noisy = [(ref + rng.normal(0, sigma, shape), cur + rng.normal(0, sigma, shape))
             for _ in range(realisations)]
    print(f"\n== rendered speckle {shape[1]}x{shape[0]}, sigma {sigma} grey, shift {shift} px, "
          f"{realisations} realisations")
    print(f"{'subset':>6} {'order  weighting':<17} {'SD u px':>9} {'CRB px':>8} {'SD/CRB':>7} "
          f"{'model/SD':>8} {'bias u px':>10}")
    for subset in subsets:
        xy = grid_points(shape, subset, 16)
        h = subset // 2
        keep = np.all((xy >= h + 6) & (xy <= shape[0] - 1 - h - 6), axis=1)
        xy = xy[keep]
        c = xy.astype(int)
        crb = np.sqrt(2) * sigma / np.sqrt([np.sum(gx[y - h:y + h + 1, x - h:x + h + 1] ** 2)
                                            for x, y in c])
        for order in ORDERS:
            for w in WEIGHTS:
                st = _settings(subset, order, w, 16)
                errs = [correlate(f, g, xy, settings=st, guess=np.zeros(2)) for f, g in noisy]
                e = np.concatenate([(r.u - shift[0])[r.valid] for r in errs])
                clean = correlate(ref, cur, xy, settings=st, guess=np.zeros(2))
                bias = np.mean(clean.u[clean.valid] - shift[0])
                model, _ = point_noise(noisy[0][0], xy, subset, sigma, order=order,
                                       weight_sigma_px=st.weight_sigma_px)
                sd, bound = np.std(e), np.sqrt(np.mean(crb**2))
                pred = np.sqrt(np.mean(model[np.isfinite(model)] ** 2))
                print(f"{subset:6d} {_label(order, w):<17} {sd:9.5f} {bound:8.5f} "
                      f"{sd / bound:7.3f} {pred / sd:8.3f} {bias:+10.5f}")


def sample14(subsets, rows_step):
    folder = DATA / "dic-challenge-1" / "Sample14"
    if not folder.exists():
        print("Sample14: data absent, skipped")
        return
    table = np.genfromtxt(folder / "Sample 14 Commanded Displacement.csv", delimiter=",",
                          skip_header=3)
    ref = read_image(folder / "Sample14 Reference.tif")
    cur = read_image(folder / "Sample 14 L3 Amp0.1.tif")
    gt_all = table[:, 3]
    rows = np.arange(200.0, 389.0, rows_step)
    print("\n== Sample14 L3 (u = 0.1 px sine, wavelength shrinking along x): amplitude gain and "
          "RMS error over the last third (shortest wavelengths)")
    print(f"{'subset':>6} {'order  weighting':<17} {'gain':>6} {'RMS px':>7}")
    for subset in subsets:
        h = subset // 2
        xs = np.arange(h + 6, ref.shape[1] - h - 6, 4, dtype=np.float64)
        gx, gy = np.meshgrid(xs, rows)
        xy = np.column_stack([gx.ravel(), gy.ravel()])
        gt = gt_all[xs.astype(int)]
        last = xs >= xs[0] + 2 * (xs[-1] - xs[0]) / 3
        for order in ORDERS:
            for w in WEIGHTS:
                res = correlate(ref, cur, xy, settings=_settings(subset, order, w, 4),
                                guess=np.zeros(2))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    u = np.nanmean(np.where(res.valid, res.u, np.nan).reshape(gx.shape), axis=0)
                gain = np.nansum(u[last] * gt[last]) / np.sum(gt[last] ** 2)
                rms = np.sqrt(np.nanmean((u[last] - gt[last]) ** 2))
                print(f"{subset:6d} {_label(order, w):<17} {gain:6.3f} {rms:7.4f}")


def _multidic():
    import cv2
    import scipy.io

    from panodic.calib.multidic import calibrate_multidic

    base = DATA / "multidic"
    cache = pathlib.Path("/tmp") / "panodic_multidic_calibration.pkl"
    if cache.exists():
        cal = pickle.loads(cache.read_bytes())
    else:
        cal = calibrate_multidic(base)
        cache.write_bytes(pickle.dumps(cal))
    speck = base / "speckledObjectImages"

    def grey(p):
        return cv2.imread(str(p), cv2.IMREAD_GRAYSCALE).astype(np.float64)

    a, b = grey(speck / "201" / "201_1.jpg"), grey(speck / "202" / "202_1.jpg")
    mask = scipy.io.loadmat(speck / "ROIMask_C_201_C_202.mat")["ROImask"] != 0
    r, c = np.nonzero(mask)
    y0, y1, x0, x1 = max(r.min() - 60, 0), r.max() + 60, max(c.min() - 450, 0), c.max() + 60
    return cal, a[y0:y1, x0:x1], b[y0:y1, x0:x1], mask[y0:y1, x0:x1], np.array([x0, y0], float)


def _fundamental(P1, P2):
    centre = np.linalg.svd(P1)[2][-1]
    e2 = P2 @ centre
    cross = np.array([[0, -e2[2], e2[1]], [e2[2], 0, -e2[0]], [-e2[1], e2[0], 0]])
    return cross @ P2 @ np.linalg.pinv(P1)


def stereo(subsets):
    if not (DATA / "multidic").exists():
        print("MultiDIC data absent, skipped")
        return
    cal, a, b, mask, off = _multidic()
    F = _fundamental(cal.cameras["201"].P, cal.cameras["202"].P)
    sigma = np.sqrt((estimate_noise_sigma(a, mask) ** 2 + estimate_noise_sigma(b) ** 2) / 2)
    gx, gy = spline_gradients(a)
    print(f"\n== MultiDIC stereo pair 201_1 -> 202_1: epipolar distance noise (lattice Laplacian, "
          f"step = subset) against the translation bound along the epipolar normal; sensor noise "
          f"{sigma:.2f} grey (patch PCA of the JPEGs)")
    print(f"{'subset':>6} {'order  weighting':<17} {'valid':>5} {'noise px':>9} "
          f"{'CRB px':>8} {'ratio':>6} {'sigma_eff':>9} {'ratio_eff':>9}")
    for subset in subsets:
        xs, ys = grid_axes(a.shape, subset, subset)
        X, Y = np.meshgrid(xs, ys)
        xy = np.column_stack([X.ravel(), Y.ravel()])
        h = subset // 2
        for order in ORDERS:
            for w in WEIGHTS:
                res = correlate(a, b, xy, settings=_settings(subset, order, w, subset), roi=mask)
                ok = res.valid
                u1 = cal.undistort("201", xy[ok] + off)
                u2 = cal.undistort("202", res.displaced_xy[ok] + off)
                line = np.column_stack([u1, np.ones(len(u1))]) @ F.T
                norm = np.hypot(line[:, 0], line[:, 1])
                d = np.full(len(xy), np.nan)
                d[ok] = np.sum(np.column_stack([u2, np.ones(len(u2))]) * line, axis=1) / norm
                f = d.reshape(X.shape)
                lap = f[1:-1, 1:-1] - 0.25 * (f[:-2, 1:-1] + f[2:, 1:-1] + f[1:-1, :-2]
                                              + f[1:-1, 2:])
                lap = lap[np.isfinite(lap)]
                # robust SD (wrong matches would dominate an RMS)
                noise = 1.4826 * np.median(np.abs(lap - np.median(lap))) / np.sqrt(1.25)
                cen = np.rint(xy[ok]).astype(int)
                bu, bv = translation_limit(gx, gy, cen, subset, sigma, gradient_noise_gain())
                n = line[:, :2] / norm[:, None]
                bn = np.sqrt(n[:, 0] ** 2 * bu**2 + n[:, 1] ** 2 * bv**2)
                crb = np.sqrt(np.mean(bn[np.isfinite(bn)] ** 2))
                var = np.array([a[y - h:y + h + 1, x - h:x + h + 1].var() for x, y in cen])
                s_eff = np.sqrt(np.median((1 - res.zncc[ok]) * var))
                crb_eff = crb * s_eff / sigma
                print(f"{subset:6d} {_label(order, w):<17} {ok.sum():5d} {noise:9.4f} "
                      f"{crb:8.4f} {noise / crb:6.2f} {s_eff:9.2f} {noise / crb_eff:9.2f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer realisations and subsets")
    ap.add_argument("--sections", nargs="+", default=["rendered", "s14", "stereo"])
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    subsets = (25, 41) if args.quick else (21, 25, 31, 41)
    if "rendered" in args.sections:
        rendered(subsets, 3 if args.quick else 8)
    if "s14" in args.sections:
        sample14(subsets, 40.0 if args.quick else 20.0)
    if "stereo" in args.sections:
        stereo(subsets)
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
