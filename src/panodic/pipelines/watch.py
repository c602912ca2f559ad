"""``panodic run CONFIG --watch``: measure each state as soon as its images have arrived.

During a test the camera software writes one image per camera and state into the folders that
``images.pattern`` names. The watch looks at them every ``run.watch_poll_s`` and takes a state
once each of its camera images is *complete* (:class:`ImageArrivals`): the file exists, its size
and modification time have not changed for ``run.watch_settle_s`` (a file still being written in
place keeps changing; one renamed into place is complete once it has settled), and its header
reads. The reference state comes first (every state is measured against it).

Whenever states have completed, the run is brought up to date exactly as ``panodic run`` does it
with the states arrived so far (:func:`panodic.pipelines.run.measure_and_write`, the code of a
whole run, with one runner for the watch: the reference work is done once): each stored state is
reused under its run key, the new ones are measured, and results.h5, the exports and the report
are written again; the load log (``loads.file``) enters the last update only (it may still be
growing during the test). For every state the
watch prints its *latency*: the seconds from the newest modification time of its images (its last
image written) to its results on disk (results.h5, written before the exports and the report),
and to the last file written.

The watch ends when every configured state is measured (its last update is then ``panodic run
CONFIG`` to the byte: all states reused) or on Ctrl-C: between updates at once, during one after
it (a second Ctrl-C stops at once; the states stored so far are kept either way and a later
``panodic run`` or ``--watch`` resumes from them).
"""

from __future__ import annotations

import dataclasses
import glob
import os
import pathlib
import signal
import sys
import threading
import time

from panodic.errors import ConfigError, ImageError
from panodic.io.config import Config, validate

__all__ = ["ImageArrivals", "arrived_config", "watch_config"]


def whole_image(path) -> None:
    """Raise ImageError unless ``path`` holds a whole image: a TIFF's header reads and its image
    data (every strip or tile of every page) lies inside the file; another format decodes.

    A file that stopped growing half-way (a stalled writer, a full disk) has a readable TIFF
    header, so the header alone does not tell.
    """
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".tif", ".tiff"):
        from panodic.io.images import read_image

        read_image(path)
        return
    import logging

    import tifffile

    size = path.stat().st_size
    log = logging.getLogger("tifffile")
    level = log.level
    log.setLevel(logging.CRITICAL)  # a half-written file is expected here, not worth a log line
    try:
        with tifffile.TiffFile(path) as tf:
            ends = [o + n for page in tf.pages
                    for o, n in zip(page.dataoffsets, page.databytecounts, strict=True)]
    except Exception as exc:  # tifffile raises several types for damaged files
        raise ImageError(f"{path}: not a readable TIFF image ({exc})") from None
    finally:
        log.setLevel(level)
    if not ends or max(ends) > size:
        raise ImageError(f"{path}: the TIFF's image data end at byte {max(ends, default=0)} but "
                         f"the file has {size} bytes (still being written?)")


@dataclasses.dataclass
class _Seen:
    """One image file as last polled: its (size, mtime_ns), since when (monotonic s), and
    whether that content was found to be a whole image."""

    stamp: tuple
    since_s: float
    whole: bool = False


