"""Closed-form set-up geometry (METHODS §2) against the paper's numbers and a Monte Carlo count."""

import math

import numpy as np
import pytest

from panodic.design import geometry as geo
from panodic.design.dof import depth_of_field, dof_limits_mm, hyperfocal_mm
from panodic.errors import InputError

R = 6.35  # mm, the paper's 12.7 mm steel post
PIXEL_MM = 0.0014  # IMX179 pitch


def test_fig3_common_roi_angle_and_width():
    # paper Fig. 3: 4 cameras (90 deg), D = 260 mm, f = 7.6 mm -> 87.2 deg, 129.3 px (METHODS §1)
    phi = math.degrees(geo.common_roi_angle(260.0, R, math.pi / 2))
    px = geo.common_roi_width_px(260.0, R, math.pi / 2, 7.6, PIXEL_MM)
    assert phi == pytest.approx(87.2, abs=0.05)  # 0.05 deg: the paper's figure is given to 0.1 deg
    assert px == pytest.approx(129.3, abs=0.05)  # 0.05 px: rounding of the quoted 129.3 px


def test_body_limit_and_roi_at_dmin_match_methods_table():
    # METHODS §2 item 5 (w = 107.5 mm, d_front = 0): D_min and Phi(D_min) for n = 3..8
    n = np.arange(3, 9)
    d_min = geo.min_distance_for_bodies(n, 107.5)
    np.testing.assert_allclose(
        d_min, [31.0, 53.8, 74.0, 93.1, 111.6, 129.8], atol=0.06
    )  # quoted to 0.1 mm
    phi = np.degrees(
        [geo.common_roi_angle(d, R, 2 * np.pi / k) for d, k in zip(d_min, n, strict=True)]
    )
    np.testing.assert_allclose(phi, [36, 76, 98, 112, 122, 129], atol=0.6)  # quoted to 1 deg


def test_four_cameras_never_reach_90_degrees():
    d = np.linspace(R * 1.0001, 1e6, 10001)
    assert np.all(np.degrees(geo.common_roi_angle(d, R, math.pi / 2)) < 90.0)


def test_min_distance_for_roi_inverts_phi():
    d = geo.min_distance_for_roi(R, 2 * math.pi / 5, math.pi / 2)
    assert d == pytest.approx(
        R / math.cos(math.radians(81.0)), rel=1e-12
    )  # 40.6 mm, METHODS §2 item 6
    assert math.degrees(geo.common_roi_angle(d, R, 2 * math.pi / 5)) == pytest.approx(
        90.0, abs=1e-9
    )
    assert geo.min_distance_for_roi(R, math.pi / 2, math.pi / 2) == math.inf


def test_silhouette_width_matches_half_sensor_at_m018():
    # METHODS §1: 2 f r / (p sqrt(D^2 - r^2)) at M = 0.18, D = 74 is 1639 px (~1632 = half sensor)
    assert geo.silhouette_width_px(74.0, R, 0.18 * 74.0, PIXEL_MM) == pytest.approx(1639, abs=1)


def test_distance_inside_cylinder_is_refused():
    with pytest.raises(InputError, match="inside the cylinder|larger than the cylinder radius"):
        geo.common_roi_angle(5.0, R, math.pi / 2)


def _monte_carlo(distance_mm, theta_rad, focal_mm, n_points=2_000_000, seed=7):
    """Random points on the cylinder; a point is seen from a pinhole when the ray from the pinhole
    to it meets the cylinder first at that point (the other root of the ray/cylinder quadratic lies
    beyond it). Returns (common angle rad, common width in camera 1 px, tangent-test agreement)."""
    rng = np.random.default_rng(seed)
    psi = rng.uniform(-np.pi, np.pi, n_points)
    z = rng.uniform(-20.0, 20.0, n_points)
    p = np.column_stack([R * np.cos(psi), R * np.sin(psi), z])
    seen = []
    for az in (0.0, theta_rad):
        c = np.array([distance_mm * np.cos(az), distance_mm * np.sin(az), 0.0])
        d = p - c  # ray c + t d, the point at t = 1
        a = d[:, 0] ** 2 + d[:, 1] ** 2
        cc = c[0] ** 2 + c[1] ** 2 - R**2
        t_other = cc / a  # product of the roots is cc / a, one root is 1
        ray_visible = t_other >= 1.0
        tangent_visible = np.einsum("ij,ij->i", (c - p)[:, :2], p[:, :2]) > 0  # (C - P) . n > 0
        seen.append((ray_visible, tangent_visible))
    both = seen[0][0] & seen[1][0]
    agree = np.mean((seen[0][0] == seen[0][1]) & (seen[1][0] == seen[1][1]))
    # camera 1 at azimuth 0 looks along -x; image x = (f/p) * y / (D - x) (positive towards +psi)
    x_img = (focal_mm / PIXEL_MM) * p[both, 1] / (distance_mm - p[both, 0])
    return np.mean(both) * 2 * np.pi, x_img.max() - x_img.min(), agree


@pytest.mark.parametrize(
    ("distance", "n", "focal"), [(260.0, 4, 7.6), (74.0, 5, 13.32), (60.0, 3, 10.8)]
)
def test_monte_carlo_visibility_agrees_with_closed_form(distance, n, focal):
    theta = 2 * np.pi / n
    phi_mc, width_mc, agree = _monte_carlo(distance, theta, focal)
    phi = geo.common_roi_angle(distance, R, theta)
    # 0.5 deg: the brief's tolerance; the binomial SE of 2e6 samples is ~0.12 deg
    assert math.degrees(abs(phi_mc - phi)) < 0.5
    assert agree > 0.99999  # ray test and tangent test agree except on measure-zero edges
    if phi > 0:
        # extremes of a dense sample converge fast (dx/dpsi = 0 at the silhouette): 0.5 px
        assert width_mc == pytest.approx(
            geo.common_roi_width_px(distance, R, theta, focal, PIXEL_MM), abs=0.5
        )


def test_hyperfocal_near_limit_is_half_h():
    f, n, c = 13.32, 8.0, 0.0028
    h = hyperfocal_mm(f, n, c)
    near, far = dof_limits_mm(h, f, n, c)
    assert near == pytest.approx(
        h / 2, rel=1e-12
    )  # textbook identity: focused at H, sharp from H/2
    assert math.isinf(far)


def test_dof_matches_far_field_approximation():
    # METHODS §2 item 7: for s >> f, DOF ~ 2 N c (1 + m) / m^2 with m = f / (s - f)
    f, n, c, s = 10.0, 4.0, 0.0028, 300.0  # s >> f and s << H = 8940 mm
    near, far = dof_limits_mm(s, f, n, c)
    m = f / (s - f)
    assert far - near == pytest.approx(
        2 * n * c * (1 + m) / m**2, rel=0.01
    )  # exact/approx = 1/(1 - ((s-f)/(H-f))^2) = 1.001 here; 1 % is loose


def test_depth_of_field_required_span_and_needed_f_number():
    dof = depth_of_field(74.0, R, 0.18 * 74.0, 8.0, 0.0028)
    assert dof.required_mm == pytest.approx(R * (1 - R / 74.0), rel=1e-12)  # 5.8 mm (METHODS §2)
    assert not dof.sufficient
    ok = depth_of_field(74.0, R, 0.18 * 74.0, dof.f_number_needed * 1.001, 0.0028)
    short = depth_of_field(74.0, R, 0.18 * 74.0, dof.f_number_needed * 0.999, 0.0028)
    assert ok.sufficient and not short.sufficient  # the needed f-number is the threshold to 0.1 %
