"""Latency of ``panodic run CONFIG --watch`` against the per-state cost of ``panodic run``.

Usage: ``python benchmarks/watch_latency.py [--scale 0.2] [--report]``

Renders the conical digital twin (``ref inflate translate rotate``, the ``panodic demo conical``
configuration) and runs it twice:

1. ``panodic run`` on the complete folder: its per-state cost is the time measuring the states
   divided by their number (the calibration is made first and not timed);
2. the watch on a folder whose image folders start empty, with the calibration of run 1 (the
   calibration images are there before a test starts). A feeder thread plays the cameras: it
   writes the four images of the next state (each to a hidden name, then renamed, as camera
   software does) once the update of the previous state has ended (its results, exports and
   report written), so each latency is that of a state arriving at an idle watch.

For each state it prints the latency (its last image written -> its results in results.h5, and
-> the last file of the update), the update's measuring and writing times and the ratio of the
latency to the per-state cost (target <= 1.5), and beside them the accuracy figures of both runs
(valid points, mean E1): the watch's final results are those of the batch run.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import tempfile
import threading
import time

STATES = ("ref", "inflate", "translate", "rotate")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=0.2, help="of the paper's sensor")
    ap.add_argument("--report", action="store_true", help="write the HTML report as it goes")
    args = ap.parse_args()
    from panodic.io.config import load_config
    from panodic.pipelines.run import calibrate_config, run_config
    from panodic.pipelines.sequence import load_state
    from panodic.pipelines.watch import watch_config
    from panodic.twin.conical_demo import twin_dataset

    tmp = pathlib.Path(tempfile.mkdtemp(prefix="panodic-watch-"))
    t0 = time.perf_counter()
    report = "true" if args.report else "false"
    cfg_path = twin_dataset(tmp / "data", args.scale, STATES, formats='["hdf5"]', report=report,
                            directory='"out"')
    print(f"rendered the twin at scale {args.scale} in {time.perf_counter() - t0:.1f} s; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    calibrate_config(cfg_path)
    batch = run_config(cfg_path, progress=False)
    per_state_s = batch["measuring_seconds"] / len(batch["measured"])
    print(f"panodic run: {len(batch['measured'])} states measured in "
          f"{batch['measuring_seconds']:.1f} s ({per_state_s:.1f} s per state), results and "
          f"report {batch['writing_seconds']:.1f} s")

    live = tmp / "live"
    live.mkdir()
    for name in ("calibration", "rig.json", "panodic.toml"):
        src = tmp / "data" / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, live / name)
    (live / "out").mkdir()
    shutil.copy2(tmp / "data" / "out" / "calibration.json", live / "out")
    cfg = load_config(live / "panodic.toml")

    def written(state):
        """The update that measured the state has ended: outputs.json, its last file, was
        written after the state was stored (stat calls only: the feeder must not take the CPU
        from the watch). The next state then arrives at an idle watch, as in a test whose
        states are further apart than an update."""
        try:
            stored = (live / "out" / "states" / f"{state}.npz").stat().st_mtime_ns
            return (live / "out" / "outputs.json").stat().st_mtime_ns >= stored
        except FileNotFoundError:
            return False

    def cameras():
        for state in STATES:
            for cam in cfg["images"]["cameras"]:
                src = tmp / "data" / "images" / state / f"{cam}.tif"
                dst = cfg.resolve(cfg["images"]["pattern"].format(camera=cam, state=state))
                dst.parent.mkdir(parents=True, exist_ok=True)
                hidden = dst.with_name(f".{dst.name}.part")
                shutil.copyfile(src, hidden)
                os.replace(hidden, dst)
            while not written(state):
                time.sleep(0.05)

    feeder = threading.Thread(target=cameras, daemon=True)
    feeder.start()
    watched = watch_config(live / "panodic.toml", progress=False)
    feeder.join()
    print("per state: latency = its last image written -> results.h5 (-> all files); the "
          "update's time and its assembly + files; the state's measuring time in the watch and "
          "in panodic run; ratio = latency / run's measuring")
    print(f"{'state':>10} {'latency s':>10} {'all files s':>12} {'update s':>9} "
          f"{'writing s':>10} {'measure s':>10} {'run s':>6} {'ratio':>6} {'valid (run)':>12} "
          f"{'mean E1 watch / run':>22}")
    for s in STATES:
        lat = watched["latency_s"][s]
        cost_w = float(load_state(live / "out", s)["seconds"])
        cost_b = float(load_state(tmp / "data" / "out", s)["seconds"])
        e1w, e1b = watched.get("E1_mean", {}).get(s), batch.get("E1_mean", {}).get(s)
        e1 = "-" if e1w is None else f"{e1w:.5f} / {e1b:.5f}"
        print(f"{s:>10} {lat:10.2f} {watched['outputs_latency_s'][s]:12.2f} "
              f"{watched['update_s'][s]:9.2f} {watched['writing_s'][s]:10.2f} {cost_w:10.2f} "
              f"{cost_b:6.2f} {lat / cost_b:6.2f} "
              f"{watched['valid_points'][s]:>5} ({batch['valid_points'][s]:>4}) {e1:>22}")
    print(f"run.watch_settle_s {cfg['run']['watch_settle_s']} s and run.watch_poll_s "
          f"{cfg['run']['watch_poll_s']} s are part of every latency")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
