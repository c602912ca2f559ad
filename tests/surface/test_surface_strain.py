"""Exact strain cases: constant-strain triangles and the smoothed strain (METHODS §10)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.errors import InputError
from panodic.recon.cylinder import fit_cylinder
from panodic.surface.mesh import lattice_triangles, tube_mesh
from panodic.surface.rigid import kabsch, remove_rigid_motion
from panodic.surface.strain import (
    edge_length_strain,
    nodal_average,
    smoothed_strain,
    stretch,
    triangle_strain,
)

EXACT = 1e-12  # strain, exact cases in float64 (observed ~1e-14)


def _tube(radius=5.0, n_psi=120, n_z=40, length=10.0):
    psi = np.linspace(-np.pi, np.pi, n_psi, endpoint=False)
    z = np.linspace(0.0, length, n_z)
    P, Z = np.meshgrid(psi, z)
    return np.column_stack([radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()])


def _plane(n=12, step=0.5):
    c, r = np.meshgrid(np.arange(n) * step, np.arange(n) * step)
    return np.column_stack([c.ravel(), r.ravel(), np.zeros(n * n)]), lattice_triangles((n, n))


AXIS = ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])


def test_rigid_rotation_and_translation_give_zero_strain():
    ref = _tube()
    tri = tube_mesh(ref, *AXIS)
    rot = Rotation.from_rotvec([0.4, -1.1, 0.7])
    cur = rot.apply(ref) + [3.0, -20.0, 7.5]
    s = triangle_strain(ref, cur, tri, axis=AXIS)
    assert s.valid.all()
    assert np.abs(s.E).max() < EXACT
    assert np.abs(s.area_ratio - 1).max() < EXACT
    sm = smoothed_strain(ref, cur, 2.0, axis=AXIS)
    assert np.nanmax(np.abs(sm.E)) < 1e-11  # quadratic least-squares fit: slightly more rounding


@pytest.mark.parametrize("lam_t, lam_z", [(1.1, 1.05), (0.9, 1.2)])
def test_inflation_with_axial_stretch(lam_t, lam_z):
    # x -> (lam_t x, lam_t y, lam_z z) is homogeneous in 3-D, so every flat (chord) triangle deforms
    # exactly: E_cc = (lam_t^2 - 1)/2 along the chord, with no chord error on the strain itself (the
    # chord only makes the mesh radius smaller than R). Lattice triangles contain the axial
    # direction.
    ref = _tube()
    tri = tube_mesh(ref, *AXIS)
    cur = ref * [lam_t, lam_t, lam_z]
    s = triangle_strain(ref, cur, tri, axis=fit_cylinder(ref))
    np.testing.assert_allclose(
        s.E_cc, (lam_t**2 - 1) / 2, atol=1e-9
    )  # axis from the fit (~1e-12 mm)
    np.testing.assert_allclose(s.E_aa, (lam_z**2 - 1) / 2, atol=1e-9)
    np.testing.assert_allclose(s.E_ca, 0.0, atol=1e-9)
    np.testing.assert_allclose(
        np.sort([s.E1[0], s.E2[0]]), np.sort([(lam_t**2 - 1) / 2, (lam_z**2 - 1) / 2]), atol=1e-9
    )
    np.testing.assert_allclose(s.stretch1 * s.stretch2, lam_t * lam_z, atol=1e-9)
    sm = smoothed_strain(ref, cur, 2.0, axis=AXIS)
    assert sm.valid.all()
    np.testing.assert_allclose(sm.E_cc, (lam_t**2 - 1) / 2, atol=1e-9)
    np.testing.assert_allclose(sm.E_aa, (lam_z**2 - 1) / 2, atol=1e-9)


def test_inflation_on_an_irregular_tube_mesh():
    # Delaunay triangles need not contain the axis: the projected-axis frame then mixes E_cc and
    # E_aa
    # by O((edge/R)^2); with edges of 0.26 mm on R = 5 mm the error stays below 1e-3 of the strain.
    rng = np.random.default_rng(0)
    ref = _tube()
    r, psi = 5.0, np.arctan2(ref[:, 1], ref[:, 0]) + rng.uniform(-0.01, 0.01, len(ref))
    ref = np.column_stack(
        [r * np.cos(psi), r * np.sin(psi), ref[:, 2] + rng.uniform(-0.05, 0.05, len(ref))]
    )
    tri = tube_mesh(ref, *AXIS)
    cur = ref * [1.1, 1.1, 1.05]
    s = triangle_strain(ref, cur, tri, axis=AXIS)
    np.testing.assert_allclose(s.E_cc, 0.105, atol=1e-4)
    np.testing.assert_allclose(s.E_aa, 0.05125, atol=1e-4)
    np.testing.assert_allclose(s.E + 0.0, edge_length_strain(ref, cur, tri), atol=EXACT)


def test_equibiaxial_stretch_of_a_tilted_plane():
    pts, tri = _plane()
    rot = Rotation.from_rotvec([0.3, 0.5, -0.2])
    ref = rot.apply(pts)
    lam = 1.07
    cur = Rotation.from_rotvec([0, 0.2, 0.1]).apply(lam * ref) + [1, 2, 3]
    s = triangle_strain(ref, cur, tri)
    expected = 0.5 * (lam**2 - 1) * np.eye(2)
    assert np.abs(s.E - expected).max() < EXACT
    np.testing.assert_allclose(s.E1, s.E2, atol=EXACT)
    np.testing.assert_allclose(s.area_ratio, lam**2, atol=EXACT)
    np.testing.assert_allclose(stretch(s.E1), lam, atol=EXACT)
    sm = smoothed_strain(
        ref, cur, 2.0, min_neighbours=6
    )  # corners have exactly 6 points within 1 mm
    assert sm.valid.all()
    assert np.abs(sm.E - expected).max() < 1e-11
    assert (
        smoothed_strain(ref, cur, 2.0).valid.sum() == 100
    )  # default 10 needs the interior 10 x 10


def test_edge_length_method_agrees_with_F_method_on_random_deformation():
    rng = np.random.default_rng(7)
    pts, tri = _plane()
    ref = pts + rng.normal(0, 0.05, pts.shape)
    cur = ref @ (np.eye(3) + rng.normal(0, 0.1, (3, 3))).T + rng.normal(0, 0.02, ref.shape)
    s = triangle_strain(ref, cur, tri)
    E_edge = edge_length_strain(ref, cur, tri)
    assert np.abs(s.E - E_edge).max() < 1e-10  # independent formulations, float64 rounding only


def test_principal_directions_uniaxial():
    pts, tri = _plane()
    cur = pts * [1.2, 1.0, 1.0]  # stretch along world x
    s = triangle_strain(pts, cur, tri)
    np.testing.assert_allclose(s.E1, 0.5 * (1.44 - 1), atol=EXACT)
    np.testing.assert_allclose(s.E2, 0.0, atol=EXACT)
    np.testing.assert_allclose(np.abs(s.dir1[:, 0]), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(s.dir2[:, 1]), 1.0, atol=1e-12)


def test_nodal_average_area_weighting():
    pts, tri = _plane(n=3)
    s = triangle_strain(pts, pts, tri)
    vals = np.arange(len(tri), dtype=float)
    nod = nodal_average(vals, tri, s.area, len(pts))
    # corner node 0 touches triangles 0 and 1 (equal areas); centre node 4 touches 6 triangles
    assert nod[0] == pytest.approx(np.mean(vals[np.any(tri == 0, axis=1)]))
    assert nod[4] == pytest.approx(np.mean(vals[np.any(tri == 4, axis=1)]))
    nod_nan = nodal_average(vals, tri, s.area, len(pts) + 1)
    assert np.isnan(nod_nan[-1])
    vec = nodal_average(np.column_stack([vals, 2 * vals]), tri, s.area, len(pts))
    np.testing.assert_allclose(vec[:, 1], 2 * nod)


def test_kabsch_removes_rigid_motion():
    ref = _tube(n_psi=30, n_z=5)
    rot = Rotation.from_rotvec([0.2, 0.3, -0.4])
    cur = rot.apply(ref) + [1.0, 2.0, 3.0]
    motion = kabsch(ref, cur)
    np.testing.assert_allclose(motion.R, rot.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(motion.t, [1, 2, 3], atol=1e-12)
    back, _ = remove_rigid_motion(ref, cur + ref * [0.01, 0, 0])
    disp = back - ref
    assert (
        motion.rms_mm < 1e-12 and np.abs(disp).max() < 0.06
    )  # the 1 % stretch in x is what is left


def test_bad_inputs():
    pts, tri = _plane(n=3)
    with pytest.raises(InputError):
        triangle_strain(pts, pts[:-1], tri)
    with pytest.raises(InputError):
        triangle_strain(pts, pts, tri.astype(float))
    with pytest.raises(InputError):
        smoothed_strain(pts, pts, -1.0)
    with pytest.raises(InputError):
        triangle_strain(pts, pts, tri, axis=[0, 0, 0])
    # degenerate triangle: NaN and invalid, the others unaffected
    deg = np.vstack([tri, [[0, 1, 2]]])
    s = triangle_strain(pts, pts, deg)
    assert not s.valid[-1] and np.isnan(s.E1[-1]) and s.valid[:-1].all()


def test_smoothed_strain_edge_fits_fall_back_to_the_linear_model():
    # an arc patch whose gauge window holds only two lattice columns at the lateral edges: the
    # quadratic in the circumferential coordinate is then undetermined (noise amplified ~100x,
    # seen on MultiDIC's real cylinder), so those nodes take the linear fit (the gradient of the
    # window) instead; every node stays within 6 predicted SDs of the true zero strain
    R, step = 57.0, 2.6
    P, Z = np.meshgrid(np.arange(12) * step / R, np.arange(40) * 1.0)  # axial step 1 mm
    X = np.column_stack([R * np.cos(P.ravel()), R * np.sin(P.ravel()), Z.ravel()])
    rng = np.random.default_rng(0)
    ref = X + rng.normal(0, 0.0015, X.shape)
    cur = X + rng.normal(0, 0.0015, X.shape)
    sm = smoothed_strain(
        ref, cur, 10.0, axis=AXIS, sigma_mm=0.0015 * np.sqrt(2)
    )  # 2 columns at edges
    edge = np.isin(np.arange(len(X)) % 12, [0, 11])
    assert np.all(sm.fit_order[edge] == 1) and np.mean(sm.fit_order[~edge] == 2) > 0.9
    assert sm.valid.all() and np.array_equal(sm.valid, sm.fit_order > 0)
    # the predicted SD is that of the model fitted: a normal component within 6 of them
    assert np.all(np.abs(sm.E_cc) < 6 * sm.sigma_E)
    assert np.all(np.abs(sm.E_aa) < 6 * sm.sigma_E)


def test_torsion_gives_signed_shear():
    # right-handed twist psi -> psi + kappa z: F = [[1, kappa R], [0, 1]] in the (circumferential,
    # axial) basis, so E_cc = 0, E_ca = kappa R / 2, E_aa = (kappa R)^2 / 2 (Green-Lagrange)
    R, kappa = 5.0, 0.01  # 1/mm
    ref = _tube(radius=R, n_psi=240, n_z=80)
    psi = np.arctan2(ref[:, 1], ref[:, 0]) + kappa * ref[:, 2]
    cur = np.column_stack([R * np.cos(psi), R * np.sin(psi), ref[:, 2]])
    tri = tube_mesh(ref, *AXIS)
    s = triangle_strain(ref, cur, tri, axis=AXIS)
    # chord triangles of 0.13 mm on R = 5 mm: the twisted triangle is not congruent to a flat
    # sheared one, errors O((edge/R)^2 * kappa R) < 1e-5
    np.testing.assert_allclose(s.E_ca, kappa * R / 2, atol=1e-5)
    np.testing.assert_allclose(s.E_aa, (kappa * R) ** 2 / 2, atol=1e-5)
    np.testing.assert_allclose(s.E_cc, 0.0, atol=1e-5)
    sm = smoothed_strain(ref, cur, 1.0, axis=AXIS)
    ok = sm.valid
    # the quadratic fit misses the cubic terms of the twist over a window of radius h = 0.5 mm:
    # relative error O((h / R)^2) = 1 %, observed 0.2 %
    np.testing.assert_allclose(sm.E_ca[ok], kappa * R / 2, rtol=5e-3)
    # a left-handed twist flips the sign; a direction-only axis follows the triangle normals
    s_neg = triangle_strain(cur, ref, tri, axis=AXIS)
    assert np.all(s_neg.E_ca < 0)
    s_dir = triangle_strain(ref, cur, tri, axis=[0.0, 0.0, 1.0])
    np.testing.assert_allclose(s_dir.E_ca, kappa * R / 2, atol=1e-5)  # outward normals


def test_empty_inputs():
    p = np.random.default_rng(0).random((5, 3))
    none = np.zeros((0, 3), int)
    s = triangle_strain(p, p, none, axis=AXIS)
    assert s.E.shape == (0, 2, 2) and s.E1.shape == (0,)
    assert edge_length_strain(p, p, none).shape == (0, 2, 2)
    assert np.isnan(nodal_average(np.zeros(0), none, np.zeros(0), 5)).all()
    assert not smoothed_strain(p, p, 1.0, valid=np.zeros(5, bool)).valid.any()
    assert smoothed_strain(np.zeros((0, 3)), np.zeros((0, 3)), 1.0).E.shape == (0, 2, 2)
