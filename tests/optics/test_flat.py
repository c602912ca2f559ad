"""Flat refractive layers: round trips, Snell along the path, Fermat, apparent depth, edge cases."""

import numpy as np
import pytest
from _optics_setups import camera, point_ray_distance, random_pixels
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from panodic.errors import InputError
from panodic.optics.flat import FlatInterface, LayeredView, flat_layers, solve_invariant
from panodic.optics.surfaces import Plane

ROUND_TRIP_PX = 1e-6  # issue #2 requirement; the solve itself reaches ~1e-10 px
RAY_MM = 1e-9  # forward-then-backward point-to-ray distance (double precision at ~100 mm)

# air -> 5 mm acrylic -> 3 mm glass -> water, planes tilted 3 deg against the camera axis
NORMAL = np.array([np.sin(np.radians(3.0)), 0.0, np.cos(np.radians(3.0))])
LAYERS = flat_layers([0.0, 0.0, 60.0], NORMAL, [5.0, 3.0], [1.0, 1.49, 1.52, 1.333])
CAM = camera(
    [12.0, -7.0, 0.0], [0.0, 0.0, 150.0], up=(0, -1, 0), dist=[-0.12, 0.03, 0.0008, -0.0006, 0.0]
)
VIEW = LayeredView(CAM, LAYERS)


def test_pixel_ray_pixel_round_trip_three_layers():
    rng = np.random.default_rng(0)
    xy = random_pixels(rng, 3000)
    rays = VIEW.rays(xy)
    assert rays.valid.all()
    # every origin lies on the last interface, every ray continues into the water
    assert np.abs(LAYERS[-1].plane.signed_distance(rays.origins)).max() < 1e-9
    points = rays.at(rng.uniform(0.5, 120.0, len(xy)))
    xy2, ok = VIEW.project(points)
    assert ok.all()
    assert np.abs(xy2 - xy).max() <= ROUND_TRIP_PX


def test_forward_then_backward_point_to_ray_distance():
    rng = np.random.default_rng(1)
    points = rng.uniform([-60, -45, 75], [60, 45, 200], size=(2000, 3))
    xy, ok = VIEW.project(points)
    assert ok.all()
    dist = point_ray_distance(points, VIEW.rays(xy))
    assert dist.max() <= RAY_MM


def test_snell_invariant_holds_along_the_traced_path():
    rng = np.random.default_rng(2)
    xy = random_pixels(rng, 500)
    d = CAM.ray_directions(xy)
    s_air = np.linalg.norm(np.cross(d, NORMAL), axis=1) * 1.0
    # trace layer by layer and check n sin(theta) in every medium
    from panodic.optics.flat import trace_interfaces
    from panodic.optics.views import camera_rays

    bundle = camera_rays(CAM, xy)
    for k in range(len(LAYERS)):
        out = trace_interfaces(bundle, LAYERS[: k + 1])
        s_k = LAYERS[k].n_after * np.linalg.norm(np.cross(out.directions, NORMAL), axis=1)
        assert np.abs(s_k - s_air).max() < 1e-13


