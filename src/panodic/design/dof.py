"""Thin-lens depth of field (METHODS §2 item 7).

Hyperfocal distance ``H = f^2 / (N c) + f``; for a lens focused at ``s`` the sharp range is
``[s (H - f) / (H + s - 2 f), s (H - f) / (H - s)]`` (far limit infinite for ``s >= H``). For
``s >> f`` the depth of field is about ``2 N c (1 + m) / m^2`` with ``m = f / (s - f)``.

Lengths in mm. ``c`` is the circle of confusion on the sensor, mm (``coc_px * pixel_mm``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panodic._util import require_positive


def hyperfocal_mm(focal_mm, f_number: float, coc_mm: float):
    """Hyperfocal distance ``H = f^2 / (N c) + f``, mm."""
    f = np.asarray(focal_mm, dtype=np.float64)
    return f * f / (f_number * coc_mm) + f


def dof_limits_mm(focus_mm, focal_mm, f_number: float, coc_mm: float):
    """Near and far limits of acceptable sharpness for a lens focused at ``focus_mm``, mm.

    Returns
    -------
    near, far : float or arrays, mm
        ``far`` is ``inf`` when the focus distance reaches the hyperfocal distance.
    """
    s = np.asarray(focus_mm, dtype=np.float64)
    f = np.asarray(focal_mm, dtype=np.float64)
    h = hyperfocal_mm(f, f_number, coc_mm)
    near = s * (h - f) / (h + s - 2.0 * f)
    with np.errstate(divide="ignore"):
        far = np.where(s < h, s * (h - f) / np.where(s < h, h - s, 1.0), np.inf)
    return near, far


@dataclass(frozen=True)
class DepthOfField:
    """Depth of field required by the visible half-cylinder versus what the lens gives.

    Attributes
    ----------
    required_mm : float
        ``r (1 - r/D)``, the depth span of the visible surface (front point to tangent lines).
    focus_mm : float
        Focus distance used: the middle of the required span.
    near_mm, far_mm : float
        Sharp range of the lens focused at ``focus_mm``.
    available_mm : float
        ``far - near`` (``inf`` beyond the hyperfocal distance).
    sufficient : bool
        True when ``[near, far]`` covers the required span.
    f_number_needed : float
        Smallest f-number whose sharp range covers the required span (same f and c).
    """

    required_mm: float
    focus_mm: float
    near_mm: float
    far_mm: float
    available_mm: float
    sufficient: bool
    f_number_needed: float


def depth_of_field(
    distance_mm: float, radius_mm: float, focal_mm: float, f_number: float, coc_mm: float
) -> DepthOfField:
    """Depth of field for a camera at ``distance_mm`` from the axis of a cylinder of ``radius_mm``.

    The visible surface spans depths ``[D - r, D - r^2/D]``; the lens is focused at its middle.
    """
    require_positive(f_number, "f-number")
    require_positive(coc_mm, "circle of confusion")
    front = distance_mm - radius_mm
    back = distance_mm - radius_mm**2 / distance_mm
    focus = 0.5 * (front + back)
    near, far = dof_limits_mm(focus, focal_mm, f_number, coc_mm)
    near, far = float(near), float(far)
    # closed form: with K = H - f = f^2 / (N c), near <= front  <=>  K <= front (s-f) / (s-front)
    # and far >= back  <=>  K <= back (s-f) / (back-s); the smallest N meets the tighter bound
    k_max = (focus - focal_mm) * min(front / (focus - front), back / (back - focus))
    needed = focal_mm**2 / (coc_mm * k_max) if k_max > 0 else float("inf")
    return DepthOfField(
        required_mm=float(back - front),
        focus_mm=float(focus),
        near_mm=near,
        far_mm=far,
        available_mm=float(far - near),
        sufficient=bool(near <= front and far >= back),
        f_number_needed=float(needed),
    )
