"""Carry one merge of overlapping views over to every state and every per-point field.

The grouping itself is :func:`panodic.recon.merge.merge_point_clouds` (greedy, best-conditioned
first). It is decided once, on the *reference* clouds; :func:`apply_merge` then builds the merged
array of any state (positions) or field (quality, uncertainty) from the per-view arrays with the
same groups, so merged point ``m`` is the same material point in every state and the reference
mesh connectivity stays valid.

For a 360° tube pass ``across_clouds_only=False`` to ``merge_point_clouds`` when the views track
different material grids (each DIC view has its own grid): every point of another view within the
radius of a kept point is then dropped, which leaves the seam spacing between ``radius_mm`` and
about
one grid step and gives well-shaped seam triangles (see tests/surface/test_noise.py).
``mode="mean"``
is meaningful only when the group members are the same material point.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from panodic.errors import InputError
from panodic.recon.merge import MergedCloud, merge_point_clouds

__all__ = ["MergedCloud", "merge_point_clouds", "apply_merge"]


def apply_merge(merged: MergedCloud, values: Sequence, mode: str = "best") -> np.ndarray:
    """Merged ``(M, ...)`` array from per-cloud arrays ``values[k] (N_k, ...)`` with the reference
    groups.

    Parameters
    ----------
    merged : MergedCloud from the reference-state clouds.
    values : one array per input cloud, rows matching that cloud's points (a state's positions in
        mm, or any per-point field).
    mode : "best" takes each group's anchor value; "mean" averages the finite member values (NaN
    when
        a group has none).
    """
    vals = [np.asarray(v, dtype=np.float64) for v in values]
    if len(vals) != len(merged.labels):
        raise InputError(
            f"values must hold one array per cloud ({len(merged.labels)}); got {len(vals)}"
        )
    for k, (v, lab) in enumerate(zip(vals, merged.labels, strict=True)):
        if v.shape[0] != lab.shape[0]:
            raise InputError(
                f"values[{k}] has {v.shape[0]} rows for {lab.shape[0]} points of cloud {k}"
            )
    tail = vals[0].shape[1:]
    if any(v.shape[1:] != tail for v in vals):
        raise InputError("all value arrays must have the same trailing shape")
    m = len(merged)
    if mode == "best":
        out = np.full((m,) + tail, np.nan)
        for k, v in enumerate(vals):
            sel = merged.source_cloud == k
            out[sel] = v[merged.source_index[sel]]
        return out
    if mode != "mean":
        raise InputError(f"mode must be 'best' or 'mean'; got {mode!r}")
    total = np.zeros((m, int(np.prod(tail, dtype=int))))
    count = np.zeros_like(total)
    for v, lab in zip(vals, merged.labels, strict=True):
        flat = v.reshape(v.shape[0], int(np.prod(tail, dtype=int)))
        use = (lab >= 0)[:, None] & np.isfinite(flat)
        g = np.where(lab >= 0, lab, 0)
        np.add.at(total, g, np.where(use, flat, 0.0))
        np.add.at(count, g, use.astype(float))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return out.reshape((m,) + tail)
