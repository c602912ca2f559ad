"""Time per state of the multi-biprism pipeline and its split (issue #8).

    .venv/bin/python benchmarks/biprism_pipeline.py [--scale 0.5] [--out /tmp/biprism_bench]

Runs the post stage (reference reconstruction + one rigid-translation state) of the digital twin
and prints the seconds per state with the split (tracking DIC, triangulation, mesh, strain).
"""

import argparse
import json
import time

from panodic.pipelines.biprism import BiprismDemoConfig, run_biprism_demo


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--out", default="/tmp/biprism_bench")
    a = ap.parse_args()
    t0 = time.perf_counter()
    s = run_biprism_demo(a.out, config=BiprismDemoConfig(scale=a.scale),
                         stages=("poses", "prism", "post"))
    print(json.dumps({"scale": a.scale, "image_size_px": s["settings"]["image_size_px"],
                      "seconds_per_state": s["seconds_per_state"],
                      "split_s": s["state_split_s"], "total_s": time.perf_counter() - t0,
                      "errors": s["errors"]}, indent=1))


if __name__ == "__main__":
    main()
