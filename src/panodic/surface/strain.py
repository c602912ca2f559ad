"""Surface strain of a triangulated point cloud between a reference and a current state (METHODS
§10).

Constant-strain (linear) triangles: for the reference triangle (X1, X2, X3) and its current image
(x1, x2, x3), each gets its *own* orthonormal in-plane frame (E₁ along X2 − X1, N the normal,
E₂ = N × E₁; the same for the current triangle), the 2×2 deformation gradient is ``F = g G⁻¹`` from
the in-plane edge components, ``C = FᵀF`` and the Green–Lagrange strain ``E = ½(C − I)``, written in
the reference local frame. Reusing the reference frame for the current triangle would mix rigid
rotation into F, so each state has its own frame. The same E follows from the three edge lengths
alone
(:func:`edge_length_strain`, an independent check).

Components: principal values E1 ≥ E2 with 3-D directions, stretches λ = √(1 + 2E), the area ratio
J = det F, and with an axis the circumferential / axial / shear components (axis projected onto each
triangle's plane, circumferential = in-plane perpendicular, right-handed about the axis).

Nodal values are area-weighted averages of the triangles around a node (:func:`nodal_average`); the
smoothed strain over a gauge length (:func:`smoothed_strain`) fits the displacement locally instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.surface._tensors import cylindrical_components, green_lagrange_from_tangents, principal
from panodic.surface.smoothing import SmoothedStrain, smoothed_strain

__all__ = [
    "TriangleStrain",
    "triangle_strain",
    "edge_length_strain",
    "nodal_average",
    "SmoothedStrain",
    "smoothed_strain",
    "stretch",
]


@dataclass(frozen=True)
class TriangleStrain:
    """Per-triangle strain (T triangles).

    Attributes
    ----------
    E : (T, 2, 2) Green–Lagrange strain in each triangle's reference local frame ``basis``.
    E1, E2 : (T,) principal strains, E1 ≥ E2.
    dir1, dir2 : (T, 3) unit principal directions in the reference configuration (world frame).
    stretch1, stretch2 : (T,) principal stretches √(1 + 2 E).
    area : (T,) reference area, mm²; area_ratio : (T,) current / reference area (det F).
    basis : (T, 2, 3) reference local frame rows (E₁, E₂); normal : (T, 3) reference unit normal.
    centroid : (T, 3) reference centroid, mm.
    E_cc, E_aa, E_ca : (T,) circumferential, axial and shear components (None without an axis).
    valid : (T,) bool, False for degenerate or non-finite triangles (their values are NaN).
    """

    E: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    dir1: np.ndarray
    dir2: np.ndarray
    stretch1: np.ndarray
    stretch2: np.ndarray
    area: np.ndarray
    area_ratio: np.ndarray
    basis: np.ndarray
    normal: np.ndarray
    centroid: np.ndarray
    valid: np.ndarray
    E_cc: np.ndarray | None = None
    E_aa: np.ndarray | None = None
    E_ca: np.ndarray | None = None

    @property
    def trace(self) -> np.ndarray:
        """E11 + E22 (T,): less biased by noise than E1 (METHODS §10 pitfalls)."""
        return self.E[:, 0, 0] + self.E[:, 1, 1]

    def fields(self) -> dict[str, np.ndarray]:
        """Flat per-triangle fields for writers (names → (T,) or (T, 3))."""
        out = {
            "E1": self.E1,
            "E2": self.E2,
            "E_trace": self.trace,
            "stretch1": self.stretch1,
            "stretch2": self.stretch2,
            "area_ratio": self.area_ratio,
            "dir1": self.dir1,
            "dir2": self.dir2,
        }
        for name in ("E_cc", "E_aa", "E_ca"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out


def stretch(E) -> np.ndarray:
    """Stretch λ = √(1 + 2E) of a normal Green–Lagrange component (NaN where 1 + 2E < 0)."""
    e = np.asarray(E, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.sqrt(1.0 + 2.0 * e)


def _vertices(ref_points, cur_points, triangles):
    ref = as_points(ref_points, 3, "ref_points")
    cur = as_points(cur_points, 3, "cur_points")
    if ref.shape != cur.shape:
        raise InputError(
            f"ref_points and cur_points must have the same shape; got {ref.shape} and {cur.shape}"
        )
    tri = np.asarray(triangles)
    if tri.size == 0:
        tri = np.zeros((0, 3), np.int64)
    if tri.ndim != 2 or tri.shape[1] != 3 or not np.issubdtype(tri.dtype, np.integer):
        raise InputError(f"triangles must be an (T, 3) integer array; got shape {tri.shape}")
    if tri.size and (tri.min() < 0 or tri.max() >= ref.shape[0]):
        raise InputError(f"triangle indices must lie in [0, {ref.shape[0]})")
    return ref[tri], cur[tri]


def triangle_strain(ref_points, cur_points, triangles, axis=None) -> TriangleStrain:
    """Constant-strain-triangle Green–Lagrange strain (METHODS §10 steps 1–5).

    Parameters
    ----------
    ref_points, cur_points : (N, 3) float64 arrays, mm: the same material points in both states.
    triangles : (T, 3) int, the reference connectivity (reuse it for every state).
    axis : CylinderFit, ``(point, direction)`` or a direction (3,), optional. Gives E_cc, E_aa,
    E_ca.
        Take it from the reference state (the strain is Lagrangian).

    Returns
    -------
    TriangleStrain
    """
    P, p = _vertices(ref_points, cur_points, triangles)
    E, basis, normal, F, valid = green_lagrange_from_tangents(
        P[:, 1] - P[:, 0], P[:, 2] - P[:, 0], p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    )
    e1, e2, d1, d2 = principal(E, basis)
    area = 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    centroid = P.mean(axis=1)
    with np.errstate(invalid="ignore"):
        area_ratio = np.linalg.det(F) if len(F) else np.zeros(0)
    comps = (None, None, None)
    if axis is not None and len(E):
        comps = cylindrical_components(E, basis, normal, centroid, axis)
    return TriangleStrain(
        E=E,
        E1=e1,
        E2=e2,
        dir1=d1,
        dir2=d2,
        stretch1=stretch(e1),
        stretch2=stretch(e2),
        area=area,
        area_ratio=area_ratio,
        basis=basis,
        normal=normal,
        centroid=centroid,
        valid=valid,
        E_cc=comps[0],
        E_aa=comps[1],
        E_ca=comps[2],
    )


def edge_length_strain(ref_points, cur_points, triangles) -> np.ndarray:
    """Green–Lagrange strain from the three edge lengths alone (METHODS §10 step 7), (T, 2, 2).

    For every reference edge vector ``A`` (local 2-D components in the frame of
    :func:`triangle_strain`) and its current length ``l``, ``l² = Aᵀ C A`` is linear in
    (C11, C12, C22); three edges give a 3×3 system. An independent check of the F method.
    """
    P, p = _vertices(ref_points, cur_points, triangles)
    E, basis, _, _, _ = green_lagrange_from_tangents(
        P[:, 1] - P[:, 0], P[:, 2] - P[:, 0], P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    )
    rows, rhs = [], []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        A = np.einsum("tkc,tc->tk", basis, P[:, j] - P[:, i])
        rows.append(np.stack([A[:, 0] ** 2, 2 * A[:, 0] * A[:, 1], A[:, 1] ** 2], axis=1))
        rhs.append(np.sum((p[:, j] - p[:, i]) ** 2, axis=1))
    M = np.stack(rows, axis=1)
    b = np.stack(rhs, axis=1)
    ok = np.abs(np.linalg.det(M)) > 0
    c = np.full(b.shape, np.nan)
    if np.any(ok):
        c[ok] = np.linalg.solve(M[ok], b[ok][..., None])[..., 0]
    C = np.stack([np.stack([c[:, 0], c[:, 1]], 1), np.stack([c[:, 1], c[:, 2]], 1)], 1)
    return 0.5 * (C - np.eye(2))


def nodal_average(values, triangles, areas, n_points: int, valid=None) -> np.ndarray:
    """Area-weighted average at the nodes of per-triangle values.

    Parameters
    ----------
    values : (T,) or (T, ...) per-triangle values (NaN entries are skipped).
    triangles : (T, 3) int; areas : (T,) weights (reference areas, mm²); n_points : N.
    valid : (T,) bool, optional triangles to use.

    Returns
    -------
    (N,) or (N, ...) float64; NaN at nodes with no usable triangle.
    """
    vals = np.asarray(values, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    w = np.asarray(areas, dtype=np.float64).reshape(-1)
    if vals.shape[0] != tri.shape[0] or w.shape[0] != tri.shape[0]:
        raise InputError("values, triangles and areas must have one row per triangle")
    flat = vals.reshape(tri.shape[0], int(np.prod(vals.shape[1:], dtype=int)))
    use = np.isfinite(flat) & np.isfinite(w)[:, None]
    if valid is not None:
        use &= np.asarray(valid, bool).reshape(-1)[:, None]
    wv = np.where(use, w[:, None] * np.where(use, flat, 0.0), 0.0)
    ww = np.where(use, w[:, None], 0.0)
    num = np.zeros((int(n_points), flat.shape[1]))
    den = np.zeros_like(num)
    for k in range(3):
        np.add.at(num, tri[:, k], wv)
        np.add.at(den, tri[:, k], ww)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    return out.reshape((int(n_points),) + vals.shape[1:])
