"""``panodic config``: write a commented configuration template, or check a configuration file."""

from __future__ import annotations

import pathlib
import sys

from panodic.errors import ConfigError
from panodic.io.atomic import atomic_path
from panodic.io.config import load_config
from panodic.io.config_templates import template
from panodic.rigs import rig_names


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "config",
        description="Write a fully commented example configuration "
        "(--template RIG) or validate one (--check FILE).",
    )
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--template", choices=rig_names(), metavar="RIG",
        help=f"rig type: {', '.join(rig_names())}"
    )
    g.add_argument("--check", metavar="FILE",
                   help="validate a configuration file and its images (before any work)")
    p.add_argument("--out", metavar="FILE", help="write the template here instead of stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.check:
        from panodic.pipelines.run import check_images

        cfg = load_config(args.check)
        check_images(cfg)  # what `panodic run` checks before any work
        print(
            f"{args.check}: valid {cfg['rig']['type']} configuration, "
            f"{len(cfg['images']['cameras'])} cameras, {len(cfg['images']['states'])} states, "
            "every image readable"
        )
        return 0
    text = template(args.template)
    if not args.out:
        sys.stdout.write(text)
        return 0
    out = pathlib.Path(args.out)
    if out.exists():
        raise ConfigError(f"{out} exists; choose another --out or remove it first")
    with atomic_path(out, suffix=".toml") as tmp:
        tmp.write_text(text)
    print(f"wrote {out}")
    return 0