def test_invariant_solution_agrees_with_fermat():
    """Minimise the optical path over the three interface points: same path as the 1-D solve."""
    rng = np.random.default_rng(3)
    points = rng.uniform([-40, -30, 80], [40, 30, 160], size=(6, 3))
    d, ok = VIEW.air_directions(points)
    assert ok.all()
    planes = [i.plane for i in LAYERS]
    idx = VIEW.indices
    e1 = np.cross(NORMAL, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(NORMAL, e1)
    c = CAM.center
    for p, d_a in zip(points, d, strict=True):

        def path(uv, p=p):
            q = [pl.point + uv[2 * i] * e1 + uv[2 * i + 1] * e2 for i, pl in enumerate(planes)]
            nodes = [c] + q + [p]
            return sum(
                n * np.linalg.norm(b - a)
                for n, a, b in zip(idx, nodes[:-1], nodes[1:], strict=True)
            )

        res = minimize(path, np.zeros(6), method="BFGS", options={"gtol": 1e-11})
        q1 = planes[0].point + res.x[0] * e1 + res.x[1] * e2
        d_fermat = (q1 - c) / np.linalg.norm(q1 - c)
        # BFGS on the optical path reaches ~1e-7 rad; the invariant solve is exact to 1e-15
        assert np.linalg.norm(d_fermat - d_a) < 1e-6


def test_paraxial_apparent_depth():
    """A point h below an air/water surface appears at h * n_a / n_w (paraxial limit)."""
    cam = camera([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], up=(0, -1, 0))
    d0, h, n_w = 100.0, 20.0, 1.333
    view = LayeredView(cam, [FlatInterface(Plane([0, 0, d0], [0, 0, 1]), 1.0, n_w)])
    rho = 1e-4 * h
    d, ok = view.air_directions(np.array([[rho, 0.0, d0 + h]]))
    assert ok[0]
    tan_a = d[0, 0] / d[0, 2]
    x1 = d0 * tan_a
    apparent = (rho - x1) / tan_a  # depth below the surface where the air ray reaches rho
    assert apparent == pytest.approx(h / n_w, rel=1e-7)  # O((rho/h)^2) = 1e-8 paraxial error


def test_points_in_intermediate_layers_behind_and_on_axis():
    c = CAM.center
    axis_point = c + 100.0 * VIEW.normal  # rho = 0: s = 0, straight along the normal
    inside_acrylic = c + (VIEW.distances_mm[0] + 2.0) * VIEW.normal + np.array([5.0, 3.0, 0.0])
    in_air = c + 30.0 * VIEW.normal + np.array([3.0, 0.0, 0.0])
    behind = c - 10.0 * VIEW.normal
    d, ok = VIEW.air_directions(np.vstack([axis_point, inside_acrylic, in_air, behind]))
    assert ok.tolist() == [True, True, True, False]
    assert np.allclose(d[0], VIEW.normal, atol=1e-15)
    assert np.allclose(d[2], (in_air - c) / np.linalg.norm(in_air - c), atol=1e-14)  # no refraction
    # the acrylic point is reached through the first plane only
    from panodic.optics.flat import trace_interfaces
    from panodic.optics.rays import RayBundle

    b = trace_interfaces(RayBundle.from_points(c[None], d[1:2]), LAYERS[:1])
    assert point_ray_distance(inside_acrylic[None], b).max() < RAY_MM


def test_kernel_matches_numpy_reference():
    rng = np.random.default_rng(4)
    n = 2000
    heights = np.column_stack(
        [rng.uniform(1, 200, n), rng.uniform(0, 10, n), rng.uniform(0, 100, n)]
    )
    heights[::7, 1] = 0.0  # some paths skip a layer
    rho = rng.uniform(0, 300, n)
    idx = np.array([1.0, 1.49, 1.333])
    s_k, ok_k = solve_invariant(heights, idx, rho, return_converged=True)
    s_n, ok_n = solve_invariant(heights, idx, rho, return_converged=True, use_kernel=False)
    assert ok_k.all() and ok_n.all()
    assert np.abs(s_k - s_n).max() < 1e-14
    g = np.sum(heights * s_k[:, None] / np.sqrt(idx**2 - s_k[:, None] ** 2), axis=1) - rho
    assert np.abs(g).max() < 1e-9 * (1 + rho.max())


def test_layered_view_input_errors():
    with pytest.raises(InputError):
        LayeredView(CAM, [])
    with pytest.raises(InputError):  # indices do not chain
        LayeredView(
            CAM,
            [
                FlatInterface(Plane([0, 0, 50], [0, 0, 1]), 1.0, 1.49),
                FlatInterface(Plane([0, 0, 55], [0, 0, 1]), 1.52, 1.333),
            ],
        )
    with pytest.raises(InputError):  # planes out of order
        LayeredView(CAM, flat_layers([0, 0, 50], [0, 0, -1], [5.0], [1.0, 1.49, 1.333]))
    with pytest.raises(InputError):
        flat_layers([0, 0, 50], [0, 0, 1], [5.0], [1.0, 1.333])


def test_non_parallel_planes_round_trip_by_ray_search():
    """A 6 deg acrylic wedge before the water: no invariant, the generic search projects."""
    tilt = np.radians(6.0)
    wedge = [
        FlatInterface(Plane([0, 0, 60.0], [0, 0, 1]), 1.0, 1.49),
        FlatInterface(Plane([0, 0, 68.0], [np.sin(tilt), 0, np.cos(tilt)]), 1.49, 1.333),
    ]
    view = LayeredView(CAM, wedge)
    assert not view.parallel
    rng = np.random.default_rng(5)
    xy = random_pixels(rng, 1000, margin=200)
    rays = view.rays(xy)
    assert rays.valid.all()
    points = rays.at(rng.uniform(1.0, 100.0, len(xy)))
    xy2, ok = view.project(points)
    assert ok.all()
    assert np.abs(xy2 - xy).max() <= ROUND_TRIP_PX
    assert point_ray_distance(points, view.rays(xy2)).max() <= RAY_MM
    # agrees with the invariant solve when the wedge angle is 0
    flat = [wedge[0], FlatInterface(Plane([0, 0, 68.0], [0, 0, 1]), 1.49, 1.333)]
    ref = LayeredView(CAM, flat)
    search = LayeredView(CAM, flat)
    search.parallel = False  # force the generic path
    d_ref, _ = ref.air_directions(points)
    d_search, ok = search.air_directions(points)
    assert ok.all() and np.abs(d_ref - d_search).max() < 1e-10


def test_brent_fallback_finds_the_root_when_newton_is_cut_short(monkeypatch):
    import panodic.optics.flat as flat

    rng = np.random.default_rng(6)
    heights = np.column_stack(
        [rng.uniform(1, 200, 50), rng.uniform(1, 10, 50), rng.uniform(0, 100, 50)]
    )
    rho = rng.uniform(1, 300, 50)
    idx = np.array([1.0, 1.49, 1.333])
    ref = solve_invariant(heights, idx, rho)
    monkeypatch.setattr(flat, "_MAX_NEWTON", 1)  # Newton stops unconverged: Brent takes over
    s, ok = solve_invariant(heights, idx, rho, return_converged=True)
    assert ok.all() and np.abs(s - ref).max() < 1e-13


@settings(max_examples=40, deadline=None)
@given(
    thick=st.lists(st.floats(0.5, 20.0), min_size=0, max_size=3),
    idx=st.lists(st.floats(1.0, 2.0), min_size=5, max_size=5),
    tilt_deg=st.floats(0.0, 30.0),
    first_mm=st.floats(5.0, 150.0),
)
def test_random_layer_stacks_round_trip(thick, idx, tilt_deg, first_mm):
    """Any stack (indices up or down, tilted planes): pixel -> ray -> point -> pixel."""
    t = np.radians(tilt_deg)
    normal = [np.sin(t), 0.0, np.cos(t)]
    indices = idx[: len(thick) + 2]
    view = LayeredView(CAM, flat_layers(CAM.center + [0, 0, first_mm], normal, thick, indices))
    rng = np.random.default_rng(int(first_mm * 1000))
    xy = random_pixels(rng, 300)
    rays = view.rays(xy)  # total internal reflection (denser -> lighter) makes some invalid
    xy, rays = xy[rays.valid], rays.subset(rays.valid)
    points = rays.at(rng.uniform(0.1, 200.0, len(xy)))
    xy2, ok = view.project(points)
    assert ok.all()
    assert np.abs(xy2 - xy).max(initial=0.0) <= ROUND_TRIP_PX
