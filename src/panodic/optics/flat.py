"""Flat refractive layers (air -> acrylic -> water ...) in front of a camera (METHODS §6).

Back-projection refracts the camera ray at each plane in turn (vector Snell). Forward projection
uses the ray invariant ``s = n_i sin(theta_i)`` of parallel planes: all segments lie in the plane
of refraction spanned by the common normal ``n`` and ``P - C``; the lateral offset of the path is

    G(s) = sum_i h_i s / sqrt(n_i^2 - s^2) - rho_P = 0,

``h_i`` the thickness of layer i crossed by the path (the last one ends at P). ``G`` is strictly
increasing and convex on ``[0, min n_i)`` with ``G(0) = -rho_P <= 0``: exactly one root, found by a
bracketed (safeguarded) Newton iteration, vectorised over points, with a per-point Brent fallback.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import brentq

from panodic._util import as_points, normalize, require_positive
from panodic.errors import InputError
from panodic.optics import _kernels
from panodic.optics.interfaces import orient_along, refract, unit_rows
from panodic.optics.rays import RayBundle
from panodic.optics.surfaces import Plane
from panodic.optics.views import camera_rays, check_camera, project_directions

__all__ = [
    "FlatInterface",
    "FlatLayer",
    "flat_layers",
    "solve_invariant",
    "trace_interfaces",
    "LayeredView",
]

_MAX_NEWTON = 60
_KERNEL_MIN_POINTS = 1000
_S_REL_TOL = 1e-15


@dataclass(frozen=True, eq=False)
class FlatInterface:
    """One refracting plane: index ``n_before`` on the camera side, ``n_after`` beyond it."""

    plane: Plane
    n_before: float
    n_after: float

    def __post_init__(self):
        if not isinstance(self.plane, Plane):
            raise InputError(
                f"FlatInterface.plane must be a Plane; got {type(self.plane).__name__}"
            )
        object.__setattr__(self, "n_before", require_positive(self.n_before, "n_before"))
        object.__setattr__(self, "n_after", require_positive(self.n_after, "n_after"))


FlatLayer = FlatInterface  # the name used in the contracts


def flat_layers(first_point, normal, thicknesses_mm: Sequence[float], indices: Sequence[float]):
    """Parallel interfaces from the first plane, the layer thicknesses and the indices.

    Parameters
    ----------
    first_point : (3,) mm
        A point of the first interface (the one nearest the camera).
    normal : (3,)
        Common normal, pointing away from the camera (into the layers).
    thicknesses_mm : sequence of k - 2 floats
        Thickness of each inner layer (e.g. ``[5.0]`` for one acrylic wall).
    indices : sequence of k floats
        Index of every medium in order, camera medium first (e.g. ``[1.0, 1.49, 1.333]``).

    Returns
    -------
    list of FlatInterface (k - 1 planes).
    """
    n = normalize(np.asarray(normal, dtype=np.float64).reshape(3))
    idx = [require_positive(v, "index") for v in indices]
    thick = [require_positive(v, "thickness_mm") for v in thicknesses_mm]
    if len(idx) != len(thick) + 2:
        raise InputError(
            f"flat_layers needs len(indices) == len(thicknesses_mm) + 2 (camera medium, layers, "
            f"final medium); got {len(idx)} indices and {len(thick)} thicknesses"
        )
    p0 = np.asarray(first_point, dtype=np.float64).reshape(3)
    offsets = np.concatenate([[0.0], np.cumsum(thick)])
    return [
        FlatInterface(Plane(p0 + off * n, n), idx[i], idx[i + 1]) for i, off in enumerate(offsets)
    ]


def solve_invariant(
    heights, indices, rho, *, return_converged: bool = False, use_kernel: bool = True
):
    """Root ``s`` of ``G(s) = sum_i h_i s / sqrt(n_i^2 - s^2) - rho`` per point.

    Parameters
    ----------
    heights : (N, k) float64 array, mm
        Thickness of each layer along the common normal crossed by each path (>= 0; a zero
        thickness drops that layer from ``G`` and from the clamp ``s < min n_i``).
    indices : (k,) float64 array
        Refractive index of each layer.
    rho : (N,) float64 array, mm
        Lateral offset of the target point from the camera centre (>= 0).
    use_kernel : bool
        Use the numba kernel (default) or the vectorised numpy iteration (same algorithm). Below
        ``_KERNEL_MIN_POINTS`` points the numpy path is taken anyway: starting the parallel
        kernel's threads costs more than the solve (30 ms vs 1 ms for a few dozen points, measured
        in the calibration's bundle adjustment, which calls this thousands of times).

    Returns
    -------
    s : (N,) float64 array in ``[0, min n_i)`` (NaN where the input is not finite).
    converged : (N,) bool array, only when ``return_converged``.
    """
    h = np.ascontiguousarray(heights, dtype=np.float64)
    rho = np.ascontiguousarray(rho, dtype=np.float64).reshape(-1)
    nn = np.ascontiguousarray(indices, dtype=np.float64).reshape(-1)
    if h.ndim != 2 or h.shape != (len(rho), len(nn)):
        raise InputError(f"heights must be (N, k) = ({len(rho)}, {len(nn)}); got {h.shape}")
    active = h > 0
    s_max = np.min(np.where(active, nn[None, :], np.inf), axis=1)
    finite = np.isfinite(rho) & np.all(np.isfinite(h), axis=1) & np.isfinite(s_max)
    h = np.where(finite[:, None], h, 0.0)
    rho_f = np.where(finite, rho, 0.0)
    # start on the straight line through the stack (left of the root for denser media)
    total = h.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_line = rho_f / np.hypot(rho_f, np.where(total > 0, total, 1.0))
    s0 = np.minimum(sin_line, 1.0 - 1e-9) * np.where(finite, s_max, 0.0)
    if use_kernel and len(rho_f) >= _KERNEL_MIN_POINTS:
        s, converged = _kernels.invariant_newton(h, nn, rho_f, s0, _MAX_NEWTON, _S_REL_TOL)
    else:
        s, converged = _newton_numpy(h, nn, rho_f, s0, s_max)
    for i in np.flatnonzero(
        finite & ~converged
    ):  # Brent fallback (rare: the bracket holds the root)

        def fun(x, i=i):
            return float(np.sum(h[i] * x / np.sqrt(nn * nn - x * x)) - rho_f[i])

        b = s_max[i] * (1.0 - 1e-12)
        if fun(b) > 0:
            s[i] = brentq(fun, 0.0, b, xtol=1e-16, rtol=1e-15, maxiter=200)
            converged[i] = True
    converged &= finite
    s[~finite] = np.nan
    return (s, converged) if return_converged else s


def _newton_numpy(h, nn, rho, s0, s_max):
    """The kernel's bracketed Newton iteration in numpy (reference implementation)."""
    n2 = nn * nn
    s, lo, hi = s0.copy(), np.zeros(len(rho)), s_max.copy()
    todo = np.flatnonzero((rho > 0) & np.isfinite(s_max))
    converged = rho <= 0
    for _ in range(_MAX_NEWTON):
        if todo.size == 0:
            break
        st = s[todo][:, None]
        hk = h[todo]
        denom = np.where(hk > 0, n2 - st * st, 1.0)
        root = np.sqrt(denom)
        g = np.sum(hk * st / root, axis=1) - rho[todo]
        dg = np.sum(hk * n2 / (root * denom), axis=1)
        st = st[:, 0]
        lo[todo] = np.where(g <= 0, st, lo[todo])
        hi[todo] = np.where(g >= 0, st, hi[todo])
        with np.errstate(divide="ignore", invalid="ignore"):
            new = st - g / dg
        outside = ~((new > lo[todo]) & (new < hi[todo]))
        new = np.where(outside, 0.5 * (lo[todo] + hi[todo]), new)
        done = (np.abs(new - st) <= _S_REL_TOL * s_max[todo]) | (g == 0)
        s[todo] = np.where(g == 0, st, new)
        converged[todo[done]] = True
        todo = todo[~done]
    return s, converged


