"""Subset DIC through an image sequence, with an updated (incremental) reference when needed.

Frame 0 is the reference of the material points. Every later frame k is solved against the
current reference frame r, starting from the previous frame's solution (so a large total
deformation is reached in small steps and never needs a seed search). With
``incremental=True`` the reference moves to frame k − 1 when the solve against r degrades
(:class:`UpdatePolicy`), and frame k is solved again from there: the points' positions in frame
k − 1 become the new subset centres, and each frame's warp is the chain
``frame 0 → r → k`` (:func:`panodic.dic.shape.chain`). Every link adds its noise: the predicted
SD of u and v (the IC-GN noise model, :func:`panodic.design.subset_noise.point_noise`, of each
reference) is accumulated in quadrature along each point's chain.

A point not valid in the frame that becomes its new reference cannot be followed further: it is
``NOT_TRACKED`` from then on (NaN, like every failed point).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from panodic.dic.api import correlate
from panodic.dic.grid import grid_points
from panodic.dic.images import as_grey_float, as_mask
from panodic.dic.result import SubsetResult
from panodic.dic.settings import DICSettings
from panodic.dic.shape import chain, extrapolate, link_between, to_order
from panodic.dic.status import Status
from panodic.errors import InputError

_DEFAULT_SETTINGS = DICSettings()


@dataclass(frozen=True)
class UpdatePolicy:
    """When the reference of an incremental sequence moves to the previous frame.

    The solve of frame k against the reference r is degraded, and frame k is solved again from
    frame k − 1, when either

    * fewer than ``keep_fraction`` of the points valid in frame k − 1 stay valid in frame k, or
    * the median ZNCC deficit ``1 − ZNCC`` of frame k exceeds ``deficit_ratio`` times that of the
      first frame solved against r: the misfit of the shape function (strain gradients, changed
      appearance) then equals the image noise's own share of the residual, which is where the
      displacement starts to be biased.

    Measured on rendered speckle under an incompressible stretch λ = 1 … 2.2, σ = 2 grey, 31 px
    first-order subsets (``python benchmarks/dic_sequence.py``): against frame 0 and from the
    previous frames' solutions every point is followed to λ = 2.2 (RMS error of u 0.0034 px at
    λ = 1.1, 0.0081 px at 2.2; the deficit grows 1.25×, no update), while a new reference at
    every frame adds noise and, on noisy images, a bias along the stretch (+0.0045 px of mean u
    per update, +0.035 px after 8): so the reference moves only when the solve degrades. When
    the surface's look changes as well (a second pattern mixed in, up to 90 %), the track
    against frame 0 is lost at λ = 1.5; the incremental mode follows it to the end (11 updates).
    """

    keep_fraction: float = 0.95
    deficit_ratio: float = 2.0

    def __post_init__(self):
        if not 0.0 < self.keep_fraction <= 1.0:
            raise InputError(f"UpdatePolicy.keep_fraction must lie in (0, 1]; got "
                             f"{self.keep_fraction!r}")
        if not self.deficit_ratio > 1.0:
            raise InputError(f"UpdatePolicy.deficit_ratio must be > 1; got {self.deficit_ratio!r}")

    def degraded(self, previous_valid: int, valid: int, deficit: float, first_deficit: float
                 ) -> bool:
        """True when a frame's solve against its reference should be redone from a nearer one."""
        if previous_valid > 0 and valid < self.keep_fraction * previous_valid:
            return True
        return bool(np.isfinite(deficit) and np.isfinite(first_deficit) and first_deficit > 0
                    and deficit > self.deficit_ratio * first_deficit)


@dataclass(frozen=True)
class SequenceResult:
    """Subset DIC over frames 0..K−1 of a sequence, all in the material points of frame 0.

    Attributes
    ----------
    xy : (N, 2) float64 array, px
        Subset centres in frame 0.
    params : (K, N, 2|6|12) float64 array
        Warp from frame 0 to frame k about each point (u, v in px; gradients dimensionless,
        second derivatives 1/px), composed through the chain of references. NaN where not
        measured.
    zncc : (K, N) float64 ; iterations : (K, N) int32 ; status : (K, N) int8
        Of the solve that measured frame k (against its reference).
    reference : (K,) int64
        The frame each frame was measured against (frame 0: itself).
    links : (K, N) int16
        Solves in each point's chain (1 = measured against frame 0 directly).
    sd_u, sd_v : (K, N) float64, px
        Predicted SD of u and v, accumulated over the chain (NaN where not measured or not
        predicted; ``inf`` where the noise swamps the texture).
    """

    xy: np.ndarray
    params: np.ndarray
    zncc: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    reference: np.ndarray
    links: np.ndarray
    sd_u: np.ndarray
    sd_v: np.ndarray

    def __len__(self) -> int:
        return self.params.shape[0]

    @property
    def valid(self) -> np.ndarray:
        """(K, N) bool, True where the point was measured in the frame."""
        return self.status == Status.CONVERGED

    @property
    def updates(self) -> list[int]:
        """Frames that became a reference (besides frame 0)."""
        return sorted(int(r) for r in set(self.reference.tolist()) - {0})

    def frame(self, k: int) -> SubsetResult:
        """Frame k as a :class:`SubsetResult` (points and warps of frame 0)."""
        return SubsetResult(xy=self.xy, params=self.params[k], zncc=self.zncc[k],
                            iterations=self.iterations[k], status=self.status[k])


