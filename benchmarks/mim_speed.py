"""Time one full MIM match of ~40,000 points between two 3264 x 2448 images (issue #6).

The target is rendered from the analytic speckle under a smooth non-affine map (~8 % strain with
a gradient, 4 deg rotation, quadratic terms; no interpolation of the reference), so the printed
RMS error is against the exact correspondence.

Usage: python benchmarks/mim_speed.py [--order 1|2] [--subset 31]
       python benchmarks/mim_speed.py --fit [--points N]
       python benchmarks/mim_speed.py --sift [--targets 3]

``--fit`` times only the robust spline-field fit of MIM (``morph.field.robust_fit_field``) in the
conical rig's polar frame (10 x 24 control points, psi periodic) and MIM's default 8 x 8 frame,
against the dense normal equations + ``numpy.linalg.solve`` it replaced (kept here as the
reference), in the same run, with the largest difference of the fitted fields.

``--sift`` times MIM's SIFT start matches of one reference into ``--targets`` targets (3264 x
2448 px, SIFT on the 2x reduced images as MIM does): as before (the reference detected again for
every target, ``cv2.BFMatcher`` knnMatch + a second match for the mutual check, kept here as the
reference) and now (``morph.mim.reference_features`` once, the exact float32 matcher), in the
same run, and checks that the matches are identical.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "morph"))
from _warped import SmoothMap, render  # noqa: E402

from panodic.dic import DICSettings, grid_points  # noqa: E402
from panodic.morph.mim import MorphSettings, match_image  # noqa: E402

SHAPE = (2448, 3264)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--subset", type=int, default=31)
    ap.add_argument("--fit", action="store_true", help="time the field fit only (see above)")
    ap.add_argument("--points", type=int, default=32720, help="--fit: matched points")
    ap.add_argument("--sift", action="store_true", help="time the SIFT start matches (see above)")
    ap.add_argument("--targets", type=int, default=3, help="--sift: targets per reference")
    args = ap.parse_args()
    if args.fit:
        return fit_benchmark(args.points)
    if args.sift:
        return sift_benchmark(args.targets)
    phi = SmoothMap(centre=(1632.0, 1224.0), rot_deg=4.0, shift=(6.0, -4.0))
    # the test field is defined for a 400 px frame; scale its quadratic terms to this image
    t0 = time.perf_counter()
    ref = render(SHAPE, supersample=2)
    tar = render(SHAPE, _Scaled(phi, 8.0), supersample=2)
    t_render = time.perf_counter() - t0
    roi = np.zeros(SHAPE, bool)
    roi[150:-150, 150:-150] = True
    pts = grid_points(SHAPE, args.subset, 13, roi=roi)
    inside = np.all(
        (_Scaled(phi, 8.0)(pts) > 40) & (_Scaled(phi, 8.0)(pts) < np.array(SHAPE[::-1]) - 40),
        axis=1,
    )
    pts = pts[inside]
    s = MorphSettings(
        dic=DICSettings(
            subset_size_px=args.subset, order=args.order, reverse_check_px=0.1, seed="none"
        ),
        control_points=(8, 8),
    )
    t1 = time.perf_counter()
    res = match_image(ref, tar, pts, roi=roi, settings=s)
    t_mim = time.perf_counter() - t1
    ok = res.valid
    err = np.linalg.norm(res.xy_target[ok] - _Scaled(phi, 8.0)(pts[ok]), axis=1)
    print(
        f"images 3264 x 2448 (render {t_render:.1f} s), {len(pts)} points, subset "
        f"{args.subset} px, order {args.order}"
    )
    print(
        f"MIM: {t_mim:.1f} s, {res.iterations} iterations, {ok.mean() * 100:.1f} % valid, "
        f"RMS error {np.sqrt(np.mean(err**2)):.4f} px, {len(pts) / t_mim:.0f} points/s"
    )
    for d in res.diagnostics:
        print(
            f"  iteration {d.iteration}: residual {d.rms_residual_px:.4f} px, valid "
            f"{d.valid_fraction:.3f}, field change {d.field_change_px:.4f} px, "
            f"rejected {d.rejected}"
        )
    return 0


def _dense_reference_fit(p, vals, ax, ay, w, smoothing, active):
    """The fit before the per-cell normal equations and sparse solve: sparse DᵀWD made dense,
    the same penalty and ridge, ``numpy.linalg.solve``."""
    from scipy import sparse

    from panodic.morph.field import _design, _second_difference_rows

    nx, ny = ax.n, ay.n
    cols, bvals = _design(ax, ay, p)
    rows = np.repeat(np.arange(len(p)), 16)
    design = sparse.csr_matrix((bvals.ravel(), (rows, cols.ravel())), shape=(len(p), nx * ny))
    weighted = sparse.diags(w) @ design
    normal = (design.T @ weighted).toarray()
    rhs = weighted.T @ vals
    act = active.ravel()
    tri = _second_difference_rows(nx, ny, ax.periodic, ay.periodic)
    tri = tri[act[tri].all(axis=1)]
    scale = max(np.trace(normal) / max(act.sum(), 1), 1e-12)
    c = np.array([1.0, -2.0, 1.0])
    for a in range(3):
        for b in range(3):
            np.add.at(normal, (tri[:, a], tri[:, b]), smoothing * scale * c[a] * c[b])
    idx = np.flatnonzero(act)
    sub = normal[np.ix_(idx, idx)]
    empty = np.diag(sub) < 1e-9 * scale
    sub[empty, empty] += scale * 1e-6
    coef = np.full((nx * ny, vals.shape[1]), np.nan)
    coef[idx] = np.linalg.solve(sub, rhs[idx])
    return coef.reshape(ny, nx, -1)


def _dense_reference_robust(p, vals, ax, ay, active, smoothing=1e-4, reject_mad=3.0, floor=0.05):
    from panodic.morph.field import SplineField

    inlier = np.ones(len(p), bool)
    for _ in range(10):
        fld = SplineField(
            ax, ay, _dense_reference_fit(p, vals, ax, ay, 1.0 * inlier, smoothing, active)
        )
        resid = np.linalg.norm(fld(p) - vals, axis=1)
        good = np.isfinite(resid)
        med = np.median(resid[inlier & good])
        mad = np.median(np.abs(resid[inlier & good] - med)) * 1.4826
        new = good & (resid <= max(med + reject_mad * mad, floor))
        if np.array_equal(new, inlier):
            break
        inlier = new
    return fld, inlier


def _best_of_3(fn, *args, **kwargs):
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        best = min(best, time.perf_counter() - t0)
    return best, out


def fit_benchmark(n_points: int) -> int:
    from panodic.morph.field import Axis, active_from_mask, robust_fit_field

    rng = np.random.default_rng(0)
    cases = {
        "conical polar 10 x 24": (
            Axis(100.0, 1200.0, 10),
            Axis(-np.pi, np.pi, 24, periodic=True),
            [150.0, -np.pi],
            [1150.0, np.pi],
        ),
        "MIM default 8 x 8": (
            Axis(0.0, 3264.0, 8),
            Axis(0.0, 2448.0, 8),
            [150.0, 150.0],
            [3100.0, 2300.0],
        ),
    }
    print(f"robust field fit, {n_points} points (5 % gross outliers), best of 3")
    for name, (ax, ay, lo, hi) in cases.items():
        p = rng.uniform(lo, hi, (n_points, 2))
        s = (p - lo) / (np.array(hi) - lo)
        v = np.column_stack([5 * np.sin(3 * s[:, 0]) + 2 * s[:, 1], 3 * np.cos(6 * s[:, 1])])
        v += rng.normal(0, 0.02, v.shape)
        bad = rng.choice(n_points, n_points // 20, replace=False)
        v[bad] += rng.uniform(3, 20, (len(bad), 2))
        act = active_from_mask(ax, ay, p)
        t_old, (f_old, i_old) = _best_of_3(_dense_reference_robust, p, v, ax, ay, act)
        t_new, (f_new, i_new) = _best_of_3(robust_fit_field, p, v, ax, ay, active=act)
        diff = np.nanmax(np.abs(f_old(p) - f_new(p)))
        print(
            f"  {name}: before {t_old * 1e3:.1f} ms, now {t_new * 1e3:.1f} ms "
            f"({t_old / t_new:.1f}x); max field difference {diff:.1e} px; same inliers: "
            f"{bool(np.array_equal(i_old, i_new))}"
        )
    return 0


def _bfmatcher_start(ref, tar, roi, s):
    """MIM's start matches as before: both images detected, BFMatcher knnMatch + match."""
    import cv2

    from panodic.morph.matching import to_uint8

    f = int(np.ceil(ref.shape[1] / s.sift_max_width_px))
    size = (ref.shape[1] // f, ref.shape[0] // f)
    small = cv2.resize(np.asarray(ref, np.float32), size, interpolation=cv2.INTER_AREA)
    small_t = cv2.resize(np.asarray(tar, np.float32), size, interpolation=cv2.INTER_AREA)
    m = (cv2.resize(roi.astype(np.float32), size, interpolation=cv2.INTER_NEAREST) > 0.5)
    m = m.astype(np.uint8)
    sift = cv2.SIFT_create(nfeatures=s.sift_max_features)
    t0 = time.perf_counter()
    kp_r, des_r = sift.detectAndCompute(to_uint8(small, m), m)
    kp_t, des_t = sift.detectAndCompute(to_uint8(small_t, None), None)
    t1 = time.perf_counter()
    bf = cv2.BFMatcher(cv2.NORM_L2)
    fwd = bf.knnMatch(des_r, des_t, k=2)
    back = np.full(len(kp_t), -1)
    for b in bf.match(des_t, des_r):
        back[b.queryIdx] = b.trainIdx
    keep = [(a.queryIdx, a.trainIdx) for a, b in fwd
            if a.distance < s.sift_ratio * b.distance and back[a.trainIdx] == a.queryIdx]
    xy = np.array([kp_r[q].pt + kp_t[t].pt for q, t in keep], float).reshape(-1, 4)
    t2 = time.perf_counter()
    return (xy + 0.5) * f - 0.5, t1 - t0, t2 - t1, len(kp_r), len(kp_t)


def sift_benchmark(n_targets: int) -> int:
    from panodic.morph.mim import _start_matches, reference_features

    ref = render(SHAPE, supersample=1)
    roi = np.zeros(SHAPE, bool)
    roi[150:-150, 150:-150] = True
    s = MorphSettings()
    targets = [render(SHAPE, _Scaled(SmoothMap(centre=(1632.0, 1224.0), rot_deg=4.0 - 3 * k,
                                               shift=(6.0 + k, -4.0)), 8.0), supersample=1)
               for k in range(n_targets)]
    print(f"SIFT start matches, 1 reference -> {n_targets} targets, 3264 x 2448 px "
          f"(SIFT at factor {int(np.ceil(SHAPE[1] / s.sift_max_width_px))})")
    t_old = [0.0, 0.0]
    old = []
    for tar in targets:
        xy, t_det, t_match, n_r, n_t = _bfmatcher_start(ref, tar, roi, s)
        t_old[0] += t_det
        t_old[1] += t_match
        old.append(xy)
    t0 = time.perf_counter()
    feats = reference_features(ref, roi=roi, settings=s)
    t_ref = time.perf_counter() - t0
    t1 = time.perf_counter()
    new = [_start_matches(ref, tar, roi, None, s, feats) for tar in targets]
    t_new = time.perf_counter() - t1
    same = all(np.array_equal(o, np.column_stack([m.xy_reference, m.xy_target]))
               for o, m in zip(old, new, strict=True))
    print(f"  {n_r} reference / {n_t} target keypoints, {len(new[0])} matches per target")
    print(f"  before: {sum(t_old):.2f} s (detection {t_old[0]:.2f} s, BFMatcher + loops "
          f"{t_old[1]:.2f} s)")
    print(f"  now:    {t_ref + t_new:.2f} s (reference features once {t_ref:.2f} s, "
          f"{n_targets} x (target detection + exact matcher) {t_new:.2f} s); "
          f"{sum(t_old) / (t_ref + t_new):.1f}x; identical matches: {same}")
    return 0


class _Scaled:
    """phi applied in a frame scaled by ``k`` (so the 400 px test field spans the big image)."""

    def __init__(self, phi, k):
        self.phi, self.k, self.c = phi, k, phi.c

    def __call__(self, p):
        q = self.c + (np.asarray(p, float) - self.c) / self.k
        return self.c + (self.phi(q) - self.c) * self.k

    def inverse(self, X):
        q = self.c + (np.asarray(X, float) - self.c) / self.k
        return self.c + (self.phi.inverse(q) - self.c) * self.k


if __name__ == "__main__":
    raise SystemExit(main())
