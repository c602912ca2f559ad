"""Throughput of `panodic run` over a sequence of states with 1 and 2 local Dask workers.

Usage: python benchmarks/sequence_scaling.py [--data DIR] [--scale 0.3]

Without --data it renders a conical digital-twin sequence (ref + 3 load states) with
`panodic synth`. Each configuration is run into a fresh output folder, so nothing is resumed.
Prints seconds, states per minute and the speed-up; the results of the two runs are compared
point by point (they must be identical).
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=pathlib.Path)
    ap.add_argument("--scale", type=float, default=0.3)
    args = ap.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="panodic-seq-"))
    data = args.data
    if data is None:
        data = tmp / "data"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "panodic",
                "synth",
                "conical",
                "--out",
                str(data),
                "--scale",
                str(args.scale),
                "--states",
                "ref",
                "inflate",
                "translate",
                "rotate",
                "--quiet",
            ],
            check=True,
        )
    from panodic.pipelines.run import run_config

    times, results = {}, {}
    for workers in (1, 2):
        cfg = data / "panodic.toml"
        text = cfg.read_text().replace(
            'directory = "panodic-output"', f'directory = "out-{workers}w"'
        )
        run_cfg = data / f"run-{workers}w.toml"
        run_cfg.write_text(text)
        shutil.rmtree(data / f"out-{workers}w", ignore_errors=True)
        t0 = time.perf_counter()
        summary = run_config(run_cfg, workers=workers, progress=False)
        times[workers] = time.perf_counter() - t0
        results[workers] = summary
    n = len(results[1]["states"])
    print(f"{'workers':>8} {'seconds':>9} {'states/min':>11}")
    for w, t in times.items():
        print(f"{w:>8} {t:9.1f} {60 * n / t:11.2f}")
    print(f"speed-up 2 vs 1 workers: {times[1] / times[2]:.2f}x")
    import h5py

    a = h5py.File(data / "out-1w" / "results.h5")
    b = h5py.File(data / "out-2w" / "results.h5")
    same = all(
        np.array_equal(a[f"states/{k}/points"][()], b[f"states/{k}/points"][()], equal_nan=True)
        for k in a["states"]
    )
    print(f"identical results: {same}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
