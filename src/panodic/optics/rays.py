"""The ray bundle: the one currency every view, triangulation and renderer exchanges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points, normalize
from panodic.errors import InputError


@dataclass(frozen=True)
class RayBundle:
    """N rays in one frame (usually the world frame).

    Attributes
    ----------
    origins : (N, 3) float64 array, mm
        A point on each ray (for reflected / refracted rays: the last interface hit).
    directions : (N, 3) float64 array, unit
        Propagation direction of each ray.
    valid : (N,) bool array
        False where the ray does not exist (missed a mirror, total internal reflection, ...).
    """

    origins: np.ndarray
    directions: np.ndarray
    valid: np.ndarray

    def __post_init__(self):
        o = as_points(self.origins, 3, "origins")
        d = as_points(self.directions, 3, "directions") if len(o) else np.zeros((0, 3))
        v = np.asarray(self.valid, dtype=bool).reshape(-1)
        if d.shape != o.shape or v.shape[0] != o.shape[0]:
            raise InputError(
                f"RayBundle arrays disagree: origins {o.shape}, directions {d.shape}, "
                f"valid {v.shape}"
            )
        object.__setattr__(self, "origins", o)
        object.__setattr__(self, "directions", normalize(d))
        object.__setattr__(
            self, "valid", v & np.all(np.isfinite(o), axis=1) & np.all(np.isfinite(d), axis=1)
        )

    @classmethod
    def from_points(cls, origins, directions, valid=None) -> "RayBundle":
        o = as_points(origins, 3, "origins")
        if valid is None:
            valid = np.ones(len(o), dtype=bool)
        return cls(o, directions, valid)

    @classmethod
    def trusted(cls, origins: np.ndarray, directions: np.ndarray, valid: np.ndarray) -> "RayBundle":
        """Wrap arrays that are already float64 (N, 3) / unit / bool without re-validating them.

        For the optics' inner loops (1e6 rays): the caller guarantees unit ``directions`` on
        valid rows and finite values wherever ``valid`` is True.
        """
        bundle = object.__new__(cls)
        object.__setattr__(bundle, "origins", origins)
        object.__setattr__(bundle, "directions", directions)
        object.__setattr__(bundle, "valid", valid)
        return bundle

    def __len__(self) -> int:
        return self.origins.shape[0]

    def at(self, distance_mm) -> np.ndarray:
        """Points ``origins + distance * directions``; ``distance_mm`` is scalar or (N,)."""
        s = np.asarray(distance_mm, dtype=np.float64).reshape(-1, 1)
        return self.origins + s * self.directions

    def subset(self, index) -> "RayBundle":
        return RayBundle(self.origins[index], self.directions[index], self.valid[index])

    def with_valid(self, valid) -> "RayBundle":
        return RayBundle(self.origins, self.directions, self.valid & np.asarray(valid, dtype=bool))

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> "RayBundle":
        """Rays expressed in another frame: ``x_dst = R @ x_src + t``."""
        r = np.asarray(rotation, dtype=np.float64)
        t = np.asarray(translation, dtype=np.float64).reshape(3)
        return RayBundle(self.origins @ r.T + t, self.directions @ r.T, self.valid)
