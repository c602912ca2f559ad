"""The biprism and conical twins measured from a rig description a person typed, beside the
configuration ``panodic synth`` writes (issue #19's must-show; panodic.twin.typed_rig).

    .venv/bin/python benchmarks/typed_rig.py [biprism] [conical] [--out DIR] [--json]

Renders each twin at 0.2 of the paper's pixels per side, runs ``panodic run`` on both
configurations and prints each path's accuracy against the ground truth side by side.
"""

import argparse
import json
import pathlib
import tempfile

from panodic.twin.typed_rig import TYPED, format_comparison, typed_vs_synth


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("kinds", nargs="*", default=list(TYPED), choices=list(TYPED))
    p.add_argument("--out", help="working folder (default: a temporary one)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(a.out or tmp)
        for kind in a.kinds:
            result = typed_vs_synth(kind, root / kind)
            if a.json:
                print(json.dumps({"kind": kind, **result}, indent=1, default=float))
            else:
                print(format_comparison(kind, result))


if __name__ == "__main__":
    main()
