"""The numba pinhole ray kernel reproduces Camera.ray_directions exactly."""

import numpy as np

from panodic.camera import Camera, intrinsic_matrix
from panodic.optics.views import CentralView
from panodic.synth.fastcam import FastRayCamera, fast


def test_fast_rays_equal_camera_rays_with_distortion():
    K = intrinsic_matrix(900, 880, 330.2, 241.7, skew=0.5)
    cam = Camera.look_at(K, [10, -300, 20], [0, 0, 0], up=(0, 0, 1),
                         dist=[-0.2, 0.08, 0.001, -0.002, 0.01], image_size=(640, 480))
    fc = FastRayCamera(cam)
    xy = np.random.default_rng(0).uniform([-50, -50], [690, 530], (5000, 2))
    a, b = fc.ray_directions(xy), cam.ray_directions(xy)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(b).all(axis=1)
    assert ok.mean() > 0.99
    np.testing.assert_allclose(a[ok], b[ok], atol=1e-14)
    # the wrapper is a camera for every view: projection is the wrapped camera's
    view = CentralView(fast(cam))
    pts = view.rays(xy[:10]).at(100.0)
    np.testing.assert_allclose(view.project(pts)[0], xy[:10], atol=1e-9)
    assert fast(fc) is fc
