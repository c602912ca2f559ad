"""Shared pieces of the rig definitions: lens/sensor parameters, camera construction, checks."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from panodic._util import require_positive
from panodic.camera import Camera, intrinsic_matrix
from panodic.errors import InputError
from panodic.optics.surfaces import Plane


@dataclass(frozen=True)
class Lens:
    """Lens + sensor of one camera (defaults: the paper's Sony IMX179 sensor).

    ``dist`` is OpenCV's (k1, k2, p1, p2, k3); ``f_number`` is used for the depth of field.
    """

    focal_length_mm: float = 8.0
    pixel_pitch_mm: float = 0.0014
    image_size: tuple[int, int] = (3264, 2448)
    dist: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    f_number: float = 8.0

    def __post_init__(self):
        require_positive(self.focal_length_mm, "focal_length_mm")
        require_positive(self.pixel_pitch_mm, "pixel_pitch_mm")
        require_positive(self.f_number, "f_number")
        if len(self.image_size) != 2 or min(int(v) for v in self.image_size) < 8:
            raise InputError(
                f"image_size must be (width_px, height_px) >= 8; got {self.image_size}")

    @property
    def f_px(self) -> float:
        return self.focal_length_mm / self.pixel_pitch_mm

    def K(self) -> np.ndarray:
        w, h = self.image_size
        return intrinsic_matrix(self.f_px, self.f_px, 0.5 * (w - 1), 0.5 * (h - 1))

    def scaled(self, factor: float) -> Lens:
        """Same field of view with ``factor`` times the pixels per side (pitch / factor)."""
        f = require_positive(factor, "factor")
        w, h = self.image_size
        size = (max(8, int(round(w * f))), max(8, int(round(h * f))))
        return Lens(self.focal_length_mm, self.pixel_pitch_mm * w / size[0], size, self.dist,
                    self.f_number)

    def to_dict(self) -> dict:
        return {"focal_length_mm": self.focal_length_mm, "pixel_pitch_mm": self.pixel_pitch_mm,
                "image_size": list(self.image_size), "dist": list(self.dist),
                "f_number": self.f_number}


def lens_from_dict(d: dict) -> Lens:
    return Lens(float(d["focal_length_mm"]), float(d["pixel_pitch_mm"]),
                tuple(int(v) for v in d["image_size"]), tuple(float(v) for v in d["dist"]),
                float(d.get("f_number", 8.0)))


def rig_fields_from_dict(cls, d: dict) -> dict:
    """Constructor arguments of rig dataclass ``cls`` from its ``to_dict`` output."""
    import dataclasses

    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(d) - names - {"kind", "cameras", "virtual_cameras", "image_flipped_x", "lens"}
    if unknown:
        raise InputError(f"unknown {cls.__name__} keys {sorted(unknown)}")
    kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items() if k in names}
    if "lens" in d:
        kw["lens"] = lens_from_dict(d["lens"])
    if d.get("placements"):
        kw["placements"] = placements_from_list(d["placements"])
    return kw


@dataclass(frozen=True)
class CameraPlacement:
    """One camera as a lab describes it: its lens and sensor, and where it is (world frame, mm).

    position_mm : (x, y, z) nominal centre of projection, or None (unknown: the rig's default
        place for this camera, :meth:`camera`'s ``default_position``)
    aim_mm : a point on the optical axis, or None (the rig's default aim point)
    up : world direction that appears upward in the image
    mirrored : the image is seen through an odd number of plane mirrors (flipped left-right)
    """

    name: str
    lens: Lens
    position_mm: tuple[float, float, float] | None = None
    aim_mm: tuple[float, float, float] | None = None
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    mirrored: bool = False

    def __post_init__(self):
        for key in ("position_mm", "aim_mm", "up"):
            v = getattr(self, key)
            if v is None:
                continue
            t = tuple(float(x) for x in np.asarray(v, float).reshape(-1))
            if len(t) != 3 or not np.all(np.isfinite(t)):
                raise InputError(f"camera {self.name!r}: {key} must be 3 finite numbers; got {v!r}")
            object.__setattr__(self, key, t)
        if isinstance(self.lens, dict):
            object.__setattr__(self, "lens", lens_from_dict(self.lens))

    @property
    def known(self) -> bool:
        """Whether the lab gave the camera's position."""
        return self.position_mm is not None

    def camera(self, default_position, default_aim) -> Camera:
        """The nominal camera (the defaults stand in for what is unknown)."""
        center = self.position_mm if self.position_mm is not None else default_position
        aim = self.aim_mm if self.aim_mm is not None else default_aim
        try:
            return look_at_camera(self.lens, center, aim, self.up, self.name)
        except InputError:
            raise InputError(f"camera {self.name!r}: its aim point {list(aim)} must differ from "
                             f"its position {list(center)} and its up direction {list(self.up)} "
                             "must not be parallel to the optical axis") from None

    def scaled(self, factor: float) -> CameraPlacement:
        return replace(self, lens=self.lens.scaled(factor))

    def to_dict(self) -> dict:
        return {"name": self.name, "lens": self.lens.to_dict(),
                "position_mm": None if self.position_mm is None else list(self.position_mm),
                "aim_mm": None if self.aim_mm is None else list(self.aim_mm),
                "up": list(self.up), "mirrored": bool(self.mirrored)}


def placements_from_list(items) -> tuple[CameraPlacement, ...]:
    """``CameraPlacement`` objects from their ``to_dict`` forms (or placements, kept)."""
    return tuple(p if isinstance(p, CameraPlacement) else CameraPlacement(**p) for p in items)


def look_at_camera(lens: Lens, center, target, up, name: str) -> Camera:
    return Camera.look_at(lens.K(), center, target, up=up, dist=np.asarray(lens.dist, float),
                          image_size=tuple(int(v) for v in lens.image_size), name=name)


def unmirror_camera(virtual: Camera, plane: Plane) -> Camera:
    """The real camera whose image seen via the flat mirror ``plane`` is ``virtual`` flipped in x.

    With the reflection M = I - 2 n n^T and F = diag(-1, 1, 1): R_real = F R_virtual M, the real
    centre is the mirror image of the virtual one, cx -> W - 1 - cx and p2 -> -p2, so that
    ``MirroredCamera(real, plane)`` traces exactly the rays of ``virtual`` with x -> W - 1 - x.
    """
    n = plane.unit_normal
    M = np.eye(3) - 2.0 * np.outer(n, n)
    F = np.diag([-1.0, 1.0, 1.0])
    R = F @ virtual.R @ M
    center = plane.mirror_points(virtual.center[None])[0]
    K = np.array(virtual.K, dtype=np.float64)
    w = virtual.image_size[0]
    K[0, 2] = (w - 1) - K[0, 2]
    K[0, 1] = -K[0, 1]
    dist = np.array(virtual.dist, dtype=np.float64)
    dist[3] = -dist[3]
    return Camera(K, dist, R, -R @ center, virtual.image_size, virtual.name)


def require_visible(views, points, camera_index: int, sample_name: str, hint: str) -> None:
    """Raise InputError when none of ``points`` projects into the image through any of ``views``."""
    for view in views:
        xy, ok = view.project(points)
        w, h = view.image_size
        inside = ok & (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
        if inside.any():
            return
    raise InputError(f"camera {camera_index + 1} cannot see the sample '{sample_name}': none "
                     f"of its points projects into the image; check {hint}")
