"""The stereo rig's twin through `panodic run`: coverage and accuracy against the ground truth.

Renders ``panodic synth stereo`` (two 5 MP cameras 25 deg apart at 300 mm, 35 mm lenses with
k1 = -0.05, at ``--scale`` of the pixels per side), writes its ``panodic.toml``, runs it exactly as
``panodic run`` does (calibration from the rendered boards, 7 poses seen by both cameras, unless
``--board-poses 0``: the rig description's exact cameras) and prints
(:func:`panodic.twin.stereo_eval.evaluate_stereo_run`):

- the fraction of the speckled ROI triangulated in every state (camera 1's lattice points whose
  whole subset lies on the sample), with the lost points split by where they lie;
- per state the 3-D point error RMS (in the twin's world frame through camera 1), the run's own
  predicted position SD, the displacement error, and the smoothed in-plane strains E_xx, E_yy
  against the truth.

Samples: ``relief`` (a step and a round boss: the depth discontinuities) and ``plate`` (flat).
States: ``translate`` (rigid 1.12 mm), ``stretch`` (1.04 x 1.02 in the plane).

Usage::

    python benchmarks/stereo_twin.py [--scale 0.3] [--sample relief] [--states ref translate
        stretch] [--board-poses 7] [--out DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile


def main(argv=None) -> dict:
    from panodic.twin.stereo_eval import format_stereo_summary, stereo_twin_run

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=0.3)
    ap.add_argument("--sample", default="relief", choices=("relief", "plate"))
    ap.add_argument("--states", nargs="+", default=["ref", "translate", "stretch"])
    ap.add_argument("--board-poses", type=int, default=7)
    ap.add_argument("--supersample", type=int, default=2)
    ap.add_argument("--step-px", type=int, default=0, help="dic.step_px (0: the data set's)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix="panodic-stereo-twin-"))
    overrides = {"output.report": "false"}
    if args.step_px:
        overrides["dic.step_px"] = str(args.step_px)
    r = stereo_twin_run(out, scale=args.scale, sample=args.sample, states=tuple(args.states),
                        board_poses=args.board_poses, supersample=args.supersample,
                        overrides=overrides)
    cal = r["run"].get("calibration_report") or {}
    print(f"stereo twin, scale {args.scale}, sample {args.sample}, "
          f"{'boards' if args.board_poses else 'exact cameras'}; data set {r['dataset']}")
    print(format_stereo_summary(r["accuracy"]))
    print(f"rendered in {r['seconds']['dataset']:.0f} s, panodic run {r['seconds']['run']:.0f} s")
    if args.json:
        print(json.dumps({"accuracy": r["accuracy"], "calibration": cal}, indent=1))
    return r


if __name__ == "__main__":
    main()
