"""The biprism effect of a square bath corner: one camera, two virtual views (METHODS §6).

A camera on a diagonal of a square liquid bath sees the sample through two walls at once: the image
splits along the projection of the vertical corner edge. Each half is a flat-layer view
(air -> wall -> liquid) through one face. A pixel belongs to a face when its air ray enters the bath
through that face's outer rectangle, continues through the inner rectangle of the same face, and is
more than ``edge_band_px`` from the image of the outer corner edge (the acrylic edge region is
masked).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import as_points, normalize, require_positive
from panodic.errors import InputError
from panodic.optics.flat import LayeredView, flat_layers, trace_interfaces
from panodic.optics.rays import RayBundle
from panodic.optics.views import camera_rays, check_camera, project_directions

__all__ = ["SquareBath", "BiprismHalfView", "biprism_views"]


@dataclass(frozen=True, eq=False)
class SquareBath:
    """A square liquid bath with its axis along world z.

    Attributes
    ----------
    center : (3,) mm
        A point on the bath axis (the middle of the square; heights are measured from it).
    inner_half_width_mm : float
        Half the inner side length (liquid region ``|x - cx|, |y - cy| < inner_half_width_mm``).
    wall_thickness_mm : float
    n_wall, n_liquid, n_air : float
        Refractive indices (acrylic ~1.49, water ~1.333, air 1.0).
    height_range_mm : (low, high)
        Extent of the walls along z relative to ``center[2]``.
    """

    center: np.ndarray
    inner_half_width_mm: float
    wall_thickness_mm: float
    n_wall: float = 1.49
    n_liquid: float = 1.333
    n_air: float = 1.0
    height_range_mm: tuple[float, float] = (-50.0, 50.0)

    def __post_init__(self):
        c = np.asarray(self.center, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError(
                f"SquareBath center must be 3 finite numbers (mm); got {self.center!r}"
            )
        object.__setattr__(self, "center", c)
        for name in ("inner_half_width_mm", "wall_thickness_mm", "n_wall", "n_liquid", "n_air"):
            object.__setattr__(self, name, require_positive(getattr(self, name), name))
        lo, hi = (float(v) for v in self.height_range_mm)
        if not lo < hi:
            raise InputError(
                f"height_range_mm must be (low, high) with low < high; got {self.height_range_mm!r}"
            )
        object.__setattr__(self, "height_range_mm", (lo, hi))

    @property
    def outer_half_width_mm(self) -> float:
        return self.inner_half_width_mm + self.wall_thickness_mm

    @staticmethod
    def face_normal(face: str) -> np.ndarray:
        """Outward unit normal of face ``'+x' | '-x' | '+y' | '-y'``."""
        table = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0)}
        if face not in table:
            raise InputError(f"face must be one of {sorted(table)}; got {face!r}")
        return np.array(table[face], dtype=np.float64)

    def contains_liquid(self, points) -> np.ndarray:
        """True for (N, 3) points inside the liquid volume."""
        rel = as_points(points, 3, "points") - self.center
        w = self.inner_half_width_mm
        lo, hi = self.height_range_mm
        return (
            (np.abs(rel[:, 0]) < w) & (np.abs(rel[:, 1]) < w) & (rel[:, 2] > lo) & (rel[:, 2] < hi)
        )


class BiprismHalfView:
    """The view of ``camera`` through one face of a :class:`SquareBath` (one biprism half).

    Build it with :func:`biprism_views`. ``rays`` are the liquid rays of the pixels of this half;
    ``project`` solves the 1-D refraction through this face's wall and is invalid where the
    resulting pixel is not on this face's half (other face's side, edge band, wrong extent) or the
    point is not in the liquid.
    """

    def __init__(self, camera, bath: SquareBath, face: str, edge_band_px: float = 5.0):
        check_camera(camera)
        self.camera = camera
        self.bath = bath
        self.mirrored = bool(getattr(camera, "mirrored", False))
        self.face = face
        self.image_size = tuple(int(v) for v in camera.image_size)
        normal = bath.face_normal(face)
        self.outward_normal = normal
        self.edge_band_px = float(edge_band_px)
        if not self.edge_band_px >= 0:
            raise InputError(f"edge_band_px must be >= 0; got {edge_band_px!r}")
        outer = bath.center + bath.outer_half_width_mm * normal
        self.layered = LayeredView(
            camera,
            flat_layers(
                outer, -normal, [bath.wall_thickness_mm], [bath.n_air, bath.n_wall, bath.n_liquid]
            ),
        )
        self._tangent = np.cross([0.0, 0.0, 1.0], normal)  # along the face, horizontal
        self._edge_plane = None  # (unit normal m, sign of this face's side, band in sin units)

    @property
    def center(self) -> np.ndarray:
        return np.asarray(self.camera.center, dtype=np.float64).reshape(3)

    def _set_edge(self, plane_normal, side_sign, band_sin):
        """Mask rays within asin(band_sin) of the plane (C, corner edge) or on its other side."""
        self._edge_plane = (plane_normal, side_sign, band_sin)

    def face_mask(self, directions) -> np.ndarray:
        """True for camera rays (unit (N, 3) air directions from the centre) of this half."""
        d = np.asarray(directions, dtype=np.float64)
        ok = np.all(np.isfinite(d), axis=1)
        d = np.where(ok[:, None], d, 0.0)
        c = self.center
        bath, nrm, tan = self.bath, self.outward_normal, self._tangent
        lo, hi = bath.height_range_mm
        half_width = bath.outer_half_width_mm
        dn = d @ nrm
        ok &= dn < 0  # entering through this face
        s = ((bath.center + half_width * nrm - c) @ nrm) / np.where(dn < 0, dn, -1.0)
        hit = c + s[:, None] * d - bath.center
        ok &= (s > 0) & (np.abs(hit @ tan) <= half_width) & (hit[:, 2] >= lo) & (hit[:, 2] <= hi)
        if self._edge_plane is not None:
            m, sign, band_sin = self._edge_plane
            side = (d @ m) * sign
            ok &= side > band_sin
        return ok

    def _inner_mask(self, liquid: RayBundle) -> np.ndarray:
        """The liquid ray must leave the wall through this face's inner rectangle."""
        rel = liquid.origins - self.bath.center
        lo, hi = self.bath.height_range_mm
        w = self.bath.inner_half_width_mm
        return (
            liquid.valid
            & (np.abs(rel @ self._tangent) <= w)
            & (rel[:, 2] >= lo)
            & (rel[:, 2] <= hi)
        )

    def rays(self, xy_px) -> RayBundle:
        """(N, 2) px -> liquid rays (origin on the inner wall plane); invalid off this half."""
        air = camera_rays(self.camera, xy_px)
        mask = self.face_mask(air.directions) & air.valid
        liquid = trace_interfaces(air.with_valid(mask), self.layered.interfaces)
        return liquid.with_valid(self._inner_mask(liquid))

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) mm in the liquid -> ``(xy_px (N, 2), valid (N,))`` through this face."""
        pts = as_points(points_in_world, 3, "points_in_world")
        d, ok = self.layered.air_directions(pts)
        ok &= self.bath.contains_liquid(pts)
        ok &= self.face_mask(d)
        if np.any(ok):
            air = RayBundle(
                np.broadcast_to(self.center, d.shape), np.where(ok[:, None], d, 0.0), ok
            )
            ok &= self._inner_mask(trace_interfaces(air, self.layered.interfaces))
        return project_directions(self.camera, d, ok)

    def __repr__(self) -> str:
        return f"BiprismHalfView(face={self.face!r}, camera={self.camera!r})"


def _angular_px_scale(camera, direction, m) -> float:
    """Pixels per radian of the camera around ``direction``, measured across the plane normal m."""
    eps = 1e-5
    d2 = normalize(direction + eps * m)
    xy, ok = project_directions(camera, np.vstack([direction, d2]))
    if not np.all(ok):
        raise InputError(
            "the bath corner edge is not in front of the camera; aim the camera at the bath"
        )
    return float(np.linalg.norm(xy[1] - xy[0]) / eps)


def biprism_views(camera, bath: SquareBath, edge_band_px: float = 5.0):
    """The two virtual views of a camera that looks at a corner of ``bath``.

    Parameters
    ----------
    camera : Camera | DLTCamera | camera-like
        Placed outside the bath, near a diagonal, looking at the corner edge.
    bath : SquareBath
    edge_band_px : float
        Half-width of the masked band around the image of the outer corner edge (px).

    Returns
    -------
    (view_left, view_right) : BiprismHalfView
        The face seen in the left part of the image (smaller x) first.
    """
    check_camera(camera)
    c = np.asarray(camera.center, dtype=np.float64).reshape(3)
    rel = c - bath.center
    W = bath.outer_half_width_mm
    if max(abs(rel[0]), abs(rel[1])) <= W:
        raise InputError(
            "the camera centre must lie outside the bath (|x| or |y| beyond the outer walls)"
        )
    sx, sy = np.sign(rel[0]) or 1.0, np.sign(rel[1]) or 1.0
    faces = ("+x" if sx > 0 else "-x", "+y" if sy > 0 else "-y")
    corner = bath.center + np.array([sx * W, sy * W, 0.0])
    zmid = 0.5 * sum(bath.height_range_mm)
    edge_point = corner + np.array([0.0, 0.0, zmid])
    m = normalize(np.cross(edge_point - c, [0.0, 0.0, 1.0]))  # normal of the plane (C, edge line)
    d_edge = normalize(edge_point - c)
    band_sin = np.sin(edge_band_px / _angular_px_scale(camera, d_edge, m))
    views = []
    for face in faces:
        v = BiprismHalfView(camera, bath, face, edge_band_px)
        # rays toward the middle of this face lie on the `sign` side of the edge plane
        probe = normalize(bath.center + W * bath.face_normal(face) + np.array([0, 0, zmid]) - c)
        sign = 1.0 if probe @ m > 0 else -1.0
        v._set_edge(m, sign, band_sin)
        views.append(v)
    xs = []
    for face in faces:
        probe = bath.center + W * bath.face_normal(face) + np.array([0.0, 0.0, zmid])
        xy, _ = project_directions(camera, normalize(probe - c)[None])
        xs.append(xy[0, 0])
    if np.isfinite(xs[1]) and np.isfinite(xs[0]) and xs[1] < xs[0]:
        views.reverse()
    return views[0], views[1]
