"""A rendering accelerator for pinhole cameras: the same model, ray directions in numba.

:class:`FastRayCamera` wraps a :class:`panodic.camera.Camera` (pinhole + Brown distortion) and is
accepted by every view as a camera. ``ray_directions`` runs the camera's own Newton inversion of
the distortion (same iteration, same tolerance 1e-14) per pixel in a parallel numba kernel; every
other attribute (``project``, ``K``, ``center``...) is the wrapped camera's. Use it to build the
views you render with; results agree with the wrapped camera to ~1e-15 (tested).
"""

from __future__ import annotations

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.synth import _kernels

_NEWTON_ITERATIONS = 30
_NEWTON_TOL = 1e-14


class FastRayCamera:
    """Wrap a pinhole ``Camera``; ``ray_directions`` in numba, the rest delegated."""

    def __init__(self, camera):
        for attr in ("K", "dist", "R", "t", "image_size", "project", "center"):
            if not hasattr(camera, attr):
                raise InputError(f"FastRayCamera needs a pinhole Camera (missing {attr!r}); "
                                 "use the camera itself for DLT or other models")
        self.camera = camera
        self._K = np.ascontiguousarray(camera.K, dtype=np.float64)
        self._dist = np.ascontiguousarray(np.asarray(camera.dist, dtype=np.float64).reshape(5))
        self._R = np.ascontiguousarray(camera.R, dtype=np.float64)

    def __getattr__(self, name):
        return getattr(self.camera, name)

    @property
    def center(self) -> np.ndarray:
        return self.camera.center

    @property
    def image_size(self):
        return self.camera.image_size

    def project(self, points_in_world):
        return self.camera.project(points_in_world)

    def ray_directions(self, xy_px) -> np.ndarray:
        xy = np.ascontiguousarray(as_points(xy_px, 2, "xy_px"))
        out = np.empty((len(xy), 3))
        if len(xy):
            _kernels.pinhole_ray_directions(xy, self._K, self._dist, self._R,
                                            _NEWTON_ITERATIONS, _NEWTON_TOL, out)
        return out

    def __repr__(self) -> str:
        return f"FastRayCamera({self.camera!r})"


def fast(camera):
    """``FastRayCamera(camera)`` for pinhole cameras, the camera itself otherwise."""
    if isinstance(camera, FastRayCamera):
        return camera
    try:
        return FastRayCamera(camera)
    except InputError:
        return camera
