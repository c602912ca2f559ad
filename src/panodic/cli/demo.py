"""``panodic demo [RIG]``: digital-twin demonstrations that print their accuracy and file paths.

* ``biprism`` (default, what ``make demo`` runs): the multi-biprism four-camera rig in a water
  bath: poses, the three refraction treatments, the 12.7 mm post, null strain, the inflated latex
  tube, the calibration-depth sweep and the in-air comparison, against ground truth and the paper;
  writes a summary JSON, the tube strain map and an HTML report.
  Then the configured-run stage: a ``panodic synth`` data set of the inflated tube run through
  ``panodic run`` (``run_config``) and scored against its ground_truth.h5.
* ``surround``: n cameras in air around the sample (default 6): ``panodic synth`` data set of the
  inflated tube -> ``panodic run`` -> accuracy against ground_truth.h5.
* ``conical``: the four-camera conical-mirror pDIC of a murine artery with airbrushed speckle
  (reference, 10 % and 40 % circumferential inflation, a rigid shift) through ``panodic run``,
  scored against the twin's truth and the issue's targets (scaled below full resolution).
* ``design``: the set-up design analysis (Fig. 2b) for the paper's 12.7 mm post.
"""

from __future__ import annotations

import json
import pathlib

from panodic.errors import InputError

DEMOS = ("biprism", "conical", "surround", "design")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        description=__doc__.splitlines()[0] + " Available: " + ", ".join(DEMOS) + ".",
    )
    p.add_argument(
        "rig",
        nargs="?",
        default="biprism",
        metavar="RIG",
        help=f"which demo: {', '.join(DEMOS)} (default biprism)",
    )
    p.add_argument(
        "--out", default="demo-output", metavar="DIR", help="output folder (demo-output)"
    )
    p.add_argument(
        "--scale",
        type=float,
        default=None,
        help="image size relative to the real 3264 x 2448 sensor (biprism 0.5, "
        "conical 0.25; 1.0 = the paper's resolution)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="biprism: reduced pixels and sample height (what `make demo` runs)",
    )
    p.add_argument(
        "--method",
        choices=("dlt", "warp", "rays", "depth_warp", "snell"),
        default="snell",
        help="biprism configured run: refraction treatment (snell; rays / depth_warp: the "
        "speckled prism also imaged at the stage positions of the demo)",
    )
    p.add_argument(
        "--cameras", type=int, default=None, metavar="N", help="surround: camera count (6)"
    )
    p.add_argument(
        "--texture",
        choices=("isotropic", "prestretched"),
        default="isotropic",
        help="conical: the artery's speckle. isotropic (default): airbrushed round dots, imaged "
        "as circumferential streaks; prestretched: dots pre-distorted 12x narrower around so "
        "that they image round - NOT PHYSICAL, a comparison only",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.rig not in DEMOS:
        raise InputError(f"unknown demo {args.rig!r}; available: {', '.join(DEMOS)}")
    if args.scale is not None and not args.scale > 0:
        raise InputError(f"--scale must be positive; got {args.scale}")
    if args.texture != "isotropic" and args.rig != "conical":
        raise InputError(f"--texture {args.texture} applies to the conical demo only")
    out = pathlib.Path(args.out) / args.rig
    fn = {"biprism": _biprism, "conical": _conical, "surround": _surround, "design": _design}
    return fn[args.rig](args, out)


def _design(args, out) -> int:
    from panodic.design import run_demo

    result = run_demo(out)
    if args.json:
        print(json.dumps(result["analysis"], default=float))
        return 0
    print(result["table"])
    print()
    for name, path in result["files"].items():
        print(f"{name:>6}: {path}")
    return 0


def _conical(args, out) -> int:
    from panodic.twin.conical_demo import run_conical_demo

    log = None if args.json else print
    summary = run_conical_demo(out, scale=args.scale or 0.25, json=args.json, progress=log,
                               texture=args.texture)
    print(summary["printed"])
    if not args.json:
        for name, path in summary.get("files", {}).items():
            print(f"{name:>8}: {path}")
    return 0


def _biprism(args, out) -> int:
    from panodic.report.demo import biprism_report
    from panodic.twin.biprism_demo import BiprismDemoConfig, run_biprism_demo
    from panodic.twin.biprism_table import format_table

    quick = args.quick or args.scale is None
    log = (lambda msg: None) if args.json else print
    summary = run_biprism_demo(
        out, scale=args.scale or 0.5, quick=quick and args.scale is None, log=log
    )
    scale = args.scale or (0.3 if quick else 0.5)
    # the twin's bath is built off its nominal drawing (offset, yaw, tilt, wall thickness);
    # the Snell treatment recovers it from the dot target in air, the empty bath and water
    stage = (BiprismDemoConfig().prism_stage_mm if args.method in ("rays", "depth_warp")
             else ())
    run = _configured(args, out / "configured_run", "biprism", scale, log, method=args.method,
                      z_range_mm=(-5.0, 5.0) if scale <= 0.3 else (-8.0, 8.0),
                      bath_as_built=True, bath="dots" if args.method == "snell" else "rig",
                      prism_stage_mm=stage)
    summary["configured_run"] = run
    report = biprism_report(out, summary, format_table(summary))
    if args.json:
        print(json.dumps({**summary, "report": str(report)}, default=_jsonable))
        return 0
    print(format_table(summary))
    print()
    print(run["table"])
    print(f"\nsummary: {out / 'summary.json'}\nreport:  {report}\nrun report: {run['report']}")
    return 0


def _configured(args, out, kind, scale, log, **kw) -> dict:
    """Twin data set -> `panodic run` -> accuracy; the summary with its printed table."""
    from panodic.errors import PanodicError
    from panodic.twin.configured_run import configured_twin_run, format_accuracy

    try:
        run = configured_twin_run(kind, out, scale=scale, log=log, **kw)
    except PanodicError as exc:  # the experiment suite's results stay printable
        msg = f"{type(exc).__name__}: {exc}"
        return {"error": msg, "table": f"configured run failed: {msg}", "report": ""}
    run["table"] = format_accuracy(run)
    with open(out / "summary.json", "w") as fh:
        json.dump(run, fh, indent=1, default=_jsonable)
    return run


def _surround(args, out) -> int:
    log = (lambda msg: None) if args.json else print
    scale = args.scale or 0.3
    run = _configured(args, out, "surround", scale, log, n_cameras=args.cameras or 6,
                      z_range_mm=(-5.0, 5.0) if scale <= 0.3 else (-8.0, 8.0))
    if args.json:
        print(json.dumps(run, default=_jsonable))
        return 0 if "error" not in run else 1
    print(run["table"])
    if "error" in run:
        return 1
    print(f"\nsummary: {out / 'summary.json'}\nreport:  {run['report']}")
    return 0


def _jsonable(obj):
    try:
        import numpy as np

        if isinstance(obj, np.ndarray):
            return obj.tolist()
        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    return str(obj)
