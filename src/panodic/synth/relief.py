"""A speckled plate with a step and a raised boss (depth discontinuities), and homogeneous 3-D
deformations of any sample.

:class:`ReliefPlate` is a flat plate in its local plane z = 0 (the plate's front, +z its
normal) whose part at ``x >= step_x_mm`` stands ``step_height_mm`` higher (a vertical step wall
across the plate), with a cylindrical boss of ``boss_radius_mm`` rising ``boss_height_mm`` from
the lower part. Every face is speckled, the walls too: a camera that sees a wall sees speckle,
the other camera of a pair may see none of it (occlusion), as on a real machined part.

Material coordinates (mm): the tops are their local (x, y); the step wall is
``(STEP_WALL_U0 + y, z)`` and the boss wall ``(BOSS_WALL_U0 + r theta, z)``, offsets that keep
every surface point's coordinates unique (one speckle pattern covers all faces).

:class:`AffineMapped` is any sample after the homogeneous map ``x = A X + t`` (world frame):
rays are traced in the reference state (an affine map keeps straight lines straight and the
ray parameter), so a state of a relief plate stretched in its plane is rendered exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from panodic._util import as_points, require_positive
from panodic.errors import InputError
from panodic.synth.samples import Pose, SurfaceHit, _Object
from panodic.synth.targets import PlateSample

__all__ = ["ReliefPlate", "SpeckledPlate", "AffineMapped", "STEP_WALL_U0", "BOSS_WALL_U0"]

STEP_WALL_U0 = 10000.0  # mm: material u of the step wall starts here
BOSS_WALL_U0 = 20000.0  # mm: and that of the boss wall
_EPS = 1e-9
# face codes of a hit (SurfaceHit.part is PART_SIDE for all: one texture)
_LOW, _HIGH, _BOSS_TOP, _STEP_WALL, _BOSS_WALL = range(5)


@dataclass(frozen=True, eq=False)
class ReliefPlate(_Object):
    """A plate with a step and a boss (see the module docstring); all lengths mm."""

    texture: object
    extent_mm: tuple[tuple[float, float], tuple[float, float]]
    step_x_mm: float
    step_height_mm: float
    boss_center_mm: tuple[float, float]
    boss_radius_mm: float
    boss_height_mm: float
    pose: Pose = field(default_factory=Pose)
    name: str = "relief"

    def __post_init__(self):
        (x0, x1), (y0, y1) = self.extent_mm
        if not (x0 < self.step_x_mm < x1 and y1 > y0):
            raise InputError("ReliefPlate: need x0 < step_x_mm < x1 and y0 < y1")
        require_positive(self.boss_radius_mm, "boss_radius_mm")
        require_positive(self.boss_height_mm, "boss_height_mm")
        bx, by = self.boss_center_mm
        r = self.boss_radius_mm
        if not (x0 < bx - r and bx + r < self.step_x_mm and y0 < by - r and by + r < y1):
            raise InputError("ReliefPlate: the boss must stand wholly on the lower part")

    # -- geometry in the local frame
    def _candidates(self, o, d):
        """Ray parameters (N, 5) of the five faces (NaN: missed)."""
        (x0, x1), (y0, y1) = self.extent_mm
        xs, h = self.step_x_mm, self.step_height_mm
        bx, by = self.boss_center_mm
        r, hb = self.boss_radius_mm, self.boss_height_mm
        n = len(o)
        s = np.full((n, 5), np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            for code, z in ((_LOW, 0.0), (_HIGH, h), (_BOSS_TOP, hb)):
                t = (z - o[:, 2]) / d[:, 2]
                x, y = o[:, 0] + t * d[:, 0], o[:, 1] + t * d[:, 1]
                inside_y = (y >= y0) & (y <= y1)
                in_disk = (x - bx) ** 2 + (y - by) ** 2 <= r * r
                if code == _LOW:
                    ok = (x >= x0) & (x < xs) & inside_y & ~in_disk
                elif code == _HIGH:
                    ok = (x >= xs) & (x <= x1) & inside_y
                else:
                    ok = in_disk
                s[:, code] = np.where(ok & (t > _EPS), t, np.nan)
            t = (xs - o[:, 0]) / d[:, 0]
            y, z = o[:, 1] + t * d[:, 1], o[:, 2] + t * d[:, 2]
            ok = (y >= y0) & (y <= y1) & (z >= min(0.0, h)) & (z <= max(0.0, h))
            s[:, _STEP_WALL] = np.where(ok & (t > _EPS), t, np.nan)
            # boss wall: |(o + t d) - c|_xy = r, 0 <= z <= hb, the nearer root first
            ox, oy = o[:, 0] - bx, o[:, 1] - by
            a = d[:, 0] ** 2 + d[:, 1] ** 2
            b = 2.0 * (ox * d[:, 0] + oy * d[:, 1])
            c = ox * ox + oy * oy - r * r
            disc = np.sqrt(b * b - 4.0 * a * c)
            best = np.full(n, np.nan)
            for root in ((-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)):
                z = o[:, 2] + root * d[:, 2]
                ok = (root > _EPS) & (z >= 0.0) & (z <= hb) & np.isnan(best)
                best = np.where(ok, root, best)
            s[:, _BOSS_WALL] = best
        return s

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o, d, v = self._local_rays(origins, directions, valid)
        s = self._candidates(o, d)
        s[~v] = np.nan
        has = np.any(np.isfinite(s), axis=1)
        face = np.where(has, np.argmin(np.where(np.isfinite(s), s, np.inf), axis=1), 0)
        t = np.where(has, s[np.arange(len(s)), face], np.nan)
        hit = self._finish(t, o, d, lambda p: self._material_local(p, face),
                           lambda p: self._normal_local(p, face))
        return hit

    def _material_local(self, p, face):
        m = p[:, :2].copy()
        wall = face == _STEP_WALL
        m[wall] = np.column_stack([STEP_WALL_U0 + p[wall, 1], p[wall, 2]])
        bw = face == _BOSS_WALL
        bx, by = self.boss_center_mm
        theta = np.arctan2(p[bw, 1] - by, p[bw, 0] - bx)
        m[bw] = np.column_stack([BOSS_WALL_U0 + self.boss_radius_mm * theta, p[bw, 2]])
        return m

    def _normal_local(self, p, face):
        n = np.zeros_like(p)
        n[:, 2] = 1.0
        wall = face == _STEP_WALL
        n[wall] = [-math.copysign(1.0, self.step_height_mm), 0.0, 0.0]
        bw = face == _BOSS_WALL
        bx, by = self.boss_center_mm
        radial = np.column_stack([p[bw, 0] - bx, p[bw, 1] - by, np.zeros(int(bw.sum()))])
        n[bw] = radial / np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
        return n

    def point_local(self, material) -> np.ndarray:
        """Local points of material coordinates (N, 2) (see the module docstring)."""
        m = as_points(material, 2, "material")
        u, v = m[:, 0], m[:, 1]
        xs, h = self.step_x_mm, self.step_height_mm
        bx, by = self.boss_center_mm
        r = self.boss_radius_mm
        out = np.column_stack([u, v, np.zeros(len(m))])
        top = u < STEP_WALL_U0 - 1000.0
        in_disk = (u - bx) ** 2 + (v - by) ** 2 <= r * r
        out[top & (u >= xs), 2] = h
        out[top & in_disk, 2] = self.boss_height_mm
        sw = (u >= STEP_WALL_U0 - 1000.0) & (u < BOSS_WALL_U0 - 1000.0)
        out[sw] = np.column_stack([np.full(int(sw.sum()), xs), u[sw] - STEP_WALL_U0, v[sw]])
        bw = u >= BOSS_WALL_U0 - 1000.0
        theta = (u[bw] - BOSS_WALL_U0) / r
        out[bw] = np.column_stack([bx + r * np.cos(theta), by + r * np.sin(theta), v[bw]])
        return out

    def point_at(self, material) -> np.ndarray:
        return self.pose.to_world(self.point_local(material))

    def material_at(self, points) -> np.ndarray:
        """Material coordinates of world points on the surface (the nearest face decides)."""
        p = self.pose.to_local(as_points(points, 3, "points"))
        xs, h = self.step_x_mm, self.step_height_mm
        bx, by = self.boss_center_mm
        r, hb = self.boss_radius_mm, self.boss_height_mm
        rho = np.hypot(p[:, 0] - bx, p[:, 1] - by)
        tol = 1e-6 * max(1.0, abs(h), hb)
        face = np.full(len(p), _LOW)
        face[p[:, 0] >= xs] = _HIGH
        face[(rho <= r) & (np.abs(p[:, 2] - hb) <= tol)] = _BOSS_TOP
        face[(np.abs(p[:, 0] - xs) <= tol) & (np.abs(p[:, 2]) > tol)
             & (np.abs(p[:, 2] - h) > tol)] = _STEP_WALL
        face[(np.abs(rho - r) <= tol) & (p[:, 2] > tol) & (p[:, 2] < hb - tol)] = _BOSS_WALL
        return self._material_local(p, face)

    def material_grid(self, n_u: int, n_v: int) -> np.ndarray:
        """(n_u * n_v, 2) material points over the plate's tops (the deformation's truth)."""
        return _tops_grid(self.extent_mm, n_u, n_v)

    def edge_distance_mm(self, material) -> np.ndarray:
        """(N,) distance (mm, in the plate's plane) of material points from the nearest depth
        edge: the step's line and the boss's rim (0 on the walls; NaN for NaN points)."""
        m = np.asarray(material, float).reshape(-1, 2)
        bx, by = self.boss_center_mm
        rho = np.hypot(m[:, 0] - bx, m[:, 1] - by)
        d = np.minimum(np.abs(m[:, 0] - self.step_x_mm), np.abs(rho - self.boss_radius_mm))
        d = np.where(m[:, 0] >= STEP_WALL_U0 - 1000.0, 0.0, d)  # the walls
        return np.where(np.all(np.isfinite(m), axis=1), d, np.nan)

    def bounding_points(self) -> np.ndarray:
        (x0, x1), (y0, y1) = self.extent_mm
        h, hb = self.step_height_mm, self.boss_height_mm
        bx, by = self.boss_center_mm
        local = np.array([[x0, y0, 0.0], [x0, y1, 0.0], [x1, y0, h], [x1, y1, h],
                          [bx, by, hb], [0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0]])
        return self.pose.to_world(local)


def _tops_grid(extent_mm, n_u: int, n_v: int) -> np.ndarray:
    (x0, x1), (y0, y1) = extent_mm
    u = np.linspace(x0, x1, n_u + 2)[1:-1]
    v = np.linspace(y0, y1, n_v + 2)[1:-1]
    uu, vv = np.meshgrid(u, v)
    return np.column_stack([uu.ravel(), vv.ravel()])


@dataclass(frozen=True, eq=False)
class SpeckledPlate(PlateSample):
    """A flat speckled plate (:class:`~panodic.synth.targets.PlateSample`) whose deformation
    truth is sampled over its face."""

    def material_grid(self, n_u: int, n_v: int) -> np.ndarray:
        """(n_u * n_v, 2) material points over the plate (the deformation's truth)."""
        return _tops_grid(self.extent_mm, n_u, n_v)


@dataclass(frozen=True, eq=False)
class AffineMapped:
    """``reference`` after the homogeneous map ``x = A X + t`` (world frame, mm).

    A (3, 3) must be invertible with det > 0. Material coordinates and texture are the
    reference's, so the speckle moves with the material.
    """

    reference: object
    A: np.ndarray
    t: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = ""

    def __post_init__(self):
        A = np.asarray(self.A, np.float64).reshape(3, 3)
        if not np.linalg.det(A) > 0:
            raise InputError("AffineMapped: A must have a positive determinant")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "t", np.asarray(self.t, np.float64).reshape(3))
        object.__setattr__(self, "_Ainv", np.linalg.inv(A))
        if not self.name:
            object.__setattr__(self, "name", getattr(self.reference, "name", "sample"))

    @property
    def texture(self):
        return self.reference.texture

    def _to_ref(self, x):
        return (np.asarray(x, np.float64) - self.t) @ self._Ainv.T

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o = self._to_ref(as_points(origins, 3, "origins"))
        d = as_points(directions, 3, "directions") @ self._Ainv.T
        hit = self.reference.intersect(o, d, valid)
        pts = hit.points @ self.A.T + self.t
        nrm = hit.normals @ self._Ainv  # normals map by A^-T
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        return SurfaceHit(hit.distance, pts, hit.material, nrm, hit.part, hit.valid)

    def shade_texture(self, hit_material, part):
        return self.reference.shade_texture(hit_material, part)

    def point_at(self, material) -> np.ndarray:
        return self.reference.point_at(material) @ self.A.T + self.t

    def material_at(self, points) -> np.ndarray:
        return self.reference.material_at(self._to_ref(as_points(points, 3, "points")))

    def material_grid(self, n_u: int, n_v: int) -> np.ndarray:
        return self.reference.material_grid(n_u, n_v)

    def bounding_points(self) -> np.ndarray:
        return self.reference.bounding_points() @ self.A.T + self.t
