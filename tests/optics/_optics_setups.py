"""Shared optical set-ups of the optics tests (cameras, cone mirror, bath)."""

import numpy as np

from panodic.camera import Camera, intrinsic_matrix

SENSOR = (3264, 2448)  # px, Sony IMX179
PIXEL_MM = 0.0014


def camera(center, target, focal_mm=8.0, up=(0.0, 0.0, 1.0), dist=None, size=SENSOR):
    """A pinhole (optionally distorted) camera at ``center`` looking at ``target``."""
    f = focal_mm / PIXEL_MM
    K = intrinsic_matrix(f, f, (size[0] - 1) / 2, (size[1] - 1) / 2)
    return Camera.look_at(K, center, target, up=up, dist=dist, image_size=size)


def random_pixels(rng, n, size=SENSOR, margin=0.0):
    return rng.uniform([margin, margin], [size[0] - 1 - margin, size[1] - 1 - margin], size=(n, 2))


def point_ray_distance(points, bundle):
    """Distance (N,) of each point from the matching ray line, mm."""
    rel = points - bundle.origins
    return np.linalg.norm(np.cross(rel, bundle.directions), axis=1)
