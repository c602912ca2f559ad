"""Stages shared by every rig pipeline: correspondences -> rays -> points -> mesh -> strain."""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence

import numpy as np

from panodic.errors import InputError
from panodic.recon.triangulate import Triangulation, triangulate_rays
from panodic.surface.strain import TriangleStrain, nodal_average, triangle_strain


def triangulate_matches(views: Sequence, xy_per_view: Sequence[np.ndarray],
                        valid_per_view: Sequence[np.ndarray], *, min_rays: int = 2) -> Triangulation:
    """Triangulate N material points from their pixel positions in K views (joint least squares).

    ``xy_per_view[k]`` is (N, 2) px in view k, ``valid_per_view[k]`` (N,) says whether view k saw the
    point; a view whose ray for that pixel does not exist (outside the mirror, the split band...) is
    dropped for that point by the view's own ``valid``.
    """
    if not (len(views) == len(xy_per_view) == len(valid_per_view)) or not views:
        raise InputError("triangulate_matches needs one pixel array and one valid mask per view")
    bundles = []
    for view, xy, ok in zip(views, xy_per_view, valid_per_view):
        xy = np.asarray(xy, float)
        ok = np.asarray(ok, bool) & np.all(np.isfinite(xy), axis=1)
        rays = view.rays(np.where(ok[:, None], xy, 0.0))
        bundles.append(rays.with_valid(ok))
    return triangulate_rays(bundles, min_rays=min_rays)


@dataclass(frozen=True)
class StateStrain:
    """Strain of one state against the reference on the reference connectivity."""

    triangles: TriangleStrain
    nodal: dict

    def summary(self) -> dict:
        t = self.triangles
        ok = t.valid & np.isfinite(t.E1)
        out = {"E1_mean": float(np.mean(t.E1[ok])), "E1_sd": float(np.std(t.E1[ok])),
               "E2_mean": float(np.mean(t.E2[ok])), "E2_sd": float(np.std(t.E2[ok]))}
        return out


def strain_between(ref_points, cur_points, triangles, *, axis=None) -> StateStrain:
    """Constant-strain triangles between two states, plus area-weighted nodal values."""
    ts = triangle_strain(ref_points, cur_points, triangles, axis=axis)
    n = len(ref_points)
    nodal = {}
    for name, vals in ts.fields().items():
        if np.ndim(vals) == 1:
            nodal[name] = nodal_average(vals, triangles, ts.area, n, valid=ts.valid)
    return StateStrain(ts, nodal)