class ImageArrivals:
    """Which states have all their camera images complete in the image folders.

    Parameters
    ----------
    cfg : Config
        ``images.pattern``, ``images.cameras`` and the states to wait for.
    states : list of str
        The states in the order they are taken (the reference first).
    settle_s : float
        How long a file's size and modification time must stay the same, s.
    """

    def __init__(self, cfg: Config, states, settle_s: float):
        self.cfg = cfg
        self.pending = list(states)
        self.settle_s = float(settle_s)
        self._seen: dict = {}
        self._unreadable: set = set()
        #: state -> newest modification time of its images (epoch s) once complete
        self.last_written_s: dict[str, float] = {}

    def _path(self, camera: str, state: str):
        pattern = self.cfg["images"]["pattern"].format(camera=camera, state=state)
        found = sorted(glob.glob(str(self.cfg.resolve(pattern))))
        if len(found) > 1:
            raise ConfigError(f"images.pattern: {len(found)} files match '{pattern}' for camera "
                              f"'{camera}', state '{state}'; each camera and state needs exactly "
                              "one image")
        return found[0] if found else None

    def _complete(self, camera: str, state: str, now_s: float):
        """The image's mtime (epoch s) when it is complete, else None."""
        path = self._path(camera, state)
        if path is None:
            return None
        try:
            st = os.stat(path)
        except FileNotFoundError:  # renamed away between the glob and the stat
            return None
        stamp = (st.st_size, st.st_mtime_ns)
        seen = self._seen.get(path)
        if seen is None or seen.stamp != stamp:
            self._seen[path] = _Seen(stamp, now_s)
            return None
        if st.st_size == 0 or now_s - seen.since_s < self.settle_s:
            return None
        try:
            if not seen.whole:  # once per content: the other cameras may be later
                whole_image(path)
                seen.whole = True
        except ImageError as exc:
            if path not in self._unreadable:  # said once; the file may still be rewritten
                self._unreadable.add(path)
                print(f"panodic run --watch: waiting for {path}: {exc}", file=sys.stderr)
            return None
        return st.st_mtime_ns / 1e9

    def poll(self, now_s: float | None = None) -> list[str]:
        """The pending states that are complete now, in order (none before the reference)."""
        now_s = time.monotonic() if now_s is None else now_s
        ready = []
        for state in self.pending:
            times = [self._complete(cam, state, now_s) for cam in self.cfg["images"]["cameras"]]
            if all(t is not None for t in times):
                ready.append(state)
                self.last_written_s[state] = max(times)
            elif state == self.pending[0] and not self.last_written_s:
                break  # the reference first: every state is measured against it
        self.pending = [s for s in self.pending if s not in ready]
        return ready


def arrived_config(cfg: Config, states, *, final: bool) -> Config:
    """``cfg`` restricted to ``states`` (in its order) and to the rigid states among them;
    ``final=False`` also leaves out the load log (``loads.file``: it may still be growing)."""
    sections = {k: dict(v) for k, v in cfg.sections.items()}
    sections["images"]["states"] = [s for s in cfg["images"]["states"] if s in states]
    sections["strain"]["rigid_states"] = [s for s in cfg["strain"]["rigid_states"] if s in states]
    if not final:
        sections["loads"]["file"] = ""
    return validate(sections, cfg.path, cfg.text)


class _CtrlC:
    """Ctrl-C during a watch: between updates it stops at once, during an update after it; a
    second Ctrl-C raises KeyboardInterrupt at once. Installed only in the main thread."""

    def __init__(self, stop: threading.Event):
        self.stop = stop
        self.busy = False
        self._previous = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)

    def _handle(self, signum, frame):
        if self.stop.is_set() or not self.busy:
            self.stop.set()
            if self.busy:
                raise KeyboardInterrupt
            return
        self.stop.set()
        print("panodic run --watch: stopping after this update (Ctrl-C again to stop now)",
              file=sys.stderr, flush=True)


