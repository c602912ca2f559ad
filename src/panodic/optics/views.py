"""Central views (a plain camera) and the view of another view through a flat mirror.

Every view has ``image_size``, ``rays(xy_px) -> RayBundle`` (rays travelling INTO the scene, origin
at the camera centre or at the last interface) and ``project(points_in_world) -> (xy_px, valid)``.
``camera`` may be a :class:`panodic.camera.Camera`, a DLT camera, or anything with ``center``,
``ray_directions(xy_px)``, ``project(points)`` and ``image_size``.
"""

from __future__ import annotations

import numpy as np

from panodic._util import as_points
from panodic.errors import InputError
from panodic.optics.interfaces import reflect
from panodic.optics.rays import RayBundle
from panodic.optics.surfaces import Plane

__all__ = ["CentralView", "PlanarMirrorView", "MirroredCamera", "camera_rays", "project_directions"]

_DIRECTION_SCALE_MM = 100.0  # a point this far along a direction is projected to get its pixel


def check_camera(camera) -> None:
    """Raise :class:`InputError` when ``camera`` lacks the methods a view needs."""
    missing = [
        m for m in ("center", "ray_directions", "project", "image_size") if not hasattr(camera, m)
    ]
    if missing:
        raise InputError(
            f"camera {type(camera).__name__} lacks {missing}; pass a panodic.camera.Camera or "
            "DLTCamera (or any object with center, ray_directions, project and image_size)"
        )


def camera_rays(camera, xy_px) -> RayBundle:
    """Rays from the camera centre through (N, 2) pixels (distortion removed), world frame."""
    xy = as_points(xy_px, 2, "xy_px")
    center = np.asarray(camera.center, dtype=np.float64).reshape(3)
    d = np.asarray(camera.ray_directions(xy), dtype=np.float64).reshape(-1, 3)
    origins = np.broadcast_to(center, d.shape).copy()
    valid = np.all(np.isfinite(d), axis=1)
    return RayBundle(origins, np.where(valid[:, None], d, 0.0), valid)


def project_directions(camera, directions, valid=None) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of the rays that leave the camera centre along (N, 3) unit world ``directions``.

    Returns ``(xy_px (N, 2), valid (N,))``; invalid rows are NaN.
    """
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    ok = (
        np.all(np.isfinite(d), axis=1)
        if valid is None
        else np.asarray(valid, bool) & np.all(np.isfinite(d), axis=1)
    )
    center = np.asarray(camera.center, dtype=np.float64).reshape(3)
    pts = center + _DIRECTION_SCALE_MM * np.where(ok[:, None], d, 0.0)
    xy, in_front = camera.project(pts)
    xy = np.array(xy, dtype=np.float64).reshape(-1, 2)
    ok &= np.asarray(in_front, dtype=bool) & np.all(np.isfinite(xy), axis=1)
    xy[~ok] = np.nan
    return xy, ok


class CentralView:
    """A plain (central) camera as a view: rays from the centre, projection by the camera model.

    Parameters
    ----------
    camera : Camera | DLTCamera | camera-like
    """

    def __init__(self, camera):
        check_camera(camera)
        self.camera = camera
        self.image_size = tuple(int(v) for v in camera.image_size)
        self.mirrored = bool(getattr(camera, "mirrored", False))  # True for a MirroredCamera

    @property
    def center(self) -> np.ndarray:
        return np.asarray(self.camera.center, dtype=np.float64).reshape(3)

    def rays(self, xy_px) -> RayBundle:
        """(N, 2) px -> rays from the camera centre, unit directions, world frame."""
        return camera_rays(self.camera, xy_px)

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) mm -> ``(xy_px (N, 2), valid (N,))``; valid = in front of the camera."""
        xy, valid = self.camera.project(as_points(points_in_world, 3, "points_in_world"))
        xy = np.array(xy, dtype=np.float64).reshape(-1, 2)
        valid = np.asarray(valid, dtype=bool) & np.all(np.isfinite(xy), axis=1)
        xy[~valid] = np.nan
        return xy, valid

    def __repr__(self) -> str:
        return f"CentralView({self.camera!r})"


