"""Set-up design analysis: how many cameras, how far, which lens (the paper's Fig. 2b, METHODS §2).

:func:`evaluate_setup` scores one set-up (n cameras at distance D with focal length f);
:func:`analyse_design` sweeps the camera count, finds each count's feasible distance range and
recommends the set-up with the fewest cameras, then the smallest distance, whose common ROI meets
the requirement (and, when asked, whose depth of field covers the visible half-cylinder).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from panodic._util import require_positive
from panodic.design import geometry as geo
from panodic.design.dof import DepthOfField, depth_of_field
from panodic.errors import InputError


@dataclass(frozen=True)
class DesignSpec:
    """Inputs of the design analysis (mm, px, rad).

    Attributes
    ----------
    diameter_mm : float
        Cylinder (sample) diameter.
    magnification : float
        ``M = f / D`` kept constant over the sweep (the paper's simplification; 0.18 images the
        12.7 mm post over half the sensor width).
    focal_range_mm : (float, float)
        Focal lengths the lens offers; with ``M`` they bound ``D`` to ``[f_min/M, f_max/M]``.
    sensor_px : (int, int)
        Sensor (width, height), px.
    pixel_mm : float
        Pixel pitch, mm (1.4 um = 0.0014 mm).
    body_width_mm, front_offset_mm : float
        Camera body width ``w`` and pinhole-to-body-front offset ``d_front`` for
        ``D_min(n) = d_front + (w/2) / tan(pi/n)``. 107.5 mm reproduces the paper's
        D_min(5) = 74 mm.
    f_number : float
        Lens f-number ``N`` for the depth of field.
    coc_px : float
        Circle of confusion, px (2 px default, a proposal: the paper does not give it).
    required_roi_rad : float
        Common ROI each neighbouring pair must share (90 degrees default).
    camera_counts : tuple of int
        Camera counts to consider, ascending.
    require_dof : bool
        When True the recommended set-up must also have enough depth of field.
    """

    diameter_mm: float
    magnification: float = 0.18
    focal_range_mm: tuple[float, float] = (5.0, 50.0)
    sensor_px: tuple[int, int] = (3264, 2448)
    pixel_mm: float = 0.0014
    body_width_mm: float = 107.5
    front_offset_mm: float = 0.0
    f_number: float = 8.0
    coc_px: float = 2.0
    required_roi_rad: float = math.pi / 2
    camera_counts: tuple[int, ...] = (3, 4, 5, 6, 7, 8)
    require_dof: bool = False

    def __post_init__(self):
        for name, label in (
            ("diameter_mm", "diameter (mm)"),
            ("magnification", "magnification"),
            ("pixel_mm", "pixel pitch"),
            ("body_width_mm", "body width (mm)"),
            ("f_number", "f-number"),
            ("coc_px", "circle of confusion (px)"),
        ):
            require_positive(getattr(self, name), label)
        f_lo, f_hi = (require_positive(v, "focal range") for v in self.focal_range_mm)
        if f_lo > f_hi:
            raise InputError(f"focal range must be (min, max); got {self.focal_range_mm}")
        for v in self.sensor_px:
            require_positive(v, "sensor size")
        if self.front_offset_mm < 0 or not math.isfinite(self.front_offset_mm):
            raise InputError(f"body front offset must be >= 0 mm; got {self.front_offset_mm!r}")
        if not 0 <= self.required_roi_rad < math.pi:
            raise InputError(
                "required common ROI must be in [0, 180) degrees; "
                f"got {math.degrees(self.required_roi_rad):g}"
            )
        counts = tuple(int(n) for n in self.camera_counts)
        if not counts or min(counts) < 2 or list(counts) != sorted(set(counts)):
            raise InputError(
                f"camera counts must be ascending integers >= 2; got {self.camera_counts}"
            )
        object.__setattr__(self, "camera_counts", counts)

    @property
    def radius_mm(self) -> float:
        return 0.5 * self.diameter_mm

    @property
    def coc_mm(self) -> float:
        return self.coc_px * self.pixel_mm

    @property
    def distance_range_mm(self) -> tuple[float, float]:
        """Distances the focal range allows at the fixed magnification, ``[f_min/M, f_max/M]``."""
        return (
            self.focal_range_mm[0] / self.magnification,
            self.focal_range_mm[1] / self.magnification,
        )

    def silhouette_min_distance_mm(self) -> float:
        """Smallest D at which the silhouette ``2 M D r / (p sqrt(D^2 - r^2))`` fits the sensor."""
        w = float(self.sensor_px[0])
        h_inf = 2.0 * self.magnification * self.radius_mm / self.pixel_mm
        if h_inf >= w:
            return math.inf
        return self.radius_mm * w / math.sqrt(w * w - h_inf * h_inf)


@dataclass(frozen=True)
class SetupEvaluation:
    """One set-up scored: n evenly spaced cameras at distance D with focal length f.

    Angles in rad, lengths in mm, widths in px. ``feasible`` = the bodies fit, f is in the lens
    range and the silhouette fits the sensor; ``meets_required_roi`` adds the ROI requirement.
    """

    n_cameras: int
    stereo_angle_rad: float
    distance_mm: float
    focal_mm: float
    magnification: float
    visible_sector_rad: float
    common_roi_rad: float
    common_roi_px: float
    silhouette_px: float
    min_distance_bodies_mm: float
    bodies_fit: bool
    focal_in_range: bool
    silhouette_fits: bool
    covers_full_circle: bool
    meets_required_roi: bool
    dof: DepthOfField
    warnings: tuple[str, ...] = field(default=())

    @property
    def feasible(self) -> bool:
        return self.bodies_fit and self.focal_in_range and self.silhouette_fits


@dataclass(frozen=True)
class CameraCountSummary:
    """What one camera count can do over its feasible distance range (mm, rad)."""

    n_cameras: int
    stereo_angle_rad: float
    min_distance_bodies_mm: float
    feasible_range_mm: tuple[float, float] | None
    roi_at_min_distance_rad: float | None
    max_common_roi_rad: float | None
    min_distance_for_roi_mm: float
    best_distance_mm: float | None


@dataclass(frozen=True)
class DesignAnalysis:
    """Result of :func:`analyse_design`: one summary per camera count and the recommendation."""

    spec: DesignSpec
    counts: tuple[CameraCountSummary, ...]
    recommended: SetupEvaluation | None

    def summary(self, n_cameras: int) -> CameraCountSummary:
        for s in self.counts:
            if s.n_cameras == n_cameras:
                return s
        raise InputError(
            f"{n_cameras} cameras were not analysed; counts are {self.spec.camera_counts}"
        )


def evaluate_setup(
    spec: DesignSpec, n_cameras: int, distance_mm: float, focal_mm: float | None = None
) -> SetupEvaluation:
    """Score ``n_cameras`` evenly spaced at ``distance_mm`` (focal ``focal_mm``, default ``M * D``).

    Raises
    ------
    InputError
        When the distance is not beyond the cylinder surface or a value is not positive.
    """
    n = int(n_cameras)
    if n < 2:
        raise InputError(f"a common ROI needs at least 2 cameras; got {n_cameras!r}")
    d = require_positive(distance_mm, "working distance")
    r = spec.radius_mm
    if d <= r:
        raise InputError(
            f"working distance {d:g} mm is inside the cylinder (radius {r:g} mm); "
            "D is measured from the pinhole to the cylinder axis"
        )
    f = spec.magnification * d if focal_mm is None else require_positive(focal_mm, "focal length")
    theta = 2.0 * math.pi / n
    phi = float(geo.common_roi_angle(d, r, theta))
    d_min = float(geo.min_distance_for_bodies(n, spec.body_width_mm, spec.front_offset_mm))
    sil = float(geo.silhouette_width_px(d, r, f, spec.pixel_mm))
    f_lo, f_hi = spec.focal_range_mm
    checks = {
        "bodies_fit": d >= d_min - 1e-9,
        "focal_in_range": f_lo - 1e-9 <= f <= f_hi + 1e-9,
        "silhouette_fits": sil <= spec.sensor_px[0],
    }
    dof = depth_of_field(d, r, f, spec.f_number, spec.coc_mm)
    warnings = []
    if not checks["bodies_fit"]:
        warnings.append(
            f"{n} bodies of {spec.body_width_mm:g} mm do not fit at D = {d:.1f} mm "
            f"(need >= {d_min:.1f} mm)"
        )
    if not checks["focal_in_range"]:
        warnings.append(f"focal length {f:.2f} mm is outside the lens range {f_lo:g}-{f_hi:g} mm")
    if not checks["silhouette_fits"]:
        warnings.append(
            f"the silhouette ({sil:.0f} px) is wider than the sensor ({spec.sensor_px[0]} px)"
        )
    if not dof.sufficient:
        warnings.append(
            f"depth of field {dof.available_mm:.2f} mm < required {dof.required_mm:.2f} mm "
            f"at f/{spec.f_number:g} "
            f"(needs f/{dof.f_number_needed:.1f})"
        )
    return SetupEvaluation(
        n_cameras=n,
        stereo_angle_rad=theta,
        distance_mm=d,
        focal_mm=float(f),
        magnification=float(f / d),
        visible_sector_rad=float(2.0 * geo.visible_half_angle(d, r)),
        common_roi_rad=phi,
        common_roi_px=float(geo.common_roi_width_px(d, r, theta, f, spec.pixel_mm)),
        silhouette_px=sil,
        min_distance_bodies_mm=d_min,
        covers_full_circle=phi >= theta - 1e-12,
        meets_required_roi=phi >= spec.required_roi_rad - 1e-9,
        dof=dof,
        warnings=tuple(warnings),
        **checks,
    )


def _summarise(spec: DesignSpec, n: int) -> CameraCountSummary:
    r = spec.radius_mm
    theta = 2.0 * math.pi / n
    d_min = float(geo.min_distance_for_bodies(n, spec.body_width_mm, spec.front_offset_mm))
    d_lo, d_hi = spec.distance_range_mm
    lo = max(d_lo, d_min, spec.silhouette_min_distance_mm(), r * (1.0 + 1e-9))
    # every point must lie in some pair's common sector (Phi >= theta) and the requirement must hold
    need = max(spec.required_roi_rad, theta)
    d_roi = geo.min_distance_for_roi(r, theta, need)
    if lo > d_hi:
        return CameraCountSummary(n, theta, d_min, None, None, None, d_roi, None)
    best = max(lo, d_roi)
    if best <= d_hi and spec.require_dof:
        best = _first_distance_with_dof(spec, n, best, d_hi)
    return CameraCountSummary(
        n_cameras=n,
        stereo_angle_rad=theta,
        min_distance_bodies_mm=d_min,
        feasible_range_mm=(lo, d_hi),
        roi_at_min_distance_rad=float(geo.common_roi_angle(lo, r, theta)),
        max_common_roi_rad=float(geo.common_roi_angle(d_hi, r, theta)),  # Phi grows with D
        min_distance_for_roi_mm=d_roi,
        best_distance_mm=best if best is not None and best <= d_hi else None,
    )


def _first_distance_with_dof(spec: DesignSpec, n: int, lo: float, hi: float, steps: int = 400):
    for k in range(steps + 1):
        d = lo + (hi - lo) * k / steps
        if depth_of_field(
            d, spec.radius_mm, spec.magnification * d, spec.f_number, spec.coc_mm
        ).sufficient:
            return d
    return None


def analyse_design(spec: DesignSpec) -> DesignAnalysis:
    """Sweep the camera counts of ``spec`` and recommend a set-up.

    The recommendation is the fewest cameras, then the smallest distance, for which the bodies fit,
    the focal length ``M * D`` lies in the lens range, the silhouette fits the sensor, the common
    ROI of neighbouring cameras reaches ``spec.required_roi_rad`` and every surface point lies in
    some pair's common sector; with ``spec.require_dof`` also the depth of field.
    ``recommended`` is None when no count qualifies.
    """
    counts = tuple(_summarise(spec, n) for n in spec.camera_counts)
    recommended = None
    for s in counts:
        if s.best_distance_mm is not None:
            recommended = evaluate_setup(spec, s.n_cameras, s.best_distance_mm)
            break
    return DesignAnalysis(spec=spec, counts=counts, recommended=recommended)
