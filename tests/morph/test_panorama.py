"""The surface chart of a conical-mirror view: geometry, map, unwrap (kernel vs numpy), isotropy."""

import math

import numpy as np
import pytest
from scipy import ndimage

from panodic.errors import InputError
from panodic.morph.panorama import (
    ChartMap,
    SurfaceChart,
    image_coefficients,
    sample_counts,
    unwrap,
)
from panodic.rigs import ConicalRig

SCALE = 0.12  # 392 x 294 px: the map and the unwrap only need the geometry


@pytest.fixture(scope="module")
def rig():
    return ConicalRig().scaled(SCALE)


@pytest.fixture(scope="module")
def chart_and_map(rig):
    view = rig.views()[0][0]  # camera 1 via the mirror (its sensor's handedness)
    chart = SurfaceChart.around(rig.mirror(), 0.5, (4.0, 10.0), rig.mm_per_px_axial(),
                                pad_px=6, period_multiple=2)
    return chart, ChartMap(view, chart), view


def test_chart_points_lie_on_the_cylinder_and_repeat_every_turn(rig):
    chart = SurfaceChart.around(rig.mirror(), 0.7, (3.0, 9.0), 0.05, pad_px=5,
                                period_multiple=4)
    assert chart.n_period % 4 == 0
    assert chart.pixel_mm == pytest.approx(2 * math.pi * 0.7 / chart.n_period)
    cols = np.array([0.0, 5.0, 17.3, 40.0])
    rows = np.array([0.0, 3.0, 10.5, 100.0])
    p = chart.points(cols, rows)
    assert np.hypot(p[:, 0], p[:, 1]) == pytest.approx(np.full(4, 0.7), abs=1e-12)
    assert p[:, 2] == pytest.approx(3.0 + rows * chart.pixel_mm, abs=1e-12)
    # column pad is theta = -pi; one turn later the same points
    assert chart.theta(chart.pad_px) == pytest.approx(-math.pi)
    q = chart.points(cols + chart.n_period, rows)
    assert np.max(np.abs(p - q)) < 1e-12
    w = chart.wrap_cols(cols + 3 * chart.n_period)
    assert np.all((w >= chart.pad_px) & (w < chart.pad_px + chart.n_period))
    assert chart.points(w, rows) == pytest.approx(p, abs=1e-12)


def test_a_backward_z_range_is_refused(rig):
    with pytest.raises(InputError, match="increasing"):
        SurfaceChart.around(rig.mirror(), 0.5, (9.0, 3.0), 0.05, pad_px=2)


def test_the_chart_map_follows_the_exact_projection(chart_and_map):
    chart, cmap, view = chart_and_map
    rng = np.random.default_rng(0)
    cols = rng.uniform(0, chart.n_cols - 1, 500)
    rows = rng.uniform(0, chart.n_rows - 1, 500)
    xy, ok = cmap(cols, rows)
    exact, ok_e = view.project(chart.points(cols, rows))
    both = ok & ok_e
    assert both.mean() > 0.99
    # cubic spline on a lattice of every 4th chart px of 0.16 mm: 0.03 px measured
    assert np.max(np.linalg.norm(xy[both] - exact[both], axis=1)) < 0.1
    # one chart pixel is about one image pixel along the axis (the chart's pitch)
    n_c, n_r = sample_counts(cmap)
    assert n_r == 1 and n_c.max() > 5  # the circumference is magnified ~z / r


def _numpy_unwrap(image, cmap, n_c, n_r):
    """The obvious reference: ndimage splines at every sub-sample, averaged."""
    coef = ndimage.spline_filter(np.asarray(image, float), order=3, mode="mirror")
    rows, cols = cmap.chart.shape
    out = np.zeros((rows, cols))
    valid = np.ones((rows, cols), bool)
    for j in range(rows):
        n = int(n_c[j])
        cc = np.arange(cols, dtype=float)
        acc = np.zeros(cols)
        for a in range(n):
            for b in range(n_r):
                xy, ok = cmap(cc + (a + 0.5) / n - 0.5, np.full(cols, j + (b + 0.5) / n_r - 0.5))
                valid[j] &= ok
                xy = np.where(ok[:, None], xy, 0.0)
                acc += ndimage.map_coordinates(coef, [xy[:, 1], xy[:, 0]], order=3,
                                               mode="mirror", prefilter=False)
        out[j] = np.where(valid[j], acc / (n * n_r), 0.0)
    return out, valid


def test_the_unwrap_kernel_equals_the_numpy_reference(chart_and_map):
    chart, cmap, view = chart_and_map
    w, h = view.image_size
    yy, xx = np.mgrid[0:h, 0:w]
    image = 100 + 60 * np.sin(xx / 3.1) * np.cos(yy / 4.7) + 0.01 * xx * yy
    n_c, n_r = sample_counts(cmap)
    got = unwrap(image, cmap, counts=(n_c, n_r))
    ref, valid = _numpy_unwrap(image, cmap, n_c, n_r)
    assert np.array_equal(got.valid, valid)
    assert got.valid.mean() > 0.95
    assert np.max(np.abs(got.values - ref)) < 1e-9
    assert got.samples == (int(n_c.max()), n_r)
    # the padded columns repeat the turn: the same image either side of theta = +-pi
    p, n = chart.pad_px, chart.n_period
    both = got.valid[:, :p] & got.valid[:, n:n + p]
    assert np.max(np.abs(got.values[:, :p] - got.values[:, n:n + p])[both]) < 1e-9
    coef = image_coefficients(image)
    again = unwrap(image, cmap, coefficients=coef)
    assert np.array_equal(again.values, got.values)


def test_an_image_of_another_size_is_refused(chart_and_map):
    _, cmap, _ = chart_and_map
    with pytest.raises(InputError, match="px"):
        unwrap(np.zeros((10, 10)), cmap)


def _corr_width(img, axis):
    """Lag (px) at which the normalised autocorrelation along ``axis`` falls to 1/2."""
    a = img - img.mean()
    f = np.fft.fft(a, axis=axis)
    ac = np.real(np.fft.ifft(f * np.conj(f), axis=axis)).mean(axis=1 - axis)
    ac /= ac[0]
    return float(np.argmax(ac < 0.5))


def test_airbrushed_speckle_streaks_in_the_image_and_is_round_on_the_chart():
    from panodic.synth.fastcam import fast
    from panodic.synth.render import Scene, render
    from panodic.synth.scenes import make_sample

    rig = ConicalRig().scaled(0.2)
    sample = make_sample(rig, "artery", texture="isotropic")
    views = rig.views(fast)[0]
    img = render(views[:1], Scene((sample,)), supersample=1, noise_sigma=0.0).image
    chart = SurfaceChart.around(rig.mirror(), 0.5, (5.0, 9.0), rig.mm_per_px_axial(),
                                pad_px=0)
    ch = unwrap(img, ChartMap(rig.views()[0][0], chart))
    assert ch.valid.all()
    along, around = _corr_width(ch.values, 0), _corr_width(ch.values, 1)
    # isotropic on the chart (the same dot width both ways within 30 %) ...
    assert 0.7 < along / around < 1.4
    # ... and streaked in the image: along the circle through the middle of the annulus
    # the speckle is far wider than across it
    cmap = ChartMap(rig.views()[0][0], chart)
    mid = chart.n_rows // 2
    xy, _ = cmap(np.arange(chart.n_cols, dtype=float), np.full(chart.n_cols, float(mid)))
    step_around = float(np.median(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    assert around * step_around > 8 * along  # image px along the streak vs across
