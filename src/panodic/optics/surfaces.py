"""Ray–surface intersection for the surfaces of panodic's optics: plane, cylinder, cone.

This is the one ray–surface intersection of the project; views, the renderer and the calibration
targets all use it. Every ``intersect(bundle)`` returns ``(distance (N,), hit (N, 3), valid (N,))``:
the smallest root ``s > min_distance_mm`` of ``origin + s * direction`` on the surface within its
extent (for the cone: on the nappe ``h > 0`` that opens along the axis). Invalid rows have
``distance = inf`` and NaN hit points. Quadrics are solved with the cancellation-free form of the
quadratic formula, which degrades gracefully to the linear root when the leading coefficient
vanishes (a ray parallel to a cone generatrix or to the cylinder axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points, normalize, require_positive
from panodic.errors import InputError
from panodic.optics.rays import RayBundle

__all__ = ["Plane", "Cylinder", "Cone", "solve_quadratic"]

_MIN_DISTANCE_MM = 1e-9  # self-intersection guard for rays that start on the surface


def _vec3(value, name: str) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name} must be 3 finite numbers; got {value!r}")
    return v


def _unit3(value, name: str) -> np.ndarray:
    v = _vec3(value, name)
    norm = np.linalg.norm(v)
    if norm < 1e-12:
        raise InputError(f"{name} must be a non-zero direction vector; got {value!r}")
    return v / norm


def _range(value, name: str, default=(-np.inf, np.inf)) -> tuple[float, float]:
    if value is None:
        return default
    lo, hi = (float(x) for x in value)
    if not lo < hi:
        raise InputError(f"{name} must be (low, high) with low < high; got {value!r}")
    return lo, hi


def solve_quadratic(a, b, c) -> tuple[np.ndarray, np.ndarray]:
    """Both real roots of ``a s^2 + b s + c = 0`` per element, NaN where there is none.

    Uses ``q = -(b + sign(b) sqrt(b^2 - 4ac)) / 2``, roots ``q / a`` and ``c / q``: no
    cancellation, and for ``a -> 0`` the second root tends to the linear root ``-c / b`` while the
    first goes to +-inf (dropped). Roots are returned unsorted.
    """
    a, b, c = (np.asarray(x, dtype=np.float64) for x in (a, b, c))
    disc = b * b - 4.0 * a * c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(ok & (a != 0), q / np.where(a != 0, a, 1.0), np.nan)
        r2 = np.where(ok & (q != 0), c / np.where(q != 0, q, 1.0), np.nan)
    r1 = np.where(np.isfinite(r1), r1, np.nan)
    r2 = np.where(np.isfinite(r2), r2, np.nan)
    return r1, r2


def _pick(bundle: RayBundle, roots, inside, min_distance_mm):
    """Smallest root > min_distance whose hit point passes ``inside(points) -> bool``."""
    n = len(bundle)
    best = np.full(n, np.inf)
    for s in roots:
        cand = bundle.valid & np.isfinite(s) & (s > min_distance_mm)
        if not np.any(cand):
            continue
        pts = bundle.origins + np.where(cand, s, 0.0)[:, None] * bundle.directions
        cand &= inside(pts)
        best = np.where(cand & (s < best), s, best)
    valid = np.isfinite(best)
    hit = bundle.origins + np.where(valid, best, 0.0)[:, None] * bundle.directions
    hit[~valid] = np.nan
    return best, hit, valid


class Plane:
    """The infinite plane through ``point`` with unit normal ``normal`` (either side reflects).

    Parameters
    ----------
    point : (3,) mm
        Any point of the plane.
    normal : (3,)
        Normal direction (normalised here). Stored as :attr:`unit_normal`; the method
        :meth:`normal` gives it per point (the common surface interface).
    """

    __slots__ = ("point", "unit_normal")

    def __init__(self, point, normal):
        object.__setattr__(self, "point", _vec3(point, "Plane point"))
        object.__setattr__(self, "unit_normal", _unit3(normal, "Plane normal"))

    def __setattr__(self, name, value):
        raise AttributeError("Plane is immutable")

    def __reduce__(self):
        # pickling (Dask workers, process pools) rebuilds through __init__, not __setattr__
        return (Plane, (self.point, self.unit_normal))

    def __repr__(self) -> str:
        return f"Plane(point={self.point.tolist()}, normal={self.unit_normal.tolist()})"

    def flipped(self) -> "Plane":
        """The same plane with the opposite normal."""
        return Plane(self.point, -self.unit_normal)

    def signed_distance(self, points) -> np.ndarray:
        """``(X - point) · unit_normal`` for (N, 3) points, mm."""
        return (as_points(points, 3, "points") - self.point) @ self.unit_normal

    def mirror_points(self, points) -> np.ndarray:
        """Mirror images of (N, 3) points across the plane."""
        p = as_points(points, 3, "points")
        return p - 2.0 * self.signed_distance(p)[:, None] * self.unit_normal

    def intersect(self, bundle: RayBundle, min_distance_mm: float = _MIN_DISTANCE_MM):
        """``(distance (N,), hit (N, 3), valid (N,))``; rays parallel to the plane miss."""
        return self.intersect_arrays(
            bundle.origins, bundle.directions, bundle.valid, min_distance_mm
        )

    def intersect_arrays(
        self, origins, directions, valid, min_distance_mm: float = _MIN_DISTANCE_MM
    ):
        """:meth:`intersect` on plain (N, 3), (N, 3), (N,) arrays (no RayBundle)."""
        n = self.unit_normal
        denom = directions @ n
        num = (self.point - origins) @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            s = num / denom
        ok = valid & (np.abs(denom) > 1e-15) & (s > min_distance_mm) & np.isfinite(s)
        s = np.where(ok, s, np.inf)
        hit = origins + np.where(ok, s, 0.0)[:, None] * directions
        hit[~ok] = np.nan
        return s, hit, ok

    def normal(self, points=None) -> np.ndarray:
        """The unit normal repeated for (N, 3) ``points``; ``(3,)`` when ``points`` is None."""
        if points is None:
            return self.unit_normal.copy()
        return np.broadcast_to(self.unit_normal, (len(as_points(points, 3, "points")), 3)).copy()


@dataclass(frozen=True, eq=False)
class Cylinder:
    """Circular cylinder: axis through ``point`` along unit ``axis``, ``radius`` (mm).

    ``z_range`` limits the axial coordinate ``(X - point) · axis`` (None: infinite). ``normal``
    points radially outward.
    """

    point: np.ndarray
    axis: np.ndarray
    radius: float
    z_range: tuple[float, float] | None = None

    def __post_init__(self):
        object.__setattr__(self, "point", _vec3(self.point, "Cylinder point"))
        object.__setattr__(self, "axis", _unit3(self.axis, "Cylinder axis"))
        object.__setattr__(self, "radius", require_positive(self.radius, "Cylinder radius"))
        object.__setattr__(self, "z_range", _range(self.z_range, "Cylinder z_range"))

    def axial(self, points) -> np.ndarray:
        return (as_points(points, 3, "points") - self.point) @ self.axis

    def intersect(self, bundle: RayBundle, min_distance_mm: float = _MIN_DISTANCE_MM):
        """``(distance (N,), hit (N, 3), valid (N,))``: nearest hit within ``z_range``."""
        a = self.axis
        w = bundle.origins - self.point
        d_perp = bundle.directions - (bundle.directions @ a)[:, None] * a
        w_perp = w - (w @ a)[:, None] * a
        qa = np.einsum("ij,ij->i", d_perp, d_perp)
        qb = 2.0 * np.einsum("ij,ij->i", d_perp, w_perp)
        qc = np.einsum("ij,ij->i", w_perp, w_perp) - self.radius**2
        lo, hi = self.z_range

        def inside(p):
            z = (p - self.point) @ a
            return (z >= lo) & (z <= hi)

        return _pick(bundle, solve_quadratic(qa, qb, qc), inside, min_distance_mm)

    def normal(self, points) -> np.ndarray:
        """Unit outward radial normals at (N, 3) points."""
        w = as_points(points, 3, "points") - self.point
        return normalize(w - (w @ self.axis)[:, None] * self.axis)


@dataclass(frozen=True, eq=False)
class Cone:
    """One nappe of a circular cone (METHODS §5): ``rho(X) = h tan(beta)``, ``h = (X - A) · a``.

    Attributes
    ----------
    apex : (3,) mm
        Apex ``A``.
    axis : (3,) unit
        ``a``, from the apex toward the open end (toward the cameras for the pDIC mirror).
    half_angle_rad : float
        ``beta`` between generatrix and axis, in (0, pi/2).
    h_range : (h_min, h_max) mm or None
        Axial extent of the surface, ``0 <= h_min < h_max`` (None: the whole nappe ``h > 0``).
    """

    apex: np.ndarray
    axis: np.ndarray
    half_angle_rad: float
    h_range: tuple[float, float] | None = None

    def __post_init__(self):
        object.__setattr__(self, "apex", _vec3(self.apex, "Cone apex"))
        object.__setattr__(self, "axis", _unit3(self.axis, "Cone axis"))
        beta = float(self.half_angle_rad)
        if not 0.0 < beta < np.pi / 2:
            raise InputError(
                f"Cone half_angle_rad must lie in (0, pi/2); got {self.half_angle_rad!r}"
            )
        object.__setattr__(self, "half_angle_rad", beta)
        lo, hi = _range(self.h_range, "Cone h_range", default=(0.0, np.inf))
        if lo < 0:
            raise InputError(f"Cone h_range must start at h >= 0 (one nappe); got {self.h_range!r}")
        object.__setattr__(self, "h_range", (lo, hi))

    @property
    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors ``(e1, e2)``, ``(e1, e2, axis)`` right-handed (azimuth reference)."""
        a = self.axis
        helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = normalize(helper - (helper @ a) * a)
        return e1, np.cross(a, e1)

    def point_at(self, h, psi) -> np.ndarray:
        """Surface points ``A + h a + h tan(beta) (cos psi e1 + sin psi e2)``, (N, 3) mm."""
        h = np.asarray(h, dtype=np.float64).reshape(-1)
        psi = np.asarray(psi, dtype=np.float64).reshape(-1)
        e1, e2 = self.frame
        rho = h * np.tan(self.half_angle_rad)
        return (
            self.apex
            + h[:, None] * self.axis
            + (rho * np.cos(psi))[:, None] * e1
            + (rho * np.sin(psi))[:, None] * e2
        )

    def cylindrical(self, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(h, rho, psi)`` of (N, 3) points in the cone frame (mm, mm, rad)."""
        w = as_points(points, 3, "points") - self.apex
        e1, e2 = self.frame
        h = w @ self.axis
        x, y = w @ e1, w @ e2
        return h, np.hypot(x, y), np.arctan2(y, x)

    def intersect(self, bundle: RayBundle, min_distance_mm: float = _MIN_DISTANCE_MM):
        """``(distance (N,), hit (N, 3), valid (N,))`` on the nappe ``h > 0`` within ``h_range``."""
        a = self.axis
        cos2 = np.cos(self.half_angle_rad) ** 2
        w = bundle.origins - self.apex
        da = bundle.directions @ a
        wa = w @ a
        qa = da * da - cos2
        qb = 2.0 * (da * wa - cos2 * np.einsum("ij,ij->i", bundle.directions, w))
        qc = wa * wa - cos2 * np.einsum("ij,ij->i", w, w)
        lo, hi = self.h_range

        def inside(p):
            h = (p - self.apex) @ a
            return (h > 0) & (h >= lo) & (h <= hi)

        return _pick(bundle, solve_quadratic(qa, qb, qc), inside, min_distance_mm)

    def normal(self, points) -> np.ndarray:
        """Unit normals ``∝ ((X - A)·a) a - cos^2(beta) (X - A)`` at (N, 3) surface points.

        They point toward the axis and toward the open end (the mirror side of a concave cone).
        """
        w = as_points(points, 3, "points") - self.apex
        cos2 = np.cos(self.half_angle_rad) ** 2
        return normalize((w @ self.axis)[:, None] * self.axis - cos2 * w)
