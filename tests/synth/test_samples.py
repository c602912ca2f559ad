"""Sample surfaces: ray intersection against analytic answers, material round trips, strain."""

import math

import numpy as np
import pytest

from panodic.synth.deform import Deformation, inflated_tube, rigid_motion
from panodic.synth.samples import Pose, TubeSample, TubeShape, artery_segment, cylinder
from panodic.synth.targets import (
    checkerboard_plate,
    cone_dot_band,
    prism_target,
)
from panodic.synth.texture import SpeckleTexture

TEX = SpeckleTexture(0.05)
ATOL_MM = 1e-9  # root refinement stops at 1e-13 relative; analytic answers are exact


def _radial_rays(n, radius_out=30.0, z=(-4, 4), seed=0):
    """Rays from a circle of radius 30 mm aimed at random points near the axis."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(-np.pi, np.pi, n)
    o = np.column_stack([radius_out * np.cos(phi), radius_out * np.sin(phi), rng.uniform(*z, n)])
    target = np.column_stack([rng.uniform(-0.5, 0.5, (n, 2)), rng.uniform(*z, n)])
    return o, target - o


def test_cylinder_hits_match_quadratic_and_round_trip():
    pose = Pose.from_rotvec([0.3, -0.2, 0.1], [1.0, 2.0, -3.0])
    cyl = cylinder(2.0, 10.0, TEX, pose)
    o, d = _radial_rays(200)
    o, d = pose.to_world(o), d @ pose.R.T
    hit = cyl.intersect(o, d)
    assert hit.valid.all()
    local = pose.to_local(hit.points)
    np.testing.assert_allclose(np.hypot(local[:, 0], local[:, 1]), 2.0, atol=ATOL_MM)
    np.testing.assert_allclose(cyl.point_at(hit.material), hit.points, atol=ATOL_MM)
    np.testing.assert_allclose(cyl.material_at(hit.points), hit.material, atol=ATOL_MM)
    radial = local.copy()
    radial[:, 2] = 0
    np.testing.assert_allclose(hit.normals, (radial / 2.0) @ pose.R.T, atol=1e-6)


def test_marched_tube_equals_quadratic_on_a_cylinder():
    """The general (ray-marching) intersector gives the exact cylinder answer."""
    o, d = _radial_rays(300)
    exact = cylinder(2.0, 10.0, TEX).intersect(o, d)
    shape = TubeShape(2.0, (-5, 5), curvature_per_mm=1e-30)  # forces the marching path
    assert not shape.is_cylinder
    marched = TubeSample(shape, TEX).intersect(o, d)
    assert np.array_equal(exact.valid, marched.valid)
    np.testing.assert_allclose(marched.points, exact.points, atol=ATOL_MM)


def test_deformed_tube_hits_lie_on_the_surface():
    ref = artery_segment(1.0, 8.0, TEX)
    cur = inflated_tube(ref, 1.2, 1.1, bulge_amp_mm=0.3).current
    o, d = _radial_rays(400, z=(-3.5, 3.5))
    for obj in (ref, cur):
        hit = obj.intersect(o, d)
        assert hit.valid.mean() > 0.9
        p = hit.points[hit.valid]
        np.testing.assert_allclose(obj.point_at(obj.material_at(p)), p, atol=1e-9)
        # first hit: the segment from the origin to the hit does not enter the tube before it
        for frac in (0.5, 0.9, 0.99):
            q = o[hit.valid] + frac * (p - o[hit.valid])
            mq = obj.material_at(q)
            r_surface = np.linalg.norm(obj.point_at(mq)[:, :2] - obj.shape.centre(mq[:, 1]), axis=1)
            r_q = np.linalg.norm(q[:, :2] - obj.shape.centre(mq[:, 1]), axis=1)
            assert np.all(r_q > r_surface - 1e-9)


def test_inflation_strain_matches_closed_form():
    ATOL = 1e-10  # 5-point central differences, step 1e-3 R (see deform.py)
    ref = cylinder(1.5, 10.0, TEX, Pose.from_rotvec([0.1, 0.2, 0.3], [5, 0, 0]))
    defo = inflated_tube(ref, lambda_theta=1.2, lambda_z=1.05)
    m = np.column_stack([np.linspace(-4, 4, 50), np.linspace(-4, 4, 50)])
    e = defo.strain(m)
    np.testing.assert_allclose(e.E_uu, 0.5 * (1.2**2 - 1), atol=ATOL)
    np.testing.assert_allclose(e.E_vv, 0.5 * (1.05**2 - 1), atol=ATOL)
    np.testing.assert_allclose(e.E_uv, 0.0, atol=ATOL)
    assert np.allclose(e.E1, 0.5 * (1.2**2 - 1), atol=ATOL)
    # displacement: radial 0.2 R plus axial 0.05 Z
    u = defo.displacement(m)
    X = ref.point_at(m)
    np.testing.assert_allclose(np.linalg.norm(defo.map(X) - X, axis=1), np.linalg.norm(u, axis=1))
    np.testing.assert_allclose(defo.inverse(defo.map(X)), X, atol=1e-12)


def test_rigid_motion_has_zero_strain_and_bulge_is_local():
    ref = artery_segment(1.0, 8.0, TEX)
    e = rigid_motion(ref, Pose.from_rotvec([0.2, 0.1, -0.3], [0.3, -0.2, 1.0])).strain(
        np.random.default_rng(0).uniform(-3, 3, (100, 2)))
    assert np.abs(e.E).max() < 1e-10
    d = inflated_tube(cylinder(1.0, 8, TEX), 1.0, 1.0, bulge_amp_mm=0.2, bulge_theta_rad=0.0,
                      bulge_width_mm=0.5)
    far = d.strain(np.array([[math.pi, 0.0], [0.0, 3.9]]))  # opposite side / far along the axis
    near = d.strain(np.array([[0.0, 0.0]]))
    assert np.abs(far.E).max() < 1e-3 and near.E_uu[0] > 0.1


def test_prism_faces_material_and_dots():
    prism = prism_target(25.0, 80.0, pitch_mm=2.5, pose=Pose.from_rotvec([0, 0, 0.3], [1, 2, 3]))
    dots = prism.dot_points()
    assert dots.shape == (4 * 10 * 32, 3)
    local = prism.pose.to_local(dots)
    on_face = np.isclose(np.abs(local[:, :2]).max(axis=1), 12.5)
    assert on_face.all()
    np.testing.assert_allclose(prism.material_at(dots), prism.texture.centres(), atol=1e-12)
    # a ray along -x from +x hits face 0 at x = 12.5
    o = prism.pose.to_world(np.array([[50.0, 1.0, 2.0]]))
    hit = prism.intersect(o, (prism.pose.R @ [-1.0, 0, 0])[None])
    np.testing.assert_allclose(prism.pose.to_local(hit.points), [[12.5, 1.0, 2.0]], atol=1e-12)
    np.testing.assert_allclose(hit.normals, [prism.pose.R[:, 0]], atol=1e-12)


def test_checkerboard_plate_corners_and_cone_dots():
    plate = checkerboard_plate((9, 6), 5.0, pose=Pose.from_rotvec([0.2, 0, 0], [0, 0, 100]))
    c = plate.corner_points()
    assert c.shape == (54, 3)
    np.testing.assert_allclose(np.linalg.norm(c[1] - c[0]), 5.0)
    hit = plate.intersect(np.array([[0, 0, 0.0]]), c[:1] / np.linalg.norm(c[0]))
    np.testing.assert_allclose(hit.points, c[:1], atol=1e-9)
    cone = cone_dot_band(math.pi / 4, (10, 14), n_rings=3, dots_per_ring=24)
    dots = cone.dot_points()
    assert dots.shape == (72, 3)
    np.testing.assert_allclose(np.hypot(dots[:, 0], dots[:, 1]), dots[:, 2], atol=1e-12)  # 45 deg
    # a ray down the z axis offset by 12 mm hits the cone at rho = h = 12
    hit = cone.intersect(np.array([[12.0, 0, 100]]), np.array([[0, 0, -1.0]]))
    np.testing.assert_allclose(hit.points, [[12.0, 0, 12.0]], atol=1e-12)
    assert hit.normals[0, 2] > 0  # the dotted side faces up, toward the cameras


def test_bad_shape_parameters_name_the_parameter():
    with pytest.raises(Exception, match="radius_mm"):
        TubeShape(-1.0)
    with pytest.raises(Exception, match="z_range_mm"):
        TubeShape(1.0, (1, 0))
    assert isinstance(Deformation(cylinder(1, 1, TEX), cylinder(1, 1, TEX)), Deformation)


def test_side_branch_stub_renders_as_its_own_object():
    from _synth_helpers import pinhole_view

    from panodic.synth.render import Scene, render
    from panodic.synth.samples import side_branch

    art = artery_segment(1.0, 8.0, SpeckleTexture(0.1, period_u_mm=2 * math.pi))
    stub = side_branch(art, 1.0, 0.0, 0.4, 1.5)  # toward +x, seen from the side
    view, _ = pinhole_view(2000, (160, 160), center=(0, -60, 0), up=(0, 0, 1))
    res = render(view, Scene((art, stub)), supersample=1)
    assert (res.object_id == 1).sum() > 200 and (res.object_id == 0).sum() > 2000
    sel = res.object_id == 1
    np.testing.assert_allclose(stub.point_at(res.material[sel]), res.points[sel], atol=1e-9)
    local = stub.pose.to_local(res.points[sel])
    assert local[:, 2].min() > 0.9  # only the part outside the main tube is visible
