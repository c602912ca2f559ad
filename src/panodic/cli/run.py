"""``panodic run CONFIG``: measure every state of a configured experiment, write files + report."""

from __future__ import annotations

import json


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run",
        description="Calibrate, measure every state (resuming finished ones), mesh, strain, and "
        "write HDF5 / VTK / CSV files and the HTML report. Write a configuration "
        "with `panodic config --template RIG`.",
    )
    p.add_argument("config", metavar="CONFIG", help="TOML configuration file")
    p.add_argument(
        "--scheduler",
        default="",
        metavar="tcp://HOST:PORT",
        help="run the states on this Dask distributed scheduler",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: run.workers of the configuration)",
    )
    p.add_argument(
        "--watch",
        action="store_true",
        help="live: measure each state as soon as all its camera images have arrived (complete "
        "files), update the results and report as it goes, print each state's latency; ends "
        "after the last configured state or on Ctrl-C",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args) -> int:
    from panodic.errors import ConfigError
    from panodic.pipelines.run import run_config

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1; got {args.workers}")
    if args.watch:
        from panodic.pipelines.watch import watch_config

        if args.workers is not None:
            raise ConfigError("--workers: --watch measures the states one at a time as they "
                              "arrive; leave --workers out (or use --scheduler)")
        summary = watch_config(args.config, scheduler=args.scheduler, progress=not args.quiet)
    else:
        summary = run_config(
            args.config, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet
        )
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    if "states" not in summary:  # a watch stopped before its reference state arrived
        print("no state measured (the reference state's images did not arrive)")
        return 0
    print(f"{len(summary['states'])} states ({len(summary['measured'])} measured, "
          f"{len(summary['reused'])} reused) in {summary['seconds']:.1f} s")
    how = {"file": "from calibration.file", "cached": "reused", "new": "calibrated now"}
    print(f"  calibration: {summary['calibration']} ({how.get(summary['calibration_source'])})")
    for name, n in summary["valid_points"].items():
        extra = summary.get("E1_mean", {}).get(name)
        e1_sd = summary.get("E1_sd", {}).get(name)
        sd = summary.get("position_sd_median_mm", {}).get(name)
        print(
            f"  {name}: {n} valid points"
            + (f", position SD (median) {sd:.4f} mm" if sd is not None else "")
            + (f", mean E1 {extra:.4f} (SD {e1_sd:.4f} over the points)" if extra is not None
               else "")
        )
        rej = summary.get("rejected", {}).get(name)
        if rej:
            print("    rejected: " + ", ".join(f"{v} {k}" for k, v in rej.items()))
        gaps = summary.get("coverage", {}).get(name, {}).get("gaps_deg")
        if gaps:
            print(f"    circumference NOT covered at {len(gaps)} gap(s): "
                  + ", ".join(f"{a:.1f} to {b:.1f} deg" for a, b in gaps))
    if summary["reused"]:
        print("  reused (same images, options, calibration and code): "
              + ", ".join(summary["reused"]))
    if summary["measured"]:
        print("  measured: " + "; ".join(f"{s} ({why})"
                                         for s, why in summary["why_measured"].items()))
    for name, floor in summary.get("noise_floor", {}).items():
        print(f"  noise floor from the rigid state {name}: "
              + ", ".join(f"{k} {v:.3g}" for k, v in floor.items()))
    for name, seconds in summary.get("latency_s", {}).items():
        print(f"  {name}: results on disk {seconds:.2f} s after its last image was written, "
              f"everything {summary['outputs_latency_s'][name]:.2f} s")
    for kind, path in summary["files"].items():
        print(f"  {kind}: {path}")
    return 0
