"""Is the conical twin's speckle sampled finely enough? Supersampling against a fine reference.

    .venv/bin/python benchmarks/conical_texture_sampling.py [--scale 1.0] [--crop 128]

The twin renders each pixel as the mean of ``n x n`` rays (``supersample``, 2 by default). An
airbrushed speckle images as circumferential streaks: a few pixels across (along the image
radius, the sample's axis) and tens of pixels along. Aliasing would show where the texture varies
fastest in the image. For both textures (isotropic; pre-distorted, not physical) this renders
crops of camera 1's annulus at three heights (the sample's ends and middle) with n = 1, 2, 4 and
against n = 12, and prints the RMS difference in 8-bit grey levels beside the sensor noise of the
twin (0.005 of the range = 1.3 grey levels). A supersampling that differs from the fine reference
by well under the noise adds no rendering artefact the noise does not already hide.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from panodic.rigs import ConicalRig
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, trace
from panodic.synth.scenes import make_sample, rig_fixtures

NOISE_GREY = 0.005 * 255


def render_crop(views, scene, x0, y0, size, n):
    """Mean radiance of ``n x n`` rays per pixel over a ``size``-px square crop at (x0, y0)."""
    yy, xx = np.mgrid[0:size, 0:size]
    base = np.column_stack([xx.ravel() + x0, yy.ravel() + y0]).astype(float)
    offs = (np.arange(n) + 0.5) / n - 0.5
    total = np.zeros(len(base))
    for oy in offs:
        for ox in offs:
            rad = trace(views, scene, base + [ox, oy])[0]
            total += np.nan_to_num(rad, nan=0.0)
    return 255.0 * total / (n * n)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--crop", type=int, default=128, help="crop side, px")
    args = ap.parse_args()
    rig = ConicalRig().scaled(args.scale) if args.scale != 1.0 else ConicalRig()
    views = rig.views(fast)[0]
    w, h = rig.lens.image_size
    cx, cy = 0.5 * (w - 1), 0.5 * (h - 1)
    print(f"conical twin at scale {args.scale} ({w} x {h} px), camera 1, {args.crop} px crops; "
          f"sensor noise {NOISE_GREY:.2f} grey levels")
    for texture in ("isotropic", "prestretched"):
        sample = make_sample(rig, "artery", texture=texture)
        scene = Scene((sample, *rig_fixtures(rig)))
        for z in (4.0, 7.0, 10.0):
            # image radius of height z via the 45 deg mirror (METHODS §5): rho ~ f/p z/(H - z)
            rho = z / rig.mm_per_px_axial(z)
            x0 = int(round(cx + rho * math.cos(0.3) - args.crop / 2))
            y0 = int(round(cy + rho * math.sin(0.3) - args.crop / 2))
            ref = render_crop(views, scene, x0, y0, args.crop, 12)
            row = []
            for n in (1, 2, 4):
                d = render_crop(views, scene, x0, y0, args.crop, n) - ref
                row.append(f"n={n}: {math.sqrt(np.mean(d * d)):.3f}")
            print(f"  {texture:>12} z {z:4.1f} mm: RMS difference from n=12 (grey levels) "
                  + ", ".join(row) + f"; crop contrast SD {ref.std():.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
