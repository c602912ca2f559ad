"""Renderer: geometric accuracy of rendered targets, no translation bias, ground truth, errors."""

import cv2
import numpy as np
import pytest
from _synth_helpers import pinhole_view, register_translation

from panodic.errors import InputError
from panodic.synth.render import FLAT_LIGHT, Defocus, Lighting, Scene, render
from panodic.synth.samples import Pose, cylinder
from panodic.synth.targets import PlateSample, checkerboard_plate
from panodic.synth.texture import SpeckleTexture

DIST = [-0.15, 0.05, 0.001, -0.0005, 0.0]


def test_checkerboard_corners_match_projected_truth():
    RMS_PX = 0.05  # issue #4: OpenCV sub-pixel corners vs projected true corners
    view, cam = pinhole_view(800, (640, 480), center=(30, -20, -300), dist=DIST)
    # 20 mm squares image to ~53 px; a 0.8 mm (~2 px) edge ramp band-limits the edges
    plate = checkerboard_plate((9, 6), 20.0, edge_mm=0.8,
                               pose=Pose.from_rotvec([0.2, -0.3, 0.1], [5, 3, 10]))
    res = render(view, Scene((plate,), lighting=Lighting(ambient=0.6)), supersample=2,
                 noise_sigma=0.0, bit_depth=8)
    found, corners = cv2.findChessboardCorners(res.image, (9, 6))
    assert found
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-5)
    corners = cv2.cornerSubPix(res.image, corners, (5, 5), (-1, -1), crit).reshape(-1, 2)
    true, ok = cam.project(plate.corner_points())
    assert ok.all()
    if np.linalg.norm(corners[0] - true[0]) > np.linalg.norm(corners[-1] - true[0]):
        corners = corners[::-1]  # OpenCV may start from the opposite corner
    err = corners - true
    rms = np.sqrt((err**2).sum(axis=1).mean())
    assert rms <= RMS_PX, f"corner RMS {rms:.4f} px"


@pytest.mark.parametrize("shift_px", [(0.3, 0.0), (0.3, -0.2)])
def test_speckle_translation_is_unbiased(shift_px):
    TOL_PX = 0.01  # issue #4: the renderer adds no translation bias (noise-free, float image)
    view, cam = pinhole_view(1000, (256, 256))
    mm_per_px = 200.0 / 1000.0  # plate at 200 mm, f = 1000 px
    tex = SpeckleTexture(4 * mm_per_px, seed=5)
    ext = ((-40, 40), (-40, 40))
    ref = render(view, Scene((PlateSample(tex, ext),), lighting=FLAT_LIGHT), bit_depth=None)
    delta = cam.R.T @ [shift_px[0] * mm_per_px, shift_px[1] * mm_per_px, 0.0]
    moved = PlateSample(tex, ext, Pose(np.eye(3), delta))
    cur = render(view, Scene((moved,), lighting=FLAT_LIGHT), bit_depth=None)
    measured = register_translation(ref.image, cur.image)
    np.testing.assert_allclose(measured, shift_px, atol=TOL_PX)


def test_ground_truth_points_reproject_onto_their_pixels():
    TOL_PX = 1e-6
    view, cam = pinhole_view(600, (160, 120), center=(0, -80, 0), dist=DIST, up=(0, 0, 1))
    post = cylinder(6.35, 60, SpeckleTexture(0.5), Pose())
    res = render(view, Scene((post,)), supersample=1)
    rows, cols = np.nonzero(res.mask)
    assert len(rows) > 1000
    xy, ok = view.project(res.points[rows, cols])
    assert ok.all()
    assert np.abs(xy - np.column_stack([cols, rows])).max() < TOL_PX
    np.testing.assert_allclose(post.point_at(res.material[rows, cols]), res.points[rows, cols],
                               atol=1e-9)


def test_noise_quantisation_blur_and_background():
    view, _ = pinhole_view(600, (64, 48), center=(0, -80, 0), up=(0, 0, 1))
    scene = Scene((cylinder(6.35, 60, SpeckleTexture(0.8)),), background=0.1)
    clean = render(view, scene, bit_depth=16)
    assert clean.image.dtype == np.uint16
    np.testing.assert_array_equal(clean.image[~clean.mask],
                                  np.uint16(round(0.1 * 65535)))  # adaptive: exact background
    noisy = render(view, scene, bit_depth=None, noise_sigma=0.02, rng=1)
    diff = noisy.image - clean.radiance
    assert abs(diff[clean.mask].std() - 0.02) < 0.004
    blurred = render(view, scene, bit_depth=None, blur_sigma_px=1.5)
    assert blurred.image[clean.mask].std() < clean.radiance[clean.mask].std()
    focus = Defocus(8.0, 2.8, 80.0 - 6.35, 0.0014, tuple(view.center))
    de = render(view, scene, bit_depth=None, defocus=focus)
    assert de.image.shape == clean.image.shape