class PlanarMirrorView:
    """``view`` seen via a flat mirror: its rays are reflected by ``plane`` into the scene.

    The mirror is the last element of the optical path (an infinite plane; restrict its extent
    with ROI masks). Reflection flips the image handedness: ``mirrored`` is the negation of the
    wrapped view's ``mirrored`` (False when it has none).

    Parameters
    ----------
    view : any view
        The view whose outgoing rays meet the mirror.
    plane : Plane
        Mirror plane (either side reflects).
    """

    def __init__(self, view, plane: Plane):
        if not isinstance(plane, Plane):
            raise InputError(f"plane must be a panodic.optics.Plane; got {type(plane).__name__}")
        if not (hasattr(view, "rays") and hasattr(view, "project")):
            if hasattr(view, "ray_directions"):
                view = CentralView(view)
            else:
                raise InputError("view must be a view (rays, project) or a camera")
        self.view = view
        self.plane = plane
        self.image_size = tuple(view.image_size)
        self.mirrored = not bool(getattr(view, "mirrored", False))

    def rays(self, xy_px) -> RayBundle:
        """(N, 2) px -> rays leaving the mirror (origin = mirror point), world frame."""
        incoming = self.view.rays(xy_px)
        _, hit, ok = self.plane.intersect(incoming)
        d = reflect(np.where(ok[:, None], incoming.directions, 1.0), self.plane.unit_normal)
        return RayBundle(np.where(ok[:, None], hit, 0.0), np.where(ok[:, None], d, 0.0), ok)

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) mm -> pixels: the wrapped view's projection of the mirror image of each point.

        Valid where the wrapped view projects the mirror image and the point lies on the same side
        of the mirror as the wrapped view's ray origins (the light reaches the reflecting side).
        """
        pts = as_points(points_in_world, 3, "points_in_world")
        xy, valid = self.view.project(self.plane.mirror_points(pts))
        if np.any(valid):
            origins = self.view.rays(np.where(valid[:, None], xy, 0.0)).origins
            same_side = self.plane.signed_distance(origins) * self.plane.signed_distance(pts) > 0
            valid = valid & same_side
        xy = np.array(xy, dtype=np.float64)
        xy[~valid] = np.nan
        return xy, valid

    def __repr__(self) -> str:
        return f"PlanarMirrorView({self.view!r}, {self.plane!r})"


class MirroredCamera:
    """The virtual central camera that a real camera becomes behind a flat (fold) mirror.

    Camera-like (``center``, ``ray_directions``, ``project``, ``image_size``), so any view that
    takes a camera accepts it, e.g. ``ConeMirrorView(MirroredCamera(cam, fold_plane), cone)`` for
    the pDIC fold mirror. ``center`` is the mirror image of the real centre; ray directions are the
    reflected directions (the segment from the virtual centre to the mirror is virtual). The image
    handedness is flipped: ``mirrored`` is True.

    Parameters
    ----------
    camera : Camera | DLTCamera | camera-like
    plane : Plane
        The mirror.
    """

    def __init__(self, camera, plane: Plane):
        check_camera(camera)
        if not isinstance(plane, Plane):
            raise InputError(f"plane must be a panodic.optics.Plane; got {type(plane).__name__}")
        self.camera = camera
        self.plane = plane
        self.image_size = tuple(int(v) for v in camera.image_size)
        self.mirrored = not bool(getattr(camera, "mirrored", False))
        self._real_center = np.asarray(camera.center, dtype=np.float64).reshape(3)
        self.center = plane.mirror_points(self._real_center[None])[0]

    def ray_directions(self, xy_px) -> np.ndarray:
        """Unit world directions (N, 3) of the reflected rays; NaN where a ray misses the mirror."""
        d = np.asarray(self.camera.ray_directions(as_points(xy_px, 2, "xy_px")), dtype=np.float64)
        toward = (d @ self.plane.unit_normal) * self.plane.signed_distance(self._real_center[None])[
            0
        ]
        r = reflect(np.where(np.isfinite(d), d, 1.0), self.plane.unit_normal)
        r[~(toward < 0) | ~np.all(np.isfinite(d), axis=1)] = np.nan
        return r

    def project(self, points_in_world) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) mm -> pixels of the real camera seeing each point via the mirror."""
        pts = as_points(points_in_world, 3, "points_in_world")
        xy, valid = self.camera.project(self.plane.mirror_points(pts))
        xy = np.array(xy, dtype=np.float64).reshape(-1, 2)
        same_side = (
            self.plane.signed_distance(pts) * self.plane.signed_distance(self._real_center[None])[0]
            > 0
        )
        valid = np.asarray(valid, dtype=bool) & same_side & np.all(np.isfinite(xy), axis=1)
        xy[~valid] = np.nan
        return xy, valid

    def __repr__(self) -> str:
        return f"MirroredCamera({self.camera!r}, {self.plane!r})"
