"""``panodic demo [RIG]``: run a built-in demonstration and say where its files are."""

from __future__ import annotations

import pathlib

from panodic.errors import InputError

#: Demos available in this build; the measurement demos of the two rigs join later.
DEMOS = ("design",)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="run a built-in demonstration (default: set-up design for the paper's 12.7 mm post)",
        description="Run a built-in demonstration on built-in data and print where its files are.",
    )
    p.add_argument(
        "rig",
        nargs="?",
        default="design",
        metavar="RIG",
        help=f"which demo: {', '.join(DEMOS)} (default design)",
    )
    p.add_argument(
        "--out", default="demo-output", metavar="DIR", help="output folder (demo-output)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    if args.rig not in DEMOS:
        raise InputError(f"unknown demo {args.rig!r}; available: {', '.join(DEMOS)}")
    from panodic.design import run_demo

    out = pathlib.Path(args.out)
    result = run_demo(out)
    print(result["table"])
    print()
    for name, path in result["files"].items():
        print(f"{name:>6}: {path}")
    return 0
