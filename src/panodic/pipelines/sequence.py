"""Run a measurement over a sequence of states: parallel, resumable, atomic per-state results.

Each state is measured by a picklable callable ``measure(state) -> dict[str, np.ndarray]`` (images
are read inside it, so only one state's images are in memory per worker). Finished states are stored
as ``<out>/states/<state>.npz`` through an atomic rename, so an interrupted run (killed process,
full disk) loses only the states in progress, and a re-run skips the finished ones.

Workers: ``workers = 1`` runs in this process; ``workers > 1`` starts a local Dask cluster;
``scheduler = "tcp://HOST:PORT"`` uses an existing Dask distributed cluster.
"""

from __future__ import annotations

import json
import pathlib
from collections.abc import Callable, Sequence

import numpy as np
from tqdm.auto import tqdm

from panodic.errors import PanodicError
from panodic.io.atomic import atomic_path


def state_file(out_dir, state: str) -> pathlib.Path:
    return pathlib.Path(out_dir) / "states" / f"{state}.npz"


def load_state(out_dir, state: str) -> dict[str, np.ndarray] | None:
    """The stored result of a finished state, or None when it is absent or unreadable."""
    path = state_file(out_dir, state)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError):
        return None


def save_state(out_dir, state: str, result: dict[str, np.ndarray]) -> pathlib.Path:
    path = state_file(out_dir, state)
    arrays = {k: np.asarray(v) for k, v in result.items()}
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return path


def _client(workers: int, scheduler: str):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except OSError as exc:
            raise PanodicError(
                f"cannot reach the Dask scheduler at {scheduler}: {exc}; start it "
                "with `dask scheduler` or leave --scheduler out"
            ) from None
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    return Client(cluster), cluster


def run_states(
    states: Sequence[str],
    measure: Callable[[str], dict],
    out_dir,
    *,
    workers: int = 1,
    scheduler: str = "",
    progress: bool = True,
) -> dict[str, dict[str, np.ndarray]]:
    """Measure every state not yet stored in ``out_dir``; return all results by state name."""
    states = list(states)
    if len(set(states)) != len(states):
        raise PanodicError("state names must be unique")
    done = {s: r for s in states if (r := load_state(out_dir, s)) is not None}
    todo = [s for s in states if s not in done]
    bar = tqdm(
        total=len(states), initial=len(done), desc="states", unit="state", disable=not progress
    )
    if todo and workers <= 1 and not scheduler:
        for s in todo:
            result = measure(s)
            save_state(out_dir, s, result)
            done[s] = load_state(out_dir, s)
            bar.update(1)
    elif todo:
        from dask.distributed import as_completed

        client, cluster = _client(workers, scheduler)
        try:
            futures = {
                client.submit(measure, s, key=f"panodic-state-{s}", pure=False): s for s in todo
            }
            for fut in as_completed(futures):
                s = futures[fut]
                save_state(out_dir, s, fut.result())
                done[s] = load_state(out_dir, s)
                bar.update(1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    bar.close()
    index = pathlib.Path(out_dir) / "states" / "index.json"
    with atomic_path(index) as tmp:
        tmp.write_text(json.dumps({"states": states}, indent=1))
    return {s: done[s] for s in states}
