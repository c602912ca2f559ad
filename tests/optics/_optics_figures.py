"""Print the optics figures quoted in the issue report.

Run: .venv/bin/python tests/optics/_optics_figures.py
"""

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import test_biprism as tb  # noqa: E402
import test_cone_mirror as tc  # noqa: E402
import test_flat as tf  # noqa: E402
from _optics_setups import point_ray_distance, random_pixels  # noqa: E402

from panodic.optics import ConeMirrorView  # noqa: E402


def flat():
    rng = np.random.default_rng(0)
    xy = random_pixels(rng, 100000)
    rays = tf.VIEW.rays(xy)
    pts = rays.at(rng.uniform(0.5, 120.0, len(xy)))
    xy2, ok = tf.VIEW.project(pts)
    print(
        f"3-layer slab: round trip max {np.abs(xy2 - xy).max():.2e} px over {ok.sum()} pixels, "
        f"point-to-ray max {point_ray_distance(pts, tf.VIEW.rays(xy2)).max():.2e} mm"
    )


def cone():
    rng = np.random.default_rng(0)
    for name, cfg in tc.CASES.items():
        view = ConeMirrorView(tc._cam(cfg["center"], cfg.get("dist")), tc.CONE, cfg["water"])
        xy = tc._mirror_pixels(view, rng, 100000)
        rays = view.rays(xy)
        xy, rays = xy[rays.valid], rays.subset(rays.valid)
        pts = tc._sample_points(rays, rng)
        xy2, ok = view.project(pts)
        dist = point_ray_distance(pts[ok], view.rays(xy2[ok]))
        print(
            f"cone mirror ({name}): round trip max {np.abs(xy2[ok] - xy[ok]).max():.2e} px, "
            f"valid {ok.mean():.4f}, point-to-ray max {dist.max():.2e} mm"
        )
    b = tc.H_MM * np.tan(np.radians(1.0))
    cone_ = tc.Cone([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.radians(45.0), (0.5, 15.0))
    psi = np.radians(np.arange(0, 91, 15))
    p = np.column_stack([0.5 * np.cos(psi), 0.5 * np.sin(psi), np.full_like(psi, 6.0)])
    dirs = {}
    for k, (dx, dy) in {1: (1, 0), 3: (-1, 0), 2: (0, 1), 4: (0, -1)}.items():
        v = ConeMirrorView(tc._cam([b * dx, b * dy, tc.H_MM]), cone_)
        xy, _ = v.project(p)
        dirs[k] = v.rays(xy).directions
    for a, c in ((1, 3), (2, 4)):
        ang = np.degrees(np.arccos(np.clip(np.sum(dirs[a] * dirs[c], axis=1), -1, 1)))
        print(f"phi{a}{c} at psi 0..90 step 15: {np.round(ang, 2).tolist()}")


def biprism():
    rng = np.random.default_rng(0)
    for v in (tb.LEFT, tb.RIGHT):
        xy0, _ = v.project(np.zeros((1, 3)))
        d = v.rays(xy0).directions[0]
        xy = random_pixels(rng, 200000)
        rays = v.rays(xy)
        xy, rays = xy[rays.valid], rays.subset(rays.valid)
        pts = rays.at(rng.uniform(0.5, 80.0, len(xy)))
        keep = tb.BATH.contains_liquid(pts)
        xy2, ok = v.project(pts[keep])
        print(
            f"biprism face {v.face}: central-ray azimuth "
            f"{np.degrees(np.arctan2(-d[1], -d[0])):.3f} "
            f"deg, round trip max {np.abs(xy2 - xy[keep]).max():.2e} px over {ok.sum()} px "
            f"(valid {ok.mean():.4f})"
        )


if __name__ == "__main__":
    flat()
    cone()
    biprism()