def trace_interfaces(bundle: RayBundle, interfaces: Sequence[FlatInterface]) -> RayBundle:
    """Refract rays through planes in order (each hit must lie ahead of the previous one).

    Returns the rays in the last medium, origin at the last interface point. Rays that miss a
    plane or are totally internally reflected are invalid.
    """
    origins, dirs, valid = bundle.origins, bundle.directions, bundle.valid.copy()
    for iface in interfaces:
        _, hit, ok = iface.plane.intersect_arrays(origins, dirs, valid)
        valid &= ok
        safe_d = np.where(valid[:, None], dirs, 1.0)
        normal = orient_along(iface.plane.unit_normal, safe_d)
        t, ok = refract(safe_d, normal, iface.n_before, iface.n_after)
        valid &= ok
        origins = np.where(valid[:, None], hit, 0.0)
        dirs = np.where(valid[:, None], t, 0.0)
    return RayBundle.trusted(origins, dirs, valid)


class LayeredView:
    """A camera looking through flat refractive layers (any number of planes, e.g. a bath wall).

    Parameters
    ----------
    camera : Camera | DLTCamera | camera-like (``center``, ``ray_directions``, ``project``)
    interfaces : sequence of FlatInterface
        Ordered from the camera outward; ``n_after`` of one must equal ``n_before`` of the next.
        Parallel planes use the 1-D invariant solve; other planes a ray-distance search.
    """

    def __init__(self, camera, interfaces: Sequence[FlatInterface]):
        check_camera(camera)
        ifaces = list(interfaces)
        if not ifaces or not all(isinstance(i, FlatInterface) for i in ifaces):
            raise InputError(
                "interfaces must be a non-empty sequence of FlatInterface (see flat_layers)"
            )
        for a, b in zip(ifaces[:-1], ifaces[1:], strict=True):
            if abs(a.n_after - b.n_before) > 1e-12:
                raise InputError(
                    f"consecutive interfaces disagree on the index between them ({a.n_after} vs "
                    f"{b.n_before}); n_after of one interface must equal n_before of the next"
                )
        self.camera = camera
        self.interfaces = tuple(ifaces)
        self.mirrored = bool(getattr(camera, "mirrored", False))
        self.image_size = tuple(int(v) for v in camera.image_size)
        c = self.center
        n = ifaces[0].plane.unit_normal
        if (ifaces[0].plane.point - c) @ n < 0:
            n = -n
        self.parallel = all(abs(abs(i.plane.unit_normal @ n) - 1.0) < 1e-12 for i in ifaces)
        self.normal = n
        dist = np.array([(i.plane.point - c) @ n for i in ifaces])
        if self.parallel and not (dist[0] > 0 and np.all(np.diff(dist) > 0)):
            raise InputError(
                "the interfaces must lie in front of the camera at increasing distance along "
                f"their normal; got distances {dist.tolist()} mm"
            )
        self.distances_mm = dist
        self.indices = np.array([ifaces[0].n_before] + [i.n_after for i in ifaces])

    @property
    def center(self) -> np.ndarray:
        return np.asarray(self.camera.center, dtype=np.float64).reshape(3)

    def rays(self, xy_px) -> RayBundle:
        """(N, 2) px -> rays in the last medium (origin on the last interface), world frame."""
        return trace_interfaces(camera_rays(self.camera, xy_px), self.interfaces)

    def air_directions(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """Unit directions leaving the camera centre whose refracted path reaches each point.

        Points inside an intermediate layer are reached through the planes before them. Returns
        ``(directions (N, 3), valid (N,))``; invalid where the point is not in front of the first
        interface's side of the camera, or the solve fails.
        """
        pts = as_points(points_in_world, 3, "points_in_world")
        if not self.parallel:
            return self._air_directions_search(pts)
        n = self.normal
        rel = pts - self.center
        delta = rel @ n
        lateral = rel - delta[:, None] * n
        rho = np.linalg.norm(lateral, axis=1)
        e = np.where(rho[:, None] > 0, lateral / np.where(rho > 0, rho, 1.0)[:, None], 0.0)
        bounds = np.concatenate([[0.0], self.distances_mm, [np.inf]])
        heights = np.clip(
            np.minimum(delta[:, None], bounds[None, 1:]) - bounds[None, :-1], 0.0, None
        )
        s, ok = solve_invariant(heights, self.indices, rho, return_converged=True)
        n0 = self.indices[0]
        ok &= np.isfinite(delta) & (delta > 0) & np.isfinite(s)
        s = np.where(ok, s, 0.0)
        d = (np.sqrt(n0 * n0 - s * s)[:, None] * n + s[:, None] * e) / n0
        d[~ok] = np.nan
        return d, ok

    def _air_directions_search(self, pts):
        """Non-parallel planes: damped Gauss–Newton on the air direction, minimising the distance
        from the point to the traced ray (the point must lie beyond the last plane)."""
        c = self.center
        last = self.interfaces[-1].plane
        side = np.sign((last.point - c) @ last.unit_normal)
        ok = last.signed_distance(pts) * side > 0
        d0 = unit_rows(pts - c)
        helper = np.where(np.abs(d0[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        u = unit_rows(np.cross(d0, helper))
        w = np.cross(d0, u)
        ab = np.zeros((len(pts), 2))

        def residual(idx, ab_):
            d = unit_rows(d0[idx] + ab_[:, :1] * u[idx] + ab_[:, 1:] * w[idx])
            out = trace_interfaces(
                RayBundle.trusted(np.broadcast_to(c, d.shape), d, np.ones(len(d), bool)),
                self.interfaces,
            )
            rel = pts[idx] - out.origins
            perp = rel - np.einsum("ij,ij->i", rel, out.directions)[:, None] * out.directions
            return np.where(out.valid[:, None], perp, np.nan)

        idx = np.flatnonzero(ok)
        res = residual(idx, ab[idx])
        cost = np.full(len(pts), np.inf)
        cost[idx] = np.sum(res * res, axis=1)
        all_res = np.full((len(pts), 3), np.nan)
        all_res[idx] = res
        lam = np.full(len(pts), 1e-8)
        for _ in range(60):
            idx = idx[np.isfinite(cost[idx]) & (cost[idx] > 1e-26) & (lam[idx] < 1e8)]
            if idx.size == 0:
                break
            r0, a0 = all_res[idx], ab[idx]
            eps = 1e-8
            j1 = (residual(idx, a0 + [eps, 0.0]) - r0) / eps
            j2 = (residual(idx, a0 + [0.0, eps]) - r0) / eps
            a11, a12, a22 = (np.einsum("ij,ij->i", x, y) for x, y in ((j1, j1), (j1, j2), (j2, j2)))
            g1, g2 = np.einsum("ij,ij->i", j1, r0), np.einsum("ij,ij->i", j2, r0)
            a11d, a22d = a11 * (1 + lam[idx]), a22 * (1 + lam[idx])
            det = a11d * a22d - a12 * a12
            with np.errstate(divide="ignore", invalid="ignore"):
                step = -np.column_stack([a22d * g1 - a12 * g2, a11d * g2 - a12 * g1]) / det[:, None]
            r_new = residual(idx, a0 + step)
            c_new = np.sum(r_new * r_new, axis=1)
            acc = np.isfinite(c_new) & (c_new < cost[idx])
            take = idx[acc]
            ab[take], all_res[take], cost[take] = a0[acc] + step[acc], r_new[acc], c_new[acc]
            lam[idx] = np.where(acc, lam[idx] * 0.1, lam[idx] * 10.0)
        ok &= np.sqrt(cost) < 1e-9
        d = unit_rows(d0 + ab[:, :1] * u + ab[:, 1:] * w)
        d[~ok] = np.nan
        return d, ok

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) mm -> ``(xy_px (N, 2), valid (N,))``.

        Parallel planes: the 1-D invariant solve. Otherwise a damped Gauss–Newton search for the air
        direction whose traced ray passes through the point (ray distance < 1e-9 mm).
        """
        d, ok = self.air_directions(points_in_world)
        return project_directions(self.camera, d, ok)

    def __repr__(self) -> str:
        return (
            f"LayeredView({self.camera!r}, distances_mm={self.distances_mm.tolist()}, "
            f"indices={self.indices.tolist()})"
        )
