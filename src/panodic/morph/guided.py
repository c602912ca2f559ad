"""Field-guided subset DIC: dense matches started from a stiff field fitted to SIFT matches.

The first steps are those of modified image morphing (:mod:`panodic.morph.mim`, METHODS §7):
SIFT start matches, the normalised median test and a robust stiff spline field ``w``. Instead of
morphing the target by ``w`` and correlating the reference with the morphed image, every
reference subset is correlated with the *target itself*, started from the field: displacement
``w(x)`` and its gradient (the affine start of a first- or second-order IC-GN). The field is
then refitted to the converged points and the points that failed are tried again from it.

Where the images already look alike up to a smooth, moderate displacement (a panoramic unwrap
of two views or two states, :mod:`panodic.morph.panorama`) this measures the same thing as MIM
with one interpolation fewer (no morphed image) and without its outer loop. On the 0.3-scale
conical twin's charts (``benchmarks/conical_matching.py``, airbrushed speckle, reference, 10 %
inflation and a rigid shift): shape RMS 3.8-4.3 um (max 11-15 um) and displacement RMS
1.2-2.2 um, against MIM's 5.2-12.4 um (max 27-117 um) and 7.7-13.9 um; the chart matches of a
rigidly moved sample are within 0.01-0.02 chart px of the truth, MIM's 0.1-0.2 px. MIM remains
the method for images that differ by large deformations, where a subset of the raw target is
too distorted for the IC-GN to start.

Every point carries a :class:`panodic.dic.Status`; a converged point whose displacement departs
from the refitted field by more than ``max_residual_px`` is ``DIVERGED`` (a wrong match the
reverse check alone cannot see when it is self-consistent).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from panodic._util import as_points
from panodic.dic import Status, correlate
from panodic.dic.images import as_grey_float
from panodic.errors import DegenerateInputError, InputError
from panodic.morph.matching import Matches, normalized_median_test
from panodic.morph.mim import (
    Correspondence,
    IterationDiagnostics,
    MorphSettings,
    ReferenceFeatures,
    _check_features,
    _Frame,
    _reference_roi,
    _reject_counts,
    _start_matches,
)

__all__ = ["match_guided"]

_DERIVATIVE_STEP_PX = 0.5


def field_start(frame: _Frame, fld, points: np.ndarray, order: int) -> np.ndarray:
    """IC-GN start (N, 6) or (N, 12) from the field: ``w`` and its first derivatives (central
    differences over ``_DERIVATIVE_STEP_PX``); second-order terms start at 0."""
    h = _DERIVATIVE_STEP_PX
    w = frame.evaluate(fld, points)
    dx = (frame.evaluate(fld, points + [h, 0.0]) - frame.evaluate(fld, points - [h, 0.0])) / (2 * h)
    dy = (frame.evaluate(fld, points + [0.0, h]) - frame.evaluate(fld, points - [0.0, h])) / (2 * h)
    n = len(points)
    if order == 1:
        return np.column_stack([w[:, 0], dx[:, 0], dy[:, 0], w[:, 1], dx[:, 1], dy[:, 1]])
    z = np.zeros(n)
    return np.column_stack([w[:, 0], dx[:, 0], dy[:, 0], z, z, z,
                            w[:, 1], dx[:, 1], dy[:, 1], z, z, z])


def match_guided(reference, target, points_xy, *, roi=None, roi_target=None,
                 settings: MorphSettings | None = None, matches: Matches | None = None,
                 reference_features: ReferenceFeatures | None = None,
                 rounds: int = 2) -> Correspondence:
    """Match reference points into ``target`` by field-guided subset DIC (see the module doc).

    Arguments as :func:`panodic.morph.mim.match_image` (``settings.dic`` is the DIC, its
    ``reverse_check_px`` the reverse correlation from the solved target position, which works at
    any displacement; ``control_points``, ``periodic_x_px`` / ``polar_center_px`` the field);
    ``rounds``: field fits (each after the first refits the field to the converged points and
    retries the points that failed). Returns a :class:`~panodic.morph.mim.Correspondence` whose
    ``residual_px`` is the distance of each match from the final field.
    """
    s = settings or MorphSettings()
    ref = as_grey_float(reference)
    tar = as_grey_float(target)
    if ref.shape != tar.shape:
        raise InputError(f"reference {ref.shape} and target {tar.shape} images differ in size")
    if int(rounds) < 1:
        raise InputError(f"rounds must be >= 1; got {rounds}")
    pts = as_points(points_xy, 2, "points_xy")
    roi = _reference_roi(ref, roi)
    if matches is None:
        if reference_features is not None:
            _check_features(reference_features, ref, roi, s)
        matches = _start_matches(ref, tar, roi, roi_target, s, reference_features)
    if len(matches) < s.min_matches:
        raise DegenerateInputError(
            f"only {len(matches)} SIFT matches between the reference and the target (need "
            f"{s.min_matches}); check that the images overlap, show texture and share handedness")
    keep = normalized_median_test(matches.xy_reference, matches.disparity,
                                  threshold=s.median_threshold)
    frame = _Frame(roi, s.control_points, s.polar_center_px, s.periodic_x_px)
    fld, inl = frame.fit(matches.xy_reference[keep], matches.disparity[keep], s)
    sift_outliers = int(len(matches) - inl.sum())
    dic = replace(s.dic, seed="none")
    n = len(pts)
    x_t = np.full((n, 2), np.nan)
    zncc = np.full(n, np.nan)
    status = np.full(n, int(Status.NOT_COMPUTED), np.int8)
    residual = np.full(n, np.nan)
    diags = []
    for it in range(1, int(rounds) + 1):
        todo = status != Status.CONVERGED
        if todo.any():
            start = field_start(frame, fld, pts[todo], dic.order)
            res = correlate(ref, tar, pts[todo], settings=dic, roi=roi, guess=start)
            x_t[todo] = res.displaced_xy
            zncc[todo] = res.zncc
            status[todo] = res.status
        ok = status == Status.CONVERGED
        if ok.sum() >= s.min_matches:
            fld, _ = frame.fit(pts[ok], (x_t - pts)[ok], s)
        w = frame.evaluate(fld, pts)
        residual = np.linalg.norm(x_t - pts - w, axis=1)
        far = (status == Status.CONVERGED) & ~(residual <= s.max_residual_px)
        status[far] = Status.DIVERGED
        ok = status == Status.CONVERGED
        rms = float(np.sqrt(np.mean(residual[ok] ** 2))) if ok.any() else np.inf
        diags.append(IterationDiagnostics(it, rms, float(ok.mean()), np.nan,
                                          _reject_counts(status)))
        if ok.all():
            break
    ok = status == Status.CONVERGED
    return Correspondence(pts, np.where(ok[:, None], x_t, np.nan), ok, zncc, status, residual,
                          fld, tuple(diags), len(matches), sift_outliers)
