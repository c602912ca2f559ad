"""``panodic rig check CONFIG``: draw the described rig and print its figures before calibrating.

The rig is the configuration's ``[rig]`` tables (``panodic config --template RIG`` writes them):
each camera's place and scale, the sample angles each view sees, the common ROI of neighbouring
views (the paper's Fig. 2) and what looks wrong, drawn to a PNG (top view, side view, coverage).
No image is read: a lab sees a typo in its description before it calibrates.
"""

from __future__ import annotations

import json
import pathlib


def register(subparsers) -> None:
    p = subparsers.add_parser("rig", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="rig_command", metavar="SUBCOMMAND")
    c = sub.add_parser("check", help="draw the configuration's rig to a PNG and print its figures",
                       description=__doc__.split("\n\n", 1)[1].strip())
    c.add_argument("config", metavar="CONFIG", help="the configuration (panodic.toml)")
    c.add_argument("--out", metavar="PNG",
                   help="the drawing (default: CONFIG's folder, <name>_rig.png)")
    c.add_argument("--json", action="store_true", help="print the figures as JSON")
    c.set_defaults(func=run)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def run(args) -> int:
    from panodic.errors import ConfigError
    from panodic.io.config import load_config, load_rig
    from panodic.rigs.coverage import coverage_to_dict, format_coverage, rig_coverage
    from panodic.viz.rig_figure import draw_rig

    cfg = load_config(args.config, check_calibration_file=False)
    desc = cfg.settings.rig
    names = list(cfg["images"]["cameras"])
    rig = load_rig(cfg)
    if not getattr(rig, "panoramic", False):
        raise ConfigError(f"{args.config}: rig check draws the panoramic rigs (a tube about the "
                          f"z axis that the views surround); the {cfg['rig']['type']} rig's "
                          "sample faces its cameras and is not drawn")
    if not desc.sample_radius_mm > 0 or not desc.sample_z_range_mm:
        raise ConfigError(f"{args.config}: rig check needs the sample it checks the views "
                          "against: set rig.sample_radius_mm and rig.sample_z_range_mm")
    cov = rig_coverage(rig, names, desc.sample_radius_mm, desc.sample_z_range_mm)
    src = pathlib.Path(args.config)
    out = pathlib.Path(args.out) if args.out else src.with_name(f"{src.stem}_rig.png")
    n_views = len(cov.views)
    title = f"{src.name}: {cfg['rig']['type']} rig, {len(names)} cameras, {n_views} views"
    draw_rig(rig, cov, names, out, title)
    if args.json:
        print(json.dumps({"config": str(src), "rig": cfg["rig"]["type"], "figure": str(out),
                          **coverage_to_dict(cov)}, indent=1))
        return 0
    header = [f"panodic rig check: {src} ({cfg['rig']['type']} rig as described: "
              f"{len(names)} cameras, {n_views} views)", *desc.summary_lines()]
    print(format_coverage(cov, header))
    print(f"wrote {out}")
    return 0
