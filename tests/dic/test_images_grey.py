"""as_grey_float: dtype / colour conversion and clear errors."""

import numpy as np
import pytest

from panodic.dic.images import as_grey_float, as_mask, same_shape
from panodic.errors import InputError


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.int32, np.float32, np.float64, bool])
def test_grey_dtypes_keep_values(dtype):
    arr = (np.arange(12).reshape(3, 4) % 2).astype(dtype)
    out = as_grey_float(arr)
    assert out.dtype == np.float64 and out.shape == (3, 4) and out.flags.c_contiguous
    np.testing.assert_array_equal(out, arr.astype(np.float64))


def test_sixteen_bit_full_range():
    arr = np.array([[0, 65535], [1, 30000]], np.uint16)
    np.testing.assert_array_equal(as_grey_float(arr), [[0, 65535], [1, 30000]])


def test_returns_copy():
    arr = np.zeros((4, 4))
    out = as_grey_float(arr)
    out[0, 0] = 5
    assert arr[0, 0] == 0


def test_colour_to_grey_luma():
    rgb = np.zeros((2, 3, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 100, 50, 200
    expected = 0.299 * 100 + 0.587 * 50 + 0.114 * 200
    np.testing.assert_allclose(as_grey_float(rgb), expected, atol=1e-12)
    rgba = np.concatenate([rgb, np.full((2, 3, 1), 7, np.uint8)], axis=2)
    np.testing.assert_allclose(as_grey_float(rgba), expected, atol=1e-12)
    np.testing.assert_array_equal(as_grey_float(np.ones((3, 3, 1))), np.ones((3, 3)))


@pytest.mark.parametrize(
    "bad,match",
    [
        (np.zeros((4, 4, 2)), "shape"),
        (np.zeros((2, 3, 4, 5)), "shape"),
        (np.zeros(5), "shape"),
        (np.zeros((1, 5)), "too small"),
        (np.array([["a", "b"], ["c", "d"]]), "numeric"),
        (np.full((3, 3), np.nan), "NaN"),
        (np.zeros((3, 3), complex), "complex"),
    ],
)
def test_bad_images(bad, match):
    with pytest.raises(InputError, match=match):
        as_grey_float(bad, name="reference")


def test_same_shape_and_mask():
    same_shape(np.zeros((3, 4)), np.zeros((3, 4)))
    with pytest.raises(InputError, match="same size"):
        same_shape(np.zeros((3, 4)), np.zeros((4, 3)))
    m = as_mask(np.array([[0, 2], [0, 0]]), shape=(2, 2))
    assert m.dtype == bool and m.sum() == 1
    with pytest.raises(InputError, match="shape"):
        as_mask(np.zeros((2, 2)), shape=(3, 3))
