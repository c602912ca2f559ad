"""Triangulate a point seen by two cameras through a 5 mm acrylic wall into water (exact Snell).

Project a known point through each camera's refracting view, back-project the pixels to rays, and
intersect the rays: the exact ray model returns the point to machine precision, while a plain
pinhole model of the same cameras (ignoring the wall) misses it by ~15 mm (apparent depth).
"""

import numpy as np

from panodic.camera import Camera
from panodic.camera.pinhole import intrinsic_matrix
from panodic.optics.flat import LayeredView, flat_layers
from panodic.optics.views import CentralView
from panodic.recon import triangulate_rays

K = intrinsic_matrix(5714.0, 5714.0, 1631.5, 1223.5)
wall = flat_layers((0.0, -55.0, 0.0), (0.0, 1.0, 0.0), [5.0], [1.0, 1.49, 1.333])
cams = [Camera.look_at(K, center=(x, -260.0, 0.0), target=(0, 0, 0), up=(0, 0, 1),
                       image_size=(3264, 2448)) for x in (-60.0, 60.0)]
exact = [LayeredView(c, wall) for c in cams]
truth = np.array([[1.5, 2.0, -3.0]])
pixels = [v.project(truth)[0] for v in exact]
for name, views in (("exact Snell", exact), ("pinhole, wall ignored", [CentralView(c) for c in cams])):
    tri = triangulate_rays([v.rays(p) for v, p in zip(views, pixels)])
    err = np.linalg.norm(tri.points[0] - truth[0])
    print(f"{name:>22}: {np.round(tri.points[0], 6)} mm, error {err:.2e} mm")
print(f"{'truth':>22}: {truth[0]} mm")
