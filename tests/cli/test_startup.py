"""Start-up of the command line: listing the commands loads no numerical library.

Not a timing test (timings depend on the machine and its load; ``benchmarks/startup.py`` prints
them): what is checked is which modules a fresh interpreter holds after the command, which is
what the time is made of (numpy + scipy + numba alone take about a second to import).
"""

import json
import os
import subprocess
import sys

import pytest

from panodic.cli.main import COMMANDS, main

#: Libraries that take tenths of a second or more each to import.
HEAVY = ("numpy", "scipy", "numba", "matplotlib", "h5py", "cv2", "pydantic", "dask")

_PROBE = """
import json, sys
from panodic.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print(json.dumps(sorted({name.split(".")[0] for name in sys.modules})), file=sys.stderr)
"""


def _top_modules_after(argv):
    src = os.path.join(os.path.dirname(__file__), "..", "..", "src")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *argv], capture_output=True, text=True, env=env, timeout=60
    )
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["bogus-command"]])
def test_listing_the_commands_imports_no_numerical_library(argv):
    loaded = _top_modules_after(argv)
    assert "panodic" in loaded
    heavy = sorted(loaded & set(HEAVY))
    assert not heavy, f"panodic {' '.join(argv)} imported {heavy}"


def test_a_subcommand_imports_what_it_needs():
    # the probe sees imports: `panodic dic --help` loads the numpy its module needs
    assert "numpy" in _top_modules_after(["dic", "--help"])


def test_every_listed_command_has_its_module_and_help(capsys):
    for name in COMMANDS:
        with pytest.raises(SystemExit) as exit_:
            main([name, "--help"])
        assert exit_.value.code == 0, name
        assert f"usage: panodic {name}" in capsys.readouterr().out


def test_the_listing_shows_every_summary(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    for name, summary in COMMANDS.items():
        assert name in out
        assert " ".join(summary.split()) in out
