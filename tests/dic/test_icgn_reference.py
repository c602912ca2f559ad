"""The numba IC-GN kernel against a slow, obvious numpy implementation of the same algorithm."""

import numpy as np
import pytest
from _speckle import Speckle, render
from scipy import ndimage

from panodic.dic import icgn
from panodic.dic.interpolation import SplineImage
from panodic.dic.settings import DICSettings
from panodic.dic.status import Status

SHAPE = (120, 120)


def _poly_mul(a, b):
    """Product of two polynomials {(i, j): c} in (ξ, η), truncated to total degree 2."""
    out = {}
    for (i1, j1), c1 in a.items():
        for (i2, j2), c2 in b.items():
            if i1 + i2 + j1 + j2 <= 2:
                out[(i1 + i2, j1 + j2)] = out.get((i1 + i2, j1 + j2), 0.0) + c1 * c2
    return out


MONOMIALS = [(2, 0), (1, 1), (0, 2), (1, 0), (0, 1), (0, 0)]


def _matrix(p):
    """3×3 or 6×6 warp matrix, built by polynomial products (independent of the kernel's table)."""
    if len(p) == 6:
        u, ux, uy, v, vx, vy = p
        return np.array([[1 + ux, uy, u], [vx, 1 + vy, v], [0, 0, 1.0]])
    xi = {(0, 0): p[0], (1, 0): 1 + p[1], (0, 1): p[2], (2, 0): p[3] / 2, (1, 1): p[4],
          (0, 2): p[5] / 2}
    eta = {(0, 0): p[6], (1, 0): p[7], (0, 1): 1 + p[8], (2, 0): p[9] / 2, (1, 1): p[10],
           (0, 2): p[11] / 2}
    rows = [_poly_mul(xi, xi), _poly_mul(xi, eta), _poly_mul(eta, eta), xi, eta, {(0, 0): 1.0}]
    return np.array([[r.get(mono, 0.0) for mono in MONOMIALS] for r in rows])


def _params(M):
    if M.shape == (3, 3):
        return np.array([M[0, 2], M[0, 0] - 1, M[0, 1], M[1, 2], M[1, 0], M[1, 1] - 1])
    r, s = M[3], M[4]
    return np.array([r[5], r[3] - 1, r[4], 2 * r[0], r[1], 2 * r[2],
                     s[5], s[3], s[4] - 1, 2 * s[0], s[1], 2 * s[2]])


