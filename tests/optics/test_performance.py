"""1e6 rays / projections per view in seconds (the renderer traces 3264 x 2448 x 4 rays)."""

import time

import numpy as np
import pytest
from _optics_setups import camera, random_pixels

from panodic.optics import (
    CentralView,
    Cone,
    ConeMirrorView,
    LayeredView,
    Plane,
    SquareBath,
    biprism_views,
    flat_layers,
)

N = 1_000_000
LIMIT_S = 30.0  # per call on the 2-core CI machine (measured 0.3-6 s under heavy shared load)
DIST = [-0.08, 0.01, 0.0005, -0.0003, 0.0]


def _views(rng):
    cam = camera([0, 0, 0], [0, 0, 100], up=(0, -1, 0), dist=DIST)
    xy = random_pixels(rng, N)
    yield "central", CentralView(cam), xy, (10, 200)
    layers = flat_layers([0, 0, 60], [0.05, 0, 1], [5.0, 3.0], [1, 1.49, 1.52, 1.333])
    yield "layered", LayeredView(cam, layers), xy, (1, 100)
    cone = Cone([0, 0, 0], [0, 0, 1], np.radians(45), (1.0, 14.0))
    ccam = camera([3.49, 0, 200], [0, 0, 0], focal_mm=20.0, up=(0, 1, 0), dist=DIST)
    cxy, _ = ccam.project(cone.point_at(rng.uniform(2, 13, N), rng.uniform(-np.pi, np.pi, N)))
    yield "cone+water", ConeMirrorView(ccam, cone, Plane([0, 0, 22], [0, 0, 1])), cxy, None
    bcam = camera(260 / np.sqrt(2) * np.array([1.0, 1, 0]), [0, 0, 0], dist=DIST)
    yield "biprism", biprism_views(bcam, SquareBath([0, 0, 0], 45.0, 5.0))[0], xy, (1, 60)


@pytest.mark.slow
def test_one_million_rays_and_projections_per_view():
    rng = np.random.default_rng(0)
    for name, view, xy, depth in _views(rng):
        t0 = time.perf_counter()
        rays = view.rays(xy)
        t_rays = time.perf_counter() - t0
        if depth is None:  # cone: stop 0.3-1.5 mm from the axis
            o, d = rays.origins, rays.directions
            rho = np.hypot(o[:, 0], o[:, 1])
            inward = -(o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]) / np.where(rho > 0, rho, 1)
            s = (rho - rng.uniform(0.3, 1.5, N)) / np.where(inward > 0.1, inward, 1)
        else:
            s = rng.uniform(*depth, N)
        points = rays.at(s)[rays.valid]
        t0 = time.perf_counter()
        xy2, ok = view.project(points)
        t_proj = time.perf_counter() - t0
        err = np.abs(xy2[ok] - xy[rays.valid][ok]).max()
        print(
            f"{name}: rays {t_rays:.2f} s, project {t_proj:.2f} s ({len(points)} pts), "
            f"max round trip {err:.1e} px"
        )
        assert t_rays < LIMIT_S and t_proj < LIMIT_S
        assert ok.mean() > 0.8 and err < 1e-6
