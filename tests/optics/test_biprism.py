"""Biprism split of one camera at a square bath corner (METHODS §6)."""

import numpy as np
import pytest
from _optics_setups import camera, point_ray_distance, random_pixels

from panodic.errors import InputError
from panodic.optics.biprism import SquareBath, biprism_views

ROUND_TRIP_PX = 1e-6  # issue #2 requirement (measured ~2e-11 px)
RAY_MM = 1e-9
AZIMUTH_DEG = 0.5  # METHODS §6 [sim] values are given to 0.1 deg; tolerance from the brief

# METHODS §6 sim: camera 260 mm from the axis on the diagonal, outer half-width 50 mm,
# 5 mm wall, f 8 mm
BATH = SquareBath([0.0, 0.0, 0.0], 45.0, 5.0, n_wall=1.49, n_liquid=1.333)
C = 260.0 / np.sqrt(2.0) * np.array([1.0, 1.0, 0.0])
CAM = camera(C, [0.0, 0.0, 0.0], focal_mm=8.0, dist=[-0.05, 0.01, 0.0, 0.0, 0.0])
LEFT, RIGHT = biprism_views(CAM, BATH, edge_band_px=6.0)


def test_faces_and_central_ray_azimuths():
    assert {LEFT.face, RIGHT.face} == {"+x", "+y"}
    azimuths = {}
    for v in (LEFT, RIGHT):
        xy, ok = v.project(np.zeros((1, 3)))
        assert ok[0]
        d = v.rays(xy).directions[0]
        azimuths[v.face] = np.degrees(np.arctan2(-d[1], -d[0]))  # where the ray comes from
    assert azimuths["+x"] == pytest.approx(34.1, abs=AZIMUTH_DEG)
    assert azimuths["+y"] == pytest.approx(55.9, abs=AZIMUTH_DEG)
    # the left image half looks through the left face
    x_left, _ = LEFT.project(np.zeros((1, 3)))
    x_right, _ = RIGHT.project(np.zeros((1, 3)))
    assert x_left[0, 0] < x_right[0, 0]


@pytest.mark.parametrize("side", ["left", "right"])
def test_round_trip_through_each_half(side):
    view = LEFT if side == "left" else RIGHT
    rng = np.random.default_rng(0 if side == "left" else 1)
    xy = random_pixels(rng, 20000)
    rays = view.rays(xy)
    assert 0.2 < rays.valid.mean() < 0.6
    xy, rays = xy[rays.valid], rays.subset(rays.valid)
    points = rays.at(rng.uniform(0.5, 80.0, len(xy)))
    inside = BATH.contains_liquid(points)
    xy, points = xy[inside], points[inside]
    xy2, ok = view.project(points)
    assert ok.all()
    assert np.abs(xy2 - xy).max() <= ROUND_TRIP_PX
    assert point_ray_distance(points, view.rays(xy2)).max() <= RAY_MM


def test_halves_are_disjoint_and_the_edge_band_is_masked():
    rng = np.random.default_rng(2)
    xy = random_pixels(rng, 50000)
    a, b = LEFT.rays(xy).valid, RIGHT.rays(xy).valid
    assert not np.any(a & b)
    # the image of the corner edge: pixels within the band are in neither half
    edge = np.column_stack([np.full(50, 50.0), np.full(50, 50.0), np.linspace(-40, 40, 50)])
    xy_edge, ok = CAM.project(edge)
    assert ok.all()
    for dx in (-5.0, 0.0, 5.0):
        near = xy_edge + np.array([dx, 0.0])
        assert not LEFT.rays(near).valid.any() and not RIGHT.rays(near).valid.any()
    # rays entering within ~a wall thickness of the corner leave through the corner block: the
    # acrylic edge region is ~+-45 px wide here (5 mm wall at ~190 mm, f = 5714 px), so 80 px
    # away every pixel is in exactly one half, the left one on the left
    assert LEFT.rays(xy_edge - [80.0, 0.0]).valid.all()
    assert RIGHT.rays(xy_edge + [80.0, 0.0]).valid.all()


def test_a_point_seen_through_both_faces_and_wrong_side_rejected():
    points = np.array([[0.0, 0.0, 0.0], [5.0, -3.0, 10.0], [-8.0, 6.0, -20.0]])
    xa, oka = LEFT.project(points)
    xb, okb = RIGHT.project(points)
    assert oka.all() and okb.all()
    assert np.all(np.linalg.norm(xa - xb, axis=1) > 50)  # two distinct virtual views
    # a point outside the liquid is not projected by a bath view
    _, ok = LEFT.project(np.array([[60.0, 60.0, 0.0], [0.0, 0.0, 80.0]]))
    assert not ok.any()
    # a point near the far +x wall of the left/right split is seen only through +x
    near_face = np.array([[40.0, -40.0, 0.0]])
    ok_x = (LEFT if LEFT.face == "+x" else RIGHT).project(near_face)[1]
    ok_y = (RIGHT if LEFT.face == "+x" else LEFT).project(near_face)[1]
    assert ok_x[0] and not ok_y[0]


def test_bath_input_errors():
    with pytest.raises(InputError):
        SquareBath([0, 0, 0], -45.0, 5.0)
    inside = camera([10.0, 10.0, 0.0], [0.0, 0.0, 0.0])
    with pytest.raises(InputError):
        biprism_views(inside, BATH)


def test_virtual_pinhole_slides_along_the_face_normal():
    """METHODS §6 [sim]: over a 25 mm prism the virtual pinhole moves ~19 mm (80 -> 99 mm behind C).

    z_v = d0 + t - (d0 tan(theta_a) + t tan(theta_g)) / tan(theta_w) along the face normal.
    Measured here: 80.5 -> 100.3 mm, slide 19.7 mm; tolerance 1.5 mm (the sim's prism sampling
    and rounding are not given).
    """
    view = LEFT if LEFT.face == "+x" else RIGHT
    g = np.linspace(-12.5, 12.5, 11)
    x, y, z = np.meshgrid(g, g, np.linspace(-40, 40, 9), indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    _, ok = view.project(points)
    d, _ = view.layered.air_directions(points[ok])
    sin_a = np.sqrt(1.0 - (d @ view.layered.normal) ** 2)

    def tan(n):
        s = sin_a / n
        return s / np.sqrt(1.0 - s * s)

    d0, t = view.layered.distances_mm[0], BATH.wall_thickness_mm
    behind = -(d0 + t - (d0 * tan(1.0) + t * tan(BATH.n_wall)) / tan(BATH.n_liquid))
    assert ok.mean() > 0.9
    assert behind.min() == pytest.approx(80.0, abs=1.5)
    assert behind.max() == pytest.approx(99.0, abs=1.5)
    assert np.ptp(behind) == pytest.approx(19.0, abs=1.5)
