"""The 12.7 mm post through each refraction treatment of the biprism twin (issue #19).

    .venv/bin/python benchmarks/biprism_ray_correction.py [--scale 1.0] [--height-mm 16]

Runs the demo's calibration and post stages (``panodic.twin.biprism_demo``: poses from the dot
prism in air; the speckled prism in air and in the filled bath, and, for the model-free ray
treatments, at the further stage positions of ``BiprismDemoConfig.prism_stage_mm`` with stage
readings off by ``stage_reading_sd_mm``; the post in the as-built bath, one 360° cloud, one-axis
nominal-radius cylinder fit) and prints the post radius deviation (mean +- SD, mm) of each
treatment: the plain DLT in water and the paper's warp (fitted at the prism's faces), the
depth-interpolated ray treatments ``rays`` and ``depth_warp`` (calib.ray_field, no bath model),
and the exact Snell model. ``--scale 1.0`` is the paper's sensor (3264 x 2448 px, 42 px subsets).

The true cameras are off their nominal (design) poses by ``--pose-shift-mm`` / ``--pose-angle-deg``
(default 0.25 mm / 0.05 deg; the demo's 0.5 mm / 0.1 deg puts the diagonal cameras' predicted
dots more than 0.45 of their foreshortened spacing off, which ``calib.prism_target.match_dots``
refuses); the poses are then calibrated from the dot prism, so the comparison of the refraction
treatments does not depend on it.
"""

import argparse
import json
import time

from panodic.twin.biprism_demo import BiprismDemoConfig, run_biprism_demo

ORDER = (("dlt", "plain DLT in water (paper, uncorrected)"),
         ("warp", "paper's warp (prism faces)"),
         ("rays", "ray field, prism at 3 depths"),
         ("depth_warp", "depth-interpolated warp, 3 depths"),
         ("snell", "exact Snell (bath model)"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", type=float, default=1.0, help="fraction of the paper's pixels")
    ap.add_argument("--height-mm", type=float, default=16.0, help="axial extent imaged")
    ap.add_argument("--pose-shift-mm", type=float, default=0.25, help="nominal pose error")
    ap.add_argument("--pose-angle-deg", type=float, default=0.05, help="nominal pose error")
    ap.add_argument("--out", default="/tmp/biprism_ray_correction")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    cfg = BiprismDemoConfig(scale=a.scale, height_mm=a.height_mm, pose_shift_mm=a.pose_shift_mm,
                            pose_angle_deg=a.pose_angle_deg)
    t0 = time.perf_counter()
    s = run_biprism_demo(f"{a.out}/scale{a.scale}", config=cfg, stages=("post",))
    seconds = time.perf_counter() - t0
    if s["errors"]:
        raise SystemExit(f"stage failed: {s['errors']}")
    radius = s["post_radius_mm"]
    prism = s["prism_air_water_mm"]
    if a.json:
        print(json.dumps({"settings": s["settings"], "post_radius_mm": radius,
                          "prism_air_water_mm": prism, "seconds": seconds}, indent=1))
        return
    st = s["settings"]
    print(f"biprism twin, {st['image_size_px'][0]} x {st['image_size_px'][1]} px, subset "
          f"{st['subset_size_px']} px, step {st['step_px']} px, prism stage positions "
          f"{[list(p) for p in st['prism_stage_mm']]} mm (readings +- "
          f"{st['stage_reading_sd_mm']} mm), nominal poses off by {st['pose_shift_mm']} mm / "
          f"{st['pose_angle_deg']} deg")
    print(f"{'treatment':40s} {'post radius dev. [mm]':>24s} {'prism air-water [mm]':>22s}")
    for key, label in ORDER:
        r, p = radius[key], prism[key]
        print(f"{label + ' (' + key + ')':40s} {r['mean']:+.4f} +- {r['sd']:.4f}"
              f"{'':8s}{p['mean']:.4f} +- {p['sd']:.4f}")
    print(f"seconds: {seconds:.0f}")


if __name__ == "__main__":
    main()
