"""Speed of panodic's subset DIC (points per second) against installed Python peers.

Rendered 1024 × 1024 speckle (tests/dic/_speckle.py: analytic Gaussians at the inverse-deformed
positions, 2 × 2 supersampling) under a smooth non-uniform field; subset centres every 8 px.

For each subset size (21, 31, 41 px) and shape order (1, 2) it prints

* ``auto``: the whole ``correlate`` call with no user input: B-spline prefilter of both images,
  reference gradients, FFT seeds, reliability-guided propagation (Pan's priority queue in the
  region of each seed, all regions in one parallel numba call), IC-GN (quintic B-spline,
  convergence 1e-3 px, at most 50 iterations) — what a user waits for;
* ``guess``: ``correlate`` with the same integer-pixel start at every point that the peers get
  (prefilter and gradients included, as the peers' timings include their precomputation);

with the mean iterations and the RMS error against the imposed field (so speed cannot come from
weaker convergence), points per CPU-second (process CPU time of all threads: a load-independent
figure on a shared machine; two idle cores give at most twice it), then the peers from
``benchmarks/dic_peers.py`` on the same images, points and start, and the ratio. Threads: numba
uses ``NUMBA_NUM_THREADS`` (2 on the project machine); run ``taskset -c 0,1 python
benchmarks/dic_speed.py`` on a larger machine to reproduce two cores.

Usage: ``python benchmarks/dic_speed.py [--size 1024] [--step 8] [--repeats 5] [--no-peers]``
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "dic"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _speckle import Speckle, render  # noqa: E402

from panodic.dic import DICSettings, correlate, grid_points  # noqa: E402


def field(size):
    """The imposed Lagrangian displacement (u, v) px at material points (x, y) px."""
    c = (size - 1) / 2.0

    def uv(x, y):
        u = 0.3 + 0.004 * (x - c) + 0.5 * np.sin(2 * np.pi * y / 400.0)
        v = -0.2 + 0.002 * (y - c) + 0.3 * np.cos(2 * np.pi * x / 500.0)
        return u, v

    return uv


def make_images(size=1024, seed=0):
    shape = (size, size)
    pat = Speckle(shape, seed=seed)
    return render(pat, shape, ss=2), render(pat, shape, field(size), ss=2)


def _best_time(fn, repeats):
    """Best wall time and best process CPU time (all threads) of ``repeats`` calls."""
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def time_panodic(ref, cur, subset, order, step, repeats, guess_uv=None):
    """Best-of-``repeats`` wall time of one ``correlate`` call and its accuracy figures."""
    st = DICSettings(subset_size_px=subset, step_px=step, order=order)
    xy = grid_points(ref.shape, subset, step)
    run = (lambda: correlate(ref, cur, settings=st)) if guess_uv is None else (
        lambda: correlate(ref, cur, xy, settings=st, guess=guess_uv))
    run()  # numba cache load / compile
    seconds, cpu, res = _best_time(run, repeats)
    u_true, v_true = field(ref.shape[0])(res.xy[:, 0], res.xy[:, 1])
    ok = res.valid
    err = np.hypot(res.u[ok] - u_true[ok], res.v[ok] - v_true[ok])
    return {
        "points": len(res.xy),
        "seconds": seconds,
        "points_per_s": len(res.xy) / seconds,
        "points_per_cpu_s": len(res.xy) / cpu,
        "valid": ok.mean(),
        "iterations": res.iterations[ok].mean(),
        "rms_err_px": float(np.sqrt(np.mean(err**2))),
        "xy": res.xy,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--step", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--subsets", type=int, nargs="+", default=[21, 31, 41])
    ap.add_argument("--no-peers", action="store_true")
    args = ap.parse_args(argv)

    import numba

    t0 = time.perf_counter()
    ref, cur = make_images(args.size)
    print(f"rendered {args.size}x{args.size} speckle pair in {time.perf_counter() - t0:.1f} s; "
          f"numba threads: {numba.get_num_threads()}")
    print(f"{'subset':>6} {'order':>5} {'mode':>6} {'points':>7} {'s':>7} {'points/s':>9} "
          f"{'valid':>6} {'iter':>5} {'rms err px':>10} {'pts/cpu-s':>10}")
    best = {}
    for subset in args.subsets:
        xy = grid_points(ref.shape, subset, args.step)
        u, v = field(args.size)(xy[:, 0], xy[:, 1])
        guess = np.column_stack([np.rint(u), np.rint(v)])
        for order in (1, 2):
            for mode in ("auto", "guess"):
                r = time_panodic(ref, cur, subset, order, args.step, args.repeats,
                                 None if mode == "auto" else guess)
                best[(subset, order, mode)] = r
                print(f"{subset:>6} {order:>5} {mode:>6} {r['points']:>7} {r['seconds']:>7.3f} "
                      f"{r['points_per_s']:>9.0f} {r['valid']:>6.3f} {r['iterations']:>5.2f} "
                      f"{r['rms_err_px']:>10.5f} {r['points_per_cpu_s']:>10.0f}")
        if args.no_peers:
            continue
        try:
            from dic_peers import peer_timings
        except ImportError:
            continue
        fastest = None
        for peer in peer_timings(ref, cur, xy, subset, guess):
            if fastest is None or peer["points_per_s"] > fastest["points_per_s"]:
                fastest = peer
            ok = np.asarray(peer["valid"], dtype=bool)
            e = np.hypot(peer["uv"][ok, 0] - u[ok], peer["uv"][ok, 1] - v[ok])
            ours = best[(subset, 1, "guess")]["points_per_s"]
            cpu_ratio = best[(subset, 1, "auto")]["points_per_cpu_s"] / peer["points_per_cpu_s"]
            print(f"{subset:>6} {1:>5} {'peer':>6} {peer['points']:>7} {peer['seconds']:>7.3f} "
                  f"{peer['points_per_s']:>9.0f} {ok.mean():>6.3f} {'':>5} "
                  f"{np.sqrt(np.mean(e**2)):>10.5f} {peer['points_per_cpu_s']:>10.0f}  "
                  f"{peer['name']}: panodic guess / peer = {ours / peer['points_per_s']:.1f}x, "
                  f"auto / peer = "
                  f"{best[(subset, 1, 'auto')]['points_per_s'] / peer['points_per_s']:.1f}x "
                  f"(per CPU-second: {cpu_ratio:.1f}x)")
        if fastest is not None and subset == 31:
            auto = best[(31, 1, "auto")]["points_per_s"]
            cpu_ratio = best[(31, 1, "auto")]["points_per_cpu_s"] / fastest["points_per_cpu_s"]
            print(f"issue #3 goals at 31 px, first order, automatic start: {auto:,.0f} points/s "
                  f"(goal >= 50,000: {'met' if auto >= 50000 else 'NOT met'}); "
                  f"{auto / fastest['points_per_s']:.1f}x the fastest peer ({fastest['name']}; "
                  f"goal >= 5x: {'met' if auto >= 5 * fastest['points_per_s'] else 'NOT met'}; "
                  f"per CPU-second {cpu_ratio:.1f}x)")


if __name__ == "__main__":
    main()
