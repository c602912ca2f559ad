"""Time one full MIM match of ~40,000 points between two 3264 x 2448 images (issue #6).

The target is rendered from the analytic speckle under a smooth non-affine map (~8 % strain with
a gradient, 4 deg rotation, quadratic terms; no interpolation of the reference), so the printed
RMS error is against the exact correspondence.

Usage: python benchmarks/mim_speed.py [--order 1|2] [--subset 31]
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
    args = ap.parse_args()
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
