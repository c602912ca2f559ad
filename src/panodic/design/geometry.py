"""Closed-form geometry of n pinhole cameras evenly spaced around a cylinder (METHODS §2).

Model: each camera is a pinhole on a circle of radius ``D`` (the working distance, pinhole to
cylinder axis) around the cylinder axis and aims at the axis; the baseline between neighbouring
cameras is perpendicular to the axis. A surface point at azimuth ``psi`` (measured from the camera
direction) is visible when ``cos(psi) >= r / D``, so one camera sees ``2 * acos(r / D)`` of the
surface and two cameras ``theta`` apart share ``Phi = 2 * acos(r / D) - theta``.

All angles are in radians, lengths in mm, image widths in px. Every function is vectorised over
the working distance.
"""

from __future__ import annotations

import numpy as np

from panodic.errors import InputError


def _distance(distance_mm, radius_mm: float) -> np.ndarray:
    d = np.asarray(distance_mm, dtype=np.float64)
    if np.any(~np.isfinite(d)) or np.any(d <= radius_mm):
        raise InputError(
            f"working distance must be larger than the cylinder radius {radius_mm:g} mm "
            f"(the pinhole would be inside the cylinder); got {np.min(d):g} mm"
        )
    return d


def visible_half_angle(distance_mm, radius_mm: float) -> np.ndarray:
    """Half-width ``alpha = acos(r / D)`` of the sector one camera sees, rad.

    Parameters
    ----------
    distance_mm : float or (K,) array, mm
        Working distance ``D`` from the pinhole to the cylinder axis; must exceed ``radius_mm``.
    radius_mm : float, mm
        Cylinder radius ``r``.
    """
    d = _distance(distance_mm, radius_mm)
    return np.arccos(radius_mm / d)


def common_roi_angle(distance_mm, radius_mm: float, stereo_angle_rad: float) -> np.ndarray:
    """Common sector ``Phi = max(0, 2 acos(r/D) - theta)`` of two cameras ``theta`` apart, rad."""
    phi = 2.0 * visible_half_angle(distance_mm, radius_mm) - stereo_angle_rad
    return np.maximum(phi, 0.0)


def sector_image_x(psi_rad, distance_mm, radius_mm: float, focal_mm, pixel_mm: float) -> np.ndarray:
    """Image abscissa ``x(psi) = (f/p) r sin(psi) / (D - r cos(psi))`` of the point at ``psi``, px.

    ``x`` is measured from the principal point (the image of the axis), positive towards ``+psi``.
    """
    d = _distance(distance_mm, radius_mm)
    psi = np.asarray(psi_rad, dtype=np.float64)
    return (
        (np.asarray(focal_mm) / pixel_mm) * radius_mm * np.sin(psi) / (d - radius_mm * np.cos(psi))
    )


def common_roi_width_px(
    distance_mm, radius_mm: float, stereo_angle_rad: float, focal_mm, pixel_mm: float
) -> np.ndarray:
    """Width in one camera's image of the sector common to it and its neighbour, px.

    The common sector spans ``psi in [theta - alpha, alpha]`` of camera 1 (camera 2 at ``+theta``),
    so the width is ``x(alpha) - x(theta - alpha)``; 0 where the cameras share nothing.
    """
    alpha = visible_half_angle(distance_mm, radius_mm)
    x_hi = sector_image_x(alpha, distance_mm, radius_mm, focal_mm, pixel_mm)
    x_lo = sector_image_x(stereo_angle_rad - alpha, distance_mm, radius_mm, focal_mm, pixel_mm)
    return np.where(2.0 * alpha > stereo_angle_rad, x_hi - x_lo, 0.0)


def silhouette_width_px(distance_mm, radius_mm: float, focal_mm, pixel_mm: float) -> np.ndarray:
    """Width of the cylinder's image, ``h = 2 f r / sqrt(D^2 - r^2) / p``, px."""
    d = _distance(distance_mm, radius_mm)
    return 2.0 * np.asarray(focal_mm) * radius_mm / np.sqrt(d * d - radius_mm**2) / pixel_mm


def min_distance_for_bodies(n_cameras, body_width_mm: float, front_offset_mm: float = 0.0):
    """Smallest working distance at which ``n`` bodies of width ``w`` fit around the axis, mm.

    The bodies point radially, with their front faces at radius ``D - d_front``; neighbouring fronts
    touch when ``(w/2) / tan(pi/n) = D - d_front`` (METHODS §2 item 5, a proposal: the paper
    gives no body model).
    """
    n = np.asarray(n_cameras, dtype=np.float64)
    if np.any(n < 2):
        raise InputError(f"the number of cameras must be at least 2; got {n_cameras!r}")
    # n = 2: tan(pi/2) is huge, so D_min = d_front (two opposite cameras never collide)
    return front_offset_mm + (0.5 * body_width_mm) / np.tan(np.pi / n)


def min_distance_for_roi(radius_mm: float, stereo_angle_rad: float, required_rad: float) -> float:
    """Smallest ``D`` with ``Phi(D, theta) >= required``: ``r / cos((required + theta) / 2)``, mm.

    Returns ``inf`` when the requirement cannot be met at any distance (``required + theta >= pi``,
    since one camera never sees 180 degrees or more).
    """
    half = 0.5 * (required_rad + stereo_angle_rad)
    if half >= 0.5 * np.pi:
        return float("inf")
    return float(radius_mm / np.cos(max(half, 0.0)))


def depth_required_mm(distance_mm, radius_mm: float) -> np.ndarray:
    """Depth range of the visible half-cylinder along the optical axis, ``r (1 - r/D)``, mm.

    It runs from the front point at ``D - r`` to the tangent lines at ``D - r^2/D``.
    """
    d = _distance(distance_mm, radius_mm)
    return radius_mm * (1.0 - radius_mm / d)
