"""``panodic`` command line: parse arguments, call a pipeline, print results.

Each subcommand lives in its own module ``panodic.cli.<name>`` exposing ``register(subparsers)``,
which adds its parser and sets ``func`` (a callable taking the parsed arguments and returning an
exit status). Bad input never produces a traceback: it gives one line on stderr and status 2.

Only the module of the subcommand being run is imported: the one-line summaries that
``panodic --help`` lists live here, so listing the commands imports no numerical library
(``tests/test_startup.py``; ``benchmarks/startup.py`` prints the times).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

from panodic import __version__
from panodic.errors import PanodicError

#: Subcommand modules and their one-line summaries, in the order ``panodic --help`` lists them.
COMMANDS = {
    "design": "set-up design: common ROI, distances, depth of field, recommended camera count",
    "dic": "2-D subset DIC between a reference and a current image (CSV per point)",
    "synth": "render a synthetic data set with ground truth through a rig (digital twin)",
    "calibrate": "calibrate cameras (intrinsics, stereo) and compare calibrations",
    "demo": "run a digital-twin demonstration (default: the biprism rig, quick)",
    "run": "run a configured measurement (images -> shape, strain, files, report)",
    "fit": "fit a strain-energy model (Fung, HGO, four-fibre) to a run's loads and kinematics",
    "config": "write a configuration template or check a file",
    "rig": "check a rig description: draw it and print what each camera sees",
    "align": "residual misalignment of two images (shift, rotation, scale) + difference image",
    "speckle": "speckle quality: size, gradient, contrast, saturation, noise, predicted subset "
    "noise",
}


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


class _Commands(argparse._SubParsersAction):
    """The subcommands' action: a command's summary comes from :data:`COMMANDS`."""

    def add_parser(self, name, **kwargs):
        kwargs.setdefault("help", COMMANDS.get(name))
        return super().add_parser(name, **kwargs)


def _requested_command(argv) -> str | None:
    """The subcommand named on the command line (the first word that is not an option)."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(argv=None) -> argparse.ArgumentParser:
    """The parser of ``panodic``, with the full parser of the requested subcommand only.

    Parameters
    ----------
    argv : list of str, optional
        The arguments to be parsed (default ``sys.argv[1:]``); the subcommand they name is imported
        and registered, every other command is listed by its summary alone.
    """
    argv = sys.argv[1:] if argv is None else argv
    parser = _OneLineParser(prog="panodic", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"panodic {__version__}")
    sub = parser.add_subparsers(
        dest="command", parser_class=_OneLineParser, metavar="COMMAND", action=_Commands
    )
    requested = _requested_command(argv)
    for name in COMMANDS:
        if importlib.util.find_spec(f"panodic.cli.{name}") is None:
            continue  # command not available in this build
        if name == requested:
            importlib.import_module(f"panodic.cli.{name}").register(sub)
        else:
            sub.add_parser(name, add_help=False)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except PanodicError as exc:
        sys.stderr.write(f"panodic {args.command}: error: {exc}\n")
        return 2
    except BrokenPipeError:  # e.g. `panodic design | head`: the reader left; nothing to report
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        sys.stderr.write("panodic: interrupted; finished results are kept\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
