"""Flat-faced samples and calibration targets: square prism, planar plates, the cone's dot band.

All objects share the interface of :mod:`panodic.synth.samples` (``intersect``, ``point_at``,
``material_at``) and expose their ground-truth features in world coordinates
(``dot_points()``, ``corner_points()``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from panodic._util import as_points, require_positive
from panodic.errors import InputError
from panodic.synth.samples import Pose, SurfaceHit, _Object
from panodic.synth.texture import CheckerboardTexture, DotGridTexture, UniformTexture

_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class PrismSample(_Object):
    """Square (rectangular) prism, axis = local z, centred on the local origin.

    Side faces are numbered counter-clockwise seen from +z: 0 (+x), 1 (+y), 2 (-x), 3 (-y). The
    material coordinate s runs along the perimeter starting at the corner (+a, -b) of face 0, so
    face k covers ``s in [S_k, S_k + width_k]``; z is the local axial coordinate. End caps are
    rendered with ``cap_texture`` (uniform grey by default).
    """

    texture: object
    width_mm: tuple[float, float] = (25.0, 25.0)
    length_mm: float = 80.0
    pose: Pose = field(default_factory=Pose)
    name: str = "prism"
    cap_texture: object = field(default_factory=lambda: UniformTexture(0.5))

    def __post_init__(self):
        require_positive(self.width_mm[0], "width_mm[0]")
        require_positive(self.width_mm[1], "width_mm[1]")
        require_positive(self.length_mm, "length_mm")

    @property
    def half(self) -> np.ndarray:
        return np.array([0.5 * self.width_mm[0], 0.5 * self.width_mm[1], 0.5 * self.length_mm])

    @property
    def face_starts_mm(self) -> np.ndarray:
        a2, b2 = self.width_mm
        return np.array([0.0, b2, b2 + a2, 2 * b2 + a2])

    @property
    def perimeter_mm(self) -> float:
        return 2.0 * (self.width_mm[0] + self.width_mm[1])

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o, d, v = self._local_rays(origins, directions, valid)
        h = self.half
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-h - o) * inv
            t2 = (h - o) * inv
        tmin = np.fmin(t1, t2)
        tmax = np.fmax(t1, t2)
        # rays parallel to a slab: inside -> (-inf, inf), outside -> empty
        par = d == 0
        inside = np.abs(o) <= h
        tmin = np.where(par, np.where(inside, -np.inf, np.inf), tmin)
        tmax = np.where(par, np.where(inside, np.inf, -np.inf), tmax)
        t_near = tmin.max(axis=1)
        t_far = tmax.min(axis=1)
        axis = tmin.argmax(axis=1)
        ok = v & (t_near <= t_far) & (t_near > _EPS)
        s = np.where(ok, t_near, np.nan)
        # entry face: the slab face that faces the ray (sign > 0: the + face of that axis)
        plus = d[np.arange(len(d)), axis] < 0
        face = np.choose(axis, [np.where(plus, 0, 2), np.where(plus, 1, 3), np.where(plus, 5, 4)])
        return self._finish(s, o, d, self._material_local, self._normal_local, part=face)

    def _material_local(self, p, face):
        a, b, _ = self.half
        st = self.face_starts_mm
        s = np.select([face == 0, face == 1, face == 2, face == 3],
                      [st[0] + p[:, 1] + b, st[1] + a - p[:, 0], st[2] + b - p[:, 1],
                       st[3] + p[:, 0] + a], np.nan)
        return np.column_stack([s, p[:, 2]])

    def _normal_local(self, p, face):
        normals = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, -1], [0, 0, 1.0]])
        return normals[face]

    def point_at(self, material) -> np.ndarray:
        m = as_points(material, 2, "material")
        a, b, _ = self.half
        st = self.face_starts_mm
        s = np.mod(m[:, 0], self.perimeter_mm)
        face = np.searchsorted(st, s, side="right") - 1
        local = np.select(
            [face[:, None] == k for k in range(4)],
            [np.column_stack([np.full_like(s, a), s - st[0] - b, m[:, 1]]),
             np.column_stack([a - (s - st[1]), np.full_like(s, b), m[:, 1]]),
             np.column_stack([np.full_like(s, -a), b - (s - st[2]), m[:, 1]]),
             np.column_stack([s - st[3] - a, np.full_like(s, -b), m[:, 1]])])
        return self.pose.to_world(local)

    def material_at(self, points) -> np.ndarray:
        p = self.pose.to_local(as_points(points, 3, "points"))
        a, b, _ = self.half
        dist = np.column_stack([np.abs(p[:, 0] - a), np.abs(p[:, 1] - b), np.abs(p[:, 0] + a),
                                np.abs(p[:, 1] + b)])
        return self._material_local(p, dist.argmin(axis=1))

    def dot_points(self) -> np.ndarray:
        """World coordinates of the dot centres of a :class:`DotGridTexture` on the faces."""
        if not isinstance(self.texture, DotGridTexture):
            raise InputError("dot_points needs a DotGridTexture on the prism (use prism_target)")
        return self.point_at(self.texture.centres())

    def dot_faces(self) -> np.ndarray:
        s = np.mod(self.texture.centres()[:, 0], self.perimeter_mm)
        return np.searchsorted(self.face_starts_mm, s, side="right") - 1

    def bounding_points(self) -> np.ndarray:
        c = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 0, 1])).reshape(3, -1).T * self.half
        return self.pose.to_world(c)


def prism_target(width_mm=25.0, length_mm=80.0, pitch_mm=2.5, dot_diameter_mm=1.25,
                 pose=None, edge_mm=0.05, name="prism_target") -> PrismSample:
    """The prismatic calibration target: a square prism with the same dot grid on all four faces.

    Dots sit at ``pitch/2 + k pitch`` along each face (so none crosses an edge) and along z with a
    half-pitch margin at both ends. Ground truth: :meth:`PrismSample.dot_points`.
    """
    w = require_positive(width_mm, "width_mm")
    p = require_positive(pitch_mm, "pitch_mm")
    n_face = int(round(w / p))
    if abs(n_face * p - w) > 1e-9 * w:
        raise InputError(f"pitch_mm ({p}) must divide width_mm ({w}) into a whole number of dots")
    n_z = int(math.floor(length_mm / p))
    tex = DotGridTexture((p, p), (4 * n_face, n_z), dot_diameter_mm,
                         origin_mm=(0.5 * p, -0.5 * (n_z - 1) * p), edge_mm=edge_mm)
    return PrismSample(tex, (w, w), length_mm, pose or Pose(), name)


@dataclass(frozen=True, eq=False)
class PlateSample(_Object):
    """A thin planar plate (both sides show the texture) in the local plane z = 0.

    Material coordinates are the local (x, y) mm; the plate covers ``extent_mm`` =
    ((x0, x1), (y0, y1)). The local +z is the plate's front normal.
    """

    texture: object
    extent_mm: tuple[tuple[float, float], tuple[float, float]]
    pose: Pose = field(default_factory=Pose)
    name: str = "plate"

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o, d, v = self._local_rays(origins, directions, valid)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -o[:, 2] / d[:, 2]
        x = o[:, 0] + s * d[:, 0]
        y = o[:, 1] + s * d[:, 1]
        (x0, x1), (y0, y1) = self.extent_mm
        ok = v & (s > _EPS) & (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        normal_sign = -np.sign(d[:, 2])
        hit = self._finish(np.where(ok, s, np.nan), o, d, lambda p: p[:, :2],
                           lambda p: np.zeros_like(p) + [0, 0, 1.0])
        hit.normals[:] *= normal_sign[:, None]
        return hit

    def point_at(self, material) -> np.ndarray:
        m = as_points(material, 2, "material")
        return self.pose.to_world(np.column_stack([m, np.zeros(len(m))]))

    def material_at(self, points) -> np.ndarray:
        return self.pose.to_local(as_points(points, 3, "points"))[:, :2]

    def corner_points(self) -> np.ndarray:
        """World coordinates of the inner corners of a checkerboard plate (OpenCV order)."""
        if not isinstance(self.texture, CheckerboardTexture):
            raise InputError("corner_points needs a CheckerboardTexture (use checkerboard_plate)")
        return self.point_at(self.texture.inner_corners())

    def dot_points(self) -> np.ndarray:
        if not isinstance(self.texture, DotGridTexture):
            raise InputError("dot_points needs a DotGridTexture on the plate (use dot_plate)")
        return self.point_at(self.texture.centres())

    def bounding_points(self) -> np.ndarray:
        (x0, x1), (y0, y1) = self.extent_mm
        return self.point_at(np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1],
                                       [0.5 * (x0 + x1), 0.5 * (y0 + y1)]]))


def checkerboard_plate(inner_corners=(9, 6), square_mm=5.0, margin_mm=None, pose=None,
                       edge_mm=0.0, name="checkerboard") -> PlateSample:
    """A checkerboard plate centred on its local origin; ``inner_corners`` = (columns, rows)."""
    sq = require_positive(square_mm, "square_mm")
    nu, nv = int(inner_corners[0]) + 1, int(inner_corners[1]) + 1
    tex = CheckerboardTexture(sq, (nu, nv), (-0.5 * nu * sq, -0.5 * nv * sq), edge_mm=edge_mm)
    m = sq if margin_mm is None else float(margin_mm)
    ext = ((-0.5 * nu * sq - m, 0.5 * nu * sq + m), (-0.5 * nv * sq - m, 0.5 * nv * sq + m))
    return PlateSample(tex, ext, pose or Pose(), name)


def dot_plate(counts=(11, 8), pitch_mm=5.0, dot_diameter_mm=2.5, pose=None, edge_mm=0.02,
              name="dot_plate") -> PlateSample:
    """A plate with a symmetric grid of dots centred on its local origin."""
    p = require_positive(pitch_mm, "pitch_mm")
    nu, nv = int(counts[0]), int(counts[1])
    tex = DotGridTexture((p, p), (nu, nv), dot_diameter_mm,
                         origin_mm=(-0.5 * (nu - 1) * p, -0.5 * (nv - 1) * p), edge_mm=edge_mm)
    ext = ((-0.5 * (nu + 1) * p, 0.5 * (nu + 1) * p), (-0.5 * (nv + 1) * p, 0.5 * (nv + 1) * p))
    return PlateSample(tex, ext, pose or Pose(), name)


@dataclass(frozen=True, eq=False)
class ConeSurfaceSample(_Object):
    """The inside of a concave cone (apex at the local origin, opening along +z) for h in h_range.

    Used for the unpolished outer band of the pDIC cone, which carries the calibration dots and is
    seen directly by the cameras. Material coordinates: ``(R_ref psi, l)`` with psi the azimuth,
    l = h / cos(beta) the slant distance from the apex and R_ref = ``ref_radius_mm``.
    """

    texture: object
    half_angle_rad: float = math.pi / 4
    h_range_mm: tuple[float, float] = (10.0, 14.0)
    ref_radius_mm: float = 12.0
    pose: Pose = field(default_factory=Pose)
    name: str = "cone_dots"

    def intersect(self, origins, directions, valid=None) -> SurfaceHit:
        o, d, v = self._local_rays(origins, directions, valid)
        c2 = math.cos(self.half_angle_rad) ** 2
        a = d[:, 2] ** 2 - c2
        b = d[:, 2] * o[:, 2] - c2 * np.einsum("ij,ij->i", d, o)
        c = o[:, 2] ** 2 - c2 * np.einsum("ij,ij->i", o, o)
        h0, h1 = self.h_range_mm
        best = np.full(len(o), np.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            disc = np.sqrt(b * b - a * c)
            lin = np.abs(a) < 1e-14
            roots = [np.where(lin, -c / (2 * b), (-b - disc) / a),
                     np.where(lin, np.nan, (-b + disc) / a)]
            r_lo = np.fmin(roots[0], roots[1])
            r_hi = np.fmax(roots[0], roots[1])
            for r in (r_lo, r_hi):
                h = o[:, 2] + r * d[:, 2]
                good = v & np.isnan(best) & (r > _EPS) & (h >= h0) & (h <= h1)
                best = np.where(good, r, best)
        return self._finish(best, o, d, self._material_local, self._normal_local)

    def _material_local(self, p):
        psi = np.arctan2(p[:, 1], p[:, 0])
        return np.column_stack([self.ref_radius_mm * psi, p[:, 2] / math.cos(self.half_angle_rad)])

    def _normal_local(self, p):
        psi = np.arctan2(p[:, 1], p[:, 0])
        cb, sb = math.cos(self.half_angle_rad), math.sin(self.half_angle_rad)
        return np.column_stack([-cb * np.cos(psi), -cb * np.sin(psi), np.full(len(p), sb)])

    def point_at(self, material) -> np.ndarray:
        m = as_points(material, 2, "material")
        psi = m[:, 0] / self.ref_radius_mm
        h = m[:, 1] * math.cos(self.half_angle_rad)
        rho = h * math.tan(self.half_angle_rad)
        return self.pose.to_world(np.column_stack([rho * np.cos(psi), rho * np.sin(psi), h]))

    def material_at(self, points) -> np.ndarray:
        return self._material_local(self.pose.to_local(as_points(points, 3, "points")))

    def dot_points(self) -> np.ndarray:
        return self.point_at(self.texture.centres())


def cone_dot_band(half_angle_rad=math.pi / 4, h_range_mm=(10.0, 14.0), n_rings=3,
                  dots_per_ring=36, dot_diameter_mm=0.5, pose=None, name="cone_dots",
                  edge_mm=0.01) -> ConeSurfaceSample:
    """Rings of calibration dots on a concave cone band (``n_rings`` x ``dots_per_ring``)."""
    h0, h1 = (float(v) for v in h_range_mm)
    if not 0 < h0 < h1:
        raise InputError(f"h_range_mm must satisfy 0 < h0 < h1; got {h_range_mm}")
    cb = math.cos(half_angle_rad)
    l0, l1 = h0 / cb, h1 / cb
    r_ref = 0.5 * (h0 + h1) * math.tan(half_angle_rad)
    pitch_l = (l1 - l0) / n_rings
    pitch_u = 2 * math.pi * r_ref / dots_per_ring
    tex = DotGridTexture((pitch_u, pitch_l), (dots_per_ring, n_rings), dot_diameter_mm,
                         origin_mm=(-math.pi * r_ref + 0.5 * pitch_u, l0 + 0.5 * pitch_l),
                         edge_mm=edge_mm, period_u_mm=2 * math.pi * r_ref)
    return ConeSurfaceSample(tex, half_angle_rad, (h0, h1), r_ref, pose or Pose(), name)
