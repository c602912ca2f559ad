"""Start-up cost of the command line: ``panodic --help`` and ``panodic dic``'s overhead.

Prints, each as the best and the median of ``--repeats`` fresh interpreters (wall seconds, and the
process CPU seconds, which a shared machine's load inflates much less):

* ``python -c pass``: the interpreter alone (the floor under any command);
* ``panodic --help``: the listing of the commands (imports only ``panodic.cli.main``);
* ``panodic dic REF CUR --out CSV`` on the DIC Challenge 1.0 Sample1 pair (512 x 512 px, frames
  00 and 05: moved by (+0.25, -0.25) px), with the correlation time the command prints, and
  its *overhead*: the command's wall time less the time of the same ``correlate`` call measured
  warm in one process (imports, numba's loading of its cached kernels, image reading, noise
  prediction and the CSV are all overhead). The measured mean u, v are printed beside it.

The machine's load average is printed first: on the project's 2-core machine shared by several
engineers the wall times grow with it. The numba kernels are compiled into their cache by a
first, untimed ``panodic dic`` run.

Usage: ``python benchmarks/startup.py [--repeats 5]``
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAMPLE1 = ROOT.parent / "shared" / "data" / "dic-challenge-1" / "Sample1"
PAIR = ("trxy_s2_00.tif", "trxy_s2_05.tif")
SHIFT_PX = (0.25, -0.25)  # frame 05 of Sample1: 5 x (+0.05, -0.05) px


def _env():
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"),
                                                       os.environ.get("PYTHONPATH", "")]))


def timed(argv):
    """(wall s, CPU s of the child, stdout) of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, env=_env(), check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def report(label, runs):
    walls = [r[0] for r in runs]
    cpus = [r[1] for r in runs]
    print(f"{label:<28} wall best {min(walls):6.3f} s, median {statistics.median(walls):6.3f} s; "
          f"CPU best {min(cpus):6.3f} s, median {statistics.median(cpus):6.3f} s")


def warm_correlation_s(ref_path, cur_path, repeats):
    """Best time of the ``correlate`` call ``panodic dic`` makes, in a process already warm."""
    code = f"""
import time, warnings
from panodic.cli.main import build_parser
from panodic.cli.dic import _settings, load_grey, load_inputs
from panodic.dic.api import correlate
args = build_parser(["dic", {str(ref_path)!r}, {str(cur_path)!r}]).parse_args(
    ["dic", {str(ref_path)!r}, {str(cur_path)!r}])
settings = _settings(args)
ref, roi, xy = load_inputs(args, settings)
cur = load_grey(args.current[0], "current", ref.shape)
best = float("inf")
for _ in range({repeats + 1}):
    t0 = time.perf_counter()
    correlate(ref, cur, xy, settings=settings, roi=roi)
    best = min(best, time.perf_counter() - t0)
print(best)
"""
    return float(timed([sys.executable, "-c", code])[2].strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg())
          + f" on {os.cpu_count()} cores")
    py = sys.executable
    report("python -c pass", [timed([py, "-c", "pass"]) for _ in range(args.repeats)])
    report("panodic --help", [timed([py, "-m", "panodic", "--help"]) for _ in range(args.repeats)])
    if not SAMPLE1.exists():
        print(f"panodic dic: skipped, the DIC Challenge data are not at {SAMPLE1}")
        return 0
    ref, cur = (SAMPLE1 / name for name in PAIR)
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [py, "-m", "panodic", "dic", str(ref), str(cur), "--out", f"{tmp}/out.csv"]
        timed(cmd)  # numba's cache filled, files in the page cache
        runs = [timed(cmd) for _ in range(args.repeats)]
    report("panodic dic (whole command)", runs)
    printed = [float(re.search(r"^time: ([0-9.]+) s", r[2], re.M).group(1)) for r in runs]
    uv = re.search(r"u px: mean ([-+0-9.]+) .*v px: mean ([-+0-9.]+)", runs[0][2])
    warm = warm_correlation_s(ref, cur, args.repeats)
    walls = [r[0] for r in runs]
    print(f"{'':<28} correlation as printed by the command: median "
          f"{statistics.median(printed):.3f} s (numba's kernels loaded from its cache inside it)")
    print(f"{'':<28} the same correlate call warm in one process: best {warm:.3f} s")
    print(f"panodic dic overhead        best {min(walls) - warm:6.3f} s, median "
          f"{statistics.median(walls) - warm:6.3f} s (whole command - warm correlation)")
    print(f"{'':<28} accuracy: mean u {uv.group(1)} px, v {uv.group(2)} px "
          f"(imposed {SHIFT_PX[0]:+.2f}, {SHIFT_PX[1]:+.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
