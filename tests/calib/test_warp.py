"""Model-free warp correction against the exact Snell model (cross-model test, METHODS §8).

Truth: a camera 260 mm from a prism, looking at 45° through a 5 mm acrylic wall into water (exact
vector-Snell LayeredView). Calibration: points on two faces of a 25 mm prism, projected through the
exact optics; the warp view is fitted from those pairs only (DLT + spline warp, no Snell model).
"""

import numpy as np
import pytest

from panodic.calib.warp import fit_warp_view
from panodic.camera import Camera
from panodic.camera.dlt import estimate_dlt
from panodic.camera.pinhole import intrinsic_matrix
from panodic.errors import CalibrationError
from panodic.optics.flat import LayeredView, flat_layers

RNG = np.random.default_rng(5)
SIZE = (3264, 2448)


def _exact_view():
    K = intrinsic_matrix(8.0 / 0.0014, 8.0 / 0.0014, 1631.5, 1223.5)
    cam = Camera.look_at(
        K, center=(-184.0, -184.0, 0.0), target=(0, 0, 0), up=(0, 0, 1), image_size=SIZE
    )
    return LayeredView(cam, flat_layers((-55.0, 0, 0), (1.0, 0, 0), [5.0], [1.0, 1.49, 1.333]))


def _prism_points(n, half=12.5, inset=0.0):
    """Points on the two prism faces facing the camera (x = -h and y = -h), optionally inset."""
    h = half - inset
    a = RNG.uniform(-h, h, n)
    z = RNG.uniform(-35, 35, n)
    face = RNG.random(n) < 0.5
    return np.column_stack([np.where(face, -h, a), np.where(face, a, -h), z])


@pytest.fixture(scope="module")
def calibrated():
    view = _exact_view()
    X = _prism_points(3000)
    xy, ok = view.project(X)
    fit = fit_warp_view(xy[ok], X[ok], SIZE)
    return view, fit


def test_warp_corrects_the_calibration_surface(calibrated):
    view, fit = calibrated
    X = _prism_points(500)
    truth, ok = view.project(X)
    pred, ok2 = fit.view.project(X)
    m = ok & ok2
    err = np.linalg.norm(pred[m] - truth[m], axis=1)
    plain = estimate_dlt(X[m], truth[m], refine=True)
    # Plain DLT in water cannot follow the non-central refraction: a residual of ~0.1-1 px.
    assert plain.rms_px > 0.05
    # With the warp the calibration surface is reproduced to 0.03 px RMS: the smooth warp only
    # approximates the disparity kink along the prism edge (measured 0.013-0.02 px).
    assert np.sqrt(np.mean(err**2)) < 0.03
    assert fit.residual_rms_px < 0.03
    # Rays of the corrected view pass through the true points (0.002 mm ~ 0.04 px at 260 mm, f 8).
    rays = fit.view.rays(truth[m])
    v = X[m] - rays.origins
    off = np.linalg.norm(
        v - np.sum(v * rays.directions, 1, keepdims=True) * rays.directions, axis=1
    )
    assert np.sqrt(np.mean(off**2)) < 0.002


def test_warp_is_exact_only_at_the_calibration_depth(calibrated):
    view, fit = calibrated
    errs = []
    for inset in (0.0, 3.0, 6.0):
        X = _prism_points(500, inset=inset)
        truth, ok = view.project(X)
        pred, ok2 = fit.view.project(X)
        m = ok & ok2
        errs.append(np.sqrt(np.mean(np.sum((pred[m] - truth[m]) ** 2, axis=1))))
    # The non-central camera: error grows with the distance from the calibration surface.
    assert errs[0] < errs[1] < errs[2]
    assert errs[2] > 5 * errs[0]


def test_too_few_matches_is_a_clear_error():
    with pytest.raises(CalibrationError, match="only 10 calibration matches"):
        fit_warp_view(np.zeros((10, 2)), np.zeros((10, 3)), SIZE, name="cam1-A")
