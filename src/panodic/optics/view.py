"""The View protocol: every (real or virtual) camera of a rig maps pixels to rays and back."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from panodic.optics.rays import RayBundle


@runtime_checkable
class View(Protocol):
    """A view maps pixels of one camera image to world rays and world points to pixels.

    ``rays(xy_px)`` takes an (N, 2) array of pixel positions (x = column, y = row) and returns the
    rays that leave the optics toward the scene, in the world frame (mm). ``project(points_mm)``
    takes (N, 3) world points and returns ``(xy_px (N, 2), valid (N,))``; for non-central optics it
    is solved iteratively. ``image_size`` is ``(width_px, height_px)``.
    """

    image_size: tuple[int, int]

    def rays(self, xy_px: np.ndarray) -> RayBundle: ...

    def project(self, points_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