def numpy_icgn(f, g, x0, y0, p0, half, degree, max_iter=50, conv_px=1e-3, weight_sigma=None,
               translation=False):
    """Weighted ZNSSD IC-GN (weights w of a Gaussian window; ones when ``weight_sigma`` is None);
    ``translation``: only u and v move (zero-order shape function)."""
    cf = ndimage.spline_filter(f, order=degree, mode="mirror")
    cg = ndimage.spline_filter(g, order=degree, mode="mirror")

    def sample(c, x, y):
        return ndimage.map_coordinates(c, [y, x], order=degree, prefilter=False, mode="mirror")

    dy, dx = np.mgrid[-half : half + 1, -half : half + 1].astype(float)
    dx, dy = dx.ravel(), dy.ravel()
    fv = sample(cf, x0 + dx, y0 + dy)
    h = 1e-5
    fx = (sample(cf, x0 + dx + h, y0 + dy) - sample(cf, x0 + dx - h, y0 + dy)) / (2 * h)
    fy = (sample(cf, x0 + dx, y0 + dy + h) - sample(cf, x0 + dx, y0 + dy - h)) / (2 * h)
    w = (np.ones_like(dx) if weight_sigma is None
         else np.exp(-(dx**2 + dy**2) / (2.0 * weight_sigma**2)))
    basis = [np.ones_like(dx), dx, dy]
    if len(p0) == 12:
        basis += [dx * dx / 2, dx * dy, dy * dy / 2]
    SD = np.column_stack([fx * b for b in basis] + [fy * b for b in basis])
    free = np.arange(len(p0)) % (len(p0) // 2) == 0 if translation else np.ones(len(p0), bool)
    H = SD[:, free].T @ (w[:, None] * SD[:, free])
    fz = fv - np.sum(w * fv) / w.sum()
    df = np.sqrt(np.sum(w * fz**2))
    p = np.array(p0, dtype=float)
    m = len(p) // 2
    scale = np.ones(len(p))
    scale[[1, 2, m + 1, m + 2]] = half
    if m == 6:
        scale[[3, 4, 5, 9, 10, 11]] = half**2
    for it in range(1, max_iter + 1):
        if m == 3:
            xw = x0 + dx + p[0] + p[1] * dx + p[2] * dy
            yw = y0 + dy + p[3] + p[4] * dx + p[5] * dy
        else:
            q = [dx * dx / 2, dx * dy, dy * dy / 2]
            xw = x0 + dx + p[0] + p[1] * dx + p[2] * dy + p[3] * q[0] + p[4] * q[1] + p[5] * q[2]
            yw = y0 + dy + p[6] + p[7] * dx + p[8] * dy + p[9] * q[0] + p[10] * q[1] + p[11] * q[2]
        gv = sample(cg, xw, yw)
        gz = gv - np.sum(w * gv) / w.sum()
        dg = np.sqrt(np.sum(w * gz**2))
        zncc = np.sum(w * fz * gz) / (df * dg)
        e = fz - df / dg * gz
        dp = np.zeros(len(p))
        dp[free] = -np.linalg.solve(H, SD[:, free].T @ (w * e))
        p = _params(_matrix(p) @ np.linalg.inv(_matrix(dp)))
        if np.linalg.norm(dp * scale) < conv_px:
            return p, zncc, it
    return p, zncc, max_iter


@pytest.fixture(scope="module")
def images():
    pat = Speckle(SHAPE, seed=11)

    def field(x, y):
        return (0.7 + 0.01 * (x - 60) + 2e-4 * (y - 60) ** 2,
                -0.4 - 0.006 * (y - 60) + 1.5e-4 * (x - 60) * (y - 60))

    return render(pat, SHAPE, ss=2), render(pat, SHAPE, field, ss=2)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("degree", [3, 5])
def test_kernel_equals_numpy_reference(images, order, degree):
    f, g = images
    st = DICSettings(subset_size_px=21, order=order, interpolation=f"bspline{degree}")
    xy = np.array([[40.0, 45.0], [60.0, 60.0], [75.0, 52.0], [58.3, 61.7]])  # last: off-grid
    start = np.tile([0.5, -0.3], (len(xy), 1))
    R = SplineImage.from_image(f, degree)
    C = SplineImage.from_image(g, degree, gradients=False)
    out = icgn.solve(R, C, xy, start, st)
    assert np.all(out.status == Status.CONVERGED)
    for k, (x, y) in enumerate(xy):
        p0 = np.zeros(st.n_params)
        p0[0], p0[st.n_params // 2] = start[k]
        p, z, it = numpy_icgn(f, g, x, y, p0, st.half_px, degree)
        # same algorithm, same iterations; differences from finite-difference gradients (1e-8)
        assert out.iterations[k] == it
        np.testing.assert_allclose(out.params[k], p, atol=1e-6, rtol=1e-6)
        np.testing.assert_allclose(out.zncc[k], z, atol=1e-9)


@pytest.mark.parametrize("order,weight", [(0, None), (0, 4.0), (1, 4.0), (2, 4.0)])
def test_weighted_and_zero_order_kernel_equals_numpy_reference(images, order, weight):
    f, g = images
    st = DICSettings(subset_size_px=21, order=order, weight_sigma_px=weight)
    xy = np.array([[40.0, 45.0], [60.0, 60.0], [58.3, 61.7]])  # last: off-grid
    start = np.tile([0.5, -0.3], (len(xy), 1))
    R = SplineImage.from_image(f, 5)
    C = SplineImage.from_image(g, 5, gradients=False)
    out = icgn.solve(R, C, xy, start, st)
    assert np.all(out.status == Status.CONVERGED)
    for k, (x, y) in enumerate(xy):
        p0 = np.zeros(st.n_params)
        p0[0], p0[st.n_params // 2] = start[k]
        p, z, it = numpy_icgn(f, g, x, y, p0, st.half_px, 5, weight_sigma=weight,
                              translation=order == 0)
        # same algorithm, same iterations; differences from finite-difference gradients (1e-8)
        assert out.iterations[k] == it
        np.testing.assert_allclose(out.params[k], p, atol=1e-6, rtol=1e-6)
        np.testing.assert_allclose(out.zncc[k], z, atol=1e-9)
    if order == 0:
        assert np.all(out.params[:, [1, 2, 4, 5]] == 0.0)  # the gradients are not solved
