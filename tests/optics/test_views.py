"""CentralView and PlanarMirrorView: round trips, handedness, reflection law, sides."""

import numpy as np
import pytest
from _optics_setups import camera, point_ray_distance, random_pixels

from panodic.errors import InputError
from panodic.optics import View
from panodic.optics.flat import LayeredView, flat_layers
from panodic.optics.surfaces import Plane
from panodic.optics.views import CentralView, PlanarMirrorView

ROUND_TRIP_PX = 1e-6  # issue #2 requirement
RAY_MM = 1e-9

CAM = camera([0.0, -200.0, 10.0], [0.0, 0.0, 0.0], dist=[-0.1, 0.02, 0.0, 0.0, 0.0])


def test_central_view_round_trip_and_protocol():
    view = CentralView(CAM)
    assert isinstance(view, View) and view.image_size == (3264, 2448) and not view.mirrored
    rng = np.random.default_rng(0)
    xy = random_pixels(rng, 2000)
    rays = view.rays(xy)
    assert np.allclose(rays.origins, CAM.center)
    xy2, ok = view.project(rays.at(rng.uniform(10, 500, len(xy))))
    assert ok.all() and np.abs(xy2 - xy).max() <= ROUND_TRIP_PX
    _, ok = view.project(np.array([[0.0, -300.0, 0.0]]))  # behind the camera
    assert not ok[0]


def test_planar_mirror_view_round_trip_reflection_law_and_handedness():
    mirror = Plane([0.0, -100.0, 0.0], [0.0, 1.0, -1.0])  # 45 deg fold: looks up along +z
    view = PlanarMirrorView(CAM, mirror)
    assert view.mirrored and not PlanarMirrorView(view, Plane([0, 0, 300], [0, 0, 1])).mirrored
    rng = np.random.default_rng(1)
    xy = random_pixels(rng, 2000)
    rays = view.rays(xy)
    assert rays.valid.all()
    assert np.abs(mirror.signed_distance(rays.origins)).max() < 1e-9
    incoming = CentralView(CAM).rays(xy).directions
    n = mirror.unit_normal
    assert np.abs(incoming @ n + rays.directions @ n).max() < 1e-12  # angle in = angle out
    assert np.abs(np.einsum("ij,ij->i", np.cross(incoming, n), rays.directions)).max() < 1e-12
    points = rays.at(rng.uniform(20, 300, len(xy)))
    xy2, ok = view.project(points)
    assert ok.all() and np.abs(xy2 - xy).max() <= ROUND_TRIP_PX
    assert point_ray_distance(points, view.rays(xy2)).max() < RAY_MM
    # a point behind the mirror is not seen via the mirror
    _, ok = view.project(np.array([[0.0, -50.0, -200.0]]))
    assert not ok[0]


def test_image_handedness_flips_through_a_mirror():
    """Three points counter-clockwise in the scene appear clockwise in the mirrored image."""
    mirror = Plane([0.0, -100.0, 0.0], [0.0, 1.0, -1.0])
    tri = np.array([[0.0, -100.0, 100.0], [10.0, -100.0, 100.0], [0.0, -90.0, 100.0]])
    xy_m, ok = PlanarMirrorView(CAM, mirror).project(tri)
    assert ok.all()
    up = camera(
        [0.0, -100.0, 0.0], [0.0, -100.0, 100.0], up=(0, 1, 0)
    )  # direct view of the same side
    xy_d, _ = CentralView(up).project(tri)

    def orient(p):
        a, b = p[1] - p[0], p[2] - p[0]
        return np.sign(a[0] * b[1] - a[1] * b[0])

    assert orient(xy_m) == -orient(xy_d)


def test_mirror_of_a_layered_view():
    layered = LayeredView(CAM, flat_layers([0, -150.0, 0], [0, 1, 0], [4.0], [1.0, 1.49, 1.333]))
    view = PlanarMirrorView(layered, Plane([0.0, -100.0, 0.0], [0.0, 1.0, -1.0]))
    rng = np.random.default_rng(2)
    xy = random_pixels(rng, 500)
    rays = view.rays(xy)
    xy2, ok = view.project(rays.at(rng.uniform(20, 200, len(xy))))
    assert ok.all() and np.abs(xy2 - xy).max() <= ROUND_TRIP_PX


def test_view_input_errors():
    with pytest.raises(InputError):
        CentralView(object())
    with pytest.raises(InputError):
        PlanarMirrorView(CAM, "plane")


def test_every_view_handles_zero_one_and_nan_inputs():
    from panodic.optics import Cone, ConeMirrorView, SquareBath, biprism_views

    cone = Cone([0, 0, 0], [0, 0, 1], np.radians(45), (1.0, 14.0))
    ccam = camera([3.49, 0, 200], [0, 0, 0], focal_mm=20.0, up=(0, 1, 0))
    bcam = camera(260 / np.sqrt(2) * np.array([1.0, 1, 0]), [0, 0, 0])
    views = [
        CentralView(CAM),
        LayeredView(CAM, flat_layers([0, -150.0, 0], [0, 1, 0], [4.0], [1.0, 1.49, 1.333])),
        PlanarMirrorView(CAM, Plane([0.0, -100.0, 0.0], [0.0, 1.0, -1.0])),
        ConeMirrorView(ccam, cone),
        ConeMirrorView(ccam, cone, Plane([0, 0, 22], [0, 0, 1])),
        *biprism_views(bcam, SquareBath([0, 0, 0], 45.0, 5.0)),
    ]
    for view in views:
        assert isinstance(view, View)
        for n in (0, 1, 3):
            rays = view.rays(np.full((n, 2), 1000.0))
            xy, ok = view.project(np.full((n, 3), 1.0))
            assert len(rays) == n and xy.shape == (n, 2) and ok.shape == (n,)
        assert len(view.rays(np.array([1000.0, 1000.0]))) == 1  # a single (2,) pixel
        assert not view.rays(np.array([[np.nan, 1.0]])).valid[0]
        xy, ok = view.project(np.array([[np.nan, 1.0, 1.0]]))
        assert not ok[0] and np.isnan(xy).all()
