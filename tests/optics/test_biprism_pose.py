"""A turned (yawed / tilted) square bath: the biprism views follow the bath (METHODS §6)."""

import numpy as np
import pytest
from _optics_setups import camera, point_ray_distance, random_pixels

from panodic.camera import Camera
from panodic.errors import InputError
from panodic.optics.biprism import SquareBath, biprism_views

C = 260.0 / np.sqrt(2.0) * np.array([1.0, 1.0, 0.0])
CAM = camera(C, [0.0, 0.0, 0.0], focal_mm=8.0, dist=[-0.05, 0.01, 0.0, 0.0, 0.0])
CENTER = np.array([1.5, -2.0, 3.0])


def _rz(a):
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def _turned(cam, rot, about):
    """The camera moved rigidly by ``x -> rot (x - about) + about`` (world)."""
    R = cam.R @ rot.T
    centre = rot @ (cam.center - about) + about
    return Camera(cam.K, cam.dist, R, -R @ centre, cam.image_size, cam.name)


def test_default_pose_is_the_axis_aligned_bath():
    b = SquareBath(CENTER, 45.0, 5.0)
    assert b.yaw_rad == 0.0 and b.tilt_rad == (0.0, 0.0)
    assert np.array_equal(b.world_from_bath, np.eye(3))
    for face in ("+x", "-x", "+y", "-y"):
        assert np.array_equal(b.outward_normal(face), SquareBath.face_normal(face))
    again = SquareBath.from_dict(b.to_dict())
    assert again.to_dict() == b.to_dict()


@pytest.mark.parametrize("yaw_deg, tilt_deg", [(3.0, (0.0, 0.0)), (-2.0, (0.4, -0.3))])
def test_turning_bath_camera_and_points_together_keeps_the_pixels(yaw_deg, tilt_deg):
    """Known answer: a rigid motion of the whole set-up (bath, camera, points) about the bath
    centre leaves every pixel where it was (to the solver's 1e-6 px round-trip tolerance)."""
    yaw, tilt = np.radians(yaw_deg), np.radians(tilt_deg)
    flat = SquareBath(CENTER, 45.0, 5.0, height_range_mm=(-60.0, 60.0))
    turned = SquareBath(CENTER, 45.0, 5.0, height_range_mm=(-60.0, 60.0), yaw_rad=yaw,
                        tilt_rad=tilt)
    rot = turned.world_from_bath
    rng = np.random.default_rng(4)
    pts = CENTER + rng.uniform([-30, -30, -40], [30, 30, 40], (400, 3))
    cam2 = _turned(CAM, rot, CENTER)
    for v1, v2 in zip(biprism_views(CAM, flat), biprism_views(cam2, turned), strict=True):
        assert v1.face == v2.face
        xy1, ok1 = v1.project(pts)
        xy2, ok2 = v2.project((pts - CENTER) @ rot.T + CENTER)
        assert ok1.sum() > 100 and np.array_equal(ok1, ok2)
        assert np.abs(xy1[ok1] - xy2[ok2]).max() < 1e-6  # px


def test_round_trip_through_a_turned_bath():
    bath = SquareBath(CENTER, 45.0, 5.0, yaw_rad=np.radians(4.0), tilt_rad=(0.01, -0.005))
    rng = np.random.default_rng(1)
    for view in biprism_views(CAM, bath, edge_band_px=6.0):
        xy = random_pixels(rng, 20000)
        rays = view.rays(xy)
        assert 0.2 < rays.valid.mean() < 0.6
        xy, rays = xy[rays.valid], rays.subset(rays.valid)
        points = rays.at(rng.uniform(0.5, 80.0, len(xy)))
        keep = bath.contains_liquid(points)
        xy, points = xy[keep], points[keep]
        xy2, ok = view.project(points)
        assert ok.all()
        assert np.abs(xy2 - xy).max() <= 1e-6  # px, as the axis-aligned round trip
        assert point_ray_distance(points, view.rays(xy2)).max() <= 1e-9  # mm


def test_yaw_moves_the_image():
    """0.01 deg of yaw moves the water image of the centre by a measurable amount (> 0.05 px at
    the paper's pixels): the reason it must be calibrated."""
    a = biprism_views(CAM, SquareBath(CENTER, 45.0, 5.0))
    b = biprism_views(CAM, SquareBath(CENTER, 45.0, 5.0, yaw_rad=np.radians(0.01)))
    for va, vb in zip(a, b, strict=True):
        xa, _ = va.project(CENTER[None])
        xb, _ = vb.project(CENTER[None])
        assert np.linalg.norm(xa - xb) > 0.05


def test_bad_pose():
    with pytest.raises(InputError, match="tilt_rad"):
        SquareBath(CENTER, 45.0, 5.0, tilt_rad=(0.1,))
    with pytest.raises(InputError, match="yaw_rad"):
        SquareBath(CENTER, 45.0, 5.0, yaw_rad=float("nan"))