def test_full_and_adaptive_supersampling_agree():
    view, _ = pinhole_view(600, (64, 48), center=(0, -80, 0), up=(0, 0, 1))
    scene = Scene((cylinder(6.35, 60, SpeckleTexture(0.8)),), background=0.1)
    a = render(view, scene, bit_depth=None, supersample=3)
    b = render(view, scene, bit_depth=None, supersample=3, adaptive=False)
    np.testing.assert_allclose(a.image, b.image, atol=1e-15)
    # chunking and threads change nothing
    c = render(view, scene, bit_depth=None, supersample=3, chunk_rays=4000, n_threads=3)
    d = render(view, scene, bit_depth=None, supersample=3, chunk_rays=4000, n_threads=1)
    assert np.array_equal(a.image, c.image) and np.array_equal(c.image, d.image)
    assert np.array_equal(a.points, c.points, equal_nan=True)


def test_speckle_below_one_pixel_is_refused():
    view, _ = pinhole_view(600, (64, 48), center=(0, -80, 0), up=(0, 0, 1))
    tiny = Scene((cylinder(6.35, 60, SpeckleTexture(0.05)),))  # 1 px ~ 0.12 mm here
    with pytest.raises(InputError, match="dot_size_mm"):
        render(view, tiny)


def test_defocus_blur_circle_and_lambert_falloff():
    focus = Defocus(8.0, 4.0, 250.0, 0.0014, (0.0, 0.0, 0.0))
    assert focus.sigma_px(np.array([250.0]))[0] == 0.0
    # thin lens: c = f^2 |s - s_f| / (N (s_f - f) s) = 64 * 50 / (4 * 242 * 300) mm
    expected = 0.5 * 64 * 50 / (4 * 242 * 300) / 0.0014
    assert focus.sigma_px(np.array([300.0]))[0] == pytest.approx(expected, rel=1e-12)
    light = Lighting(ambient=0.2)
    n = np.array([[0, 0, 1.0], [0, 0, 1.0]])
    d = np.array([[0, 0, -1.0], [np.sin(1.0), 0, -np.cos(1.0)]])
    np.testing.assert_allclose(light.factor(n, d), [1.0, 0.2 + 0.8 * np.cos(1.0)])


def test_speckle_translation_measured_by_the_dic_engine():
    BIAS_PX = 0.01  # issue #4: 0.3 px rendered translation, noise-free float images, 31 px subsets
    api = pytest.importorskip("panodic.dic.api")
    from panodic.dic.settings import DICSettings

    view, _ = pinhole_view(1000, (256, 256))
    mm_per_px = 0.2
    tex = SpeckleTexture(4 * mm_per_px, seed=7)
    ext = ((-40, 40), (-40, 40))
    ref = render(view, Scene((PlateSample(tex, ext),), lighting=FLAT_LIGHT), bit_depth=None)
    moved = PlateSample(tex, ext, Pose(np.eye(3), [0.3 * mm_per_px, 0.0, 0.0]))
    cur = render(view, Scene((moved,), lighting=FLAT_LIGHT), bit_depth=None)
    res = api.correlate(ref.image, cur.image, settings=DICSettings(subset_size_px=31, step_px=16))
    assert res.valid.mean() > 0.95
    assert abs(res.u[res.valid].mean() - 0.3) <= BIAS_PX
    assert abs(res.v[res.valid].mean()) <= BIAS_PX


def test_footprint_of_a_pixel_on_a_frontal_plate():
    from panodic.synth.render import footprint_mm

    view, _ = pinhole_view(1000, (256, 256))
    plate = PlateSample(SpeckleTexture(1.0), ((-40, 40), (-40, 40)))
    xy = np.array([[128.0, 128.0], [100.0, 140.0]])
    assert footprint_mm(view, plate, xy) == pytest.approx(0.2, rel=1e-3)  # 200 mm / 1000 px
