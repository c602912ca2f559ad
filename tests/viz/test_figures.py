"""PNG figures: a surface with missing values draws without warnings."""

import warnings

import numpy as np

from panodic.viz.figures import surface_view


def test_surface_view_with_nan_corners(tmp_path):
    # a 3 x 3 lattice patch; the values of one corner row are NaN (e.g. strain not computed)
    gx, gy = np.meshgrid(np.arange(3.0), np.arange(3.0))
    pts = np.column_stack([gx.ravel(), gy.ravel(), 0.1 * gx.ravel() ** 2])
    tri = np.array([[0, 1, 3], [1, 4, 3], [1, 2, 4], [2, 5, 4], [3, 4, 6], [4, 7, 6]])
    vals = np.arange(9.0)
    vals[[0, 1, 3]] = np.nan  # triangle 0 has only NaN corners
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = surface_view(tmp_path / "s.png", pts, tri, vals, title="t", label="v")
    assert path.is_file() and path.stat().st_size > 1000
