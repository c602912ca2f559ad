"""The result of subset DIC: one object holding N-row arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic.dic.status import Status, status_counts
from panodic.errors import InputError

#: Column names of the parameter arrays, in order.
PARAM_NAMES = {
    2: ("u", "v"),
    6: ("u", "ux", "uy", "v", "vx", "vy"),
    12: ("u", "ux", "uy", "uxx", "uxy", "uyy", "v", "vx", "vy", "vxx", "vxy", "vyy"),
}


@dataclass(frozen=True)
class SubsetResult:
    """Per-point subset DIC result.

    Attributes
    ----------
    xy : (N, 2) float64 array, px
        Subset centres (x, y) in the reference image.
    params : (N, 2), (N, 6) or (N, 12) float64 array
        ``[u v]`` (zero order), ``[u ux uy v vx vy]`` (first order) or
        ``[u ux uy uxx uxy uyy v vx vy vxx vxy vyy]`` (second order); u, v in px, gradients
        dimensionless, second derivatives 1/px. NaN where nothing was solved.
    zncc : (N,) float64 array
        Zero-normalised cross-correlation at the solution (NaN where not solved).
    iterations : (N,) int32 array
        IC-GN iterations used.
    status : (N,) int8 array
        :class:`Status` codes; ``valid`` is ``status == CONVERGED``.
    """

    xy: np.ndarray
    params: np.ndarray
    zncc: np.ndarray
    iterations: np.ndarray
    status: np.ndarray

    def __post_init__(self):
        n = len(self.xy)
        if self.params.ndim != 2 or self.params.shape[1] not in PARAM_NAMES:
            raise InputError(f"params must have shape (N, 2), (N, 6) or (N, 12); got "
                             f"{self.params.shape}")
        for name in ("params", "zncc", "iterations", "status"):
            if len(getattr(self, name)) != n:
                raise InputError(f"SubsetResult.{name} has {len(getattr(self, name))} rows, xy {n}")

    def __len__(self) -> int:
        return len(self.xy)

    @property
    def order(self) -> int:
        """Shape-function order (0, 1 or 2)."""
        return {2: 0, 6: 1, 12: 2}[self.params.shape[1]]

    @property
    def u(self) -> np.ndarray:
        """(N,) displacement along x, px."""
        return self.params[:, 0]

    @property
    def v(self) -> np.ndarray:
        """(N,) displacement along y, px."""
        return self.params[:, self.params.shape[1] // 2]

    @property
    def valid(self) -> np.ndarray:
        """(N,) bool, True where ``status == CONVERGED``."""
        return self.status == Status.CONVERGED

    @property
    def displaced_xy(self) -> np.ndarray:
        """(N, 2) positions of the subset centres in the current image, px."""
        return self.xy + np.column_stack([self.u, self.v])

    def param(self, name: str) -> np.ndarray:
        """One parameter column by name (``"ux"``, ``"vyy"``...)."""
        names = PARAM_NAMES[self.params.shape[1]]
        if name not in names:
            raise InputError(f"unknown parameter {name!r} for order {self.order}; use {names}")
        return self.params[:, names.index(name)]

    def status_counts(self) -> dict[str, int]:
        """``{reason: count}`` of the status codes that occur."""
        return status_counts(self.status)
