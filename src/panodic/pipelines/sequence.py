"""Run a measurement over a sequence of states: parallel, resumable, atomic per-state results.

Each state is measured by a picklable callable ``measure(state) -> dict[str, np.ndarray]`` (images
are read inside it, so only one state's images are in memory per worker). Finished states are stored
as ``<out>/states/<state>.npz`` through an atomic rename, so an interrupted run (killed process,
full disk) loses only the states in progress, and a re-run skips the finished ones.

With ``keys`` (state -> :class:`panodic.pipelines.run_key.StateKey`) every stored state carries
its run key (arrays ``_panodic_key``, ``_panodic_key_parts``) and is reused only under the same
key; :func:`plan_states` says which states are reused and why the others are measured. A stored
file that cannot be read whole (truncated, a bad zip CRC) is measured again.

Workers: ``workers = 1`` runs in this process; ``workers > 1`` starts a local Dask cluster;
``scheduler = "tcp://HOST:PORT"`` uses an existing Dask distributed cluster.
"""

from __future__ import annotations

import json
import pathlib
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm.auto import tqdm

from panodic.errors import PanodicError
from panodic.io.atomic import atomic_path

#: array names a stored state reserves for its run key
KEY, KEY_PARTS = "_panodic_key", "_panodic_key_parts"


def state_file(out_dir, state: str) -> pathlib.Path:
    return pathlib.Path(out_dir) / "states" / f"{state}.npz"


def _read(path: pathlib.Path) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError):
        return None


def load_stored(out_dir, state: str) -> tuple[dict, str | None, dict | None] | None:
    """``(arrays, key, key parts)`` of a stored state (key None when stored without one), or
    None when it is absent or cannot be read whole."""
    path = state_file(out_dir, state)
    if not path.is_file():
        return None
    data = _read(path)
    if data is None:
        return None
    key = str(data.pop(KEY)) if KEY in data else None
    try:
        parts = json.loads(str(data.pop(KEY_PARTS))) if KEY_PARTS in data else None
    except ValueError:
        return None
    return data, key, parts


def load_state(out_dir, state: str) -> dict[str, np.ndarray] | None:
    """The stored result of a finished state, or None when it is absent or unreadable."""
    stored = load_stored(out_dir, state)
    return None if stored is None else stored[0]


def save_state(out_dir, state: str, result: dict[str, np.ndarray], key=None) -> pathlib.Path:
    """Store one state's arrays atomically, with its run key (a StateKey) when given."""
    path = state_file(out_dir, state)
    arrays = {k: np.asarray(v) for k, v in result.items()}
    if KEY in arrays or KEY_PARTS in arrays:
        raise PanodicError(f"state {state!r}: the names {KEY} and {KEY_PARTS} are reserved")
    if key is not None:
        arrays[KEY] = np.array(key.key)
        arrays[KEY_PARTS] = np.array(json.dumps(key.parts, sort_keys=True))
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return path


@dataclass
class StatePlan:
    """Which states a run reuses (their stored arrays) and which it measures (state -> why)."""

    reused: dict = field(default_factory=dict)
    todo: dict = field(default_factory=dict)


def plan_states(states: Sequence[str], out_dir, keys: dict | None = None) -> StatePlan:
    """Reuse every stored state whose run key is ``keys[state]`` (any stored state when ``keys``
    is None); the others are to be measured, with the reason."""
    from panodic.pipelines.run_key import why_remeasured

    plan = StatePlan()
    for s in states:
        stored = load_stored(out_dir, s)
        if stored is None:
            damaged = state_file(out_dir, s).is_file()
            plan.todo[s] = "its stored file is damaged" if damaged else "not measured yet"
        elif keys is None or stored[1] == keys[s].key:
            plan.reused[s] = stored[0]
        else:
            plan.todo[s] = why_remeasured(stored[2], keys[s])
    return plan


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
    keys: dict | None = None,
    plan: StatePlan | None = None,
    check: Callable[[str], None] | None = None,
) -> dict[str, dict[str, np.ndarray]]:
    """Measure every state not stored in ``out_dir`` (under its run key ``keys[state]`` when
    given; ``plan``: a :func:`plan_states` already made); return all results by state name.

    ``check(state)``, called when a state is measured and before it is stored, raises when the
    state's result must not be stored under its key (its input files changed while it was
    measured); the states stored before are kept."""
    states = list(states)
    if len(set(states)) != len(states):
        raise PanodicError("state names must be unique")
    plan = plan_states(states, out_dir, keys) if plan is None else plan
    done = dict(plan.reused)
    todo = [s for s in states if s not in done]

    def key(s):
        return None if keys is None else keys[s]

    bar = tqdm(
        total=len(states), initial=len(done), desc="states", unit="state", disable=not progress
    )
    if todo and workers <= 1 and not scheduler:
        for s in todo:
            result = measure(s)
            if check is not None:
                check(s)
            save_state(out_dir, s, result, key(s))
            done[s] = load_state(out_dir, s)  # what a resumed run reads: the same bits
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
                result = fut.result()
                if check is not None:
                    check(s)
                save_state(out_dir, s, result, key(s))
                done[s] = load_state(out_dir, s)
                bar.update(1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    bar.close()
    index = pathlib.Path(out_dir) / "states" / "index.json"
    doc = {"states": states}
    if keys is not None:
        doc["keys"] = {s: keys[s].key for s in states}
    with atomic_path(index) as tmp:
        tmp.write_text(json.dumps(doc, indent=1))
    missing = [s for s in states if done.get(s) is None]
    if missing:  # stored, then unreadable: the disk lost what was just written
        raise PanodicError(f"states {missing} were stored in {pathlib.Path(out_dir) / 'states'} "
                           "but cannot be read back; check the disk and run again")
    return {s: done[s] for s in states}
