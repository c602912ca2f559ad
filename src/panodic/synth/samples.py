"""Sample surfaces and calibration targets that rays can hit, with material coordinates.

Every object has a pose ``world_from_local`` (a :class:`Pose`), a texture, and

* ``intersect(origins, directions, valid) -> SurfaceHit`` (first hit of each ray, world frame),
* ``point_at(material) -> (N, 3)`` world points of material coordinates (mm),
* ``material_at(points) -> (N, 2)`` material coordinates of world points on the surface.

Material coordinates: tubes ``(s, Z)`` = (R0 * Theta arc length on the reference radius, axial);
prism ``(s, z)`` = (perimeter arc length counter-clockwise from the corner (+a, -b), axial);
plates ``(x, y)`` in the plate frame; cone ``(R_ref * psi, slant length from the apex)``.
Deformable tubes (inflation, bulge, artery-like segments) are :class:`TubeSample` with a
:class:`TubeShape`; see ``deform.py`` for displacement and strain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from panodic._util import as_points, require_positive
from panodic.errors import InputError
from panodic.synth import _kernels
from panodic.synth.texture import SpeckleTexture, UniformTexture

#: ``SurfaceHit.part`` values
PART_SIDE, PART_CAP = 0, 1


@dataclass(frozen=True, eq=False)
class Pose:
    """Rigid transform ``world_from_local``: ``x_world = R @ x_local + t`` (mm)."""

    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    t: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        R = np.asarray(self.R, dtype=np.float64).reshape(3, 3)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise InputError("Pose.R must be a proper rotation matrix (orthonormal, det +1)")
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "t", np.asarray(self.t, dtype=np.float64).reshape(3))

    @classmethod
    def from_rotvec(cls, rotvec_rad=(0.0, 0.0, 0.0), t_mm=(0.0, 0.0, 0.0)) -> Pose:
        return cls(Rotation.from_rotvec(np.asarray(rotvec_rad, float)).as_matrix(), t_mm)

    def to_world(self, points_local) -> np.ndarray:
        p = np.ascontiguousarray(points_local, dtype=np.float64)
        out = np.empty_like(p)
        if len(p):
            _kernels.rigid_points(p, self.R, self.t, out)
        return out

    def to_local(self, points_world) -> np.ndarray:
        return (points_world - self.t) @ self.R

    def compose(self, other: Pose) -> Pose:
        """``self ∘ other``: first ``other`` then ``self``."""
        return Pose(self.R @ other.R, self.R @ other.t + self.t)

    def translated(self, delta_mm) -> Pose:
        return Pose(self.R, self.t + np.asarray(delta_mm, dtype=np.float64).reshape(3))


@dataclass(frozen=True, eq=False)
class SurfaceHit:
    """First hits of N rays on one object (world frame). Invalid rows hold NaN."""

    distance: np.ndarray  # (N,) mm along the ray
    points: np.ndarray  # (N, 3) mm
    material: np.ndarray  # (N, 2) mm
    normals: np.ndarray  # (N, 3) unit, outward
    part: np.ndarray  # (N,) int8, PART_SIDE / PART_CAP
    valid: np.ndarray  # (N,) bool


def _empty_hit(n):
    nan = np.full(n, np.nan)
    return nan, np.full((n, 3), np.nan), np.full((n, 2), np.nan), np.full((n, 3), np.nan)


class _Object:
    """Shared plumbing: world <-> local rays and hit assembly."""

    def _local_rays(self, origins, directions, valid):
        o = np.ascontiguousarray(as_points(origins, 3, "origins"))
        d = np.ascontiguousarray(as_points(directions, 3, "directions"))
        v = np.ones(len(o), bool) if valid is None else np.asarray(valid, bool)
        o_loc = np.empty_like(o)
        d_loc = np.empty_like(d)
        if len(o):
            _kernels.rigid_rays(o, d, self.pose.R, self.pose.t, o_loc, d_loc)
        return o_loc, d_loc, v

    def _finish(self, s, o_local, d_local, material_fn, normal_fn, part=None):
        """Assemble a SurfaceHit from ray parameters ``s`` (NaN = miss); all rows at once."""
        ok = np.isfinite(s)
        p_loc = np.empty_like(o_local)
        _kernels.ray_points(o_local, d_local, s, p_loc)
        with np.errstate(invalid="ignore"):
            if part is None:
                mat = material_fn(p_loc)
                nrm_loc = normal_fn(p_loc)
                prt = np.zeros(len(s), np.int8)
            else:
                part = np.where(ok, part, 0)
                mat = material_fn(p_loc, part)
                nrm_loc = normal_fn(p_loc, part)
                prt = np.where(part >= 4, PART_CAP, PART_SIDE).astype(np.int8)
        nrm = Pose(self.pose.R, np.zeros(3)).to_world(nrm_loc)
        nrm[~ok] = np.nan
        mat[~ok] = np.nan
        return SurfaceHit(s, self.pose.to_world(p_loc), mat, nrm, prt, ok)

    def shade_texture(self, hit_material, part):
        """Reflectance of hits (side parts use ``texture``, caps ``cap_texture`` if any)."""
        out = self.texture.value(hit_material)
        caps = part == PART_CAP
        if caps.any():
            out[caps] = getattr(self, "cap_texture", UniformTexture()).value(
                np.zeros((int(caps.sum()), 2)))
        return out


# ----------------------------------------------------------------------------- tubes
@dataclass(frozen=True)
class TubeShape:
    """Analytic tube surface in its local frame (z = sample axis), material coordinates (Theta, Z).

    Current point of material (Theta, Z):
    ``x = c(Z) + r(Theta, Z) (cos Theta, sin Theta, 0) + (0, 0, lambda_z Z)`` with
    ``r = lambda_theta R0 (1 + taper Z/L + wave_amp sin(2 pi Z / wave_len + wave_phase))
    + bulge_amp exp(-(Z - bulge_z)^2 / (2 bulge_width^2))
    ((1 + cos(Theta - bulge_theta)) / 2)^bulge_power``
    and the centre line ``c(Z) = curvature Z^2 / 2 (cos curvature_dir, sin curvature_dir)``
    (a parabola = circular arc of radius 1 / curvature to second order). L = half length.
    """

    radius_mm: float
    z_range_mm: tuple[float, float] = (-10.0, 10.0)
    lambda_theta: float = 1.0
    lambda_z: float = 1.0
    taper: float = 0.0
    wave_amp: float = 0.0
    wave_len_mm: float = 10.0
    wave_phase_rad: float = 0.0
    bulge_amp_mm: float = 0.0
    bulge_z_mm: float = 0.0
    bulge_width_mm: float = 1.0
    bulge_theta_rad: float = 0.0
    bulge_power: float = 2.0
    curvature_per_mm: float = 0.0
    curvature_dir_rad: float = 0.0

    def __post_init__(self):
        require_positive(self.radius_mm, "radius_mm")
        require_positive(self.lambda_theta, "lambda_theta")
        require_positive(self.lambda_z, "lambda_z")
        require_positive(self.wave_len_mm, "wave_len_mm")
        require_positive(self.bulge_width_mm, "bulge_width_mm")
        z0, z1 = (float(v) for v in self.z_range_mm)
        if not z1 > z0:
            raise InputError(f"z_range_mm must be increasing; got {self.z_range_mm}")
        if abs(self.taper) >= 0.9 or abs(self.wave_amp) >= 0.5:
            raise InputError("taper must be in (-0.9, 0.9) and wave_amp in (-0.5, 0.5)")
        if self.bulge_amp_mm < -0.5 * self.radius_mm:
            raise InputError("bulge_amp_mm must be > -radius_mm / 2 (the tube would pinch)")

    @property
    def is_cylinder(self) -> bool:
        return (self.taper == 0 and self.wave_amp == 0 and self.bulge_amp_mm == 0
                and self.curvature_per_mm == 0)

    def to_array(self) -> np.ndarray:
        return self._array.copy()

    @cached_property
    def _array(self) -> np.ndarray:
        z0, z1 = self.z_range_mm
        return np.array([self.radius_mm, self.lambda_theta, self.lambda_z, self.taper,
                         self.wave_amp, self.wave_len_mm, self.wave_phase_rad, self.bulge_amp_mm,
                         self.bulge_z_mm, self.bulge_width_mm, self.bulge_theta_rad,
                         self.bulge_power, self.curvature_per_mm, self.curvature_dir_rad,
                         z0, z1, 0.5 * (z1 - z0)], dtype=np.float64)

    def radius(self, theta, z_mat) -> np.ndarray:
        """r(Theta, Z) mm (vectorised numpy mirror of the kernel)."""
        z0, z1 = self.z_range_mm
        zc = np.clip(z_mat, z0, z1)
        base = self.radius_mm * (1.0 + self.taper * zc / (0.5 * (z1 - z0))
                                 + self.wave_amp * np.sin(2 * np.pi * zc / self.wave_len_mm
                                                          + self.wave_phase_rad))
        r = self.lambda_theta * base
        if self.bulge_amp_mm != 0:
            ang = 0.5 * (1.0 + np.cos(theta - self.bulge_theta_rad))
            gauss = np.exp(-0.5 * ((zc - self.bulge_z_mm) / self.bulge_width_mm) ** 2)
            r = r + self.bulge_amp_mm * gauss * ang**self.bulge_power
        return r

    def centre(self, z_mat) -> np.ndarray:
        zc = np.clip(z_mat, *self.z_range_mm)
        off = 0.5 * self.curvature_per_mm * zc**2
        return np.stack([off * math.cos(self.curvature_dir_rad),
                         off * math.sin(self.curvature_dir_rad)], axis=-1)

    def point_local(self, theta, z_mat) -> np.ndarray:
        theta = np.asarray(theta, float)
        z_mat = np.asarray(z_mat, float)
        r = self.radius(theta, z_mat)
        c = self.centre(z_mat)
        return np.stack([c[..., 0] + r * np.cos(theta), c[..., 1] + r * np.sin(theta),
                         self.lambda_z * z_mat], axis=-1)

    @cached_property
    def _bound_radius(self) -> float:
        th, zz = np.meshgrid(np.linspace(-np.pi, np.pi, 181), np.linspace(*self.z_range_mm, 201))
        p = self.point_local(th, zz)
        return float(np.hypot(p[..., 0], p[..., 1]).max() * 1.02 + 1e-3 * self.radius_mm)

    def bound_radius(self) -> float:
        """Radius of a z-cylinder that contains the surface (sampled, with a 2 % margin)."""
        return self._bound_radius



@dataclass(frozen=True, eq=False)
class TubeSample(_Object):
    """A tube (post, latex tube, artery) whose outer surface is a :class:`TubeShape`.

    Only the outer surface is rendered (the lumen and the open ends show the background).
    ``n_steps`` is the ray-marching resolution for non-cylindrical shapes.
    """

    shape: TubeShape
    texture: object
    pose: Pose = field(default_factory=Pose)
    name: str = "tube"
    n_steps: int = 48

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o, d, v = self._local_rays(origins, directions, valid)
        s = np.empty(len(o))
        p = self.shape.to_array()
        rb = self.shape.radius_mm if self.shape.is_cylinder else self.shape.bound_radius()
        if len(o):
            _kernels.tube_intersect(np.ascontiguousarray(o), np.ascontiguousarray(d), v, p,
                                    self.shape.is_cylinder, rb, int(self.n_steps), s)
        return self._finish(s, o, d, self._material_local, self._normal_local)

    def _material_local(self, p_loc):
        z_mat = p_loc[:, 2] / self.shape.lambda_z
        c = self.shape.centre(z_mat)
        theta = np.arctan2(p_loc[:, 1] - c[:, 1], p_loc[:, 0] - c[:, 0])
        return np.column_stack([self.shape.radius_mm * theta, z_mat])

    def _normal_local(self, p_loc):
        out = np.empty_like(p_loc)
        _kernels.tube_normals(np.ascontiguousarray(p_loc), self.shape.to_array(),
                              1e-6 * self.shape.radius_mm, out)
        return out

    def point_at(self, material) -> np.ndarray:
        m = as_points(material, 2, "material")
        return self.pose.to_world(self.shape.point_local(m[:, 0] / self.shape.radius_mm, m[:, 1]))

    def material_at(self, points) -> np.ndarray:
        return self._material_local(self.pose.to_local(as_points(points, 3, "points")))

    @property
    def circumference_mm(self) -> float:
        """Period of the material coordinate s (for periodic textures)."""
        return 2.0 * math.pi * self.shape.radius_mm

    def bounding_points(self) -> np.ndarray:
        """A few world points on the surface (both ends, 8 azimuths) for visibility checks."""
        th, zz = np.meshgrid(np.linspace(-np.pi, np.pi, 8, endpoint=False),
                             np.linspace(*self.shape.z_range_mm, 5))
        return self.pose.to_world(self.shape.point_local(th.ravel(), zz.ravel()))

    def with_shape(self, shape: TubeShape) -> TubeSample:
        return replace(self, shape=shape)


def cylinder(radius_mm, length_mm, texture, pose=None, name="cylinder") -> TubeSample:
    """A straight circular cylinder of ``length_mm`` centred on its local origin."""
    half = 0.5 * require_positive(length_mm, "length_mm")
    return TubeSample(TubeShape(radius_mm, (-half, half)), texture, pose or Pose(), name)


def artery_segment(radius_mm=0.5, length_mm=8.0, texture=None, *, taper=0.1, wave_amp=0.05,
                   wave_len_mm=None, curvature_per_mm=None, pose=None, name="artery"):
    """A non-cylindrical artery-like segment: tapering, wavy radius and a slight bend.

    The default bend radius is 20 lengths (curvature 1 / (20 L)); add side-branch stubs with
    :func:`side_branch` (separate scene objects). ``texture`` None: speckle dots of R / 10.
    """
    half = 0.5 * require_positive(length_mm, "length_mm")
    if texture is None:  # a speckle of dots 1/10 of the radius, periodic around the tube
        texture = SpeckleTexture(0.1 * radius_mm, period_u_mm=2 * math.pi * radius_mm)
    shape = TubeShape(radius_mm, (-half, half), taper=taper, wave_amp=wave_amp,
                      wave_len_mm=wave_len_mm or length_mm * 0.7,
                      curvature_per_mm=(1.0 / (20.0 * length_mm)) if curvature_per_mm is None
                      else curvature_per_mm)
    return TubeSample(shape, texture, pose or Pose(), name)


def side_branch(main: TubeSample, z_mm: float, theta_rad: float, radius_mm: float,
                length_mm: float, texture=None, name: str = "branch") -> TubeSample:
    """A straight side-branch stub leaving ``main`` perpendicular to its axis.

    The stub starts on the main centre line at material height ``z_mm`` (so its root is hidden
    inside the main tube) and ends ``length_mm`` beyond the main's surface at azimuth
    ``theta_rad``. Render it as a separate scene object (own object id and material coordinates);
    it is rigid (not part of the main tube's deformation). Its texture defaults to the main's
    (a speckle is re-made periodic on the branch circumference).
    """
    require_positive(radius_mm, "radius_mm")
    require_positive(length_mm, "length_mm")
    shape = main.shape
    if radius_mm >= 0.9 * shape.radius_mm:
        raise InputError(f"radius_mm ({radius_mm}) must be below 0.9 x the main tube radius")
    e_r = np.array([math.cos(theta_rad), math.sin(theta_rad), 0.0])
    x_b = np.array([0.0, 0.0, 1.0])
    R = np.column_stack([x_b, np.cross(e_r, x_b), e_r])
    c = shape.centre(np.array([z_mm]))[0]
    origin = np.array([c[0], c[1], shape.lambda_z * z_mm])
    reach = float(shape.radius(np.array([theta_rad]), np.array([z_mm]))[0]) + length_mm
    tex = main.texture if texture is None else texture
    if texture is None and getattr(tex, "period_u_mm", None) is not None:
        tex = replace(tex, period_u_mm=2.0 * math.pi * radius_mm)
    return TubeSample(TubeShape(radius_mm, (0.0, reach)), tex,
                      main.pose.compose(Pose(R, origin)), name)