def _start(params_prev: np.ndarray, ok: np.ndarray, xy: np.ndarray, todo: np.ndarray):
    """Start values of the next frame: each point's own previous solution, else its nearest
    valid neighbour's carried over (:func:`extrapolate`); None when no point is valid."""
    if not ok.any():
        return None
    start = np.where(ok[:, None], params_prev, np.nan)
    fill = todo & ~ok
    if fill.any():
        src = np.flatnonzero(ok)[cKDTree(xy[ok]).query(xy[fill])[1]]
        start[fill] = extrapolate(params_prev[src], xy[fill] - xy[src])
    return start


def _predict(total: np.ndarray, k: int, to_ref: np.ndarray, prev_link: np.ndarray,
             prev_ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start of frame k against the reference, as the link from it (``to_ref``: the reference's
    warps from frame 0), and where it is known: the last step (frame k − 2 → k − 1) applied once
    more to frame k − 1 (a steadily loaded sequence) where both frames were measured, else
    frame k − 1's own solution."""
    if k >= 2:
        step = link_between(total[k - 1], total[k - 2])
        ahead = link_between(chain(step, total[k - 1]), to_ref)
        known = np.all(np.isfinite(ahead), axis=1)
        if known.any():
            return ahead, known
    return prev_link, prev_ok


def _noise(image, xy, settings, noise_sigma):
    """Predicted (sd_u, sd_v) px of subsets at ``xy`` of ``image`` as a reference."""
    from panodic.design.image_noise import estimate_noise_sigma
    from panodic.design.subset_noise import point_noise

    sigma = estimate_noise_sigma(image) if noise_sigma is None else float(noise_sigma)
    xy = np.where(np.isfinite(xy), xy, -1e6)  # points not followed: outside, NaN
    return point_noise(image, xy, settings.subset_size_px, sigma, settings.spline_degree,
                       settings.order, settings.weight_sigma_px)


def correlate_sequence(
    images: Sequence,
    points_xy=None,
    *,
    settings: DICSettings = _DEFAULT_SETTINGS,
    roi=None,
    incremental: bool = False,
    policy: UpdatePolicy | None = None,
    noise_sigma: float | None = None,
    predict_noise: bool = True,
    progress: Callable[[int, SequenceResult], None] | None = None,
) -> SequenceResult:
    """Subset DIC of frames 1..K−1 of ``images`` against frame 0 (through updated references
    when ``incremental``).

    Parameters
    ----------
    images : sequence of (H, W) arrays (or any object with ``len`` and ``[k]`` giving images)
        Frame 0 is the reference; each frame is read once, in order.
    points_xy : (N, 2) float array, px, optional
        Subset centres in frame 0 (default :func:`grid_points` inside ``roi``).
    settings : DICSettings
    roi : (H, W) mask of frame 0, optional
        Used for frame 0's grid and for the solves against frame 0.
    incremental : bool
        Move the reference to the previous frame when the solve degrades (``policy``).
    policy : UpdatePolicy, optional
    noise_sigma : float, optional
        Grey-level noise of the images (default: estimated from each reference).
    predict_noise : bool
        Compute ``sd_u``, ``sd_v`` (one noise model per reference).
    progress : callable ``(k, sequence) -> None``, optional
        Called after each frame with the :class:`SequenceResult` so far (frames 0..k filled).

    Returns
    -------
    SequenceResult
    """
    n_frames = len(images)
    if n_frames < 2:
        raise InputError(f"a sequence needs a reference and at least one more image; got "
                         f"{n_frames}")
    policy = UpdatePolicy() if policy is None else policy
    ref = as_grey_float(images[0], "image 0")
    mask = None if roi is None else as_mask(roi, ref.shape)
    if points_xy is None:
        xy = grid_points(ref.shape, settings.subset_size_px, settings.step_px, roi=mask,
                         roi_fraction=settings.roi_fraction)
    else:
        xy = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    chain_ = _Chain(xy, n_frames, settings, ref, noise_sigma if predict_noise else False)
    for k in range(1, n_frames):
        cur = as_grey_float(images[k], f"image {k}")
        if cur.shape != ref.shape:
            raise InputError(f"image {k} is {cur.shape[1]}x{cur.shape[0]} px, image 0 "
                             f"{ref.shape[1]}x{ref.shape[0]} px; a sequence needs one camera")
        res = chain_.solve(cur, chain_.predicted_start(k), mask if chain_.r == 0 else None)
        ok = res.valid & chain_.tracked
        if incremental and chain_.r != k - 1 and policy.degraded(
                int(chain_.prev_ok.sum()), int(ok.sum()), _deficit(res.zncc[ok]),
                chain_.first_deficit):
            seen = chain_.move_reference(k - 1, res)
            res = chain_.solve(cur, seen, None)
        chain_.record(k, res, cur)
        if progress is not None:
            progress(k, chain_.result())
    return chain_.result()


def _deficit(zncc: np.ndarray) -> float:
    """Median ZNCC deficit ``1 − ZNCC`` of the valid points (inf when there are none)."""
    return float(np.median(1.0 - zncc)) if zncc.size else np.inf


class _Chain:
    """The arrays of a sequence being measured and the state of its current reference r."""

    def __init__(self, xy, n_frames, settings, ref, noise_sigma):
        n, npar = len(xy), settings.n_params
        self.xy, self.settings, self.noise_sigma = xy, settings, noise_sigma
        self.params = np.full((n_frames, n, npar), np.nan)
        self.zncc = np.full((n_frames, n), np.nan)
        self.iterations = np.zeros((n_frames, n), np.int32)
        self.status = np.full((n_frames, n), int(Status.NOT_COMPUTED), np.int8)
        self.links = np.zeros((n_frames, n), np.int16)
        self.sd = np.full((n_frames, n, 2), np.nan)
        self.reference = np.zeros(n_frames, np.int64)
        self.params[0], self.status[0], self.zncc[0], self.sd[0] = 0.0, Status.CONVERGED, 1.0, 0.0
        # the reference r: its image, the points followed, their warps 0 -> r and positions in r
        self.r, self.ref_img = 0, ref
        self.tracked = np.ones(n, bool)
        self.to_ref = np.zeros((n, npar))
        self.ref_xy = xy.copy()
        self.link_sd = self._noise()
        self.prev_link = np.zeros((n, npar))  # the link r -> k - 1 about ref_xy
        self.prev_ok = np.zeros(n, bool)  # none yet: frame 1 starts from a seed search
        self.prev_img = ref
        self.first_deficit = np.nan

    def _noise(self):
        n = len(self.xy)
        if self.noise_sigma is False:
            return np.full((n, 2), np.nan)
        return np.column_stack(_noise(self.ref_img, self.ref_xy, self.settings, self.noise_sigma))

    def predicted_start(self, k):
        """Start values of frame k against r (see :func:`_predict` and :func:`_start`)."""
        start, known = _predict(self.params, k, self.to_ref, self.prev_link, self.prev_ok)
        return _start(start, known & self.tracked, self.ref_xy, self.tracked)

    def solve(self, cur, start, roi):
        """IC-GN of the followed points from r to ``cur``."""
        pts = np.where(self.tracked[:, None], self.ref_xy, np.nan)
        guess = None if start is None else np.where(self.tracked[:, None], start, np.nan)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="no seed point converged")
            return correlate(self.ref_img, cur, pts, settings=self.settings, roi=roi, guess=guess)

    def move_reference(self, k, degraded):
        """Make frame k the reference; returns start values of frame k + 1 against it (the
        motion the ``degraded`` solve against the old reference saw)."""
        keep = self.status[k] == Status.CONVERGED
        self.status[k + 1:, self.tracked & ~keep] = Status.NOT_TRACKED
        old_to_ref = np.nan_to_num(self.to_ref)
        self.tracked = keep
        self.to_ref = np.where(keep[:, None], self.params[k], np.nan)
        m = self.to_ref.shape[1] // 2
        self.ref_xy = self.xy + np.column_stack([self.to_ref[:, 0], self.to_ref[:, m]])
        self.r, self.ref_img = k, self.prev_img
        self.link_sd = self._noise()
        seen = link_between(chain(self._layout(degraded), old_to_ref), np.nan_to_num(self.to_ref))
        return _start(seen, degraded.valid & keep, self.ref_xy, keep)

    def _layout(self, res):
        """A solve's parameters in the solver's layout (order 0: zero gradients added)."""
        return to_order(res.params, self.settings.order)

    def record(self, k, res, cur):
        """Store frame k's solve against r, composed from frame 0."""
        ok = res.valid & self.tracked
        if self.r == k - 1:
            self.first_deficit = _deficit(res.zncc[ok])
        link = self._layout(res)
        total = chain(np.nan_to_num(link), np.nan_to_num(self.to_ref))
        self.params[k] = np.where(ok[:, None], total, np.nan)
        self.zncc[k] = np.where(self.tracked, res.zncc, np.nan)
        self.iterations[k] = res.iterations
        self.status[k] = np.where(self.tracked, res.status, self.status[k])
        r = self.r
        self.links[k] = np.where(ok, self.links[r] + 1, 0)
        var = self.sd[r] ** 2 + self.link_sd**2
        self.sd[k] = np.where(ok[:, None], np.sqrt(var), np.nan)
        self.reference[k] = r
        self.prev_link, self.prev_ok, self.prev_img = link, ok, cur

    def result(self) -> SequenceResult:
        params = self.params[..., [0, 3]] if self.settings.order == 0 else self.params
        return SequenceResult(xy=self.xy, params=params, zncc=self.zncc,
                              iterations=self.iterations, status=self.status,
                              reference=self.reference, links=self.links,
                              sd_u=self.sd[..., 0], sd_v=self.sd[..., 1])
