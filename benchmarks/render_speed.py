"""Render speed of the digital twin: one full 3264 x 2448 biprism image, 2 x 2 supersampling.

Renders camera 1 of the paper's multi-biprism rig (both bath-face views) looking at the speckled
12.7 mm post, and prints the wall time, the CPU time, the rays traced and rays per second.
Target (issue #4): <= 60 s on 2 cores. The machine load is printed too: on a shared machine the
wall time grows with the load while the CPU time stays put.

    .venv/bin/python benchmarks/render_speed.py            # full resolution
    .venv/bin/python benchmarks/render_speed.py --scale 0.25 --full
    .venv/bin/python benchmarks/render_speed.py --accuracy   # the ground-truth figures (issue #4)
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from panodic.rigs import BiprismRig
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, render
from panodic.synth.scenes import make_sample


def accuracy() -> None:
    """Print the renderer's accuracy figures against ground truth (small, fast renders)."""
    import cv2

    from panodic.camera import Camera, intrinsic_matrix
    from panodic.optics.views import CentralView
    from panodic.rigs import ConicalRig
    from panodic.synth import (
        FLAT_LIGHT,
        Lighting,
        PlateSample,
        Pose,
        SpeckleTexture,
        checkerboard_plate,
        cylinder,
        inflated_tube,
    )

    K = intrinsic_matrix(800, 800, 319.5, 239.5)
    cam = Camera.look_at(K, [30, -20, -300], [0, 0, 0], up=(0, -1, 0), image_size=(640, 480),
                         dist=[-0.15, 0.05, 0.001, -0.0005, 0.0])
    plate = checkerboard_plate((9, 6), 20.0, edge_mm=0.8,
                               pose=Pose.from_rotvec([0.2, -0.3, 0.1], [5, 3, 10]))
    img = render(CentralView(fast(cam)), Scene((plate,), lighting=Lighting(ambient=0.6))).image
    _, c = cv2.findChessboardCorners(img, (9, 6))
    c = cv2.cornerSubPix(img, c, (5, 5), (-1, -1), (3, 100, 1e-5)).reshape(-1, 2)
    true = cam.project(plate.corner_points())[0]
    if np.linalg.norm(c[0] - true[0]) > np.linalg.norm(c[-1] - true[0]):
        c = c[::-1]
    print(f"checkerboard (distorted pinhole, 8 bit): OpenCV corner RMS "
          f"{np.sqrt(((c - true) ** 2).sum(1).mean()):.4f} px (target <= 0.05)")
    cam2 = Camera.look_at(intrinsic_matrix(1000, 1000, 127.5, 127.5), [0, 0, -200], [0, 0, 0],
                          up=(0, -1, 0), image_size=(256, 256))
    view = CentralView(fast(cam2))
    tex, ext = SpeckleTexture(0.8, seed=5), ((-40, 40), (-40, 40))
    ref = render(view, Scene((PlateSample(tex, ext),), lighting=FLAT_LIGHT), bit_depth=None)
    cur = render(view, Scene((PlateSample(tex, ext, Pose(np.eye(3), [0.06, 0, 0])),),
                             lighting=FLAT_LIGHT), bit_depth=None)
    try:
        from panodic.dic.api import correlate

        r = correlate(ref.image, cur.image)
        print(f"speckle shift 0.3 px: DIC mean u {r.u[r.valid].mean():.5f} px, "
              f"v {r.v[r.valid].mean():.5f} px over {int(r.valid.sum())} subsets")
    except ImportError:
        pass
    d = inflated_tube(cylinder(1.5, 10.0, tex), 1.2, 1.05)
    e = d.strain(np.random.default_rng(0).uniform(-4, 4, (1000, 2)))
    err = max(abs(e.E_uu - 0.22).max(), abs(e.E_vv - 0.05125).max(), abs(e.E_uv).max())
    print(f"inflation strain vs closed form: max error {err:.1e}")
    for rig, name, exclusive in ((BiprismRig().scaled(0.25), "post", True),
                                 (ConicalRig().scaled(0.25), "artery", False)):
        vs = rig.views(fast)[1]
        res = render(vs, Scene((make_sample(rig, name),)), supersample=1,
                     exclusive_views=exclusive)
        worst, n = 0.0, 0
        for k, v in enumerate(vs):
            rows, cols = np.nonzero(res.mask & (res.view_id == k))
            if rig.kind == "conical" and k == 1:
                continue  # direct top view of the artery: not the annulus
            pick = np.random.default_rng(0).permutation(len(rows))[:3000]
            xy, ok = v.project(res.points[rows[pick], cols[pick]])
            px = np.column_stack([cols, rows])[pick]
            worst = max(worst, float(np.abs(xy[ok] - px[ok]).max()))
            n += int(ok.sum())
        print(f"{rig.kind} camera 2: GT point -> view.project -> pixel, max error {worst:.1e} px "
              f"({n} pixels)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="pixels per side vs the sensor (1)")
    ap.add_argument("--supersample", type=int, default=2)
    ap.add_argument("--full", action="store_true",
                    help="supersample every pixel (default: adaptive, only near objects)")
    ap.add_argument("--sample", default="post", choices=("post", "tube", "prism"))
    ap.add_argument("--accuracy", action="store_true", help="print the accuracy figures instead")
    args = ap.parse_args()
    if args.accuracy:
        accuracy()
        return
    rig = BiprismRig().scaled(args.scale)
    views = rig.views(fast)[0]
    sample = make_sample(rig, args.sample)
    warm = BiprismRig().scaled(0.02)  # compile the numba kernels outside the timing
    render(warm.views(fast)[0], Scene((make_sample(warm, args.sample, speckle_px=40),)),
           supersample=2)
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    res = render(views, Scene((sample,)), supersample=args.supersample, noise_sigma=0.005,
                 adaptive=not args.full, exclusive_views=True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    w, h = rig.lens.image_size
    print(f"biprism camera 1, {w} x {h} px, {args.supersample} x {args.supersample} supersampling"
          f" ({'every pixel' if args.full else 'adaptive'}), sample {args.sample}")
    print(f"  sample pixels     {int(res.mask.sum())} ({100 * res.mask.mean():.1f} %), views used "
          f"{np.unique(res.view_id[res.mask]).tolist()}")
    print(f"  rays traced       {res.n_rays:,}")
    print(f"  wall time         {wall:.1f} s   ({res.n_rays / wall:,.0f} rays/s)")
    print(f"  CPU time          {cpu:.1f} s   ({res.n_rays / cpu:,.0f} rays per CPU-second)")
    print(f"  load average      {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"  target <= 60 s    {'met' if wall <= 60 else 'NOT met'} (wall)")


if __name__ == "__main__":
    main()
