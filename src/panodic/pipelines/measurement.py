"""One measured state, as a runner's ``measure(state)`` returns it: :class:`StateMeasurement`.

Every state of a run has the same N points in the same order (the reference's grid or merged
cloud), so the states line up row by row. A point that could not be measured is ``valid =
False`` with NaN coordinates and a :class:`~panodic.io.result_fields.PointStatus` saying why:
never a plausible number (the results enforce it: :class:`panodic.io.results.StateResult`).
Each point also carries, per view (a camera, or a biprism camera's half-view), whether that
view matched it and the ZNCC of that match (``seen_per_view``, ``zncc_per_view``): what the
per-camera coverage and ZNCC maps of the report show. The value is stored between the
measurement and the assembly (``states/<state>.npz``, for resumable runs):
:meth:`StateMeasurement.to_arrays` / :meth:`from_arrays` round-trip it through a flat mapping of
arrays, exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["StateMeasurement"]

_DATA = "data."


@dataclass(frozen=True, eq=False)
class StateMeasurement:
    """One state: points, validity and triangulation quality per point, plus the rig's own data.

    points : (N, 3) float64, mm, world frame; NaN where not ``valid``
    valid : (N,) bool
    status : (N,) int8, :class:`~panodic.io.result_fields.PointStatus` (0 = measured)
    ray_gap_mm : (N,) float64, the largest point-to-ray distance (NaN where not triangulated)
    conditioning : (N,) float64, conditioning of the rays' normal matrix (0 where none)
    n_rays : (N,) int64, rays used
    seconds : float, time spent measuring the state
    displacement_mm : (N, 3) float64 or None, from the reference state when the runner measures
        it directly (the ring rigs: each tracked point against its reference through the same
        views); None: the assembly takes ``points - reference points``
    data : dict str -> ndarray, what the rig's ``assemble`` needs besides (the conical grid and
        matches; the ring rigs' patches and merged cloud), as arrays
    view_names : tuple of str (V,), the views of ``seen_per_view`` / ``zncc_per_view`` ("" none)
    seen_per_view : (N, V) bool or None, the view matched the point in this state (its subset
        was found there; the point may still fail triangulation)
    zncc_per_view : (N, V) float64 or None, zero-normalised cross-correlation of that match
        (dimensionless, <= 1; exactly 1 for the view whose own grid defines the point in the
        reference state); NaN where the view did not match the point
    """

    points: np.ndarray
    valid: np.ndarray
    status: np.ndarray
    ray_gap_mm: np.ndarray
    conditioning: np.ndarray
    n_rays: np.ndarray
    seconds: float = 0.0
    displacement_mm: np.ndarray | None = None
    data: dict = field(default_factory=dict)
    view_names: tuple = ()
    seen_per_view: np.ndarray | None = None
    zncc_per_view: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.points)
        for name in ("valid", "status", "ray_gap_mm", "conditioning", "n_rays"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"StateMeasurement.{name} has {len(getattr(self, name))} rows; "
                                 f"points has {n}")
        object.__setattr__(self, "view_names", tuple(str(v) for v in self.view_names))
        shape = (n, len(self.view_names))
        for name in ("seen_per_view", "zncc_per_view"):
            v = getattr(self, name)
            if (v is None) != (not self.view_names) or (v is not None and np.shape(v) != shape):
                raise ValueError(f"StateMeasurement.{name} must be {shape} (points x "
                                 f"view_names); got {None if v is None else np.shape(v)}")
        if self.view_names:
            seen = np.asarray(self.seen_per_view, bool)
            zncc = np.asarray(self.zncc_per_view, np.float64)
            if np.any(np.isfinite(zncc) & ~seen):
                raise ValueError("StateMeasurement.zncc_per_view must be NaN where "
                                 "seen_per_view is False")
            object.__setattr__(self, "seen_per_view", seen)
            object.__setattr__(self, "zncc_per_view", zncc)

    @property
    def n_valid(self) -> int:
        return int(np.count_nonzero(self.valid))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """A flat ``name -> array`` mapping (for ``np.savez``); :meth:`from_arrays` inverts it."""
        out = {"points": np.asarray(self.points, np.float64),
               "valid": np.asarray(self.valid, bool),
               "status": np.asarray(self.status, np.int8),
               "ray_gap_mm": np.asarray(self.ray_gap_mm, np.float64),
               "conditioning": np.asarray(self.conditioning, np.float64),
               "n_rays": np.asarray(self.n_rays, np.int64),
               "seconds": np.asarray(float(self.seconds))}
        if self.displacement_mm is not None:
            out["displacement_mm"] = np.asarray(self.displacement_mm, np.float64)
        if self.view_names:
            out.update({"view_names": np.asarray(self.view_names, str),
                        "seen_per_view": self.seen_per_view,
                        "zncc_per_view": self.zncc_per_view})
        out.update({_DATA + k: np.asarray(v) for k, v in self.data.items()})
        return out

    @classmethod
    def from_arrays(cls, arrays) -> StateMeasurement:
        """The measurement of a :meth:`to_arrays` mapping (e.g. a loaded ``.npz``)."""
        a = dict(arrays)
        return cls(a["points"], a["valid"], a["status"], a["ray_gap_mm"], a["conditioning"],
                   a["n_rays"], float(a["seconds"]), a.get("displacement_mm"),
                   {k[len(_DATA):]: v for k, v in a.items() if k.startswith(_DATA)},
                   tuple(a["view_names"].tolist()) if "view_names" in a else (),
                   a.get("seen_per_view"), a.get("zncc_per_view"))

    def with_views(self, names, seen, zncc) -> StateMeasurement:
        """A copy with the per-view match of every point: ``names`` (V,), ``seen`` (N, V) bool,
        ``zncc`` (N, V) (set to NaN where not ``seen``)."""
        from dataclasses import replace

        seen = np.asarray(seen, bool)
        return replace(self, view_names=tuple(names), seen_per_view=seen,
                       zncc_per_view=np.where(seen, np.asarray(zncc, np.float64), np.nan))


class ArraysOf:
    """``measure(state)`` of a runner as arrays (what :func:`panodic.pipelines.sequence.
    run_states` stores); picklable with the runner, for Dask workers."""

    def __init__(self, runner):
        self.runner = runner

    def __call__(self, state: str) -> dict[str, np.ndarray]:
        return self.runner.measure(state).to_arrays()
