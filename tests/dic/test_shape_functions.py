"""Shape functions: composition and inversion of first- and second-order warps."""

import numpy as np
import pytest

from panodic.dic import shape
from panodic.errors import InputError

RNG = np.random.default_rng(7)


def _random_params(order, scale=1.0):
    p = np.zeros(6 if order == 1 else 12)
    m = len(p) // 2
    for j in (0, m):
        p[j] = RNG.uniform(-3, 3) * scale
        p[j + 1 : j + 3] = RNG.uniform(-0.05, 0.05, 2) * scale
        if m == 6:
            p[j + 3 : j + 6] = RNG.uniform(-2e-3, 2e-3, 3) * scale
    return p


def _points(n=200, half=15):
    return RNG.uniform(-half, half, (n, 2))


def test_first_order_warp_times_inverse_is_identity():
    for _ in range(20):
        p = _random_params(1)
        np.testing.assert_allclose(shape.compose(p, shape.invert(p)), np.zeros(6), atol=1e-13)
        np.testing.assert_allclose(shape.lifted_matrix(p) @ shape.lifted_matrix(shape.invert(p)),
                                   np.eye(3), atol=1e-13)


def test_first_order_composition_on_points_is_exact():
    for _ in range(20):
        a, b = _random_params(1), _random_params(1)
        x = _points()
        np.testing.assert_allclose(shape.warp(shape.compose(a, b), x),
                                   shape.warp(a, shape.warp(b, x)), atol=1e-11)


def test_second_order_warp_times_inverse_is_identity():
    # W(p) ∘ W(p)⁻¹ = identity up to the dropped products of second-order terms: exact for the
    # matrices, and in parameters the residual shrinks 4× when the quadratic terms are halved
    for _ in range(10):
        p = _random_params(2)
        A = shape.lifted_matrix(p)
        np.testing.assert_allclose(A @ np.linalg.inv(A), np.eye(6), atol=1e-12)
        res = []
        for s in (1.0, 0.5):
            q = p.copy()
            q[[3, 4, 5, 9, 10, 11]] *= s
            res.append(np.abs(shape.compose(q, shape.invert(q))).max())
        assert res[0] < 1e-4
        assert 3.0 < res[0] / res[1] < 5.0


def test_second_order_lifted_matrix_reproduces_the_warp_rows():
    # rows ξ', η' of A(p) applied to lift(ξ) give exactly the warp; rows ξ'², ξ'η', η'² give the
    # products up to the dropped cubic / quartic terms, which vanish for an affine p
    p = _random_params(2)
    p_aff = p.copy()
    p_aff[[3, 4, 5, 9, 10, 11]] = 0.0
    x = _points()
    lift = np.column_stack([x[:, 0] ** 2, x[:, 0] * x[:, 1], x[:, 1] ** 2, x[:, 0], x[:, 1],
                            np.ones(len(x))])
    for q, exact_products in ((p, False), (p_aff, True)):
        y = shape.warp(q, x)
        z = lift @ shape.lifted_matrix(q).T
        np.testing.assert_allclose(z[:, 3:5], y, atol=1e-12)
        if exact_products:
            want = np.column_stack([y[:, 0] ** 2, y[:, 0] * y[:, 1], y[:, 1] ** 2])
            np.testing.assert_allclose(z[:, :3], want, rtol=1e-12, atol=1e-9)


def test_second_order_composition_error_is_second_order_in_the_quadratic_terms():
    # the lifted composition drops only products of second-order terms: halving all of them must
    # cut the composition error on points by about 4 (a wrong matrix entry would give about 2)
    a, b = _random_params(2), _random_params(2)
    x = _points()
    errs = []
    for s in (1.0, 0.5, 0.25):
        aa, bb = a.copy(), b.copy()
        for q in (aa, bb):
            q[[3, 4, 5, 9, 10, 11]] *= s
        errs.append(np.abs(shape.warp(shape.compose(aa, bb), x)
                           - shape.warp(aa, shape.warp(bb, x))).max())
    assert errs[0] < 0.05  # px over a 31 px subset with |uxx| <= 2e-3 / px
    np.testing.assert_allclose(errs[0] / errs[1], 4.0, rtol=0.15)
    np.testing.assert_allclose(errs[1] / errs[2], 4.0, rtol=0.15)


def test_second_order_inverse_on_points():
    p = _random_params(2, scale=0.5)
    x = _points()
    back = shape.warp(shape.invert(p), shape.warp(p, x))
    # truncated inverse: residual of order |p2|·|p| r² ~ 1e-2 px for these magnitudes
    assert np.abs(back - x).max() < 0.02


@pytest.mark.parametrize("order", [1, 2])
def test_solver_update_matches_compose_with_inverse(order):
    for _ in range(10):
        p, dp = _random_params(order), _random_params(order, scale=0.1)
        got = shape.compose_inverse(p, dp)
        if order == 1:
            np.testing.assert_allclose(got, shape.compose(p, shape.invert(dp)), atol=1e-12)
        else:
            # the solver multiplies A(p) A(dp)⁻¹ directly (no re-lifting of a truncated inverse)
            want = shape.params_from_matrix(
                shape.lifted_matrix(p) @ np.linalg.inv(shape.lifted_matrix(dp)))
            np.testing.assert_allclose(got, want, atol=1e-12)
            np.testing.assert_allclose(got, shape.compose(p, shape.invert(dp)), atol=1e-5)


def test_extrapolate_reproduces_an_affine_and_a_quadratic_field():
    p = _random_params(2)
    d = _points(10)
    q = shape.extrapolate(np.tile(p, (10, 1)), d)
    # displacement at the neighbour equals the warp's displacement there
    np.testing.assert_allclose(q[:, [0, 6]], shape.warp(p, d) - d, atol=1e-12)
    np.testing.assert_allclose(q[:, 1], p[1] + p[3] * d[:, 0] + p[4] * d[:, 1], atol=1e-12)


def test_bad_parameter_length():
    with pytest.raises(InputError, match="6 or 12"):
        shape.warp(np.zeros(5), np.zeros((1, 2)))
    with pytest.raises(InputError, match="compose"):
        shape.compose(np.zeros(6), np.zeros(12))
