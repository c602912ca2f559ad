"""What a described rig sees of its sample: each view's arc of sample angles, the common ROI of
neighbouring views (the paper's Fig. 2), each camera's place and scale (``panodic rig check``).

The sample is the nominal cylinder of the description (``rig.sample_radius_mm`` about the world
z axis, over ``rig.sample_z_range_mm``), sampled every ``step_deg`` of azimuth at a few heights.
A view sees a surface point when the point projects into the image through the view (refraction,
mirror and all) and the view's ray arrives at the surface from outside (the ray meets the outward
normal at less than 90°: Fig. 2's geometric visibility, grazing included). An azimuth belongs to
a view's arc when every sampled height there is seen (the whole measured length). Two views'
common ROI is the arc both see; a point is measured in 3-D where at least two views see it.

Only the views a rig measures the sample in count (``rig.measuring_views()`` where the rig has
it: the conical rig's mirror views, not its direct views of the dot band).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panodic.errors import InputError

__all__ = ["ViewCoverage", "CameraPlace", "CommonRoi", "RigCoverage", "rig_coverage",
           "measuring_views", "coverage_to_dict", "format_coverage"]

#: Pixels from the image border within which the sample's image counts as cut by it.
_BORDER_PX = 2.0


@dataclass(frozen=True, eq=False)
class ViewCoverage:
    """One view's share of the sample.

    seen : (A,) bool, azimuth bins where every sampled height is seen
    seen_any : (A,) bool, bins where some height is seen
    incidence_deg : (A,) mean angle between the ray and the surface normal (NaN: not seen)
    mm_per_px : sample-surface size of one pixel at the arc's centre (along the axis), mm
    image_box_px : (x0, y0, x1, y1) of the seen sample points in the image (NaN: none)
    cut_by_border : the sample's image reaches the image border
    """

    name: str
    camera: str
    seen: np.ndarray
    seen_any: np.ndarray
    incidence_deg: np.ndarray
    mm_per_px: float
    image_box_px: tuple
    image_size: tuple
    cut_by_border: bool

    @property
    def arc_deg(self) -> float:
        return float(self.seen.mean() * 360.0)

    def arc_range_deg(self) -> tuple[float, float]:
        """(start, end) azimuth of the longest run of seen bins, degrees in [0, 360)."""
        return _longest_run(self.seen)

    @property
    def centre_deg(self) -> float:
        a, b = self.arc_range_deg()
        if not math.isfinite(a):
            return float("nan")
        return (a + ((b - a) % 360.0) / 2.0) % 360.0


@dataclass(frozen=True)
class CameraPlace:
    """Where a camera is against the sample axis (world z through the origin)."""

    name: str
    position_mm: tuple
    known: bool  # False: "unknown" in the description, assumed at the rig's default place
    distance_mm: float  # from the sample axis
    azimuth_deg: float
    aim_miss_mm: float  # closest distance of the optical axis to the sample axis
    aim_height_mm: float  # height of that closest approach
    focal_length_mm: float
    pixel_pitch_mm: float
    image_size: tuple

    @property
    def sensor_mm(self) -> tuple[float, float]:
        return (self.image_size[0] * self.pixel_pitch_mm, self.image_size[1] * self.pixel_pitch_mm)


@dataclass(frozen=True)
class CommonRoi:
    """The sample arc two neighbouring views both see over the whole measured length.

    views : (i, j) indices into :attr:`RigCoverage.views`
    deg : its angle about the sample axis, degrees (0: none)
    width_px : its width in each view's image at the sample's mid-height (the horizontal size
        of the paper's Fig. 3 (a)), px (NaN: none)
    """

    views: tuple[int, int]
    deg: float
    width_px: tuple[float, float]


@dataclass(frozen=True, eq=False)
class RigCoverage:
    """The whole check: cameras, views, the common ROI of neighbouring views, problems."""

    azimuth_deg: np.ndarray  # (A,) bin centres
    radius_mm: float
    z_range_mm: tuple
    cameras: tuple
    views: tuple
    neighbours: tuple  # CommonRoi of each pair of neighbouring views, in ring order

    @property
    def multi_view_deg(self) -> float:
        """Sample angle seen (whole length) by at least two views: measured in 3-D."""
        count = np.sum([v.seen for v in self.views], axis=0)
        return float(np.mean(count >= 2) * 360.0)

    def problems(self) -> list[str]:
        """What would stop a calibration or a measurement, in words naming the keys."""
        out = []
        for c in self.cameras:
            if not c.known:
                out.append(f"rig.cameras.{c.name}.position_mm is unknown: assumed at "
                           f"({', '.join(f'{v:.1f}' for v in c.position_mm)}) mm, the rig's "
                           "default place (the calibration starts there)")
        for v in self.views:
            if not v.seen_any.any():
                out.append(f"{v.name} does not see the sample: check rig.cameras.{v.camera}."
                           "position_mm / aim_mm, the lens (rig.lens) and rig.sample_*")
            elif v.cut_by_border:
                out.append(f"{v.name}: the sample's image reaches the image border (part of "
                           "the measured length is outside the image): check the aim and the "
                           "focal length, or shorten rig.sample_z_range_mm")
        for roi in self.neighbours:
            (i, j), deg = roi.views, roi.deg
            if deg <= 0 and self.views[i].seen_any.any() and self.views[j].seen_any.any():
                out.append(f"{self.views[i].name} and {self.views[j].name} share no sample angle "
                           "(no common ROI): the ring of views has a gap there")
        gap = 360.0 - self.multi_view_deg
        if gap > 0.5 and len(self.views) >= 2:
            out.append(f"{gap:.0f} deg of the sample's circumference is seen by fewer than two "
                       "views (no 3-D points there)")
        return out


def _longest_run(mask) -> tuple[float, float]:
    """(start, end) degrees of the longest circular run of True in ``mask`` (bins of 360/A)."""
    m = np.asarray(mask, bool)
    n = len(m)
    if not m.any():
        return (float("nan"), float("nan"))
    if m.all():
        return (0.0, 360.0)
    step = 360.0 / n
    start = int(np.flatnonzero(~m)[0])
    best, cur, best_end = 0, 0, 0
    for k in range(1, n + 1):  # walk once around, from a bin that is not seen
        i = (start + k) % n
        cur = cur + 1 if m[i] else 0
        if cur > best:
            best, best_end = cur, i
    first = (best_end - best + 1) % n
    return (first * step, ((best_end + 1) * step) % 360.0)


def measuring_views(rig) -> list[tuple]:
    """Per camera, the views the rig measures the sample in."""
    fn = getattr(rig, "measuring_views", None)
    return list(fn() if fn is not None else rig.views())


def _view_name(camera: str, view, j: int, n: int) -> str:
    if n == 1:
        return camera
    face = getattr(view, "face", None)
    return f"{camera} ({face} face)" if face else f"{camera} view {j + 1}"


def _axis_miss(camera) -> tuple[float, float]:
    """(distance, height) of the closest approach of the optical axis to the world z axis."""
    c = np.asarray(camera.center, float)
    d = np.asarray(camera.R, float)[2]
    ez = np.array([0.0, 0.0, 1.0])
    n = np.cross(d, ez)
    if np.linalg.norm(n) < 1e-12:  # looking along the axis
        return float(math.hypot(c[0], c[1])), float("nan")
    miss = abs(float(c @ n)) / float(np.linalg.norm(n))
    # point on the optical axis closest to the z axis: minimise |(c + s d)_xy|
    dxy = d[:2]
    s = -float(c[:2] @ dxy) / float(dxy @ dxy) if dxy @ dxy > 0 else 0.0
    return miss, float(c[2] + s * d[2])


def _lenses(rig) -> list:
    if getattr(rig, "placements", ()):
        return [p.lens for p in rig.placements]
    return [rig.lens] * rig.n_cameras


def rig_coverage(rig, names, radius_mm: float, z_range_mm, *, step_deg: float = 1.0,
                 n_heights: int = 5) -> RigCoverage:
    """The coverage of the nominal sample by ``rig``'s views (see the module docstring).

    Parameters
    ----------
    rig : a rig geometry (:mod:`panodic.rigs`), cameras in the order of ``names``
    names : camera names (images.cameras)
    radius_mm, z_range_mm : the nominal sample (radius about world z; [low, high])
    """
    r = float(radius_mm)
    z0, z1 = (float(v) for v in z_range_mm)
    if not r > 0 or not z1 > z0:
        raise InputError("the coverage needs the sample: rig.sample_radius_mm > 0 and "
                         "rig.sample_z_range_mm = [low, high]")
    n_az = int(round(360.0 / step_deg))
    az = (np.arange(n_az) + 0.5) * 360.0 / n_az
    psi = np.radians(az)
    heights = np.linspace(z0, z1, max(2, int(n_heights)))
    normals = np.column_stack([np.cos(psi), np.sin(psi), np.zeros(n_az)])
    pts = np.vstack([np.column_stack([r * normals[:, :2], np.full(n_az, h)]) for h in heights])
    nrm = np.tile(normals, (len(heights), 1))
    cams = getattr(rig, "virtual_cameras", rig.cameras)()  # unfolded where a mirror folds
    places = []
    for name, cam, lens, k in zip(names, cams, _lenses(rig), range(len(cams)), strict=True):
        c = np.asarray(cam.center, float)
        miss, height = _axis_miss(cam)
        known = rig.placements[k].known if getattr(rig, "placements", ()) else True
        places.append(CameraPlace(name, tuple(float(v) for v in c), known,
                                  float(math.hypot(c[0], c[1])),
                                  float(math.degrees(math.atan2(c[1], c[0])) % 360.0), miss,
                                  height, float(lens.focal_length_mm),
                                  float(lens.pixel_pitch_mm), tuple(cam.image_size)))
    views, optics = [], []
    for name, vs in zip(names, measuring_views(rig), strict=True):
        for j, view in enumerate(vs):
            views.append(_view_coverage(_view_name(name, view, j, len(vs)), name, view, pts, nrm,
                                        n_az, len(heights)))
            optics.append(view)
    order = sorted(range(len(views)), key=lambda i: (views[i].centre_deg
                                                      if views[i].seen.any() else 1e9))
    neighbours = []
    if len(order) >= 2:
        ring = order + [order[0]] if len(order) > 2 else order
        middle = np.column_stack([r * normals[:, :2], np.full(n_az, 0.5 * (z0 + z1))])
        for a, b in zip(ring[:-1], ring[1:], strict=True):
            both = views[a].seen & views[b].seen
            widths = tuple(_width_px(optics[k], middle[both]) for k in (a, b))
            neighbours.append(CommonRoi((a, b), float(both.mean() * 360.0), widths))
    return RigCoverage(az, r, (z0, z1), tuple(places), tuple(views), tuple(neighbours))


def _width_px(view, pts) -> float:
    """Horizontal extent of the images of ``pts`` (seen points) in ``view``, px (NaN: none)."""
    if not len(pts):
        return float("nan")
    xy, ok = view.project(pts)
    x = np.asarray(xy, float)[np.asarray(ok, bool), 0]
    x = x[np.isfinite(x)]
    return float(x.max() - x.min()) if len(x) else float("nan")


def _view_coverage(name, camera, view, pts, normals, n_az, n_h) -> ViewCoverage:
    xy, ok = view.project(pts)
    w, h = view.image_size
    xy = np.asarray(xy, float)
    fin = ok & np.all(np.isfinite(xy), axis=1)
    inside = fin & (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
    cos_in = np.full(len(pts), np.nan)
    if inside.any():
        rays = view.rays(xy[inside])
        d = np.asarray(rays.directions, float)
        c = -np.einsum("ij,ij->i", d, normals[inside])
        c[~rays.valid] = np.nan
        cos_in[inside] = c
    seen = inside & (np.nan_to_num(cos_in, nan=-1.0) > 0)
    grid = seen.reshape(n_h, n_az)
    inc = np.degrees(np.arccos(np.clip(np.where(seen, cos_in, np.nan), -1, 1))).reshape(n_h, n_az)
    counts = grid.sum(axis=0)
    incidence = np.where(counts > 0, np.nansum(np.where(grid, inc, 0.0), axis=0)
                         / np.maximum(counts, 1), np.nan)
    box = (float("nan"),) * 4
    cut = False
    if seen.any():
        s = xy[seen]
        box = (float(s[:, 0].min()), float(s[:, 1].min()), float(s[:, 0].max()),
               float(s[:, 1].max()))
        cut = bool(box[0] < _BORDER_PX or box[1] < _BORDER_PX or box[2] > w - 1 - _BORDER_PX
                   or box[3] > h - 1 - _BORDER_PX)
    mm_px = _axial_scale(view, pts, grid, n_az, n_h)
    return ViewCoverage(name, camera, grid.all(axis=0), grid.any(axis=0), incidence, mm_px, box,
                        (w, h), cut)


def _axial_scale(view, pts, grid, n_az, n_h) -> float:
    """mm per pixel along the sample axis at the middle of the view's arc (its longest run of
    seen azimuths, across 0° where it wraps)."""
    seen = grid.all(axis=0)
    if not seen.any():
        return float("nan")
    a, b = _longest_run(seen)
    centre = 180.0 if seen.all() else a + ((b - a) % 360.0) / 2.0
    k = int(centre / (360.0 / n_az)) % n_az
    mid = n_h // 2
    p = pts[mid * n_az + k]
    q = p + np.array([0.0, 0.0, 0.5])
    xy, ok = view.project(np.vstack([p, q]))
    if not ok.all():
        return float("nan")
    px = float(np.linalg.norm(np.asarray(xy)[1] - np.asarray(xy)[0]))
    return 0.5 / px if px > 0 else float("nan")


def _num(v, fmt=".2f"):
    return "-" if v is None or not np.isfinite(v) else format(v, fmt)


def coverage_to_dict(cov: RigCoverage) -> dict:
    """JSON-able figures of a coverage (mm, px, degrees)."""
    def fin(v):
        return None if v is None or not np.isfinite(v) else float(v)

    return {
        "sample": {"radius_mm": cov.radius_mm, "z_range_mm": list(cov.z_range_mm)},
        "cameras": [{"name": c.name, "position_mm": list(c.position_mm), "known": c.known,
                     "distance_from_axis_mm": c.distance_mm, "azimuth_deg": c.azimuth_deg,
                     "aim_miss_mm": c.aim_miss_mm, "aim_height_mm": fin(c.aim_height_mm),
                     "focal_length_mm": c.focal_length_mm, "pixel_pitch_mm": c.pixel_pitch_mm,
                     "image_size_px": list(c.image_size),
                     "sensor_mm": list(c.sensor_mm)} for c in cov.cameras],
        "views": [{"name": v.name, "camera": v.camera, "arc_deg": v.arc_deg,
                   "arc_range_deg": [fin(x) for x in v.arc_range_deg()],
                   "mean_incidence_deg": fin(np.nanmean(v.incidence_deg)) if v.seen.any()
                   else None, "mm_per_px": fin(v.mm_per_px),
                   "image_box_px": [fin(x) for x in v.image_box_px],
                   "cut_by_border": v.cut_by_border} for v in cov.views],
        "common_roi": [{"views": [cov.views[c.views[0]].name, cov.views[c.views[1]].name],
                        "deg": c.deg, "width_px": [fin(w) for w in c.width_px]}
                       for c in cov.neighbours],
        "multi_view_deg": cov.multi_view_deg,
        "problems": cov.problems(),
    }


def format_coverage(cov: RigCoverage, header: list[str]) -> str:
    """The printed figures of ``panodic rig check`` (``header``: the rig's own lines)."""
    z0, z1 = cov.z_range_mm
    lines = list(header)
    lines.append(f"sample: radius {cov.radius_mm:.3f} mm, z {z0:.2f} .. {z1:.2f} mm "
                 f"({z1 - z0:.2f} mm measured)")
    lines.append(f"{'camera':<10}{'position x, y, z (mm)':<28}{'from axis':>10}{'azimuth':>9}"
                 f"{'aim miss':>10}{'f (mm)':>8}  {'sensor (mm)':<14}{'image (px)':<12}")
    for c in cov.cameras:
        pos = ", ".join(f"{v:.2f}" for v in c.position_mm) + ("" if c.known else " (assumed)")
        s = c.sensor_mm
        lines.append(f"{c.name:<10}{pos:<28}{c.distance_mm:>10.2f}{c.azimuth_deg:>9.1f}"
                     f"{c.aim_miss_mm:>10.2f}{c.focal_length_mm:>8.2f}  "
                     f"{f'{s[0]:.2f} x {s[1]:.2f}':<14}"
                     f"{f'{c.image_size[0]} x {c.image_size[1]}':<12}")
    lines.append(f"{'view':<18}{'sees (deg)':>11}  {'from -> to (deg)':<17}{'incidence':>10}"
                 f"{'mm/px':>8}  sample in the image (px)")
    for v in cov.views:
        a, b = v.arc_range_deg()
        rng = "-" if not np.isfinite(a) else f"{a:.0f} -> {b:.0f}"
        inc = np.nanmean(v.incidence_deg) if v.seen.any() else np.nan
        box = v.image_box_px
        where = ("-" if not np.isfinite(box[0]) else
                 f"x {box[0]:.0f}..{box[2]:.0f}, y {box[1]:.0f}..{box[3]:.0f} of "
                 f"{v.image_size[0]} x {v.image_size[1]}")
        lines.append(f"{v.name:<18}{v.arc_deg:>11.0f}  {rng:<17}{_num(inc, '.0f'):>10}"
                     f"{_num(v.mm_per_px, '.4f'):>8}  {where}")
    if cov.neighbours:
        lines.append("common ROI of neighbouring views (paper Fig. 2):")
        for c in cov.neighbours:
            (i, j), (wi, wj) = c.views, c.width_px
            lines.append(f"  {cov.views[i].name} & {cov.views[j].name}: {c.deg:.0f} deg, "
                         f"{_num(wi, '.0f')} / {_num(wj, '.0f')} px wide")
    lines.append(f"seen by at least two views (3-D): {cov.multi_view_deg:.0f} of 360 deg")
    problems = cov.problems()
    lines.append("problems: none" if not problems else "problems:")
    lines += [f"  - {p}" for p in problems]
    return "\n".join(lines)
