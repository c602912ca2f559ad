"""``panodic fit RESULTS|CONFIG``: fit a strain-energy model to a run's pressure – diameter –
axial force data, with parameter confidence intervals and the fitted curves on the data.

Examples::

    panodic fit panodic-output/results.h5 --model hgo
    panodic fit run.toml --model fung --wall thin --ci bootstrap --bootstrap 400
    panodic fit run.toml --model four_fibre --fix alpha0=0.5 --sectors --json

Models: fung (c, c1, c2, c3), hgo (mu, k1, k2, beta), four_fibre (c, c1/c2 axial,
circumferential, diagonal, alpha0); angles in degrees on the command line.
"""

from __future__ import annotations

import json

import numpy as np


def register(subparsers) -> None:
    from panodic.mechanics.models import MODELS

    p = subparsers.add_parser(
        "fit",
        description=__doc__.splitlines()[0],
        epilog=__doc__.split("Examples::")[1],
        formatter_class=__import__("argparse").RawDescriptionHelpFormatter,
    )
    p.add_argument("source", metavar="RESULTS|CONFIG", help="results.h5, or the run's TOML")
    p.add_argument("--model", default="hgo", choices=sorted(MODELS), help="strain energy (hgo)")
    p.add_argument("--wall", choices=("thick", "thin"), default=None,
                   help="wall model (default: the run's mechanics.wall)")
    p.add_argument("--thickness-mm", type=float, default=0.0,
                   help="unloaded wall thickness (default: the run's)")
    p.add_argument("--outer-radius-mm", type=float, default=0.0,
                   help="unloaded outer radius (default: the run's)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter fixed (angles in degrees); repeatable")
    p.add_argument("--ci", choices=("jacobian", "bootstrap"), default="jacobian",
                   help="confidence intervals: linearised (Jacobian) or residual bootstrap")
    p.add_argument("--bootstrap", type=int, default=200, metavar="N", help="bootstrap refits")
    p.add_argument("--sectors", action="store_true", help="also fit every angular sector")
    p.add_argument("--out", default=None, metavar="DIR", help="folder for fit.json and the PNG")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def _fixed(items, model) -> dict:
    from panodic.errors import InputError

    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--fix {item!r}: write NAME=VALUE (e.g. --fix beta=40)")
        try:
            v = float(value)
        except ValueError:
            raise InputError(f"--fix {item!r}: {value!r} is not a number") from None
        units = dict(zip(model.names, model.units, strict=True))
        out[name] = np.radians(v) if units.get(name) == "rad" else v
    return out


def _show(value, unit) -> str:
    if unit == "rad":
        return f"{np.degrees(value):.4g} deg"
    return f"{value:.5g}" + ("" if unit in ("", "1") else f" {unit}")


def run(args) -> int:
    from panodic.mechanics.models import get_model
    from panodic.pipelines.run_fit import fit_results

    model = get_model(args.model)
    summary = fit_results(args.source, model=args.model, wall_kind=args.wall,
                          thickness_mm=args.thickness_mm, outer_radius_mm=args.outer_radius_mm,
                          sectors=args.sectors, fixed=_fixed(args.fix, model), ci_method=args.ci,
                          n_bootstrap=args.bootstrap, out_dir=args.out)
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    tube = summary["tube"]
    print(f"{tube['model']} fit ({tube['wall']} wall), {tube['n_observations']} observations, "
          f"{tube['dof']} degrees of freedom, 95 % intervals: {tube['ci_method']}")
    for name, p in tube["parameters"].items():
        lo, hi = _show(p["ci_low"], p["unit"]), _show(p["ci_high"], p["unit"])
        print(f"  {name:10s} {_show(p['value'], p['unit']):>16s}   [{lo}, {hi}]"
              + ("  (fixed)" if p["fixed"] else ""))
    print("  residual SD: " + ", ".join(f"{k} {v:.3g}" for k, v in tube["residual_sd"].items()))
    for k, s in enumerate(summary.get("sectors", [])):
        vals = ", ".join(f"{n} {_show(p['value'], p['unit'])}"
                         for n, p in s["parameters"].items())
        print(f"  sector {k + 1}: {vals}")
    print(f"  wrote {summary['file']}" + (f" and {summary['figure']}" if "figure" in summary
                                          else ""))
    return 0