def watch_config(path, *, scheduler: str = "", progress: bool = True,
                 stop: threading.Event | None = None) -> dict:
    """Measure the states configured in ``path`` as their images arrive (module docstring).

    Parameters
    ----------
    path : str or Path
        The configuration file.
    scheduler : str
        A Dask scheduler for the measurements; default: in this process, one update at a time.
    progress : bool
        Print a line per state (stderr).
    stop : threading.Event, optional
        Set it to end the watch as Ctrl-C does (for callers in another thread).

    Returns
    -------
    dict
        The summary of the last update (:func:`panodic.pipelines.run.run_config`'s keys; none
        when no state arrived; ``measured``, ``why_measured`` and ``reused`` over the whole
        watch), with ``latency_s`` (state -> s from its last image written to its results on
        disk, results.h5 or without it the last file, for the states this watch measured),
        ``outputs_latency_s`` (the same to the last export and the report), ``update_s``
        (state -> s of the update that wrote it), ``writing_s`` (of which assembly and
        files), ``pending`` (configured states not measured)
        and ``stopped``
        (True when ended by Ctrl-C / ``stop`` before every state was measured).
    """
    from panodic.io.run_lock import output_lock
    from panodic.pipelines.run import (
        check_images,
        check_loads,
        measure_and_write,
        prepare_run,
        remove_run_temporaries,
        resolve_calibration,
    )
    from panodic.pipelines.run_key import run_snapshot

    stop = threading.Event() if stop is None else stop
    say = (lambda m: print(m, file=sys.stderr, flush=True)) if progress else None
    cfg, cls, out_dir = prepare_run(path)
    images = cfg["images"]
    reference = images["reference_state"] or images["states"][0]
    states = list(dict.fromkeys([reference, *images["states"]]))
    arrivals = ImageArrivals(cfg, states, cfg["run"]["watch_settle_s"])
    done, summary, why = [], {}, {}
    latency, everything, update_s, writing_s = {}, {}, {}, {}
    runner = read_by_runner = None
    with output_lock(out_dir), _CtrlC(stop) as ctrl:
        remove_run_temporaries(out_dir)
        calibration = resolve_calibration(cfg, cls, out_dir, progress=say)
        if say:
            say(f"watching for the images of {len(states)} states ({images['pattern']}); "
                "Ctrl-C ends")
        while arrivals.pending and not stop.is_set():
            ready = arrivals.poll()
            if not ready:
                stop.wait(cfg["run"]["watch_poll_s"])
                continue
            ctrl.busy = True
            t0 = time.perf_counter()
            done += ready
            now = arrived_config(cfg, done, final=not arrivals.pending)
            check_images(now)
            while True:
                if runner is None or read_by_runner.changed():
                    # the reference has arrived (or its files were replaced): its work, once
                    read_by_runner = run_snapshot(cfg, [reference])
                    runner = cls(cfg, calibration[0])
                # the arrived files as they are now, the reference's as the runner read them
                snapshot = run_snapshot(now)
                if not read_by_runner.changed():
                    break
            summary = measure_and_write(now, cls, out_dir, calibration, check_loads(now),
                                        scheduler=scheduler, workers=1, progress=False,
                                        runner=runner, snapshot=snapshot)
            done_s = time.time()
            ctrl.busy = False
            # results.h5 is written first, then the exports and the report
            h5 = summary["files"].get("hdf5")
            results_s = os.stat(h5).st_mtime if h5 else done_s
            why.update(summary["why_measured"])
            for s in ready:
                update_s[s] = time.perf_counter() - t0
                writing_s[s] = summary["writing_seconds"]
                if s in summary["measured"]:
                    latency[s] = results_s - arrivals.last_written_s[s]
                    everything[s] = done_s - arrivals.last_written_s[s]
                if say:
                    how = (f"results on disk {latency[s]:.2f} s after its last image was written "
                           f"(everything {everything[s]:.2f} s)" if s in latency
                           else "reused (stored under the same run key)")
                    say(f"state {s}: {how}; update {update_s[s]:.2f} s: measuring "
                        f"{summary['measuring_seconds']:.2f} s, results, exports and report "
                        f"{summary['writing_seconds']:.2f} s; {len(done)} of {len(states)} "
                        "states")
    if say and arrivals.pending:
        say(f"stopped with {len(done)} of {len(states)} states measured; not arrived: "
            + ", ".join(arrivals.pending))
    if summary:  # what the watch measured and reused, not only its last update
        summary.update(measured=list(why), why_measured=why,
                       reused=[s for s in done if s not in why])
    return {**summary, "latency_s": latency, "outputs_latency_s": everything,
            "update_s": update_s, "writing_s": writing_s,
            "pending": list(arrivals.pending), "stopped": bool(arrivals.pending)}
