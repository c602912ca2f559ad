"""B-spline interpolation kernels against scipy.ndimage (an independent implementation)."""

import numpy as np
import pytest
from scipy import ndimage

from panodic.dic.interpolation import SplineImage, spline_coefficients
from panodic.errors import InputError

RNG = np.random.default_rng(3)
IMG = ndimage.gaussian_filter(RNG.normal(size=(40, 52)), 1.2) * 300 + 100


def _scipy(img, xy, degree, dx=0.0, dy=0.0):
    c = ndimage.spline_filter(img, order=degree, mode="mirror")
    return ndimage.map_coordinates(c, [xy[:, 1] + dy, xy[:, 0] + dx], order=degree,
                                   prefilter=False, mode="mirror")


@pytest.mark.parametrize("degree", [3, 5])
def test_values_and_gradients_match_scipy(degree):
    s = SplineImage.from_image(IMG, degree)
    xy = RNG.uniform([0, 0], [51, 39], (400, 2))
    xy[:4] = [[0, 0], [51, 39], [0, 39], [51, 0]]  # image corners use the mirrored padding
    v, gx, gy = s.sample(xy, gradient=True)
    np.testing.assert_allclose(v, _scipy(IMG, xy, degree), atol=1e-9)  # round-off only
    h = 1e-5  # central difference of the scipy spline: truncation ~h² f''' ~ 1e-8
    inner = slice(4, None)
    fd_x = (_scipy(IMG, xy, degree, dx=h) - _scipy(IMG, xy, degree, dx=-h)) / (2 * h)
    fd_y = (_scipy(IMG, xy, degree, dy=h) - _scipy(IMG, xy, degree, dy=-h)) / (2 * h)
    np.testing.assert_allclose(gx[inner], fd_x[inner], atol=1e-5)
    np.testing.assert_allclose(gy[inner], fd_y[inner], atol=1e-5)


@pytest.mark.parametrize("degree", [3, 5])
def test_interpolates_pixels_and_node_gradients_agree(degree):
    s = SplineImage.from_image(IMG, degree)
    yy, xx = np.mgrid[0:40, 0:52]
    xy = np.column_stack([xx.ravel(), yy.ravel()]).astype(float)
    v, gx, gy = s.sample(xy, gradient=True)
    np.testing.assert_allclose(v, IMG.ravel(), atol=1e-9)  # an interpolating spline
    np.testing.assert_allclose(gx, s.gx.ravel(), atol=1e-10)
    np.testing.assert_allclose(gy, s.gy.ravel(), atol=1e-10)


def test_cubic_node_gradient_is_the_central_coefficient_difference():
    c = spline_coefficients(IMG, 3)
    s = SplineImage.from_image(IMG, 3)
    # f'(i) = (c[i+1] - c[i-1]) / 2 along x, smoothed by [1 4 1] / 6 along y (METHODS §9)
    P = 3
    r, q = 20, 30
    d = (c[P + r - 1 : P + r + 2, P + q + 1] - c[P + r - 1 : P + r + 2, P + q - 1]) / 2
    np.testing.assert_allclose(s.gx[r, q], (d[0] + 4 * d[1] + d[2]) / 6, rtol=1e-12)


@pytest.mark.parametrize("shape", [(1024, 1024), (7, 9), (2, 5), (33, 1)])
@pytest.mark.parametrize("degree", [3, 5])
def test_parallel_prefilter_equals_scipy(shape, degree):
    img = RNG.random(shape) * 255
    P = 3
    c = spline_coefficients(img, degree)[P:-P, P:-P]
    np.testing.assert_allclose(c, ndimage.spline_filter(img, order=degree, mode="mirror"),
                               atol=1e-9)  # round-off of the recursion


def test_sampling_outside_the_image_is_refused():
    s = SplineImage.from_image(IMG, 5)
    with pytest.raises(InputError, match="outside"):
        s.sample([[52.5, 3.0]])
    with pytest.raises(InputError, match="degree"):
        spline_coefficients(IMG, 4)
