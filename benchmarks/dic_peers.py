"""Python DIC peers for the speed benchmark, run on the same images and points as panodic.

Peers are optional: they are installed into the venv by hand for benchmarking only and are not
dependencies of panodic (``pip install --no-deps al-dic``: its declared dependencies would pull
PySide6 and replace opencv-python-headless; its solver needs only numpy, scipy and numba).

Each peer function takes ``(reference, current, xy (N, 2) px, subset_size_px, guess_uv (N, 2))``
and returns a dict ``{"name", "points", "seconds", "points_per_s", "cpu_seconds",
"points_per_cpu_s", "uv" (N, 2), "valid" (N,)}`` or ``None`` when the peer is not installed.
The timed part is the peer's local IC-GN over all points, after one warm-up call that compiles its
numba kernels, best of 3, with the reference precomputation (subset extraction, gradients,
Hessians) included, as panodic's timing includes its own. CPU seconds (all threads) are given too:
on a shared machine they are steadier than wall time.

Peers checked on this machine (``pip index versions``): al-dic 1.0.3 (installed, local IC-GN
used here), sun-dic 0.0.35, pyvale 2026.10.2, muDIC 0.2.1 (available, not installed); py2dic not
on the index.

Run ``python benchmarks/dic_peers.py`` to time the peers alone on rendered 1024 × 1024 speckle.
"""

from __future__ import annotations

import time

import numpy as np


def aldic_local_icgn(
    reference, current, xy, subset_size_px, guess_uv, tol=1e-3, max_iter=50, repeats=3
):
    """AL-DIC's first-order local IC-GN (numba prange, bicubic interpolation, 7-point gradients).

    ``subset_size_px`` odd: AL-DIC's ``winsize`` is the subset size minus one. Its convergence test
    is ``|dp| < tol`` on the unscaled increment; ``tol = 1e-3`` matches panodic's 1e-3 px.
    The best of ``repeats`` timed runs is reported (the machine is shared; the best run is the
    least disturbed one).
    """
    try:
        from al_dic.core.data_structures import DICPara
        from al_dic.io.image_ops import compute_image_gradient
        from al_dic.solver.local_icgn import local_icgn_precompute, local_icgn_solve_subset
    except ImportError:
        return None
    f = np.ascontiguousarray(reference, dtype=np.float64)
    g = np.ascontiguousarray(current, dtype=np.float64)
    coords = np.ascontiguousarray(xy, dtype=np.float64)
    para = DICPara(winsize=int(subset_size_px) - 1, icgn_max_iter=int(max_iter))
    u0 = np.ascontiguousarray(guess_uv, dtype=np.float64)

    def solve():
        grads = compute_image_gradient(f)
        ctx = local_icgn_precompute(coords, grads, f, para)
        uv, _, iters = local_icgn_solve_subset(ctx, None, u0, g, tol)
        return uv, iters

    solve()  # compile / load numba caches
    seconds = cpu_seconds = np.inf
    for _ in range(max(1, int(repeats))):
        t0, c0 = time.perf_counter(), time.process_time()
        uv, iters = solve()
        seconds = min(seconds, time.perf_counter() - t0)
        cpu_seconds = min(cpu_seconds, time.process_time() - c0)
    return {
        "name": "al-dic 1.0.3 local IC-GN",
        "points": len(coords),
        "seconds": seconds,
        "points_per_s": len(coords) / seconds,
        "cpu_seconds": cpu_seconds,  # all threads of this process; robust on a shared machine
        "points_per_cpu_s": len(coords) / cpu_seconds,
        "uv": np.asarray(uv),
        "valid": np.asarray(iters) <= max_iter,
    }


PEERS = (aldic_local_icgn,)


def peer_timings(reference, current, xy, subset_size_px, guess_uv) -> list[dict]:
    """Run every installed peer on the same images and points; skipped peers are left out."""
    out = []
    for peer in PEERS:
        res = peer(reference, current, xy, subset_size_px, guess_uv)
        if res is not None:
            out.append(res)
    return out


def _rendered_pair(size=1024, shift=(0.35, -0.6), seed=0):
    """Exact pixel-integrated Gaussian speckle, and the same pattern translated by ``shift``."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "dic"))
    from _speckle_rot import render, speckle_centres

    centres, amps = speckle_centres((size, size), seed=seed, margin=0.05)
    return render((size, size), centres, amps), render((size, size), centres + shift, amps)


def main():
    import numba

    shift = (0.35, -0.6)
    ref, cur = _rendered_pair(shift=shift)
    print(
        f"peers on a 1024 x 1024 rendered speckle pair, shift {shift} px, numba threads "
        f"{numba.get_num_threads()}"
    )
    print(
        f"{'peer':28s} {'subset':>6s} {'points':>7s} {'s':>7s} {'points/s':>9s} "
        f"{'pts/cpu-s':>9s} {'mean err u':>11s} {'sd u':>8s}"
    )
    for subset in (21, 31, 41):
        h = subset // 2
        g = np.arange(h + 8, 1024 - h - 8, 8, dtype=float)
        gx, gy = np.meshgrid(g, g)
        xy = np.column_stack([gx.ravel(), gy.ravel()])
        guess = np.zeros_like(xy)  # within the convergence basin of a 0.7 px shift
        for r in peer_timings(ref, cur, xy, subset, guess):
            eu = r["uv"][r["valid"], 0] - shift[0]
            print(
                f"{r['name']:28s} {subset:6d} {r['points']:7d} {r['seconds']:7.2f} "
                f"{r['points_per_s']:9.0f} {r['points_per_cpu_s']:9.0f} {eu.mean():+11.5f} "
                f"{eu.std():8.5f}"
            )


if __name__ == "__main__":
    main()
