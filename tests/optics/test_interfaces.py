"""reflect / refract: Snell invariant, total internal reflection, reflection law."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from panodic.errors import InputError
from panodic.optics.interfaces import orient_along, reflect, refract

TOL = 1e-12  # double precision on unit vectors; a few ulp of cancellation


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


vec = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)
index = st.floats(1.0, 2.5)


@settings(max_examples=300, deadline=None)
@given(d=vec, n=vec, n1=index, n2=index)
def test_snell_invariant_and_coplanarity(d, n, n1, n2):
    d = _unit(np.array(d))
    n = _unit(np.array(n))
    n = n if d @ n > 0 else -n
    if d @ n < 1e-6:  # grazing: no meaningful refraction
        return
    t, ok = refract(d[None], n[None], n1, n2)
    sin_i = np.linalg.norm(np.cross(d, n))
    if n1 * sin_i > n2:
        assert not ok[0] and np.all(np.isnan(t))
        return
    assert ok[0]
    t = t[0]
    assert abs(np.linalg.norm(t) - 1) < TOL
    assert t @ n > 0  # transmitted, not reflected
    assert abs(n1 * sin_i - n2 * np.linalg.norm(np.cross(t, n))) < 1e-12 * max(n1, n2)
    assert abs(np.cross(d, n) @ t) < TOL  # plane of incidence


def test_total_internal_reflection_is_flagged():
    n = np.array([0.0, 0.0, 1.0])
    crit = np.arcsin(1.0 / 1.49)
    angles = np.array([crit - 1e-6, crit + 1e-6, np.radians(80.0)])
    d = np.column_stack([np.sin(angles), np.zeros(3), np.cos(angles)])
    t, ok = refract(d, n, 1.49, 1.0)
    assert ok.tolist() == [True, False, False]
    assert np.all(np.isnan(t[1:]))
    # from air into any denser medium there is never TIR
    t2, ok2 = refract(d, n, 1.0, 1.49)
    assert ok2.all()


def test_refract_rejects_a_normal_against_the_ray():
    d = np.array([[0.0, 0.0, 1.0]])
    _, ok = refract(d, -d, 1.0, 1.33)
    assert not ok[0]
    t, ok = refract(d, orient_along(-d, d), 1.0, 1.33)
    assert ok[0] and np.allclose(t, d, atol=TOL)


def test_refract_same_index_is_identity_and_normal_incidence_straight():
    rng = np.random.default_rng(1)
    d = _unit(rng.normal(size=(50, 3)))
    n = orient_along(_unit(rng.normal(size=(50, 3))), d)
    t, ok = refract(d, n, 1.333, 1.333)
    assert ok.all() and np.abs(t - d).max() < TOL


@settings(max_examples=200, deadline=None)
@given(d=vec, n=vec)
def test_reflection_law(d, n):
    d = _unit(np.array(d))
    n = _unit(np.array(n))
    r = reflect(d[None], n[None])[0]
    assert abs(np.linalg.norm(r) - 1) < TOL
    assert abs(d @ n + r @ n) < TOL  # angle in = angle out
    assert abs(np.cross(d, n) @ r) < TOL  # coplanar
    assert np.allclose(reflect(r[None], -n[None])[0], d, atol=TOL)  # either orientation, involution


def test_shapes_and_errors():
    n = np.array([0.0, 0.0, 1.0])
    assert reflect(np.zeros((0, 3)), n).shape == (0, 3)
    t, ok = refract(np.zeros((0, 3)), n, 1.0, 1.5)
    assert t.shape == (0, 3) and ok.shape == (0,)
    with pytest.raises(InputError):
        refract(np.ones((3, 3)), np.ones((2, 3)), 1.0, 1.5)
    with pytest.raises(InputError):
        refract(np.ones((3, 3)), n, 1.0, -1.5)
