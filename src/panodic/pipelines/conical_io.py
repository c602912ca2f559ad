"""Inputs and outputs of the pDIC pipeline: the four cameras' images and calibration, VTK files."""

from __future__ import annotations

import pathlib

import numpy as np

from panodic.calib.cone import calibrate_cone_camera
from panodic.errors import ImageError

__all__ = ["calibrate_cameras", "load_images", "as_four_images", "write_vtk"]


def calibrate_cameras(images, rig, *, sources=None, exact: bool = False, intrinsics=None):
    """Calibrate the four cameras from their cone-dot images (sensor handedness).

    ``images``: 4 arrays or 4 paths; ``sources`` names them in messages (default: the paths or
    ``cam<k>``). ``intrinsics``: optional list of 4 in-air Cameras (common handedness).
    """
    imgs, names = as_four_images(images, sources, "calibration")
    return [calibrate_cone_camera(imgs[k], rig, k, source=names[k], exact=exact,
                                  intrinsics=None if intrinsics is None else intrinsics[k])
            for k in range(4)]


def as_four_images(images, sources, what):
    if images is None or len(images) != 4:
        n = 0 if images is None else len(images)
        raise ImageError(f"{what}: the conical rig needs 4 images (cameras 1..4); got {n}")
    imgs, names = [], []
    for k, item in enumerate(images):
        name = (sources[k] if sources is not None else
                str(item) if isinstance(item, (str, pathlib.Path)) else f"cam{k + 1}")
        if item is None:
            raise ImageError(f"{what}: camera {k + 1} has no image ({name}); give all four")
        if isinstance(item, (str, pathlib.Path)):
            from panodic.io.images import read_image

            try:
                item = read_image(item)
            except ImageError as exc:
                raise ImageError(f"{what}, camera {k + 1}: {exc}") from None
        imgs.append(np.asarray(item))
        names.append(name)
    return imgs, names


def load_images(folder, states=None, calibration: str = "calibration/cone_dots_water"):
    """Read a data set laid out as ``images/<state>/cam<k>.tif`` + ``<calibration>/cam<k>.tif``.

    (the layout of ``panodic synth conical``). Returns ``(calibration paths, {state: paths})``;
    a missing file raises :class:`ImageError` naming the camera and the file.
    """
    root = pathlib.Path(folder)
    img_root = root / "images"
    names = list(states) if states else []
    if not names and img_root.is_dir():
        names = sorted(p.name for p in img_root.iterdir() if p.is_dir())
    if not names:
        raise ImageError(f"no state folders under {img_root}; expected images/<state>/cam1.tif..")
    out = {}
    for s in names:
        paths = [img_root / s / f"cam{k}.tif" for k in range(1, 5)]
        for k, p in enumerate(paths):
            if not p.is_file():
                raise ImageError(f"state {s!r}, camera {k + 1}: image file not found: {p}")
        out[s] = paths
    cal_dir = root / calibration
    if not cal_dir.is_dir():
        cal_dir = root / "calibration" / "cone_dots_air"
    cal = [cal_dir / f"cam{k}.tif" for k in range(1, 5)]
    for k, p in enumerate(cal):
        if not p.is_file():
            raise ImageError(f"calibration, camera {k + 1}: image file not found: {p}")
    return cal, out


def write_vtk(result, out_dir) -> list:
    """One ``conical_<state>.vtu`` per state (points, lattice tube mesh, quality, radius,
    displacement, smoothed strain) and ``conical.pvd``; returns the paths."""
    from panodic.io.vtk import write_pvd, write_vtu

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files, entries = [], []
    for i, (name, c) in enumerate(result.states.items()):
        pdata = {"valid": c.valid, "ray_gap_mm": np.nan_to_num(c.ray_gap_mm, nan=-1.0),
                 "conditioning": c.conditioning, "n_rays": c.n_rays,
                 "radius_mm": np.nan_to_num(c.radius, nan=0.0),
                 "displacement_mm": np.nan_to_num(c.displacement, nan=0.0)}
        if c.strain is not None:
            for key in ("E1", "E2", "E_cc", "E_aa"):
                v = getattr(c.strain, key)
                if v is not None:
                    pdata[key] = np.nan_to_num(v, nan=0.0)
        path = write_vtu(out / f"conical_{name}.vtu", c.points, result.triangles, pdata)
        files.append(path)
        entries.append((i, path.name))
    files.append(write_pvd(out / "conical.pvd", entries))
    return files
