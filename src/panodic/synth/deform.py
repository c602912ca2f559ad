"""Analytic deformations of samples: displacement and Green–Lagrange surface strain as ground truth.

A deformation is a pair of sample states sharing material coordinates: the reference object and
the current object (e.g. two :class:`~panodic.synth.samples.TubeSample` with different
:class:`~panodic.synth.samples.TubeShape` and/or poses). The map is
``x(X) = current.point_at(reference.material_at(X))`` — analytic, with a closed-form inverse
``X(x) = reference.point_at(current.material_at(x))`` (no iteration: the tube family keeps the
azimuth about the centre line and scales Z, so material coordinates follow from atan2 and a
division).

Strain precision: the surface deformation gradient is computed from tangent vectors of both
parameterisations by a 5-point central difference in material coordinates with step
``h = 1e-3 * scale``; its truncation error is ~h^4 / 30 * |x^(5)| and its round-off ~1e-16 *
|x| / h, so E agrees with closed forms to ~1e-11 (tested: pure inflation + axial stretch, rigid
motion). Derivatives are taken in each object's local frame, where |x| is of the order of the
sample size.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.synth.samples import Pose, TubeSample, TubeShape

_STENCIL = ((-2, 1.0 / 12.0), (-1, -8.0 / 12.0), (1, 8.0 / 12.0), (2, -1.0 / 12.0))


@dataclass(frozen=True, eq=False)
class SurfaceStrain:
    """Green–Lagrange surface strain at N material points.

    ``E`` (N, 2, 2) is expressed in the orthonormal reference tangent frame (e1, e2): e1 along the
    material u direction (circumferential on tubes), e2 = n x e1 (axial on tubes).
    ``E1 >= E2`` are principal values, ``dir1`` (N, 3) the first principal direction (world,
    reference configuration). ``F`` (N, 3, 2) maps (e1, e2) components to current world vectors.
    """

    E: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    dir1: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    F: np.ndarray

    @property
    def E_uu(self) -> np.ndarray:
        return self.E[:, 0, 0]

    @property
    def E_vv(self) -> np.ndarray:
        return self.E[:, 1, 1]

    @property
    def E_uv(self) -> np.ndarray:
        return self.E[:, 0, 1]


def _tangents(obj, material, h):
    """d x / d u and d x / d v (N, 3) of ``obj.point_at`` by the 5-point stencil."""
    out = []
    for axis in (0, 1):
        acc = np.zeros((len(material), 3))
        for k, w in _STENCIL:
            m = material.copy()
            m[:, axis] += k * h
            acc += w * obj.point_at(m)
        out.append(acc / h)
    return out


@dataclass(frozen=True, eq=False)
class Deformation:
    """The map between a reference and a current state of one sample (world frame, mm)."""

    reference: object
    current: object

    def __post_init__(self):
        for obj in (self.reference, self.current):
            if not (hasattr(obj, "point_at") and hasattr(obj, "material_at")):
                raise InputError("Deformation needs objects with point_at / material_at")

    @property
    def scale_mm(self) -> float:
        shape = getattr(self.reference, "shape", None)
        return float(shape.radius_mm) if shape is not None else 10.0

    def map(self, points_ref) -> np.ndarray:
        """Current positions x(X) of reference surface points X (N, 3)."""
        return self.current.point_at(self.reference.material_at(as_points(points_ref, 3, "X")))

    def inverse(self, points_cur) -> np.ndarray:
        """Reference positions X(x) of current surface points x (N, 3)."""
        return self.reference.point_at(self.current.material_at(as_points(points_cur, 3, "x")))

    def displacement(self, material) -> np.ndarray:
        """u = x - X (N, 3) mm at material points (N, 2)."""
        m = as_points(material, 2, "material")
        return self.current.point_at(m) - self.reference.point_at(m)

    def strain(self, material) -> SurfaceStrain:
        """Green–Lagrange surface strain at material points (N, 2) (see the module docstring)."""
        m = as_points(material, 2, "material")
        h = 1e-3 * self.scale_mm
        Au, Av = _tangents(self.reference, m, h)
        au, av = _tangents(self.current, m, h)
        # orthonormal reference tangent frame
        e1 = Au / np.linalg.norm(Au, axis=1, keepdims=True)
        n = np.cross(Au, Av)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        e2 = np.cross(n, e1)
        # reference tangent basis in (e1, e2) components: [Au Av] = [e1 e2] @ G
        G = np.empty((len(m), 2, 2))
        G[:, 0, 0] = np.einsum("ij,ij->i", Au, e1)
        G[:, 1, 0] = 0.0
        G[:, 0, 1] = np.einsum("ij,ij->i", Av, e1)
        G[:, 1, 1] = np.einsum("ij,ij->i", Av, e2)
        Ginv = np.linalg.inv(G)
        a = np.stack([au, av], axis=2)  # (N, 3, 2) current tangents of (u, v)
        F = a @ Ginv  # current vectors of e1, e2
        C = np.transpose(F, (0, 2, 1)) @ F
        E = 0.5 * (C - np.eye(2))
        w, vec = np.linalg.eigh(E)
        dir1 = vec[:, 0, 1, None] * e1 + vec[:, 1, 1, None] * e2
        return SurfaceStrain(E, w[:, 1], w[:, 0], dir1, e1, e2, F)


def inflate(shape: TubeShape, lambda_theta: float, lambda_z: float = 1.0) -> TubeShape:
    """Uniform inflation (circumferential stretch) with axial stretch about Z = 0.

    Closed form on a cylinder: E_cc = (lambda_theta^2 - 1) / 2, E_aa = (lambda_z^2 - 1) / 2.
    """
    return replace(shape, lambda_theta=float(lambda_theta), lambda_z=float(lambda_z))


def bulge(shape: TubeShape, amp_mm: float, z_mm: float = 0.0, width_mm: float | None = None,
          theta_rad: float = 0.0, power: float = 2.0) -> TubeShape:
    """Add an asymmetric bulge: a Gaussian in Z times ((1 + cos(Theta - theta)) / 2)^power."""
    return replace(shape, bulge_amp_mm=float(amp_mm), bulge_z_mm=float(z_mm),
                   bulge_width_mm=float(width_mm or 0.25 * (shape.z_range_mm[1]
                                                           - shape.z_range_mm[0])),
                   bulge_theta_rad=float(theta_rad), bulge_power=float(power))


def inflated_tube(reference: TubeSample, lambda_theta=1.1, lambda_z=1.05, bulge_amp_mm=0.0,
                  bulge_theta_rad=0.0, bulge_width_mm=None) -> Deformation:
    """The tube under inflation with axial stretch and an optional asymmetric bulge."""
    shape = inflate(reference.shape, lambda_theta, lambda_z)
    if bulge_amp_mm:
        shape = bulge(shape, bulge_amp_mm, 0.0, bulge_width_mm, bulge_theta_rad)
    return Deformation(reference, reference.with_shape(shape))


def rigid_motion(reference, delta_pose: Pose) -> Deformation:
    """A rigid motion (``delta_pose`` applied in the world frame after the reference pose)."""
    return Deformation(reference, replace(reference, pose=delta_pose.compose(reference.pose)))
