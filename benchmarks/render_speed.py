"""Render speed of the digital twin: one full 3264 x 2448 biprism image, 2 x 2 supersampling.

Renders camera 1 of the paper's multi-biprism rig (both bath-face views) looking at the speckled
12.7 mm post, and prints the wall time, the CPU time, the rays traced and rays per second.
Target (issue #4): <= 60 s on 2 cores. The machine load is printed too: on a shared machine the
wall time grows with the load while the CPU time stays put.

    .venv/bin/python benchmarks/render_speed.py            # full resolution
    .venv/bin/python benchmarks/render_speed.py --scale 0.25 --full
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="pixels per side vs the sensor (1)")
    ap.add_argument("--supersample", type=int, default=2)
    ap.add_argument("--full", action="store_true",
                    help="supersample every pixel (default: adaptive, only near objects)")
    ap.add_argument("--sample", default="post", choices=("post", "tube", "prism"))
    args = ap.parse_args()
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
